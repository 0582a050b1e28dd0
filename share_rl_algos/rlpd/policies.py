"""RLPD policies: SAC's actor (LayerNorm MLP, tanh-squashed Gaussian) + a vectorized LayerNorm critic ensemble."""

from __future__ import annotations

from typing import Any

import torch as th
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor, CombinedExtractor, FlattenExtractor
from stable_baselines3.sac.policies import LOG_STD_MAX, LOG_STD_MIN, Actor, SACPolicy
from torch import nn

from share_rl_algos.common.ensemble import EnsembleCritic


def layer_norm_mlp(in_dim: int, net_arch: list[int], activation_fn: type[nn.Module]) -> nn.Sequential:
    layers: list[nn.Module] = []
    for hidden in net_arch:
        layers += [nn.Linear(in_dim, hidden), nn.LayerNorm(hidden), activation_fn()]
        in_dim = hidden
    return nn.Sequential(*layers)


def fast_adam_kwargs() -> dict[str, Any]:
    """Keyword arguments for ``torch.optim.Adam`` that pick its fused kernel where this torch has one for the
    CPU (else the multi-tensor ``foreach`` one): the default single-tensor loop is several times slower there."""
    try:
        from torch.utils._foreach_utils import _get_fused_kernels_supported_devices
        fused = "cpu" in _get_fused_kernels_supported_devices()
    except ImportError:  # a torch without the helper: multi-tensor is available on every device
        fused = False
    return {"fused": True} if fused else {"foreach": True}


class RLPDActor(Actor):
    """SB3's SAC actor, which can also start from features already extracted (:meth:`dist_params_from_features`).

    :attr log_std_max: the largest pre-squash log standard deviation (SB3's bound, 2, unless the policy sets
        another); unused with gSDE.
    """

    log_std_max: float = LOG_STD_MAX

    def get_action_dist_params(self, obs) -> tuple[th.Tensor, th.Tensor, dict[str, th.Tensor]]:
        return self.dist_params_from_features(self.extract_features(obs, self.features_extractor))

    def dist_params_from_features(self, features: th.Tensor) -> tuple[th.Tensor, th.Tensor, dict[str, th.Tensor]]:
        """SB3's ``get_action_dist_params`` after the features extractor: mean, log std and the gSDE latent.

        :param features: the output of this actor's features extractor.
        """
        latent_pi = self.latent_pi(features)
        mean_actions = self.mu(latent_pi)
        if self.use_sde:
            return mean_actions, self.log_std, dict(latent_sde=latent_pi)
        log_std = th.clamp(self.log_std(latent_pi), LOG_STD_MIN, self.log_std_max)  # type: ignore[operator]
        return mean_actions, log_std, {}


class RLPDPolicy(SACPolicy):
    """SAC policy whose critic is an :class:`EnsembleCritic` (``n_critics`` of them) and whose MLPs
    carry LayerNorm (``layer_norm=True``); defaults per the paper: 2 x 256 SiLU. With the default
    optimizer (Adam) and no ``fused`` / ``foreach`` in ``optimizer_kwargs``, Adam runs its fused
    kernel (:func:`fast_adam_kwargs`; same update, several times faster on a CPU than SB3's default).

    :param layer_norm: LayerNorm in actor and critic hidden layers.
    :param log_std_max: the actor's largest pre-squash log standard deviation (SB3's ``LOG_STD_MAX``, 2, i.e.
        a standard deviation up to 7.4, by default). Once a mean is saturated a wider Gaussian costs the
        critic almost nothing, and a BC term's NLL on demo actions that mix 0 and +-1 asks for one
        (docs/algorithms.md, "The BC term and its Q-filter"); a bound of 0 keeps the standard deviation
        <= 1, so a sample of a mean of 1.5 has the wrong sign at most 7 % of the time. Not used with gSDE.
    """

    def __init__(self, *args: Any, layer_norm: bool = True, log_std_max: float = LOG_STD_MAX, **kwargs: Any) -> None:
        if isinstance(log_std_max, bool) or not isinstance(log_std_max, (int, float)) \
                or not LOG_STD_MIN < log_std_max <= LOG_STD_MAX:
            raise ValueError(f"log_std_max must be a number in ({LOG_STD_MIN}, {LOG_STD_MAX}] (SB3's bounds), got "
                             f"{log_std_max!r}")
        if kwargs.get("use_sde") and log_std_max != LOG_STD_MAX:
            raise ValueError(f"log_std_max={log_std_max} bounds the diagonal Gaussian's spread, which gSDE does not "
                             "have (its noise matrix is a parameter): drop log_std_max or use_sde")
        kwargs.setdefault("net_arch", [256, 256])
        kwargs.setdefault("activation_fn", nn.SiLU)
        if kwargs.get("optimizer_class", th.optim.Adam) is th.optim.Adam:
            optimizer_kwargs = dict(kwargs.get("optimizer_kwargs") or {})
            if "fused" not in optimizer_kwargs and "foreach" not in optimizer_kwargs:
                optimizer_kwargs.update(fast_adam_kwargs())
            kwargs["optimizer_kwargs"] = optimizer_kwargs
        self.layer_norm = layer_norm
        self.log_std_max = float(log_std_max)
        super().__init__(*args, **kwargs)

    def make_actor(self, features_extractor: BaseFeaturesExtractor | None = None) -> RLPDActor:
        actor_kwargs = self._update_features_extractor(self.actor_kwargs, features_extractor)
        actor = RLPDActor(**actor_kwargs)
        actor.log_std_max = self.log_std_max
        if self.layer_norm:
            arch = self.actor_kwargs["net_arch"]
            actor.latent_pi = layer_norm_mlp(actor.features_dim, arch, self.actor_kwargs["activation_fn"])
        return actor.to(self.device)

    def make_critic(self, features_extractor: BaseFeaturesExtractor | None = None) -> EnsembleCritic:
        critic_kwargs = self._update_features_extractor(self.critic_kwargs, features_extractor)
        return EnsembleCritic(**critic_kwargs, layer_norm=self.layer_norm).to(self.device)

    def _get_constructor_parameters(self) -> dict[str, Any]:
        data = super()._get_constructor_parameters()
        data["layer_norm"] = self.layer_norm
        data["log_std_max"] = self.log_std_max
        return data


class MultiInputRLPDPolicy(RLPDPolicy):
    """:class:`RLPDPolicy` for ``Dict`` observations (SB3's ``CombinedExtractor`` by default)."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        kwargs.setdefault("features_extractor_class", CombinedExtractor)
        super().__init__(*args, **kwargs)


class MlpRLPDPolicy(RLPDPolicy):
    def __init__(self, *args: Any, **kwargs: Any) -> None:
        kwargs.setdefault("features_extractor_class", FlattenExtractor)
        super().__init__(*args, **kwargs)
