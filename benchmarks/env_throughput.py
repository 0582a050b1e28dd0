"""Env throughput: RL steps/s of the registered envs, vision on/off, 1 vs 2 AsyncVectorEnv workers.

``ratio_vs_bare`` (single process only): wall time per RL step divided by the bare
cost of the physics (50 ``mj_step`` per control step) + one 128 x 128 render per
RL step with vision, for the control steps the env actually simulated (the AMP env
also runs its scripted primitives inside reset/step). Random actions, resets included.
``reset_ms``: the median wall time of a reset on its own (the AMP env's MP6 retract + MP1 approach,
``reset_control_steps`` control steps of them), timed over ``RESETS`` seeded resets.

    python benchmarks/env_throughput.py          # writes results/env_throughput.json
"""

from __future__ import annotations

import argparse
import time

import share_rl_envs  # noqa: F401  (first: headless GL)
import gymnasium as gym
import mujoco
import numpy as np

from share_rl.results import write_results
from share_rl_envs.registration import env_id as registered_id

ENV_IDS = (registered_id("handd", "AMP"), registered_id("handd", "6DoF"))
RESETS = 7


def single_process(env_id: str, vision: bool, steps: int, seed: int = 0) -> dict:
    env = gym.make(env_id, vision=vision).unwrapped
    rng = np.random.default_rng(seed)
    env.reset(seed=seed)
    sim = env.sim
    states, control_steps = [], 0
    start = time.perf_counter()
    for i in range(steps):
        before = sim.time_steps
        if i % 7 == 0:
            states.append(sim.snapshot())
        _, _, terminated, truncated, _ = env.step(rng.uniform(-1, 1, env.action_space.shape))
        control_steps += sim.time_steps - before
        if terminated or truncated:
            env.reset()
            control_steps += sim.time_steps  # the scripted approach inside reset
    wall = (time.perf_counter() - start) / steps
    m, d = sim.model, sim.data
    bare_physics = []
    for state in states:
        sim.restore(state)
        t0 = time.perf_counter()
        mujoco.mj_step(m, d, sim.config.substeps)
        bare_physics.append(time.perf_counter() - t0)
    render = 0.0
    if vision:
        t0 = time.perf_counter()
        for _ in range(50):
            sim.render("wrist_cam", 128, 128)
        render = (time.perf_counter() - t0) / 50
    bare = float(np.mean(bare_physics)) * control_steps / steps + render
    reset_s, reset_steps = [], []
    for k in range(RESETS):
        t0 = time.perf_counter()
        env.reset(seed=seed + 1 + k)
        reset_s.append(time.perf_counter() - t0)
        reset_steps.append(sim.time_steps)
    env.close()
    return {"env_id": env_id, "vision": vision, "n_envs": 1, "steps_per_s": 1.0 / wall, "ratio_vs_bare": wall / bare,
            "control_steps_per_rl_step": control_steps / steps, "bare_ms_per_rl_step": bare * 1e3,
            "reset_ms": 1e3 * float(np.median(reset_s)), "reset_control_steps": float(np.median(reset_steps))}


def vectorized(env_id: str, vision: bool, steps: int, n_envs: int) -> dict:
    fns = [lambda: gym.make(f"share_rl_envs:{env_id}", vision=vision) for _ in range(n_envs)]
    envs = gym.vector.AsyncVectorEnv(fns, context="spawn", autoreset_mode=gym.vector.AutoresetMode.SAME_STEP)
    try:
        envs.reset(seed=list(range(n_envs)))
        for _ in range(5):  # warm-up (GL contexts, first frames)
            envs.step(envs.action_space.sample())
        start = time.perf_counter()
        for _ in range(steps // n_envs):
            envs.step(envs.action_space.sample())
        wall = time.perf_counter() - start
    finally:
        envs.close()
    return {"env_id": env_id, "vision": vision, "n_envs": n_envs, "steps_per_s": (steps // n_envs) * n_envs / wall,
            "ratio_vs_bare": None}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--steps", type=int, default=600)
    args = parser.parse_args()
    records = []
    for env_id in ENV_IDS:
        for vision in (True, False):
            for n_envs in (1, 2):
                r = single_process(env_id, vision, args.steps) if n_envs == 1 else vectorized(env_id, vision, args.steps, n_envs)
                records.append(r)
                ratio = f"{r['ratio_vs_bare']:.2f}" if r["ratio_vs_bare"] else "-"
                reset = f", reset {r['reset_ms']:.0f} ms" if "reset_ms" in r else ""
                print(f"{env_id:24s} vision={vision!s:5s} n_envs={n_envs} {r['steps_per_s']:7.1f} steps/s ratio {ratio}"
                      f"{reset}", flush=True)
    path = write_results("env_throughput", records)
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
