"""Every algorithm runs learn() on our envs through the same observation pipeline (tiny budgets)."""

from __future__ import annotations

import pytest

from share_rl_algos.baselines import BASELINES, learner_settings, make_baseline, make_env
from share_rl_algos.vision.features import SpatialEmbeddingExtractor


@pytest.mark.parametrize("name", sorted(BASELINES))
def test_learn_smoke_on_a_tiny_budget(name) -> None:
    env = make_env(name, vision=False, max_episode_steps=4)
    kwargs = {"n_steps": 8, "batch_size": 8} if name == "PPO" else {"learning_starts": 4, "batch_size": 8}
    model = make_baseline(name, env, buffer_size=200, **kwargs)
    model.learn(16)
    assert model.num_timesteps >= 16
    action, _ = model.predict(env.reset(seed=0)[0], deterministic=True)
    assert env.action_space.contains(action)


def test_vision_pipeline_and_bad_name() -> None:
    env = make_env("SHaRe-RL", vision=True, max_episode_steps=2)
    obs, _ = env.reset(seed=0)
    assert "image_features" in obs and "image" not in obs
    with pytest.raises(ValueError, match="unknown baseline"):
        make_env("DQN")


def test_only_training_envs_encode_shifted_copies() -> None:
    from share_rl_algos.vision.features import SHIFTED_KEY

    train = make_env("SHaRe-RL", vision=True, training=True, interventions=False, image_shifts=2, max_episode_steps=2)
    evaluation = make_env("SHaRe-RL", vision=True, training=False, image_shifts=2, max_episode_steps=2)
    assert train.observation_space[SHIFTED_KEY].shape[0] == 2
    assert SHIFTED_KEY not in evaluation.observation_space.spaces


def test_share_rl_learns_its_temperature_under_a_cap() -> None:
    env = make_env("SHaRe-RL", vision=False, max_episode_steps=4)
    model = make_baseline("SHaRe-RL", env, buffer_size=200)
    assert model.ent_coef_optimizer is not None and model.ent_coef_max == 0.2
    assert float(model.log_ent_coef.exp()) == pytest.approx(0.01)
    assert model.gamma == 0.99 and model.gradient_steps == 3  # the share-rl preset's
    fixed = make_baseline("SHaRe-RL", env, buffer_size=200, ent_coef=0.01, ent_coef_max=None)
    assert fixed.ent_coef_optimizer is None and fixed.ent_coef_max is None


def test_make_baseline_adds_a_rows_policy_kwargs_to_the_extractor() -> None:
    env = make_env("SHaRe-RL", vision=False, training=False)
    model = make_baseline("SHaRe-RL", env, buffer_size=200, policy_kwargs={"log_std_max": 0.0})
    assert model.policy.log_std_max == 0.0
    assert model.policy.features_extractor_class is SpatialEmbeddingExtractor
    assert learner_settings(model)["log_std_max"] == 0.0 and learner_settings(model)["bc_loss"] == "nll"


def test_a_rows_policy_kwargs_keep_the_learners_own() -> None:
    from share_rl_algos.baselines import merge_kwargs

    defaults = {"bc_coef": 1.0, "policy_kwargs": {"log_std_max": 0.0}}
    merged = merge_kwargs(defaults, {"bc_coef": 0.5, "policy_kwargs": {"net_arch": [64, 64]}})
    assert merged == {"bc_coef": 0.5, "policy_kwargs": {"log_std_max": 0.0, "net_arch": [64, 64]}}
    assert merge_kwargs(defaults, {"policy_kwargs": {"log_std_max": 2.0}})["policy_kwargs"] == {"log_std_max": 2.0}
    assert defaults == {"bc_coef": 1.0, "policy_kwargs": {"log_std_max": 0.0}}  # not mutated


def test_settings_changes_name_each_changed_key_with_both_values() -> None:
    from share_rl_algos.baselines import describe_changes, settings_changes

    stored = {"gamma": 0.99, "ent_coef_max": 0.2, "encoder": "a.pt"}
    now = {"gamma": 0.95, "ent_coef_max": 0.2, "log_std_max": 0.0}
    changes = settings_changes(stored, now)
    assert changes == {"gamma": (0.99, 0.95), "log_std_max": (None, 0.0)}  # keys only stored are not compared
    assert describe_changes(changes) == "gamma: trained with 0.99, now 0.95; log_std_max: trained with None, now 0.0"
    assert settings_changes(stored, {"gamma": 0.99}) == {}
