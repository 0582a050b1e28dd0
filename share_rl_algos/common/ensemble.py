"""A vectorized critic ensemble: E Q-networks evaluated with one batched matmul per layer.

RLPD (Ball et al. 2023) uses 10 LayerNorm critics; looping 10 small MLPs in Python costs
10x the kernel launches, so each layer holds all E weight matrices and runs one
``torch.baddbmm``. :class:`EnsembleCritic` is a drop-in for SB3's ``ContinuousCritic``:
``forward`` returns a tuple of E ``(B, 1)`` tensors, :meth:`EnsembleCritic.q_all` an
``(E, B)`` tensor. For the learner's hot loop it also evaluates a subset of members only (RLPD's
target min reads m of E) and runs from features computed once (:meth:`EnsembleCritic.q_from_features`),
optionally with its parameters detached (the actor loss needs gradients w.r.t. the actions only).
"""

from __future__ import annotations

import math

import torch as th
from gymnasium import spaces
from stable_baselines3.common.policies import BaseModel
from stable_baselines3.common.preprocessing import get_action_dim
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor
from torch import nn


class VectorizedLinear(nn.Module):
    """E independent linear layers: ``(E, B, in) -> (E, B, out)``, initialised like ``nn.Linear``.

    :param in_features: input width.
    :param out_features: output width.
    :param ensemble_size: E.
    """

    def __init__(self, in_features: int, out_features: int, ensemble_size: int) -> None:
        super().__init__()
        self.in_features, self.out_features, self.ensemble_size = in_features, out_features, ensemble_size
        self.weight = nn.Parameter(th.empty(ensemble_size, in_features, out_features))
        self.bias = nn.Parameter(th.empty(ensemble_size, 1, out_features))
        bound = 1.0 / math.sqrt(in_features)
        for member in range(ensemble_size):  # nn.Linear's init, member by member
            w = th.empty(out_features, in_features)
            nn.init.kaiming_uniform_(w, a=math.sqrt(5))
            self.weight.data[member] = w.T
        nn.init.uniform_(self.bias, -bound, bound)

    def forward(self, x: th.Tensor, members: th.Tensor | None = None, detach: bool = False) -> th.Tensor:
        """``(E or m, B, in) -> (E or m, B, out)``.

        :param members: indices of the members to evaluate (``x`` then holds m = len(members) rows); None = all.
        :param detach: use the parameters detached (no gradient reaches them).
        """
        weight, bias = _member_params(self.weight, self.bias, members, detach)
        return th.baddbmm(bias, x, weight)


class VectorizedLayerNorm(nn.Module):
    """LayerNorm over the last dim with a separate affine transform per ensemble member."""

    def __init__(self, features: int, ensemble_size: int, eps: float = 1e-5) -> None:
        super().__init__()
        self.eps = eps
        self.weight = nn.Parameter(th.ones(ensemble_size, 1, features))
        self.bias = nn.Parameter(th.zeros(ensemble_size, 1, features))

    def forward(self, x: th.Tensor, members: th.Tensor | None = None, detach: bool = False) -> th.Tensor:
        """Arguments as :meth:`VectorizedLinear.forward`."""
        weight, bias = _member_params(self.weight, self.bias, members, detach)
        # one fused op for the per-member affine (a separate multiply and add cost two more passes)
        return th.addcmul(bias, nn.functional.layer_norm(x, x.shape[-1:], eps=self.eps), weight)


def _member_params(weight: th.Tensor, bias: th.Tensor, members: th.Tensor | None,
                   detach: bool) -> tuple[th.Tensor, th.Tensor]:
    if detach:
        weight, bias = weight.detach(), bias.detach()
    if members is None:
        return weight, bias
    return weight.index_select(0, members), bias.index_select(0, members)


def ensemble_mlp(in_dim: int, net_arch: list[int], ensemble_size: int, activation_fn: type[nn.Module],
                 layer_norm: bool) -> nn.Sequential:
    layers: list[nn.Module] = []
    width = in_dim
    for hidden in net_arch:
        layers.append(VectorizedLinear(width, hidden, ensemble_size))
        if layer_norm:
            layers.append(VectorizedLayerNorm(hidden, ensemble_size))
        layers.append(activation_fn())
        width = hidden
    layers.append(VectorizedLinear(width, 1, ensemble_size))
    return nn.Sequential(*layers)


class EnsembleCritic(BaseModel):
    """SB3-compatible critic with ``n_critics`` vectorized Q-networks (optionally LayerNorm).

    Arguments as SB3's ``ContinuousCritic`` plus:

    :param layer_norm: LayerNorm after every hidden layer (RLPD, HIL-SERL).
    """

    features_extractor: BaseFeaturesExtractor

    def __init__(
        self,
        observation_space: spaces.Space,
        action_space: spaces.Box,
        net_arch: list[int],
        features_extractor: BaseFeaturesExtractor,
        features_dim: int,
        activation_fn: type[nn.Module] = nn.ReLU,
        normalize_images: bool = True,
        n_critics: int = 2,
        share_features_extractor: bool = True,
        layer_norm: bool = True,
    ) -> None:
        super().__init__(observation_space, action_space, features_extractor=features_extractor,
                         normalize_images=normalize_images)
        if n_critics < 1:
            raise ValueError(f"n_critics must be >= 1, got {n_critics}")
        self.share_features_extractor = share_features_extractor
        self.n_critics = n_critics
        self.q_ensemble = ensemble_mlp(features_dim + get_action_dim(action_space), list(net_arch), n_critics,
                                       activation_fn, layer_norm)

    def features(self, obs: th.Tensor) -> th.Tensor:
        """The critic's features of ``obs``; no gradient reaches a features extractor shared with the actor
        (SB3's rule: the actor loss trains a shared extractor, the critic loss does not)."""
        with th.set_grad_enabled(not self.share_features_extractor and th.is_grad_enabled()):
            return self.extract_features(obs, self.features_extractor)

    def q_all(self, obs: th.Tensor, actions: th.Tensor, members: th.Tensor | None = None) -> th.Tensor:
        """All E Q-values, shape ``(E, B)``; with ``members`` (indices) only theirs, ``(len(members), B)``."""
        return self.q_from_features(self.features(obs), actions, members)

    def q_from_features(self, features: th.Tensor, actions: th.Tensor, members: th.Tensor | None = None,
                        detach_params: bool = False) -> th.Tensor:
        """Q-values from features already extracted (:meth:`features`), shape ``(E or len(members), B)``.

        :param members: indices of the members to evaluate; None = all E.
        :param detach_params: no gradient reaches the ensemble's parameters (it still reaches ``features``
            and ``actions``).
        """
        x = th.cat([features, actions], dim=1)
        x = x.unsqueeze(0).expand(self.n_critics if members is None else len(members), -1, -1)
        for layer in self.q_ensemble:
            if isinstance(layer, (VectorizedLinear, VectorizedLayerNorm)):
                x = layer(x, members, detach_params)
            else:
                x = layer(x)
        return x.squeeze(-1)

    def forward(self, obs: th.Tensor, actions: th.Tensor) -> tuple[th.Tensor, ...]:
        return tuple(q.unsqueeze(-1) for q in self.q_all(obs, actions))

    def q1_forward(self, obs: th.Tensor, actions: th.Tensor) -> th.Tensor:
        with th.no_grad():
            return self.q_all(obs, actions)[0].unsqueeze(-1)
