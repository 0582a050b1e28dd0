"""Demo/online buffer: sampled demo fraction, routing modes, executed actions, timeouts, demo loading."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium import spaces

from share_rl_algos import HILSAC, RLPD, DemoOnlineReplayBuffer, bytes_per_transition, with_interventions

OBS = spaces.Dict({"state": spaces.Box(-np.inf, np.inf, (3,), np.float32)})
ACT = spaces.Box(-1.0, 1.0, (2,), np.float32)


def add(buffer, value: float, intervention: bool, n_envs: int = 1, truncated: bool = False, done: bool = False):
    obs = {"state": np.full((n_envs, 3), value, np.float32)}
    infos = [{"intervention": intervention, "TimeLimit.truncated": truncated} for _ in range(n_envs)]
    buffer.add(obs, obs, np.full((n_envs, 2), 0.1, np.float32), np.zeros(n_envs, np.float32),
               np.full(n_envs, float(done or truncated), np.float32), infos)


@pytest.mark.parametrize("ratio", [0.0, 0.25, 0.5, 0.8, 1.0])
def test_sampled_demo_fraction_equals_demo_ratio(ratio) -> None:
    buffer = DemoOnlineReplayBuffer(1000, OBS, ACT, device="cpu", demo_ratio=ratio, intervention_routing="demo")
    for _ in range(50):
        add(buffer, 1.0, intervention=True)   # demos: state 1
        add(buffer, -1.0, intervention=False)  # online: state -1
    batch = buffer.sample(200)
    demo_fraction = float((batch.observations["state"][:, 0] > 0).float().mean())
    assert demo_fraction == pytest.approx(ratio, abs=1e-6)


def test_online_only_fallback_while_demos_are_empty() -> None:
    buffer = DemoOnlineReplayBuffer(100, OBS, ACT, device="cpu", demo_ratio=0.5)
    add(buffer, -1.0, intervention=False)
    assert buffer.split(64) == (0, 64)
    with pytest.raises(RuntimeError, match="empty"):
        DemoOnlineReplayBuffer(10, OBS, ACT, device="cpu").sample(4)


@pytest.mark.parametrize(("routing", "online", "demo"), [("online", 2, 0), ("online+demo", 2, 1), ("demo", 1, 1)])
def test_routing_puts_intervened_steps_where_it_says(routing, online, demo) -> None:
    buffer = DemoOnlineReplayBuffer(100, OBS, ACT, device="cpu", intervention_routing=routing)
    add(buffer, 0.0, intervention=False)
    add(buffer, 1.0, intervention=True)
    assert (buffer.online_size, buffer.demo_size) == (online, demo)


def test_vectorized_add_routes_per_env() -> None:
    buffer = DemoOnlineReplayBuffer(100, OBS, ACT, device="cpu", n_envs=2, intervention_routing="demo")
    obs = {"state": np.zeros((2, 3), np.float32)}
    buffer.add(obs, obs, np.zeros((2, 2), np.float32), np.zeros(2, np.float32), np.zeros(2, np.float32),
               [{"intervention": True}, {"intervention": False}])
    assert (buffer.online_size, buffer.demo_size) == (1, 1)


def test_timeouts_bootstrap() -> None:
    buffer = DemoOnlineReplayBuffer(100, OBS, ACT, device="cpu")
    add(buffer, 0.0, intervention=False, truncated=True)
    assert float(buffer.sample(1).dones[0]) == 0.0
    buffer = DemoOnlineReplayBuffer(100, OBS, ACT, device="cpu")
    add(buffer, 0.0, intervention=False, done=True)
    assert float(buffer.sample(1).dones[0]) == 1.0


def test_stored_action_is_the_clipped_scaled_executed_action() -> None:
    class Scripted(gym.Wrapper):
        """Reports a fixed executed action (as an intervention would), beyond the bounds on one axis."""

        def step(self, action):
            obs, r, te, tr, info = self.env.step(np.array([0.5]))
            info.update(intervention=True, executed_action=np.array([3.0], np.float32))  # Pendulum units: [-2, 2]
            return obs, r, te, tr, info

    env = Scripted(gym.make("Pendulum-v1"))
    for algo in (RLPD, HILSAC, with_interventions(__import__("stable_baselines3").TD3)):
        model = algo("MlpPolicy", env, buffer_size=100, learning_starts=1000)
        model.learn(5)
        stored = model.replay_buffer.actions[:5, 0, 0]
        np.testing.assert_allclose(stored, 1.0)  # scale_action(3.0) = 1.5 -> clipped to 1


def test_demo_loading_checks_shapes_bounds_and_transposes_images() -> None:
    space = spaces.Dict({"image": spaces.Box(0, 255, (3, 8, 8), np.uint8)})
    buffer = DemoOnlineReplayBuffer(10, space, ACT, device="cpu")
    hwc = {"image": np.random.default_rng(0).integers(0, 255, (4, 8, 8, 3), dtype=np.uint8)}
    n = buffer.add_demo_transitions(hwc, hwc, np.zeros((4, 2)), np.zeros(4), np.zeros(4, bool))
    assert n == 4
    np.testing.assert_array_equal(buffer.demo.observations["image"][0, 0], hwc["image"][0].transpose(2, 0, 1))
    with pytest.raises(ValueError, match=r"\[-1, 1\]"):
        buffer.add_demo_transitions(hwc, hwc, np.full((4, 2), 2.0), np.zeros(4), np.zeros(4, bool))
    with pytest.raises(ValueError, match="keys"):
        buffer.add_demo_transitions({"state": np.zeros((4, 3))}, hwc, np.zeros((4, 2)), np.zeros(4), np.zeros(4, bool))
    with pytest.raises(ValueError, match="per-step shape"):
        buffer.add_demo_transitions({"image": np.zeros((4, 5, 5, 3), np.uint8)}, hwc, np.zeros((4, 2)), np.zeros(4),
                                    np.zeros(4, bool))


def test_bytes_per_transition_and_bad_parameters() -> None:
    image = spaces.Dict({"image": spaces.Box(0, 255, (128, 128, 3), np.uint8)})
    assert bytes_per_transition(image, ACT) == 2 * 128 * 128 * 3 + 8 + 12
    with pytest.raises(ValueError, match="demo_ratio"):
        DemoOnlineReplayBuffer(10, OBS, ACT, demo_ratio=1.5)
    with pytest.raises(ValueError, match="intervention_routing"):
        DemoOnlineReplayBuffer(10, OBS, ACT, intervention_routing="both")
    with pytest.raises(TypeError, match="PPO"):
        with_interventions(__import__("stable_baselines3").PPO)


def _assert_same_storage(a, b) -> None:
    for part in ("online", "demo"):
        x, y = getattr(a, part), getattr(b, part)
        assert (x.pos, x.full, x.buffer_size) == (y.pos, y.full, y.buffer_size)
        for name in ("actions", "rewards", "dones", "timeouts"):
            np.testing.assert_array_equal(getattr(x, name), getattr(y, name))
        for name in ("observations", "next_observations"):
            for key in getattr(x, name):
                np.testing.assert_array_equal(getattr(x, name)[key], getattr(y, name)[key])


def test_pickle_writes_only_filled_rows_and_round_trips() -> None:
    import pickle

    big = spaces.Dict({"state": spaces.Box(-np.inf, np.inf, (256,), np.float32)})
    buffer = DemoOnlineReplayBuffer(5000, big, ACT, device="cpu", demo_buffer_size=5000)
    def add_row(b, t: int) -> None:
        obs = {"state": np.full((1, 256), t, np.float32)}
        b.add(obs, obs, np.full((1, 2), 0.1, np.float32), np.ones(1, np.float32), np.zeros(1, np.float32),
              [{"intervention": t % 3 == 0}])

    for t in range(30):
        add_row(buffer, t)
    blob = pickle.dumps(buffer)
    reserved = 2 * 2 * 5000 * 256 * 4  # two buffers, obs + next obs, float32
    assert len(blob) < reserved / 50, "the pickle should hold the 30 filled rows, not the 5000 reserved"
    loaded = pickle.loads(blob)
    _assert_same_storage(buffer, loaded)
    # The restored buffer keeps working: the next add lands where the original's would.
    for b in (buffer, loaded):
        add_row(b, 99)
    _assert_same_storage(buffer, loaded)


def test_pickle_of_a_wrapped_around_buffer_keeps_every_row() -> None:
    import pickle

    buffer = DemoOnlineReplayBuffer(8, OBS, ACT, device="cpu", demo_buffer_size=4)
    for t in range(13):
        add(buffer, float(t), intervention=t % 2 == 0)
    assert buffer.online.full and buffer.demo.full
    _assert_same_storage(buffer, pickle.loads(pickle.dumps(buffer)))


def test_an_old_whole_buffer_pickle_still_loads(monkeypatch) -> None:
    import pickle

    buffer = DemoOnlineReplayBuffer(20, OBS, ACT, device="cpu")
    add(buffer, 1.0, intervention=True)
    add(buffer, 2.0, intervention=False)
    with monkeypatch.context() as m:  # write the format of before packing: the inner buffers whole
        m.setattr(DemoOnlineReplayBuffer, "__getstate__", lambda self: self.__dict__.copy())
        old_blob = pickle.dumps(buffer)
    loaded = pickle.loads(old_blob)
    _assert_same_storage(buffer, loaded)
    assert loaded.online.observations["state"] is not buffer.online.observations["state"]


def test_pickle_round_trips_a_box_observation_buffer() -> None:
    import pickle

    box = spaces.Box(-np.inf, np.inf, (4,), np.float32)
    buffer = DemoOnlineReplayBuffer(50, box, ACT, device="cpu", demo_buffer_size=50)
    for t in range(7):
        obs = np.full((1, 4), t, np.float32)
        buffer.add(obs, obs + 1, np.zeros((1, 2), np.float32), np.ones(1, np.float32), np.zeros(1, np.float32),
                   [{"intervention": t % 2 == 0}])
    loaded = pickle.loads(pickle.dumps(buffer))
    for part in ("online", "demo"):
        x, y = getattr(buffer, part), getattr(loaded, part)
        assert x.pos == y.pos and y.observations.shape == x.observations.shape
        np.testing.assert_array_equal(x.observations, y.observations)
        np.testing.assert_array_equal(x.next_observations, y.next_observations)


def test_pack_buffer_refuses_memory_optimized_buffers() -> None:
    from stable_baselines3.common.buffers import ReplayBuffer

    from share_rl_algos.common.buffers import pack_buffer

    box = spaces.Box(-1.0, 1.0, (3,), np.float32)
    with pytest.raises(ValueError, match="optimize_memory_usage"):
        pack_buffer(ReplayBuffer(10, box, ACT, device="cpu", optimize_memory_usage=True,
                                 handle_timeout_termination=False))
