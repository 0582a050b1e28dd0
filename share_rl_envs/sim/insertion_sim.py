"""The insertion simulation: scene + 500 Hz task-frame compliant control + force limiters.

``InsertionSim.step(command)`` advances one control period (``ctrl_dt``, 10 Hz
by default) of ``ctrl_dt / sim_dt`` physics steps (500 Hz). Two backends run the
same control law (``share_rl_envs.core.controller``):

``"actuator"`` (default, fast)
    Six MuJoCo ``general`` actuators on a site transmission from the task frame
    to the TCP implement the law in C at every physics step: their length is the
    TCP pose (position, rotation vector) and their velocity the twist in the task
    frame, so per axis ``force = gain*ctrl + b1*length + b2*velocity`` is
    POSITION ``kp*(target - x) - kd*v``, VELOCITY ``kd*(v* - v)`` or FORCE
    ``f - kd_f*v`` by the choice of (gain, b1, b2). The limiter runs in Python
    every ``limiter_dt`` (100 Hz default, up to 500 Hz) and writes its bounds into
    ``actuator_forcerange``, which MuJoCo applies at every physics step. Between
    limiter ticks the rotational POSITION target is re-linearised (exact at each
    tick). Damping is integrated implicitly (``implicitfast``), so stiff gains
    stay stable on the light wrist.

``"python"`` (reference)
    The law, the limiter and an optional robot force-loop lag
    (``force_lag_tau``) are evaluated in Python at every physics step and the
    resulting wrench is applied through the same actuators in pure force mode.
    About 4-5x slower; used for tests and for the collision test with robot-like
    force dynamics (a bare simulated wrist settles in ~20 ms, the paper's UR3e in
    0.303 s).

F/T sensing: a MuJoCo force/torque sensor between wrist and plug, tared for the
plug's weight, expressed in the task frame about the TCP, as the reaction the
environment exerts on the tool (pushing down on a surface reads ``+z``), plus
the optional noise model of ``share_rl_envs.core.sensor``. As a UR3e delivers it
(``SimConfig.ft_bandwidth_hz``): sampled at every physics step (500 Hz, the rate
at which the robot's RTDE interface streams the wrist wrench; MuJoCo's sensor
history records the samples) through a first-order low-pass of the sensor's
bandwidth; the limiter and the observation read the latest filtered sample.
UR publishes no bandwidth for the built-in sensor, so ``DEFAULT_FT_BANDWIDTH_HZ``
is an assumption, stated: a 200 Hz front end passes everything a 10 Hz policy or
a 100 Hz limiter can use and does not hide impacts of a few ms.
``ft_bandwidth_hz=None`` restores the ``ShareRL/*-v1`` reading: the instantaneous
wrench, sampled only at the limiter ticks (100 Hz).

FORCE axes (``SimConfig.force_speed_limit``) move at a speed limit in free space
and push with their setpoint in contact, as a UR force mode does
(:func:`~share_rl_envs.core.controller.speed_limited_force`); ``None`` restores
v1's pure force law, whose free-space speed is ``f / kd_force`` (120 mm/s at 30 N).
Translational POSITION targets are interpolated at ``SimConfig.position_speed_limit``
(:class:`~share_rl_envs.core.controller.PositionReference`) instead of stepped.
"""

from __future__ import annotations

import copy
import os
from dataclasses import dataclass, field

import numpy as np

from share_rl_envs._gl import check_gl_usable, track_renderers
from share_rl_envs.core.controller import (
    AxisMode,
    ControllerGains,
    FirstOrderLag,
    HybridCommand,
    PositionReference,
    RobotState,
    TaskFrameController,
    VelocityReference,
    speed_limited_force,
)
from share_rl_envs.core.limiters import (
    CONTACT_WRENCH,
    FREE_SPACE_WRENCH,
    LIMITER_CLASSES,
    AdaptiveLimitSpec,
    ReferenceErrorLimiter,
    WrenchLimiter,
    make_limiter,
)
from share_rl_envs.core.rotations import cross_rows
from share_rl_envs.core.sensor import FTLowPass, FTSensorModel, FTSensorNoise
from share_rl_envs.sim.scene import FT_SITE, PLUG_TIP_SITE, TCP_SITE, SceneConfig, build_model, mujoco

BACKENDS = ("actuator", "python")
LIMITERS = tuple(LIMITER_CLASSES)  # ("adaptive", "static", "reference_error")

#: Default pose bounds of the TCP in the task frame (x, y, z in m; a, b, c rotation-vector components in rad).
DEFAULT_POSE_LOWER = (-0.05, -0.05, -0.03, -0.6, -0.6, -0.6)
DEFAULT_POSE_UPPER = (0.05, 0.05, 0.08, 0.6, 0.6, 0.6)
#: Low-pass time constant on the F/T reading inside the adaptive limiter (s).
DEFAULT_ADAPTIVE_FILTER_TAU = 0.005
#: Latch state counts as engaged below this fraction of its protrusion.
LATCH_ENGAGED_FRACTION = 0.35
#: Plug tip within this distance of the slot floor counts as fully seated (m).
SEATED_TOLERANCE = 0.5e-3
#: Seated also needs the plug centre this close to the slot axis (m; see ``SimConfig.require_in_slot``).
#: Inside the slot the walls hold it within the clearance (<= 0.4 mm); a plug pushed down *beside*
#: the housing, where nothing stops it and no latch is touched, is far outside.
SEATED_LATERAL_TOLERANCE = 1.0e-3
#: F/T front-end bandwidth, Hz (first-order; an assumption, see the module docstring).
DEFAULT_FT_BANDWIDTH_HZ = 200.0
#: Free-space speed of FORCE axes (m/s on x, y, z; rad/s on a, b, c). 10 mm/s is MP1's approach
#: speed: a force push meets the housing no faster than the paper's own approach does.
DEFAULT_FORCE_SPEED_LIMIT = (0.01,) * 3 + (0.2,) * 3
#: Speed at which translational POSITION targets are interpolated, m/s (the same approach speed).
DEFAULT_POSITION_SPEED_LIMIT = DEFAULT_FORCE_SPEED_LIMIT[0]
#: Speeds beyond these are treated as a physics blow-up (m/s, rad/s).
UNSTABLE_SPEED = (5.0, 50.0)


@dataclass(frozen=True)
class SimConfig:
    """Everything that configures an :class:`InsertionSim`.

    :param scene: geometry and physics step (connector variant, clearance, chamfer).
    :param ctrl_dt: control period of :meth:`InsertionSim.step`, s (10 Hz = 0.1).
    :param limiter_dt: limiter period, s; a multiple of ``scene.timestep`` dividing ``ctrl_dt`` (>= 100 Hz).
    :param backend: ``"actuator"`` (C-side law) or ``"python"`` (reference loop).
    :param force_lag_tau: time constant of the robot's force loop, s (python backend only; 0 = none).
    :param gains: controller gains (defaults tuned for the 2 kg simulated wrist).
    :param limiter: ``"adaptive"``, ``"static"`` or ``"reference_error"``.
    :param limiter_kwargs: extra constructor arguments of the limiter.
    :param sensor_noise: F/T noise model (off by default here; the envs switch it on).
    :param pose_lower: lower TCP pose bounds, task frame.
    :param pose_upper: upper TCP pose bounds, task frame.
    :param require_in_slot: seated (and so latched, the success) also needs the plug centre within
        ``SEATED_LATERAL_TOLERANCE`` of the slot axis. ``False`` restores the ``ShareRL/*-v0`` check
        (depth and relaxed latches only), which also counts a plug pushed down beside the housing.
    :param ft_bandwidth_hz: F/T reading sampled at every physics step through a first-order low-pass
        of this bandwidth (Hz); ``None`` = v1's instantaneous reading at the limiter ticks.
    :param force_speed_limit: free-space speed of FORCE axes, 6 values (m/s, rad/s); ``None`` = v1's
        pure force law.
    :param position_speed_limit: translational POSITION targets move toward their setpoint at most
        this fast (m/s; :class:`~share_rl_envs.core.controller.PositionReference`); ``None`` = v1's
        stepped targets (a 10 mm step drove the wrist into a stop at ~120 mm/s: 161 N).
    :param bounded_velocity_lead: the virtual target of a VELOCITY axis leads the pose by at most the
        contact limit's force over the stiffness (``CONTACT_WRENCH / kp``: 2 mm, 0.025 rad), so a
        blocked axis pushes with at most the contact force and a reversed command acts at once;
        ``False`` = v1's lead of the active limit over the stiffness (12 mm in free space).
    """

    scene: SceneConfig = field(default_factory=SceneConfig)
    ctrl_dt: float = 0.1
    limiter_dt: float = 0.01
    backend: str = "actuator"
    force_lag_tau: float = 0.0
    gains: ControllerGains = field(default_factory=ControllerGains.default)
    limiter: str = "adaptive"
    limiter_kwargs: dict = field(default_factory=dict)
    sensor_noise: FTSensorNoise = field(default_factory=lambda: FTSensorNoise(enabled=False))
    pose_lower: tuple = DEFAULT_POSE_LOWER
    pose_upper: tuple = DEFAULT_POSE_UPPER
    require_in_slot: bool = True
    ft_bandwidth_hz: float | None = DEFAULT_FT_BANDWIDTH_HZ
    force_speed_limit: tuple | None = DEFAULT_FORCE_SPEED_LIMIT
    position_speed_limit: float | None = DEFAULT_POSITION_SPEED_LIMIT
    bounded_velocity_lead: bool = True

    def __post_init__(self) -> None:
        dt = self.scene.timestep
        if self.backend not in BACKENDS:
            raise ValueError(f"unknown backend {self.backend!r}; valid choices: {BACKENDS}")
        if self.limiter not in LIMITERS:
            raise ValueError(f"unknown limiter {self.limiter!r}; valid choices: {LIMITERS}")
        for name, value in (("ctrl_dt", self.ctrl_dt), ("limiter_dt", self.limiter_dt)):
            ratio = value / dt
            if not np.isfinite(value) or value <= 0 or abs(ratio - round(ratio)) > 1e-6:
                raise ValueError(f"{name}={value!r} s must be a positive multiple of the physics step {dt} s")
        ticks = self.ctrl_dt / self.limiter_dt
        if abs(ticks - round(ticks)) > 1e-6:
            raise ValueError(f"limiter_dt={self.limiter_dt} s must divide ctrl_dt={self.ctrl_dt} s")
        if self.limiter_dt > 0.01 + 1e-12:
            raise ValueError(f"limiter_dt={self.limiter_dt} s is slower than 100 Hz; valid range [{dt}, 0.01] s")
        if not np.isfinite(self.force_lag_tau) or self.force_lag_tau < 0:
            raise ValueError(f"force_lag_tau={self.force_lag_tau!r} s must be >= 0")
        if self.force_lag_tau > 0 and self.backend != "python":
            raise ValueError("force_lag_tau > 0 needs backend='python' (the actuator backend has no force-loop model)")
        lower, upper = np.asarray(self.pose_lower, float), np.asarray(self.pose_upper, float)
        if lower.shape != (6,) or upper.shape != (6,) or not np.all(lower < upper):
            raise ValueError(f"pose_lower {self.pose_lower} and pose_upper {self.pose_upper} must be 6 values, lower < upper")
        if not isinstance(self.require_in_slot, (bool, np.bool_)):
            raise ValueError(f"require_in_slot must be True or False (False = the v0 success check), got {self.require_in_slot!r}")
        if self.ft_bandwidth_hz is not None and not (np.isfinite(self.ft_bandwidth_hz) and self.ft_bandwidth_hz > 0):
            raise ValueError(f"ft_bandwidth_hz must be > 0 Hz or None (v1's tick-sampled reading), got {self.ft_bandwidth_hz!r}")
        if self.force_speed_limit is not None:
            limit = np.asarray(self.force_speed_limit, dtype=float)
            if limit.shape != (6,) or not np.all(np.isfinite(limit)) or np.any(limit <= 0):
                raise ValueError(f"force_speed_limit must be 6 speeds > 0 (m/s, rad/s) or None (v1's pure force law), "
                                 f"got {self.force_speed_limit!r}")
        if self.position_speed_limit is not None and not (
                isinstance(self.position_speed_limit, (int, float)) and np.isfinite(self.position_speed_limit)
                and self.position_speed_limit > 0):
            raise ValueError(f"position_speed_limit must be a speed > 0 (m/s) or None (v1's stepped targets), "
                             f"got {self.position_speed_limit!r}")
        if not isinstance(self.bounded_velocity_lead, (bool, np.bool_)):
            raise ValueError(f"bounded_velocity_lead must be True or False, got {self.bounded_velocity_lead!r}")

    @property
    def substeps(self) -> int:
        return int(round(self.ctrl_dt / self.scene.timestep))

    @property
    def tick_substeps(self) -> int:
        return int(round(self.limiter_dt / self.scene.timestep))


def _subtree_com_from_site(model: mujoco.MjModel, body: int, site: int) -> np.ndarray:
    """The centre of mass of ``body``'s subtree seen from ``site``, in the site's frame, at the rest pose."""
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    rot = data.site_xmat[site].reshape(3, 3)
    return rot.T @ (data.subtree_com[body] - data.site_xpos[site])


@dataclass
class StepStats:
    """What happened during one control step (for ``info`` dicts and benchmarks).

    :param max_abs_wrench: per-axis max |F/T reading|: over every 500 Hz sample of the filtered,
        noise-free reading (``SimConfig.ft_bandwidth_hz`` set), else over the limiter ticks.
    :param max_abs_applied: per-axis max |wrench applied by the controller|.
    :param min_limits: per-axis smallest active bound (upper magnitude) over the ticks.
    :param max_penetration: deepest contact penetration seen at the limiter ticks, m.
    :param max_limit_excess: per-axis max of ``|applied| - active limit`` over the ticks
        (<= 0 when the limit held; the force-safety property).
    :param unstable: the physics blew up (NaN/huge velocities); the state was not advanced further.
    :param max_abs_contact: per-axis max |instantaneous contact wrench| over every physics step (noise-free,
        unfiltered) where the F/T stream is modelled, else equal to ``max_abs_wrench``.
    :param sum_abs_reading: per-axis sum of |F/T reading| over the step's 500 Hz samples (over the limiter
        ticks without the modelled stream, as ``max_abs_wrench``); with ``reading_samples``, what a mean over
        several control steps needs.
    :param reading_samples: how many samples (or ticks) ``sum_abs_reading`` adds up.
    :param max_reading_excess: per-axis max of ``|reading| - active limit`` over the same samples: how far the
        *measured* wrench went above the bound the limiter set on the commanded one (each streamed sample
        against the limit in force while it was taken; without the stream, each tick's reading against the
        limit that tick set from it).
    """

    max_abs_wrench: np.ndarray
    max_abs_applied: np.ndarray
    min_limits: np.ndarray
    max_penetration: float = 0.0
    max_limit_excess: np.ndarray = field(default_factory=lambda: np.full(6, -np.inf))
    unstable: bool = False
    max_abs_contact: np.ndarray | None = None
    sum_abs_reading: np.ndarray | None = None
    reading_samples: int = 0
    max_reading_excess: np.ndarray | None = None


@dataclass
class FTTrace:
    """Every F/T sample of one control step (``SimConfig.ft_bandwidth_hz`` set), oldest first.

    :param contact: instantaneous contact wrench per physics step (noise-free, unfiltered), ``(n, 6)``.
    :param reading: the sensor's filtered reading (noise-free), ``(n, 6)``.
    :param limits: the wrench limit in force while the sample was taken, ``(n, 6)``.
    :param dt: sample period, s.
    """

    contact: np.ndarray
    reading: np.ndarray
    limits: np.ndarray
    dt: float


def _make_limiter(cfg: SimConfig, name: str | None = None, kwargs: dict | None = None) -> WrenchLimiter:
    name = cfg.limiter if name is None else name
    if name not in LIMITERS:
        raise ValueError(f"unknown limiter {name!r}; valid choices: {LIMITERS}")
    kwargs = dict(cfg.limiter_kwargs if kwargs is None else kwargs)
    if name == "adaptive":
        if "specs" in kwargs:  # plain dicts (from JSON net specs) become AdaptiveLimitSpec objects
            kwargs["specs"] = tuple(AdaptiveLimitSpec(**s) if isinstance(s, dict) else s for s in kwargs["specs"])
        kwargs.setdefault("tick_dt", cfg.limiter_dt)
        # A 5 ms low-pass on the reading before gating and Eq. 4: unfiltered, 0.3 N sensor noise
        # driving the limit at 500 Hz occasionally unloaded the contact and the plug slammed back
        # with the free-space limit (55 N peaks); filtered, std 0.06-0.3 N and peaks ~6 N.
        kwargs.setdefault("filter_tau", DEFAULT_ADAPTIVE_FILTER_TAU)
    elif name == "static":
        kwargs.setdefault("limits", FREE_SPACE_WRENCH)
    else:
        kwargs.setdefault("max_wrench", CONTACT_WRENCH)
        kwargs.setdefault("kp", cfg.gains.kp)
    return make_limiter(name, **kwargs)


class InsertionSim:
    """Physics of one connector insertion cell with a compliant, force-limited wrist.

    :param config: see :class:`SimConfig`.
    :param seed: seed of the sensor-noise generator.
    """

    def __init__(self, config: SimConfig | None = None, seed: int | None = None) -> None:
        self.config = cfg = config or SimConfig()
        streamed = cfg.ft_bandwidth_hz is not None
        self.model = build_model(cfg.scene, ft_history=cfg.substeps if streamed else 0)
        self.data = mujoco.MjData(self.model)
        self.connector = cfg.scene.spec
        self.controller = TaskFrameController(cfg.gains, cfg.pose_lower, cfg.pose_upper)
        self.limiter = _make_limiter(cfg)
        self._limiter_setting = (cfg.limiter, dict(cfg.limiter_kwargs))
        self.sensor = FTSensorModel(cfg.sensor_noise, seed=seed)
        self.lag = FirstOrderLag(cfg.force_lag_tau, cfg.scene.timestep)
        self.velocity_reference = VelocityReference()
        self.position_reference = PositionReference()
        limit = np.inf if cfg.position_speed_limit is None else float(cfg.position_speed_limit)
        self._position_speed = [limit] * 3 + [np.inf] * 3  # translations only
        m = self.model
        wrist_joint = m.joint("wrist").id  # ids only: MuJoCo's named views do not pickle
        self._qpos_adr = int(m.jnt_qposadr[wrist_joint])
        self._qvel_adr = int(m.jnt_dofadr[wrist_joint])
        self._wrist_body = m.body("wrist").id
        self._plug_body = m.body("plug").id
        self._tcp_site = m.site(TCP_SITE).id
        # where depth and seating are judged: the plug's tip (the TCP itself with the rigid grasp)
        self._tip_site = m.site(PLUG_TIP_SITE).id if cfg.scene.grasp is not None else self._tcp_site
        self._ft_site = m.site(FT_SITE).id
        self._latch_qpos = np.array([m.jnt_qposadr[m.joint(f"latch{i}").id] for i in range(len(self.connector.latches))], dtype=int)
        self._latch_protrusion = np.array([latch.protrusion for latch in self.connector.latches])
        self._force_adr = int(m.sensor_adr[m.sensor("ft_force").id])
        self._torque_adr = int(m.sensor_adr[m.sensor("ft_torque").id])
        # The 500 Hz F/T stream: MuJoCo records every physics step's sample in MjData.history.
        self._ft_filter = FTLowPass(cfg.ft_bandwidth_hz, cfg.scene.timestep, cfg.substeps) if streamed else None
        self._ft_history = (int(m.sensor_historyadr[m.sensor("ft_force").id]),
                            int(m.sensor_historyadr[m.sensor("ft_torque").id]), cfg.substeps)
        self._ft_step_start = np.zeros(6)
        self._ft_unread = 0
        self._ft_blocks: list = []
        self.last_ft_trace: FTTrace | None = None
        # TCP offset from the wrist origin (wrist frame) and plug COM relative to the F/T site (plug frame).
        self._tcp_offset = m.site_pos[self._tcp_site].copy()
        self._ft_pos_in_plug = m.site_pos[self._ft_site].copy()
        sensor_body = int(m.site_bodyid[self._ft_site])
        if sensor_body == self._plug_body:  # the rigid grasp: the sensor on the plug
            self._plug_com_from_ft = m.body_ipos[self._plug_body] - self._ft_pos_in_plug
        else:  # a compliant grasp (SceneConfig.grasp): the sensor on the fingers, which carry the plug
            self._plug_com_from_ft = _subtree_com_from_site(m, sensor_body, self._ft_site)
        self._plug_com_from_ft_list = self._plug_com_from_ft.tolist()
        # what hangs below the sensor, tared: the plug (and the fingers, with a compliant grasp)
        self._plug_weight = float(m.body_subtreemass[sensor_body] * -m.opt.gravity[2])
        self._lower = np.asarray(cfg.pose_lower, float)
        self._upper = np.asarray(cfg.pose_upper, float)
        self._hardware_limit = np.asarray(FREE_SPACE_WRENCH, float)
        # Anti-windup lead of the velocity target: the force the limiter allows, as a pose offset.
        self._kp_safe = np.maximum(cfg.gains.kp, 1e-9)
        self._renderers: dict[tuple[int, int], mujoco.Renderer] = {}
        self._law_key = None  # (modes, setpoint) last written into the actuators
        self.time_steps = 0
        self.reset()

    # ------------------------------------------------------------------ reset / state

    def reset(
        self,
        tcp_position: np.ndarray | tuple = (0.0, 0.0, 0.02),
        tcp_rotvec: np.ndarray | tuple = (0.0, 0.0, 0.0),
        seed: int | None = None,
    ) -> None:
        """Place the TCP (plug tip centre) at a pose at rest; latches relaxed; limiter, lag and noise reset.

        :param tcp_position: task-frame position of the plug tip, m.
        :param tcp_rotvec: orientation as a rotation vector in the task frame, rad.
        :param seed: reseeds the sensor-noise generator (and resamples its bias).
        """
        pos = np.asarray(tcp_position, dtype=float)
        rv = np.asarray(tcp_rotvec, dtype=float)
        if pos.shape != (3,) or rv.shape != (3,) or not (np.all(np.isfinite(pos)) and np.all(np.isfinite(rv))):
            raise ValueError(f"tcp_position and tcp_rotvec must be finite 3-vectors, got {tcp_position}, {tcp_rotvec}")
        m, d = self.model, self.data
        mujoco.mj_resetData(m, d)
        quat = np.zeros(4)
        mujoco.mju_axisAngle2Quat(quat, rv / (np.linalg.norm(rv) or 1.0), float(np.linalg.norm(rv)))
        rot = np.zeros(9)
        mujoco.mju_quat2Mat(rot, quat)
        wrist_pos = pos - rot.reshape(3, 3) @ self._tcp_offset
        d.qpos[self._qpos_adr : self._qpos_adr + 3] = wrist_pos
        d.qpos[self._qpos_adr + 3 : self._qpos_adr + 7] = quat
        # Neutral actuators (zero force) so the first reading does not depend on the previous
        # episode's law and force ranges, which live in the model, not in the data.
        self._set_raw_force_mode()
        mujoco.mj_forward(m, d)
        if self._ft_filter is not None:
            self._ft_filter.reset(self.contact_wrench())  # a sensor at rest reads its input
        self._ft_unread = 0
        self._ft_blocks = []
        self.last_ft_trace = None
        self.limiter.reset()
        self.lag.reset(np.zeros(6))
        self.velocity_reference.reset()
        self.position_reference.reset()
        self.sensor.reset(seed)
        self.time_steps = 0
        self._last_limits = self._hardware_limit.copy()

    def snapshot(self) -> dict:
        """Full state (physics, limiter, lag, noise generator) for exact save/restore."""
        spec = mujoco.mjtState.mjSTATE_INTEGRATION
        state = np.empty(mujoco.mj_stateSize(self.model, spec))
        mujoco.mj_getState(self.model, self.data, state, spec)
        return {
            "physics": state,
            "limiter": copy.deepcopy(self.limiter),
            "limiter_setting": copy.deepcopy(self._limiter_setting),
            "lag": copy.deepcopy(self.lag),
            "velocity_reference": copy.deepcopy(self.velocity_reference),
            "position_reference": copy.deepcopy(self.position_reference),
            "sensor": copy.deepcopy(self.sensor),
            "time_steps": self.time_steps,
            "last_limits": self._last_limits.copy(),
            "ft_filter": copy.deepcopy(self._ft_filter),
            "ft_unread": self._ft_unread,
        }

    def restore(self, snapshot: dict) -> None:
        """Restore a :meth:`snapshot`; later steps reproduce the original run bit for bit."""
        mujoco.mj_setState(self.model, self.data, snapshot["physics"], mujoco.mjtState.mjSTATE_INTEGRATION)
        mujoco.mj_forward(self.model, self.data)
        self.limiter = copy.deepcopy(snapshot["limiter"])
        self._limiter_setting = copy.deepcopy(snapshot["limiter_setting"])
        self.lag = copy.deepcopy(snapshot["lag"])
        self.velocity_reference = copy.deepcopy(snapshot["velocity_reference"])
        self.position_reference = copy.deepcopy(snapshot["position_reference"])
        self.sensor = copy.deepcopy(snapshot["sensor"])
        self.time_steps = snapshot["time_steps"]
        self._last_limits = snapshot["last_limits"].copy()
        self._ft_filter = copy.deepcopy(snapshot["ft_filter"])
        self._ft_unread = snapshot["ft_unread"]
        self._ft_blocks = []
        self.last_ft_trace = None

    # ------------------------------------------------------------------ measurements

    @property
    def time(self) -> float:
        return float(self.data.time)

    def tcp_pose6(self) -> np.ndarray:
        """TCP pose ``[x, y, z, rotation vector]`` in the task frame (fresh array)."""
        pos = self.data.site_xpos[self._tcp_site].copy()
        rv = np.zeros(3)
        mujoco.mju_quat2Vel(rv, self.data.xquat[self._wrist_body], 1.0)
        return np.concatenate([pos, rv])

    def tcp_quat(self) -> np.ndarray:
        return self.data.xquat[self._wrist_body].copy()

    def tcp_twist6(self) -> np.ndarray:
        """TCP linear and angular velocity in the task frame."""
        vel = np.zeros(6)
        mujoco.mj_objectVelocity(self.model, self.data, mujoco.mjtObj.mjOBJ_SITE, self._tcp_site, vel, 0)
        return np.concatenate([vel[3:], vel[:3]])

    def _contact_wrench_list(self, sensor: list[float] | None = None, tare: float = 1.0) -> list[float]:
        """:meth:`contact_wrench` as 6 Python floats (the per-tick path; numpy costs ~1 us per call on (6,) arrays).

        :param sensor: raw force and torque (sensor frame, 6 values) instead of the current sensor data.
        :param tare: scale of the weight tare (the weights' sum when ``sensor`` is a weighted sum of samples).
        """
        d = self.data
        r0, r1, r2, r3, r4, r5, r6, r7, r8 = d.site_xmat[self._ft_site].tolist()
        if sensor is None:
            sensor = d.sensordata.tolist()
            fa, ta = self._force_adr, self._torque_adr
        else:
            fa, ta = 0, 3
        # A free plug reads its weight (the wrist holds it up: +m g in world z) with the COM lever.
        w = self._plug_weight * tare
        fs0, fs1, fs2 = r6 * w, r7 * w, r8 * w  # = R^T [0, 0, m g]
        c0, c1, c2 = self._plug_com_from_ft_list
        df0, df1, df2 = fs0 - sensor[fa], fs1 - sensor[fa + 1], fs2 - sensor[fa + 2]
        dt0 = c1 * fs2 - c2 * fs1 - sensor[ta]
        dt1 = c2 * fs0 - c0 * fs2 - sensor[ta + 1]
        dt2 = c0 * fs1 - c1 * fs0 - sensor[ta + 2]
        f0 = r0 * df0 + r1 * df1 + r2 * df2
        f1 = r3 * df0 + r4 * df1 + r5 * df2
        f2 = r6 * df0 + r7 * df1 + r8 * df2
        # Move the moment from the sensor to the TCP: t_tcp = t_ft + (p_ft - p_tcp) x f.
        p0, p1, p2 = d.site_xpos[self._ft_site].tolist()
        q0, q1, q2 = d.site_xpos[self._tcp_site].tolist()
        l0, l1, l2 = p0 - q0, p1 - q1, p2 - q2
        return [
            f0,
            f1,
            f2,
            r0 * dt0 + r1 * dt1 + r2 * dt2 + l1 * f2 - l2 * f1,
            r3 * dt0 + r4 * dt1 + r5 * dt2 + l2 * f0 - l0 * f2,
            r6 * dt0 + r7 * dt1 + r8 * dt2 + l0 * f1 - l1 * f0,
        ]

    def contact_wrench(self) -> np.ndarray:
        """Noise-free F/T reading: reaction of the environment on the tool, task frame, about the TCP."""
        return np.array(self._contact_wrench_list())

    def measured_wrench(self) -> np.ndarray:
        """F/T reading as the controller sees it: the latest (filtered) sample, with the configured noise."""
        if self._ft_filter is None:
            return self.sensor.add_noise(self.contact_wrench())
        return self.sensor.add_noise(self._ft_filter.value)

    def _ft_samples(self, n: int) -> tuple[np.ndarray, np.ndarray]:
        """The newest ``n`` samples of the F/T sensors' history (sensor frame), oldest first: force, torque."""
        h = self.data.history
        force_adr, torque_adr, size = self._ft_history
        cursor = int(h[force_adr + 1])  # slot of the newest sample (both sensors step together)
        force = h[force_adr + 2 + size: force_adr + 2 + 4 * size].reshape(size, 3)
        torque = h[torque_adr + 2 + size: torque_adr + 2 + 4 * size].reshape(size, 3)
        start = cursor - n + 1
        if start >= 0:
            return force[start:cursor + 1], torque[start:cursor + 1]
        rows = np.arange(start, cursor + 1) % size
        return force[rows], torque[rows]

    def _read_ft_stream(self, limits) -> None:
        """Move the sensor's output over the samples recorded since the last read (one per physics step).

        The samples are in the sensor frame; the task-frame map (orientation, tare, lever) is taken
        at the read: over one limiter tick (10 ms) the plug turns by at most 0.0075 rad at AMP2's
        top yaw rate, a < 1 % error (a contact that spins the plug faster, 1.9 rad/s measured in
        review, gave up to 4 %). Being linear, the map is applied once, to the block's weighted
        sum (:meth:`FTLowPass.block_weights`); :meth:`_close_ft_trace` later maps every sample.

        :param limits: the wrench limits in force while the samples were taken (kept for the trace).
        """
        n = self._ft_unread
        if n == 0 or self._ft_filter is None:
            return
        lp = self._ft_filter
        force, torque = self._ft_samples(n)
        weights = lp.block_weights(n)
        decay = lp.decay(n)
        block = self._contact_wrench_list((weights @ force).tolist() + (weights @ torque).tolist(), 1.0 - decay)
        lp.reset(decay * lp.value + np.array(block))
        d = self.data
        self._ft_blocks.append((n, d.site_xmat[self._ft_site].copy(),
                                d.site_xpos[self._ft_site] - d.site_xpos[self._tcp_site], list(limits)))
        self._ft_unread = 0

    def _close_ft_trace(self) -> FTTrace | None:
        """Map every F/T sample of the step into the task frame and filter it: :attr:`last_ft_trace`."""
        if self._ft_filter is None:
            return None
        self._read_ft_stream(self._last_limits)
        counts, rots, levers, limits = zip(*self._ft_blocks)
        self._ft_blocks = []
        force, torque = self._ft_samples(sum(counts))
        rot = np.repeat(np.array(rots).reshape(-1, 3, 3), counts, axis=0)
        lever = np.repeat(np.array(levers), counts, axis=0)
        weight = self._plug_weight * rot[:, 2, :]  # the tare: the plug's weight in the sensor frame
        f = np.einsum("kij,kj->ki", rot, weight - force)
        t = np.einsum("kij,kj->ki", rot, cross_rows(self._plug_com_from_ft, weight) - torque) + cross_rows(lever, f)
        contact = np.hstack([f, t])
        reading = self._ft_filter.response(contact, self._ft_step_start)
        limits = np.repeat(np.array(limits, dtype=float), counts, axis=0)
        self.last_ft_trace = FTTrace(contact, reading, limits, self.config.scene.timestep)
        return self.last_ft_trace

    def robot_state(self, wrench: np.ndarray | None = None) -> RobotState:
        """State object for the pure controller (pose, twist, measured wrench)."""
        pose_pos = self.data.site_xpos[self._tcp_site]
        twist = self.tcp_twist6()
        return RobotState(
            position=pose_pos.copy(),
            quat=self.tcp_quat(),
            linear_velocity=twist[:3],
            angular_velocity=twist[3:],
            wrench=self.measured_wrench() if wrench is None else wrench,
        )

    def latch_positions(self) -> np.ndarray:
        """Latch hook deflections, m (0 = relaxed, into the slot)."""
        return self.data.qpos[self._latch_qpos].copy()

    def insertion_depth(self) -> float:
        """Depth of the plug tip below the slot's top face, m (negative above it)."""
        return float(-self.data.site_xpos[self._tip_site][2])

    def is_seated(self) -> bool:
        """Plug tip at the slot floor and inside the slot (not pushed down beside the housing).

        With ``SimConfig.require_in_slot=False`` (the v0 ids) the depth alone counts.
        """
        in_slot = True
        if self.config.require_in_slot:
            x, y = self.data.site_xpos[self._tip_site][:2]
            in_slot = abs(x) <= SEATED_LATERAL_TOLERANCE and abs(y) <= SEATED_LATERAL_TOLERANCE
        return bool(in_slot and self.insertion_depth() >= self.connector.depth - SEATED_TOLERANCE)

    def latches_engaged(self) -> bool:
        """Every latch hook stands (nearly) relaxed, i.e. in the plug's notch or in free space."""
        return bool(np.all(self.latch_positions() < LATCH_ENGAGED_FRACTION * self._latch_protrusion))

    def is_latched(self) -> bool:
        """Success: plug at full depth and every latch hook snapped back into the plug's notch."""
        return self.is_seated() and self.latches_engaged()

    def max_penetration(self) -> float:
        """Deepest current contact penetration, m (0 without contact)."""
        d = self.data
        if d.ncon == 0:
            return 0.0
        return float(max(0.0, -np.min(d.contact.dist[: d.ncon])))

    def is_unstable(self) -> bool:
        """NaN state, MuJoCo's bad-acceleration auto-reset, or absurd wrist speeds."""
        d = self.data
        if d.warning[mujoco.mjtWarning.mjWARN_BADQACC].number > 0:
            return True
        if not (np.all(np.isfinite(d.qpos)) and np.all(np.isfinite(d.qvel))):
            return True
        v = d.qvel[self._qvel_adr : self._qvel_adr + 6]
        return bool(np.linalg.norm(v[:3]) > UNSTABLE_SPEED[0] or np.linalg.norm(v[3:]) > UNSTABLE_SPEED[1])

    @property
    def limiter_setting(self) -> tuple[str, dict]:
        """``(name, kwargs)`` of the installed limiter (what :meth:`set_limiter` was last given)."""
        name, kwargs = self._limiter_setting
        return name, dict(kwargs)

    def set_limiter(self, name: str, **kwargs) -> None:
        """Install another limiter in the control loop (fresh state; takes effect at the next tick).

        :param name: ``"adaptive"``, ``"static"`` or ``"reference_error"``.
        :param kwargs: its constructor arguments (defaults as in :class:`SimConfig`).
        """
        self.limiter = _make_limiter(self.config, name, kwargs)
        self._limiter_setting = (name, dict(kwargs))

    @property
    def active_limits(self) -> np.ndarray:
        """Bounds set by the latest limiter tick (upper magnitudes per axis)."""
        return self._last_limits.copy()

    # ------------------------------------------------------------------ control

    def _set_law(self, command: HybridCommand) -> None:
        """Write the per-axis law into the actuators' (gain, bias) parameters.

        ``force = gain*ctrl + b0 + b1*length + b2*velocity`` per axis: POSITION
        ``(kp, 0, -kp, -kd)``, VELOCITY ``(kp, kd*v*, -kp, -kd)`` with ctrl = virtual
        target, FORCE ``(1, 0, 0, -kd_force)`` with ctrl = feed-forward wrench.
        """
        key = (tuple(command.modes), tuple(np.asarray(command.setpoint).tolist()))
        if key == self._law_key:
            return
        g = self.config.gains
        kp, kd, kd_force = g.kp.tolist(), g.kd.tolist(), g.kd_force.tolist()
        modes, setpoint = key
        gain, b0, b1, b2 = [], [], [], []
        for i in range(6):
            stiff = modes[i] != AxisMode.FORCE
            gain.append(kp[i] if stiff else 1.0)
            b0.append(kd[i] * setpoint[i] if modes[i] == AxisMode.VELOCITY else 0.0)
            b1.append(-kp[i] if stiff else 0.0)
            b2.append(-kd[i] if stiff else -kd_force[i])
        m = self.model
        m.actuator_gainprm[:, 0] = gain
        m.actuator_biasprm[:, 0] = b0
        m.actuator_biasprm[:, 1] = b1
        m.actuator_biasprm[:, 2] = b2
        self._law_key = key

    def _set_raw_force_mode(self) -> None:
        self._law_key = None
        m = self.model
        m.actuator_gainprm[:, 0] = 1.0
        m.actuator_biasprm[:, :3] = 0.0
        m.actuator_forcerange[:, 0] = -np.inf
        m.actuator_forcerange[:, 1] = np.inf

    def step(self, command: HybridCommand) -> StepStats:
        """Advance one control period with a hybrid command held constant.

        :param command: per-axis modes and setpoints (task frame).
        :return: per-step statistics; ``unstable=True`` when the physics blew up.
        """
        if not isinstance(command, HybridCommand):
            raise TypeError(f"command must be a HybridCommand, got {type(command).__name__}")
        command, bounds, lead_force = self._shape_command(command)
        if self._ft_filter is not None:
            self._ft_step_start = self._ft_filter.value
        if self.config.backend == "actuator":
            stats = self._step_actuator(command, bounds, lead_force)
        else:
            stats = self._step_python(command, bounds, lead_force)
        trace = self._close_ft_trace()
        if trace is None:
            stats.max_abs_contact = stats.max_abs_wrench
        else:
            reading = np.abs(trace.reading)
            stats.max_abs_wrench = reading.max(axis=0)
            stats.max_abs_contact = np.abs(trace.contact).max(axis=0)
            stats.sum_abs_reading, stats.reading_samples = reading.sum(axis=0), len(reading)
            stats.max_reading_excess = (reading - trace.limits).max(axis=0)
        # mj_step leaves positions/velocities one integration ahead of the derived quantities
        # (site poses, sensors, contacts); one forward pass makes every reading describe the new state.
        mujoco.mj_forward(self.model, self.data)
        stats.unstable = self.is_unstable()
        self.time_steps += 1
        return stats

    def _shape_command(self, command: HybridCommand) -> tuple[HybridCommand, tuple | None, list[float]]:
        """The command the loop runs, its wrench bounds and the force each axis's velocity target may lead by.

        FORCE axes become speed-limited force pushes (``SimConfig.force_speed_limit``); their target
        leads by at most their force. Other VELOCITY axes lead by at most the contact limit
        (``SimConfig.bounded_velocity_lead``), else by whatever the limiter allows (v1).
        """
        cfg = self.config
        contact = CONTACT_WRENCH if cfg.bounded_velocity_lead else (np.inf,) * 6
        lead = [contact[i] if m == AxisMode.VELOCITY else np.inf for i, m in enumerate(command.modes)]
        if cfg.force_speed_limit is None or AxisMode.FORCE not in command.modes:
            return command, None, lead
        force_axes = [i for i, m in enumerate(command.modes) if m == AxisMode.FORCE and command.setpoint[i] != 0.0]
        converted, lower, upper = speed_limited_force(command, cfg.force_speed_limit)
        for i in force_axes:
            lead[i] = abs(float(command.setpoint[i]))
        return converted, (lower.tolist(), upper.tolist()), lead

    def _target_quat(self, command: HybridCommand, current_rv: np.ndarray) -> np.ndarray:
        if command.target_quat is not None:
            return np.asarray(command.target_quat)
        rv = np.where(command.mode_array[3:] == AxisMode.POSITION, command.setpoint[3:], current_rv)
        quat = np.zeros(4)
        angle = float(np.linalg.norm(rv))
        mujoco.mju_axisAngle2Quat(quat, rv / (angle or 1.0), angle)
        return quat

    def _step_actuator(self, command: HybridCommand, bounds: tuple | None, lead_force: list[float]) -> StepStats:
        # Hot loop (10 ticks per control step at 100 Hz): Python scalars and lists, no validation,
        # numpy only at the MuJoCo boundary; statistics are reduced once per control step.
        m, d, cfg = self.model, self.data, self.config
        self._set_law(command)
        modes = [int(v) for v in command.modes]
        setpoint = [float(v) for v in command.setpoint]
        pos_axes = [i for i in range(6) if modes[i] == AxisMode.POSITION]
        vel_axes = [i for i in range(6) if modes[i] == AxisMode.VELOCITY]
        rot_pos_axes = [i for i in pos_axes if i >= 3]
        move_axes = [i for i in pos_axes if self._position_speed[i] != np.inf]
        pref, speed = self.position_reference, self._position_speed
        tick_dt = cfg.limiter_dt
        # Midpoint of the virtual target over a tick (matches the per-step python reference on average).
        vel_mid_offset = [v * (tick_dt - cfg.scene.timestep) / 2 for v in setpoint]
        gain = m.actuator_gainprm[:, 0].tolist()
        b0, b1, b2 = m.actuator_biasprm[:, :3].T.tolist()
        kp = self._kp_safe.tolist()
        forcerange = m.actuator_forcerange.reshape(-1)  # a view
        e_max = self.limiter.max_error.tolist() if isinstance(self.limiter, ReferenceErrorLimiter) else None
        vref = self.velocity_reference
        update_limits = self.limiter.update
        noisy = self.sensor.noise.enabled
        streamed = self._ft_filter is not None
        extra_steps = cfg.tick_substeps - 1
        lower, upper = self._lower.tolist(), self._upper.tolist()
        wrist_quat = d.xquat[self._wrist_body]
        ctrl = list(setpoint)
        err_rot, q_err, q_conj = np.zeros(3), np.zeros(4), np.zeros(4)
        target_quat = None
        penetration = 0.0
        history = []  # per tick: |wrench|, |applied| and limits, reduced once per control step
        limits = self._last_limits.tolist()
        for _ in range(cfg.substeps // cfg.tick_substeps):
            mujoco.mj_step1(m, d)
            length, velocity = d.actuator_length.tolist(), d.actuator_velocity.tolist()
            if rot_pos_axes:
                # Re-linearise the rotational POSITION target about the current orientation (exact each tick).
                if target_quat is None:
                    target_quat = self._target_quat(command, np.array(length[3:]))
                mujoco.mju_negQuat(q_conj, wrist_quat)
                mujoco.mju_mulQuat(q_err, target_quat, q_conj)
                mujoco.mju_quat2Vel(err_rot, q_err, 1.0)
                for i in rot_pos_axes:
                    ctrl[i] = length[i] + float(err_rot[i - 3])
            if move_axes or pref.active:
                interpolated = pref.update(length, modes, setpoint, tick_dt, speed)
                for i in move_axes:
                    ctrl[i] = interpolated[i]
            if e_max is not None:
                for i in pos_axes:
                    ctrl[i] = length[i] + min(max(ctrl[i] - length[i], -e_max[i]), e_max[i])
            if vel_axes or vref.active:
                ref = vref.update(length, modes, setpoint, tick_dt,
                                  [min(limits[i], lead_force[i]) / kp[i] for i in range(6)])
                for i in vel_axes:
                    ctrl[i] = ref[i] - vel_mid_offset[i]
            if streamed:
                self._read_ft_stream(limits)
                wrench = self._ft_filter.value
                wrench = (self.sensor.add_noise(wrench) if noisy else wrench).tolist()
            else:
                wrench = self._contact_wrench_list()
                if noisy:
                    wrench = self.sensor.add_noise(np.array(wrench)).tolist()
            raw = [g * c + p0 + p1 * q + p2 * v for g, c, p0, p1, q, p2, v in zip(gain, ctrl, b0, b1, length, b2, velocity)]
            if bounds is not None:  # speed-limited force axes push with at most their setpoint
                raw = [min(max(r, lo), hi) for r, lo, hi in zip(raw, *bounds)]
            limits = update_limits(wrench, raw)
            # Pose bounds: the side that pushes further out of bounds is closed. forcerange is (nu, 2) row-major.
            span = []
            for q, lo, hi, lim in zip(length, lower, upper, limits):
                span.append(0.0 if q < lo else -lim)
                span.append(0.0 if q > hi else lim)
            if bounds is not None:
                for i, (lo, hi) in enumerate(zip(*bounds)):
                    span[2 * i] = max(span[2 * i], lo)
                    span[2 * i + 1] = min(span[2 * i + 1], hi)
            forcerange[:] = span
            d.ctrl[:] = ctrl
            mujoco.mj_step2(m, d)
            if extra_steps:
                mujoco.mj_step(m, d, extra_steps)
            self._ft_unread += cfg.tick_substeps
            history.append(wrench + d.actuator_force.tolist() + limits)
            if d.ncon:
                penetration = max(penetration, -float(d.contact.dist[: d.ncon].min()))
        self._last_limits = np.array(limits)
        table = np.array(history)
        magnitudes = np.abs(table[:, :12])
        peaks = magnitudes.max(axis=0)
        excess = (magnitudes[:, 6:] - table[:, 12:]).max(axis=0)
        # over the ticks here; step() replaces the reading's figures by every sample's when the stream is modelled
        return StepStats(peaks[:6], peaks[6:], table[:, 12:].min(axis=0), penetration, excess,
                         sum_abs_reading=magnitudes[:, :6].sum(axis=0), reading_samples=len(table),
                         max_reading_excess=(magnitudes[:, :6] - table[:, 12:]).max(axis=0))

    def _step_python(self, command: HybridCommand, bounds: tuple | None, lead_force: list[float]) -> StepStats:
        m, d, cfg = self.model, self.data, self.config
        self._set_raw_force_mode()
        e_max = self.limiter.max_error if isinstance(self.limiter, ReferenceErrorLimiter) else None
        mode = command.mode_array
        setpoint = np.asarray(command.setpoint, dtype=float)
        max_w, max_a = np.zeros(6), np.zeros(6)
        min_lim = np.full(6, np.inf)
        penetration = 0.0
        excess = np.full(6, -np.inf)
        sum_w, reading_excess, ticks = np.zeros(6), np.full(6, -np.inf), 0
        limits = self._last_limits
        lead_force = np.asarray(lead_force)
        for i in range(cfg.substeps):
            mujoco.mj_step1(m, d)
            self._read_ft_stream(limits)
            state = self.robot_state()
            interpolated = self.position_reference.update(state.pose6, mode, setpoint, cfg.scene.timestep,
                                                          self._position_speed)
            step_command = command if interpolated == setpoint.tolist() else HybridCommand(
                command.modes, interpolated, command.target_quat)
            ref = self.velocity_reference.update(
                state.pose6, mode, setpoint, cfg.scene.timestep, np.minimum(limits, lead_force) / self._kp_safe
            )
            raw = self.controller.compute(state, step_command, error_clip=e_max, velocity_reference=ref)
            if bounds is not None:
                raw = np.clip(raw, bounds[0], bounds[1])
            if i % cfg.tick_substeps == 0:
                limits = self.limiter.limits(state.wrench, raw)
                np.maximum(max_w, np.abs(state.wrench), out=max_w)
                np.minimum(min_lim, limits, out=min_lim)
                sum_w += np.abs(state.wrench)
                np.maximum(reading_excess, np.abs(state.wrench) - limits, out=reading_excess)
                ticks += 1
            applied = self.lag(np.clip(raw, -limits, limits))
            d.ctrl[:] = applied
            mujoco.mj_step2(m, d)
            self._ft_unread += 1
            np.maximum(max_a, np.abs(applied), out=max_a)
            np.maximum(excess, np.abs(applied) - limits, out=excess)
            penetration = max(penetration, self.max_penetration())
        self._last_limits = limits
        return StepStats(max_w, max_a, min_lim, penetration, excess, sum_abs_reading=sum_w, reading_samples=ticks,
                         max_reading_excess=reading_excess)

    # ------------------------------------------------------------------ rendering

    def render(self, camera: str = "wrist_cam", width: int = 128, height: int = 128) -> np.ndarray:
        """RGB image (uint8, HxWx3) from a named camera; shadows and reflections off (cheap on software GL).

        :raises RuntimeError: without a usable OpenGL context, e.g. in a process forked while its
            parent held one that could not be released (``share_rl_envs._gl``).
        """
        check_gl_usable()
        key = (width, height)
        renderer = self._renderers.get(key)
        if renderer is None:
            self.model.vis.global_.offwidth = max(self.model.vis.global_.offwidth, width)
            self.model.vis.global_.offheight = max(self.model.vis.global_.offheight, height)
            try:
                renderer = mujoco.Renderer(self.model, height=height, width=width)
            except mujoco.FatalError as error:
                raise RuntimeError(
                    f"could not create an OpenGL context (MUJOCO_GL={os.environ.get('MUJOCO_GL')!r}): {error}. "
                    "On a headless machine import share_rl_envs before mujoco (it selects EGL), "
                    "or set MUJOCO_GL=egl in the environment."
                ) from error
            renderer.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = False
            renderer.scene.flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = False
            renderer.scene.flags[mujoco.mjtRndFlag.mjRND_SKYBOX] = False
            self._renderers[key] = renderer
            track_renderers(self)  # closed before a fork, so forked workers can render (share_rl_envs._gl)
        renderer.update_scene(self.data, camera=camera)
        return renderer.render()

    def close_renderers(self) -> None:
        """Free the OpenGL contexts; the next :meth:`render` creates new ones (images are unchanged)."""
        for key in list(self._renderers):
            self._renderers[key].close()  # one that fails stays listed (and its context counted as open)
            del self._renderers[key]

    def close(self) -> None:
        self.close_renderers()

    def __getstate__(self):
        state = self.__dict__.copy()
        state["_renderers"] = {}  # GL contexts never pickle; recreated lazily after unpickling/fork
        return state
