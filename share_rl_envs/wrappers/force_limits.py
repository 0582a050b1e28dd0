"""Force-limit wrappers: install a limiter in the 500 Hz loop of a ShareRL env and report its statistics.

    env = AdaptiveForceLimit(gymnasium.make("ShareRL/HanDD-AMP-v3"), f_star=4.0)

The limiter runs inside the simulation's control loop (100 Hz by default, the
impedance law at 500 Hz), so the policy cannot bypass it. Each step's ``info``
gains ``info["force_limit"]``: the limiter, the smallest active limit per axis,
the largest |wrench| measured and whether the applied wrench stayed within the
limit on every tick (``limit_held``).
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from share_rl_envs.core.limiters import (
    CONTACT_WRENCH,
    FORCE_PRESET,
    FREE_SPACE_WRENCH,
    TORQUE_PRESET,
    AdaptiveLimitSpec,
    stable_alpha_min_range,
)

#: Slack on the force-safety check (N, Nm): MuJoCo clamps actuator forces exactly; this only absorbs float round-off.
LIMIT_TOLERANCE = 1e-6


class ForceLimitWrapper(gym.Wrapper):
    """Base: installs ``limiter_name`` with ``limiter_kwargs`` into the wrapped env's simulation.

    :param env: a ShareRL env (its ``unwrapped`` has a ``sim``).
    :param limiter_name: ``"adaptive"``, ``"static"`` or ``"reference_error"``.
    :param limiter_kwargs: constructor arguments of the limiter.
    """

    def __init__(self, env: gym.Env, limiter_name: str, **limiter_kwargs: Any) -> None:
        super().__init__(env)
        sim = getattr(env.unwrapped, "sim", None)
        if sim is None or not hasattr(sim, "set_limiter"):
            raise TypeError(f"{type(self).__name__} needs a ShareRL env with a simulation; got {env.unwrapped!r}")
        self.limiter_name = limiter_name
        self.limiter_kwargs = dict(limiter_kwargs)
        sim.set_limiter(limiter_name, **self.limiter_kwargs)

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        info["force_limit"] = self._report(info)
        return obs, reward, terminated, truncated, info

    def _report(self, info: dict) -> dict:
        excess = np.asarray(info.get("max_limit_excess", np.full(6, -np.inf)))
        return {
            "limiter": self.limiter_name,
            "min_limit": np.asarray(info.get("active_limits", np.full(6, np.nan)), dtype=np.float32).copy(),
            "max_abs_wrench": np.asarray(info.get("max_abs_wrench", np.zeros(6)), dtype=np.float32).copy(),
            "limit_held": bool(np.all(excess <= LIMIT_TOLERANCE)),
        }


class AdaptiveForceLimit(ForceLimitWrapper):
    """The paper's adaptive limit (Eqs. 1, 4) on every axis; defaults from
    :data:`~share_rl_envs.core.limiters.FORCE_PRESET` and :data:`~share_rl_envs.core.limiters.TORQUE_PRESET`.

    :param f_max: free-space force bound, N.
    :param f_star: contact fixed point for forces, N.
    :param alpha_min: force alpha_min; ``None`` picks the middle of the stable range.
    :param torque_max: free-space torque bound, Nm.
    :param torque_star: contact fixed point for torques, Nm.
    :param torque_alpha_min: torque alpha_min; ``None`` picks the middle of the stable range.
    :param limiter_kwargs: other :class:`~share_rl_envs.core.limiters.AdaptiveLimiter` arguments
        (``deadband``, ``release_fraction``, ``filter_tau``, ...).
    """

    def __init__(self, env: gym.Env, f_max: float = FORCE_PRESET.f_max, f_star: float = FORCE_PRESET.f_star,
                 alpha_min: float | None = FORCE_PRESET.alpha_min, torque_max: float = TORQUE_PRESET.f_max,
                 torque_star: float = TORQUE_PRESET.f_star, torque_alpha_min: float | None = TORQUE_PRESET.alpha_min,
                 **limiter_kwargs: Any) -> None:
        force = AdaptiveLimitSpec(f_max, f_star, _alpha(f_max, f_star, alpha_min))
        torque = AdaptiveLimitSpec(torque_max, torque_star, _alpha(torque_max, torque_star, torque_alpha_min))
        super().__init__(env, "adaptive", specs=(force,) * 3 + (torque,) * 3, **limiter_kwargs)


class ReferenceErrorForceLimit(ForceLimitWrapper):
    """HIL-SERL's safety: clip the impedance reference error so that ``kp * e <= max_wrench``.

    :param max_wrench: per-axis bound (N, Nm), 6 values; defaults to the adaptive limit's contact bound
        (:data:`~share_rl_envs.core.limiters.CONTACT_WRENCH`).
    """

    def __init__(self, env: gym.Env, max_wrench=CONTACT_WRENCH) -> None:
        super().__init__(env, "reference_error", max_wrench=tuple(float(v) for v in max_wrench))


class StaticForceLimit(ForceLimitWrapper):
    """Constant per-axis limits.

    :param limits: per-axis bound (N, Nm), 6 values; defaults to the free-space bound
        (:data:`~share_rl_envs.core.limiters.FREE_SPACE_WRENCH`).
    """

    def __init__(self, env: gym.Env, limits=FREE_SPACE_WRENCH) -> None:
        super().__init__(env, "static", limits=tuple(float(v) for v in limits))


def _alpha(f_max: float, f_star: float, alpha_min: float | None) -> float:
    if alpha_min is not None:
        return float(alpha_min)
    low, high = stable_alpha_min_range(f_max, f_star)
    return 0.5 * (low + high)
