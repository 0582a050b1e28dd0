"""From demonstrations to a validated MP-Net: segment, align, fit, assemble, explain."""

from __future__ import annotations

import os
import secrets
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from share_rl_envs.core.validation import AXIS_NAMES
from share_rl_envs.primitives.inference import segment as seg
from share_rl_envs.primitives.inference.demos import Demo, InferenceError
from share_rl_envs.primitives.inference.fit import (
    _POSE_STEP,
    _TO_UNITS,
    UNITS,
    AxisFit,
    InferenceConfig,
    Phase,
    PhaseFit,
    StopFit,
    _round,
    fit_axis,
    fit_stops,
    merge_phases,
    same_law,
)
from share_rl_envs.primitives.net import MPNet
from share_rl_envs.primitives.primitive import ActionSpec, Primitive
from share_rl_envs.primitives.stop_conditions import PoseReached, TimeLimit

RESET, HOLD, RETRACT = "P0_reset", "hold", "retract"


@dataclass
class InferenceResult:
    """An inferred net with what it was inferred from.

    :param net: the validated MP-Net.
    :param yaml: the net as commented YAML (loads with :meth:`MPNet.from_yaml`).
    :param summary: one line describing the net.
    :param phases: the per-phase fits (modes, setpoints, stop conditions and their notes).
    :param notes: what the inference left out or doubts (dropped demos, ...).
    :param contact_threshold: the F/T z reading above which a step counted as contact, N.
    """

    net: MPNet
    yaml: str
    summary: str
    phases: list[PhaseFit]
    notes: list[str] = field(default_factory=list)
    contact_threshold: float = 0.0

    def write(self, path: str | Path) -> Path:
        """Write the YAML to ``path`` (parent folders are made) atomically: a partial file never appears.

        :param path: the file; replaced if it exists.
        """
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        # beside the target (same filesystem: the rename is atomic); open() keeps the umask's permissions
        tmp = path.with_name(f".{path.name}.{os.getpid()}.{secrets.token_hex(4)}.tmp")
        try:
            with open(tmp, "x") as f:
                f.write(self.yaml)
            os.replace(tmp, path)
        except BaseException:
            tmp.unlink(missing_ok=True)
            raise
        return path

    @property
    def learned_phase(self) -> PhaseFit | None:
        return next((p for p in self.phases if p.learned_axes), None)


def _check_demos(demos: list[Demo], cfg: InferenceConfig, notes: list[str]) -> list[Demo]:
    hint = ("record some with share_rl_envs.primitives.inference.record_demos(env_id('handd', '6DoF'), 20) "
            "or `share-rl infer-net --demos 20 --connector handd --out net.yaml`")
    if demos is None or len(demos) == 0:
        raise InferenceError(f"no demonstrations given: the inference needs at least {cfg.min_demos} successful 6-DoF "
                             f"demonstrations; {hint}")
    demos = list(demos)
    for i, demo in enumerate(demos):
        if not isinstance(demo, Demo):
            raise InferenceError(f"demonstration {i} is a {type(demo).__name__}, not a Demo: convert recorded episodes "
                                 "with demos_from_episodes(episodes, env) or demos_from_dataset(id, root)")
        if demo.steps < cfg.min_phase_steps:
            raise InferenceError(f"demonstration {i} (seed {demo.seed}) has only {demo.steps} steps; it cannot hold "
                                 "a phase. Drop it or record complete insertions")
    good = [d for d in demos if d.success]
    if len(good) < len(demos):
        notes.append(f"left out {len(demos) - len(good)} demonstrations that did not latch the plug "
                     f"(seeds {[d.seed for d in demos if not d.success]})")
    if not good:
        raise InferenceError(f"none of the {len(demos)} demonstrations latched the plug: the net's last primitive ends "
                             "on success, so the inference needs successful demonstrations; record ones that insert "
                             "the plug (record_demos keeps only successful ones)")
    if len(good) < cfg.min_demos:
        raise InferenceError(f"only {len(good)} successful demonstrations; the inference needs at least "
                             f"{cfg.min_demos} to tell what they agree on; {hint}")
    return good


def _check_contact(demos: list[Demo], threshold: float, notes: list[str]) -> list[Demo]:
    touching = [d for d in demos if np.any(d.wrench[1:, seg.Z] > threshold)]
    if not touching:
        peak = max(float(np.max(d.wrench[:, seg.Z])) for d in demos)
        raise InferenceError(
            f"none of the {len(demos)} demonstrations touches anything: the F/T reading along z never exceeds the "
            f"contact threshold {threshold:.2f} N (highest reading {peak:.2f} N). The inference segments at contact "
            "events; record demonstrations that press the plug onto the housing and into the slot (e.g. the 'person' "
            "demonstrator), check that the F/T reading is in the demos (observation 'wrench'), or lower "
            "InferenceConfig.min_contact_force if your sensor reads less")
    if len(touching) < len(demos):
        notes.append(f"left out {len(demos) - len(touching)} demonstrations without any contact reading")
    return touching


def _phases(demos: list[Demo], threshold: float, cfg: InferenceConfig) -> tuple[list[Phase], list[list[str]]]:
    segments = [seg.segment_demo(d, threshold, cfg.move_speed, cfg.smooth_steps, cfg.min_phase_steps,
                                 cfg.force_event) for d in demos]
    sequences = [[s.signature for s in segs] for segs in segments]
    reference = seg.consensus(sequences, cfg.min_phase_share)
    spans: list[dict[int, tuple[int, int]]] = [{} for _ in reference]
    for d, segs in enumerate(segments):
        for k, span in seg.align(segs, reference).items():
            spans[k][d] = span
    return [Phase(k, sig, spans[k]) for k, sig in enumerate(reference)], sequences


def _fit_phase(phase: Phase, demos: list[Demo], cfg: InferenceConfig, threshold: float) -> PhaseFit:
    axes = [fit_axis(i, phase, demos, cfg, threshold) for i in range(6)]
    durations = [(stop - start) * demos[d].dt for d, (start, stop) in phase.spans.items()]
    ends = sum(1 for d, (_, stop) in phase.spans.items() if stop == demos[d].steps and demos[d].success)
    return PhaseFit(phase, axes, durations=durations, ends_episode=ends)


def _contiguous(a: Phase, b: Phase) -> bool:
    """In every demo that has both, ``b`` starts where ``a`` stops."""
    return all(b.spans[d][0] == stop for d, (_, stop) in a.spans.items() if d in b.spans)


def _unify_learned(fits: list[PhaseFit], notes: list[str]) -> ActionSpec | None:
    """One action spec for every learned phase (an env has one action space): the union of their axes."""
    learned = [f for f in fits if f.learned_axes]
    if not learned:
        return None
    axes = sorted({i for f in learned for i in f.learned_axes})
    bounds = {i: max(f.axes[i].bound for f in learned if f.axes[i].learned) for i in axes}
    if len(learned) > 1:
        notes.append(f"{len(learned)} phases have learned axes; they share one action spec "
                     f"({', '.join(AXIS_NAMES[i] for i in axes)}), the union of theirs")
    for f in learned:
        for i in axes:
            if not f.axes[i].learned:
                f.axes[i] = AxisFit("velocity", 0.0, True, bounds[i], kind="learned", note=(
                    f"{AXIS_NAMES[i]}: learned here only because another phase learns it (one env, one action "
                    f"space); the demos {f.axes[i].note.split(': ', 1)[-1]}"))
            f.axes[i].bound = bounds[i]
    return ActionSpec(tuple(AXIS_NAMES[i] for i in axes), tuple(-bounds[i] for i in axes),
                      tuple(bounds[i] for i in axes))


def _role(fit: PhaseFit, earlier_contact: bool) -> str:
    z = fit.axes[seg.Z]
    active = [a for a in fit.axes if a.kind != "held"]
    if fit.learned_axes:
        return "search"
    if active and all(a.kind == "target" for a in active):
        return "align"
    if z.kind == "velocity" and z.setpoint < 0:
        return "push" if earlier_contact else "approach"
    if z.kind == "force":
        return "press"
    return "move"


def infer_net(demos: list[Demo], config: InferenceConfig | None = None, name: str = "inferred",
              source: str = "") -> InferenceResult:
    """Infer an MP-Net from 6-DoF demonstrations (see ``docs/mpnet_inference.md``).

    :param demos: successful demonstrations (:func:`record_demos`, :func:`demos_from_episodes`, ...).
    :param config: tolerances (:class:`InferenceConfig`).
    :param name: the net's name.
    :param source: a line saying where the demos come from (written into the YAML).
    :raises InferenceError: no, too few, failed or contact-free demonstrations (the message says what to do).
    """
    cfg = config or InferenceConfig()
    notes: list[str] = []
    demos = _check_demos(demos, cfg, notes)
    threshold, noise_centre, noise_std = seg.contact_threshold(demos, cfg.min_contact_force, cfg.noise_sigmas)
    demos = _check_contact(demos, threshold, notes)
    phases, sequences = _phases(demos, threshold, cfg)
    shared = sum(tuple(s) == tuple(p.signature for p in phases) for s in sequences)
    fits = [_fit_phase(p, demos, cfg, threshold) for p in phases]
    k = 0
    while k + 1 < len(fits):  # an event that does not change the control law starts no new primitive
        if same_law(fits[k], fits[k + 1], cfg) and _contiguous(fits[k].phase, fits[k + 1].phase):
            fits[k: k + 2] = [_fit_phase(merge_phases(fits[k].phase, fits[k + 1].phase), demos, cfg, threshold)]
            notes.append(f"merged phases {fits[k].phase.signature}: the same control law on both sides of the event")
        else:
            k += 1
    phases = [f.phase for f in fits]
    if not fits[-1].ends_episode:
        fits[-1].ends_episode = 1  # the last phase always ends on success
    spec = _unify_learned(fits, notes)
    names, earlier_contact = [], False
    for k, f in enumerate(fits, start=1):
        names.append(f"P{k}_{_role(f, earlier_contact)}")
        earlier_contact = earlier_contact or f.contact
    transitions: dict[str, dict[str, str]] = {}
    primitives = [_reset_primitive(demos)]
    transitions[RESET] = {"reached": names[0], "timeout": names[0]}
    for k, f in enumerate(fits):
        nxt = phases[k + 1] if k + 1 < len(phases) else None
        outcome = fit_stops(f, nxt, demos, cfg, threshold)
        if any(isinstance(s.condition, TimeLimit) and s.condition.outcome == "done" for s in f.stops):
            f.stops = [s for s in f.stops if not (isinstance(s.condition, TimeLimit) and s.condition.outcome == "timeout")]
        edges = {}
        for stop in f.stops:
            for o in stop.condition.outcomes():
                edges[o] = {"latched": HOLD, "timeout": RETRACT}.get(o, names[k + 1] if nxt is not None else RETRACT)
        if outcome is not None:
            edges[outcome] = names[k + 1]
        transitions[names[k]] = edges
        primitives.append(_phase_primitive(names[k], f, spec))
    primitives += [_hold_primitive(cfg), _retract_primitive(demos)]
    net = MPNet({p.name: p for p in primitives}, transitions, start=names[0], terminal=(HOLD, RETRACT),
                reset=RESET, name=name)
    header = _header(demos, source, threshold, noise_centre, noise_std, cfg, phases, sequences, shared, notes)
    from share_rl_envs.primitives.inference.writer import net_yaml

    text = net_yaml(net, header, _comments(fits, names, demos))
    return InferenceResult(net, text, summary_line(net, fits, names, len(demos)), fits, notes, threshold)


# ---------------------------------------------------------------------- primitives

def _phase_primitive(name: str, fit: PhaseFit, spec: ActionSpec | None) -> Primitive:
    modes = tuple(a.mode for a in fit.axes)
    setpoint = tuple(a.setpoint for a in fit.axes)
    action = spec if fit.learned_axes else None
    n = len(fit.phase.spans)
    description = (f"{fit.phase.signature} in {n} demos, {min(fit.durations):.1f}..{max(fit.durations):.1f} s: "
                   + ", ".join(a.short(i) for i, a in enumerate(fit.axes) if a.kind != "held"))
    return Primitive(name=name, modes=modes, setpoint=setpoint, stop=tuple(s.condition for s in fit.stops),
                     action=action, description=description)


def _reset_primitive(demos: list[Demo]) -> Primitive:
    starts = np.array([d.pose[0] for d in demos])
    mean = [_round(float(v), s) for v, s in zip(starts.mean(axis=0), _POSE_STEP)]
    std = [_round(float(v), s) for v, s in zip(starts.std(axis=0), _POSE_STEP)]
    return Primitive(
        name=RESET, modes=("position",) * 6, setpoint=tuple(mean), setpoint_std=tuple(std),
        stop=(PoseReached(tolerance=1e-3, angle_tolerance=0.0175, outcome="reached"),
              TimeLimit(4.0, outcome="timeout")),
        description="reset: the demos' start poses, mean and std per axis (tolerances and time limit not inferred)")


def _hold_primitive(cfg: InferenceConfig) -> Primitive:
    return Primitive(name=HOLD, modes=("position",) * 6, setpoint=(None,) * 6,
                     stop=(TimeLimit(cfg.hold_time, outcome="done"),),
                     description="hold the latched plug (terminal; not in the demos: a 6-DoF episode ends at the latch)")


def _retract_primitive(demos: list[Demo]) -> Primitive:
    z = _round(float(np.median([d.pose[0, seg.Z] for d in demos])), 1e-4)
    return Primitive(name=RETRACT, modes=("position",) * 6, setpoint=(None, None, z, None, None, None),
                     stop=(PoseReached(tolerance=5e-4, angle_tolerance=0.0087, outcome="done"),
                           TimeLimit(3.0, outcome="timeout")),
                     description="retract to the demos' start height after a failure (terminal; not in the demos)")


# ---------------------------------------------------------------------- explanations

def _header(demos, source, threshold, centre, std, cfg, phases, sequences, shared, notes) -> list[str]:
    lines = [
        "MP-Net inferred from demonstrations by share_rl_envs.primitives.inference (docs/mpnet_inference.md).",
        (f"Source: {source or 'demonstrations given in memory'}; {len(demos)} successful demos used, "
         f"pose from {sorted({d.pose_source for d in demos})}."),
        ("Units are SI (m, rad, m/s, rad/s, N, s); the comments give mm and deg. Edit any number: "
         "MPNet.from_yaml validates the result."),
        (f"Contact: F/T z reading above {threshold:.2f} N (reset reading {centre:+.2f} N + {cfg.noise_sigmas:g} x "
         f"{std:.2f} N robust std, at least {cfg.min_contact_force:g} N), or a commanded descent that does not happen."),
        "Phases (aligned signatures, demos having each): " + " -> ".join(
            f"{p.signature} ({len(p.spans)})" for p in phases),
        (f"Signature sequences of the demos: {len({tuple(s) for s in sequences})} distinct; the consensus is "
         f"shared by {shared} of {len(sequences)}, the others are aligned to it."),
        "Not inferred (edit freely): the reset's tolerances and time limit, the terminal hold and retract.",
    ]
    return lines + [f"Note: {n}" for n in notes]


def _comments(fits: list[PhaseFit], names: list[str], demos: list[Demo]) -> dict[str, list[str]]:
    out: dict[str, list[str]] = {}
    for name, fit in zip(names, fits):
        lines = [(f"{name}: {fit.phase.signature}, in {len(fit.phase.spans)} of {len(demos)} demos, "
                  f"{min(fit.durations):.1f}..{max(fit.durations):.1f} s")]
        lines += ["  " + a.note for a in fit.axes]
        lines += ["  stop " + s.note for s in fit.stops]
        out[name] = lines
    starts = np.array([d.pose[0] for d in demos])
    out[RESET] = [f"{RESET}: the demos' start poses, " + ", ".join(
        f"{AXIS_NAMES[i]} {starts[:, i].mean() * _TO_UNITS[i]:+.1f} +- {starts[:, i].std() * _TO_UNITS[i]:.1f} "
        f"{UNITS[i]}" for i in range(6))]
    out[HOLD] = [f"{HOLD}: not in the demos (their episodes end when the plug latches); holds the pose for a moment"]
    out[RETRACT] = [f"{RETRACT}: not in the demos; the failure path back to the start height"]
    return out


def summary_line(net: MPNet, fits: list[PhaseFit], names: list[str], n_demos: int) -> str:
    """One line: each phase with its non-held axes and its stop, e.g. ``P2_approach[z v-10.0mm/s | contact F z>2.0N]``."""
    parts = []
    for name, fit in zip(names, fits):
        axes = []
        learned = [AXIS_NAMES[i] for i in fit.learned_axes]
        if learned:
            axes.append("learn " + ",".join(learned))
        for i, a in enumerate(fit.axes):
            if a.learned or a.kind == "held":
                continue
            if a.kind == "force":
                axes.append(f"{AXIS_NAMES[i]} F{a.setpoint:+.1f}N")
            elif a.kind == "velocity":
                axes.append(f"{AXIS_NAMES[i]} v{a.setpoint * _TO_UNITS[i]:+.1f}{UNITS[i]}/s")
            else:
                axes.append(f"{AXIS_NAMES[i]}->{a.setpoint * _TO_UNITS[i]:.1f}{UNITS[i]}")
        stops = [_short(s) for s in fit.stops if s.condition.outcome != "timeout"]
        parts.append(f"{name}[{'; '.join(axes)} | {' or '.join(stops)}]")
    return f"{net.name} ({n_demos} demos): " + " -> ".join(parts)


def _short(stop: StopFit) -> str:
    c = stop.condition
    kind = c.to_dict()["type"]
    if kind == "any_of":
        return "/".join(_short(StopFit(m, "")) for m in c.conditions)
    if kind == "force_threshold":
        return f"F{c.axis}{'>' if c.direction == 'above' else '<'}{c.threshold:.1f}N"
    if kind == "pose_threshold":
        i = AXIS_NAMES.index(c.axis)
        return f"{c.axis}{'>' if c.direction == 'above' else '<'}{c.value * _TO_UNITS[i]:.1f}{UNITS[i]}"
    if kind == "time_limit":
        return f"{c.seconds:.1f}s"
    return {"success": "latched", "learned": "lambda(o)", "pose_reached": "reached"}.get(kind, kind)


__all__ = ["InferenceResult", "infer_net", "summary_line"]
