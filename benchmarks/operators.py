"""Operator quality (Table 1's Human and Random rows, the sim's floor) and demo collection under two limiters.

Rows, 20 seeded rollouts each on the newest HanDD-AMP id (``env_id("handd", "AMP")``, no camera):
``expert``: the scripted human operator (one axis at a time, reaction delay, noise, pauses,
mistakes) driving every step - the Human row (paper: 100 % / 4.5 s);
``random``: uniform random actions (paper: 5 % / 8.9 s);
``oracle``: :func:`share_rl_envs.tasks.oracles.AMPOracle`, a proportional controller reading the
true plug pose. It is *privileged* (no policy sees that state), so it is the sim's floor on the cycle
time, what a perfect AMP2 could reach here, and never a learned row; it has no paper counterpart;
``demo_adaptive`` / ``demo_reference_error``: the same operator and seeds collecting demos with
the adaptive limits vs HIL-SERL's reference-error limits (paper: 100 % / 4.5 s vs 90 % / 5.2 s,
failures = timeouts).

Times, as the paper defines the cycle time (``info["cycle_time"]`` on the last step): from the
start of the rollout after reset (approach included) until the success condition (AMP2's exit), or
the horizon (approach + 90 steps x 0.1 s) for a failure. ``cycle_time_s`` averages successful
rollouts, ``cycle_time_all_s`` all of them; ``full_cycle_time_s`` averages ``info["full_cycle_time"]``
over successful rollouts: everything up to the episode end, the scripted snap-in (MP3) and hold
(MP4) included. ``failures`` counts the failed rollouts by ``info["outcome"]``.

    python benchmarks/operators.py        # writes results/operators.json
"""

from __future__ import annotations

import argparse
from collections.abc import Callable

import share_rl_envs  # noqa: F401
import gymnasium as gym
import numpy as np

from share_rl_envs.hil import InterventionWrapper, ScriptedOperator
from share_rl_envs.registration import env_id
from share_rl_envs.tasks.oracles import AMPOracle

from share_rl.results import write_results

ENV_ID = env_id("handd", "AMP")
ROWS = ("expert", "random", "oracle", "demo_adaptive", "demo_reference_error")
#: Paper (success rate, cycle time s) per row; ``None`` where the paper has no such row.
PAPER = {"expert": (1.0, 4.5), "random": (0.05, 8.9), "oracle": (None, None), "demo_adaptive": (1.0, 4.5),
         "demo_reference_error": (0.9, 5.2)}
NOTES = {
    "expert": "the scripted human operator driving every step: the Human row",
    "random": "uniform random actions in [-1, 1]",
    "oracle": "privileged, never a learned row: AMPOracle reads the true plug pose; the sim's floor",
    "demo_adaptive": "the expert collecting demos under the adaptive limits",
    "demo_reference_error": "the expert collecting demos under HIL-SERL's reference-error limits",
}


def make_policy(name: str, env: gym.Env, seed: int) -> tuple[gym.Env, Callable[[object], np.ndarray]]:
    """The env to step (wrapped for operator rows) and ``policy(obs) -> action`` of row ``name``.

    :param name: one of :data:`ROWS`.
    :param env: the unwrapped-for-policy env.
    :param seed: seed of the random row's actions.
    """
    if name == "random":
        rng = np.random.default_rng(seed)
        return env, lambda obs: rng.uniform(-1, 1, 3)
    if name == "oracle":
        return env, AMPOracle(env)
    zeros = np.zeros(3, np.float32)
    return InterventionWrapper(env, ScriptedOperator("expert")), lambda obs: zeros


def outcome_of(info: dict, truncated: bool) -> str:
    """``"success"`` or the failure's outcome (``"timeout"`` for a truncation that names none)."""
    if info["is_success"]:
        return "success"
    return info.get("outcome") or ("timeout" if truncated else "failed")


def mean_or_none(values: np.ndarray) -> float | None:
    return float(values.mean()) if values.size else None


def evaluate(name: str, episodes: int, seed: int = 0) -> dict:
    """Run row ``name`` for ``episodes`` seeded rollouts; return its record (see the module docstring).

    :param name: one of :data:`ROWS`.
    :param episodes: rollouts, seeds ``seed .. seed + episodes - 1``.
    :param seed: first reset seed.
    """
    limiter = "reference_error" if name == "demo_reference_error" else "adaptive"
    env, policy = make_policy(name, gym.make(ENV_ID, limiter=limiter, vision=False), seed)
    success, cycle, full, outcomes = [], [], [], []
    for k in range(episodes):
        obs, info = env.reset(seed=seed + k)
        done = truncated = False
        while not done:
            obs, _, terminated, truncated, info = env.step(policy(obs))
            done = terminated or truncated
        success.append(bool(info["is_success"]))
        cycle.append(info["cycle_time"])
        full.append(info["full_cycle_time"])
        outcomes.append(outcome_of(info, truncated))
    env.close()
    success, cycle, full = np.array(success), np.array(cycle), np.array(full)
    return {
        "name": name, "env_id": ENV_ID, "limiter": limiter, "episodes": episodes, "note": NOTES[name],
        "privileged": name == "oracle",
        "success_rate": float(success.mean()),
        "cycle_time_s": mean_or_none(cycle[success]),
        "cycle_time_all_s": float(cycle.mean()),
        "full_cycle_time_s": mean_or_none(full[success]),
        "failures": {o: outcomes.count(o) for o in sorted(set(outcomes)) if o != "success"},
        "paper_success_rate": PAPER[name][0], "paper_cycle_time_s": PAPER[name][1],
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--episodes", type=int, default=20)
    args = parser.parse_args()
    records = []
    for name in ROWS:
        r = evaluate(name, args.episodes)
        records.append(r)
        print(f"{name:22s} success {r['success_rate']:.2f}  cycle {r['cycle_time_s']}  "
              f"full {r['full_cycle_time_s']}  failures {r['failures']}", flush=True)
    print("wrote", write_results("operators", records,
                                 cycle_time="the paper's: rollout start to the success condition, a failure counts "
                                            "the horizon"))


if __name__ == "__main__":
    main()
