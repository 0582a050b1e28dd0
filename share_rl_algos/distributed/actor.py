"""The rollout actor: owns one or more envs (with their operator / intervention wrapper) and a CPU
copy of the policy, steps them on request and returns chunks of tagged transitions.

Plain Python class; :class:`~share_rl_algos.distributed.trainer.DistributedTrainer` runs it as a
Ray actor (``ray.remote(RolloutActor)``), and the throughput benchmark runs it in-process too.
"""

from __future__ import annotations

import copy
import os
import time
import uuid
import warnings
from collections.abc import Callable, Sequence
from functools import partial
from typing import Any, Union

import gymnasium as gym
import numpy as np
import torch as th
from gymnasium import spaces

from share_rl_algos.distributed.protocol import CHUNK_KEYS, check_compatible, handshake_info

EnvFactory = Union[str, Callable[[], gym.Env]]


def make_env(factory: EnvFactory) -> gym.Env:
    """Build an env from a factory: a callable, or a Gymnasium id (``"share_rl_envs:ShareRL/HanDD-AMP-v3"``)."""
    try:  # headless GL before any MuJoCo import (share_rl_envs sets MUJOCO_GL=egl when unset)
        import share_rl_envs  # noqa: F401
    except ImportError:  # pragma: no cover - share_rl_algos also trains on stock Gymnasium envs
        pass
    if isinstance(factory, str):
        return gym.make(factory)
    return factory()


def env_factory(env_id: str, **kwargs: Any) -> Callable[[], gym.Env]:
    """A picklable factory ``gym.make(env_id, **kwargs)`` for :class:`RolloutActor`."""
    return partial(gym.make, env_id, **kwargs)


def policy_factory(model) -> Callable[[], th.nn.Module]:
    """A small picklable recipe of ``model``'s policy (class, spaces, schedule, kwargs), as SB3 builds it.

    Sent to actors instead of the policy itself: it travels inline with the actor's creation task,
    so Ray can restart the actor after the learner that created it is gone.
    """
    return partial(model.policy_class, model.observation_space, model.action_space, model.lr_schedule,
                   **model.policy_kwargs)


def acting_module(policy: th.nn.Module) -> th.nn.Module:
    """The part of an SB3 policy that ``predict`` uses and the learner broadcasts: ``policy.actor``
    (SAC, TD3, RLPD) when there is one, else the whole policy."""
    actor = getattr(policy, "actor", None)
    return actor if isinstance(actor, th.nn.Module) else policy


def _copy(obs):
    """A private copy of an observation (envs may reuse their observation buffers)."""
    if isinstance(obs, dict):
        return {k: np.array(v, copy=True) for k, v in obs.items()}
    return np.array(obs, copy=True)


def _stack(rows: list) -> np.ndarray | dict[str, np.ndarray]:
    if isinstance(rows[0], dict):
        return {k: np.stack([r[k] for r in rows]) for k in rows[0]}
    return np.stack(rows)


class RolloutActor:
    """Steps its envs with the latest policy weights it was sent; SB3's exploration semantics.

    Actions follow SB3's ``OffPolicyAlgorithm._sample_action``: uniform random actions while the
    learner is below ``learning_starts`` (``random_actions=True`` in :meth:`collect`), else
    ``policy.predict(obs, deterministic)``; Box actions are stored scaled to [-1, 1]
    (``policy.scale_action``) with optional action noise. Intervened steps keep the env's
    ``info["executed_action"]``; the learner's ``_store_transition`` converts it
    (:func:`~share_rl_algos.common.interventions.executed_buffer_actions`).

    :param env_factories: one factory per env this actor owns (callables or Gymnasium ids).
    :param policy: the learner's policy, or a picklable factory building one (:func:`policy_factory`);
        a CPU copy is kept and only its weights are updated later.
    :param actor_index: this actor's index (tags, seeds, names).
    :param seed: base seed; env slot ``j`` is reset with ``seed + 1000 * actor_index + j`` the first
        time (``None`` after a Ray restart, so a restarted actor does not replay its episodes).
    :param deterministic: act with the policy's mean (evaluation-style actors).
    :param action_noise: an SB3 ``ActionNoise`` added in policy units (TD3-style exploration).
    """

    def __init__(self, env_factories: Sequence[EnvFactory], policy, actor_index: int = 0, seed: int | None = 0,
                 deterministic: bool = False, action_noise=None) -> None:
        th.set_num_threads(1)  # one actor = one core; the learner owns the rest
        self.envs = [make_env(f) for f in env_factories]
        if not self.envs:
            raise ValueError("an actor needs at least one env factory")
        policy = policy if isinstance(policy, th.nn.Module) else policy()
        self.policy = copy.deepcopy(policy).to("cpu")
        self.policy.set_training_mode(False)
        self.actor_index = int(actor_index)
        self.deterministic = bool(deterministic)
        self.action_noise = [copy.deepcopy(action_noise) for _ in self.envs] if action_noise is not None else None
        self.incarnation = uuid.uuid4().hex[:12]
        self.restarted = _was_restarted()
        self.seed = None if (seed is None or self.restarted) else int(seed)
        for j, env in enumerate(self.envs):
            env.action_space.seed(None if self.seed is None else self.seed + 1000 * self.actor_index + j)
        self.policy_version = 0
        self.session = 0
        self.env_steps = 0
        self.episodes = 0
        self.busy_s = 0.0  # time spent stepping (collect), for utilisation figures
        self._episode = [0] * len(self.envs)
        self._t = [0] * len(self.envs)
        self._obs: list[Any] = [None] * len(self.envs)
        self._next_episode = 0
        self._cursor = 0  # next env slot to step; kept across chunks so every env steps

    # ------------------------------------------------------------------ protocol

    def connect(self, learner: dict[str, Any], observation_space: spaces.Space, action_space: spaces.Space) -> dict:
        """Handshake with a (new) learner: check versions and spaces, start fresh episodes.

        :raises ProtocolMismatchError: versions differ (re-raised by the learner).
        :raises ValueError: the env spaces differ from the learner's.
        """
        mine = handshake_info()
        check_compatible(learner, mine)
        env = self.envs[0]
        if env.observation_space != observation_space or env.action_space != action_space:
            raise ValueError(f"actor {self.actor_index}'s env spaces ({env.observation_space}, {env.action_space}) "
                             f"differ from the learner's ({observation_space}, {action_space})")
        self.session += 1
        for j in range(len(self.envs)):
            self._reset(j, seed=self.seed + 1000 * self.actor_index + j if self.seed is not None and self.session == 1
                        else None)
        return {**mine, **self.stats()}

    def set_weights(self, state_dict: dict[str, th.Tensor], version: int) -> int:
        """Load the learner's actor weights (between chunks, never mid-step); returns ``version``."""
        acting_module(self.policy).load_state_dict(state_dict)
        self.policy_version = int(version)
        return self.policy_version

    def collect(self, n_steps: int, random_actions: bool = False) -> dict[str, Any]:
        """Step the envs round-robin for ``n_steps`` steps in total; return one chunk
        (:data:`~share_rl_algos.distributed.protocol.CHUNK_KEYS` + ``actor``, ``incarnation``).

        :param n_steps: transitions in the chunk.
        :param random_actions: uniform random actions (the learner is below ``learning_starts``).
        """
        if self.session == 0:
            raise RuntimeError(f"actor {self.actor_index} is not connected to a learner (call connect first)")
        start = time.perf_counter()
        cols: dict[str, list] = {k: [] for k in CHUNK_KEYS}
        for _ in range(int(n_steps)):
            j, self._cursor = self._cursor, (self._cursor + 1) % len(self.envs)
            env, obs = self.envs[j], self._obs[j]
            action, buffer_action = self._act(j, obs, random_actions)
            next_obs, reward, terminated, truncated, info = env.step(action)
            next_obs = _copy(next_obs)
            done = bool(terminated or truncated)
            info = dict(info)
            info["TimeLimit.truncated"] = bool(truncated and not terminated)  # SB3's VecEnv convention
            info["policy_version"] = self.policy_version
            for key, value in (("obs", obs), ("next_obs", next_obs), ("buffer_actions", buffer_action),
                               ("rewards", float(reward)), ("dones", done), ("infos", info), ("slot", j),
                               ("episode", self._episode[j]), ("t", self._t[j]),
                               ("policy_version", self.policy_version)):
                cols[key].append(value)
            self.env_steps += 1
            if done:
                self.episodes += 1
                if self.action_noise is not None:
                    self.action_noise[j].reset()
                self._reset(j)
            else:
                self._obs[j], self._t[j] = next_obs, self._t[j] + 1
        chunk: dict[str, Any] = {k: (v if k == "infos" else _stack(v)) for k, v in cols.items()}
        chunk["buffer_actions"] = chunk["buffer_actions"].astype(np.float32, copy=False)
        chunk["rewards"] = chunk["rewards"].astype(np.float32)
        chunk.update(actor=self.actor_index, incarnation=self.incarnation)
        self.busy_s += time.perf_counter() - start
        return chunk

    def stats(self) -> dict[str, Any]:
        """Counters for logs: index, incarnation, pid, policy version, env steps, episodes, session, busy time."""
        return {"actor": self.actor_index, "incarnation": self.incarnation, "pid": os.getpid(),
                "restarted": self.restarted, "policy_version": self.policy_version, "env_steps": self.env_steps,
                "episodes": self.episodes, "session": self.session, "n_envs": len(self.envs),
                "busy_s": self.busy_s}

    def close(self) -> None:
        """Close the envs (the learner asks before it stops the actor)."""
        for env in self.envs:
            env.close()

    # ------------------------------------------------------------------ internals

    def _reset(self, j: int, seed: int | None = None) -> None:
        obs, _ = self.envs[j].reset(seed=seed)
        self._obs[j] = _copy(obs)
        self._episode[j], self._t[j] = self._next_episode, 0
        self._next_episode += 1

    def _act(self, j: int, obs, random_actions: bool) -> tuple[np.ndarray, np.ndarray]:
        space = self.envs[j].action_space
        if random_actions:
            unscaled = np.asarray(space.sample())
        else:
            unscaled, _ = self.policy.predict(obs, deterministic=self.deterministic)
        if not isinstance(space, spaces.Box):
            return unscaled, unscaled
        scaled = self.policy.scale_action(unscaled)
        if self.action_noise is not None:
            scaled = np.clip(scaled + self.action_noise[j](), -1, 1)
        return self.policy.unscale_action(scaled), scaled


def _was_restarted() -> bool:
    """True inside a Ray actor that Ray restarted after a crash."""
    try:
        import ray

        with warnings.catch_warnings():  # Ray deprecates an internal call of this property
            warnings.simplefilter("ignore")
            return bool(ray.is_initialized() and ray.get_runtime_context().was_current_actor_reconstructed)
    except Exception:  # noqa: BLE001 - outside Ray, or an older Ray without the attribute
        return False
