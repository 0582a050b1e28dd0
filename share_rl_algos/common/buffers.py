"""Demo + online replay with symmetric sampling (RLPD) and configurable intervention routing.

Use through SB3's extension point::

    model = RLPD("MultiInputPolicy", env, replay_buffer_class=DemoOnlineReplayBuffer,
                 replay_buffer_kwargs={"demo_ratio": 0.5, "intervention_routing": "online+demo"})

Each batch takes ``round(demo_ratio * batch_size)`` transitions from the demo buffer and the
rest from the online buffer (online only while the demo buffer is empty, demo only while the
online buffer is). Intervened steps (``info["intervention"]``) go where ``intervention_routing``
says: ``"online"`` (SERL), ``"online+demo"`` (HIL-SERL, LeRobot, the SHaRe-RL code) or ``"demo"``
(HG-DAgger style). Timeouts bootstrap (``info["TimeLimit.truncated"]``, SB3's convention).

Memory: a transition stores obs and next obs; a 128 x 128 x 3 uint8 image costs 98 KB per
transition, so image buffers need an explicit, small ``buffer_size`` (SB3's 1e6 default would be
98 GB) - :data:`bytes_per_transition` tells the cost for a space. Pickling (SB3's
``save_replay_buffer``, checkpoints) writes only the filled rows of each inner buffer, so a
checkpoint costs what was collected, not what was reserved (a 20k-row demo buffer holding 20
demos pickled at 350 MB before). :func:`non_finite_fields` is the load-time check for NaN / inf in
the filled rows (checkpoints run it on every resume).
"""

from __future__ import annotations

from typing import Any

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3.common.buffers import DictReplayBuffer, ReplayBuffer
from stable_baselines3.common.type_aliases import DictReplayBufferSamples, ReplayBufferSamples
from stable_baselines3.common.vec_env import VecNormalize

from share_rl_algos.vision.features import SHIFTED_KEY
from share_rl_algos.vision.replay import ShiftedMapReplayBuffer, has_shifted_maps

ROUTINGS = ("online", "online+demo", "demo")
_ROW_ARRAYS = ("observations", "next_observations", "actions", "rewards", "dones", "timeouts")
_PACKED = "_packed_rows"


def _map_arrays(value, fn):
    return {k: fn(v) for k, v in value.items()} if isinstance(value, dict) else fn(value)


def pack_buffer(buffer: ReplayBuffer) -> dict:
    """The pickle state of an SB3 buffer with its storage cut to the filled rows."""
    if getattr(buffer, "optimize_memory_usage", False):
        # There the next obs of row pos-1 lives in observations[pos], past the cut.
        raise ValueError("pack_buffer does not support optimize_memory_usage=True buffers")
    state = buffer.__dict__.copy()
    rows = buffer.buffer_size if buffer.full else buffer.pos
    for name in _ROW_ARRAYS:
        if isinstance(state.get(name), (np.ndarray, dict)):
            state[name] = _map_arrays(state[name], lambda a: a[:rows])
    return {_PACKED: rows, "cls": type(buffer), "state": state}


def unpack_buffer(packed: dict) -> ReplayBuffer:
    """Inverse of :func:`pack_buffer`: storage grown back to ``buffer_size`` rows (zeros past the filled ones)."""
    buffer = packed["cls"].__new__(packed["cls"])
    state = packed["state"]

    def grow(a: np.ndarray) -> np.ndarray:
        full = np.zeros((state["buffer_size"], *a.shape[1:]), dtype=a.dtype)
        full[: len(a)] = a
        return full

    for name in _ROW_ARRAYS:
        if isinstance(state.get(name), (np.ndarray, dict)):
            state[name] = _map_arrays(state[name], grow)
    buffer.__dict__.update(state)
    return buffer


_CHECKED_ARRAYS = ("observations", "next_observations", "actions", "rewards")


def non_finite_fields(buffer: ReplayBuffer) -> list[str]:
    """The filled-row arrays of ``buffer`` holding NaN or inf, each as ``"name (first bad row r)"``.

    Only the filled rows are read (a vectorised ``np.isfinite`` per array; integer arrays such as
    uint8 images cannot hold non-finite values and are skipped). A :class:`DemoOnlineReplayBuffer`
    reports its inner buffers' fields as ``online.<name>`` / ``demo.<name>``. Empty when all finite.
    """
    if isinstance(buffer, DemoOnlineReplayBuffer):
        return [f"{part}.{field}" for part in ("online", "demo") for field in non_finite_fields(getattr(buffer, part))]
    rows = buffer.buffer_size if buffer.full else buffer.pos
    bad: list[str] = []
    if rows == 0:
        return bad
    for name in _CHECKED_ARRAYS:
        value = getattr(buffer, name, None)
        arrays = value.items() if isinstance(value, dict) else [(None, value)]
        for key, a in arrays:
            if not isinstance(a, np.ndarray) or not np.issubdtype(a.dtype, np.floating):
                continue
            filled = a[:rows]
            finite = np.isfinite(filled.reshape(len(filled), -1)).all(axis=1)
            if not finite.all():
                label = name if key is None else f"{name}[{key!r}]"
                bad.append(f"{label} (first bad row {int(np.argmin(finite))})")
    return bad


def bytes_per_transition(observation_space: spaces.Space, action_space: spaces.Box) -> int:
    """Storage of one transition (obs + next obs + action + reward/done/timeout) in bytes, as the buffers
    of :class:`DemoOnlineReplayBuffer` keep it (the next observation without its shifted maps, see
    :class:`~share_rl_algos.vision.replay.ShiftedMapReplayBuffer`)."""
    def size(space: spaces.Space) -> int:
        return int(np.prod(space.shape)) * np.dtype(space.dtype).itemsize

    if isinstance(observation_space, spaces.Dict):
        obs = sum(size(s) for s in observation_space.spaces.values())
        next_obs = obs - (size(observation_space[SHIFTED_KEY]) if has_shifted_maps(observation_space) else 0)
    else:
        obs = next_obs = size(observation_space)
    return obs + next_obs + size(action_space) + 3 * 4


def inner_buffer_class(observation_space: spaces.Space) -> type[ReplayBuffer]:
    """The SB3 buffer class for this space: random-shift maps drawn at sampling time when the observations
    carry them (:class:`~share_rl_algos.vision.replay.ShiftedMapReplayBuffer`), else SB3's own."""
    if has_shifted_maps(observation_space):
        return ShiftedMapReplayBuffer
    return DictReplayBuffer if isinstance(observation_space, spaces.Dict) else ReplayBuffer


class DemoOnlineReplayBuffer(ReplayBuffer):
    """Two SB3 buffers (demo, online) behind SB3's ``ReplayBuffer`` interface.

    :param buffer_size: capacity of the online buffer (transitions).
    :param observation_space: observation space (``Dict`` or ``Box``).
    :param action_space: action space.
    :param device: torch device of sampled batches.
    :param n_envs: number of parallel envs feeding ``add``.
    :param optimize_memory_usage: unsupported (SB3's trick does not apply to two buffers); must be False.
    :param handle_timeout_termination: bootstrap on timeouts (default True).
    :param demo_ratio: fraction of each batch drawn from the demo buffer, in [0, 1].
    :param demo_buffer_size: capacity of the demo buffer.
    :param intervention_routing: ``"online"``, ``"online+demo"`` or ``"demo"``.
    """

    def __init__(
        self,
        buffer_size: int,
        observation_space: spaces.Space,
        action_space: spaces.Box,
        device: th.device | str = "auto",
        n_envs: int = 1,
        optimize_memory_usage: bool = False,
        handle_timeout_termination: bool = True,
        demo_ratio: float = 0.5,
        demo_buffer_size: int = 20_000,
        intervention_routing: str = "online+demo",
    ) -> None:
        if optimize_memory_usage:
            raise ValueError("DemoOnlineReplayBuffer does not support optimize_memory_usage=True")
        if not 0.0 <= float(demo_ratio) <= 1.0:
            raise ValueError(f"demo_ratio must be in [0, 1], got {demo_ratio}")
        if intervention_routing not in ROUTINGS:
            raise ValueError(f"unknown intervention_routing {intervention_routing!r}; valid: {ROUTINGS}")
        if buffer_size < 1 or demo_buffer_size < 1:
            raise ValueError(f"buffer sizes must be >= 1, got {buffer_size} and {demo_buffer_size}")
        # BaseBuffer bookkeeping only: the data lives in the two inner buffers.
        super(ReplayBuffer, self).__init__(buffer_size, observation_space, action_space, device, n_envs=n_envs)
        self.demo_ratio = float(demo_ratio)
        self.intervention_routing = intervention_routing
        self.handle_timeout_termination = handle_timeout_termination
        self.optimize_memory_usage = False
        inner = inner_buffer_class(observation_space)
        kwargs = dict(device=device, n_envs=1, handle_timeout_termination=handle_timeout_termination)
        self.online = inner(buffer_size, observation_space, action_space, **kwargs)
        self.demo = inner(demo_buffer_size, observation_space, action_space, **kwargs)
        self.routed = {"online": 0, "demo": 0, "interventions": 0}

    # ------------------------------------------------------------------ pickling

    def __getstate__(self) -> dict:
        state = self.__dict__.copy()
        state["online"], state["demo"] = pack_buffer(self.online), pack_buffer(self.demo)
        return state

    def __setstate__(self, state: dict) -> None:
        for name in ("online", "demo"):
            # Pickles written before packing hold the inner buffers whole: those load as they are.
            if isinstance(state[name], dict) and _PACKED in state[name]:
                state[name] = unpack_buffer(state[name])
        self.__dict__.update(state)

    # ------------------------------------------------------------------ sizes

    def size(self) -> int:
        return self.online.size() + self.demo.size()

    @property
    def online_size(self) -> int:
        return self.online.size()

    @property
    def demo_size(self) -> int:
        return self.demo.size()

    def reset(self) -> None:
        self.online.reset()
        self.demo.reset()

    # ------------------------------------------------------------------ adding

    def add(self, obs, next_obs, action, reward, done, infos: list[dict[str, Any]]) -> None:
        """Add one step of ``n_envs`` envs, routing each env's transition by its intervention flag."""
        for i, info in enumerate(infos):
            row = (self._row(obs, i), self._row(next_obs, i), action[i : i + 1], reward[i : i + 1], done[i : i + 1], [info])
            intervened = bool(info.get("intervention", False))
            self.routed["interventions"] += int(intervened)
            to_online = not intervened or self.intervention_routing in ("online", "online+demo")
            to_demo = intervened and self.intervention_routing in ("online+demo", "demo")
            if to_online:
                self.online.add(*row)
                self.routed["online"] += 1
            if to_demo:
                self.demo.add(*row)
                self.routed["demo"] += 1

    @staticmethod
    def _row(obs, i: int):
        if isinstance(obs, dict):
            return {k: v[i : i + 1] for k, v in obs.items()}
        return obs[i : i + 1]

    def add_demo_transitions(self, observations, next_observations, actions, rewards, terminations,
                             truncations=None) -> int:
        """Bulk-load demonstrations (e.g. ``share_rl_envs.hil.datasets.load_transitions``).

        Actions must already be in [-1, 1] policy units; images are transposed to the buffer's
        layout (SB3 stores them channel-first) when needed. Truncated-but-not-terminated steps
        bootstrap. Returns the number of transitions added.
        """
        actions = np.asarray(actions, dtype=np.float32)
        if actions.ndim != 2 or actions.shape[1:] != self.action_space.shape:
            raise ValueError(f"demo actions have shape {actions.shape}, the buffer expects (N, *{self.action_space.shape})")
        if np.any(np.abs(actions) > 1.0 + 1e-6):
            raise ValueError(f"demo actions must lie in [-1, 1] (policy units); max |a| = {np.abs(actions).max():.3f}")
        obs = self._match_layout(observations, "observations")
        nxt = self._match_layout(next_observations, "next_observations")
        terminations = np.asarray(terminations, dtype=bool)
        truncations = np.zeros_like(terminations) if truncations is None else np.asarray(truncations, dtype=bool)
        rewards = np.asarray(rewards, dtype=np.float32)
        for t in range(len(actions)):
            done = np.array([terminations[t] or truncations[t]])
            info = [{"TimeLimit.truncated": bool(truncations[t] and not terminations[t])}]
            self.demo.add(self._row(obs, t), self._row(nxt, t), actions[t : t + 1], rewards[t : t + 1], done, info)
        return len(actions)

    def _match_layout(self, data, name: str):
        space = self.observation_space
        if isinstance(space, spaces.Dict):
            if not isinstance(data, dict) or set(data) != set(space.spaces):
                raise ValueError(f"demo {name} keys {sorted(data) if isinstance(data, dict) else type(data).__name__} "
                                 f"do not match the observation space keys {sorted(space.spaces)}")
            return {k: self._match_array(np.asarray(v), space.spaces[k], f"{name}[{k!r}]") for k, v in data.items()}
        return self._match_array(np.asarray(data), space, name)

    @staticmethod
    def _match_array(arr: np.ndarray, space: spaces.Box, name: str) -> np.ndarray:
        if arr.shape[1:] == space.shape:
            return arr
        if arr.ndim == 4 and arr.shape[1:] == (space.shape[1], space.shape[2], space.shape[0]):
            return np.ascontiguousarray(arr.transpose(0, 3, 1, 2))  # HWC demos -> CHW buffer
        raise ValueError(f"demo {name} has per-step shape {arr.shape[1:]}, the buffer expects {space.shape}")

    # ------------------------------------------------------------------ sampling

    def split(self, batch_size: int) -> tuple[int, int]:
        """How many of a batch come from (demo, online)."""
        n_demo, n_online = self.demo.size(), self.online.size()
        if n_demo == 0 and n_online == 0:
            raise RuntimeError("cannot sample from an empty replay buffer (no demos and no online data yet)")
        if n_demo == 0:
            return 0, batch_size
        if n_online == 0:
            return batch_size, 0
        k = int(round(self.demo_ratio * batch_size))
        return k, batch_size - k

    def sample(self, batch_size: int, env: VecNormalize | None = None):
        n_demo, n_online = self.split(batch_size)
        parts = []
        if n_demo:
            parts.append(self.demo.sample(n_demo, env))
        if n_online:
            parts.append(self.online.sample(n_online, env))
        if len(parts) == 1:
            return parts[0]
        a, b = parts
        cat = lambda x, y: th.cat([x, y], dim=0)  # noqa: E731
        if isinstance(a, DictReplayBufferSamples):
            return DictReplayBufferSamples(
                {k: cat(a.observations[k], b.observations[k]) for k in a.observations}, cat(a.actions, b.actions),
                {k: cat(a.next_observations[k], b.next_observations[k]) for k in a.next_observations},
                cat(a.dones, b.dones), cat(a.rewards, b.rewards),
            )
        return ReplayBufferSamples(cat(a.observations, b.observations), cat(a.actions, b.actions),
                                   cat(a.next_observations, b.next_observations), cat(a.dones, b.dones),
                                   cat(a.rewards, b.rewards))
