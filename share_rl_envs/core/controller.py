"""Task-frame hybrid position/velocity/force controller: the pure-maths reference.

The paper's control hierarchy updates per-axis setpoints at 10 Hz; a 500 Hz Cartesian
impedance loop turns them into a wrench for the robot's own force controller, which
is where per-axis wrench limits (fixed or adaptive, applied downstream of this module)
act. The MuJoCo simulation implements the same law with C-side actuators and is
tested against this module; nothing here depends on a simulator.

Everything is expressed in the task frame: x, y horizontal, z up (insertion is -z);
axes are ordered ``(x, y, z, a, b, c)``, orientations are rotation vectors and angular
velocities are task-frame vectors. With pose error ``e`` (:func:`pose_error`), twist
``v`` and setpoint ``s``, the wrench on axis ``i`` is

* ``POSITION``: ``w_i = kp_i * clip(e_i, -c_i, c_i) - kd_i * v_i``
  (``c`` is the optional HIL-SERL-style reference-error limit),
* ``VELOCITY``: ``w_i = kp_i * (r_i - x_i) + kd_i * (s_i - v_i)`` with an integrated
  virtual target ``r`` (:class:`VelocityReference`: starts at the pose when the axis
  enters VELOCITY mode, advances by ``s * dt``, and stays within ``max_lead`` of the
  pose - anti-windup, so a blocked axis pushes with a bounded force instead of
  winding up). Without a reference it is pure damping, ``kd_i * (s_i - v_i)``, which
  cannot push against a load (1 mm/s at kd = 120 is 0.12 N) - hence the target.
  On rotational axes ``r`` and ``x`` are rotation-vector components,
* ``FORCE``:    ``w_i = s_i - kd_force_i * v_i`` (feed-forward wrench plus damping).

The translational error is ``s - p``; the rotational error is the rotation vector of
``q* ⊗ q^-1`` (:func:`~share_rl_envs.core.rotations.rotation_error`), so a small
task-frame rotation ``delta`` of the current orientation changes it by ``-delta``.
Finally, :func:`apply_pose_bounds` zeroes every component that would push the pose
further outside its box ``[lower, upper]``.

:class:`FirstOrderLag` models the robot's internal force loop.
"""

from __future__ import annotations

import enum
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from share_rl_envs.core.validation import AXIS_NAMES, as_vector  # noqa: F401 (AXIS_NAMES re-exported)

from share_rl_envs.core.rotations import quat_to_rotvec, rotation_error, rotvec_to_quat


# Defaults for the ~2 kg simulated wrist (translational damping ratio ~0.85). The
# authors' kd [960, 960, 320, 6, 6, 6] (with kp [2500]*3 + [100]*3) is heavily
# overdamped for it: a 5 mm position step reached only 3.6 mm after 0.5 s.
DEFAULT_KP = (2500.0,) * 3 + (20.0,) * 3  # N/m, Nm/rad
DEFAULT_KD = (120.0,) * 3 + (1.0,) * 3  # N s/m, Nm s/rad
# FORCE-axis damping sets the free-space speed of a force push (like the speed limit of
# a UR force mode): 2 N -> 8 mm/s, 5 N -> 20 mm/s. Faster impacts sink deeper into
# MuJoCo's soft contacts (~0.37 * v * 4 ms; 60 N s/m let a 5 N push hit at 80 mm/s, 0.11 mm).
DEFAULT_KD_FORCE = (250.0,) * 3 + (0.5,) * 3  # N s/m, Nm s/rad


class AxisMode(enum.IntEnum):
    """Control mode of one task-frame axis."""

    POSITION = 0
    VELOCITY = 1
    FORCE = 2


_vector = as_vector


def _unit_quat(value: npt.ArrayLike, name: str) -> np.ndarray:
    q = _vector(value, name, 4)
    norm = np.linalg.norm(q)
    if norm < 1e-12:
        raise ValueError(f"{name} must have non-zero norm, got {q}")
    return q / norm


def _bounds(
    lower: npt.ArrayLike, upper: npt.ArrayLike, names: tuple[str, str] = ("lower", "upper")
) -> tuple[np.ndarray, np.ndarray]:
    lower = _vector(lower, names[0], 6, allow_inf=True)
    upper = _vector(upper, names[1], 6, allow_inf=True)
    if np.any(lower > upper):
        i = int(np.argmax(lower > upper))
        raise ValueError(f"{names[0]}[{i}] (axis {AXIS_NAMES[i]}) = {lower[i]} exceeds {names[1]}[{i}] = {upper[i]}")
    return lower, upper


def critical_damping(kp: npt.ArrayLike, mass: npt.ArrayLike) -> np.ndarray:
    """Critical damping ``2 * sqrt(kp * mass)`` of a mass-spring system.

    :param kp: stiffness (N/m or Nm/rad), scalar or array, ``>= 0``.
    :param mass: mass (kg) or rotational inertia (kg m^2), broadcastable with ``kp``, ``> 0``.
    :returns: damping gain(s) giving damping ratio 1.
    """
    kp, mass = np.asarray(kp, dtype=float), np.asarray(mass, dtype=float)
    if not np.all(kp >= 0):
        raise ValueError(f"kp must be >= 0, got {kp}")
    if not np.all(mass > 0):
        raise ValueError(f"mass must be > 0, got {mass}")
    return 2.0 * np.sqrt(kp * mass)


@dataclass(frozen=True, eq=False)
class ControllerGains:
    """Per-axis gains, ordered ``(x, y, z, a, b, c)``; stored as read-only arrays.

    :param kp: stiffness on POSITION axes, shape ``(6,)``, N/m and Nm/rad, ``>= 0``.
    :param kd: damping on POSITION and VELOCITY axes, shape ``(6,)``, N s/m and Nm s/rad, ``>= 0``.
    :param kd_force: damping on FORCE axes, shape ``(6,)``, ``>= 0``.
    """

    kp: np.ndarray
    kd: np.ndarray
    kd_force: np.ndarray

    def __post_init__(self) -> None:
        for name in ("kp", "kd", "kd_force"):
            value = _vector(getattr(self, name), name, 6)
            if np.any(value < 0):
                raise ValueError(f"{name} must be >= 0, got {value}")
            value.flags.writeable = False
            object.__setattr__(self, name, value)

    @classmethod
    def default(cls) -> ControllerGains:
        """Gains tuned for the simulated wrist (module constants ``DEFAULT_*``)."""
        return cls(np.array(DEFAULT_KP), np.array(DEFAULT_KD), np.array(DEFAULT_KD_FORCE))


@dataclass(eq=False)
class RobotState:
    """Measured end-effector state in the task frame.

    :param position: position, shape ``(3,)``, m.
    :param quat: orientation ``[w, x, y, z]``, shape ``(4,)``; stored normalised.
    :param linear_velocity: shape ``(3,)``, m/s.
    :param angular_velocity: task-frame angular velocity, shape ``(3,)``, rad/s.
    :param wrench: measured force/torque, shape ``(6,)``, N and Nm.
    """

    position: np.ndarray
    quat: np.ndarray
    linear_velocity: np.ndarray = field(default_factory=lambda: np.zeros(3))
    angular_velocity: np.ndarray = field(default_factory=lambda: np.zeros(3))
    wrench: np.ndarray = field(default_factory=lambda: np.zeros(6))

    def __post_init__(self) -> None:
        self.position = _vector(self.position, "position", 3)
        self.quat = _unit_quat(self.quat, "quat")
        self.linear_velocity = _vector(self.linear_velocity, "linear_velocity", 3)
        self.angular_velocity = _vector(self.angular_velocity, "angular_velocity", 3)
        self.wrench = _vector(self.wrench, "wrench", 6)

    @property
    def pose6(self) -> np.ndarray:
        """``[position, rotation vector]``, shape ``(6,)``."""
        return np.concatenate([self.position, quat_to_rotvec(self.quat)])

    @property
    def twist6(self) -> np.ndarray:
        """``[linear velocity, angular velocity]``, shape ``(6,)``."""
        return np.concatenate([self.linear_velocity, self.angular_velocity])


@dataclass(frozen=True, eq=False)
class HybridCommand:
    """Per-axis modes and setpoints of one hybrid motion.

    Setpoint units by mode: POSITION: target position (m) on x, y, z and target
    rotation-vector component (rad) on a, b, c; VELOCITY: m/s or rad/s; FORCE:
    feed-forward force (N) or torque (Nm).

    The target orientation is ``target_quat`` when given (the rotational setpoints of
    POSITION axes are then ignored). Otherwise it is the rotation vector whose POSITION
    components are the setpoints and whose other components are the current
    orientation's, so velocity or force setpoints never leak into it.

    :param modes: six :class:`AxisMode` values (or their integer values).
    :param setpoint: shape ``(6,)``, finite.
    :param target_quat: optional target orientation ``[w, x, y, z]``; stored normalised.
    """

    modes: Sequence[AxisMode]
    setpoint: np.ndarray
    target_quat: np.ndarray | None = None

    def __post_init__(self) -> None:
        modes = tuple(self.modes)
        if len(modes) != 6:
            raise ValueError(f"modes must have 6 entries, got {len(modes)}")
        parsed = []
        for i, mode in enumerate(modes):
            try:
                parsed.append(AxisMode(mode))
            except (TypeError, ValueError):
                raise ValueError(f"modes[{i}] (axis {AXIS_NAMES[i]}) must be an AxisMode, got {mode!r}") from None
        object.__setattr__(self, "modes", tuple(parsed))
        setpoint = _vector(self.setpoint, "setpoint", 6)
        setpoint.flags.writeable = False
        object.__setattr__(self, "setpoint", setpoint)
        if self.target_quat is not None:
            target = _unit_quat(self.target_quat, "target_quat")
            target.flags.writeable = False
            object.__setattr__(self, "target_quat", target)

    @property
    def mode_array(self) -> np.ndarray:
        """The modes as an integer array, shape ``(6,)``."""
        return np.array(self.modes, dtype=int)


def pose_error(state: RobotState, command: HybridCommand) -> np.ndarray:
    """Pose error on the POSITION axes, zero on the others.

    Translational: ``setpoint - position``; rotational: components of
    ``rotation_error(target, state.quat)`` (see :class:`HybridCommand` for the target).

    :param state: measured state.
    :param command: hybrid command.
    :returns: error, shape ``(6,)``, m and rad.
    """
    position = command.mode_array == AxisMode.POSITION
    target = command.target_quat
    if target is None:
        target = rotvec_to_quat(np.where(position[3:], command.setpoint[3:], quat_to_rotvec(state.quat)))
    error = np.concatenate([command.setpoint[:3] - state.position, rotation_error(target, state.quat)])
    return np.where(position, error, 0.0)


def impedance_wrench(
    state: RobotState,
    command: HybridCommand,
    gains: ControllerGains,
    error_clip: npt.ArrayLike | None = None,
    velocity_reference: npt.ArrayLike | None = None,
) -> np.ndarray:
    """Per-axis hybrid impedance law (see the module docstring), before pose bounds.

    :param state: measured state.
    :param command: hybrid command.
    :param gains: controller gains.
    :param error_clip: optional limit on ``|e|`` for POSITION axes (HIL-SERL
        reference-error limiting), scalar or shape ``(6,)``, ``>= 0``; ``inf`` disables it per axis.
    :param velocity_reference: virtual target ``r`` of the VELOCITY axes (pose6 coordinates,
        see :class:`VelocityReference`); ``None`` gives pure damping on those axes.
    :returns: commanded wrench, shape ``(6,)``, N and Nm.
    """
    error = pose_error(state, command)
    if error_clip is not None:
        clip = np.asarray(error_clip, dtype=float)
        clip = _vector(np.full(6, clip) if clip.ndim == 0 else clip, "error_clip", 6, allow_inf=True)
        if np.any(clip < 0):
            raise ValueError(f"error_clip must be >= 0, got {clip}")
        error = np.clip(error, -clip, clip)
    modes, setpoint, twist = command.mode_array, command.setpoint, state.twist6
    velocity_law = gains.kd * (setpoint - twist)
    if velocity_reference is not None:
        velocity_law = velocity_law + gains.kp * (_vector(velocity_reference, "velocity_reference", 6) - state.pose6)
    return np.select(
        [modes == AxisMode.POSITION, modes == AxisMode.VELOCITY],
        [gains.kp * error - gains.kd * twist, velocity_law],
        default=setpoint - gains.kd_force * twist,
    )


class PositionReference:
    """Rate-limited targets of POSITION axes: the reference moves toward the setpoint at a bounded speed.

    A robot does not step its position target: an interpolator moves it (UR's ``servoL``/``moveL``
    take a speed). Stepped, a 10 mm target error under a 30 N free-space limit drives the wrist
    into a stop at ~120 mm/s; interpolated, at the speed limit. Holding (setpoint = pose) and the
    static force against a stop (the reference reaches the setpoint) are unchanged. Python
    scalars, like :class:`VelocityReference`: it runs every limiter tick.
    """

    def __init__(self) -> None:
        self.reset()

    def reset(self) -> None:
        """Forget the references; each POSITION axis restarts from the pose on the next update."""
        self._ref = [0.0] * 6
        self._active = [False] * 6

    @property
    def active(self) -> bool:
        """Whether any axis was interpolated at the last update."""
        return any(self._active)

    def update(
        self,
        pose6: Sequence[float],
        modes: Sequence[int],
        setpoint: Sequence[float],
        dt: float,
        speed: Sequence[float],
    ) -> list[float]:
        """Advance the references by at most ``speed * dt`` toward the setpoints; return them (a new list).

        Axes not in POSITION mode, or with an infinite speed, return their setpoint unchanged.

        :param pose6: current pose, 6 values (starts a reference that was not active).
        :param modes: :class:`AxisMode` per axis.
        :param setpoint: the commanded setpoints.
        :param dt: time advanced, s.
        :param speed: speed limit per axis (m/s, rad/s), ``inf`` = no limit.
        """
        out = [float(v) for v in setpoint]
        for i in range(6):
            if modes[i] != AxisMode.POSITION or speed[i] == float("inf"):
                self._active[i] = False
                continue
            ref = self._ref[i] if self._active[i] else float(pose6[i])
            step = float(speed[i]) * dt
            ref += min(max(out[i] - ref, -step), step)
            self._ref[i], self._active[i] = ref, True
            out[i] = ref
        return out


def speed_limited_force(
    command: HybridCommand, speed_limit: Sequence[float]
) -> tuple[HybridCommand, np.ndarray, np.ndarray]:
    """Turn FORCE axes into force-bounded motion at a speed limit, as a UR force mode does.

    A FORCE axis with setpoint ``f`` becomes a VELOCITY axis with setpoint ``sign(f) * speed_limit_i``
    whose wrench is bounded by ``|f|`` on the side it pushes to (the other side, braking, is left to
    the limiter): in free space the axis moves at the speed limit, in contact the velocity law
    saturates and pushes with exactly ``f``. A pure force
    law (``f - kd_force * v``) instead accelerates the wrist until damping balances ``f`` (30 N at
    250 N s/m: 120 mm/s), and the impact at that speed is what a stiff housing answers with 140 N.

    :param command: hybrid command; axes in other modes pass unchanged.
    :param speed_limit: free-space speed per axis (m/s, rad/s), shape ``(6,)``, ``>= 0``.
    :returns: ``(converted command, lower, upper)``: per-axis wrench bounds to apply to the law's
        output (``-inf``/``inf`` on unbounded sides). An axis with a zero force setpoint stays a FORCE
        axis (pure damping, ``-kd_force * v``: compliant, no push to limit).
    """
    limit = _vector(speed_limit, "speed_limit", 6)
    if np.any(limit < 0):
        raise ValueError(f"speed_limit must be >= 0, got {limit}")
    modes = command.mode_array
    f = np.asarray(command.setpoint, dtype=float)
    force = (modes == AxisMode.FORCE) & (f != 0.0)
    lower = np.where(force & (f <= 0), f, -np.inf)
    upper = np.where(force & (f >= 0), f, np.inf)
    setpoint = np.where(force, np.sign(f) * limit, f)
    new_modes = tuple(AxisMode.VELOCITY if pushed else AxisMode(m) for m, pushed in zip(modes, force))
    converted = HybridCommand(new_modes, setpoint, command.target_quat)
    return converted, lower, upper


class VelocityReference:
    """Integrated virtual target of the VELOCITY axes (see the module docstring).

    Shared by the pure controller and the MuJoCo actuator backend so both run the
    same law. Coordinates are pose6 (position, rotation-vector components).
    """

    def __init__(self) -> None:
        self.reset()

    def reset(self) -> None:
        """Forget the target; every VELOCITY axis restarts from the pose on the next update."""
        self._ref = [0.0] * 6
        self._active = [False] * 6

    @property
    def value(self) -> np.ndarray:
        return np.array(self._ref)

    @property
    def active(self) -> bool:
        """Whether any axis was in VELOCITY mode at the last update."""
        return any(self._active)

    def update(
        self,
        pose6: Sequence[float],
        modes: Sequence[int],
        setpoint: Sequence[float],
        dt: float,
        max_lead: Sequence[float],
    ) -> list[float]:
        """Advance the target by ``setpoint * dt`` on VELOCITY axes and return it (a new list).

        Python scalars on purpose: it runs every limiter tick inside the simulation
        loop, where numpy's per-call overhead on (6,) arrays dominates.

        :param pose6: current pose, 6 values.
        :param modes: :class:`AxisMode` per axis.
        :param setpoint: velocity setpoints (read on VELOCITY axes).
        :param dt: time advanced, s.
        :param max_lead: anti-windup bound on ``|r - pose|`` per axis, ``>= 0``.
        """
        for i in range(6):
            pose = float(pose6[i])
            if modes[i] == AxisMode.VELOCITY:
                ref = (self._ref[i] if self._active[i] else pose) + float(setpoint[i]) * dt
                lead = float(max_lead[i])
                self._ref[i] = min(max(ref, pose - lead), pose + lead)
                self._active[i] = True
            else:
                self._ref[i] = pose
                self._active[i] = False
        return self._ref.copy()


def apply_pose_bounds(
    wrench: npt.ArrayLike, pose6: npt.ArrayLike, lower: npt.ArrayLike, upper: npt.ArrayLike
) -> np.ndarray:
    """Zero the wrench components that push the pose further outside ``[lower, upper]``.

    A component is zeroed when the pose is above ``upper`` and the component is
    positive, or below ``lower`` and negative; everything else passes unchanged.

    :param wrench: commanded wrench, shape ``(6,)``.
    :param pose6: ``[position, rotation vector]``, shape ``(6,)``.
    :param lower: lower pose bounds, shape ``(6,)``; ``-inf`` leaves an axis unbounded.
    :param upper: upper pose bounds, shape ``(6,)``, ``>= lower``; ``inf`` leaves an axis unbounded.
    :returns: bounded wrench, shape ``(6,)``.
    """
    wrench, pose6 = _vector(wrench, "wrench", 6), _vector(pose6, "pose6", 6)
    lower, upper = _bounds(lower, upper)
    outward = ((pose6 > upper) & (wrench > 0)) | ((pose6 < lower) & (wrench < 0))
    return np.where(outward, 0.0, wrench)


class FirstOrderLag:
    """Exact discrete first-order lag: the model of the robot's internal force loop.

    Each call advances ``dt`` with the input held constant (zero-order hold):
    ``y += (1 - exp(-dt / tau)) * (x - y)``, so a unit step from zero reads
    ``1 - exp(-k dt / tau)`` after ``k`` calls. ``tau = 0`` passes the input through.

    :param tau: time constant (s), ``>= 0``.
    :param dt: step (s), ``> 0``.
    """

    def __init__(self, tau: float, dt: float) -> None:
        if not (np.isfinite(tau) and tau >= 0):
            raise ValueError(f"tau must be finite and >= 0, got {tau}")
        if not (np.isfinite(dt) and dt > 0):
            raise ValueError(f"dt must be finite and > 0, got {dt}")
        self.tau, self.dt = float(tau), float(dt)
        self.alpha = 1.0 if tau == 0 else float(-np.expm1(-dt / tau))
        self._y: np.ndarray | None = None

    @property
    def value(self) -> np.ndarray | None:
        """Current output (a copy), or ``None`` before the first call after a bare reset."""
        return None if self._y is None else self._y.copy()

    def reset(self, value: npt.ArrayLike | None = None) -> None:
        """Set the output to ``value``; with ``None`` the next call starts from zero.

        :param value: initial output, finite.
        """
        self._y = None if value is None else self._finite(value, "value")

    def __call__(self, x: npt.ArrayLike) -> np.ndarray:
        """Advance one step with input ``x`` and return the new output.

        :param x: input, finite, same shape as the current output.
        :returns: the lagged output (a copy).
        """
        x = self._finite(x, "x")
        if self._y is None:
            self._y = np.zeros_like(x)
        elif self._y.shape != x.shape:
            raise ValueError(f"x must have shape {self._y.shape}, got {x.shape}")
        self._y = x if self.alpha == 1.0 else self._y + self.alpha * (x - self._y)
        return self._y.copy()

    @staticmethod
    def _finite(value: npt.ArrayLike, name: str) -> np.ndarray:
        arr = np.array(value, dtype=float)
        if not np.all(np.isfinite(arr)):
            raise ValueError(f"{name} must be finite, got {arr}")
        return arr


class TaskFrameController:
    """Hybrid impedance law followed by pose bounds; reads a :class:`RobotState`, returns a wrench.

    :param gains: controller gains.
    :param lower_bounds: lower pose bounds ``[x, y, z, a, b, c]`` (m, rad), shape ``(6,)``.
    :param upper_bounds: upper pose bounds, shape ``(6,)``, ``>= lower_bounds``.
    """

    def __init__(self, gains: ControllerGains, lower_bounds: npt.ArrayLike, upper_bounds: npt.ArrayLike) -> None:
        if not isinstance(gains, ControllerGains):
            raise TypeError(f"gains must be ControllerGains, got {type(gains).__name__}")
        self.gains = gains
        self.lower_bounds, self.upper_bounds = _bounds(lower_bounds, upper_bounds, ("lower_bounds", "upper_bounds"))

    def compute(
        self,
        state: RobotState,
        command: HybridCommand,
        error_clip: npt.ArrayLike | None = None,
        velocity_reference: npt.ArrayLike | None = None,
    ) -> np.ndarray:
        """Wrench for one control tick.

        :param state: measured state.
        :param command: hybrid command.
        :param error_clip: optional reference-error limit, see :func:`impedance_wrench`.
        :param velocity_reference: virtual target of VELOCITY axes, see :class:`VelocityReference`.
        :returns: commanded wrench, shape ``(6,)``, N and Nm.
        """
        wrench = impedance_wrench(state, command, self.gains, error_clip, velocity_reference)
        return apply_pose_bounds(wrench, state.pose6, self.lower_bounds, self.upper_bounds)
