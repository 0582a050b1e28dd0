"""Tiny envs for the distributed tests: every observation says which episode and step it belongs to.

Pickled by value into the Ray actors (``cloudpickle.register_pickle_by_value``), so the worker
processes do not need the tests package on their path.
"""

from __future__ import annotations

import os
import time

import gymnasium as gym
import numpy as np
from gymnasium import spaces

EXECUTED = 1.5  # what the fake operator executes on intervened steps (env units; the action space is [-2, 2])


class TaggedEnv(gym.Env):
    """obs = (actor tag, episode uid, t); episodes last ``length`` steps (odd uids end by truncation:
    every other episode of an env).

    ``hang_once_marker``: a file path; the first env (across processes) to reach step 5 of an
    episode creates it and then hangs in ``step`` (a stuck simulator), later ones run normally.

    A fake operator intervenes on steps with ``t % 3 == 1``: ``info["intervention"]`` and
    ``info["executed_action"]`` follow the :class:`~share_rl_envs.hil.InterventionWrapper` contract.
    ``reuse_obs`` returns the same array from every ``reset``/``step``, overwritten in place (as
    envs with preallocated observation buffers do).
    """

    def __init__(self, tag: float = 0.0, length: int = 23, step_sleep_s: float = 0.0, reuse_obs: bool = False,
                 hang_once_marker: str | None = None) -> None:
        self.observation_space = spaces.Box(-np.inf, np.inf, (3,), np.float32)
        self.action_space = spaces.Box(-2.0, 2.0, (1,), np.float32)
        self.tag, self.length, self.step_sleep_s = float(tag), int(length), float(step_sleep_s)
        self._uid, self._t, self._interventions, self._resets = 0.0, 0, 0, 0
        self._buffer = np.zeros(3, np.float32) if reuse_obs else None
        self.hang_once_marker = hang_once_marker

    def _obs(self) -> np.ndarray:
        obs = np.array([self.tag, self._uid, self._t], dtype=np.float32)
        if self._buffer is None:
            return obs
        self._buffer[:] = obs
        return self._buffer

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        # random (unique across actor restarts; < 2**24, exact in float32), odd on every other reset
        self._uid = float((int.from_bytes(os.urandom(3), "little") & ~1) | self._resets % 2)
        self._resets += 1
        self._t = self._interventions = 0
        return self._obs(), {}

    def step(self, action):
        if self.step_sleep_s:
            time.sleep(self.step_sleep_s)
        if self.hang_once_marker is not None and self._t == 5:
            try:
                open(self.hang_once_marker, "x").close()  # atomic: only one env ever hangs
            except FileExistsError:
                pass
            else:
                time.sleep(3600)
        intervened = self._t % 3 == 1
        self._interventions += int(intervened)
        executed = np.array([EXECUTED], np.float32) if intervened else np.asarray(action, np.float32)
        self._t += 1
        end = self._t >= self.length
        terminated, truncated = end and int(self._uid) % 2 == 0, end and int(self._uid) % 2 == 1
        info = {"intervention": intervened, "policy_action": np.asarray(action, np.float32), "is_success": terminated}
        if intervened:
            info["executed_action"] = executed
        if end:
            info["episode_interventions"] = {"steps": self._interventions, "rate": self._interventions / self._t,
                                             "intervened": self._interventions > 0}
            info["cycle_time"] = 0.1 * self._t
        return self._obs(), float(terminated), terminated, truncated, info


def tagged_env(tag: float, length: int = 23, step_sleep_s: float = 0.0, reuse_obs: bool = False,
               hang_once_marker: str | None = None) -> gym.Env:
    return TaggedEnv(tag, length, step_sleep_s, reuse_obs, hang_once_marker)
