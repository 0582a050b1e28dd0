"""The success classifier separates its training examples and plugs into the env as lambda(o)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import share_rl_envs  # noqa: F401
from share_rl_algos.classifiers import train_success_classifier
from share_rl_envs.hil.generate import classifier_examples, collect_demos


@pytest.fixture(scope="module")
def examples():
    demos, _ = collect_demos("ShareRL/HanDD-AMP-v3", 4, seed=0)
    return classifier_examples(demos, 4, seed=0)


def test_classifier_fits_its_examples_and_drives_the_env(examples) -> None:
    env = gym.make("ShareRL/HanDD-AMP-v3")
    clf = train_success_classifier(examples, env.observation_space, epochs=200)
    probs = np.array([clf.prob({k: examples[k][i] for k in env.observation_space.spaces}) for i in range(8)])
    assert np.all(probs[:4] > 0.5) and np.all(probs[4:] < 0.5)
    # as the env's success_classifier: the sparse reward comes from lambda(o)
    env = gym.make("ShareRL/HanDD-AMP-v3", success_classifier=clf.prob)
    obs, _ = env.reset(seed=0)
    assert 0.0 <= clf.prob(obs) <= 1.0


def test_missing_keys_are_named(examples) -> None:
    env = gym.make("ShareRL/HanDD-AMP-v3")
    bad = {k: v for k, v in examples.items() if k != "wrench"}
    with pytest.raises(ValueError, match="wrench"):
        train_success_classifier(bad, env.observation_space, epochs=1)
