"""A 6-DoF demonstrator modelled on how a person inserts a connector with a SpaceMouse.

The scripted expert of :mod:`share_rl_envs.hil` (``SixDoFGuide``) aligns every axis at a hover
height in free space and then descends; that is a controller's strategy, not the paper's human's.
:class:`SpaceMousePerson` models the person instead (paper, "Experiments": humans align the axes
one at a time with a SpaceMouse): it straightens the visible tilt, moves down until it touches the
housing, searches for the slot on x, y and c while keeping the plug pressed lightly onto the
housing, and pushes the plug home once it has sunk into the slot.

What the person notices is read from the true simulation state (a stand-in for what they see on
the camera and feel through the robot stopping); every trigger and speed is a property of the
person, stated in :class:`SpaceMousePerson`, and none is fitted to any inferred net.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from share_rl_envs.hil.operators import AXIS_SCALE, HumanPersona, HumanTraits

#: Stages of the person's plan, in order.
STAGES = ("straighten", "down", "search", "push")


@dataclass(frozen=True)
class SpaceMousePerson:
    """A person inserting with a 6-DoF SpaceMouse (velocity teleoperation), stage by stage.

    ============  =====================================================================  =========================
    stage         what the person does                                                   until they notice
    ============  =====================================================================  =========================
    straighten    tilts the plug level: a, then b (one axis at a time), ``rot_gain``       a and b within
                  times the tilt; the plug stays where it is                             ``level_tolerance``
    down          pushes the puck down: ``down_speed``, nothing else                     the plug touches: the
                                                                                         F/T reading along z
                                                                                         exceeds ``touch_force``
    search        keeps the puck pressed lightly down (``press_speed``) and slides the   the plug sinks
                  plug into place: x, y and c one at a time, the largest error first,    ``sunk_depth`` into the
                  ``gain`` (``rot_gain``) times the offset, at most the device's speed     slot
    push          pushes the plug home: ``push_speed`` down, nothing else                 (the episode ends when
                                                                                         the plug latches)
    ============  =====================================================================  =========================

    Why these values (a person, not a fit): a careful person straightens a visible tilt before
    going near the part (a corner first hits hard) and is content once it looks level (1 deg is
    0.3 mm over a 34 mm plug). Lowering a part onto a surface by hand-eye a person goes slowly,
    ~1 cm/s, and notices the touch at once (the robot stops; 1 N is well above the reading's
    noise). A light press is the smallest deflection of the puck, a tenth of its range
    (2 mm/s on the 20 mm/s device): enough to keep the plug on the housing while sliding it.
    The plug has visibly gone in once it sinks past the 1 mm chamfer with its body guided by
    the slot walls: 2 mm. Pushing home is a firm, steady press, half the puck's range
    (10 mm/s). Gains of 4 /s close a gap in ~0.25 s per e-fold, as quickly as a person follows
    the plug on screen. The persona (:class:`~share_rl_envs.hil.operators.HumanPersona`) adds
    the traits every scripted human here has: reaction delay, command noise, pauses and brief
    mistakes (applied by :class:`~share_rl_envs.hil.operators.HumanTraits`, as for the scripted
    operator); its ``one_axis_at_a_time`` and ``switch_tolerance`` (mm and deg) apply to the
    straighten and search stages. A plug that does not move the way the person pushes it (a
    corner caught on the slot's edge) makes them try another axis after half a second
    (``patience_steps``), as a person tries another direction rather than pushing on.

    Use it like a :class:`~share_rl_envs.hil.operators.ScriptedOperator` in expert mode
    (``InterventionWrapper(env, SpaceMousePerson.operator(seed))``), on a 6-DoF env.

    :param down_speed: speed of the move down to the housing, m/s.
    :param touch_force: F/T reading along z (noise-free) at which the person notices the touch, N.
    :param press_speed: downward speed the light press commands while searching, m/s.
    :param sunk_depth: depth of the plug tip below the housing's top face at which the person sees
        the plug has gone in, m.
    :param push_speed: speed of the push home, m/s.
    :param gain: translational gain of the search, 1/s.
    :param rot_gain: rotational gain (straighten and search), 1/s.
    :param level_tolerance: tilt (a and b) the person accepts as level, rad.
    :param patience_steps: steps after which a person who sees the axis they move make no progress
        (its error shrank by less than a tenth) turns to the axis with the next largest error.
    :param persona: the human traits (delay, noise, pauses, mistakes, one axis at a time).
    """

    down_speed: float = 10e-3
    touch_force: float = 1.0
    press_speed: float = 2e-3
    sunk_depth: float = 2e-3
    push_speed: float = 10e-3
    gain: float = 4.0
    rot_gain: float = 4.0
    level_tolerance: float = np.radians(1.0)
    patience_steps: int = 5
    persona: HumanPersona = field(default_factory=HumanPersona)

    def operator(self, seed: int | None = None) -> SpaceMouseOperator:
        """An operator (the :class:`~share_rl_envs.hil.operators.Operator` protocol) playing this person."""
        return SpaceMouseOperator(self, seed)


class SpaceMouseOperator:
    """Drives every step as a :class:`SpaceMousePerson` (expert mode); ``stage`` is where it is."""

    def __init__(self, person: SpaceMousePerson | None = None, seed: int | None = None) -> None:
        self.person = person or SpaceMousePerson()
        self._human = HumanTraits(self.person.persona, seed)
        self.reset(None)

    def reset(self, env, seed: int | None = None) -> None:
        self._human.reset(seed)
        self.stage = STAGES[0]
        self._axis: int | None = None
        self._axis_errors: list[float] = []
        self._stuck: dict[int, int] = {}

    def act(self, env, obs, policy_action: np.ndarray) -> np.ndarray:
        sim = env.unwrapped.sim
        if 2 not in env.unwrapped.action_spec.indices:
            raise ValueError("SpaceMousePerson demonstrates the 6-DoF envs (it moves z itself); got an env whose "
                             f"actions are {env.unwrapped.action_spec.axes}: use env_id(connector, '6DoF')")
        self._advance_stage(sim.tcp_pose6(), sim.contact_wrench())
        return self._human(self._intent(sim.tcp_pose6()))

    # ------------------------------------------------------------------ what the person notices

    def _advance_stage(self, pose: np.ndarray, contact: np.ndarray) -> None:
        p = self.person
        if self.stage == "straighten" and np.max(np.abs(pose[3:5])) <= p.level_tolerance:
            self.stage, self._axis = "down", None
        if self.stage == "down" and contact[2] > p.touch_force:
            self.stage, self._axis = "search", None
        if self.stage in ("down", "search") and -pose[2] >= p.sunk_depth:
            self.stage, self._axis = "push", None

    # ------------------------------------------------------------------ what the person wants

    def _intent(self, pose: np.ndarray) -> np.ndarray:
        p = self.person
        twist = np.zeros(6)
        if self.stage == "straighten":
            twist[3:5] = -p.rot_gain * pose[3:5]
            return self._one_axis(twist, pose, (3, 4))
        if self.stage == "down":
            twist[2] = -p.down_speed
            return twist
        if self.stage == "search":
            twist[[0, 1, 5]] = [-p.gain * pose[0], -p.gain * pose[1], -p.rot_gain * pose[5]]
            twist = self._one_axis(twist, pose, (0, 1, 5))
            twist[2] = -p.press_speed
            return twist
        twist[2] = -p.push_speed
        return twist

    def _one_axis(self, twist: np.ndarray, pose: np.ndarray, axes: tuple[int, ...]) -> np.ndarray:
        persona = self.person.persona
        if not persona.one_axis_at_a_time:
            return twist
        errors = np.abs(pose) / AXIS_SCALE
        self._stuck = {i: n - 1 for i, n in self._stuck.items() if n > 1}
        if self._axis is not None:
            self._axis_errors.append(float(errors[self._axis]))
            history = self._axis_errors[-self.person.patience_steps - 1:]
            if len(history) > self.person.patience_steps and history[-1] > 0.9 * history[0]:
                self._stuck[self._axis] = self.person.patience_steps  # leave it alone for a while
                self._axis = None
        if self._axis is None or errors[self._axis] < persona.switch_tolerance:
            candidates = [i for i in axes if errors[i] >= persona.switch_tolerance and i not in self._stuck]
            self._axis = max(candidates, key=lambda i: errors[i]) if candidates else None
            self._axis_errors = []
        if self._axis is None:
            return twist  # every axis within tolerance: the last fine corrections together
        keep = np.zeros(6)
        keep[self._axis] = 1.0
        return twist * keep

