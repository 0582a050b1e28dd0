"""The gain diagnosis: the operator's reference slopes and the expert's AMP2 step counts."""

from __future__ import annotations

import numpy as np

from benchmarks import policy_gain
from share_rl_algos.baselines import make_env


def test_operator_slopes_are_the_guide_gain_in_action_units():
    env = make_env("SHaRe-RL", vision=False, training=False)
    slopes = policy_gain.operator_slopes(env)
    # gain 4/s: 1 mm of error -> 4 mm/s of a 20 mm/s bound; 1 deg -> 4 deg/s of a 0.75 rad/s bound
    assert np.isclose(slopes["x"], -0.2) and np.isclose(slopes["y"], -0.2)
    assert np.isclose(slopes["c"], -np.radians(4.0) / 0.75)


def test_expert_amp_steps_are_counted_per_rollout_within_the_horizon():
    counts = policy_gain.operator_amp_steps("SHaRe-RL", seed=0, episodes=2)
    env = make_env("SHaRe-RL", vision=False, training=False)
    assert len(counts) == 2 and all(1 <= n <= env.unwrapped.max_episode_steps for n in counts)
    assert counts == policy_gain.operator_amp_steps("SHaRe-RL", seed=0, episodes=2)  # same start poses
