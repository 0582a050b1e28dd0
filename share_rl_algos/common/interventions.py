"""The intervention mixin: store what was *executed* (the human's action on intervened steps).

One mixin for every SB3 off-policy algorithm (SAC, TD3, TQC, RLPD): where SB3 stores the
policy's action, it stores ``clip(scale_action(info["executed_action"]), -1, 1)`` when the env
reports one (the clip matters: SB3 inverts tanh on stored actions and clamps at +-1).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
from stable_baselines3.common.off_policy_algorithm import OffPolicyAlgorithm


def executed_buffer_actions(scale_action: Callable[[np.ndarray], np.ndarray], buffer_action: np.ndarray,
                            infos: Sequence[dict[str, Any]]) -> np.ndarray:
    """The actions to store for one vectorized step: the policy's ``buffer_action`` rows, replaced by
    ``clip(scale_action(info["executed_action"]), -1, 1)`` where an env reports an executed action.

    Pure (returns a copy): used by :class:`InterventionMixin` and by the distributed learner
    (:mod:`share_rl_algos.distributed`) through the same ``_store_transition`` path.

    :param scale_action: the policy's ``scale_action`` (env units -> [-1, 1]).
    :param buffer_action: ``(n_envs, action_dim)`` actions in policy units.
    :param infos: one info dict per env.
    """
    out = np.array(buffer_action, copy=True)
    for i, info in enumerate(infos):
        executed = info.get("executed_action")
        if executed is not None:
            scaled = scale_action(np.asarray(executed, dtype=np.float32).reshape(1, -1))
            out[i] = np.clip(scaled[0], -1.0, 1.0)
    return out


class InterventionMixin:
    """Put before the algorithm class: ``class HILSAC(InterventionMixin, SAC)``."""

    def _store_transition(self, replay_buffer, buffer_action, new_obs, reward, dones, infos) -> None:
        buffer_action = executed_buffer_actions(self.policy.scale_action, buffer_action, infos)
        super()._store_transition(replay_buffer, buffer_action, new_obs, reward, dones, infos)


def with_interventions(algorithm: type[OffPolicyAlgorithm]) -> type[OffPolicyAlgorithm]:
    """``with_interventions(SAC)`` -> a SAC that stores executed (intervened) actions."""
    if not issubclass(algorithm, OffPolicyAlgorithm):
        raise TypeError(f"{algorithm.__name__} is not an SB3 off-policy algorithm (PPO stores its own log-probs: "
                        "run on-policy algorithms without interventions)")
    return type(f"HIL{algorithm.__name__}", (InterventionMixin, algorithm), {"__module__": __name__})


from stable_baselines3 import SAC, TD3  # noqa: E402


class HILSAC(InterventionMixin, SAC):
    """SB3 SAC that stores executed (intervened) actions."""


class HILTD3(InterventionMixin, TD3):
    """SB3 TD3 that stores executed (intervened) actions."""
