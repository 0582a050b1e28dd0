"""Learner cost: seconds per gradient step of RLPD (10 and 2 critics) against SB3's SAC, side by side.

Each learner sees the observation space of the env SHaRe-RL trains on (``make_env("SHaRe-RL")``:
the frozen encoder's image feature map, its randomly shifted copies, state + wrench, Dict) through the same
:class:`~share_rl_algos.vision.SpatialEmbeddingExtractor`, with 3-D actions, batch 256 and
2 x 256 SiLU networks, on one torch thread by default (``--threads``):

- ``SAC (SB3)``: stock SB3 SAC (2 critics, its default optimizer and replay buffer, which hands every
  step all K + 1 maps for the extractor to draw from), one gradient step per ``train`` call as
  ``learn`` runs it (``gradient_steps=1``), actor updated every step.
- ``RLPD`` E=10: the SHaRe-RL learner (``make_baseline("SHaRe-RL")``: Q-filtered BC, demo/online
  buffer) with the RLPD paper's preset (10 critics, subset 2, UTD 20).
- ``RLPD`` E=2: the SHaRe-RL learner as it trains (its default ``share-rl`` preset, UTD 3).
- ``RLPD, actor every step`` E=10: as E=10 but with ``actor_update="every"``, the same work per
  gradient step as SAC (not an acceptance number; it shows what the UTD's single actor update saves).

RLPD is timed as ``learn`` calls it: ``train(gradient_steps=UTD)``, actor and temperature once per
call; its cost per gradient step is the call's time over UTD. Buffers hold random transitions
(demo and online halves for RLPD). The learners are timed in turns (``--repeats`` rounds, each
learner ``--steps`` gradient steps per round); a record holds the median seconds per gradient
step and ``cost_vs_sac``, the ratio of medians. Acceptance (issue 18): RLPD E=10 <= 1.5, E=2 <= 1.

    python benchmarks/learner_throughput.py       # writes results/learner_throughput.json
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable

import gymnasium as gym
import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3 import SAC
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.logger import configure
from torch import nn

from share_rl.harness.configs import DEFAULT_IMAGE_SHIFTS
from share_rl.results import write_results
from share_rl_algos.baselines import make_baseline, make_env
from share_rl_algos.common.buffers import DemoOnlineReplayBuffer
from share_rl_algos.vision import SpatialEmbeddingExtractor

BUFFER = 10_000
NETS = dict(net_arch=[256, 256], activation_fn=nn.SiLU)
#: Issue 18's acceptance: the most a gradient step of RLPD with E critics may cost, in SB3 SAC's.
TARGET_COST_VS_SAC = {("RLPD", 10): 1.5, ("RLPD", 2): 1.0}


class StaticEnv(gym.Env):
    """Spaces only (the learner never steps it in this benchmark)."""

    def __init__(self, observation_space: spaces.Space, action_space: spaces.Box) -> None:
        self.observation_space, self.action_space = observation_space, action_space

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        return self.observation_space.sample(), {}

    def step(self, action):
        return self.observation_space.sample(), 0.0, False, False, {}


def training_spaces() -> tuple[spaces.Space, spaces.Box]:
    """The observation and action spaces of the env SHaRe-RL trains on (vision on, the row's random shifts)."""
    env = make_env("SHaRe-RL", vision=True, training=True, interventions=False, image_shifts=DEFAULT_IMAGE_SHIFTS)
    try:
        return env.observation_space, env.action_space
    finally:
        env.close()


def _random_obs(space: spaces.Dict, rng: np.random.Generator, n: int) -> dict[str, np.ndarray]:
    return {k: rng.normal(size=(n, *s.shape)).astype(np.float32) for k, s in space.spaces.items()}


def fill(model: BaseAlgorithm, n: int = 5000) -> None:
    """``n`` random online transitions (and ``n`` demo ones for a demo/online buffer)."""
    rng = np.random.default_rng(0)
    buf, space, act_dim = model.replay_buffer, model.observation_space, model.action_space.shape[0]
    if isinstance(buf, DemoOnlineReplayBuffer):
        buf.add_demo_transitions(_random_obs(space, rng, n), _random_obs(space, rng, n),
                                 rng.uniform(-1, 1, (n, act_dim)).astype(np.float32),
                                 (rng.uniform(size=n) < 0.1).astype(np.float32), rng.uniform(size=n) < 0.02)
    for _ in range(n):
        buf.add(_random_obs(space, rng, 1), _random_obs(space, rng, 1),
                rng.uniform(-1, 1, (1, act_dim)).astype(np.float32), np.zeros(1, np.float32),
                np.zeros(1, np.float32), [{}])


def cases(env: gym.Env, batch: int) -> dict[tuple[str, int], Callable[[], BaseAlgorithm]]:
    sac_kwargs = {**NETS, "features_extractor_class": SpatialEmbeddingExtractor}
    rlpd = dict(buffer_size=BUFFER, batch_size=batch)
    return {
        ("SAC (SB3)", 2): lambda: SAC("MultiInputPolicy", env, policy_kwargs=sac_kwargs, buffer_size=BUFFER,
                                      batch_size=batch, seed=0),
        ("RLPD", 10): lambda: make_baseline("SHaRe-RL", env, preset="rlpd", **rlpd),
        ("RLPD", 2): lambda: make_baseline("SHaRe-RL", env, **rlpd),
        ("RLPD, actor every step", 10): lambda: make_baseline("SHaRe-RL", env, preset="rlpd", actor_update="every",
                                                              **rlpd),
    }


def time_block(model: BaseAlgorithm, steps: int, batch: int) -> float:
    """Seconds per gradient step over ``train`` calls of ``model.gradient_steps`` each (>= ``steps`` in all)."""
    per_call = max(1, int(model.gradient_steps))
    calls = max(1, -(-steps // per_call))
    start = time.perf_counter()
    for _ in range(calls):
        model.train(gradient_steps=per_call, batch_size=batch)
    return (time.perf_counter() - start) / (calls * per_call)


def row_learner_probe_ms(threads: int, steps: int = 60, batch: int = 256) -> float:
    """Milliseconds per gradient step of the SHaRe-RL row's learner (E=2, UTD 3) on ``threads`` torch
    threads, on random transitions: a gauge of the machine's speed right now, for wall-time results taken
    on a machine whose speed drifts (``benchmarks/learning_speed.py`` records it next to each run)."""
    previous = th.get_num_threads()
    th.set_num_threads(threads)
    try:
        env = StaticEnv(*training_spaces())
        model = cases(env, batch)[("RLPD", 2)]()
        fill(model, n=1000)
        model.set_logger(configure(None, [""]))
        model.train(gradient_steps=int(model.gradient_steps), batch_size=batch)  # warm-up
        return 1e3 * time_block(model, steps, batch)
    finally:
        th.set_num_threads(previous)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--steps", type=int, default=200, help="gradient steps per learner per round")
    parser.add_argument("--repeats", type=int, default=5, help="rounds (learners timed in turns)")
    parser.add_argument("--batch-size", type=int, default=256)
    parser.add_argument("--threads", type=int, default=1, help="torch threads")
    args = parser.parse_args()
    th.set_num_threads(args.threads)
    env = StaticEnv(*training_spaces())
    models = {}
    for key, build in cases(env, args.batch_size).items():
        models[key] = model = build()
        fill(model)
        model.set_logger(configure(None, [""]))
        model.train(gradient_steps=max(5, int(model.gradient_steps)), batch_size=args.batch_size)  # warm-up
    seconds: dict[tuple[str, int], list[float]] = {key: [] for key in models}
    for _ in range(args.repeats):
        for key, model in models.items():
            seconds[key].append(time_block(model, args.steps, args.batch_size))
    sac = float(np.median(seconds[("SAC (SB3)", 2)]))
    records = []
    for (algo, n_critics), model in models.items():
        cost = float(np.median(seconds[(algo, n_critics)]))
        records.append({
            "algo": algo, "n_critics": n_critics, "batch_size": args.batch_size, "torch_threads": th.get_num_threads(),
            "utd": int(model.gradient_steps), "ms_per_grad_step": 1e3 * cost, "grad_steps_per_s": 1.0 / cost,
            "cost_vs_sac": cost / sac, "ms_per_grad_step_rounds": [1e3 * s for s in seconds[(algo, n_critics)]],
            "observation_space": {k: list(s.shape) for k, s in env.observation_space.spaces.items()},
            "target_cost_vs_sac": TARGET_COST_VS_SAC.get((algo, n_critics)),
            "note": "" if algo.startswith("SAC") else
            f"SHaRe-RL learner ({model.preset} preset, actor_update={model.actor_update!r})",
        })
        target = TARGET_COST_VS_SAC.get((algo, n_critics))
        print(f"{algo:24s} E={n_critics:2d} UTD={model.gradient_steps:2d} {1e3 * cost:7.2f} ms/step "
              f"{cost / sac:5.2f}x SAC" + (f" (target <= {target})" if target else ""), flush=True)
    print("wrote", write_results("learner_throughput", records))


if __name__ == "__main__":
    main()
