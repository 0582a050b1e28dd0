"""The F/T figures of env steps and of evaluation traces."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

from share_rl.harness.evaluation import TRACED, evaluate
from share_rl_algos.baselines import make_env
from share_rl_envs.registration import env_id
from share_rl_envs.tasks.oracles import AMPOracle


def test_a_control_steps_reading_figures_are_over_every_sample():
    env = gym.make(env_id("handd", "AMP"), vision=False)
    env.reset(seed=1000)
    _, _, _, _, info = env.step(np.zeros(3, np.float32))  # resting on the housing's top under AMP2's 2 N push
    trace = env.unwrapped.sim.last_ft_trace
    reading = np.abs(trace.reading)
    assert info["mean_abs_wrench"] == pytest.approx(reading.mean(axis=0), abs=1e-5)
    assert info["max_reading_excess"] == pytest.approx((reading - trace.limits).max(axis=0), abs=1e-5)
    assert info["mean_abs_wrench"][2] == pytest.approx(2.0, abs=0.1)


def test_a_step_that_runs_the_snap_in_averages_all_its_control_steps():
    """The step that ends AMP2 also runs MP3 (the push through the latch) and MP4: its mean covers them all."""
    env = gym.make(env_id("handd", "AMP"), vision=False)
    env.reset(seed=0)
    oracle, done = AMPOracle(env), False
    while not done:
        _, _, terminated, truncated, info = env.step(oracle())
        done = terminated or truncated
    assert info["is_success"] and info["primitive"] != "AMP2_insert"
    last_control_step = np.abs(env.unwrapped.sim.last_ft_trace.reading).mean(axis=0)[2]
    assert info["mean_abs_wrench"][2] > 1.0 > last_control_step  # the hold at the end pushes nothing
    assert info["mean_abs_wrench"][2] <= info["max_abs_wrench"][2]


def test_an_evaluation_trace_keeps_the_steps_ft_figures():
    env = make_env("SHaRe-RL", vision=False, training=False, max_episode_steps=3)
    result = evaluate(lambda obs: np.zeros(3, np.float32), env, episodes=1, seed=0, record_trace=True)
    step = result["trace"][0]
    assert all(len(step[key]) == 6 for key in TRACED)


def test_a_reevaluation_defaults_to_the_thread_count_its_run_recorded(tmp_path):
    import json

    from share_rl.harness.train import recorded_threads, run_dir

    folder = run_dir("SHaRe-RL", 0, "paper", tmp_path)
    assert recorded_threads("SHaRe-RL", 0, "paper", tmp_path) == 2  # no run yet
    folder.mkdir(parents=True)
    (folder / "result.json").write_text(json.dumps({"threads": 1}))
    assert recorded_threads("SHaRe-RL", 0, "paper", tmp_path) == 1
