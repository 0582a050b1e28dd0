"""Per phase: each axis's mode and setpoint, the learned axes and their bounds, and the stop conditions.

An axis of a phase is, in this order (every number is a median over the demos unless said otherwise):

1. **force** (FORCE, setpoint = minus the F/T reading) when it is a translational axis of a phase
   in contact that the demos push along without it following (in most steps it moves less than a
   quarter of the command), the reading above the contact threshold and against the command: a
   press on the housing;
2. **held** (POSITION, setpoint ``None``) when in most demos it moved by less than
   ``motion_tolerance`` (over the phase's body: its first and last ``trim_steps`` belong to the
   events around it) or was not commanded that far (the slot walls guiding the plug are no choice);
3. **velocity** (VELOCITY, setpoint = the command) when the demos commanded it steadily (in the median
   demo at least ``steady_share`` of its steps within ``steady_band`` of its own median), with the
   same sign in ``velocity_agreement`` of them and a robust spread across demos below
   ``velocity_spread``;
4. **position target** (POSITION, setpoint = where the demos ended) on an axis whose absolute value
   the robot knows (``known_axes``: the housing's height and its tilt), when the demos all end there
   (spread below ``target_tolerance`` and below half the spread they started with);
5. **learned** otherwise: the demos disagree (each does something else, depending on where it
   started), so a policy must choose; VELOCITY, bounds +- the largest command of the demos.

The in-plane pose of the slot (x, y, c) is never a position target: the task frame puts the slot
at 0 in simulation, but a robot knows it only up to its calibration (the paper's 2 cm offset), so
a target there would be privileged. Pose thresholds are for the known axes only, for the same reason.

A phase's stop condition is the measurement that changes most cleanly where the next phase starts,
among F/T readings (x, y, z; above or below) and poses of the known axes (above or below; only on
an axis the phase moves that way): it must stay on one side in every step of the phase in every
demo (but the last ``smooth_steps`` + 2, where the segmentation blurs the event's timing) and cross
within ``fire_window`` steps of its end in ``fire_share`` of them (in all before the next phase
ends); the threshold lies halfway, the
candidate with the widest gap (in contact-threshold or motion-tolerance units) wins, the
measurement that defines the event first (the F/T reading for a contact event, the pose for a
motion event). A phase that
only moves axes to position targets stops when they are reached. Where nothing measured marks the
end (the demonstrator simply decided), a learned phase stops by the learned termination and any
other after its median duration. Every phase also gets a time limit (``time_margin`` times its
longest demo), and phases in which demos latched stop on success.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from share_rl_envs.core.validation import AXIS_NAMES
from share_rl_envs.primitives.inference.demos import Demo
from share_rl_envs.primitives.inference.segment import BLOCKED_SHARE
from share_rl_envs.primitives.stop_conditions import (
    ForceThreshold,
    LearnedTermination,
    PoseReached,
    PoseThreshold,
    StopCondition,
    Success,
    TimeLimit,
)

UNITS = ("mm", "mm", "mm", "deg", "deg", "deg")
_TO_UNITS = np.array([1e3, 1e3, 1e3, 180 / math.pi, 180 / math.pi, 180 / math.pi])
#: Rounding of inferred numbers (SI): 0.1 mm, 0.1 mm/s, ~0.06 deg, 0.1 N.
_POSE_STEP = np.array([1e-4] * 3 + [1e-3] * 3)
FORCE_STEP = 0.1
#: Measurements at a phase's end that belong to neither side when fitting its stop condition.
GUARD = 2


@dataclass(frozen=True)
class InferenceConfig:
    """Every tolerance of the inference (SI units). The defaults describe sensing and demonstrations, not a task.

    :param known_axes: axes whose absolute pose the robot knows (height and tilt of the housing).
    :param min_contact_force: lowest contact threshold, N.
    :param noise_sigmas: contact threshold = the reset reading's median + this many robust stds (>= the floor).
    :param move_speed: the plug moves along z when faster than this, m/s.
    :param smooth_steps: window of the running mode over step labels.
    :param min_phase_steps: shortest phase, steps.
    :param force_event: smallest force step that splits a contact phase, N.
    :param min_phase_share: the consensus sequence must be shared by this share of demos (else the medoid).
    :param motion_tolerance: an axis moved in a phase when its excursion exceeds this (6 values, m and rad).
    :param target_tolerance: largest spread of end poses for a position target (6 values).
    :param min_active_share: an axis is active in a phase when it moved in at least this share of demos.
    :param steady_share: share of a demo's steps within ``steady_band`` of its median command for a steady command.
    :param steady_band: relative band around the median command.
    :param velocity_spread: largest relative spread (robust: MAD) of the demos' median commands for one velocity.
    :param velocity_agreement: share of the demos whose median command has the common sign, for one velocity.
    :param trim_steps: steps at a phase's start left out of command statistics (the demonstrator's reaction).
    :param fire_window: steps after a phase's end within which its stop condition should fire.
    :param fire_share: share of the demos in which it must fire within ``fire_window`` (all must before the
        next phase ends; firing late only lengthens the phase, firing early would cut it short).
    :param time_margin: time limit = this times the longest demo of the phase.
    :param hold_time: duration of the terminal hold after success (not in the demos: a 6-DoF episode ends at the latch), s.
    :param min_demos: fewest demonstrations accepted.
    """

    known_axes: tuple[str, ...] = ("z", "a", "b")
    min_contact_force: float = 1.0
    noise_sigmas: float = 5.0
    move_speed: float = 1e-3
    smooth_steps: int = 5
    min_phase_steps: int = 3
    force_event: float = 3.0
    min_phase_share: float = 0.5
    motion_tolerance: tuple = (0.5e-3,) * 3 + (math.radians(0.5),) * 3
    target_tolerance: tuple = (1e-3,) * 3 + (math.radians(1.5),) * 3
    min_active_share: float = 0.5
    steady_share: float = 0.6
    steady_band: float = 0.35
    velocity_spread: float = 0.3
    velocity_agreement: float = 0.8
    trim_steps: int = 1
    fire_window: int = 3
    fire_share: float = 0.8
    time_margin: float = 1.5
    hold_time: float = 0.2
    min_demos: int = 3

    def __post_init__(self) -> None:
        for axis in self.known_axes:
            if axis not in AXIS_NAMES:
                raise ValueError(f"InferenceConfig.known_axes: unknown axis {axis!r}; valid: {AXIS_NAMES}")
        for name in ("motion_tolerance", "target_tolerance"):
            if len(getattr(self, name)) != 6:
                raise ValueError(f"InferenceConfig.{name} needs 6 values (x, y, z, a, b, c)")
        if self.min_phase_steps < 1 or self.smooth_steps < 1 or self.min_demos < 1:
            raise ValueError("InferenceConfig: min_phase_steps, smooth_steps and min_demos must be >= 1")


@dataclass
class Phase:
    """One aligned phase: its signature and, per demo index, its steps ``[start, stop)``."""

    index: int
    signature: str
    spans: dict[int, tuple[int, int]]


@dataclass
class AxisFit:
    """What one axis does in one phase, and why (``note``, written into the YAML)."""

    mode: str
    setpoint: float | None
    learned: bool = False
    bound: float | None = None
    note: str = ""
    kind: str = "held"  # held | force | velocity | target | learned

    def short(self, i: int) -> str:
        """E.g. ``"z force -4.6 N"``, ``"x learned"``, ``"a target 0.1 deg"``."""
        name = AXIS_NAMES[i]
        if self.kind == "force":
            return f"{name} force {self.setpoint:+.1f} N"
        if self.kind == "velocity":
            return f"{name} velocity {_fmt(self.setpoint, i, True)}"
        if self.kind == "target":
            return f"{name} target {_fmt(self.setpoint, i)}"
        return f"{name} {self.kind}"


@dataclass
class StopFit:
    condition: StopCondition
    note: str


@dataclass
class PhaseFit:
    phase: Phase
    axes: list[AxisFit]
    stops: list[StopFit] = field(default_factory=list)
    durations: list[float] = field(default_factory=list)
    ends_episode: int = 0

    @property
    def learned_axes(self) -> list[int]:
        return [i for i, a in enumerate(self.axes) if a.learned]

    @property
    def contact(self) -> bool:
        return self.phase.signature.startswith("contact")


def _round(value: float, step: float) -> float:
    return float(np.round(value / step) * step).__round__(10)


def _fmt(value: float, i: int, rate: bool = False) -> str:
    unit = UNITS[i] + ("/s" if rate else "")
    return f"{value * _TO_UNITS[i]:.1f} {unit}"


def _spread(values: np.ndarray) -> str:
    return f"{np.min(values):+.1f}..{np.max(values):+.1f}"


# ---------------------------------------------------------------------- axes

def fit_axis(i: int, phase: Phase, demos: list[Demo], cfg: InferenceConfig, contact_threshold: float) -> AxisFit:
    """The mode and setpoint of axis ``i`` in ``phase`` (rules in the module docstring)."""
    name, tol = AXIS_NAMES[i], cfg.motion_tolerance[i]
    moved, starts, ends, medians, steady, readings, peaks, blocked = [], [], [], [], [], [], [], []
    floor = _speed_floor(i, cfg)
    for d, (start, stop) in phase.spans.items():
        demo = demos[d]
        first = start + cfg.trim_steps if stop - start > 2 * cfg.trim_steps else start
        last = stop - cfg.trim_steps if stop - start > 2 * cfg.trim_steps else stop
        pose = demo.pose[first: last + 1, i]  # the phase's body: its edges belong to the events around it
        commanded_path = float(np.sum(np.abs(demo.command[first:last, i]))) * demo.dt
        # moved by the demonstrator: a motion the contact caused (the slot walls guiding the plug) is no choice
        moved.append(float(np.max(np.abs(pose - pose[0]))) > tol and commanded_path > tol)
        starts.append(demo.pose[start, i])
        ends.append(demo.pose[stop, i])
        command = demo.command[first:last, i]
        median = float(np.median(command))
        medians.append(median)
        steady.append(float(np.mean(np.abs(command - median) <= cfg.steady_band * abs(median))) if median else 0.0)
        readings.append(float(np.median(demo.wrench[first + 1: last + 1, i])))
        peaks.append(float(np.percentile(np.abs(demo.command[start:stop, i]), 99)))
        speed = np.diff(demo.pose[first: last + 1, i]) / demo.dt
        blocked.append(float(np.mean((np.abs(command) > floor) & (np.abs(speed) < BLOCKED_SHARE * np.abs(command)))))
    n = len(moved)
    moved_share = float(np.mean(moved))
    medians, readings, starts, ends = map(np.asarray, (medians, readings, starts, ends))
    reading, command = float(np.median(readings)), float(np.median(medians))
    pushing = np.sign(command) == -np.sign(reading) and np.median(blocked) >= cfg.min_active_share
    if i < 3 and phase.signature.startswith("contact") and abs(reading) > contact_threshold and pushing:
        setpoint = _round(-reading, FORCE_STEP)
        return AxisFit("force", setpoint, kind="force", note=(
            f"{name}: force {setpoint:+.1f} N = minus the median F/T reading ({_spread(readings)} N over the demos) "
            f"while the demos pushed ({_fmt(command, i, True)}) and {name} did not follow in "
            f"{np.median(blocked):.0%} of the steps (a press)"))
    if moved_share < cfg.min_active_share:
        return AxisFit("position", None, note=(f"{name}: held (moved less than {_fmt(tol, i)}, or only as the contact "
                                                f"pushed it, in {n - sum(moved)} of {n} demos)"))
    centre = float(np.median(medians))
    sign = np.sign(centre)
    # robust: a demo or two that did something else (a slow sink instead of a push) do not decide
    cv = 1.4826 * float(np.median(np.abs(medians - centre))) / abs(centre) if centre else math.inf
    agree = float(np.mean(np.sign(medians) == sign))
    if sign and agree >= cfg.velocity_agreement and cv <= cfg.velocity_spread and np.median(steady) >= cfg.steady_share:
        setpoint = _round(float(np.median(medians)), _POSE_STEP[i])
        return AxisFit("velocity", setpoint, kind="velocity", note=(
            f"{name}: velocity {_fmt(setpoint, i, True)} = the demos' median command (per demo "
            f"{_spread(medians * _TO_UNITS[i])} {UNITS[i]}/s, held steady in {np.median(steady):.0%} of the steps)"))
    known = name in cfg.known_axes
    end_spread, start_spread = float(np.std(ends)), float(np.std(starts))
    if known and end_spread <= cfg.target_tolerance[i] and end_spread <= 0.5 * start_spread:
        setpoint = _round(float(np.median(ends)), _POSE_STEP[i])
        return AxisFit("position", setpoint, kind="target", note=(
            f"{name}: position target {_fmt(setpoint, i)} = where the demos ended (std {_fmt(end_spread, i)}; "
            f"they started with std {_fmt(start_spread, i)})"))
    bound = _round_up(float(np.max(peaks)), _POSE_STEP[i] * 10)
    why = ("a target would be privileged: the slot's in-plane pose is known only up to calibration" if not known
           else "they end apart")
    net = (ends - starts) * _TO_UNITS[i]
    return AxisFit("velocity", 0.0, learned=True, bound=bound, kind="learned", note=(
        f"{name}: learned - the demos disagree: moved in {sum(moved)} of {n}, by {_spread(net)} {UNITS[i]} "
        f"(each from where it started, std {_fmt(start_spread, i)}), at no common steady speed; {why}. "
        f"Bounds +-{_fmt(bound, i, True)} = the largest command of the demos"))


def _speed_floor(i: int, cfg: InferenceConfig) -> float:
    return cfg.move_speed if i < 3 else math.radians(1.0)


def _round_up(value: float, step: float) -> float:
    return float(math.ceil(value / step - 1e-9) * step).__round__(10)


# ---------------------------------------------------------------------- stop conditions

@dataclass
class _Candidate:
    kind: str  # force | pose
    axis: int
    direction: str  # above | below
    threshold: float
    gap: float
    score: float
    lo: float
    hi: float


def _signal(demo: Demo, kind: str, axis: int) -> np.ndarray:
    return demo.wrench[:, axis] if kind == "force" else demo.pose[:, axis]


def _boundary_candidates(fit: PhaseFit, nxt: Phase, demos: list[Demo], cfg: InferenceConfig,
                         contact_threshold: float) -> list[_Candidate]:
    pairs = [(d, start, stop) for d, (start, stop) in fit.phase.spans.items()
             if d in nxt.spans and nxt.spans[d][0] == stop]
    if not pairs:
        return []
    signals = [("force", i) for i in range(3)]
    for name in cfg.known_axes:
        signals.append(("pose", AXIS_NAMES.index(name)))
    found = []
    for kind, axis in signals:
        for direction in ("above", "below"):
            if kind == "pose" and not _moves(fit.axes[axis], direction):
                continue  # a threshold the phase itself cannot cross
            quiet, fired, later = [], [], []
            sign = 1.0 if direction == "above" else -1.0  # compare "above" on s, "below" on -s
            for d, start, stop in pairs:
                s = sign * _signal(demos[d], kind, axis)
                # the measurements after each step of the phase but the last ones (the boundary is known to a
                # step or two, and an event may show up to a smoothing window before the segments say: a
                # touch, a slip back, a touch again), the window in which it should fire, and the next phase
                inside = s[start + 1: max(start + 2, stop + 1 - GUARD - cfg.smooth_steps)]
                window = s[stop + 1 - GUARD: stop + 1 + cfg.fire_window]
                quiet.append(np.max(inside))
                fired.append(np.max(window))
                later.append(np.max(s[stop + 1 - GUARD: nxt.spans[d][1] + 1]))
            lo = max(quiet)
            hi = min(float(np.quantile(fired, 1.0 - cfg.fire_share)), min(later))
            if hi <= lo:
                continue
            gap = hi - lo
            lo, hi = sign * lo, sign * hi
            unit = contact_threshold if kind == "force" else cfg.motion_tolerance[axis]
            step = FORCE_STEP if kind == "force" else _POSE_STEP[axis]
            threshold = _round((lo + hi) / 2, step)
            if not (min(lo, hi) < threshold < max(lo, hi)):  # the rounding left the gap: keep the exact midpoint
                threshold = (lo + hi) / 2
            found.append(_Candidate(kind, axis, direction, float(threshold), float(gap), float(gap / unit),
                                    float(lo), float(hi)))
    contact_event = fit.phase.signature.split("/")[0] != nxt.signature.split("/")[0]
    return sorted(found, key=lambda c: ((c.kind == "force") != contact_event, -c.score))


def _moves(axis: AxisFit, direction: str) -> bool:
    if axis.learned:
        return True
    if axis.kind in ("velocity", "force"):
        return (axis.setpoint < 0) == (direction == "below")
    return False


def _outcome(candidate: _Candidate) -> str:
    name = AXIS_NAMES[candidate.axis]
    if candidate.kind == "force":
        return "contact" if candidate.direction == "above" else "released"
    return f"{name}_{candidate.direction}"


def fit_stops(fit: PhaseFit, nxt: Phase | None, demos: list[Demo], cfg: InferenceConfig,
              contact_threshold: float) -> str | None:
    """Fill ``fit.stops``; return the outcome that leads to the next phase (``None`` for the last phase)."""
    n = len(fit.phase.spans)
    if fit.ends_episode:
        fit.stops.append(StopFit(Success(outcome="latched"),
                                 f"latched: {fit.ends_episode} of {n} demos latched the plug in this phase"))
    outcome = None
    if nxt is not None:
        outcome = _fit_boundary(fit, nxt, demos, cfg, contact_threshold)
    limit = _round_up(cfg.time_margin * max(fit.durations), 0.1)
    fit.stops.append(StopFit(TimeLimit(limit, outcome="timeout"), (
        f"time limit {limit:.1f} s = {cfg.time_margin:g} x the longest demo here (durations "
        f"{min(fit.durations):.1f}..{max(fit.durations):.1f} s, median {np.median(fit.durations):.1f} s)")))
    return outcome


def _fit_boundary(fit: PhaseFit, nxt: Phase, demos: list[Demo], cfg: InferenceConfig, contact_threshold: float) -> str:
    active = [a for a in fit.axes if a.kind != "held"]
    if active and all(a.kind == "target" for a in active):
        errors = []
        for d, (start, stop) in fit.phase.spans.items():
            for i, a in enumerate(fit.axes):
                if a.kind == "target":
                    errors.append((i, abs(demos[d].pose[stop, i] - a.setpoint)))
        angle = max([e for i, e in errors if i >= 3], default=math.radians(0.5))
        dist = max([e for i, e in errors if i < 3], default=cfg.motion_tolerance[0])
        angle = max(_round_up(angle, 1e-3), _round_up(math.radians(0.5), 1e-3))
        dist = max(_round_up(dist, 1e-4), cfg.motion_tolerance[0])
        fit.stops.append(StopFit(PoseReached(tolerance=dist, angle_tolerance=angle, outcome="reached"), (
            f"reached: every position target within {dist * 1e3:.1f} mm / {math.degrees(angle):.1f} deg "
            f"(the largest error at the end of a demo)")))
        return "reached"
    candidates = _boundary_candidates(fit, nxt, demos, cfg, contact_threshold)
    if candidates:
        best = candidates[0]
        axis = AXIS_NAMES[best.axis]
        outcome = _outcome(best)
        if best.kind == "force":
            condition = ForceThreshold(axis=axis, threshold=best.threshold, direction=best.direction, outcome=outcome)
            unit, scale = "N", 1.0
            what = f"F/T reading {axis}"
        else:
            condition = PoseThreshold(axis=axis, value=best.threshold, direction=best.direction, outcome=outcome)
            unit, scale = UNITS[best.axis], _TO_UNITS[best.axis]
            what = f"pose {axis}"
        others = ", ".join(f"{c.kind} {AXIS_NAMES[c.axis]} {c.direction} (gap {c.score:.1f})" for c in candidates[1:3])
        fit.stops.append(StopFit(condition, (
            f"{outcome}: {what} {best.direction} {best.threshold * scale:.1f} {unit}, halfway between "
            f"{best.lo * scale:.1f} {unit} (the {'highest' if best.direction == 'above' else 'lowest'} value in "
            f"every demo's phase but its last {GUARD + cfg.smooth_steps} steps) and {best.hi * scale:.1f} {unit} (reached within {cfg.fire_window} steps of "
            f"the phase's end by {cfg.fire_share:.0%} of the demos, by all in the next phase)" + (f"; runners-up: {others}" if others else ""))))
        if fit.learned_axes:
            fit.stops[-1] = StopFit(_any_of_learned(condition, outcome), fit.stops[-1].note + (
                "; or the learned termination lambda(o) (fires only when a success classifier is attached)"))
        return outcome
    if fit.learned_axes:
        fit.stops.append(StopFit(LearnedTermination(name="success", outcome="done"), (
            "done: no measurement marks the end of this phase in the demos (the demonstrator decided), so the "
            "learned termination lambda(o) ends it: train the success classifier on the demos' phase ends")))
        return "done"
    median = _round(float(np.median(fit.durations)), 0.1) or 0.1
    fit.stops.append(StopFit(TimeLimit(median, outcome="done"), (
        f"done: no measurement marks the end of this phase in the demos, so it runs for their median "
        f"duration, {median:.1f} s")))
    return "done"


def _any_of_learned(condition: StopCondition, outcome: str) -> StopCondition:
    from share_rl_envs.primitives.stop_conditions import AnyOf

    return AnyOf((condition, LearnedTermination(name="success", outcome=outcome)))


# ---------------------------------------------------------------------- merging

def same_law(a: PhaseFit, b: PhaseFit, cfg: InferenceConfig) -> bool:
    """Two phases run the same control law: a boundary between them would restart the same primitive."""
    if a.learned_axes or b.learned_axes:
        return False
    for i, (x, y) in enumerate(zip(a.axes, b.axes)):
        if x.kind != y.kind:
            return False
        if x.kind == "velocity" and abs(x.setpoint - y.setpoint) > cfg.velocity_spread * max(abs(x.setpoint), abs(y.setpoint)):
            return False
        if x.kind == "force" and abs(x.setpoint - y.setpoint) > max(1.0, 0.25 * max(abs(x.setpoint), abs(y.setpoint))):
            return False
        if x.kind == "target" and abs(x.setpoint - y.setpoint) > cfg.target_tolerance[i]:
            return False
    return True


def merge_phases(a: Phase, b: Phase) -> Phase:
    """One phase covering both (a demo with only one of them keeps its own span)."""
    spans = dict(a.spans)
    for d, (start, stop) in b.spans.items():
        if d in spans:
            spans[d] = (min(spans[d][0], start), max(spans[d][1], stop))
        else:
            spans[d] = (start, stop)
    return Phase(a.index, f"{a.signature} + {b.signature}", spans)
