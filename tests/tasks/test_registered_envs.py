"""One parametrised suite over the registered ShareRL/* ids (the table in share_rl_envs/registration.py):
every id of every version resets and steps; the newest ids also pass the checkers and stay deterministic."""

from __future__ import annotations

import pickle
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gym_check_env
from stable_baselines3.common.env_checker import check_env as sb3_check_env

import share_rl_envs
from share_rl_envs.registration import OutdatedEnvWarning
from share_rl_envs.sim.scene import LOCAL_VIEW

NEWEST_IDS = share_rl_envs.ENV_IDS
OLD_IDS = tuple(i for i in share_rl_envs.ALL_ENV_IDS if i not in NEWEST_IDS)


def test_every_registered_shareRL_id_is_tested() -> None:
    registered = {k for k in gym.registry if k.startswith("ShareRL/")}
    assert registered == set(share_rl_envs.ALL_ENV_IDS)
    assert set(NEWEST_IDS) < registered and OLD_IDS, "old versions stay registered beside the newest"


@pytest.mark.parametrize("env_id", share_rl_envs.ALL_ENV_IDS)
def test_every_id_of_every_version_resets_and_steps(env_id: str) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", OutdatedEnvWarning)
        env = gym.make(env_id, vision=False)
    obs, info = env.reset(seed=0)
    env.action_space.seed(0)
    assert env.observation_space.contains(obs) and info["is_success"] is False
    for _ in range(3):
        obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
        assert env.observation_space.contains(obs) and np.isfinite(reward)
    env.close()


@pytest.mark.parametrize("env_id", NEWEST_IDS)
def test_gymnasium_and_sb3_checkers_pass(env_id: str) -> None:
    env = gym.make(env_id, render_mode="rgb_array", render_size=64)
    gym_check_env(env.unwrapped, skip_render_check=False)
    sb3_check_env(env.unwrapped, warn=False)
    env.close()


def rollout(env, seed: int, actions: np.ndarray):
    obs, info = env.reset(seed=seed)
    trace = [(obs, 0.0, info)]
    for action in actions:
        obs, reward, terminated, truncated, info = env.step(action)
        trace.append((obs, reward, info))
        if terminated or truncated:
            break
    return trace


def assert_same(a, b) -> None:
    if isinstance(a, dict):
        assert a.keys() == b.keys()
        for key in a:
            assert_same(a[key], b[key])
    elif isinstance(a, (tuple, list)):
        assert len(a) == len(b)
        for x, y in zip(a, b):
            assert_same(x, y)
    elif isinstance(a, np.ndarray):
        np.testing.assert_array_equal(a, b)
    else:
        assert a == b


@pytest.mark.parametrize("env_id", NEWEST_IDS)
def test_seeded_determinism(env_id: str) -> None:
    actions = np.random.default_rng(0).uniform(-1, 1, (12, gym.make(env_id).action_space.shape[0]))
    runs = []
    for _ in range(2):
        env = gym.make(env_id)
        runs.append(rollout(env, 5, actions))
        env.close()
    assert len(runs[0]) == len(runs[1])
    for step_a, step_b in zip(*runs):
        assert_same(step_a, step_b)
    other = rollout(gym.make(env_id), 6, actions)
    first, changed = runs[0][0][0], other[0][0]
    assert any(not np.array_equal(first[k], changed[k]) for k in first), "the seed must change the reset"


@pytest.mark.parametrize("env_id", ["ShareRL/HanDD-AMP-v1", "ShareRL/HanDD-6DoF-v1"])
def test_pickling_round_trip_continues_identically(env_id: str) -> None:
    env = gym.make(env_id)
    env.reset(seed=1)
    env.step(env.action_space.sample())
    clone = pickle.loads(pickle.dumps(env.unwrapped))  # EzPickle: rebuilt from the constructor kwargs
    obs_a, _ = env.unwrapped.reset(seed=3)
    obs_b, _ = clone.reset(seed=3)
    assert_same(obs_a, obs_b)


def test_async_vector_env_with_two_workers() -> None:
    # "spawn" (or "forkserver"): a forked child cannot create an EGL context once its parent has one.
    # Spawned workers start empty: the "module:id" form imports share_rl_envs (which registers the ids).
    envs = gym.vector.AsyncVectorEnv([lambda: gym.make("share_rl_envs:ShareRL/HanDD-AMP-v1") for _ in range(2)], context="spawn")
    try:
        obs, _ = envs.reset(seed=[0, 1])
        assert obs["image"].shape == (2, 128, 128, 3)
        for _ in range(3):
            obs, rewards, terminated, truncated, infos = envs.step(envs.action_space.sample())
        assert obs["state"].shape == (2, 2, 9) and rewards.shape == (2,)
        assert not np.array_equal(obs["state"][0], obs["state"][1])
    finally:
        envs.close()


def test_info_carries_the_documented_keys_every_step() -> None:
    env = gym.make("ShareRL/HanDD-AMP-v1", vision=False)
    _, info = env.reset(seed=0)
    action = np.array([2.0, -0.3, 0.1])  # out of range on x: clipped
    _, _, _, _, step_info = env.step(action)
    for key in ("is_success", "primitive", "cycle_time", "reward_sparse", "reward_dense", "max_abs_wrench",
                "active_limits", "executed_action", "intervention", "sim_unstable"):
        assert key in step_info and key in info
    assert info.keys() == step_info.keys(), "reset and step infos share keys (dataset writers need this)"
    np.testing.assert_allclose(step_info["executed_action"], [1.0, -0.3, 0.1], rtol=1e-6)
    step_info["executed_action"][0] = 99.0
    assert step_info["primitive"] == "AMP2_insert" and step_info["intervention"] is False
    assert step_info["cycle_time"] > info["cycle_time"] > 0.0  # the approach counts


@pytest.mark.parametrize("bad", [np.array([np.nan, 0, 0]), np.array([np.inf, 0, 0])])
def test_non_finite_actions_raise(bad) -> None:
    env = gym.make("ShareRL/HanDD-AMP-v1", vision=False)
    env.reset(seed=0)
    with pytest.raises(ValueError, match="finite"):
        env.step(bad)


def test_wrong_action_shape_names_the_axes() -> None:
    env = gym.make("ShareRL/HanDD-AMP-v1", vision=False)
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"shape \(3,\) \(x, y, c\)"):
        env.step(np.zeros(6))


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"connector": "hanq"}, r"unknown connector 'hanq'; valid choices: \['handd', 'twin_key', 'wide'\]"),
        ({"limiter": "soft"}, "unknown limiter 'soft'"),
        ({"reward": "shaped"}, "unknown reward 'shaped'"),
        ({"render_mode": "video"}, "unknown render_mode"),
        ({"image_size": 8}, "image_size"),
        ({"clearance": 5e-3}, "clearance"),
    ],
)
def test_bad_constructor_arguments(kwargs, match) -> None:
    with pytest.raises(ValueError, match=match):
        gym.make("ShareRL/HanDD-AMP-v1", **kwargs)


def test_human_render_without_display_fails_clearly(monkeypatch) -> None:
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    with pytest.raises(RuntimeError, match="needs a display"):
        gym.make("ShareRL/HanDD-AMP-v1", render_mode="human")


def test_no_vision_variant_drops_the_image() -> None:
    env = gym.make("ShareRL/HanDD-AMP-NoVision-v1")
    obs, _ = env.reset(seed=0)
    assert "image" not in obs and set(obs) == {"state", "wrench"}


def test_rgb_array_render() -> None:
    env = gym.make("ShareRL/HanDD-AMP-v1", render_mode="rgb_array", render_size=96, vision=False)
    env.reset(seed=0)
    frame = env.render()
    assert frame.shape == (96, 96, 3) and frame.dtype == np.uint8 and frame.std() > 5


#: The start of each version's change note, as the warnings quote it.
CHANGE = {0: "beside the housing", 1: "the paper's cycle time", 2: "the wrist image is the paper's local view"}


@pytest.mark.parametrize("old_id", OLD_IDS)
def test_old_ids_make_an_env_and_warn_naming_the_newest_and_the_change(old_id: str) -> None:
    newest = old_id[: old_id.rindex("-v")] + f"-v{share_rl_envs.registration.NEWEST_VERSION}"
    version = int(old_id[old_id.rindex("-v") + 2:])
    with pytest.warns(OutdatedEnvWarning, match=rf"{old_id} .*newest version is {newest}\..*{CHANGE[version]}"):
        env = gym.make(old_id)
    config = env.unwrapped.sim.config
    assert config.require_in_slot is (version > 0)
    assert config.scene.camera_crop is None, "every version before v3 renders the full wrist view"
    if version < 2:
        assert config.ft_bandwidth_hz is None and config.force_speed_limit is None and not env.unwrapped.paper_cycle_time
    else:
        assert config.ft_bandwidth_hz is not None and config.force_speed_limit is not None and env.unwrapped.paper_cycle_time
    env.close()


def test_the_named_v0_id_warns_naming_every_newer_version() -> None:
    with pytest.warns(OutdatedEnvWarning, match="ShareRL/HanDD-AMP-v3.*v1: .*v2: .*v3: "):
        gym.make("ShareRL/HanDD-AMP-v0").close()


def test_the_named_v2_id_warns_naming_only_v3() -> None:
    with pytest.warns(OutdatedEnvWarning, match=r"ShareRL/Wide-6DoF-v2 \(camera_crop=None\).*newest version is "
                                                r"ShareRL/Wide-6DoF-v3\. Changed since: v3: [^;]*\.$") as record:
        gym.make("ShareRL/Wide-6DoF-v2").close()
    assert "v2: " not in str(record[0].message)


@pytest.mark.parametrize("env_id", NEWEST_IDS)
def test_newest_ids_do_not_warn(env_id: str) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("error", OutdatedEnvWarning)
        env = gym.make(env_id, vision=False)
    config = env.unwrapped.sim.config
    assert config.require_in_slot is True and config.scene.camera_crop == LOCAL_VIEW
    env.close()


@pytest.mark.parametrize(("env_id", "success"), [("ShareRL/HanDD-6DoF-v0", True), ("ShareRL/HanDD-6DoF-v1", False)])
def test_a_plug_at_full_depth_beside_the_housing_succeeds_only_in_v0(env_id: str, success: bool) -> None:
    """The exploit PPO found (share_rl_envs/registration.py, v1): v0 keeps it, v1 does not."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", OutdatedEnvWarning)
        env = gym.make(env_id, vision=False)
    depth = env.unwrapped.connector.depth
    _, info = env.reset(seed=0, options={"tcp_position": (0.0, 0.035, -depth - 0.2e-3), "tcp_rotvec": (0, 0, 0)})
    assert info["is_success"] is success
    env.close()
