"""Train SHaRe-RL on HanDD-AMP with N simulated actors on Ray (local by default), resumable.

Same model, demos and operator as ``benchmarks/quick_learning.py`` (RLPD share-rl preset + BC
term, 20 scripted demos, corrective scripted operator, ``online+demo`` routing); the actors
collect, the learner (this process) trains and checkpoints every ``--checkpoint-every`` steps.

    python -m share_rl_algos.distributed.train --actors 2 --total-steps 6000 [--no-vision] [--resume | --restart]
    python -m share_rl_algos.distributed.train --address head-node:6379 --actors 8 ...   # a cluster
"""

from __future__ import annotations

import argparse
import functools
import time
from pathlib import Path

import numpy as np
import torch as th
from stable_baselines3.common.callbacks import BaseCallback

from share_rl_algos.baselines import describe_changes, learner_settings, make_baseline, make_env, settings_changes
from share_rl_algos.common.callbacks import TaskMetricsCallback
from share_rl_algos.common.checkpoint import has_checkpoint, remove_checkpoint
from share_rl_algos.common.demos import demo_root_for, load_scripted_demos
from share_rl_algos.distributed.trainer import DistributedTrainer
from share_rl_algos.rlpd.rlpd import RLPD
from share_rl_algos.vision.resnet import DEFAULT_WEIGHTS
from share_rl_envs.hil.operators import CORRECTIVE_OPERATOR_VERSION
from share_rl_envs.registration import env_id

BASELINE = "SHaRe-RL"
ENV_ID = env_id("handd", "AMP")


class Progress(BaseCallback):
    """Print one line every ``every`` env steps: episodes, success, interventions, policy version, speed."""

    def __init__(self, trainer: DistributedTrainer, metrics: TaskMetricsCallback, every: int) -> None:
        super().__init__()
        self.trainer, self.metrics, self.every = trainer, metrics, max(1, every)
        self._t0 = time.perf_counter()
        self._n0: int | None = None

    def _on_step(self) -> bool:
        if self._n0 is None:
            self._n0 = self.num_timesteps - 1
        if self.num_timesteps % self.every == 0:
            recent = self.metrics.episodes[-20:]
            success = np.mean([e["success"] for e in recent]) if recent else float("nan")
            rate = np.mean([e["intervention_rate"] for e in recent]) if recent else float("nan")
            s = self.trainer.stats()
            speed = (self.num_timesteps - self._n0) / max(1e-9, time.perf_counter() - self._t0)
            print(f"steps {self.num_timesteps} episodes {len(self.metrics.episodes)} success(20) {success:.2f} "
                  f"interventions {rate:.2f} policy v{s['policy_version']} (actors {s['actor_policy_versions']}) "
                  f"{speed:.0f} steps/s restarts {s['actor_restarts']} discarded {s['discarded_steps']}", flush=True)
        return True


def run_inputs(vision: bool) -> dict:
    """What this command's runs train on besides the learner's settings: env id, operator version, encoder."""
    return {"env_id": ENV_ID, "operator": CORRECTIVE_OPERATOR_VERSION,
            "encoder": DEFAULT_WEIGHTS[-1] if vision else None}


def check_resumable(model, env, state: dict, inputs: dict, run_dir: Path) -> None:
    """Refuse to resume a checkpoint trained on other inputs (``state["inputs"]``, when it recorded them) or whose
    learner has other recorded settings (:func:`~share_rl_algos.baselines.learner_settings`) than the one this
    command builds now, e.g. after a default changed (SHaRe-RL's actor-spread bound): resumed, it would go on
    with the old ones under the new name."""
    now = learner_settings(make_baseline(BASELINE, env, seed=None, buffer_size=1, learning_starts=100))
    stored = learner_settings(model)
    changed = settings_changes(stored, now)
    trained_on = state.get("inputs") or {}
    changed.update(settings_changes(trained_on, {k: v for k, v in inputs.items() if k in trained_on}))
    if changed:
        what = describe_changes(changed)
        raise ValueError(f"{run_dir} cannot be resumed: it was trained with other settings than {BASELINE} "
                         f"has now ({what}). Finish it from the commit it was started at, pass another --run-dir, "
                         "or --restart to start it over")


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--actors", type=int, default=2, help="simulated actors (one env each)")
    parser.add_argument("--total-steps", type=int, default=6000, help="env steps in total (resumed runs included)")
    parser.add_argument("--vision", action=argparse.BooleanOptionalAction, default=True,
                        help="frozen ResNet-10 features (default) or the state-only ablation")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--demos", type=int, default=20, help="scripted demos (0: none)")
    parser.add_argument("--address", default=None, help="Ray cluster address (default: a local instance)")
    parser.add_argument("--run-dir", type=Path, default=None, help="checkpoint folder (default runs/distributed/...)")
    parser.add_argument("--checkpoint-every", type=int, default=1000)
    parser.add_argument("--broadcast-period", type=float, default=4.0, help="seconds between weight pushes")
    parser.add_argument("--chunk-steps", type=int, default=10)
    parser.add_argument("--log-every", type=int, default=100)
    parser.add_argument("--threads", type=int, default=1, help="torch threads of the learner")
    start = parser.add_mutually_exclusive_group()
    start.add_argument("--resume", action="store_true", help="continue from the checkpoint in --run-dir")
    start.add_argument("--restart", action="store_true", help="delete the checkpoint in --run-dir and start over")
    args = parser.parse_args(argv)
    th.set_num_threads(args.threads)
    run_dir = args.run_dir or Path("runs") / "distributed" / f"{BASELINE}_{'vision' if args.vision else 'novision'}_s{args.seed}"
    if has_checkpoint(run_dir) and not (args.resume or args.restart):
        parser.error(f"{run_dir} already holds a run; pass --resume to continue it, --restart to start it over, "
                     "or another --run-dir")
    encoder = None
    if args.vision:
        from share_rl_algos.vision import load_encoder

        encoder = load_encoder()
    env = make_env(BASELINE, vision=args.vision, training=True, seed=args.seed, encoder=encoder)  # spaces only
    factories = [functools.partial(make_env, BASELINE, vision=args.vision, training=True, seed=args.seed + 1 + i)
                 for i in range(args.actors)]
    inputs = run_inputs(args.vision)
    options = dict(address=args.address, chunk_steps=args.chunk_steps, broadcast_period_s=args.broadcast_period,
                   checkpoint_path=run_dir, checkpoint_every=args.checkpoint_every, seed=args.seed,
                   name=f"sharerl-{run_dir.name}", verbose=1, run_inputs=inputs)
    if args.restart:
        remove_checkpoint(run_dir)
    if args.resume and has_checkpoint(run_dir):
        trainer, state = DistributedTrainer.from_checkpoint(RLPD, run_dir, env, factories, **options)
        try:
            check_resumable(trainer.model, env, state, inputs, run_dir)
        except ValueError as error:
            parser.error(str(error))
        print(f"resumed {run_dir} at {trainer.model.num_timesteps} steps (policy v{trainer.policy_version})", flush=True)
    else:
        model = make_baseline(BASELINE, env, seed=args.seed, buffer_size=args.total_steps + 1000, learning_starts=100)
        if args.demos:
            n = load_scripted_demos(model, ENV_ID, demo_root_for(ENV_ID), args.demos, args.vision, encoder)
            print(f"{n} demo transitions", flush=True)
        trainer = DistributedTrainer(model, factories, **options)
    remaining = args.total_steps - trainer.model.num_timesteps
    metrics = TaskMetricsCallback()
    try:
        if remaining > 0:
            trainer.learn(remaining, callback=[metrics, Progress(trainer, metrics, args.log_every)],
                          reset_num_timesteps=False, log_interval=None)
        else:
            print(f"nothing to do: {trainer.model.num_timesteps} >= --total-steps {args.total_steps}", flush=True)
    finally:
        trainer.close()
    print(f"done: {trainer.model.num_timesteps} steps, checkpoint in {run_dir}, stats {trainer.stats()}", flush=True)


if __name__ == "__main__":
    main()
