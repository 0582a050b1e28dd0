"""RLPD: vectorized ensemble == looped reference, subset/LayerNorm, SB3 plumbing, learning on Pendulum,
and the SB3 surface (SAC's signature, presets, TensorBoard names, every argument honoured or rejected)."""

from __future__ import annotations

import inspect
import math
import pydoc

import gymnasium as gym
import numpy as np
import pytest
import torch as th
from stable_baselines3 import SAC
from stable_baselines3.common.buffers import NStepReplayBuffer
from stable_baselines3.common.logger import configure
from stable_baselines3.sac.policies import SACPolicy
from torch import nn

import share_rl_algos.rlpd.rlpd as rlpd_module
from share_rl_algos import RLPD, DemoOnlineReplayBuffer
from share_rl_algos.common.ensemble import EnsembleCritic, VectorizedLayerNorm, VectorizedLinear
from share_rl_algos.rlpd.presets import PRESET_KEYS, PRESETS

RLPD_OWN = ["preset", "n_critics", "critic_subset", "actor_q_reduction", "entropy_backup", "actor_update", "bc_coef",
            "bc_q_filter", "ent_coef_max", "bc_loss"]


def test_vectorized_ensemble_equals_a_looped_reference() -> None:
    th.manual_seed(0)
    env = gym.make("Pendulum-v1")
    model = RLPD("MlpPolicy", env, preset="rlpd", buffer_size=100, learning_starts=0)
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
    model = RLPD("MlpPolicy", env, preset="rlpd", buffer_size=500, learning_starts=0, batch_size=8)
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
    m = RLPD("MlpPolicy", env, preset="hil-serl", buffer_size=100)
    assert m.n_critics == 2 and m.gamma == 0.97 and m.target_entropy == pytest.approx(-0.5)
    m = RLPD("MlpPolicy", env, buffer_size=100)
    assert m.gradient_steps == 3 and m.tau == 0.003 and m.actor_q_reduction == "min"
    with pytest.raises(ValueError, match=r"unknown RLPD preset 'fast'; valid: \['hil-serl', 'rlpd', 'share-rl'\]"):
        RLPD("MlpPolicy", env, preset="fast")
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
                 learning_starts=200, seed=0, preset="share-rl")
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


# ---------------------------------------------------------------------------- used exactly like SB3's SAC

def test_signature_is_sacs_in_sacs_order_then_rlpds_own_keywords() -> None:
    sac = list(inspect.signature(SAC.__init__).parameters.values())
    ours = list(inspect.signature(RLPD.__init__).parameters.values())
    assert [p.name for p in ours] == [p.name for p in sac] + RLPD_OWN
    assert all(p.kind is p.KEYWORD_ONLY for p in ours[len(sac):])
    assert all(p.annotation is not p.empty for p in ours[1:]), "every argument typed"
    preset_governed = {p.name for p in ours if p.default is None} & set(PRESET_KEYS)
    assert preset_governed == set(PRESET_KEYS)
    # the arguments RLPD does not govern keep SAC's defaults
    for theirs, mine in zip(sac, ours):
        if mine.name not in PRESET_KEYS:
            assert mine.default == theirs.default, mine.name


def test_third_positional_argument_is_the_learning_rate() -> None:
    model = RLPD("MlpPolicy", gym.make("Pendulum-v1"), 1e-3, 500)
    assert model.learning_rate == 1e-3 and model.buffer_size == 500
    assert model.actor.optimizer.param_groups[0]["lr"] == 1e-3
    assert model.critic.optimizer.param_groups[0]["lr"] == 1e-3


def test_the_preset_fills_only_the_arguments_left_at_none() -> None:
    env = gym.make("Pendulum-v1")
    for key, values in PRESETS.items():
        assert set(values) == set(PRESET_KEYS), key
    m = RLPD("MlpPolicy", env, buffer_size=100, preset="rlpd", gamma=0.9, n_critics=4, entropy_backup=False)
    assert (m.gamma, m.n_critics, m.entropy_backup) == (0.9, 4, False)
    assert (m.gradient_steps, m.critic_subset, m.actor_q_reduction, m.tau, m.batch_size) == (20, 2, "mean", 0.005, 256)
    assert m.critic.n_critics == 4 and m.preset == "rlpd"
    m = RLPD("MlpPolicy", env, buffer_size=100, ent_coef=0.05, tau=1.0)
    assert m.ent_coef_optimizer is None and float(m.ent_coef_tensor) == pytest.approx(0.05) and m.tau == 1.0


def test_a_capped_temperature_grows_to_the_cap_and_stays_there(tmp_path) -> None:
    env = gym.make("Pendulum-v1")
    # a target entropy no policy reaches: an uncapped alpha would only grow (as under the BC term)
    model = RLPD("MlpPolicy", env, buffer_size=200, learning_starts=10, batch_size=16, gradient_steps=1,
                 ent_coef="auto_0.01", target_entropy=50.0, ent_coef_max=0.02, learning_rate=0.5, seed=0)
    model.learn(60)
    alpha = float(th.exp(model.log_ent_coef.detach()))
    assert alpha == pytest.approx(0.02, rel=1e-5)  # reached the cap (lr 0.5 takes it there in a few steps)
    model.save(tmp_path / "m.zip")
    assert RLPD.load(tmp_path / "m.zip", device="cpu").ent_coef_max == 0.02
    with pytest.raises(ValueError, match="must be a temperature > 0"):
        RLPD.load(tmp_path / "m.zip", device="cpu", ent_coef_max="abc")
    lower = RLPD.load(tmp_path / "m.zip", device="cpu", ent_coef_max=0.015, env=env)
    model.save_replay_buffer(tmp_path / "buffer.pkl")
    lower.load_replay_buffer(tmp_path / "buffer.pkl")
    lower.set_logger(configure(None, [""]))
    lower.train(gradient_steps=1, batch_size=16)  # a lower cap holds from the first step
    assert float(th.exp(lower.log_ent_coef.detach())) <= 0.015 * (1 + 1e-6)


def test_a_model_saved_before_the_cap_existed_loads_uncapped(tmp_path) -> None:
    model = RLPD("MlpPolicy", gym.make("Pendulum-v1"), buffer_size=100, ent_coef="auto_0.01")
    del model.ent_coef_max  # what a checkpoint of an earlier version holds
    model.save(tmp_path / "old.zip")
    assert RLPD.load(tmp_path / "old.zip", device="cpu").ent_coef_max is None


@pytest.mark.parametrize("kwargs, match", [
    ({"ent_coef": 0.01, "ent_coef_max": 0.1}, "caps a learned temperature"),
    ({"ent_coef": "auto_0.5", "ent_coef_max": 0.1}, "initial temperature 0.5 is above"),
    ({"ent_coef": "auto", "ent_coef_max": 0.1}, "initial temperature 1.0 is above"),
    ({"ent_coef": "auto_0.01", "ent_coef_max": 0.0}, "must be a temperature > 0"),
])
def test_bad_temperature_caps_are_named(kwargs, match) -> None:
    with pytest.raises(ValueError, match=match):
        RLPD("MlpPolicy", gym.make("Pendulum-v1"), buffer_size=100, **kwargs)


def test_tensorboard_runs_are_named_rlpd_n(tmp_path) -> None:
    pytest.importorskip("tensorboard")
    model = RLPD("MlpPolicy", gym.make("Pendulum-v1"), buffer_size=100, learning_starts=100,
                 tensorboard_log=str(tmp_path))
    model.learn(4)
    model.learn(4)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["RLPD_1", "RLPD_2"]


def test_help_documents_every_argument() -> None:
    doc = RLPD.__doc__
    for name in inspect.signature(RLPD.__init__).parameters:
        if name != "self":
            assert f":param {name}:" in doc, name
    text = pydoc.render_doc(RLPD, renderer=pydoc.plaintext)
    assert "learning_rate" in text and "target_update_interval" in text and "bc_q_filter" in text


def test_target_update_interval_counts_gradient_steps_over_the_run(monkeypatch) -> None:
    env = gym.make("Pendulum-v1")
    model = RLPD("MlpPolicy", env, buffer_size=200, learning_starts=0, batch_size=8, target_update_interval=3)
    model.set_logger(configure(None, [""]))
    for _ in range(10):
        model.replay_buffer.add(*(np.zeros((1, 3), np.float32),) * 2, np.zeros((1, 1), np.float32), np.zeros(1),
                                np.zeros(1), [{}])
    soft_updates = []
    real = rlpd_module.foreach_polyak_update

    def spy(params, target_params, tau):
        soft_updates.append(model._n_updates)
        real(params, target_params, tau)

    monkeypatch.setattr(rlpd_module, "foreach_polyak_update", spy)
    before = [p.clone() for p in model.critic_target.parameters()]
    model.train(gradient_steps=2, batch_size=8)  # global steps 0, 1
    model.train(gradient_steps=2, batch_size=8)  # 2, 3
    model.train(gradient_steps=4, batch_size=8)  # 4..7
    assert len(soft_updates) == 3, "updates at global steps 0, 3 and 6"
    assert not all(th.equal(a, b) for a, b in zip(before, model.critic_target.parameters()))
    for bad in (0, -1, 1.5, True):
        with pytest.raises(ValueError, match="target_update_interval"):
            RLPD("MlpPolicy", env, buffer_size=100, target_update_interval=bad)


def test_arguments_that_cannot_apply_are_rejected_with_the_fix() -> None:
    env = gym.make("Pendulum-v1")
    with pytest.raises(ValueError, match="replay_buffer_class=DemoOnlineReplayBuffer"):
        RLPD("MlpPolicy", env, buffer_size=100, bc_coef=1.0)  # a plain buffer has no demo rows to clone
    with pytest.raises(ValueError, match="n_steps=3: DemoOnlineReplayBuffer has no n-step returns"):
        RLPD("MlpPolicy", env, buffer_size=100, replay_buffer_class=DemoOnlineReplayBuffer, n_steps=3)
    with pytest.raises(ValueError, match="optimize_memory_usage"):
        RLPD("MlpPolicy", env, buffer_size=100, replay_buffer_class=DemoOnlineReplayBuffer,
             optimize_memory_usage=True)
    with pytest.raises(ValueError, match="set the ensemble size with RLPD's n_critics"):
        RLPD("MlpPolicy", env, buffer_size=100, n_critics=4, policy_kwargs={"n_critics": 2})
    with pytest.raises(TypeError, match="RLPDPolicy"):
        RLPD(SACPolicy, env, buffer_size=100)
    with pytest.raises(ValueError, match="actor_update"):
        RLPD("MlpPolicy", env, buffer_size=100, actor_update="never")
    with pytest.raises(ValueError, match="actor_q_reduction"):
        RLPD("MlpPolicy", env, buffer_size=100, actor_q_reduction="max")


def test_n_steps_and_optimize_memory_usage_with_sb3s_buffers() -> None:
    env = gym.make("Pendulum-v1")
    model = RLPD("MlpPolicy", env, buffer_size=200, learning_starts=10, batch_size=8, n_steps=3)
    assert isinstance(model.replay_buffer, NStepReplayBuffer)
    model.learn(20)
    assert model._n_updates > 0
    model = RLPD("MlpPolicy", env, buffer_size=200, learning_starts=10, batch_size=8, optimize_memory_usage=True,
                 replay_buffer_kwargs={"handle_timeout_termination": False})
    model.learn(20)
    assert model.replay_buffer.optimize_memory_usage and model._n_updates > 0


def test_gsde_resamples_its_noise_every_gradient_step_and_trains_the_bc_term(monkeypatch) -> None:
    env = gym.make("Pendulum-v1")
    model = RLPD("MlpPolicy", env, buffer_size=300, learning_starts=10, batch_size=16, use_sde=True, bc_coef=1.0,
                 replay_buffer_class=DemoOnlineReplayBuffer, seed=0)
    rng = np.random.default_rng(0)
    obs = rng.normal(size=(50, 3)).astype(np.float32)
    model.replay_buffer.add_demo_transitions(obs, obs, np.full((50, 1), 0.5, np.float32), np.zeros(50),
                                             np.zeros(50, bool))
    resets = []
    real = model.actor.reset_noise
    monkeypatch.setattr(model.actor, "reset_noise", lambda *a, **k: (resets.append(1), real(*a, **k)))
    model.learn(20)
    assert model.actor.use_sde and len(resets) >= model._n_updates > 0
    assert np.isfinite(model.logger.name_to_value["train/bc_nll"])


def test_save_load_keeps_the_preset_and_rlpds_own_arguments(tmp_path) -> None:
    env = gym.make("Pendulum-v1")
    own = dict(preset="rlpd", n_critics=4, critic_subset=3, actor_q_reduction="min", entropy_backup=False,
               actor_update="every", bc_coef=0.5, bc_q_filter=True)
    model = RLPD("MlpPolicy", env, buffer_size=100, learning_starts=5, batch_size=8, gradient_steps=2,
                 target_update_interval=2, replay_buffer_class=DemoOnlineReplayBuffer, **own)
    model.learn(10)
    model.save(tmp_path / "m")
    for loaded in (RLPD.load(tmp_path / "m"), RLPD.load(tmp_path / "m", env=env)):
        assert {k: getattr(loaded, k) for k in own} == own
        assert (loaded.target_update_interval, loaded.gradient_steps, loaded.gamma) == (2, 2, 0.99)
        assert loaded.critic.n_critics == 4
    loaded.learn(5, reset_num_timesteps=False)
    assert loaded.num_timesteps == 15


# ---------------------------------------------------------------------------- the BC term's loss

def test_bc_row_loss_equals_the_analytic_nll_and_squared_error() -> None:
    from stable_baselines3.common.distributions import SquashedDiagGaussianDistribution

    from share_rl_algos.rlpd.rlpd import bc_row_loss

    mean = th.tensor([[0.3, -1.2], [2.0, 0.0]])
    log_std = th.tensor([[-0.5, 0.2], [0.1, -1.0]])
    actions = th.tensor([[0.5, -1.0], [0.9, 0.0]])
    dist = SquashedDiagGaussianDistribution(2).proba_distribution(mean, log_std)
    a = actions.clamp(-1 + 1e-4, 1 - 1e-4)
    u, std = th.atanh(a), log_std.exp()
    gauss = -0.5 * ((u - mean) / std) ** 2 - log_std - 0.5 * math.log(2 * math.pi)
    expected_nll = -(gauss - th.log(1 - a ** 2 + 1e-6)).sum(dim=1)  # SB3's squash correction carries its 1e-6
    th.testing.assert_close(bc_row_loss("nll", actions, distribution=dist), expected_nll, rtol=1e-4, atol=1e-4)
    th.testing.assert_close(bc_row_loss("mse", actions, mean=mean), ((th.tanh(mean) - actions) ** 2).sum(dim=1))
    with pytest.raises(ValueError, match="distribution"):
        bc_row_loss("nll", actions, mean=mean)
    with pytest.raises(ValueError, match="mean"):
        bc_row_loss("mse", actions, distribution=dist)
    with pytest.raises(ValueError, match="unknown BC loss"):
        bc_row_loss("l1", actions, mean=mean)


def test_the_nll_fits_a_wide_gaussian_to_a_one_axis_at_a_time_mix_and_the_squared_error_only_the_mean() -> None:
    """Demo actions 0 and 1 in equal parts on one state (an operator who either waits on an axis or moves it at
    full speed): the NLL's optimum is the two-point mixture's moments in pre-squash space, mean = sd = U / 2 with
    U = atanh(1 - 1e-4) ~ 4.95; the squared error's is tanh(mean) = 0.5, and it never moves the spread."""
    from stable_baselines3.common.distributions import SquashedDiagGaussianDistribution

    from share_rl_algos.rlpd.rlpd import bc_row_loss

    actions = th.tensor([[0.0], [1.0]])
    fitted = {}
    for kind in ("nll", "mse"):
        mean = th.zeros(1, requires_grad=True)
        log_std = th.zeros(1, requires_grad=True)
        optimizer = th.optim.Adam([mean, log_std], lr=0.05)
        for _ in range(3000):
            dist = SquashedDiagGaussianDistribution(1).proba_distribution(mean.expand(2, 1), log_std.expand(2, 1))
            loss = bc_row_loss(kind, actions, distribution=dist, mean=mean.expand(2, 1)).mean()
            optimizer.zero_grad()
            loss.backward()
            optimizer.step()
        fitted[kind] = (mean.item(), log_std.exp().item())
    half = math.atanh(1 - 1e-4) / 2
    assert fitted["nll"] == pytest.approx((half, half), rel=1e-2)
    assert math.tanh(fitted["mse"][0]) == pytest.approx(0.5, abs=1e-3)
    assert fitted["mse"][1] == 1.0  # exp(0): no gradient reached the spread


def test_bc_loss_is_checked_and_logged_under_its_own_name() -> None:
    from stable_baselines3.common.logger import configure

    env = gym.make("Pendulum-v1")
    with pytest.raises(ValueError, match="bc_loss must be one of"):
        RLPD("MlpPolicy", env, bc_loss="huber")
    obs = np.random.default_rng(0).normal(size=(64, 3)).astype(np.float32)
    model = RLPD("MlpPolicy", env, replay_buffer_class=DemoOnlineReplayBuffer, buffer_size=200, learning_starts=0,
                 batch_size=16, seed=0, bc_coef=1.0, bc_loss="mse")
    model.replay_buffer.add_demo_transitions(obs, obs, np.full((64, 1), 0.5, np.float32), np.zeros(64),
                                             np.zeros(64, bool))
    model.set_logger(configure(None, [""]))
    model.train(gradient_steps=2, batch_size=16)
    assert "train/bc_mse" in model.logger.name_to_value and "train/bc_nll" not in model.logger.name_to_value


# ---------------------------------------------------------------------------- the actor's spread bound

def test_log_std_max_bounds_the_actors_spread_and_survives_save_load(tmp_path) -> None:
    env = gym.make("Pendulum-v1")
    model = RLPD("MlpPolicy", env, buffer_size=100, seed=0, policy_kwargs={"log_std_max": 0.0})
    with th.no_grad():  # a raw log-std output far above the bound
        model.actor.log_std.bias.fill_(5.0)
    obs = th.as_tensor(np.random.default_rng(0).normal(size=(8, 3)).astype(np.float32))
    _, log_std, _ = model.actor.get_action_dist_params(obs)
    assert th.all(log_std == 0.0)
    model.save(tmp_path / "m.zip")
    loaded = RLPD.load(tmp_path / "m.zip", device="cpu")
    assert loaded.policy.log_std_max == 0.0 and loaded.actor.log_std_max == 0.0
    assert th.all(loaded.actor.get_action_dist_params(obs)[1] == 0.0)
    default = RLPD("MlpPolicy", env, buffer_size=100, seed=0)
    assert default.actor.log_std_max == 2.0  # SB3's LOG_STD_MAX
    for bad in (3.0, -25.0, "0", True):
        with pytest.raises(ValueError, match="log_std_max"):
            RLPD("MlpPolicy", env, buffer_size=100, policy_kwargs={"log_std_max": bad})


def test_a_model_saved_without_the_bound_loads_with_sb3s_and_gsde_refuses_one(tmp_path) -> None:
    env = gym.make("Pendulum-v1")
    RLPD("MlpPolicy", env, buffer_size=100, seed=0).save(tmp_path / "old.zip")  # no log_std_max in policy_kwargs
    assert RLPD.load(tmp_path / "old.zip", device="cpu").actor.log_std_max == 2.0
    with pytest.raises(ValueError, match="gSDE"):
        RLPD("MlpPolicy", env, buffer_size=100, use_sde=True, policy_kwargs={"log_std_max": 0.0})
