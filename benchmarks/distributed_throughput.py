"""Distributed throughput: env steps/s with 1 vs 2 Ray actors vs SB3's single-process loop, learner
updates/s while collecting, and the transport's overhead per transition.

Env: the SHaRe-RL training env (the newest HanDD-AMP id) without vision (corrective scripted
operator in the loop), SHaRe-RL's RLPD learner (share-rl preset, UTD 3, batch 256), one torch thread
for the learner, one core per actor. Phases:

- ``collect``: no gradient steps (``learning_starts`` above the budget): env stepping + transport +
  storing, the figure for the 1 -> 2 actors scaling aim (>= 1.7x); medians of interleaved windows
  (single-process, 1 actor, 2 actors, repeated) so that drifting load hits all cases alike;
- ``train``: single-process ``model.learn`` at UTD 3 (the learner paces the env), and the
  distributed learner with ``updates="async"`` (it trains flat out while the actors collect);
- ``transport``: a null env replaying a real HanDD-AMP observation + info (no physics), stepped by
  the same :class:`RolloutActor` in-process vs through a Ray actor (sequential ``ray.get`` of one
  chunk at a time, interleaved, median per call): the difference per transition is the transport's
  cost (serialization, object store, scheduling latency).

    python benchmarks/distributed_throughput.py     # ~3 min; writes results/distributed_throughput.json
"""

from __future__ import annotations

import argparse
import functools
import os
import time

import share_rl_envs  # noqa: F401  (first: headless GL)
import gymnasium as gym
import numpy as np
import torch as th

from share_rl_algos.baselines import env_id as baseline_env_id
from share_rl_algos.baselines import make_baseline, make_env
from share_rl_algos.distributed import DistributedTrainer, RolloutActor, connect
from share_rl_algos.distributed.actor import policy_factory
from share_rl_algos.distributed.protocol import handshake_info

from share_rl.results import write_results

ENV_ID = baseline_env_id("SHaRe-RL")

BASELINE = "SHaRe-RL"
NO_TRAINING = 10**9  # learning_starts for collection-only phases


def training_env(seed: int = 0) -> gym.Env:
    return make_env(BASELINE, vision=False, training=True, seed=seed)


def build_model(learning_starts: int, seed: int = 0):
    return make_baseline(BASELINE, training_env(seed), seed=seed, buffer_size=30_000, learning_starts=learning_starts)


class ReplayEnv(gym.Env):
    """Returns one recorded observation + info forever (episodes of ``length`` steps): transport only."""

    def __init__(self, observation_space, action_space, obs, info, length: int = 100) -> None:
        self.observation_space, self.action_space = observation_space, action_space
        self._obs, self._info, self.length, self._t = obs, info, length, 0

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self._t = 0
        return self._obs, {}

    def step(self, action):
        self._t += 1
        return self._obs, 0.0, False, self._t >= self.length, dict(self._info)


def load_average() -> float:
    return os.getloadavg()[0]


def single_window(model, steps: int) -> dict:
    """One measured window of SB3's own loop on an already warmed-up model."""
    updates0, t0 = model._n_updates, time.perf_counter()
    model.learn(steps, reset_num_timesteps=False)
    wall = time.perf_counter() - t0
    return {"env_steps": steps, "wall_s": wall, "env_steps_per_s": steps / wall, "committed_steps_per_s": steps / wall,
            "learner_updates_per_s": (model._n_updates - updates0) / wall}


def distributed_window(trainer: DistributedTrainer, steps: int) -> dict:
    """One measured window of a started, warmed-up trainer (env steps counted by the actors)."""
    import ray

    def actor_counters() -> tuple[int, float]:
        stats = ray.get([a.stats.remote() for a in trainer.actors])
        return sum(s["env_steps"] for s in stats), sum(s["busy_s"] for s in stats)

    model = trainer.model
    (before, busy0), committed0, updates0 = actor_counters(), model.num_timesteps, model._n_updates
    t0 = time.perf_counter()
    trainer.learn(steps, reset_num_timesteps=False, log_interval=None)
    wall = time.perf_counter() - t0
    after, busy1 = actor_counters()
    return {"env_steps": after - before, "wall_s": wall, "env_steps_per_s": (after - before) / wall,
            "committed_steps_per_s": (model.num_timesteps - committed0) / wall,
            "learner_updates_per_s": (model._n_updates - updates0) / wall,
            # time the actors spent stepping / wall time (approximate: chunks straddle the window edges);
            # well below 1 = the actors waited for the learner (back-pressure)
            "actor_busy_fraction": (busy1 - busy0) / (wall * len(trainer.actors)),
            "actor_ms_per_step": (busy1 - busy0) / max(1, after - before) * 1e3}


def make_trainer(phase: str, n_actors: int, chunk_steps: int) -> DistributedTrainer:
    model = build_model(NO_TRAINING if phase == "collect" else 100)
    factories = [functools.partial(training_env, seed=1 + i) for i in range(n_actors)]
    trainer = DistributedTrainer(model, factories, chunk_steps=chunk_steps, name=f"bench-{phase}-{n_actors}",
                                 updates="utd" if phase == "collect" else "async", actor_num_cpus=0.5)
    trainer.learn(200, log_interval=None)  # warm-up: actors started, first episodes (and past learning_starts)
    return trainer


def measure(phase: str, steps: dict, repeats: int, chunk_steps: int, transport_us: float) -> list[dict]:
    """Windows of the single-process loop, 1 and 2 actors, interleaved ``repeats`` times (the
    machine's load drifts; the median of interleaved windows compares like with like)."""
    single = build_model(NO_TRAINING if phase == "collect" else 100)
    single.learn(200)
    trainers = {n: make_trainer(phase, n, chunk_steps) for n in (1, 2)}
    windows: dict = {0: [], 1: [], 2: []}
    try:
        for _ in range(repeats):
            windows[0].append({**single_window(single, steps[0]), "load_average_1min": load_average()})
            for n, trainer in trainers.items():
                windows[n].append({**distributed_window(trainer, steps[n]), "load_average_1min": load_average()})
    finally:
        for trainer in trainers.values():
            trainer.close()
    records = []
    for n, ws in windows.items():
        keys = ["env_steps_per_s", "committed_steps_per_s", "learner_updates_per_s", "load_average_1min"]
        keys += ["actor_busy_fraction", "actor_ms_per_step"] if n else []
        median = {k: float(np.median([w[k] for w in ws])) for k in keys}
        records.append({"mode": "single-process" if n == 0 else "ray", "phase": phase, "n_actors": n,
                        "updates": "sb3 learn (utd)" if n == 0 else trainers[n].updates,
                        "chunk_steps": None if n == 0 else chunk_steps, **median,
                        "transport_us_per_transition": 0.0 if n == 0 else transport_us, "windows": ws})
    return records


def transport(chunk_steps: int, chunks: int) -> dict:
    import ray

    env = training_env()
    obs, _ = env.reset(seed=0)
    obs, _, _, _, info = env.step(env.action_space.sample())
    factory = functools.partial(ReplayEnv, env.observation_space, env.action_space, obs, info)
    model = build_model(NO_TRAINING)
    recipe = policy_factory(model)
    spaces = (env.observation_space, env.action_space)

    local = RolloutActor([factory], recipe)
    local.connect(handshake_info(), *spaces)
    remote = ray.remote(RolloutActor).options(num_cpus=1).remote([factory], recipe)
    ray.get(remote.connect.remote(handshake_info(), *spaces))

    calls = {"local": lambda: local.collect(chunk_steps), "ray": lambda: ray.get(remote.collect.remote(chunk_steps))}
    times: dict = {k: [] for k in calls}
    for k in calls:
        calls[k]()  # warm-up
    for _ in range(chunks):  # interleaved, median per call: robust to load spikes from other processes
        for k, call in calls.items():
            t0 = time.perf_counter()
            call()
            times[k].append(time.perf_counter() - t0)
    in_process, through_ray = (float(np.median(times[k])) / chunk_steps * 1e6 for k in ("local", "ray"))
    ray.kill(remote)
    payload = sum(v.nbytes for v in obs.values()) if isinstance(obs, dict) else obs.nbytes
    return {"mode": "transport", "phase": "collect", "n_actors": 1, "chunk_steps": chunk_steps,
            "in_process_us_per_transition": in_process, "ray_us_per_transition": through_ray,
            "transport_us_per_transition": through_ray - in_process, "obs_bytes": int(payload),
            "info_keys": sorted(info), "env_steps_per_s": None, "learner_updates_per_s": None,
            "load_average_1min": load_average()}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--collect-steps", type=int, default=1500, help="env steps per collection window (x2 for 2 actors)")
    parser.add_argument("--repeats", type=int, default=3, help="interleaved collection windows per case")
    parser.add_argument("--train-steps", type=int, default=200, help="env steps of the single-process UTD case")
    parser.add_argument("--async-steps", type=int, default=400, help="env steps per async-training case")
    parser.add_argument("--chunk-steps", type=int, default=50, help="transitions per actor request (sim: 50 = 0.1 s)")
    args = parser.parse_args()
    th.set_num_threads(1)
    load_before = load_average()
    print(f"load average (1 min) before: {load_before:.2f}", flush=True)
    connect(num_cpus=2)
    records = [transport(c, 2000 // c) for c in sorted({10, args.chunk_steps, 100})]
    t_us = next(r["transport_us_per_transition"] for r in records if r["chunk_steps"] == args.chunk_steps)
    for r in records:
        print(f"transport chunk {r['chunk_steps']:3d}: in-process {r['in_process_us_per_transition']:.0f} us, "
              f"ray {r['ray_us_per_transition']:.0f} us -> {r['transport_us_per_transition']:.0f} us/transition",
              flush=True)
    steps = {0: args.collect_steps, 1: args.collect_steps, 2: 2 * args.collect_steps}
    records += measure("collect", steps, args.repeats, args.chunk_steps, t_us)
    records += measure("train", {0: args.train_steps, 1: args.async_steps, 2: args.async_steps}, 1,
                       args.chunk_steps, t_us)
    for r in records[-6:]:
        print(f"{r['mode']:14s} {r['phase']:7s} actors {r['n_actors']}: {r['env_steps_per_s']:6.0f} env steps/s, "
              f"{r['learner_updates_per_s']:6.1f} updates/s (load {r['load_average_1min']:.2f})", flush=True)
    by = {(r["mode"], r["phase"], r["n_actors"]): r for r in records}
    one, two = by[("ray", "collect", 1)]["env_steps_per_s"], by[("ray", "collect", 2)]["env_steps_per_s"]
    single = by[("single-process", "collect", 0)]["env_steps_per_s"]
    for r in records:
        if r["mode"] == "ray":
            r["speedup_vs_1_actor"] = r["env_steps_per_s"] / by[("ray", r["phase"], 1)]["env_steps_per_s"]
        if r["phase"] == "collect" and r["mode"] != "transport":
            r["ratio_vs_single_process"] = r["env_steps_per_s"] / single
    load_after = load_average()
    # judged before the start: the benchmark's own actors raise the load average while it runs
    busy = load_before > 1.0
    note = (f"2 actors collect {two / one:.2f}x the env steps/s of 1 (aim >= 1.7x: {'met' if two / one >= 1.7 else 'missed'}); "
            f"{ENV_ID} without vision. This machine has 2 cores shared by the actors and the learner "
            "(which also stores every transition and, in the train phase, trains).")
    tr1, tr2 = by[("ray", "train", 1)], by[("ray", "train", 2)]
    note += (f" While training (updates='async') the learner takes a core: {tr1['env_steps_per_s']:.0f} vs "
             f"{tr2['env_steps_per_s']:.0f} env steps/s with 1 vs 2 actors at {tr1['learner_updates_per_s']:.0f} / "
             f"{tr2['learner_updates_per_s']:.0f} gradient steps/s, actors at {tr1['actor_ms_per_step']:.1f} / "
             f"{tr2['actor_ms_per_step']:.1f} ms per step (CPU-starved; ~3 ms alone); the single-process loop at "
             "UTD 3 is learner-paced.")
    if busy:
        note += (f" The machine was busy: 1-min load average {load_before:.2f} before this benchmark started (other "
                 f"jobs) and {load_after:.2f} at its end: figures are low and noisy; rerun on an idle machine.")
    print(note)
    print("wrote", write_results("distributed_throughput", records, note=note, env_id=ENV_ID,
                                 vision=False, load_average_1min={"before": load_before, "after": load_after}))


if __name__ == "__main__":
    main()
