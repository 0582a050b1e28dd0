"""Train (or evaluate) one Table-1 row for one seed: ``python -m benchmarks.train <row> --seed S``.

    python -m benchmarks.train SHaRe-RL --seed 0 --profile quick          # ~5 min on 2 cores
    python -m benchmarks.train SHaRe-RL --seed 0 --profile paper --resume # continue a killed run
    python -m benchmarks.train --list                                     # rows and profiles

Everything a run produces lies in ``runs/table1/<profile>/<row>/s<seed>/``: ``model.zip`` +
``buffer.pkl`` + ``state.json`` (checkpoint: a killed run continues where it stopped with
``--resume``), ``progress.csv`` and TensorBoard events (when ``tensorboard`` is installed), and
``result.json`` once the final evaluation is done (what ``benchmarks.table1`` collects).

Evaluations are deterministic, without interventions, on seeds no training episode uses. Cycle
time follows the paper: from the start of the rollout (approach included) until success, or the
timeout for failed rollouts, also those that ended early (``cycle_time_s``);
``cycle_time_success_s`` averages successes only.
The intervention rate is the fraction of training steps the operator drove since the last
evaluation.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import sys
import time
from dataclasses import asdict
from pathlib import Path
from typing import Callable

import share_rl_envs  # noqa: F401  (headless GL first)
import gymnasium as gym
import numpy as np
import torch as th
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.logger import configure

from benchmarks._results import git_rev
from benchmarks.configs import PROFILES, ROWS, Profile, RowConfig, get_profile, get_row
from share_rl_algos.baselines import BASELINES, baseline_class, env_id, make_baseline, make_env
from share_rl_algos.common.callbacks import CheckpointCallback, TaskMetricsCallback, save_checkpoint, write_atomically
from share_rl_algos.common.callbacks import resume as resume_checkpoint
from share_rl_algos.common.demos import demo_root_for, load_scripted_demos
from share_rl_algos.vision import load_encoder
from share_rl_envs.hil import InterventionWrapper, ScriptedOperator

ROOT = Path(__file__).resolve().parents[1]
RUN_ROOT = ROOT / "runs" / "table1"
GENERALIZATION_CONNECTORS = ("wide", "twin_key")

Policy = Callable[[dict], np.ndarray]


def run_dir(row: str, seed: int, profile: str, root: Path = RUN_ROOT) -> Path:
    return Path(root) / profile / row / f"s{seed}"


def peak_rss_mb() -> float:
    """Peak resident memory of this process so far (buffers included), MB."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


# ---------------------------------------------------------------------------- evaluation

def eval_seed(seed: int, episode: int) -> int:
    """Reset seed of evaluation rollout ``episode`` of run seed ``seed`` (disjoint from training resets)."""
    return 10_000 + seed * 1000 + episode


def model_policy(model: BaseAlgorithm) -> Policy:
    return lambda obs: model.predict(obs, deterministic=True)[0]


def evaluate(policy: Policy, env: gym.Env, episodes: int, seed: int, record_trace: bool = False) -> dict:
    """Roll ``policy`` out ``episodes`` times on seeds disjoint from training; success and cycle times.

    :param record_trace: also return per-episode outcomes and the first rollout's per-step TCP pose and
        max |wrench|.
    """
    successes, cycles, trace = [], [], []
    for k in range(episodes):
        obs, info = env.reset(seed=eval_seed(seed, k))
        u = env.unwrapped
        # a failed rollout counts as timed out (the paper's definition), also when it ended early
        # (left the workspace): otherwise failing fast would look like inserting fast
        timeout = float(info["cycle_time"]) + u.max_episode_steps * u.sim.config.ctrl_dt
        done = False
        while not done:
            obs, _, terminated, truncated, info = env.step(policy(obs))
            done = terminated or truncated
            if record_trace and k == 0:
                pose = u.sim.tcp_pose6()
                trace.append({"t": round(info["cycle_time"], 3), "x_mm": round(pose[0] * 1e3, 3),
                              "z_mm": round(pose[2] * 1e3, 3), "primitive": info["primitive"],
                              "max_abs_wrench": [round(float(w), 3) for w in info["max_abs_wrench"]],
                              "active_limits": [round(float(w), 3) for w in info["active_limits"]]})
        successes.append(bool(info["is_success"]))
        cycles.append(float(info["cycle_time"]) if info["is_success"] else max(timeout, float(info["cycle_time"])))
    s, c = np.array(successes), np.array(cycles)
    result = {"success_rate": float(s.mean()), "cycle_time_s": float(c.mean()),
              "cycle_time_success_s": float(c[s].mean()) if s.any() else None, "episodes": int(episodes)}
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


# ---------------------------------------------------------------------------- callbacks

class PeriodicEval(BaseCallback):
    """Every ``every`` env steps: deterministic evaluation + training-side rates, appended to ``history``.

    Logged as ``eval/success_rate``, ``eval/cycle_time_s`` (TensorBoard/CSV) next to the training
    episodes' ``rollout/*`` keys of :class:`TaskMetricsCallback`.
    """

    def __init__(self, name: str, eval_env: gym.Env, every: int, episodes: int, seed: int,
                 metrics: TaskMetricsCallback, history: list, wall_offset: float) -> None:
        super().__init__()
        self.name, self.eval_env, self.every, self.episodes, self.seed = name, eval_env, every, episodes, seed
        self.metrics, self.history = metrics, history
        self.start = time.perf_counter() - wall_offset
        self.interventions = self.steps = 0

    def wall_time(self) -> float:
        return time.perf_counter() - self.start

    def _on_step(self) -> bool:
        for info in self.locals["infos"]:
            self.interventions += int(bool(info.get("intervention", False)))
            self.steps += 1
        n = self.num_timesteps
        if n % self.every:
            return True
        result = evaluate(model_policy(self.model), self.eval_env, self.episodes, self.seed)
        recent = [e for e in self.metrics.episodes if e["env_steps"] > n - self.every]
        result.update(env_steps=int(n), wall_time_s=self.wall_time(),
                      intervention_rate=self.interventions / max(1, self.steps),
                      train_success_rate=float(np.mean([e["success"] for e in recent])) if recent else None,
                      train_episodes=len(recent), peak_rss_mb=peak_rss_mb())
        self.history.append(result)
        self.interventions = self.steps = 0
        self.logger.record("eval/success_rate", result["success_rate"])
        self.logger.record("eval/cycle_time_s", result["cycle_time_s"])
        self.logger.record("rollout/intervention_rate_steps", result["intervention_rate"])
        print(f"[{self.name}] {n} steps  eval success {result['success_rate']:.2f}  cycle {result['cycle_time_s']:.1f}s  "
              f"train success {result['train_success_rate']}  interventions {result['intervention_rate']:.2f}  "
              f"wall {result['wall_time_s']:.0f}s  rss {result['peak_rss_mb']:.0f} MB", flush=True)
        return True


class WallBudget(BaseCallback):
    """Stop ``learn()`` once ``clock()`` (the run's wall time, resumes included) reaches ``budget_s``."""

    def __init__(self, budget_s: float, clock: Callable[[], float]) -> None:
        super().__init__()
        self.budget_s, self.clock = float(budget_s), clock

    def spent(self) -> bool:
        return self.clock() >= self.budget_s

    def _on_step(self) -> bool:
        return not self.spent()


class OccupancyCallback(BaseCallback):
    """TCP (x, z) in mm of every autonomous (not intervened) training step, for the occupancy figure."""

    def __init__(self, points: list) -> None:
        super().__init__()
        self.points = points

    def _on_step(self) -> bool:
        envs = getattr(self.training_env, "envs", [])
        for env, info in zip(envs, self.locals["infos"]):
            if not info.get("intervention", False):
                x, _, z = env.unwrapped.sim.tcp_pose6()[:3]
                self.points.append((round(float(x) * 1e3, 2), round(float(z) * 1e3, 2)))
        return True


# ---------------------------------------------------------------------------- building a run

def algo_kwargs(cfg: RowConfig, profile: Profile) -> dict:
    if cfg.learner == "PPO":
        kwargs = {"n_steps": 512, "batch_size": 64}
    else:
        kwargs = {"learning_starts": 100, "buffer_size": profile.total_steps + 1000}
    return {**kwargs, **cfg.algo_kwargs}


def _configure_logger(model: BaseAlgorithm, folder: Path) -> None:
    formats = ["csv"]
    try:
        import tensorboard  # noqa: F401

        formats.append("tensorboard")
    except ImportError:
        print("tensorboard not installed: CSV logs only (pip install -e '.[bench]')", flush=True)
    model.set_logger(configure(str(folder), formats))


def train(cfg: RowConfig, seed: int, profile: Profile, folder: Path, resume: bool, progress_bar: bool) -> dict:
    if not resume and (folder / "model.zip").is_file():
        raise FileExistsError(f"{folder} already holds a run; pass --resume to continue it, or delete the folder "
                              "to start over")
    encoder = load_encoder() if cfg.vision else None
    env = make_env(cfg.learner, vision=cfg.vision, training=True, seed=seed, encoder=encoder,
                   interventions=cfg.interventions, image_shifts=cfg.image_shifts)
    eval_env = make_env(cfg.learner, vision=cfg.vision, training=False, seed=seed, encoder=encoder,
                        image_shifts=cfg.image_shifts)
    state: dict = {}
    if resume and (folder / "model.zip").is_file():
        model, state = resume_checkpoint(baseline_class(cfg.learner), folder, env)
        print(f"[{cfg.row} s{seed}] resumed at {model.num_timesteps} env steps", flush=True)
    else:
        model = make_baseline(cfg.learner, env, seed=seed, **algo_kwargs(cfg, profile))
        if cfg.demos:
            if not BASELINES[cfg.learner]["demos"]:
                raise ValueError(f"row {cfg.row}: learner {cfg.learner} takes no demos (set demos=0)")
            env_id = env.unwrapped.spec.id.split(":")[-1]
            state["demo_transitions"] = load_scripted_demos(model, env_id, demo_root_for(env_id, ROOT / "runs"),
                                                            cfg.demos, cfg.vision, encoder, cfg.image_shifts, seed)
    _configure_logger(model, folder)
    # every checkout this run trained from (a resumed run may span commits): result provenance
    git_revs: list = state.get("git_revs", [])
    rev = git_rev()  # two git subprocesses: once per (re)start
    if not git_revs or git_revs[-1] != rev:
        git_revs.append(rev)
    history: list = state.get("history", [])
    occupancy: list = [tuple(p) for p in state.get("occupancy", [])]
    metrics = TaskMetricsCallback()
    evaluator = PeriodicEval(f"{cfg.row} s{seed}", eval_env, profile.eval_every, profile.eval_episodes, seed,
                             metrics, history, state.get("wall_time_s", 0.0))

    def extra_state() -> dict:
        return {"history": history, "occupancy": occupancy, "wall_time_s": evaluator.wall_time(),
                "demo_transitions": state.get("demo_transitions", 0), "git_revs": git_revs}

    callbacks = [metrics, evaluator, OccupancyCallback(occupancy),
                 CheckpointCallback(profile.checkpoint_every, folder, extra_state=extra_state)]
    budget = WallBudget(profile.wall_budget_s, evaluator.wall_time) if profile.wall_budget_s is not None else None
    if budget is not None:
        callbacks.append(budget)
    remaining = profile.total_steps - model.num_timesteps
    # a resumed run whose budget is spent trains no further (the callback would still let one step through)
    if remaining > 0 and not (budget is not None and budget.spent()):
        model.learn(remaining, callback=callbacks, reset_num_timesteps=False, progress_bar=progress_bar)
    wall = evaluator.wall_time()
    save_checkpoint(model, folder, {**extra_state(), "wall_time_s": wall})

    return {"env_steps": int(model.num_timesteps), "wall_time_s": wall, "curve": history, "train_git_revs": git_revs,
            "gradient_steps": int(getattr(model, "_n_updates", 0)),
            "occupancy": occupancy, "peak_rss_mb": peak_rss_mb(),
            "final_intervention_rate": history[-1]["intervention_rate"] if history else None,
            **_time_to(history, 0.95), **final_evaluation(cfg, model, seed, profile, encoder, eval_env)}


def final_evaluation(cfg: RowConfig, model: BaseAlgorithm, seed: int, profile: Profile, encoder,
                     eval_env: gym.Env) -> dict:
    """The table's numbers: ``final_eval_episodes`` rollouts; for SHaRe-RL also the unseen connectors."""
    result = evaluate(model_policy(model), eval_env, profile.final_eval_episodes, seed, record_trace=True)
    if cfg.row == "SHaRe-RL" and profile.generalization_episodes:
        result["generalization"] = []
        for connector in GENERALIZATION_CONNECTORS:
            other = make_env(cfg.learner, vision=cfg.vision, connector=connector, training=False, seed=seed,
                             encoder=encoder, image_shifts=cfg.image_shifts)
            g = evaluate(model_policy(model), other, profile.generalization_episodes, seed)
            result["generalization"].append({"connector": connector, **g})
    return result


def reevaluate(row: str, seed: int, profile: str, root: Path = RUN_ROOT) -> dict:
    """Redo the final evaluation of a finished run from its saved model (after an evaluation fix)."""
    cfg, prof = get_row(row), get_profile(profile)
    folder = run_dir(row, seed, profile, root)
    if not (folder / "result.json").is_file():
        raise FileNotFoundError(f"{folder} holds no finished run (result.json) to re-evaluate")
    record = json.loads((folder / "result.json").read_text())
    if cfg.trains:
        encoder = load_encoder() if cfg.vision else None
        model = baseline_class(cfg.learner).load(folder / "model.zip", device="cpu")
        eval_env = make_env(cfg.learner, vision=cfg.vision, training=False, seed=seed, encoder=encoder,
                            image_shifts=cfg.image_shifts)
        record.update(final_evaluation(cfg, model, seed, prof, encoder, eval_env), reevaluated_git_rev=git_rev())
    else:
        record.update({k: v for k, v in evaluate_controller(cfg, seed, prof).items() if k != "wall_time_s"})
    return _write_result(folder, record)


def _time_to(history: list[dict], level: float) -> dict:
    for h in history:
        if h["success_rate"] >= level:
            return {"steps_to_95": h["env_steps"], "wall_time_to_95_s": h["wall_time_s"]}
    return {"steps_to_95": None, "wall_time_to_95_s": None}


def evaluate_controller(cfg: RowConfig, seed: int, profile: Profile) -> dict:
    start = time.perf_counter()
    env = make_env("SHaRe-RL", vision=False, training=False, seed=seed)
    policy, env = controller_policy(cfg.controller, env, seed)
    result = evaluate(policy, env, profile.final_eval_episodes, seed, record_trace=True)
    return {"env_steps": 0, "wall_time_s": time.perf_counter() - start, "train_git_revs": [git_rev()], **result}


def run(row: str, seed: int = 0, profile: str = "quick", resume: bool = False, root: Path = RUN_ROOT,
        threads: int = 2, progress_bar: bool = False) -> dict:
    """Train/evaluate one (row, seed) and write ``result.json`` in its run folder; returns the result."""
    cfg, prof = get_row(row), get_profile(profile)
    th.set_num_threads(threads)
    folder = run_dir(row, seed, profile, root)
    folder.mkdir(parents=True, exist_ok=True)
    result = train(cfg, seed, prof, folder, resume, progress_bar) if cfg.trains else evaluate_controller(cfg, seed, prof)
    # runs sharing the machine (benchmarks.table1 --jobs) make each other's wall time longer
    jobs = int(os.environ.get("SHARE_RL_TABLE1_JOBS", "1"))
    record = {"row": row, "seed": seed, "profile": profile, "env_id": env_id(cfg.learner or "SHaRe-RL"),
              "threads": threads, "jobs": jobs, "config": asdict(cfg),
              "profile_config": asdict(prof), **result}
    return _write_result(folder, record)


def _write_result(folder: Path, record: dict) -> dict:
    write_atomically(lambda p: p.write_text(json.dumps(record) + "\n"), folder / "result.json")
    print(f"[{record['row']} s{record['seed']}] success {record['success_rate']:.2f}  cycle "
          f"{record['cycle_time_s']:.2f}s  wall {record['wall_time_s']:.0f}s -> {folder / 'result.json'}", flush=True)
    return record


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description="Train or evaluate one Table-1 row (see module docstring)")
    parser.add_argument("row", nargs="?", help=f"one of {list(ROWS)}")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--profile", default="quick", help=f"one of {list(PROFILES)}")
    parser.add_argument("--resume", action="store_true", help="continue from the run folder's checkpoint")
    parser.add_argument("--threads", type=int, default=2, help="torch threads")
    parser.add_argument("--run-root", type=Path, default=RUN_ROOT)
    parser.add_argument("--progress-bar", action=argparse.BooleanOptionalAction, default=sys.stdout.isatty())
    parser.add_argument("--reevaluate", action="store_true",
                        help="redo only the final evaluation of a finished run from its saved model")
    parser.add_argument("--list", action="store_true", help="print rows and profiles, then exit")
    args = parser.parse_args(argv)
    if args.list or not args.row:
        for cfg in ROWS.values():
            print(f"{cfg.row:28s} {cfg.description}")
        for p in PROFILES.values():
            print(f"profile {p.name}: {p.total_steps} env steps, eval every {p.eval_every}")
        if not args.list:
            parser.error("a row is required")
        return
    try:
        if args.reevaluate:
            th.set_num_threads(args.threads)
            reevaluate(args.row, args.seed, args.profile, args.run_root)
        else:
            run(args.row, args.seed, args.profile, args.resume, args.run_root, args.threads, args.progress_bar)
    except (ValueError, FileExistsError, FileNotFoundError) as exc:
        parser.error(str(exc))


if __name__ == "__main__":
    main()
