"""RLPD: vectorized ensemble == looped reference, subset/LayerNorm, SB3 plumbing, learning on Pendulum."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
import torch as th
from torch import nn

from share_rl_algos import RLPD, DemoOnlineReplayBuffer
from share_rl_algos.common.ensemble import EnsembleCritic, VectorizedLayerNorm, VectorizedLinear


def test_vectorized_ensemble_equals_a_looped_reference() -> None:
    th.manual_seed(0)
    env = gym.make("Pendulum-v1")
    model = RLPD("MlpPolicy", env, preset_name="rlpd", buffer_size=100, learning_starts=0)
    critic: EnsembleCritic = model.critic
    obs = th.randn(7, 3)
    act = th.rand(7, 1) * 2 - 1
    q = critic.q_all(obs, act)
    assert q.shape == (10, 7)
    layers = list(critic.q_ensemble)
    for member in range(10):
        x = th.cat([obs, act], 1)
        for layer in layers:
            if isinstance(layer, VectorizedLinear):
                x = x @ layer.weight[member] + layer.bias[member]
            elif isinstance(layer, VectorizedLayerNorm):
                x = nn.functional.layer_norm(x, x.shape[-1:]) * layer.weight[member] + layer.bias[member]
            else:
                x = layer(x)
        th.testing.assert_close(q[member], x.squeeze(-1), rtol=1e-5, atol=1e-5)
    # members differ (independent init) and LayerNorm is present in critic and actor
    assert not th.allclose(q[0], q[1])
    assert any(isinstance(m, VectorizedLayerNorm) for m in critic.q_ensemble)
    assert any(isinstance(m, nn.LayerNorm) for m in model.actor.latent_pi)


def test_target_uses_a_random_subset_of_m_critics(monkeypatch) -> None:
    env = gym.make("Pendulum-v1")
    model = RLPD("MlpPolicy", env, preset_name="rlpd", buffer_size=500, learning_starts=0, batch_size=8)
    model.learn(20)
    picks = []
    real = th.randperm

    def spy(n, **kwargs):
        out = real(n, **kwargs)
        picks.append(out[: model.critic_subset].tolist())
        return out

    monkeypatch.setattr(th, "randperm", spy)
    model.train(gradient_steps=5, batch_size=8)
    assert len(picks) == 5 and all(len(p) == 2 for p in picks)
    assert len({tuple(sorted(p)) for p in picks}) > 1, "resampled every gradient step"


def test_presets_and_bad_arguments() -> None:
    env = gym.make("Pendulum-v1")
    m = RLPD("MlpPolicy", env, preset_name="hil-serl", buffer_size=100)
    assert m.n_critics == 2 and m.gamma == 0.97 and m.target_entropy == pytest.approx(-0.5)
    m = RLPD("MlpPolicy", env, buffer_size=100)
    assert m.gradient_steps == 3 and m.tau == 0.003 and m.actor_q_reduction == "min"
    with pytest.raises(ValueError, match="unknown RLPD preset"):
        RLPD("MlpPolicy", env, preset_name="fast")
    with pytest.raises(ValueError, match="critic_subset"):
        RLPD("MlpPolicy", env, n_critics=2, critic_subset=3)


def test_save_load_continue_with_buffers(tmp_path) -> None:
    env = gym.make("Pendulum-v1")
    model = RLPD("MlpPolicy", env, replay_buffer_class=DemoOnlineReplayBuffer, buffer_size=1000,
                 learning_starts=50, seed=0)
    model.learn(120)
    model.save(tmp_path / "m")
    model.save_replay_buffer(tmp_path / "buf")
    loaded = RLPD.load(tmp_path / "m", env=env)
    loaded.load_replay_buffer(tmp_path / "buf")
    assert loaded.num_timesteps == 120 and loaded.replay_buffer.online_size == 120
    assert loaded.n_critics == model.n_critics
    obs, _ = env.reset(seed=0)
    np.testing.assert_allclose(loaded.predict(obs, deterministic=True)[0], model.predict(obs, deterministic=True)[0],
                               rtol=1e-6)
    loaded.learn(30, reset_num_timesteps=False)
    assert loaded.num_timesteps == 150 and loaded.replay_buffer.online_size == 150


def test_load_without_env_predicts_like_the_saved_model(tmp_path) -> None:
    """Deployment: ``RLPD.load(path)`` with no env (SB3 restores the spaces) keeps RLPD's target entropy."""
    env = gym.make("Pendulum-v1")
    model = RLPD("MlpPolicy", env, buffer_size=100, learning_starts=10, seed=0)
    model.learn(20)
    model.save(tmp_path / "m")
    loaded = RLPD.load(tmp_path / "m")
    assert loaded.target_entropy == model.target_entropy == -0.5
    obs, _ = env.reset(seed=1)
    np.testing.assert_allclose(loaded.predict(obs, deterministic=True)[0], model.predict(obs, deterministic=True)[0],
                               rtol=1e-6)


@pytest.mark.slow
def test_rlpd_learns_pendulum_with_a_few_scripted_demos() -> None:
    """The plug-in story: RLPD on a stock Gymnasium env, seeded with energy-shaping demos."""
    env = gym.make("Pendulum-v1")
    model = RLPD("MlpPolicy", env, replay_buffer_class=DemoOnlineReplayBuffer, buffer_size=20_000,
                 learning_starts=200, seed=0, preset_name="share-rl")
    # scripted swing-up demos (energy pumping + PD near the top)
    obs_l, nxt_l, act_l, rew_l, term_l = [], [], [], [], []
    demo_env = gym.make("Pendulum-v1")
    for seed in range(5):
        obs, _ = demo_env.reset(seed=seed)
        for _ in range(200):
            cos, sin, dth = obs
            th_ = np.arctan2(sin, cos)
            energy = 0.5 * dth**2 + 10 * (cos - 1)
            u = -8 * th_ - 1.5 * dth if cos > 0.9 else np.sign(dth * cos + 1e-6) * 2.0 * (energy < 0)
            a = np.clip([u / 2.0], -1, 1)
            nxt, r, term, trunc, _ = demo_env.step(a * 2.0)
            obs_l.append(obs), nxt_l.append(nxt), act_l.append(a), rew_l.append(r), term_l.append(term)
            obs = nxt
    model.replay_buffer.add_demo_transitions(np.array(obs_l), np.array(nxt_l), np.array(act_l), np.array(rew_l),
                                             np.array(term_l))
    model.learn(4000)
    returns = []
    for seed in range(5):
        obs, _ = env.reset(seed=100 + seed)
        total = 0.0
        for _ in range(200):
            obs, r, *_ = env.step(model.predict(obs, deterministic=True)[0])
            total += r
        returns.append(total)
    assert np.mean(returns) > -400  # random: ~ -1200; solved: ~ -150


def test_bc_coef_pulls_the_actor_towards_demo_actions() -> None:
    from stable_baselines3.common.logger import configure

    env = gym.make("Pendulum-v1")
    rng = np.random.default_rng(0)
    obs = rng.normal(size=(600, 3)).astype(np.float32)
    demo_actions = np.full((600, 1), 0.8, np.float32)
    results = {}
    for coef in (0.0, 1.0):
        model = RLPD("MlpPolicy", env, replay_buffer_class=DemoOnlineReplayBuffer, buffer_size=1000,
                     learning_starts=0, batch_size=64, seed=0, bc_coef=coef, actor_update="every")
        model.replay_buffer.add_demo_transitions(obs, obs, demo_actions, np.zeros(600), np.zeros(600, bool))
        model.set_logger(configure(None, [""]))
        model.train(gradient_steps=300, batch_size=64)
        with th.no_grad():
            results[coef] = float(model.actor(th.as_tensor(obs[:100]), deterministic=True).mean())
    assert results[1.0] > 0.6 > results[0.0]
    with pytest.raises(ValueError, match="bc_coef"):
        RLPD("MlpPolicy", env, bc_coef=-1.0)


def test_q_filter_drops_bc_on_demo_actions_the_critic_rates_below_the_policy() -> None:
    """Demos that always earn -1 while the online action earns 0: unfiltered BC still imitates them,
    the Q-filter learns to ignore them (Nair et al. 2018)."""
    from stable_baselines3.common.logger import configure

    env = gym.make("Pendulum-v1")
    rng = np.random.default_rng(0)
    obs = rng.normal(size=(600, 3)).astype(np.float32)
    demo_actions = np.full((600, 1), 0.8, np.float32)
    results, kept = {}, {}
    for q_filter in (False, True):
        model = RLPD("MlpPolicy", env, replay_buffer_class=DemoOnlineReplayBuffer, buffer_size=1000,
                     learning_starts=0, batch_size=64, seed=0, bc_coef=1.0, bc_q_filter=q_filter,
                     actor_update="every", gamma=0.5)
        model.replay_buffer.add_demo_transitions(obs, obs, demo_actions, np.full(600, -1.0), np.zeros(600, bool))
        for i in range(600):
            model.replay_buffer.add(obs[i:i + 1], obs[i:i + 1], np.full((1, 1), -0.8, np.float32), np.zeros(1),
                                    np.zeros(1), [{}])
        model.set_logger(configure(None, [""]))
        model.train(gradient_steps=400, batch_size=64)
        kept[q_filter] = model.logger.name_to_value.get("train/bc_kept")
        with th.no_grad():
            results[q_filter] = float(model.actor(th.as_tensor(obs[:100]), deterministic=True).mean())
    assert kept[False] is None and kept[True] < 0.2
    assert results[True] < 0.0 < results[False]
