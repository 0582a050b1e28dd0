"""The tasks are solvable, not trivially: oracle vs random, flags, instability, force safety."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import share_rl_envs  # noqa: F401
from share_rl_envs.tasks.oracles import AMPOracle, SixDoFOracle


def run_episode(env, policy, seed: int):
    obs, info = env.reset(seed=seed)
    terminated = truncated = False
    steps = 0
    while not (terminated or truncated):
        obs, reward, terminated, truncated, info = env.step(policy(obs))
        steps += 1
    return info, reward, terminated, truncated, steps


@pytest.mark.parametrize(("env_id", "oracle"), [("ShareRL/HanDD-AMP-v3", AMPOracle),
                                                ("ShareRL/HanDD-6DoF-v3", SixDoFOracle)])
def test_privileged_oracle_succeeds_with_the_papers_reset_noise(env_id, oracle) -> None:
    env = gym.make(env_id, vision=False)
    policy = oracle(env)
    results = [run_episode(env, policy, seed) for seed in range(20)]
    successes = [info["is_success"] for info, *_ in results]
    assert np.mean(successes) >= 0.95
    for info, reward, terminated, truncated, _ in results:
        if info["is_success"]:
            assert terminated and not truncated and reward == 1.0
            assert info["cycle_time"] > 0.5


@pytest.mark.parametrize("env_id", ["ShareRL/HanDD-AMP-v3", "ShareRL/HanDD-6DoF-v3"])
def test_random_actions_rarely_succeed_and_truncate_at_the_horizon(env_id) -> None:
    env = gym.make(env_id, vision=False)
    rng = np.random.default_rng(0)
    results = [run_episode(env, lambda obs: rng.uniform(-1, 1, env.action_space.shape), seed) for seed in range(8)]
    assert np.mean([info["is_success"] for info, *_ in results]) <= 0.25
    timeouts = [r for r in results if r[3]]
    assert timeouts, "random play should run out of time"
    for info, reward, terminated, truncated, steps in timeouts:
        assert not terminated and reward == 0.0 and steps == 90


def test_dense_reward_is_negative_distance_to_the_seat() -> None:
    env = gym.make("ShareRL/HanDD-AMP-v3", vision=False, reward="dense")
    env.reset(seed=0)
    _, reward, _, _, info = env.step(np.zeros(3))
    z = env.unwrapped.sim.tcp_pose6()[2]
    assert reward == pytest.approx(-abs(z + 0.020) * 100.0)
    assert reward == info["reward_dense"]


def test_physics_blow_up_truncates_with_a_flag_and_finite_obs(monkeypatch) -> None:
    env = gym.make("ShareRL/HanDD-AMP-v3", vision=False)
    obs, _ = env.reset(seed=0)
    sim = env.unwrapped.sim
    monkeypatch.setattr(sim, "is_unstable", lambda: True)
    obs, _, terminated, truncated, info = env.step(np.zeros(3))
    assert truncated and not terminated and info["sim_unstable"]
    assert all(np.all(np.isfinite(v)) for v in obs.values())


@pytest.mark.parametrize("limiter", ["adaptive", "static", "reference_error"])
def test_applied_wrench_never_exceeds_the_active_limit(limiter) -> None:
    """2000 random/adversarial steps: at every limiter tick |applied| <= limit (500 Hz law, C-side clamp)."""
    env = gym.make("ShareRL/HanDD-6DoF-v3", vision=False, limiter=limiter)
    rng = np.random.default_rng(1)
    steps = 0
    worst = -np.inf
    while steps < 2000:
        env.reset(seed=steps)
        done = False
        while not done and steps < 2000:
            # adversarial: mostly saturated pushes down and sideways, with random bursts
            action = np.sign(rng.normal(size=6)) if rng.random() < 0.7 else rng.uniform(-1, 1, 6)
            action[2] = -1.0 if rng.random() < 0.8 else action[2]
            _, _, terminated, truncated, info = env.step(action)
            worst = max(worst, float(np.max(info["max_limit_excess"])))
            done = terminated or truncated
            steps += 1
    assert worst <= 1e-6
