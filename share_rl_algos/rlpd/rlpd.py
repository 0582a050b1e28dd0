"""RLPD as an SB3 algorithm: SAC with a LayerNorm critic ensemble, random-subset target min, UTD.

Subclasses SB3's SAC and overrides only ``train`` (the precedent is sb3-contrib's TQC), so
``learn``, ``predict``, callbacks, logging, ``save``/``load`` and ``progress_bar`` are SB3's.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import torch as th
from stable_baselines3.common.utils import polyak_update
from stable_baselines3.sac import SAC

from share_rl_algos.common.interventions import InterventionMixin
from share_rl_algos.rlpd.policies import MlpRLPDPolicy, MultiInputRLPDPolicy, RLPDPolicy
from share_rl_algos.rlpd.presets import DEFAULT_PRESET, preset

Q_REDUCTIONS = ("mean", "min")


class RLPD(InterventionMixin, SAC):
    """RLPD (Ball et al. 2023) with the SHaRe-RL / HIL-SERL variations as parameters.

    All SAC parameters apply. In addition:

    :param preset: ``"share-rl"`` (default), ``"rlpd"`` or ``"hil-serl"``
        (:mod:`share_rl_algos.rlpd.presets`); explicit arguments override the preset.
    :param n_critics: ensemble size E.
    :param critic_subset: m critics drawn at random (every gradient step) for the target min.
    :param actor_q_reduction: ``"mean"`` (RLPD) or ``"min"`` over the critics in the actor loss.
    :param entropy_backup: subtract the entropy term in the TD target.
    :param actor_update: ``"last"`` updates the actor once per ``train`` call after the
        ``gradient_steps`` critic steps (RLPD's UTD); ``"every"`` after every critic step.
    :param target_entropy: ``"auto"`` = -|A|/2 (RLPD / the authors' code), or a float.
    :param bc_coef: weight of a behaviour-cloning term (tanh-Gaussian NLL of the demo half of each
        batch) added to the actor loss; 0 (default) is plain RLPD. The SHaRe-RL authors' code
        carries a BC term; with a 0/1 sparse reward the critic separates actions only weakly early
        on, and pure RLPD's actor stayed uncorrelated with the demos after 6000 steps while BC alone
        on the same features and data solved the task (see benchmarks/results/quick_learning.json).
    :param bc_q_filter: keep a demo row in the BC term only where the critic rates its action above
        the policy's (the Q-filter of Nair et al. 2018, "Overcoming Exploration in RL with
        Demonstrations"): BC guides early learning and fades where the policy has become better than
        the (slow, one-axis-at-a-time) operator. The loss is averaged over all demo rows, so its
        weight falls with the share kept (logged as ``train/bc_kept``).

    Intervened steps are stored with the executed action (:class:`InterventionMixin`).
    """

    policy_aliases = {"MlpPolicy": MlpRLPDPolicy, "MultiInputPolicy": MultiInputRLPDPolicy}

    def __init__(self, policy: str | type[RLPDPolicy], env, preset_name: str | None = None, *,
                 n_critics: int | None = None, critic_subset: int | None = None,
                 actor_q_reduction: str | None = None, entropy_backup: bool | None = None,
                 actor_update: str = "last", target_entropy: str | float = "auto", bc_coef: float = 0.0,
                 bc_q_filter: bool = False, **kwargs: Any) -> None:
        params = preset(preset_name or DEFAULT_PRESET)
        for key in ("gradient_steps", "batch_size", "gamma", "tau", "ent_coef"):
            kwargs.setdefault(key, params[key])
        self.n_critics = int(n_critics if n_critics is not None else params["n_critics"])
        self.critic_subset = int(critic_subset if critic_subset is not None else params["critic_subset"])
        self.actor_q_reduction = actor_q_reduction or params["actor_q_reduction"]
        self.entropy_backup = params["entropy_backup"] if entropy_backup is None else bool(entropy_backup)
        self.actor_update = actor_update
        if not (np.isfinite(bc_coef) and bc_coef >= 0):
            raise ValueError(f"bc_coef must be >= 0, got {bc_coef}")
        self.bc_coef = float(bc_coef)
        self.bc_q_filter = bool(bc_q_filter)
        self.preset_name = preset_name or DEFAULT_PRESET
        if not 1 <= self.critic_subset <= self.n_critics:
            raise ValueError(f"critic_subset must be in [1, n_critics={self.n_critics}], got {self.critic_subset}")
        if self.actor_q_reduction not in Q_REDUCTIONS:
            raise ValueError(f"actor_q_reduction must be one of {Q_REDUCTIONS}, got {self.actor_q_reduction!r}")
        if actor_update not in ("last", "every"):
            raise ValueError(f"actor_update must be 'last' or 'every', got {actor_update!r}")
        policy_kwargs = dict(kwargs.pop("policy_kwargs", None) or {})
        policy_kwargs.setdefault("n_critics", self.n_critics)
        kwargs.setdefault("target_update_interval", 1)
        super().__init__(policy, env, policy_kwargs=policy_kwargs, target_entropy=target_entropy, **kwargs)
        # -|A|/2 (RLPD, the authors' code) instead of SAC's -|A|; load() without an env restores the saved value
        if target_entropy == "auto" and getattr(self, "action_space", None) is not None:
            self.target_entropy = float(-np.prod(self.action_space.shape) / 2)

    def _temperature(self, log_prob: th.Tensor) -> tuple[th.Tensor, float | None]:
        if self.ent_coef_optimizer is None:
            return self.ent_coef_tensor, None
        ent_coef = th.exp(self.log_ent_coef.detach())
        loss = -(self.log_ent_coef * (log_prob + self.target_entropy).detach()).mean()
        self.ent_coef_optimizer.zero_grad()
        loss.backward()
        self.ent_coef_optimizer.step()
        return ent_coef, loss.item()

    def train(self, gradient_steps: int, batch_size: int = 64) -> None:
        self.policy.set_training_mode(True)
        optimizers = [self.actor.optimizer, self.critic.optimizer]
        if self.ent_coef_optimizer is not None:
            optimizers.append(self.ent_coef_optimizer)
        self._update_learning_rate(optimizers)
        critic_losses, actor_losses, ent_coefs, ent_losses, q_means, bc_losses, bc_kept = [], [], [], [], [], [], []
        for step in range(gradient_steps):
            data = self.replay_buffer.sample(batch_size, env=self._vec_normalize_env)
            discounts = data.discounts if data.discounts is not None else self.gamma
            ent_coef = th.exp(self.log_ent_coef.detach()) if self.ent_coef_optimizer is not None else self.ent_coef_tensor
            with th.no_grad():
                next_actions, next_log_prob = self.actor.action_log_prob(data.next_observations)
                next_q = self.critic_target.q_all(data.next_observations, next_actions)  # (E, B)
                subset = th.randperm(self.n_critics, device=next_q.device)[: self.critic_subset]
                next_q = next_q[subset].min(dim=0).values.unsqueeze(1)
                if self.entropy_backup:
                    next_q = next_q - ent_coef * next_log_prob.reshape(-1, 1)
                target = data.rewards + (1 - data.dones) * discounts * next_q  # (B, 1)
            q = self.critic.q_all(data.observations, data.actions)  # (E, B)
            critic_loss = 0.5 * ((q - target.T) ** 2).mean(dim=1).sum()
            self.critic.optimizer.zero_grad()
            critic_loss.backward()
            self.critic.optimizer.step()
            critic_losses.append(critic_loss.item())
            q_means.append(q.mean().item())
            polyak_update(self.critic.parameters(), self.critic_target.parameters(), self.tau)
            polyak_update(self.batch_norm_stats, self.batch_norm_stats_target, 1.0)
            if self.actor_update == "every" or step == gradient_steps - 1:
                mean, log_std, dist_kwargs = self.actor.get_action_dist_params(data.observations)
                actions_pi, log_prob = self.actor.action_dist.log_prob_from_params(mean, log_std, **dist_kwargs)
                log_prob = log_prob.reshape(-1, 1)
                ent_coef, ent_loss = self._temperature(log_prob)
                q_pi = self._reduce_q(self.critic.q_all(data.observations, actions_pi))
                actor_loss = (ent_coef * log_prob.flatten() - q_pi).mean()
                n_demo = self._demo_rows(batch_size)
                if self.bc_coef > 0 and n_demo > 0:
                    demo_actions = data.actions[:n_demo].clamp(-1 + 1e-4, 1 - 1e-4)  # atanh is infinite at +-1
                    dist = self.actor.action_dist.proba_distribution(mean[:n_demo], log_std[:n_demo])
                    nll = -dist.log_prob(demo_actions)
                    if self.bc_q_filter:
                        with th.no_grad():
                            demo_obs = _rows(data.observations, n_demo)
                            keep = (self._reduce_q(self.critic.q_all(demo_obs, data.actions[:n_demo]))
                                    > q_pi[:n_demo]).float()
                        nll = nll * keep
                        bc_kept.append(keep.mean().item())
                    bc_nll = nll.mean()
                    actor_loss = actor_loss + self.bc_coef * bc_nll
                    bc_losses.append(bc_nll.item())
                self.actor.optimizer.zero_grad()
                actor_loss.backward()
                self.actor.optimizer.step()
                actor_losses.append(actor_loss.item())
                ent_coefs.append(float(ent_coef))
                if ent_loss is not None:
                    ent_losses.append(ent_loss)
        self._n_updates += gradient_steps
        self.logger.record("train/n_updates", self._n_updates, exclude="tensorboard")
        self.logger.record("train/critic_loss", float(np.mean(critic_losses)))
        self.logger.record("train/q_mean", float(np.mean(q_means)))
        if actor_losses:
            self.logger.record("train/actor_loss", float(np.mean(actor_losses)))
            self.logger.record("train/ent_coef", float(np.mean(ent_coefs)))
        if ent_losses:
            self.logger.record("train/ent_coef_loss", float(np.mean(ent_losses)))
        if bc_losses:
            self.logger.record("train/bc_nll", float(np.mean(bc_losses)))
        if bc_kept:
            self.logger.record("train/bc_kept", float(np.mean(bc_kept)))

    def _reduce_q(self, q: th.Tensor) -> th.Tensor:
        """(E, B) ensemble values -> (B,) as the actor loss sees them (``actor_q_reduction``)."""
        return q.mean(dim=0) if self.actor_q_reduction == "mean" else q.min(dim=0).values

    def _demo_rows(self, batch_size: int) -> int:
        """Rows of a sampled batch that came from the demo buffer (they come first)."""
        split = getattr(self.replay_buffer, "split", None)
        return split(batch_size)[0] if split is not None else 0


def _rows(observations, n: int):
    """The first ``n`` rows of a batch of (Dict or array) observations."""
    return {k: v[:n] for k, v in observations.items()} if isinstance(observations, dict) else observations[:n]
