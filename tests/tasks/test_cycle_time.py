"""The paper's cycle time (v2) and MP1's levelling, on the registered envs."""

from __future__ import annotations

import warnings

import gymnasium as gym
import numpy as np
import pytest

import share_rl_envs  # noqa: F401
from share_rl_envs.registration import OutdatedEnvWarning, env_id
from share_rl_envs.tasks.oracles import AMPOracle, SixDoFOracle


def rollout(env, policy) -> dict:
    env.reset(seed=0)
    done = False
    while not done:
        _, _, terminated, truncated, info = env.step(policy())
        done = terminated or truncated
    return info


@pytest.mark.parametrize(("structure", "oracle"), [("AMP", AMPOracle), ("6DoF", SixDoFOracle)])
def test_no_success_lasts_longer_than_a_failure(structure, oracle) -> None:
    env = gym.make(env_id("handd", structure), vision=False)
    success = rollout(env, oracle(env))
    zeros = np.zeros(env.action_space.shape, np.float32)
    failure = rollout(env, lambda: zeros)  # AMP: pushes in place, off the slot, until AMP2 times out
    assert success["is_success"] and not failure["is_success"]
    horizon = env.unwrapped.max_episode_steps * env.unwrapped.sim.config.ctrl_dt
    assert success["cycle_time"] < failure["cycle_time"]
    assert horizon <= failure["cycle_time"] < horizon + 1.0  # the approach (MP1, < 1 s) counts too
    # after the success condition the snap-in and hold run: full_cycle_time has them, cycle_time does not
    assert success["full_cycle_time"] >= success["cycle_time"]
    if structure == "AMP":
        assert success["full_cycle_time"] > success["cycle_time"] + 1.0


def test_v1_reports_the_full_time_as_cycle_time() -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", OutdatedEnvWarning)
        env = gym.make(env_id("handd", "AMP", version=1), vision=False)
    info = rollout(env, AMPOracle(env))
    assert info["is_success"] and info["cycle_time"] == info["full_cycle_time"]


def test_the_approach_levels_the_plug_in_v2_and_keeps_the_tilt_in_v1() -> None:
    tilt = {"tcp_position": (0.0, 0.0, 0.01), "tcp_rotvec": (0.15, -0.12, 0.05)}
    env = gym.make(env_id("handd", "AMP"), vision=False)
    env.reset(seed=0, options=tilt)
    a, b = env.unwrapped.sim.tcp_pose6()[3:5]
    assert abs(a) < 0.02 and abs(b) < 0.02
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", OutdatedEnvWarning)
        old = gym.make(env_id("handd", "AMP", version=1), vision=False)
    old.reset(seed=0, options=tilt)
    assert abs(old.unwrapped.sim.tcp_pose6()[3]) > 0.1


def test_amp2s_own_time_limit_caps_the_failure_horizon() -> None:
    """A longer step limit does not lengthen a failure past AMP2's 9 s (its TimeLimit truncates first)."""
    env = gym.make(env_id("handd", "AMP"), vision=False, max_episode_steps=120)
    assert env.unwrapped.horizon == env.unwrapped.net_params.amp_time_limit
    zeros = np.zeros(env.action_space.shape, np.float32)
    info = rollout(env, lambda: zeros)
    assert not info["is_success"] and info["cycle_time"] < env.unwrapped.net_params.amp_time_limit + 1.0
