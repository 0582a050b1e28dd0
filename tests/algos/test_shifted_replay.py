"""ShiftedMapReplayBuffer: one of a row's K + 1 maps per sampled row, next observations unshifted."""

from __future__ import annotations

import pickle

import numpy as np
import pytest
import torch as th
from gymnasium import spaces
from stable_baselines3.common.buffers import DictReplayBuffer

from share_rl_algos import DemoOnlineReplayBuffer, bytes_per_transition
from share_rl_algos.common.buffers import inner_buffer_class
from share_rl_algos.vision.features import FEATURE_KEY, SHIFTED_KEY
from share_rl_algos.vision.replay import ShiftedMapReplayBuffer

K, MAP = 2, (3, 2, 2)
SPACE = spaces.Dict({
    FEATURE_KEY: spaces.Box(-np.inf, np.inf, MAP, np.float32),
    SHIFTED_KEY: spaces.Box(-np.inf, np.inf, (K, *MAP), np.float32),
    "state": spaces.Box(-np.inf, np.inf, (2,), np.float32),
})
ACT = spaces.Box(-1.0, 1.0, (1,), np.float32)


def observation(row: int, next_: bool = False) -> dict[str, np.ndarray]:
    """Map j of row r filled with 100 r + 10 j (+ 5 for the next observation); state = (r, next)."""
    base = 100.0 * row + (5.0 if next_ else 0.0)
    return {FEATURE_KEY: np.full((1, *MAP), base, np.float32),
            SHIFTED_KEY: np.stack([np.full(MAP, base + 10.0 * (j + 1), np.float32) for j in range(K)])[None],
            "state": np.array([[row, float(next_)]], np.float32)}


def filled(buffer, rows: int = 20):
    for r in range(rows):
        buffer.add(observation(r), observation(r, next_=True), np.zeros((1, 1), np.float32),
                   np.zeros(1, np.float32), np.zeros(1, np.float32), [{}])
    return buffer


def test_each_row_gets_one_of_its_maps_and_the_next_observation_its_unshifted_map() -> None:
    np.random.seed(0)
    buffer = filled(ShiftedMapReplayBuffer(50, SPACE, ACT, device="cpu"))
    batch = buffer.sample(2000)
    assert set(batch.observations) == set(batch.next_observations) == {FEATURE_KEY, "state"}
    rows = batch.observations["state"][:, 0]
    fmap = batch.observations[FEATURE_KEY]
    assert fmap.shape == (2000, *MAP) and bool((fmap == fmap[:, :1, :1, :1]).all())  # one whole map per row
    choice = (fmap[:, 0, 0, 0] - 100.0 * rows) / 10.0
    assert set(choice.tolist()) == {0.0, 1.0, 2.0}  # the unshifted map and both shifted ones, nothing else
    counts = th.bincount(choice.long(), minlength=K + 1).float() / len(choice)
    assert th.allclose(counts, th.full((K + 1,), 1.0 / (K + 1)), atol=0.04)  # drawn uniformly
    th.testing.assert_close(batch.next_observations["state"][:, 0], rows)  # the same transition's next obs
    th.testing.assert_close(batch.next_observations[FEATURE_KEY][:, 0, 0, 0], 100.0 * rows + 5.0)


def test_the_next_observations_shifted_maps_are_not_stored() -> None:
    buffer = ShiftedMapReplayBuffer(10, SPACE, ACT, device="cpu")
    assert SHIFTED_KEY in buffer.observations and SHIFTED_KEY not in buffer.next_observations
    per_map = int(np.prod(MAP)) * 4
    assert bytes_per_transition(SPACE, ACT) == (K + 1) * per_map + per_map + 2 * 2 * 4 + 4 + 3 * 4


def test_demo_online_buffer_draws_the_maps_in_both_halves_and_survives_pickling() -> None:
    buffer = DemoOnlineReplayBuffer(50, SPACE, ACT, device="cpu", demo_buffer_size=50)
    assert isinstance(buffer.online, ShiftedMapReplayBuffer) and isinstance(buffer.demo, ShiftedMapReplayBuffer)
    filled(buffer, 10)
    obs = {k: np.concatenate([observation(r)[k] for r in range(5)]) for k in SPACE.spaces}
    nxt = {k: np.concatenate([observation(r, True)[k] for r in range(5)]) for k in SPACE.spaces}
    buffer.add_demo_transitions(obs, nxt, np.zeros((5, 1), np.float32), np.zeros(5), np.zeros(5))
    restored = pickle.loads(pickle.dumps(buffer))
    assert restored.demo_size == 5 and restored.online_size == 10
    batch = restored.sample(64)
    assert SHIFTED_KEY not in batch.observations and batch.observations[FEATURE_KEY].shape == (64, *MAP)


def test_spaces_without_shifts_keep_sb3s_buffers_and_a_wrong_space_is_refused() -> None:
    plain = spaces.Dict({k: s for k, s in SPACE.spaces.items() if k != SHIFTED_KEY})
    assert inner_buffer_class(plain) is DictReplayBuffer and inner_buffer_class(SPACE) is ShiftedMapReplayBuffer
    with pytest.raises(ValueError, match="image_shifts"):
        ShiftedMapReplayBuffer(10, plain, ACT, device="cpu")
    with pytest.raises(ValueError, match="optimize_memory_usage"):
        ShiftedMapReplayBuffer(10, SPACE, ACT, device="cpu", optimize_memory_usage=True)
