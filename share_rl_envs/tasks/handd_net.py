"""The paper's HanDD MP-Net (Table "HanDD MP-Net"), in ShareRL's task frame.

Task frame: origin at the centre of the slot opening on the housing's top face,
``+z`` up (out of the slot), so inserting is moving to ``-z``; the plug is seated
at ``z = -depth``. Heights "z 25 mm" in the paper's table are measured from the
seated pose here, i.e. ``z = 25 mm - depth`` (5 mm above the housing for HanDD).

| MP | paper | here |
| --- | --- | --- |
| MP6 reset | x ~ N(20, 5) mm, y ~ N(0, 5) mm, z 25 mm, a, b, c ~ N(0, 10 deg) | same (teleported in sim, see the env) |
| MP1 approach | z -10 mm/s, a, b 0 deg | z -10 mm/s, a, b to 0 (``level_on_approach``; v1 held the reset tilt), x, y, c held; ends on contact (Fz > 1.5 N) or z < -1 mm |
| AMP2 insert | vx(o), vy(o), z 2 N force, wc(o) | learned vx, vy in +-20 mm/s, wc in +-0.75 rad/s (authors' bounds); z 2 N down; a, b to 0; ends at 4 mm above the seat (the plug rests on the latch hook) or by the learned termination; 9 s limit |
| MP3 snap-in | z 1 mm/s | z -1 mm/s, x, y, c held, a, b to 0; adaptive limit with F* = 8 N on z (the hook needs 4-7 N); ends latched; 8 s limit |
| MP4 hold | z 0 mm | z held for 0.2 s (terminal) |
| MP5 retract | z 25 mm | z to 25 mm above the seat (terminal, failure path) |
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

from share_rl_envs.core.limiters import FORCE_PRESET, TORQUE_PRESET
from share_rl_envs.primitives import (
    ActionSpec,
    AnyOf,
    ForceThreshold,
    LearnedTermination,
    MPNet,
    PoseReached,
    PoseThreshold,
    Primitive,
    Success,
    TimeLimit,
)

DEG = math.pi / 180.0


@dataclass(frozen=True)
class HanDDNetParams:
    """Every number of the HanDD net (SI units; defaults from the paper and the authors' code).

    :param depth: seat depth of the connector (from the variant), m.
    :param approach_speed: MP1 speed, m/s.
    :param contact_force: MP1 contact threshold on the F/T reading, N.
    :param insert_force: AMP2 push along -z, N.
    :param max_lateral_speed: AMP2 bound on |vx|, |vy|, m/s.
    :param max_yaw_rate: AMP2 bound on |wc|, rad/s.
    :param amp_exit_height: AMP2 ends this far above the seat, m.
    :param amp_time_limit: AMP2 horizon, s (90 steps at 10 Hz).
    :param snap_speed: MP3 speed, m/s.
    :param snap_f_star: MP3 adaptive contact limit on z, N.
    :param snap_alpha_min: MP3 adaptive ``alpha_min`` on z (the other axes keep the limiter presets).
    :param snap_time_limit: MP3 budget, s.
    :param hold_time: MP4 duration, s.
    :param reset_height: MP5/MP6 height above the seat, m.
    :param reset_mean: MP6 mean offsets (x, y, a, b, c), m and rad.
    :param reset_std: MP6 std (x, y, a, b, c), m and rad.
    :param level_on_approach: MP1 drives a and b to 0 in free space, as the paper's table has it
        (``False`` = v1, which held the reset tilt through MP1 so that AMP2's a, b = 0 setpoint
        rotated a plug already resting on a corner: 74 N on TwinKey).
    """

    depth: float = 20e-3
    approach_speed: float = 10e-3
    contact_force: float = 1.5
    insert_force: float = 2.0
    max_lateral_speed: float = 20e-3
    max_yaw_rate: float = 0.75
    amp_exit_height: float = 4e-3
    amp_time_limit: float = 9.0
    snap_speed: float = 1e-3
    snap_f_star: float = 8.0
    snap_alpha_min: float = 0.2
    snap_time_limit: float = 8.0
    hold_time: float = 0.2
    reset_height: float = 25e-3
    reset_mean: tuple = (20e-3, 0.0, 0.0, 0.0, 0.0)
    reset_std: tuple = (5e-3, 5e-3, 10 * DEG, 10 * DEG, 10 * DEG)
    level_on_approach: bool = True

    @property
    def reset_z(self) -> float:
        return self.reset_height - self.depth


def amp_action_spec(params: HanDDNetParams) -> ActionSpec:
    """AMP2's learned axes and bounds (also the axes that teleoperation and interventions act on)."""
    v, w = params.max_lateral_speed, params.max_yaw_rate
    return ActionSpec(axes=("x", "y", "c"), low=(-v, -v, -w), high=(v, v, w))


def handd_net(params: HanDDNetParams | None = None) -> MPNet:
    """Build the HanDD MP-Net (see the module docstring for the table)."""
    p = params or HanDDNetParams()
    hold = None
    mean, std = p.reset_mean, p.reset_std
    # MP3: the limiter presets, but on z a higher contact limit that lets the plug push past the latch hook.
    force, torque = asdict(FORCE_PRESET), asdict(TORQUE_PRESET)
    snap_z = {**force, "f_star": p.snap_f_star, "alpha_min": p.snap_alpha_min}
    specs = [dict(force), dict(force), snap_z, dict(torque), dict(torque), dict(torque)]
    snap_limit = {"name": "adaptive", "kwargs": {"specs": specs}}
    primitives = [
        Primitive(
            name="MP6_reset",
            modes=("position",) * 6,
            setpoint=(mean[0], mean[1], p.reset_z, mean[2], mean[3], mean[4]),
            setpoint_std=(std[0], std[1], 0.0, std[2], std[3], std[4]),
            stop=(PoseReached(tolerance=1e-3, angle_tolerance=1 * DEG, outcome="done"), TimeLimit(4.0, outcome="timeout")),
            description="randomized reset pose (paper's reset noise incl. the 2 cm x calibration offset)",
        ),
        Primitive(
            name="MP1_approach",
            modes=("position", "position", "velocity", "position", "position", "position"),
            setpoint=(hold, hold, -p.approach_speed) + ((0.0, 0.0) if p.level_on_approach else (hold, hold)) + (hold,),
            stop=(
                ForceThreshold(axis="z", threshold=p.contact_force, direction="above", outcome="contact"),
                PoseThreshold(axis="z", value=-1e-3, direction="below", outcome="contact"),
                TimeLimit(4.0, outcome="timeout"),
            ),
            description="approach down until contact",
        ),
        Primitive(
            name="AMP2_insert",
            modes=("velocity", "velocity", "force", "position", "position", "velocity"),
            setpoint=(0.0, 0.0, -p.insert_force, 0.0, 0.0, 0.0),
            action=amp_action_spec(p),
            stop=(
                AnyOf((PoseThreshold(axis="z", value=-(p.depth - p.amp_exit_height), direction="below",
                                     outcome="inserted"),
                       LearnedTermination(name="success", outcome="inserted"))),
                TimeLimit(p.amp_time_limit, outcome="timeout"),
            ),
            description="learned search: vx, vy, wc with a 2 N push",
        ),
        Primitive(
            name="MP3_snap_in",
            modes=("position", "position", "velocity", "position", "position", "position"),
            setpoint=(hold, hold, -p.snap_speed, 0.0, 0.0, hold),
            stop=(Success(outcome="latched"), TimeLimit(p.snap_time_limit, outcome="timeout")),
            limiter=snap_limit,
            description="slow push past the latch hook",
        ),
        Primitive(
            name="MP4_hold",
            modes=("position",) * 6,
            setpoint=(hold,) * 6,
            stop=(TimeLimit(p.hold_time, outcome="done"),),
            description="hold the seated pose",
        ),
        Primitive(
            name="MP5_retract",
            modes=("position",) * 6,
            setpoint=(hold, hold, p.reset_z, hold, hold, hold),
            stop=(PoseReached(outcome="done"), TimeLimit(3.0, outcome="timeout")),
            description="retract after a failed attempt",
        ),
    ]
    transitions = {
        "MP6_reset": {"done": "MP1_approach", "timeout": "MP1_approach"},
        "MP1_approach": {"contact": "AMP2_insert", "timeout": "MP5_retract"},
        "AMP2_insert": {"inserted": "MP3_snap_in", "timeout": "MP5_retract"},
        "MP3_snap_in": {"latched": "MP4_hold", "timeout": "MP5_retract"},
    }
    return MPNet(primitives, transitions, start="MP1_approach", terminal=("MP4_hold", "MP5_retract"),
                 reset="MP6_reset", name="handd")
