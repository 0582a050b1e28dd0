"""The evaluation's per-step F/T summary, against hand-computed values."""

from __future__ import annotations

import numpy as np
import pytest

from share_rl.harness.evaluation import evaluate, ft_summary
from share_rl_algos.baselines import make_env
from share_rl_envs.sim.insertion_sim import FTTrace


def test_ft_summary_is_the_mean_reading_and_the_largest_excess_over_the_samples_limit():
    reading = np.zeros((4, 6))
    reading[:, 2] = [-12.0, 0.0, 0.0, 0.0]  # one 12 N spike in z, 3 N mean
    reading[:, 0] = [1.0, -1.0, 1.0, -1.0]
    limits = np.full((4, 6), 30.0)
    limits[:, 2] = [30.0, 30.0, 4.0, 4.0]  # the spike came while the limit was 30 N
    summary = ft_summary(FTTrace(reading.copy(), reading, limits, 0.002))
    assert summary["mean_abs_wrench"][2] == pytest.approx(3.0) and summary["mean_abs_wrench"][0] == pytest.approx(1.0)
    assert summary["max_reading_excess"][2] == pytest.approx(-4.0)  # max(12-30, 0-30, 0-4, 0-4)
    assert ft_summary(None) == {}


def test_an_evaluation_trace_carries_the_ft_summary_per_step():
    env = make_env("SHaRe-RL", vision=False, training=False, max_episode_steps=3)
    result = evaluate(lambda obs: np.zeros(3, np.float32), env, episodes=1, seed=0, record_trace=True)
    step = result["trace"][0]
    assert len(step["mean_abs_wrench"]) == 6 and len(step["max_reading_excess"]) == 6
    assert all(m <= p + 1e-3 for m, p in zip(step["mean_abs_wrench"], step["max_abs_wrench"]))
