"""Demonstrations as the inference reads them: pose, twist, F/T reading and command per control step.

Two sources:

* :func:`record_demos` runs a demonstrator on a 6-DoF env and records the **privileged** TCP pose
  from ``env.unwrapped.sim`` after every step (the pose is simulation state; a real cell reads it
  from the robot). Each :class:`Demo` keeps the :class:`~share_rl_envs.hil.datasets.Episode` too,
  so the same run can be written as a Minari dataset
  (:func:`~share_rl_envs.hil.datasets.write_dataset`).
* :func:`demos_from_episodes` / :func:`demos_from_dataset` read recorded episodes (Minari datasets
  written by :mod:`share_rl_envs.hil`, keyboard or SpaceMouse teleop). Their observations hold the
  twist and the F/T reading; the pose is there only with ``pose_in_state="all"``. Otherwise it is
  **derived**: z from the dense reward every step's info records (minus the height above the seat),
  the other axes by integrating the executed velocity commands backwards from the seated pose where a
  successful episode ends (the plug latched at full depth, on the slot axis). The wrist follows its
  velocity commands within ~20 ms, so rotations come out within ~1.3 deg (median 0.5 deg, measured on
  20 person demos per connector); where contact blocks a commanded motion the derived x, y drift, by
  up to ~12 mm (median ~1 mm), which leaves their verdicts (held or learned) unchanged. The sampled twist is no help: at 10 Hz it aliases the contact
  chatter (errors of 3-5 mm). See ``docs/mpnet_inference.md``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import gymnasium as gym
import numpy as np

from share_rl_envs.core.validation import AXIS_NAMES

#: Observation units -> SI (mm, deg, mm/s, deg/s -> m, rad, m/s, rad/s).
_OBS_TO_SI = np.array([1e-3] * 3 + [np.pi / 180.0] * 3)
DEMONSTRATORS = ("person", "scripted")


class InferenceError(ValueError):
    """The demonstrations cannot give an MP-Net; the message names the problem and the fix."""


@dataclass
class Demo:
    """One demonstration, sampled at the control rate.

    :param pose: ``(T + 1, 6)`` TCP pose (x, y, z m; rotation vector rad), task frame, at the reset and
        after every step.
    :param twist: ``(T + 1, 6)`` TCP twist (m/s, rad/s) at the same instants.
    :param wrench: ``(T + 1, 6)`` F/T reading (N, Nm; reaction on the tool, +z when pressing down).
    :param command: ``(T, 6)`` commanded task-frame velocity of each step (m/s, rad/s).
    :param success: the episode ended with the plug latched.
    :param dt: control period, s.
    :param seed: reset seed, if known.
    :param pose_source: ``"sim"`` (privileged), ``"observation"`` or ``"derived"`` (dense reward and commands).
    :param episode: the recorded episode, when it was recorded here.
    """

    pose: np.ndarray
    twist: np.ndarray
    wrench: np.ndarray
    command: np.ndarray
    success: bool
    dt: float = 0.1
    seed: int | None = None
    pose_source: str = "sim"
    episode: object = field(default=None, repr=False)

    def __post_init__(self) -> None:
        self.pose, self.twist = np.asarray(self.pose, float), np.asarray(self.twist, float)
        self.wrench, self.command = np.asarray(self.wrench, float), np.asarray(self.command, float)
        steps = len(self.command)
        for name, value, rows in (("pose", self.pose, steps + 1), ("twist", self.twist, steps + 1),
                                  ("wrench", self.wrench, steps + 1), ("command", self.command, steps)):
            if value.ndim != 2 or value.shape != (rows, 6):
                raise InferenceError(f"Demo.{name} must have shape ({rows}, 6) for a demo of {steps} steps, got "
                                     f"{value.shape}; every array has one row per axis {AXIS_NAMES}")
            if not np.all(np.isfinite(value)):
                raise InferenceError(f"Demo.{name} holds NaN/inf (seed {self.seed}); drop the episode or re-record it")

    @property
    def steps(self) -> int:
        return len(self.command)

    @property
    def duration(self) -> float:
        return self.steps * self.dt


def _operator(demonstrator: str, seed: int | None):
    if demonstrator == "person":
        from share_rl_envs.primitives.inference.demonstrator import SpaceMousePerson

        return SpaceMousePerson().operator(seed)
    if demonstrator == "scripted":
        from share_rl_envs.hil.operators import ScriptedOperator

        return ScriptedOperator("expert", seed=seed)
    raise ValueError(f"unknown demonstrator {demonstrator!r}; valid: {DEMONSTRATORS} (or pass an operator object)")


def record_demos(env_id: str, n: int, demonstrator="person", seed: int = 0, env_kwargs: dict | None = None,
                 max_attempts: int | None = None) -> list[Demo]:
    """``n`` successful demonstrations on ``env_id`` (a 6-DoF env); failed attempts move on to the next seed.

    :param env_id: e.g. ``env_id("handd", "6DoF")``.
    :param n: successful demos to record (>= 1).
    :param demonstrator: ``"person"`` (:class:`~share_rl_envs.primitives.inference.demonstrator.SpaceMousePerson`),
        ``"scripted"`` (the hil expert, ``SixDoFGuide`` under ``HumanPersona``) or an operator object.
    :param seed: first reset seed.
    :param env_kwargs: passed to ``gym.make`` (default ``vision=False``: images are not needed here).
    :param max_attempts: give up after this many episodes (default ``4 * n``).
    :raises InferenceError: not enough successful attempts, or an env that is not 6-DoF.
    """
    from share_rl_envs.hil.datasets import record_episode
    from share_rl_envs.hil.intervention import InterventionWrapper

    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
        raise ValueError(f"n must be an integer >= 1, got {n!r}")
    kwargs = {"vision": False, **(env_kwargs or {})}
    operator = _operator(demonstrator, seed) if isinstance(demonstrator, str) else demonstrator
    env = InterventionWrapper(gym.make(env_id, **kwargs), operator)
    u = env.unwrapped
    if u.action_spec.dim != 6:
        env.close()
        raise InferenceError(f"{env_id} acts on {u.action_spec.axes}, not all six axes: demonstrations for "
                             "inference need the unstructured env, e.g. env_id('handd', '6DoF')")
    zero = np.zeros(6, dtype=np.float32)
    max_attempts = 4 * n if max_attempts is None else max_attempts
    demos: list[Demo] = []
    attempt = seed
    try:
        while len(demos) < n:
            if attempt - seed >= max_attempts:
                raise InferenceError(f"only {len(demos)} of {n} demonstrations succeeded in {max_attempts} attempts on "
                                     f"{env_id}; check the demonstrator on this env, or raise max_attempts")
            samples: list[tuple] = []

            def policy(obs, samples=samples):
                samples.append((u.sim.tcp_pose6(), u.sim.tcp_twist6(), np.asarray(obs["wrench"][-1], float)))
                return zero

            episode = record_episode(env, policy, attempt)
            final = episode.observations[-1]
            samples.append((u.sim.tcp_pose6(), u.sim.tcp_twist6(), np.asarray(final["wrench"][-1], float)))
            if episode.success:
                pose, twist, wrench = (np.array(column) for column in zip(*samples))
                command = np.array([u.action_spec.to_setpoints(a) for a in episode.actions])
                demos.append(Demo(pose, twist, wrench, command, True, u.sim.config.ctrl_dt, attempt, "sim", episode))
            attempt += 1
    finally:
        env.close()
    return demos


def demos_from_episodes(episodes, env: gym.Env) -> list[Demo]:
    """Demos from recorded episodes (:class:`~share_rl_envs.hil.datasets.Episode` or Minari ``EpisodeData``).

    :param episodes: episodes of ``env`` (a 6-DoF env: actions on all six axes).
    :param env: the env they were recorded on (its action bounds, control period and connector depth).
    :raises InferenceError: an env that is not 6-DoF; an episode whose pose has to be derived but that
        did not succeed (the twist is integrated from the seated end pose).
    """
    u = env.unwrapped
    spec = u.action_spec
    if spec.dim != 6:
        raise InferenceError(f"the episodes' env acts on {spec.axes}, not all six axes: inference needs 6-DoF "
                             "demonstrations (record them on env_id(connector, '6DoF'))")
    dt, depth = u.sim.config.ctrl_dt, u.connector.depth
    demos = []
    for i, ep in enumerate(episodes):
        observations = ep.observations
        if isinstance(observations, dict):  # Minari: a dict of stacked arrays
            state, wrench = np.asarray(observations["state"]), np.asarray(observations["wrench"])
        else:
            state = np.array([o["state"] for o in observations])
            wrench = np.array([o["wrench"] for o in observations])
        state, wrench = state[:, -1], wrench[:, -1]  # the newest frame of each stack
        actions = np.asarray(ep.actions, float)
        command = np.array([spec.to_setpoints(a) for a in actions]).reshape(len(actions), 6)
        success = _episode_success(ep)
        seed = getattr(ep, "seed", None)
        if state.shape[1] == 12:  # pose_in_state="all": pose (mm, deg) then twist
            pose, twist, source = state[:, :6] * _OBS_TO_SI, state[:, 6:] * _OBS_TO_SI, "observation"
        elif state.shape[1] == 6:
            twist = state * _OBS_TO_SI
            if not success:
                raise InferenceError(f"episode {i} (seed {seed}) did not succeed and its observations hold no pose: "
                                     "the pose is derived backwards from the seated pose of a latched plug, so "
                                     "pass only successful episodes, or record with pose_in_state='all'")
            pose = integrate_commands(command, dt, seated=np.array([0.0, 0.0, -depth, 0.0, 0.0, 0.0]))
            height = _info_column(ep, "reward_dense")
            if height is not None:  # the dense reward is minus the height above the seat, in cm
                pose[1:, 2] = -depth - height[1:] / 100.0
                pose[0, 2] = pose[1, 2] - dt * command[0, 2]  # the reset info carries no reward; free space
            source = "derived"
        else:
            raise InferenceError(f"episode {i}: state rows of {state.shape[1]} values; expected the 6-DoF env's "
                                 "twist (6) or pose and twist (12, pose_in_state='all')")
        demos.append(Demo(pose, twist, wrench, command, success, dt, seed, source))
    return demos


def _episode_success(ep) -> bool:
    infos = ep.infos
    if isinstance(infos, dict):
        return bool(np.asarray(infos["is_success"])[-1])
    return bool(infos[-1]["is_success"])


def _info_column(ep, key: str) -> np.ndarray | None:
    infos = ep.infos
    if isinstance(infos, dict):
        return np.asarray(infos[key], float) if key in infos else None
    if all(key in info for info in infos):
        return np.array([info[key] for info in infos], float)
    return None


def integrate_commands(command: np.ndarray, dt: float, seated: np.ndarray) -> np.ndarray:
    """Poses from velocity commands, integrated backwards from the final pose ``seated`` (``(T + 1, 6)``).

    Rotations are summed as rotation-vector components, exact for one axis at a time and good to
    a few hundredths of a degree for the tilts here.
    """
    steps = dt * np.asarray(command, float)
    tail = np.cumsum(steps[::-1], axis=0)[::-1]  # motion from each sample to the end
    return np.vstack([seated - tail, seated])


def demos_from_dataset(dataset_id: str, root: str | Path) -> list[Demo]:
    """Demos from a local Minari dataset written by :mod:`share_rl_envs.hil` (its env is made from the recorded id)."""
    from share_rl_envs.hil.datasets import _episodes, _open, recorded_env_id

    root = Path(root).resolve()
    dataset = _open(dataset_id, root, None)
    env_id = recorded_env_id(dataset)
    if env_id is None:
        raise InferenceError(f"dataset {dataset_id!r} names no env; inference needs the env for its action bounds")
    env = gym.make(env_id, vision=False)
    try:
        return demos_from_episodes(list(_episodes(dataset, dataset_id, root)), env)
    finally:
        env.close()
