"""Shared machinery of the insertion environments: sim, observations, rewards, info, rendering.

Subclasses (one per task structure) define the action spec and what one RL step executes.
"""

from __future__ import annotations

import math
from collections import deque

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.utils import EzPickle

from share_rl_envs.core.limiters import LIMITER_CLASSES, AdaptiveLimitSpec
from share_rl_envs.core.rotations import quat_to_mat, rotvec_to_quat
from share_rl_envs.core.sensor import FTSensorNoise
from share_rl_envs.core.validation import (
    as_real_array,
    check_bool,
    check_choice,
    check_int,
    check_keys,
    check_optional_callable,
    check_real,
    parameter_names,
)
from share_rl_envs.primitives import ActionSpec
from share_rl_envs.registration import warn_if_outdated
from share_rl_envs.sim.connectors import CONNECTORS, get_connector
from share_rl_envs.sim.insertion_sim import (
    DEFAULT_FORCE_SPEED_LIMIT,
    DEFAULT_FT_BANDWIDTH_HZ,
    DEFAULT_POSITION_SPEED_LIMIT,
    LIMITERS,
    InsertionSim,
    SimConfig,
    StepStats,
)
from share_rl_envs.sim.scene import LOCAL_VIEW, GraspCompliance, SceneConfig, check_crop
from share_rl_envs.tasks.handd_net import HanDDNetParams
from share_rl_envs.viewer import DisplayError, FrameWindow, has_display

REWARDS = ("sparse", "dense")
POSE_IN_STATE = ("unlearned", "all", "none")
#: Outside this box (task frame, m) the plug has left the workspace: the episode terminates as a failure.
#: Wide enough for the reset noise (x ~ N(20, 5) mm reaches 35 mm at 3 sigma; 35 mm ended 1 in 200 resets at once).
WORKSPACE_HALF_XY = 0.05
WORKSPACE_MAX_Z = 0.06
#: The plug's lowest corner starts at least this far above the housing after a reset teleport (m).
RESET_CLEARANCE = 1.5e-3
RAD2DEG = 180.0 / math.pi
#: Largest accepted ``image_size`` / ``render_size`` (px): a guard against typos, far above any use here.
MAX_IMAGE_SIZE = 4096


def check_limiter_kwargs(limiter: str, limiter_kwargs) -> dict:
    """Check that ``limiter_kwargs`` only names constructor arguments of ``limiter``; return a dict copy.

    The values are checked by the limiter itself when the simulation builds it.

    :param limiter: a name of :data:`~share_rl_envs.sim.insertion_sim.LIMITERS`.
    :param limiter_kwargs: ``None`` or a dict of that limiter's keyword arguments.
    :raises TypeError: if ``limiter_kwargs`` is not a dict (or a spec of ``specs`` not a dict/spec).
    :raises ValueError: naming unknown keys and the valid ones.
    """
    kwargs = check_keys(limiter_kwargs, f"limiter_kwargs (limiter={limiter!r})", parameter_names(LIMITER_CLASSES[limiter]))
    if limiter == "adaptive" and isinstance(kwargs.get("specs"), (list, tuple)):
        fields = parameter_names(AdaptiveLimitSpec)
        for i, spec in enumerate(kwargs["specs"]):
            if not isinstance(spec, AdaptiveLimitSpec):
                check_keys(spec, f"limiter_kwargs['specs'][{i}]", fields, allow_none=False)
    return kwargs


def _to_display_units(pose6: np.ndarray, twist6: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """SI -> observation units: mm and degrees, mm/s and deg/s."""
    scale = np.array([1e3, 1e3, 1e3, RAD2DEG, RAD2DEG, RAD2DEG])
    return pose6 * scale, twist6 * scale


class InsertionEnv(gym.Env, EzPickle):
    """Base class; see :class:`~share_rl_envs.tasks.handd_amp.HanDDAMPEnv` for the documentation."""

    metadata = {"render_modes": ["rgb_array", "human"], "render_fps": 10}

    def __init__(
        self,
        connector: str = "handd",
        clearance: float = 0.2e-3,
        chamfer: float = 1.0e-3,
        limiter: str = "adaptive",
        limiter_kwargs: dict | None = None,
        sensor_noise: bool = True,
        vision: bool = True,
        image_size: int = 128,
        frame_stack: int = 2,
        pose_in_state: str = "unlearned",
        reward: str = "sparse",
        success_classifier=None,
        max_episode_steps: int = 90,
        reset_noise_scale: float = 1.0,
        render_mode: str | None = None,
        render_size: int = 480,
        require_in_slot: bool = True,
        ft_bandwidth_hz: float | None = DEFAULT_FT_BANDWIDTH_HZ,
        force_speed_limit: float | None = DEFAULT_FORCE_SPEED_LIMIT[0],
        position_speed_limit: float | None = DEFAULT_POSITION_SPEED_LIMIT,
        bounded_velocity_lead: bool = True,
        level_on_approach: bool = True,
        paper_cycle_time: bool = True,
        camera_crop: tuple[float, float, float] | None = LOCAL_VIEW,
        grasp: GraspCompliance | None = None,
        **unknown,
    ) -> None:
        EzPickle.__init__(
            self, connector=connector, clearance=clearance, chamfer=chamfer, limiter=limiter,
            limiter_kwargs=limiter_kwargs, sensor_noise=sensor_noise, vision=vision, image_size=image_size,
            frame_stack=frame_stack, pose_in_state=pose_in_state, reward=reward,
            success_classifier=success_classifier, max_episode_steps=max_episode_steps,
            reset_noise_scale=reset_noise_scale, render_mode=render_mode, render_size=render_size,
            require_in_slot=require_in_slot, ft_bandwidth_hz=ft_bandwidth_hz, force_speed_limit=force_speed_limit,
            position_speed_limit=position_speed_limit, bounded_velocity_lead=bounded_velocity_lead,
            level_on_approach=level_on_approach, paper_cycle_time=paper_cycle_time, camera_crop=camera_crop,
            grasp=grasp,
        )
        if unknown:
            valid = parameter_names(InsertionEnv.__init__)
            raise TypeError(f"{type(self).__name__} got unknown keyword argument(s) {sorted(unknown)}; valid: {valid}")
        check_choice(connector, "connector", sorted(CONNECTORS))
        check_real(clearance, "clearance", hint="radial clearance, m")  # the range is SceneConfig's
        check_real(chamfer, "chamfer", hint="m")
        check_choice(limiter, "limiter", LIMITERS)
        limiter_kwargs = check_limiter_kwargs(limiter, limiter_kwargs)
        sensor_noise = check_bool(sensor_noise, "sensor_noise")
        vision = check_bool(vision, "vision")
        check_int(image_size, "image_size", 16, MAX_IMAGE_SIZE)
        check_int(frame_stack, "frame_stack", 1)
        check_choice(pose_in_state, "pose_in_state", POSE_IN_STATE)
        check_choice(reward, "reward", REWARDS)
        check_optional_callable(success_classifier, "success_classifier", "obs -> probability of success")
        check_int(max_episode_steps, "max_episode_steps", 1)
        check_real(reset_noise_scale, "reset_noise_scale", 0.0, hint="1 = the paper's reset noise")
        check_choice(render_mode, "render_mode", self.metadata["render_modes"], allow_none=True)
        check_int(render_size, "render_size", 16, MAX_IMAGE_SIZE)
        require_in_slot = check_bool(require_in_slot, "require_in_slot")
        if ft_bandwidth_hz is not None:
            check_real(ft_bandwidth_hz, "ft_bandwidth_hz", 0.0, low_open=True, hint="Hz; None = v1's instantaneous reading")
        if force_speed_limit is not None:
            check_real(force_speed_limit, "force_speed_limit", 0.0, low_open=True, hint="m/s; None = v1's pure force law")
        if position_speed_limit is not None:
            check_real(position_speed_limit, "position_speed_limit", 0.0, low_open=True,
                       hint="m/s; None = v1's stepped position targets")
        bounded_velocity_lead = check_bool(bounded_velocity_lead, "bounded_velocity_lead")
        level_on_approach = check_bool(level_on_approach, "level_on_approach")
        self.paper_cycle_time = check_bool(paper_cycle_time, "paper_cycle_time")
        camera_crop = None if camera_crop is None else check_crop(camera_crop)
        if grasp is not None and not isinstance(grasp, GraspCompliance):
            raise TypeError(f"grasp must be a share_rl_envs.sim.scene.GraspCompliance or None (rigid), got "
                            f"{type(grasp).__name__}")
        if render_mode == "human" and not has_display():
            raise DisplayError("render_mode='human' needs a display: set DISPLAY or run under xvfb-run; or use "
                               "render_mode='rgb_array' and save the frames")
        # Declare "human" only where it can work, so checkers that try every mode stay truthful.
        self.metadata = {**self.metadata, "render_modes": ["rgb_array"] + (["human"] if has_display() else [])}
        spec = get_connector(connector)
        self.connector = spec
        self.vision = bool(vision)
        self.image_size = int(image_size)
        self.frame_stack = int(frame_stack)
        self.pose_in_state = pose_in_state
        self.reward_type = reward
        self.success_classifier = success_classifier
        self.max_episode_steps = int(max_episode_steps)
        self.reset_noise_scale = float(reset_noise_scale)
        self.render_mode = render_mode
        self.render_size = int(render_size)
        self.net_params = HanDDNetParams(depth=spec.depth, level_on_approach=level_on_approach)
        speed_limit = None if force_speed_limit is None else (float(force_speed_limit),) * 3 + DEFAULT_FORCE_SPEED_LIMIT[3:]
        self.sim = InsertionSim(
            SimConfig(
                scene=SceneConfig(connector=spec, clearance=clearance, chamfer=chamfer, camera_crop=camera_crop,
                                  grasp=grasp),
                limiter=limiter,
                limiter_kwargs=limiter_kwargs,
                sensor_noise=FTSensorNoise(enabled=bool(sensor_noise)),
                require_in_slot=require_in_slot,
                ft_bandwidth_hz=None if ft_bandwidth_hz is None else float(ft_bandwidth_hz),
                force_speed_limit=speed_limit,
                position_speed_limit=None if position_speed_limit is None else float(position_speed_limit),
                bounded_velocity_lead=bounded_velocity_lead,
            )
        )
        warn_if_outdated(type(self), spec.name, self.vision, {
            "require_in_slot": require_in_slot, "ft_bandwidth_hz": ft_bandwidth_hz, "force_speed_limit": force_speed_limit,
            "position_speed_limit": position_speed_limit, "bounded_velocity_lead": bounded_velocity_lead, "level_on_approach": level_on_approach,
            "paper_cycle_time": self.paper_cycle_time, "camera_crop": camera_crop,
        })
        self.action_spec = self._make_action_spec()
        self.action_space = spaces.Box(-1.0, 1.0, (self.action_spec.dim,), dtype=np.float32)
        learned = set(self.action_spec.indices)
        if pose_in_state == "all":
            self._pose_axes = list(range(6))
        elif pose_in_state == "none":
            self._pose_axes = []
        else:  # the paper: absolute positions along learned axes are excluded
            self._pose_axes = [i for i in range(6) if i not in learned]
        state_dim = len(self._pose_axes) + 6
        obs_spaces = {
            "state": spaces.Box(-np.inf, np.inf, (self.frame_stack, state_dim), dtype=np.float32),
            "wrench": spaces.Box(-np.inf, np.inf, (self.frame_stack, 6), dtype=np.float32),
        }
        if self.vision:
            obs_spaces["image"] = spaces.Box(0, 255, (self.image_size, self.image_size, 3), dtype=np.uint8)
        self.observation_space = spaces.Dict(obs_spaces)
        self._frames: deque = deque(maxlen=self.frame_stack)
        self._last_obs: dict | None = None
        self._steps = 0
        self._rollout_start = 0.0
        self._learned_start = 0.0
        self._condition_time: float | None = None
        self._done = True
        self._window = None

    # ------------------------------------------------------------------ hooks for subclasses

    def _make_action_spec(self) -> ActionSpec:  # pragma: no cover - abstract
        raise NotImplementedError

    def _after_teleport(self) -> list:
        """Run whatever precedes the first RL step (e.g. the approach MP); return its step stats."""
        return []

    def _execute(self, action: np.ndarray) -> tuple[list[StepStats], bool, bool, dict]:  # pragma: no cover
        """Run one RL step; return (stats, terminated, truncated, extra info)."""
        raise NotImplementedError

    def _primitive_name(self) -> str:
        return "policy"

    # ------------------------------------------------------------------ reset

    def sample_reset_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """Draw the paper's reset pose (MP6): position (m) and rotation vector (rad), task frame."""
        p, rng, k = self.net_params, self.np_random, self.reset_noise_scale
        mean, std = np.asarray(p.reset_mean), np.asarray(p.reset_std) * k
        x, y, a, b, c = mean + rng.normal(0.0, 1.0, 5) * std
        rotvec = np.array([a, b, c])
        z = max(p.reset_z, self._lowest_safe_z(rotvec))
        return np.array([x, y, z]), rotvec

    def _lowest_safe_z(self, rotvec: np.ndarray) -> float:
        """Height at which a tilted plug's lowest tip corner clears the housing by RESET_CLEARANCE."""
        px, py = self.connector.half_extents(self.sim.config.scene.clearance)
        rot = quat_to_mat(rotvec_to_quat(rotvec))
        corners = np.array([[sx * px, sy * py, 0.0] for sx in (-1, 1) for sy in (-1, 1)])
        return RESET_CLEARANCE - float(np.min(corners @ rot[2]))

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        options = dict(options or {})
        for _ in range(5):
            position, rotvec = self.sample_reset_pose()
            if "tcp_position" in options:
                position = np.asarray(options["tcp_position"], dtype=float)
            if "tcp_rotvec" in options:
                rotvec = np.asarray(options["tcp_rotvec"], dtype=float)
            self.sim.reset(position, rotvec, seed=int(self.np_random.integers(2**31)))
            self._rollout_start = self.sim.time
            stats = self._after_teleport()
            self._learned_start = self.sim.time
            if self._ready():
                break
        else:
            raise RuntimeError("could not reach the learned primitive after 5 reset attempts (approach kept failing)")
        self._steps = 0
        self._condition_time = None
        self._done = False
        self._frames.clear()
        obs = self._observe(fill=True)
        info = self._info(stats, np.zeros(self.action_spec.dim, dtype=np.float32), outcome=None)
        return obs, info

    def _ready(self) -> bool:
        return True

    # ------------------------------------------------------------------ step

    def _check_action(self, action) -> np.ndarray:
        try:
            arr = as_real_array(action, "action")
        except ValueError as error:
            raise ValueError(f"{error}; expected shape {self.action_space.shape} "
                             f"({', '.join(self.action_spec.axes)})") from None
        if arr.shape != self.action_space.shape:
            raise ValueError(f"action must have shape {self.action_space.shape} "
                             f"({', '.join(self.action_spec.axes)}), got shape {arr.shape}")
        if not np.all(np.isfinite(arr)):
            raise ValueError(f"action must be finite (no NaN/inf), got {arr}")
        return np.clip(arr, -1.0, 1.0)  # out-of-range actions are clipped (documented)

    def step(self, action):
        if self._done:
            raise RuntimeError("step() called on a finished episode; call reset() first")
        executed = self._check_action(action)
        stats, terminated, truncated, extra = self._execute(executed)
        self._steps += 1
        unstable = any(s.unstable for s in stats)  # InsertionSim.step checks after every control step
        if unstable:
            terminated, truncated = False, True
            extra["outcome"] = "sim_unstable"
        elif not terminated and self._left_workspace():
            terminated = True
            extra["outcome"] = "left_workspace"
        if not (terminated or truncated) and self._steps >= self.max_episode_steps:
            truncated = True
            extra.setdefault("outcome", "timeout")
        obs = self._observe()
        success = self.sim.is_latched() and not unstable
        if success and self._condition_time is None:
            self._condition_time = self.sim.time  # the step that latched (6-DoF); AMP envs set it at AMP2's exit
        reward_sparse = self._sparse_reward(obs, success) if terminated else 0.0
        reward_dense = -abs(float(self.sim.tcp_pose6()[2]) + self.connector.depth) * 100.0  # cm from the seat
        reward = reward_sparse if self.reward_type == "sparse" else reward_dense
        info = self._info(stats, executed.astype(np.float32), outcome=extra.get("outcome"))
        info.update(reward_sparse=reward_sparse, reward_dense=reward_dense, sim_unstable=unstable)
        if terminated or truncated:
            info["cycle_time"] = self._cycle_time(success)
        self._done = terminated or truncated
        if self.render_mode == "human":  # Gymnasium's convention: human mode draws every step
            self.render()
        return obs, float(reward), bool(terminated), bool(truncated), info

    def _cycle_time(self, success: bool) -> float:
        """The paper's cycle time of a finished rollout: from the rollout start (approach included) to the
        success condition, or to the horizon for a failure, so no success lasts longer than a failure.

        With ``paper_cycle_time=False`` (v1) it is :attr:`full_cycle_time` instead.
        """
        if not self.paper_cycle_time:
            return self.full_cycle_time
        if success and self._condition_time is not None:
            return float(self._condition_time - self._rollout_start)
        return float(self._learned_start - self._rollout_start + self.horizon)

    @property
    def horizon(self) -> float:
        """Longest duration of the learned part, s (the episode's step limit): a failure's cycle time
        is the time before it (the approach) plus this."""
        return self.max_episode_steps * self.sim.config.ctrl_dt

    @property
    def full_cycle_time(self) -> float:
        """Time since the rollout started, everything included (what runs after success too), s."""
        return float(self.sim.time - self._rollout_start)

    def _sparse_reward(self, obs: dict, success: bool) -> float:
        if self.success_classifier is not None:
            return float(float(self.success_classifier(obs)) > 0.5)
        return 1.0 if success else 0.0

    def _left_workspace(self) -> bool:
        x, y, z = self.sim.tcp_pose6()[:3]
        return abs(x) > WORKSPACE_HALF_XY or abs(y) > WORKSPACE_HALF_XY or z > WORKSPACE_MAX_Z

    # ------------------------------------------------------------------ observations and info

    def _frame(self) -> tuple[np.ndarray, np.ndarray]:
        pose, twist = _to_display_units(self.sim.tcp_pose6(), self.sim.tcp_twist6())
        state = np.concatenate([pose[self._pose_axes], twist])
        return state, self.sim.measured_wrench()

    def _stack(self, frames) -> dict:
        """An observation from (state, wrench) frames, oldest first, plus the current wrist image."""
        obs = {
            "state": np.array([f[0] for f in frames], dtype=np.float32),
            "wrench": np.array([f[1] for f in frames], dtype=np.float32),
        }
        if self.vision:
            obs["image"] = self.sim.render("wrist_cam", self.image_size, self.image_size).copy()
        return obs

    def _observe(self, fill: bool = False) -> dict:
        state, wrench = self._frame()
        if not (np.all(np.isfinite(state)) and np.all(np.isfinite(wrench))) and self._last_obs is not None:
            return {k: v.copy() for k, v in self._last_obs.items()}  # never hand out NaN after a blow-up
        for _ in range(self.frame_stack if fill else 1):
            self._frames.append((state, wrench))
        obs = self._stack(self._frames)
        self._last_obs = obs
        return {k: v.copy() for k, v in obs.items()}

    def _info(self, stats: list[StepStats], executed: np.ndarray, outcome: str | None) -> dict:
        if stats:
            max_wrench = np.max([s.max_abs_wrench for s in stats], axis=0)
            limits = np.min([s.min_limits for s in stats], axis=0)
            excess = np.max([s.max_limit_excess for s in stats], axis=0)
        else:
            max_wrench, limits, excess = np.zeros(6), self.sim.active_limits, np.full(6, -np.inf)
        contact = np.max([s.max_abs_contact for s in stats], axis=0) if stats else np.zeros(6)
        streamed = [s for s in stats if s.reading_samples]
        if streamed:
            mean_reading = sum(s.sum_abs_reading for s in streamed) / sum(s.reading_samples for s in streamed)
            reading_excess = np.max([s.max_reading_excess for s in streamed], axis=0)
        else:  # no control step ran (as max_limit_excess then)
            mean_reading, reading_excess = np.zeros(6), np.full(6, -np.inf)
        return {
            "is_success": bool(self.sim.is_latched()),
            "primitive": self._primitive_name(),
            "cycle_time": self.full_cycle_time,  # while running; the paper's definition at the end (step)
            "full_cycle_time": self.full_cycle_time,
            "reward_sparse": 0.0,
            "reward_dense": 0.0,
            "max_abs_wrench": np.asarray(max_wrench, dtype=np.float32).copy(),
            "max_abs_contact_wrench": np.asarray(contact, dtype=np.float32).copy(),
            "active_limits": np.asarray(limits, dtype=np.float32).copy(),
            "max_limit_excess": np.asarray(excess, dtype=np.float32).copy(),
            "mean_abs_wrench": np.asarray(mean_reading, dtype=np.float32).copy(),
            "max_reading_excess": np.asarray(reading_excess, dtype=np.float32).copy(),
            "executed_action": np.array(executed, dtype=np.float32),
            "intervention": False,
            "sim_unstable": False,
            "outcome": outcome or "",
        }

    # ------------------------------------------------------------------ rendering

    def render(self):
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode; pass render_mode='rgb_array' to gymnasium.make")
            return None
        frame = self.sim.render("overview", self.render_size, self.render_size)
        if self.render_mode == "rgb_array":
            return frame
        if self._window is None:
            self._window = FrameWindow("ShareRL", size=self.render_size, fps=self.metadata["render_fps"])
        self._window.show(frame)
        self._window.events()  # keeps the window responsive; closing it ends nothing here
        self._window.tick()
        return None

    def close(self) -> None:
        self.sim.close()
        if self._window is not None:
            self._window.close()
            self._window = None
