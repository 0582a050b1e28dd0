"""Segmenting demonstrations at contact, force and velocity events, and aligning the phases across demos.

Every measurement after a control step gets a label from what the plug does along the insertion
axis z of the task frame (+z out of the slot):

* **contact**: the F/T reading along z exceeds the contact threshold (pressing on something), or
  the demonstrator commands a downward motion that does not happen (less than a quarter of it): the
  plug rests on something while the reading flickers, as it does while the plug skids across the
  housing;
* **motion**: the plug goes down, stays or goes up (its z displacement over the step, faster than
  ``move_speed``).

The labels are smoothed (a running mode over ``smooth_steps``; runs shorter than
``min_phase_steps`` join a neighbour), so a pause or a slip of the demonstrator does not make a
phase; each boundary then moves (by at most half the window) to where the raw labels change. A run of contact is split once more where the force level steps (a **force event**: the
medians before and after differ by more than ``force_event`` N and by three standard
deviations of either side, so a force that chatters while the plug skids is no event). Each resulting segment has a *signature* (``"free/down"``, ``"contact/still"``,
``"contact/still/harder"``, ...).

Phases are aligned across demos on their signatures: the most common signature sequence is the
consensus (the medoid by edit distance when no sequence is shared by half of the demos), and every
demo is aligned to it by edit distance without substitutions. A demo's extra segments join the
matched segment next to them whose signature they share, so every phase of a demo is one
contiguous run of steps.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass
from itertools import pairwise

import numpy as np

from share_rl_envs.primitives.inference.demos import Demo

Z = 2
#: A commanded downward motion counts as blocked (contact) when less than this share of it happens.
BLOCKED_SHARE = 0.25


@dataclass(frozen=True)
class Segment:
    """Steps ``[start, stop)`` of one demo with one signature (measurements ``start + 1 .. stop``)."""

    start: int
    stop: int
    signature: str

    @property
    def steps(self) -> int:
        return self.stop - self.start


def contact_threshold(demos: list[Demo], floor: float, sigmas: float) -> tuple[float, float, float]:
    """The z reading above which the plug presses on something: ``(threshold, noise median, noise std)``.

    The noise is read at the reset, where every plug hangs free (the reset keeps 1.5 mm of clearance):
    its median plus ``sigmas`` robust standard deviations, at least ``floor`` N.
    """
    rest = np.array([d.wrench[0, Z] for d in demos])
    centre = float(np.median(rest))
    std = float(1.4826 * np.median(np.abs(rest - centre))) if len(rest) > 1 else 0.0
    return max(floor, centre + sigmas * std), centre, std


def step_labels(demo: Demo, threshold: float, move_speed: float) -> list[tuple[bool, int]]:
    """``(contact, motion)`` of every step's end measurement; motion is -1 (down), 0 or +1 (up)."""
    speed = np.diff(demo.pose[:, Z]) / demo.dt
    commanded = demo.command[:, Z]
    blocked = (commanded < -move_speed) & (speed > BLOCKED_SHARE * commanded)
    contact = (demo.wrench[1:, Z] > threshold) | blocked
    motion = np.where(speed < -move_speed, -1, np.where(speed > move_speed, 1, 0))
    return [(bool(c), int(m)) for c, m in zip(contact, motion)]


def _running_mode(labels: list, width: int) -> list:
    half = width // 2
    out = []
    for i in range(len(labels)):
        window = labels[max(0, i - half): i + half + 1]
        counts = Counter(window)
        best = max(counts.values())
        # ties keep the label itself if it is among the most common, else the earliest of them
        out.append(labels[i] if counts[labels[i]] == best else next(w for w in window if counts[w] == best))
    return out


def _runs(labels: list) -> list[list]:
    runs: list[list] = []
    for i, label in enumerate(labels):
        if runs and runs[-1][2] == label:
            runs[-1][1] = i + 1
        else:
            runs.append([i, i + 1, label])
    return runs


def _absorb_short(runs: list[list], min_steps: int) -> list[list]:
    """Join runs shorter than ``min_steps`` to a neighbour (the longer one), shortest first."""
    runs = [list(r) for r in runs]
    while len(runs) > 1:
        lengths = [r[1] - r[0] for r in runs]
        i = int(np.argmin(lengths))
        if lengths[i] >= min_steps:
            break
        if 0 < i < len(runs) - 1 and runs[i - 1][2] == runs[i + 1][2]:
            runs[i - 1][1] = runs[i + 1][1]
            del runs[i: i + 2]
            continue
        left = lengths[i - 1] if i > 0 else -1
        right = lengths[i + 1] if i < len(runs) - 1 else -1
        if left >= right:
            runs[i - 1][1] = runs[i][1]
        else:
            runs[i + 1][0] = runs[i][0]
        del runs[i]
    merged: list[list] = []
    for run in runs:
        if merged and merged[-1][2] == run[2]:
            merged[-1][1] = run[1]
        else:
            merged.append(run)
    return merged


def _refine(runs: list[list], raw: list, reach: int) -> list[list]:
    """Move each boundary by up to ``reach`` steps to where the raw labels change (smoothing blurs the timing)."""
    runs = [list(r) for r in runs]
    for left, right in pairwise(runs):
        lo = max(left[0] + 1, left[1] - reach)
        hi = min(right[1] - 1, right[0] + reach)
        if lo <= hi:
            start, stop = max(left[0], lo - reach), min(right[1], hi + reach)
            cuts = [(sum(raw[j] != left[2] for j in range(start, c)) + sum(raw[j] != right[2] for j in range(c, stop)),
                     abs(c - left[1]), c) for c in range(lo, hi + 1)]
            left[1] = right[0] = min(cuts)[2]
    return runs


def _force_split(force: np.ndarray, min_steps: int, min_shift: float) -> int | None:
    """The step where the force level steps most, if it steps significantly (see the module docstring)."""
    best, where = 0.0, None
    for cut in range(min_steps, len(force) - min_steps + 1):
        before, after = force[:cut], force[cut:]
        shift = abs(float(np.median(after) - np.median(before)))
        spread = max(float(np.std(before)), float(np.std(after)))  # both levels steady (chatter is not)
        if shift > max(min_shift, 3.0 * spread) and shift > best:
            best, where = shift, cut
    return where


def _signature(label: tuple[bool, int], level: str = "") -> str:
    contact, motion = label
    text = ("contact" if contact else "free") + "/" + {-1: "down", 0: "still", 1: "up"}[motion]
    return text + (f"/{level}" if level else "")


def segment_demo(demo: Demo, threshold: float, move_speed: float, smooth_steps: int, min_steps: int,
                 force_event: float) -> list[Segment]:
    """The demo's segments (see the module docstring), covering every step in order."""
    raw = step_labels(demo, threshold, move_speed)
    runs = _refine(_absorb_short(_runs(_running_mode(raw, smooth_steps)), min_steps), raw, smooth_steps // 2)
    segments: list[Segment] = []
    for start, stop, label in runs:
        pieces = [(start, stop, "")]
        if label[0]:  # a contact run: one split where the force level steps
            force = demo.wrench[start + 1: stop + 1, Z]
            cut = _force_split(force, min_steps, force_event)
            if cut is not None:
                level = "harder" if np.median(force[cut:]) > np.median(force[:cut]) else "lighter"
                pieces = [(start, start + cut, ""), (start + cut, stop, level)]
        segments += [Segment(a, b, _signature(label, level)) for a, b, level in pieces]
    return segments


# ---------------------------------------------------------------------- alignment

def _edit_table(a: list[str], b: list[str]) -> np.ndarray:
    """Edit distances with insertions and deletions only (a substitution costs two)."""
    table = np.zeros((len(a) + 1, len(b) + 1), dtype=int)
    table[:, 0] = np.arange(len(a) + 1)
    table[0, :] = np.arange(len(b) + 1)
    for i in range(1, len(a) + 1):
        for j in range(1, len(b) + 1):
            match = table[i - 1, j - 1] if a[i - 1] == b[j - 1] else np.iinfo(int).max // 2
            table[i, j] = min(match, table[i - 1, j] + 1, table[i, j - 1] + 1)
    return table


def edit_distance(a: list[str], b: list[str]) -> int:
    return int(_edit_table(a, b)[-1, -1])


def consensus(sequences: list[list[str]], min_share: float) -> list[str]:
    """The most common sequence if at least ``min_share`` of the demos have it, else the medoid."""
    counts = Counter(tuple(s) for s in sequences)
    common, count = counts.most_common(1)[0]
    if count >= min_share * len(sequences):
        return list(common)
    costs = [sum(edit_distance(s, t) for t in sequences) for s in sequences]
    return list(sequences[int(np.argmin(costs))])


def _matches(a: list[str], b: list[str]) -> dict[int, int]:
    """Indices of ``a`` matched to indices of ``b`` by the edit-distance alignment."""
    table = _edit_table(a, b)
    i, j, pairs = len(a), len(b), {}
    while i > 0 and j > 0:
        if a[i - 1] == b[j - 1] and table[i, j] == table[i - 1, j - 1]:
            pairs[i - 1] = j - 1
            i, j = i - 1, j - 1
        elif table[i, j] == table[i - 1, j] + 1:
            i -= 1
        else:
            j -= 1
    return pairs


def align(segments: list[Segment], reference: list[str]) -> dict[int, tuple[int, int]]:
    """Steps ``{phase: (start, stop)}`` of one demo for the phases of ``reference`` it has."""
    signatures = [s.signature for s in segments]
    pairs = _matches(signatures, reference)
    if not pairs:
        return {}
    matched = sorted(pairs)
    owner = [None] * len(segments)
    for i in matched:
        owner[i] = pairs[i]
    first, last = matched[0], matched[-1]
    for i in range(first):
        owner[i] = pairs[first]
    for i in range(last + 1, len(segments)):
        owner[i] = pairs[last]
    for left, right in pairwise(matched):
        between = list(range(left + 1, right))
        if not between:
            continue
        # one cut: the gap's segments before it join the left phase, after it the right one, so that
        # as many as possible share the signature of the phase they join (ties: by steps)
        scores = []
        for cut in range(len(between) + 1):
            agree = sum(signatures[k] == signatures[left] for k in between[:cut])
            agree += sum(signatures[k] == signatures[right] for k in between[cut:])
            steps = sum(segments[k].steps for k in between[:cut] if signatures[k] == signatures[left])
            scores.append((agree, steps, -cut))
        cut = -max(scores)[2]
        for k in between[:cut]:
            owner[k] = pairs[left]
        for k in between[cut:]:
            owner[k] = pairs[right]
    phases: dict[int, tuple[int, int]] = {}
    for segment, phase in zip(segments, owner):
        start, stop = phases.get(phase, (segment.start, segment.stop))
        phases[phase] = (min(start, segment.start), max(stop, segment.stop))
    return phases
