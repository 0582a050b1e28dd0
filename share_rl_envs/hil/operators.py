"""Operators: who may take over. A scripted, seeded "human" with privileged state, and the protocol devices follow."""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from share_rl_envs.tasks.insertion_env import WORKSPACE_HALF_XY, WORKSPACE_MAX_Z
from share_rl_envs.tasks.oracles import guide_for

MODES = ("expert", "corrective")


class Operator(Protocol):
    """What an :class:`~share_rl_envs.hil.InterventionWrapper` talks to."""

    def reset(self, env, seed: int | None = None) -> None:
        """A new episode starts in ``env``."""

    def act(self, env, obs, policy_action: np.ndarray) -> np.ndarray | None:
        """A task-space velocity command (6 values, m/s and rad/s) to execute instead, or ``None``."""


@dataclass(frozen=True)
class HumanPersona:
    """How the scripted operator behaves like a person at a SpaceMouse (paper, "Experiments").

    :param one_axis_at_a_time: move only the axis with the largest (normalised) error, as
        SpaceMouse users do; longer demos.
    :param switch_tolerance: error below which an axis counts as done, in mm (x, y, z) and
        degrees (a, b, c); once every axis is done, all are corrected together.
    :param reaction_delay_steps: commands reach the robot this many control steps late.
    :param noise: relative Gaussian noise on the command.
    :param pause_prob: per-step chance to start a pause (hand off the device).
    :param pause_steps: length of a pause.
    :param mistake_prob: per-step chance to push the wrong way for a few steps.
    :param mistake_steps: length of a mistake.
    """

    one_axis_at_a_time: bool = True
    switch_tolerance: float = 0.1
    reaction_delay_steps: int = 1
    noise: float = 0.1
    pause_prob: float = 0.02
    pause_steps: int = 3
    mistake_prob: float = 0.01
    mistake_steps: int = 2

    @classmethod
    def ideal(cls) -> HumanPersona:
        """No human traits: all axes at once, no delay, noise, pauses or mistakes."""
        return cls(False, 0.1, 0, 0.0, 0.0, 0, 0.0, 0)


#: Normalisation of errors when picking "the" axis to move (m for x, y, z; rad for a, b, c).
AXIS_SCALE = np.array([1e-3, 1e-3, 1e-3, np.radians(1.0), np.radians(1.0), np.radians(1.0)])


class HumanTraits:
    """A persona's pauses, mistakes, command noise and reaction delay, applied to one command per step.

    Every scripted human here (:class:`ScriptedOperator`, the inference's ``SpaceMousePerson``) passes what it
    means to do through this; it owns the randomness and the state these traits need (the commands still on
    their way, the steps left of a pause or a mistake). Which axes to move (``one_axis_at_a_time``) is the
    caller's part.

    :param persona: the traits (:class:`HumanPersona`).
    :param seed: seed of the randomness (pauses, mistakes, noise).
    """

    def __init__(self, persona: HumanPersona, seed: int | None = None) -> None:
        self.persona = persona
        self._rng = np.random.default_rng(seed)
        self.reset()

    def reset(self, seed: int | None = None) -> None:
        """A new episode: no command on its way, no pause or mistake under way; re-seeded if ``seed`` is given.

        :param seed: new seed of the randomness, or ``None`` to go on with the current stream.
        """
        if seed is not None:
            self._rng = np.random.default_rng(seed)
        self._delay: deque = deque()
        self._pause = self._mistake = 0

    def drop_pending(self) -> None:
        """Forget the commands still on their way (someone who has just taken over has sent none yet)."""
        self._delay.clear()

    def __call__(self, target: np.ndarray) -> np.ndarray:
        """The command that reaches the robot this step while the person means ``target``.

        A pause (zero command) or a mistake (the opposite command) may start or go on, relative Gaussian
        noise is added, and the result arrives ``reaction_delay_steps`` steps late (zeros until then).

        :param target: the intended task-space velocity command (6 values, m/s and rad/s).
        """
        p = self.persona
        if self._pause > 0:
            self._pause -= 1
            target = np.zeros(6)
        elif self._rng.random() < p.pause_prob:
            self._pause = p.pause_steps
        if self._mistake > 0:
            self._mistake -= 1
            target = -target
        elif self._rng.random() < p.mistake_prob:
            self._mistake = p.mistake_steps
        target = target * (1.0 + p.noise * self._rng.normal(size=6))
        self._delay.append(target)
        if len(self._delay) <= p.reaction_delay_steps:
            return np.zeros(6)
        return self._delay.popleft()


#: The corrective operator's published behaviours, oldest first: number -> what changed. A training run
#: records the number it was corrected by (``share_rl.harness.train.run_inputs``), so runs under different
#: operators are told apart and a checkpoint is not resumed under another one.
CORRECTIVE_OPERATOR_VERSIONS = {
    1: "the operator until 2026-12-15 (its earlier changes were not versioned): the drift window reached back "
       "across a correction, so the drift that had led to a correction could trigger the next one after the hand-back",
    2: "the drift window starts again at a hand-back (only drift since then counts)",
}
CORRECTIVE_OPERATOR_VERSION = max(CORRECTIVE_OPERATOR_VERSIONS)
#: What a run recorded before operator versions existed was corrected by: version 1 or an older,
#: unnumbered operator (a record or checkpoint without the field).
UNVERSIONED_OPERATOR = "unversioned"
#: The :class:`ScriptedOperator` keywords that give each version's behaviour (empty for the newest).
CORRECTIVE_OPERATOR_KWARGS = {1: {"drift_restarts_at_handback": False}, 2: {}}

#: Why a corrective operator takes over (see :class:`ScriptedOperator`).
TRIGGERS = ("drift", "workspace", "jam", "no_progress", "hover")
#: Steps over which the operator judges how fast the plug moves (0.2 s; one step is too short to tell a
#: contact bounce from a motion).
_MOTION_STEPS = 2


@dataclass(frozen=True)
class _Seen:
    """What the watching operator remembers of one step the policy drove.

    :param error: alignment error, m: the plug centre's distance from the slot axis plus the sideways
        stand-off its orientation error (the learned rotation axes) causes at the plug's ends.
    :param own_error: the same, but counting only changes the policy made (steps the operator drove
        are left out), m: what the policy has achieved by itself.
    :param own_depth: depth below the slot's top face, m, counted the same way.
    :param contact: the plug presses on something (vertical F/T reading above ``contact_force``).
    """

    error: float
    own_error: float
    own_depth: float
    contact: bool


class ScriptedOperator:
    """A reproducible stand-in for the paper's human, reading the true sim state.

    ``mode="expert"`` drives every step (demonstrations, the Human row of Table 1).

    ``mode="corrective"`` is a person watching the policy with a hand on the SpaceMouse: it lets
    the policy work, takes over only when the policy *fails*, corrects briefly and hands back.
    It never takes over because the policy is slower than it would be itself. Step counts are
    policy steps at the env's 10 Hz (10 steps = 1 s).

    What it watches, every step the policy drives: the *alignment error* (lateral distance of the
    plug centre from the slot axis, plus the learned orientation errors - c in AMP envs, a, b, c in
    6-DoF envs - times half the plug's length, i.e. how far the plug's ends stand off), the depth
    into the slot and whether the plug presses on something. Triggers, first match wins:

    ============  ============================================================================
    trigger       condition (defaults)
    ============  ============================================================================
    workspace     the plug, moving on for ``workspace_lookahead_steps`` (5 = 0.5 s) at its
                  speed over the last 0.2 s, would be within ``workspace_margin`` (5 mm) of the
                  workspace boundary (``WORKSPACE_HALF_XY``, ``WORKSPACE_MAX_Z``); fires during a
                  cooldown too: a person grabs a robot about to run into its limits
    drift         the alignment error has grown by more than ``drift_threshold`` (3 mm) above
                  its smallest value of the last ``drift_steps`` (10 = 1 s): visibly moving away
    jam           over the last ``jam_steps`` (20 = 2 s) the plug pressed on something on at
                  least half the steps (vertical force above ``contact_force``, 0.5 N) and made
                  no progress (below)
    no_progress   no progress over the last ``no_progress_steps`` (30 = 3 s), in contact or not
    hover         (6-DoF envs only, where the policy commands z) the plug, in free space, has
                  not gone ``depth_progress`` deeper over the last ``hover_steps`` (15 = 1.5 s):
                  a robot that should insert and stays up is seen at a glance; in the AMP envs
                  the MP-Net pushes z, so this cannot happen there
    ============  ============================================================================

    *Progress* over a window: the plug went ``depth_progress`` (0.5 mm) deeper, or the alignment
    error shrank by ``progress_fraction`` (25 %) of its value at the window start, clipped to
    [``min_progress``, ``max_progress``] (0.2 mm, 1 mm). Any steady convergence passes: an error
    that decays with a time constant under ~7 s (2 s window) or ~10 s (3 s window), or closes at
    0.5 mm/s or more from far away. A plug wiggling in place or resting does not.

    The windows judge the policy on what it did itself: steps the operator drove are left out of
    them (the progress a correction made is not the policy's), the steps before and after a
    correction are joined. So a policy that still does nothing after a hand-back is taken over
    again as soon as the cooldown allows, while one that moves on from the corrected pose (in AMP
    envs the plug then slides into the slot: progress) is left alone. The drift window alone starts
    again at a hand-back: the drift that led to a correction was acted on, and a policy that drives
    well from the corrected pose is not taken over again for it. A trigger is acted on
    ``reaction_steps`` (2 = 0.2 s) later - the policy keeps driving meanwhile - and the persona's
    ``reaction_delay_steps`` (1) then delays its commands, so the first correcting command reaches
    the robot ~0.3 s after the failure shows.

    A correction (commands from the persona, as in expert mode) lasts at least
    ``min_correction_steps`` (3) and ends once the plug is re-aligned at the slot mouth - lateral
    error below ``handback_lateral`` (0.3 mm), |c| below ``handback_yaw`` (0.5 deg) and the tip
    ``handback_depth`` (1 mm) into the slot - or after ``max_correction_steps`` (20 = 2 s),
    whichever comes first. In AMP envs MP-Net pushes z, so the policy finishes the insertion from
    there. After a hand-back the operator waits ``cooldown_steps`` (5 = 0.5 s) before it may take
    over again (except for ``workspace``).

    Why these defaults (a person watching, not a fit to any curve): 0.2-0.3 s is a simple visual
    reaction time of someone already watching. 3 mm is a tenth of the plug's length, plainly
    visible, and more than the wander of a policy that is nearly right (its noise moves the plug
    ~1 mm) but covered in 0.15 s at the top speed of 20 mm/s. The workspace look-ahead of 0.5 s
    covers the reaction time at that speed (10 mm). A plug pressed down and not moving is seen at
    a glance, but a policy may pause to feel its way: 2 s of patience; a trend ("is it getting
    there?") takes longer to judge than a standstill: 3 s, a third of the 9 s horizon. Changes
    below 0.2 mm (the slot's clearance) are not progress one could see; 25 % in 2 s separates a
    slow policy from a stuck one. The hand-back is the visible sign that the correction worked: the plug drops into
    the 1 mm chamfer (0.3 mm is inside it; the HanDD slot admits ~0.7 deg of yaw). 2 s keeps
    corrections short and targeted; 0.3 s is the shortest button press; 0.5 s is the time to see
    what the policy does with the plug after letting go.

    Where the policy also commands z (6-DoF envs, ``2 in action_spec.indices``) a correction runs
    to the end of the episode: nothing pushes the plug into the slot and through the latch after
    a hand-back but the policy that just failed (a do-nothing policy, handed back an aligned plug,
    hovers until the time runs out and HIL-SERL's online data held no success), so the person
    finishes that insertion. The triggers are the same, so a 6-DoF policy that keeps making
    progress is still left alone.

    ``trigger_counts`` (over the operator's life) and ``corrections`` (this episode: trigger, first
    step, length, how it ended: ``"aligned"``, ``"max_steps"`` or ``None`` while it runs) record
    what it did.

    :param mode: ``"expert"`` or ``"corrective"``.
    :param persona: human traits (:class:`HumanPersona`), used for every command it gives.
    :param seed: seed of the operator's own randomness (noise, pauses, mistakes).
    :param reaction_steps: steps between a trigger and the takeover.
    :param drift_steps: window of the drift trigger, steps.
    :param drift_threshold: growth of the alignment error over that window that counts as drifting, m.
    :param workspace_margin: distance to the workspace boundary at which the operator grabs the robot, m.
    :param workspace_lookahead_steps: how far ahead, in steps, the plug's position is extrapolated.
    :param jam_steps: window of the jam trigger (in contact, no progress), steps.
    :param no_progress_steps: window of the no-progress trigger, steps.
    :param hover_steps: window of the hover trigger (6-DoF envs: not descending in free space), steps.
    :param progress_fraction: share of the alignment error that must close over a window to count as progress.
    :param min_progress: smallest closing that counts as progress, m (below it a change is not visible).
    :param max_progress: closing that always counts as progress, m (far from the slot).
    :param depth_progress: going this much deeper over a window counts as progress, m.
    :param contact_force: vertical F/T reading (noise-free) above which the plug presses on something, N.
    :param handback_lateral: lateral error below which a correction may end, m.
    :param handback_yaw: |c| below which a correction may end, rad.
    :param handback_depth: how far the plug tip must have dropped below the slot's top face before a
        correction may end, m (the person sees it go in).
    :param min_correction_steps: shortest correction, steps.
    :param max_correction_steps: longest correction in AMP envs, steps.
    :param cooldown_steps: steps after a hand-back before the operator may take over again.
    :param drift_restarts_at_handback: the drift window starts again at a hand-back (``False``: it reaches
        back across the correction, version 1's behaviour; see :data:`CORRECTIVE_OPERATOR_VERSIONS`).
    """

    def __init__(self, mode: str = "expert", persona: HumanPersona | None = None, seed: int | None = None, *,
                 reaction_steps: int = 2, drift_steps: int = 10, drift_threshold: float = 3e-3,
                 workspace_margin: float = 5e-3, workspace_lookahead_steps: int = 5, jam_steps: int = 20,
                 no_progress_steps: int = 30, hover_steps: int = 15, progress_fraction: float = 0.25, min_progress: float = 0.2e-3,
                 max_progress: float = 1e-3, depth_progress: float = 0.5e-3, contact_force: float = 0.5,
                 handback_lateral: float = 0.3e-3, handback_yaw: float = np.radians(0.5), handback_depth: float = 1e-3,
                 min_correction_steps: int = 3, max_correction_steps: int = 20, cooldown_steps: int = 5,
                 drift_restarts_at_handback: bool = True) -> None:
        if mode not in MODES:
            raise ValueError(f"unknown operator mode {mode!r}; valid: {MODES}")
        self.mode = mode
        self.persona = persona or HumanPersona()
        self.reaction_steps, self.drift_steps = int(reaction_steps), int(drift_steps)
        self.drift_threshold = float(drift_threshold)
        self.workspace_margin, self.workspace_lookahead_steps = float(workspace_margin), int(workspace_lookahead_steps)
        self.jam_steps, self.no_progress_steps = int(jam_steps), int(no_progress_steps)
        self.hover_steps = int(hover_steps)
        self.progress_fraction, self.min_progress = float(progress_fraction), float(min_progress)
        self.max_progress, self.depth_progress = float(max_progress), float(depth_progress)
        self.contact_force = float(contact_force)
        self.handback_lateral, self.handback_yaw = float(handback_lateral), float(handback_yaw)
        self.handback_depth = float(handback_depth)
        self.min_correction_steps, self.max_correction_steps = int(min_correction_steps), int(max_correction_steps)
        self.cooldown_steps = int(cooldown_steps)
        self.drift_restarts_at_handback = bool(drift_restarts_at_handback)
        self.trigger_counts: dict[str, int] = dict.fromkeys(TRIGGERS, 0)
        self._human = HumanTraits(self.persona, seed)
        self.reset(None)

    def reset(self, env, seed: int | None = None) -> None:
        self._human.reset(seed)
        self._guide = guide_for(env) if env is not None else None
        self._axis: int | None = None
        self._step = 0
        self._cooldown = 0
        self._pending: tuple[str, int] | None = None  # (trigger, steps until the takeover)
        self._correction: dict | None = None
        self._seen: deque = deque(maxlen=max(self.drift_steps, self.jam_steps, self.no_progress_steps,
                                             self.hover_steps) + 1)
        self._last_error = self._last_depth = 0.0
        self._since_handback = 0  # samples in ``_seen`` since the last hand-back (all of them before the first)
        self._positions: deque = deque(maxlen=_MOTION_STEPS + 1)
        self._operator_drove = False
        self.corrections: list[dict] = []

    # ------------------------------------------------------------------ what it watches

    def _remember(self, env) -> None:
        """Add the current step to the memory; the steps the operator drove are not the policy's doing."""
        u = env.unwrapped
        pose = u.sim.tcp_pose6()
        rotation_axes = [i for i in u.action_spec.indices if i >= 3]
        lever = u.connector.size_x / 2
        error = float(np.hypot(pose[0], pose[1]) + lever * np.sum(np.abs(pose[rotation_axes])))
        depth = -float(pose[2])
        contact = bool(u.sim.contact_wrench()[2] > self.contact_force)
        last = self._seen[-1] if self._seen else None
        if last is None:
            own_error, own_depth = error, depth
        elif self._operator_drove:
            own_error, own_depth = last.own_error, last.own_depth
        else:
            own_error = last.own_error + error - self._last_error
            own_depth = last.own_depth + depth - self._last_depth
        self._since_handback = 1 if self._operator_drove else self._since_handback + 1
        self._last_error, self._last_depth, self._operator_drove = error, depth, False
        self._seen.append(_Seen(error, own_error, own_depth, contact))

    def _progressed(self, old: _Seen, new: _Seen) -> bool:
        needed = min(max(self.progress_fraction * old.error, self.min_progress), self.max_progress)
        return old.own_error - new.own_error >= needed or new.own_depth - old.own_depth >= self.depth_progress

    def _window(self, steps: int) -> list[_Seen] | None:
        """The last ``steps + 1`` samples (a window ``steps`` long), or ``None`` while fewer were seen."""
        if len(self._seen) <= steps:
            return None
        return list(self._seen)[-steps - 1:]

    def _leaving_workspace(self) -> bool:
        """The plug, moving on as over the last steps, would be within the margin of the workspace's edge."""
        if len(self._positions) < 2:
            return False
        positions = list(self._positions)
        velocity = (positions[-1] - positions[0]) / (len(positions) - 1)  # per step, seen over 0.2 s
        ahead = positions[-1] + velocity * self.workspace_lookahead_steps
        limit_xy = WORKSPACE_HALF_XY - self.workspace_margin
        return bool(abs(ahead[0]) > limit_xy or abs(ahead[1]) > limit_xy
                    or ahead[2] > WORKSPACE_MAX_Z - self.workspace_margin)

    def _failure(self, env) -> str | None:
        """The trigger the current step shows (see the class docstring), or ``None``."""
        if self._leaving_workspace():
            return "workspace"
        if self._cooldown > 0:
            return None
        now = self._seen[-1]
        # the drift that led to the last correction was acted on: only drift since the hand-back counts
        window = min(self.drift_steps + 1, self._since_handback) if self.drift_restarts_at_handback \
            else self.drift_steps + 1
        recent = list(self._seen)[-window:]
        if now.own_error - min(s.own_error for s in recent) > self.drift_threshold:
            return "drift"
        window = self._window(self.jam_steps)
        if window and 2 * sum(s.contact for s in window) >= len(window) and not self._progressed(window[0], now):
            return "jam"
        window = self._window(self.no_progress_steps)
        if window and not self._progressed(window[0], now):
            return "no_progress"
        window = self._window(self.hover_steps)
        if (window and self._z_learned(env) and not any(s.contact for s in window)
                and now.own_depth - window[0].own_depth < self.depth_progress):
            return "hover"
        return None

    @staticmethod
    def _z_learned(env) -> bool:
        return 2 in env.unwrapped.action_spec.indices

    # ------------------------------------------------------------------ what to command

    def _command(self, env) -> np.ndarray:
        p = self.persona
        target = self._guide.twist(env)
        if p.one_axis_at_a_time:
            errors = np.abs(self._guide_error(env)) / AXIS_SCALE
            spec_axes = list(env.unwrapped.action_spec.indices)
            if self._axis is None or errors[self._axis] < p.switch_tolerance:
                candidates = [i for i in spec_axes if errors[i] >= p.switch_tolerance]
                self._axis = max(candidates, key=lambda i: errors[i]) if candidates else None
            mask = np.ones(6) if self._axis is None else np.eye(6)[self._axis]
            # unlearned axes pass through; so does z in a 6-DoF correction: the person keeps the plug at the
            # hover height (down into the slot once aligned) while aligning one axis at a time
            keep = np.array([i not in spec_axes or (i == 2 and self.mode == "corrective") for i in range(6)], dtype=float)
            target = target * np.maximum(mask, keep)
        return self._human(target)

    # ------------------------------------------------------------------ corrections

    def _aligned(self, env) -> bool:
        """Re-aligned: a correction may hand back (never in 6-DoF envs, see the class docstring)."""
        if self._z_learned(env):
            return False
        x, y, z, _, _, c = env.unwrapped.sim.tcp_pose6()
        return bool(np.hypot(x, y) < self.handback_lateral and abs(c) < self.handback_yaw and -z >= self.handback_depth)

    def _start_correction(self, trigger: str) -> None:
        self.trigger_counts[trigger] += 1
        # start: the episode's step index (0 = its first step) at which the operator's command first runs
        self._correction = {"trigger": trigger, "start": self._step - 1, "steps": 0, "ended": None}
        self.corrections.append(self._correction)
        self._human.drop_pending()
        self._axis = None

    def _continue_correction(self, env) -> bool:
        """Count one more corrected step; ``False`` (and the hand-back) when the correction is over."""
        c = self._correction
        if c["steps"] >= self.min_correction_steps and self._aligned(env):
            c["ended"] = "aligned"
        elif c["steps"] >= self.max_correction_steps and not self._z_learned(env):
            c["ended"] = "max_steps"
        if c["ended"] is not None:
            self._correction = None
            self._cooldown = self.cooldown_steps
            return False
        c["steps"] += 1
        return True

    @staticmethod
    def _guide_error(env) -> np.ndarray:
        pose = env.unwrapped.sim.tcp_pose6()
        return np.array([pose[0], pose[1], 0.0, pose[3], pose[4], pose[5]])

    def act(self, env, obs, policy_action: np.ndarray) -> np.ndarray | None:
        if self._guide is None:
            self._guide = guide_for(env)
        if self.mode == "expert":
            return self._command(env)
        self._step += 1
        self._positions.append(env.unwrapped.sim.tcp_pose6()[:3].copy())
        if self._correction is not None:
            if self._continue_correction(env):
                return self._command(env)
            # handed back: the steps it drove are left out of the policy's record
        self._remember(env)
        if self._pending is None:
            trigger = self._failure(env)
            if trigger is not None:
                self._pending = (trigger, self.reaction_steps)
        self._cooldown = max(self._cooldown - 1, 0)
        if self._pending is not None:
            trigger, wait = self._pending
            if wait > 0:
                self._pending = (trigger, wait - 1)
                return None
            self._pending = None
            self._start_correction(trigger)
            self._continue_correction(env)
            self._operator_drove = True
            return self._command(env)
        return None
