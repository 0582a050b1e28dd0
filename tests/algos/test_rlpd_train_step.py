"""RLPD's fast gradient step computes what the plain one computes: the ensemble's subset and detached
evaluations, features extracted once, the fused Adam kernel (also after a load), the spatial embedding."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
import torch as th
from gymnasium import spaces
from stable_baselines3.common.logger import configure
from stable_baselines3.common.utils import polyak_update

from share_rl_algos import RLPD, DemoOnlineReplayBuffer
from share_rl_algos.rlpd.policies import fast_adam_kwargs
from share_rl_algos.vision import SpatialEmbeddingExtractor
from share_rl_algos.vision.features import FEATURE_KEY, spatial_embedding


class SpacesEnv(gym.Env):
    """Spaces only: the tests fill the buffers themselves."""

    def __init__(self, observation_space: spaces.Space) -> None:
        self.observation_space = observation_space
        self.action_space = spaces.Box(-1, 1, (3,), np.float32)

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        return self.observation_space.sample(), {}

    def step(self, action):
        return self.observation_space.sample(), 0.0, False, False, {}


DICT_SPACE = spaces.Dict({FEATURE_KEY: spaces.Box(-np.inf, np.inf, (8, 3, 3), np.float32),
                          "state": spaces.Box(-np.inf, np.inf, (2, 4), np.float32)})
BOX_SPACE = spaces.Box(-np.inf, np.inf, (6,), np.float32)
SGD = {"optimizer_class": th.optim.SGD}  # not Adam, which turns float noise in tiny gradients into full steps

CONFIGS = {
    "rlpd preset, actor every step": lambda: RLPD(
        "MlpPolicy", SpacesEnv(BOX_SPACE), preset="rlpd", actor_update="every", gradient_steps=3, batch_size=16,
        buffer_size=200, seed=0, learning_rate=1e-2, policy_kwargs=dict(SGD, net_arch=[32, 32])),
    "SHaRe-RL: spatial extractor, demos, Q-filtered BC": lambda: RLPD(
        "MultiInputPolicy", SpacesEnv(DICT_SPACE), batch_size=16, buffer_size=200, seed=0, learning_rate=1e-2,
        bc_coef=1.0, bc_q_filter=True, replay_buffer_class=DemoOnlineReplayBuffer,
        policy_kwargs=dict(SGD, net_arch=[32, 32], features_extractor_class=SpatialEmbeddingExtractor,
                           features_extractor_kwargs={"bottleneck": 16})),
    "squared-error BC, Q-filtered": lambda: RLPD(
        "MultiInputPolicy", SpacesEnv(DICT_SPACE), batch_size=16, buffer_size=200, seed=0, learning_rate=1e-2,
        bc_coef=1.0, bc_q_filter=True, bc_loss="mse", replay_buffer_class=DemoOnlineReplayBuffer,
        policy_kwargs=dict(SGD, net_arch=[32, 32], features_extractor_class=SpatialEmbeddingExtractor,
                           features_extractor_kwargs={"bottleneck": 16})),
    "shared extractor, 4 of 6 critics, min-Q actor, every step": lambda: RLPD(
        "MultiInputPolicy", SpacesEnv(DICT_SPACE), n_critics=6, critic_subset=4, actor_update="every",
        gradient_steps=2, batch_size=16, buffer_size=200, seed=0, learning_rate=1e-2, bc_coef=0.5, bc_q_filter=True,
        replay_buffer_class=DemoOnlineReplayBuffer, entropy_backup=True,
        policy_kwargs=dict(SGD, net_arch=[32, 32], features_extractor_class=SpatialEmbeddingExtractor,
                           features_extractor_kwargs={"bottleneck": 16}, share_features_extractor=True)),
}


def _random_obs(space: spaces.Space, rng: np.random.Generator, n: int):
    if isinstance(space, spaces.Dict):
        return {k: rng.normal(size=(n, *s.shape)).astype(np.float32) for k, s in space.spaces.items()}
    return rng.normal(size=(n, *space.shape)).astype(np.float32)


def _filled(model: RLPD) -> RLPD:
    rng = np.random.default_rng(0)
    space, buf = model.observation_space, model.replay_buffer
    if isinstance(buf, DemoOnlineReplayBuffer):
        buf.add_demo_transitions(_random_obs(space, rng, 40), _random_obs(space, rng, 40),
                                 rng.uniform(-1, 1, (40, 3)).astype(np.float32), rng.uniform(size=40) > 0.7,
                                 rng.uniform(size=40) > 0.9)
    for _ in range(40):
        buf.add(_random_obs(space, rng, 1), _random_obs(space, rng, 1), rng.uniform(-1, 1, (1, 3)).astype(np.float32),
                (rng.uniform(size=1) > 0.7).astype(np.float32), (rng.uniform(size=1) > 0.9).astype(np.float32), [{}])
    model.set_logger(configure(None, [""]))
    return model


def plain_train(model: RLPD, gradient_steps: int, batch_size: int) -> dict[str, float]:
    """RLPD's gradient steps written the plain way (as SB3's SAC writes its own): every target critic evaluated
    and the subset picked after, the actor loss through ``critic(obs, actions)`` as SB3 calls it, the Q-filter
    extracting its own features, SB3's ``polyak_update``."""
    model.policy.set_training_mode(True)
    logs: dict[str, list[float]] = {"critic_loss": [], "actor_loss": [], "bc_nll": [], "bc_mse": [], "bc_kept": []}
    for step in range(gradient_steps):
        data = model.replay_buffer.sample(batch_size)
        learned = model.ent_coef_optimizer is not None
        ent_coef = th.exp(model.log_ent_coef.detach()) if learned else model.ent_coef_tensor
        with th.no_grad():
            next_actions, next_log_prob = model.actor.action_log_prob(data.next_observations)
            next_q = th.cat(model.critic_target(data.next_observations, next_actions), dim=1).T  # (E, B)
            subset = th.randperm(model.n_critics)[: model.critic_subset]
            next_q = next_q[subset].min(dim=0).values.unsqueeze(1)
            if model.entropy_backup:
                next_q = next_q - ent_coef * next_log_prob.reshape(-1, 1)
            target = data.rewards + (1 - data.dones) * model.gamma * next_q
        q = th.cat(model.critic(data.observations, data.actions), dim=1).T
        critic_loss = 0.5 * ((q - target.T) ** 2).mean(dim=1).sum()
        model.critic.optimizer.zero_grad()
        critic_loss.backward()
        model.critic.optimizer.step()
        logs["critic_loss"].append(critic_loss.item())
        polyak_update(model.critic.parameters(), model.critic_target.parameters(), model.tau)
        if model.actor_update == "every" or step == gradient_steps - 1:
            mean, log_std, kwargs = model.actor.get_action_dist_params(data.observations)
            actions_pi, log_prob = model.actor.action_dist.log_prob_from_params(mean, log_std, **kwargs)
            ent_coef, _ = model._temperature(log_prob.reshape(-1, 1))
            q_pi = model._reduce_q(th.cat(model.critic(data.observations, actions_pi), dim=1).T)
            actor_loss = (ent_coef * log_prob - q_pi).mean()
            n = model._demo_rows(batch_size)
            if model.bc_coef > 0 and n > 0:
                if model.bc_loss == "nll":
                    nll = -model._demo_distribution(mean, log_std, kwargs, n).log_prob(
                        data.actions[:n].clamp(-1 + 1e-4, 1 - 1e-4))
                else:
                    nll = ((th.tanh(mean[:n]) - data.actions[:n]) ** 2).sum(dim=1)
                if model.bc_q_filter:
                    with th.no_grad():
                        demo_obs = {k: v[:n] for k, v in data.observations.items()} \
                            if isinstance(data.observations, dict) else data.observations[:n]
                        keep = (model._reduce_q(th.cat(model.critic(demo_obs, data.actions[:n]), dim=1).T)
                                > q_pi[:n]).float()
                    nll = nll * keep
                    logs["bc_kept"].append(keep.mean().item())
                actor_loss = actor_loss + model.bc_coef * nll.mean()
                logs[f"bc_{model.bc_loss}"].append(nll.mean().item())
            model.actor.optimizer.zero_grad()
            actor_loss.backward()
            model.actor.optimizer.step()
            logs["actor_loss"].append(actor_loss.item())
    model._n_updates += gradient_steps
    return {f"train/{k}": float(np.mean(v)) for k, v in logs.items() if v}


@pytest.mark.parametrize("name", list(CONFIGS))
def test_the_fast_train_step_equals_the_plain_one(name: str) -> None:
    fast, plain = _filled(CONFIGS[name]()), _filled(CONFIGS[name]())
    for p, q in zip(fast.policy.parameters(), plain.policy.parameters(), strict=True):
        assert th.equal(p, q)
    for _ in range(2):
        seed = int(np.random.default_rng(len(name)).integers(1 << 30))
        np.random.seed(seed), th.manual_seed(seed)
        fast.train(fast.gradient_steps, fast.batch_size)
        np.random.seed(seed), th.manual_seed(seed)
        expected = plain_train(plain, plain.gradient_steps, plain.batch_size)
        for key, value in expected.items():
            assert fast.logger.name_to_value[key] == pytest.approx(value, rel=1e-5, abs=1e-6), key
    assert fast._n_updates == plain._n_updates
    for (key, p), q in zip(fast.policy.state_dict().items(), plain.policy.state_dict().values(), strict=True):
        th.testing.assert_close(p, q, rtol=1e-5, atol=1e-6, msg=key)
    if "shared" in name:  # SB3's rule: the critic loss does not train a shared extractor
        critic_params = {id(p) for group in fast.critic.optimizer.param_groups for p in group["params"]}
        assert not critic_params & {id(p) for p in fast.actor.features_extractor.parameters()}


def test_ensemble_evaluates_a_subset_and_detached_parameters() -> None:
    model = RLPD("MlpPolicy", SpacesEnv(BOX_SPACE), preset="rlpd", buffer_size=100, seed=0)
    critic = model.critic
    obs, actions = th.randn(5, 6), th.rand(5, 3, requires_grad=True)
    members = th.tensor([7, 2, 4])
    th.testing.assert_close(critic.q_all(obs, actions, members), critic.q_all(obs, actions)[members])
    features = critic.features(obs)
    critic.q_from_features(features, actions, detach_params=True).sum().backward()
    assert all(p.grad is None for p in critic.q_ensemble.parameters())
    grad_detached, actions.grad = actions.grad.clone(), None
    critic.q_from_features(features, actions).sum().backward()
    th.testing.assert_close(actions.grad, grad_detached)
    assert all(p.grad is not None for p in critic.q_ensemble.parameters())


def test_the_target_evaluates_only_the_subset_it_takes_the_min_of(monkeypatch) -> None:
    model = _filled(RLPD("MlpPolicy", SpacesEnv(BOX_SPACE), preset="rlpd", buffer_size=200, batch_size=8, seed=0))
    widths = []
    real = model.critic_target.q_from_features

    def spy(features, actions, members=None, detach_params=False):
        out = real(features, actions, members, detach_params)
        widths.append(len(out))
        return out

    monkeypatch.setattr(model.critic_target, "q_from_features", spy)
    model.train(gradient_steps=4, batch_size=8)
    assert widths == [model.critic_subset] * 4 == [2] * 4


def test_adam_runs_a_multi_tensor_kernel_also_after_loading_an_older_file(tmp_path) -> None:
    kernel = fast_adam_kwargs()
    assert kernel in ({"fused": True}, {"foreach": True})
    key = next(iter(kernel))
    model = _filled(RLPD("MlpPolicy", SpacesEnv(BOX_SPACE), buffer_size=200, batch_size=8, seed=0))
    optimizers = [model.actor.optimizer, model.critic.optimizer]
    assert all(g[key] for opt in optimizers for g in opt.param_groups)
    model.train(gradient_steps=2, batch_size=8)
    for opt in optimizers:  # what a file saved before the fast kernel was the default holds
        for group in opt.param_groups:
            group.update(fused=None, foreach=None)
    model.save(tmp_path / "old")
    loaded = RLPD.load(tmp_path / "old", env=SpacesEnv(BOX_SPACE))
    loaded_opts = [loaded.actor.optimizer, loaded.critic.optimizer]
    assert all(g[key] for opt in loaded_opts for g in opt.param_groups)
    for new, old in zip(loaded_opts, optimizers, strict=True):  # the moments came with the file
        for p_new, p_old in zip(new.param_groups[0]["params"], old.param_groups[0]["params"], strict=True):
            th.testing.assert_close(new.state[p_new]["exp_avg"], old.state[p_old]["exp_avg"])
    _filled(loaded).train(gradient_steps=2, batch_size=8)
    # a caller's own choice stands
    single = RLPD("MlpPolicy", SpacesEnv(BOX_SPACE), buffer_size=100,
                  policy_kwargs={"optimizer_kwargs": {"foreach": False}})
    assert single.critic.optimizer.param_groups[0]["foreach"] is False
    assert not single.critic.optimizer.param_groups[0]["fused"]


def test_spatial_embedding_equals_the_einsum() -> None:
    fmap, kernel = th.randn(5, 6, 3, 4), th.randn(6, 3, 4, 2)
    th.testing.assert_close(spatial_embedding(fmap, kernel), th.einsum("bchw,chwk->bck", fmap, kernel).flatten(1))
