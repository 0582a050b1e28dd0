"""RLPD as an SB3 algorithm: SAC with a LayerNorm critic ensemble, random-subset target min, UTD.

Subclasses SB3's SAC with SAC's full signature and overrides ``train`` (the precedent is
sb3-contrib's TQC), so ``learn``, ``predict``, callbacks, logging, ``save``/``load`` and
``progress_bar`` are SB3's.
"""

from __future__ import annotations

import math

from collections import defaultdict
from typing import Any, ClassVar, TypeVar

import numpy as np
import torch as th
from stable_baselines3.common.buffers import ReplayBuffer
from stable_baselines3.common.noise import ActionNoise
from stable_baselines3.common.policies import BasePolicy
from stable_baselines3.common.type_aliases import GymEnv, MaybeCallback, Schedule
from stable_baselines3.common.utils import polyak_update
from stable_baselines3.sac import SAC

from share_rl_algos.common.buffers import DemoOnlineReplayBuffer
from share_rl_algos.common.interventions import InterventionMixin
from share_rl_algos.rlpd.policies import MlpRLPDPolicy, MultiInputRLPDPolicy, RLPDActor, RLPDPolicy
from share_rl_algos.rlpd.presets import DEFAULT_PRESET, resolve

Q_REDUCTIONS = ("mean", "min")
ACTOR_UPDATES = ("last", "every")
BC_LOSSES = ("nll", "mse")
#: Optimizer param-group keys that pick a kernel, not the update (:meth:`RLPD.set_parameters`).
_KERNEL_KEYS = ("fused", "foreach")

SelfRLPD = TypeVar("SelfRLPD", bound="RLPD")


class RLPD(InterventionMixin, SAC):
    """RLPD (Ball et al. 2023, "Efficient Online RL with Offline Data") with the SHaRe-RL / HIL-SERL
    variations as parameters: SAC with an ensemble of ``n_critics`` LayerNorm critics, a TD target
    on the min of a random subset of ``critic_subset`` of them, many critic updates per env step
    (UTD = ``gradient_steps``) and an optional behaviour-cloning term on the demo rows of each batch.

    Used exactly like SB3's SAC: the arguments up to ``_init_setup_model`` are SAC's, in SAC's order;
    RLPD's own follow, keyword-only. The arguments that default to ``None`` take the value of
    ``preset`` (:mod:`share_rl_algos.rlpd.presets`); an explicit value wins.

    :param policy: ``"MlpPolicy"``, ``"MultiInputPolicy"`` or an :class:`~share_rl_algos.rlpd.policies.RLPDPolicy`
        subclass (SAC's actor with LayerNorm, the critic an ensemble).
    :param env: the environment to learn from (if registered in Gymnasium, can be str).
    :param learning_rate: Adam learning rate of actor, critics and temperature; a float or a function of
        the progress remaining (from 1 to 0).
    :param buffer_size: size of the replay buffer (the online half of a ``DemoOnlineReplayBuffer``).
    :param learning_starts: how many env steps to collect (uniform random actions) before learning starts.
    :param batch_size: minibatch size of each gradient step. None = the preset's value.
    :param tau: the soft (Polyak) target update coefficient, in (0, 1]. None = the preset's value.
    :param gamma: the discount factor. None = the preset's value.
    :param train_freq: update the model every ``train_freq`` steps, or a tuple such as ``(5, "step")`` or
        ``(2, "episode")``.
    :param gradient_steps: critic gradient steps after each rollout (the update-to-data ratio; ``-1`` =
        as many as env steps collected). None = the preset's value.
    :param action_noise: action noise added to the policy's actions while exploring (None by default).
    :param replay_buffer_class: replay buffer class (None = SB3's choice for the observation space); RLPD's
        symmetric demo/online sampling is :class:`~share_rl_algos.common.buffers.DemoOnlineReplayBuffer`.
    :param replay_buffer_kwargs: keyword arguments of the replay buffer.
    :param optimize_memory_usage: SB3's memory-efficient replay buffer (next obs not stored); not available
        with ``DemoOnlineReplayBuffer`` (it raises).
    :param n_steps: n-step returns (> 1 uses SB3's ``NStepReplayBuffer`` when ``replay_buffer_class`` is
        None; the TD target then uses its discounts). ``DemoOnlineReplayBuffer`` has no n-step returns:
        with it, values > 1 are rejected.
    :param ent_coef: the temperature alpha: a float to fix it, ``"auto"`` to learn it, ``"auto_0.1"`` to learn
        it from 0.1. None = the preset's value.
    :param ent_coef_max: the most a learned temperature may grow to (None = no cap): ``log(alpha)`` is
        clipped after each temperature step. Under a BC term the policy's entropy stays below the target,
        so an uncapped alpha only grows (docs/notes.md, "Temperature and discount").
    :param target_update_interval: Polyak-update the target critics every ``target_update_interval``
        gradient steps, counted over the whole run (``_n_updates``); 1 = every step, as RLPD does.
    :param target_entropy: target entropy of the learned temperature: ``"auto"`` = -|A|/2 (RLPD, the
        SHaRe-RL authors' code; SAC uses -|A|) or a float. Unused when ``ent_coef`` is fixed (as in SAC).
    :param use_sde: generalised State-Dependent Exploration (gSDE) instead of a diagonal Gaussian; the noise
        matrix is resampled before each gradient step, as in SAC.
    :param sde_sample_freq: with gSDE, resample the noise matrix every n env steps (-1 = once per rollout).
    :param use_sde_at_warmup: with gSDE, explore with it instead of uniform actions before ``learning_starts``.
    :param stats_window_size: episodes averaged in the rollout logs (success rate, length, return).
    :param tensorboard_log: TensorBoard log folder (None = no TensorBoard); runs are named ``RLPD_N``.
    :param policy_kwargs: keyword arguments of the policy (``net_arch``, ``layer_norm``, ``features_extractor_class``,
        ...). The ensemble size is ``n_critics``: a different ``policy_kwargs["n_critics"]`` is rejected.
    :param verbose: 0 no output, 1 info messages, 2 debug messages.
    :param seed: seed of the pseudo-random generators.
    :param device: torch device (``"cpu"``, ``"cuda"``, ``"auto"``).
    :param _init_setup_model: build the networks at construction (``load`` passes False).
    :param preset: the named set of the None-defaulted arguments: ``"share-rl"`` (default), ``"rlpd"`` or
        ``"hil-serl"`` (:data:`~share_rl_algos.rlpd.presets.PRESETS`); an unknown name raises ValueError.
    :param n_critics: ensemble size E. None = the preset's value.
    :param critic_subset: m critics drawn at random (every gradient step) for the target min, in [1, E].
        None = the preset's value.
    :param actor_q_reduction: ``"mean"`` (RLPD) or ``"min"`` over the E critics in the actor loss.
        None = the preset's value.
    :param entropy_backup: subtract the entropy term in the TD target. None = the preset's value.
    :param actor_update: ``"last"`` updates actor and temperature once per ``train`` call, after the
        ``gradient_steps`` critic steps (RLPD's UTD); ``"every"`` after every critic step.
    :param bc_coef: weight of a behaviour-cloning term (tanh-Gaussian NLL of the demo rows of each batch)
        added to the actor loss, >= 0; 0 (default) is plain RLPD. Needs a ``DemoOnlineReplayBuffer``
        (the demo rows come from it). The SHaRe-RL authors' code carries a BC term; with a 0/1 sparse
        reward the critic separates actions only weakly early on, and pure RLPD's actor stayed
        uncorrelated with the demos after 6000 steps while BC alone on the same features and data
        solved the task (see benchmarks/results/quick_learning.json).
    :param bc_q_filter: keep a demo row in the BC term only where the critic rates its action above the
        policy's (the Q-filter of Nair et al. 2018, "Overcoming Exploration in RL with Demonstrations"):
        BC guides early learning and fades where the policy has become better than the (slow,
        one-axis-at-a-time) operator. The loss is averaged over all demo rows, so its weight falls with
        the share kept (logged as ``train/bc_kept``). Without a BC term (``bc_coef=0``) it has nothing to filter.
    :param bc_loss: what the BC term measures (:func:`bc_row_loss`): ``"nll"`` (default) the demo action's
        tanh-Gaussian negative log-likelihood, which fits the policy's spread as well as its mean (logged as
        ``train/bc_nll``); ``"mse"`` the squared distance of the policy's deterministic action from the demo
        action (the Q-filter paper's ``||pi(s) - a||^2``), which leaves the spread to the temperature and
        the critic (logged as ``train/bc_mse``). Demo actions of an operator who moves one axis at a time
        are a mix of 0 and +-1 on each axis; a Gaussian fitted to that mix is wide (docs/notes.md,
        "The intervention rate").

    Intervened steps are stored with the executed action
    (:class:`~share_rl_algos.common.interventions.InterventionMixin`).

    A gradient step computes what the plain one would, with less work: only the m target critics of the
    min are evaluated; the actor loss reads the critics with their weights detached and the critic's
    features of the batch extracted once, without gradient (the actor loss trains the actor only, as in
    SB3, where the critics' gradients from it are discarded), and the Q-filter reuses them; with
    ``share_features_extractor=True`` one forward of the extractor serves actor and critic; Adam runs its
    fused kernel (:class:`~share_rl_algos.rlpd.policies.RLPDPolicy`); losses stay on the device until logged.
    """

    policy_aliases: ClassVar[dict[str, type[BasePolicy]]] = {
        "MlpPolicy": MlpRLPDPolicy, "MultiInputPolicy": MultiInputRLPDPolicy,
    }
    policy: RLPDPolicy

    def __init__(
        self,
        policy: str | type[RLPDPolicy],
        env: GymEnv | str,
        learning_rate: float | Schedule = 3e-4,
        buffer_size: int = 1_000_000,
        learning_starts: int = 100,
        batch_size: int | None = None,
        tau: float | None = None,
        gamma: float | None = None,
        train_freq: int | tuple[int, str] = 1,
        gradient_steps: int | None = None,
        action_noise: ActionNoise | None = None,
        replay_buffer_class: type[ReplayBuffer] | None = None,
        replay_buffer_kwargs: dict[str, Any] | None = None,
        optimize_memory_usage: bool = False,
        n_steps: int = 1,
        ent_coef: str | float | None = None,
        target_update_interval: int = 1,
        target_entropy: str | float = "auto",
        use_sde: bool = False,
        sde_sample_freq: int = -1,
        use_sde_at_warmup: bool = False,
        stats_window_size: int = 100,
        tensorboard_log: str | None = None,
        policy_kwargs: dict[str, Any] | None = None,
        verbose: int = 0,
        seed: int | None = None,
        device: th.device | str = "auto",
        _init_setup_model: bool = True,
        *,
        preset: str = DEFAULT_PRESET,
        n_critics: int | None = None,
        critic_subset: int | None = None,
        actor_q_reduction: str | None = None,
        entropy_backup: bool | None = None,
        actor_update: str = "last",
        bc_coef: float = 0.0,
        bc_q_filter: bool = False,
        ent_coef_max: float | None = None,
        bc_loss: str = "nll",
    ) -> None:
        if isinstance(policy, type) and not issubclass(policy, RLPDPolicy):
            raise TypeError(f"RLPD needs an RLPDPolicy (its critic is an ensemble), got {policy.__name__}; pass "
                            "'MlpPolicy', 'MultiInputPolicy' or a subclass of share_rl_algos.rlpd.policies.RLPDPolicy")
        values = resolve(preset, batch_size=batch_size, tau=tau, gamma=gamma, gradient_steps=gradient_steps,
                         ent_coef=ent_coef, n_critics=n_critics, critic_subset=critic_subset,
                         actor_q_reduction=actor_q_reduction, entropy_backup=entropy_backup)
        self.preset = preset
        self.n_critics = int(values["n_critics"])
        self.critic_subset = int(values["critic_subset"])
        self.actor_q_reduction = values["actor_q_reduction"]
        self.entropy_backup = bool(values["entropy_backup"])
        self.actor_update = actor_update
        self.bc_coef = float(bc_coef)
        self.bc_q_filter = bool(bc_q_filter)
        self.bc_loss = bc_loss
        self.ent_coef_max = ent_coef_max
        self._check_rlpd_arguments(replay_buffer_class, n_steps, target_update_interval)
        policy_kwargs = dict(policy_kwargs or {})
        if policy_kwargs.setdefault("n_critics", self.n_critics) != self.n_critics:
            raise ValueError(f"policy_kwargs['n_critics']={policy_kwargs['n_critics']} contradicts "
                             f"n_critics={self.n_critics}: set the ensemble size with RLPD's n_critics argument")
        super().__init__(
            policy, env, learning_rate=learning_rate, buffer_size=buffer_size, learning_starts=learning_starts,
            batch_size=values["batch_size"], tau=values["tau"], gamma=values["gamma"], train_freq=train_freq,
            gradient_steps=values["gradient_steps"], action_noise=action_noise,
            replay_buffer_class=replay_buffer_class, replay_buffer_kwargs=replay_buffer_kwargs,
            optimize_memory_usage=optimize_memory_usage, n_steps=n_steps, ent_coef=values["ent_coef"],
            target_update_interval=target_update_interval, target_entropy=target_entropy, use_sde=use_sde,
            sde_sample_freq=sde_sample_freq, use_sde_at_warmup=use_sde_at_warmup,
            stats_window_size=stats_window_size, tensorboard_log=tensorboard_log, policy_kwargs=policy_kwargs,
            verbose=verbose, seed=seed, device=device, _init_setup_model=_init_setup_model,
        )

    def _check_ent_coef_max(self, ent_coef: str | float) -> None:
        if self.ent_coef_max is None:
            return
        if isinstance(self.ent_coef_max, bool) or not isinstance(self.ent_coef_max, (int, float, np.number)) \
                or not (np.isfinite(self.ent_coef_max) and self.ent_coef_max > 0):
            raise ValueError(f"ent_coef_max must be a temperature > 0 (or None: no cap), got {self.ent_coef_max}")
        if not (isinstance(ent_coef, str) and ent_coef.startswith("auto")):
            raise ValueError(f"ent_coef_max caps a learned temperature, but ent_coef={ent_coef!r} is fixed: pass "
                             "ent_coef='auto' or 'auto_<initial>', or drop ent_coef_max")
        initial = float(ent_coef.split("_")[1]) if "_" in ent_coef else 1.0  # SB3's "auto" starts at 1.0
        if initial > self.ent_coef_max:
            raise ValueError(f"the initial temperature {initial} is above ent_coef_max={self.ent_coef_max}; start "
                             f"at or below the cap (ent_coef='auto_{self.ent_coef_max}')")

    def _check_rlpd_arguments(self, replay_buffer_class: type[ReplayBuffer] | None, n_steps: int,
                              target_update_interval: int) -> None:
        if not 1 <= self.critic_subset <= self.n_critics:
            raise ValueError(f"critic_subset must be in [1, n_critics={self.n_critics}], got {self.critic_subset}")
        if self.actor_q_reduction not in Q_REDUCTIONS:
            raise ValueError(f"actor_q_reduction must be one of {Q_REDUCTIONS}, got {self.actor_q_reduction!r}")
        if self.actor_update not in ACTOR_UPDATES:
            raise ValueError(f"actor_update must be one of {ACTOR_UPDATES}, got {self.actor_update!r}")
        if not (np.isfinite(self.bc_coef) and self.bc_coef >= 0):
            raise ValueError(f"bc_coef must be >= 0, got {self.bc_coef}")
        if self.bc_loss not in BC_LOSSES:
            raise ValueError(f"bc_loss must be one of {BC_LOSSES}, got {self.bc_loss!r}")
        demo_buffer = isinstance(replay_buffer_class, type) and issubclass(replay_buffer_class, DemoOnlineReplayBuffer)
        if self.bc_coef > 0 and not demo_buffer:
            raise ValueError(f"bc_coef={self.bc_coef} clones the demo rows of each batch, which only a "
                             "DemoOnlineReplayBuffer has: pass replay_buffer_class=DemoOnlineReplayBuffer")
        if n_steps > 1 and demo_buffer:
            raise ValueError(f"n_steps={n_steps}: DemoOnlineReplayBuffer has no n-step returns; use n_steps=1, or "
                             "replay_buffer_class=None for SB3's NStepReplayBuffer")
        if isinstance(target_update_interval, bool) or not isinstance(target_update_interval, (int, np.integer)) \
                or target_update_interval < 1:
            raise ValueError(f"target_update_interval must be an int >= 1, got {target_update_interval!r}")

    def _setup_model(self) -> None:
        # here rather than in __init__: load() sets the attributes (and its keyword overrides) and then calls this
        self._check_ent_coef_max(self.ent_coef)
        if self.ent_coef_max is not None:
            self.ent_coef_max = float(self.ent_coef_max)
        if self.target_entropy == "auto":
            # -|A|/2 (RLPD, the authors' code) instead of SAC's -|A|
            self.target_entropy = float(-np.prod(self.action_space.shape) / 2)
        super()._setup_model()

    def learn(
        self: SelfRLPD,
        total_timesteps: int,
        callback: MaybeCallback = None,
        log_interval: int = 4,
        tb_log_name: str = "RLPD",
        reset_num_timesteps: bool = True,
        progress_bar: bool = False,
    ) -> SelfRLPD:
        return super().learn(total_timesteps=total_timesteps, callback=callback, log_interval=log_interval,
                             tb_log_name=tb_log_name, reset_num_timesteps=reset_num_timesteps,
                             progress_bar=progress_bar)

    def set_parameters(self, load_path_or_dict, exact_match: bool = True, device: th.device | str = "auto") -> None:
        # Saved optimizer state carries the saving run's Adam kernel (``fused`` / ``foreach``, e.g. the slow
        # single-tensor one of a file written before RLPDPolicy chose the fused kernel); this run's choice wins.
        optimizers = [self.actor.optimizer, self.critic.optimizer]
        kernels = [[{k: g[k] for k in _KERNEL_KEYS if k in g} for g in opt.param_groups] for opt in optimizers]
        super().set_parameters(load_path_or_dict, exact_match=exact_match, device=device)
        for opt, groups in zip(optimizers, kernels, strict=True):
            for group, kernel in zip(opt.param_groups, groups, strict=True):
                group.update(kernel)
                if group.get("fused"):  # the fused kernel keeps its step counts as float32 next to the parameters
                    for param in group["params"]:
                        state = opt.state.get(param, {})
                        if "step" in state:
                            state["step"] = th.as_tensor(state["step"], dtype=th.float32, device=param.device)

    def _temperature(self, log_prob: th.Tensor) -> tuple[th.Tensor, th.Tensor | None]:
        if self.ent_coef_optimizer is None:
            return self.ent_coef_tensor, None
        ent_coef = th.exp(self.log_ent_coef.detach())
        loss = -(self.log_ent_coef * (log_prob + self.target_entropy).detach()).mean()
        self.ent_coef_optimizer.zero_grad()
        loss.backward()
        self.ent_coef_optimizer.step()
        self._clamp_temperature()
        return ent_coef, loss.detach()

    def _clamp_temperature(self) -> None:
        if self.ent_coef_max is not None and self.ent_coef_optimizer is not None:
            with th.no_grad():
                self.log_ent_coef.clamp_(max=math.log(self.ent_coef_max))

    def train(self, gradient_steps: int, batch_size: int = 64) -> None:
        self.policy.set_training_mode(True)
        self._clamp_temperature()  # a model loaded with a lower cap than it trained under
        optimizers = [self.actor.optimizer, self.critic.optimizer]
        if self.ent_coef_optimizer is not None:
            optimizers.append(self.ent_coef_optimizer)
        self._update_learning_rate(optimizers)
        # with an extractor shared by actor and critic, one forward of a batch's observations serves both
        shared = self.policy.share_features_extractor and isinstance(self.actor, RLPDActor)
        logs: dict[str, list[th.Tensor]] = defaultdict(list)  # tensors: no host sync per gradient step
        for step in range(gradient_steps):
            data = self.replay_buffer.sample(batch_size, env=self._vec_normalize_env)
            if self.use_sde:  # log_std has changed since the last sample (as SAC does)
                self.actor.reset_noise()
            update_actor = self.actor_update == "every" or step == gradient_steps - 1
            actor_features = None
            if shared and update_actor:
                actor_features = self.actor.extract_features(data.observations, self.actor.features_extractor)
            self._critic_step(data, None if actor_features is None else actor_features.detach(), logs)
            if (self._n_updates + step) % self.target_update_interval == 0:
                # counted over the run, not per call as in SAC (there an interval above gradient_steps
                # would update on every call)
                foreach_polyak_update(list(self.critic.parameters()), list(self.critic_target.parameters()), self.tau)
                polyak_update(self.batch_norm_stats, self.batch_norm_stats_target, 1.0)
            if update_actor:
                self._actor_step(data, batch_size, actor_features, logs)
        self._n_updates += gradient_steps
        self.logger.record("train/n_updates", self._n_updates, exclude="tensorboard")
        for key, name in (("critic_loss", "critic_loss"), ("q_mean", "q_mean"), ("actor_loss", "actor_loss"),
                          ("ent_coef", "ent_coef"), ("ent_loss", "ent_coef_loss"), ("bc_nll", "bc_nll"),
                          ("bc_mse", "bc_mse"), ("bc_kept", "bc_kept")):
            if logs[key]:
                self.logger.record(f"train/{name}", float(th.stack(logs[key]).double().mean()))

    def _critic_step(self, data, obs_features: th.Tensor | None, logs: dict[str, list[th.Tensor]]) -> None:
        """One TD step of the ensemble on a batch.

        :param obs_features: the critic's features of ``data.observations`` when already computed (a shared
            extractor, detached); None = extract them here.
        """
        discounts = data.discounts if data.discounts is not None else self.gamma
        ent_coef = th.exp(self.log_ent_coef.detach()) if self.ent_coef_optimizer is not None else self.ent_coef_tensor
        with th.no_grad():
            next_actions, next_log_prob = self.actor.action_log_prob(data.next_observations)
            subset = th.randperm(self.n_critics, device=self.device)[: self.critic_subset]
            # only the m target critics of the min are evaluated (all E when m = E: the min ignores the order)
            members = None if self.critic_subset == self.n_critics else subset
            next_q = self.critic_target.q_all(data.next_observations, next_actions, members)  # (m, B)
            next_q = next_q.min(dim=0).values.unsqueeze(1)
            if self.entropy_backup:
                next_q = next_q - ent_coef * next_log_prob.reshape(-1, 1)
            target = data.rewards + (1 - data.dones) * discounts * next_q  # (B, 1)
        features = self.critic.features(data.observations) if obs_features is None else obs_features
        q = self.critic.q_from_features(features, data.actions)  # (E, B)
        critic_loss = 0.5 * ((q - target.T) ** 2).mean(dim=1).sum()
        self.critic.optimizer.zero_grad()
        critic_loss.backward()
        self.critic.optimizer.step()
        logs["critic_loss"].append(critic_loss.detach())
        logs["q_mean"].append(q.detach().mean())

    def _actor_step(self, data, batch_size: int, features: th.Tensor | None,
                    logs: dict[str, list[th.Tensor]]) -> None:
        """One step of actor (+ BC term) and temperature on a batch, against the critics as they are now.

        :param features: the actor's features of ``data.observations`` (with gradient) when already computed
            (a shared extractor); None = extract them here.
        """
        obs = data.observations
        if features is not None:
            mean, log_std, dist_kwargs = self.actor.dist_params_from_features(features)
        else:
            mean, log_std, dist_kwargs = self.actor.get_action_dist_params(obs)
        actions_pi, log_prob = self.actor.action_dist.log_prob_from_params(mean, log_std, **dist_kwargs)
        log_prob = log_prob.reshape(-1, 1)
        ent_coef, ent_loss = self._temperature(log_prob)
        if features is not None:
            critic_features = features.detach()  # SB3: the critic loss does not train a shared extractor
        else:
            with th.no_grad():  # the actor loss trains the actor only: the critic's own extractor needs no gradient
                critic_features = self.critic.features(obs)
        # gradients reach the actor through the actions only, none the critics' weights
        q_pi = self._reduce_q(self.critic.q_from_features(critic_features, actions_pi, detach_params=True))
        actor_loss = (ent_coef * log_prob.flatten() - q_pi).mean()
        n_demo = self._demo_rows(batch_size)
        if self.bc_coef > 0 and n_demo > 0:
            demo_actions = data.actions[:n_demo]
            if self.bc_loss == "nll":
                per_row = bc_row_loss("nll", demo_actions,
                                      distribution=self._demo_distribution(mean, log_std, dist_kwargs, n_demo))
            else:
                per_row = bc_row_loss("mse", demo_actions, mean=mean[:n_demo])
            if self.bc_q_filter:
                with th.no_grad():
                    q_demo = self.critic.q_from_features(critic_features[:n_demo], demo_actions)
                    keep = (self._reduce_q(q_demo) > q_pi[:n_demo]).float()
                per_row = per_row * keep
                logs["bc_kept"].append(keep.mean())
            bc = per_row.mean()
            actor_loss = actor_loss + self.bc_coef * bc
            logs[f"bc_{self.bc_loss}"].append(bc.detach())
        self.actor.optimizer.zero_grad()
        actor_loss.backward()
        self.actor.optimizer.step()
        logs["actor_loss"].append(actor_loss.detach())
        logs["ent_coef"].append(th.as_tensor(ent_coef).detach().reshape(()))
        if ent_loss is not None:
            logs["ent_loss"].append(ent_loss)

    def _demo_distribution(self, mean: th.Tensor, log_std: th.Tensor, dist_kwargs: dict[str, th.Tensor], n: int):
        """The policy's action distribution on the first ``n`` (demo) rows of a batch."""
        if self.use_sde:  # gSDE: log_std is the noise matrix, shared by all rows; the latent is per row
            latent_sde = dist_kwargs["latent_sde"][:n]
            return self.actor.action_dist.proba_distribution(mean[:n], log_std, latent_sde=latent_sde)
        return self.actor.action_dist.proba_distribution(mean[:n], log_std[:n])

    def _reduce_q(self, q: th.Tensor) -> th.Tensor:
        """(E, B) ensemble values -> (B,) as the actor loss sees them (``actor_q_reduction``)."""
        return q.mean(dim=0) if self.actor_q_reduction == "mean" else q.min(dim=0).values

    def _demo_rows(self, batch_size: int) -> int:
        """Rows of a sampled batch that came from the demo buffer (they come first)."""
        split = getattr(self.replay_buffer, "split", None)
        return split(batch_size)[0] if split is not None else 0


def bc_row_loss(kind: str, demo_actions: th.Tensor, distribution=None, mean: th.Tensor | None = None) -> th.Tensor:
    """The behaviour-cloning loss of each demo row, shape ``(n,)``.

    :param kind: ``"nll"``: ``-log pi(a | s)`` under the policy's tanh-squashed ``distribution`` (SB3's),
        the demo actions clamped to ``+-(1 - 1e-4)`` first since atanh is infinite at the bounds;
        ``"mse"``: ``sum_i (tanh(mean_i) - a_i)^2``, the squared distance of the policy's deterministic
        action from the demo action (its pre-squash ``mean``), which carries no gradient to the spread.
    :param demo_actions: ``(n, |A|)`` demo actions, scaled to ``[-1, 1]``.
    :raises ValueError: an unknown ``kind``, or the input that ``kind`` needs missing.
    """
    if kind == "nll":
        if distribution is None:
            raise ValueError("bc_row_loss('nll', ...) needs the policy's distribution=...")
        return -distribution.log_prob(demo_actions.clamp(-1 + 1e-4, 1 - 1e-4))
    if kind == "mse":
        if mean is None:
            raise ValueError("bc_row_loss('mse', ...) needs the policy's pre-squash mean=...")
        return ((th.tanh(mean) - demo_actions) ** 2).sum(dim=-1)
    raise ValueError(f"unknown BC loss {kind!r}; valid: {BC_LOSSES}")


def foreach_polyak_update(params: list[th.Tensor], target_params: list[th.Tensor], tau: float) -> None:
    """SB3's ``polyak_update`` (the same in-place arithmetic: ``t = t * (1 - tau) + tau * p``) as two multi-tensor ops.

    :raises ValueError: the two lists differ in length.
    """
    if len(params) != len(target_params):
        raise ValueError(f"{len(params)} parameters against {len(target_params)} target parameters")
    with th.no_grad():
        th._foreach_mul_(target_params, 1 - tau)
        th._foreach_add_(target_params, params, alpha=tau)
