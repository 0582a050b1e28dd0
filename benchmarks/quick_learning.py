"""Quick learning check: SHaRe-RL's pieces (RLPD + 20 demos + scripted interventions) on HanDD-AMP.

Trains the ``SHaRe-RL`` row of :mod:`share_rl.harness.configs` (RLPD, frozen pretrained ResNet-10
features + learned spatial embedding) with vision and without, for a short budget, evaluating
the deterministic policy without interventions every ``--eval-every`` env steps (the same
training and evaluation code as :mod:`share_rl.harness.train`). ``--bc-coef 0`` is plain RLPD.
Resumable: a killed run continues from its checkpoint with ``--resume``.

    python -m benchmarks.quick_learning --vision --seed 0 [--total-steps 6000] [--resume]
    # writes benchmarks/results/quick_learning.json (records merged across runs)
"""

from __future__ import annotations

import argparse
from dataclasses import replace
from pathlib import Path

import torch as th

from share_rl.results import RESULTS_DIR, merge_results
from share_rl.harness.configs import Profile, get_row
from share_rl.harness.train import train
from share_rl_algos.baselines import env_id

RUN_ROOT = Path("runs") / "quick_learning"


def run(vision: bool, seed: int, total_steps: int, eval_every: int, eval_episodes: int, bc_coef: float,
        resume: bool) -> list[dict]:
    th.set_num_threads(2)
    base = get_row("SHaRe-RL" if vision else "SHaRe-RL_no-vision")
    cfg = replace(base, algo_kwargs={**base.algo_kwargs, "bc_coef": bc_coef})
    profile = Profile("quick_learning", total_steps=total_steps, eval_every=eval_every, eval_episodes=eval_episodes,
                      final_eval_episodes=eval_episodes, generalization_episodes=0)
    name = env_id(base.learner).split("/")[-1]
    folder = RUN_ROOT / f"{name}_{'vision' if vision else 'novision'}_bc{bc_coef:g}_s{seed}"
    return train(cfg, seed, profile, folder, resume, progress_bar=False)["curve"]


def record_curve(vision: bool, seed: int, bc_coef: float, curve: list[dict]) -> Path:
    algo = "SHaRe-RL (RLPD + demos + interventions)" + (f", bc_coef={bc_coef:g}" if bc_coef else ", pure RLPD")
    records = [{"algo": algo, "env_id": env_id("SHaRe-RL"), "vision": vision, "seed": seed, **h}
               for h in curve]
    merge_results("quick_learning", records, lambda r: r["algo"] == algo and r["vision"] == vision and r["seed"] == seed)
    return RESULTS_DIR / "quick_learning.json"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--vision", action="store_true")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--total-steps", type=int, default=6000)
    parser.add_argument("--eval-every", type=int, default=1000)
    parser.add_argument("--eval-episodes", type=int, default=10)
    parser.add_argument("--bc-coef", type=float, default=1.0, help="0 = plain RLPD")
    parser.add_argument("--resume", action="store_true")
    args = parser.parse_args()
    curve = run(args.vision, args.seed, args.total_steps, args.eval_every, args.eval_episodes, args.bc_coef,
                args.resume)
    print("wrote", record_curve(args.vision, args.seed, args.bc_coef, curve))


if __name__ == "__main__":
    main()
