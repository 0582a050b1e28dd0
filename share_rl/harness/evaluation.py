"""Evaluation: deterministic rollouts without interventions on start poses no training episode uses.

Cycle time follows the paper: from the start of the rollout (approach included) until success, or
the timeout for a failed rollout, also one that ended early (``cycle_time_s``);
``cycle_time_success_s`` averages successes only; ``full_cycle_time_s`` averages the whole rollouts (what runs
after the success condition, e.g. the snap-in, included).
"""

from __future__ import annotations

from typing import Callable

import gymnasium as gym
import numpy as np
from stable_baselines3.common.base_class import BaseAlgorithm

from share_rl_envs.hil import InterventionWrapper, ScriptedOperator

Policy = Callable[[dict], np.ndarray]
#: Per-axis ``info`` figures an evaluation trace keeps for every step: the largest and the mean |F/T reading| over
#: the step's samples, the smallest active limit, and the largest |reading| minus the limit in force at its sample.
TRACED = ("max_abs_wrench", "mean_abs_wrench", "active_limits", "max_reading_excess")


def eval_seed(seed: int, episode: int) -> int:
    """Reset seed of evaluation rollout ``episode`` of run seed ``seed`` (disjoint from training resets)."""
    return 10_000 + seed * 1000 + episode


def model_policy(model: BaseAlgorithm) -> Policy:
    return lambda obs: model.predict(obs, deterministic=True)[0]


def evaluate(policy: Policy, env: gym.Env, episodes: int, seed: int, record_trace: bool = False) -> dict:
    """Roll ``policy`` out ``episodes`` times on seeds disjoint from training; success and cycle times.

    :param record_trace: also return per-episode outcomes and the first rollout's per-step TCP pose,
        and the step's F/T figures (:data:`TRACED`).
    """
    successes, cycles, full_cycles, trace = [], [], [], []
    for k in range(episodes):
        obs, info = env.reset(seed=eval_seed(seed, k))
        u = env.unwrapped
        # a failed rollout counts as timed out (the paper's definition), also when it ended early
        # (left the workspace): otherwise failing fast would look like inserting fast
        timeout = float(info["cycle_time"]) + u.horizon
        done = False
        while not done:
            obs, _, terminated, truncated, info = env.step(policy(obs))
            done = terminated or truncated
            if record_trace and k == 0:
                pose = u.sim.tcp_pose6()
                trace.append({"t": round(info["cycle_time"], 3), "x_mm": round(pose[0] * 1e3, 3),
                              "z_mm": round(pose[2] * 1e3, 3), "primitive": info["primitive"],
                              "max_abs_wrench": [round(float(w), 3) for w in info["max_abs_wrench"]],
                              **{key: [round(float(w), 3) for w in info[key]] for key in TRACED if key in info}})
        successes.append(bool(info["is_success"]))
        cycles.append(float(info["cycle_time"]) if info["is_success"] else max(timeout, float(info["cycle_time"])))
        full_cycles.append(float(info.get("full_cycle_time", info["cycle_time"])))
    s, c = np.array(successes), np.array(cycles)
    result = {"success_rate": float(s.mean()), "cycle_time_s": float(c.mean()),
              "cycle_time_success_s": float(c[s].mean()) if s.any() else None,
              "full_cycle_time_s": float(np.mean(full_cycles)), "episodes": int(episodes)}
    if record_trace:
        result.update(trace=trace, episode_success=successes, episode_cycle_time_s=cycles)
    return result


def controller_policy(name: str, env: gym.Env, seed: int) -> tuple[Policy, gym.Env]:
    """The evaluated-only rows: ``expert`` (scripted operator drives every step) or ``random``."""
    if name == "expert":
        driven = InterventionWrapper(env, ScriptedOperator("expert", seed=seed))
        zeros = np.zeros(env.action_space.shape, dtype=np.float32)
        return (lambda obs: zeros), driven
    if name == "random":
        env.action_space.seed(seed)
        return (lambda obs: env.action_space.sample()), env
    raise ValueError(f"unknown controller {name!r}; valid: 'expert', 'random'")
