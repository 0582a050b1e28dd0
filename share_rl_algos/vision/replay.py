"""Random-shift augmentation at sampling time: one feature map per sampled row, from the buffer.

With ``image_shifts = K`` every observation carries its frame's unshifted map
(``image_features``, ``(C, h, w)``) and K maps of randomly shifted copies (``image_features_shifted``,
``(K, C, h, w)``; :class:`~share_rl_algos.vision.EncodedImageWrapper`). SB3's ``DictReplayBuffer``
would store all K + 1 maps for the observation *and* the next observation and hand all of them to
every gradient step, where :class:`~share_rl_algos.vision.SpatialEmbeddingExtractor` keeps one.
:class:`ShiftedMapReplayBuffer` makes that choice when it samples:

- ``observations["image_features"]`` is one of the row's K + 1 maps, drawn uniformly per row (the
  unshifted one included, as the extractor draws); actor and critic losses of a gradient step see
  the same draw (DrQ augments a batch once, Kostrikov et al. 2020);
- ``next_observations["image_features"]`` is the unshifted map: the TD target's critic reads it in
  eval mode, and the next action is the one the policy would take on the frame it saw;
- neither carries ``image_features_shifted``, so the extractor reads the map it is given.

Storage: the next observation's shifted maps are never read and are not kept (K maps per row
fewer); a batch moves 2 maps per row instead of 2 (K + 1).
"""

from __future__ import annotations

from typing import Any

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3.common.buffers import DictReplayBuffer
from stable_baselines3.common.type_aliases import DictReplayBufferSamples
from stable_baselines3.common.vec_env import VecNormalize

from share_rl_algos.vision.features import FEATURE_KEY, SHIFTED_KEY


def has_shifted_maps(observation_space: spaces.Space) -> bool:
    """Whether observations of this space carry shifted feature maps (random-shift augmentation is on)."""
    return isinstance(observation_space, spaces.Dict) and SHIFTED_KEY in observation_space.spaces


class ShiftedMapReplayBuffer(DictReplayBuffer):
    """SB3's ``DictReplayBuffer`` for observations with shifted feature maps: each sampled row's
    ``image_features`` is one of its K + 1 maps, drawn when sampled (module docstring).

    Arguments as SB3's ``DictReplayBuffer``; ``observation_space`` must hold ``image_features`` and
    ``image_features_shifted``. The draws use NumPy's global generator, as SB3's row sampling does
    (``set_random_seed`` seeds both).

    :raises ValueError: the space has no shifted maps, or ``optimize_memory_usage`` (the next
        observation is the next row's observation there, whose shifted maps this buffer keeps).
    """

    def __init__(self, buffer_size: int, observation_space: spaces.Dict, action_space: spaces.Space,
                 device: th.device | str = "auto", n_envs: int = 1, optimize_memory_usage: bool = False,
                 handle_timeout_termination: bool = True) -> None:
        if not has_shifted_maps(observation_space) or FEATURE_KEY not in observation_space.spaces:
            raise ValueError(f"ShiftedMapReplayBuffer needs a Dict space with {FEATURE_KEY!r} and {SHIFTED_KEY!r} "
                             f"(EncodedImageWrapper with image_shifts > 0), got {observation_space}; use "
                             "DictReplayBuffer without shifts")
        if optimize_memory_usage:
            raise ValueError("ShiftedMapReplayBuffer does not support optimize_memory_usage=True")
        super().__init__(buffer_size, observation_space, action_space, device=device, n_envs=n_envs,
                         optimize_memory_usage=False, handle_timeout_termination=handle_timeout_termination)
        # never read (next observations are sampled unshifted); SB3's add() stores only the keys present here
        del self.next_observations[SHIFTED_KEY]
        self.image_shifts = int(observation_space[SHIFTED_KEY].shape[0])

    def _get_samples(self, batch_inds: np.ndarray, env: VecNormalize | None = None) -> DictReplayBufferSamples:
        n = len(batch_inds)
        env_indices = np.random.randint(0, high=self.n_envs, size=(n,))
        pick = np.random.randint(0, self.image_shifts + 1, size=(n,))  # 0: the unshifted map
        obs: dict[str, Any] = {}
        for key, stored in self.observations.items():
            if key == SHIFTED_KEY:
                continue
            if key == FEATURE_KEY:
                fmap = np.empty((n, *stored.shape[2:]), dtype=stored.dtype)
                plain, shifted = pick == 0, pick > 0
                fmap[plain] = stored[batch_inds[plain], env_indices[plain]]
                fmap[shifted] = self.observations[SHIFTED_KEY][batch_inds[shifted], env_indices[shifted],
                                                               pick[shifted] - 1]
                obs[key] = fmap
            else:
                obs[key] = stored[batch_inds, env_indices]
        next_obs = {key: stored[batch_inds, env_indices] for key, stored in self.next_observations.items()}
        obs, next_obs = self._normalize_obs(obs, env), self._normalize_obs(next_obs, env)
        # every array here is a fresh gather (fancy indexing): torch can take it without SB3's copy
        dones = self.dones[batch_inds, env_indices] * (1 - self.timeouts[batch_inds, env_indices])
        rewards = self._normalize_reward(self.rewards[batch_inds, env_indices].reshape(-1, 1), env)

        def tensor(array: np.ndarray) -> th.Tensor:
            return self.to_torch(array, copy=False)

        return DictReplayBufferSamples(
            observations={key: tensor(v) for key, v in obs.items()},
            actions=tensor(self.actions[batch_inds, env_indices]),
            next_observations={key: tensor(v) for key, v in next_obs.items()},
            dones=tensor(dones).reshape(-1, 1), rewards=tensor(rewards),
        )
