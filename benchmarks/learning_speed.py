"""Learning speed: SHaRe-RL (the Table-1 row's settings) to 95 % success, one run alone on the machine.

Each seed trains with the ``speed`` profile (evaluated every 500 env steps on 10 deterministic
rollouts without interventions; training stops at the first evaluation at >= 95 %), one after the
other so that each has every core: the periodic evaluations in a worker process beside training
(``--eval-worker``, default on: ``share-rl train --eval-worker``) and the learner on the other cores
(``--threads``, default: all but the worker's). Records per
seed: ``seed``, ``threads``, ``eval_worker``, ``env_id``, ``env_steps_to_95``, ``wall_s_to_95`` (the harness's run clock: training
and evaluations, from the first env step; building the envs, loading the encoder and the demos come
before it and are in ``process_wall_s``, with the final evaluation), ``wall_s_per_1000_steps``, the curve and the commits it trained from. The figure
puts the success curves next to the committed Table-1 SHaRe-RL runs (``table1.json``, paper
profile) of the same seeds: success per env step before and now; ``--before-run-root`` adds the
finished paper-profile runs of the row under another run root; without it, a seed's stored record
(the previous measurement) is the comparison. Each record keeps that curve in ``before``, with its env
id and commits, so the figure is redrawn from the JSON alone; ``algorithm`` holds the hyper-parameters
the model trained with, presets resolved (``ent_coef``, ``ent_coef_max``, ``gamma``, ...). ``probe_ms_per_grad_step``: one gradient step of the row's learner on random
data, timed just before the seed trains (``learner_throughput.row_learner_probe_ms``), because this
machine's speed drifts by 1.5x and more between runs. Target:
``wall_s_to_95`` <= 600 s. The file is written after each seed; other seeds' stored records stay.

    python -m benchmarks.learning_speed [--seeds 0 1] [--before-run-root runs/zero_shot]
    python -m benchmarks.learning_speed --plot-only   # redraw the figure from the JSON
"""

from __future__ import annotations

import argparse
import json
import os
import time
from pathlib import Path

from benchmarks.learner_throughput import row_learner_probe_ms
from share_rl.harness.train import clear_run, run, run_dir
from share_rl.results import RESULTS_DIR, stored_records, write_results

ROW, PROFILE = "SHaRe-RL", "speed"
RUN_ROOT = Path("runs") / "learning_speed"
TARGET_S = 600.0


def measure(seed: int, threads: int, root: Path = RUN_ROOT, eval_worker: bool = True) -> dict:
    """Train one seed from scratch (its old run folder is cleared) and return its record."""
    clear_run(run_dir(ROW, seed, PROFILE, root))
    probe_ms = row_learner_probe_ms(threads)
    start = time.perf_counter()
    result = run(ROW, seed, PROFILE, root=root, threads=threads, eval_worker=eval_worker)
    total = time.perf_counter() - start
    steps, wall = result.get("steps_to_95"), result.get("wall_time_to_95_s")
    return {
        "row": ROW, "profile": PROFILE, "seed": seed, "threads": threads, "eval_worker": eval_worker,
        "env_id": result.get("env_id"),
        "env_steps_to_95": steps, "wall_s_to_95": wall,
        "wall_s_per_1000_steps": 1000.0 * result["wall_time_s"] / max(1, result["env_steps"]),
        "env_steps": result["env_steps"], "wall_time_s": result["wall_time_s"], "process_wall_s": total,
        "final_success_rate": result["success_rate"], "meets_target": wall is not None and wall <= TARGET_S,
        "train_git_revs": result["train_git_revs"], "probe_ms_per_grad_step": probe_ms,
        "algorithm": result.get("algorithm"),
        "curve": [{k: h[k] for k in ("env_steps", "success_rate", "wall_time_s", "intervention_rate")}
                  for h in result["curve"]],
    }


def before_curves(seeds: list[int]) -> dict[int, dict]:
    """The committed Table-1 SHaRe-RL runs (paper profile) of ``seeds``: their env id and curve, for the figure."""
    path = RESULTS_DIR / "table1.json"
    if not path.is_file():
        return {}
    records = json.loads(path.read_text()).get("records", [])
    return {r["seed"]: {"env_id": r.get("env_id"), "curve": r["curve"]} for r in records
            if r.get("row") == ROW and r.get("profile") == "paper" and r["seed"] in seeds and r.get("curve")}


def success_curve(history: list[dict]) -> list[dict]:
    """A run's evaluation history as the ``before`` curve keeps it: env steps and success rate."""
    return [{k: h[k] for k in ("env_steps", "success_rate")} for h in history]


def earlier_run(seed: int, root: Path) -> dict | None:
    """The finished paper-profile run of the row and ``seed`` under ``root`` (its env id, commits and
    success curve), or None when there is none."""
    path = run_dir(ROW, seed, "paper", root) / "result.json"
    if not path.is_file():
        return None
    result = json.loads(path.read_text())
    return {"source": str(path), "kind": "earlier paper-profile run", "env_id": result.get("env_id"),
            "train_git_revs": result.get("train_git_revs"), "steps_to_95": result.get("steps_to_95"),
            "curve": success_curve(result.get("curve", []))}


def previous_measurement(record: dict) -> dict:
    """A stored ``learning_speed`` record of a seed as the ``before`` of the seed's new measurement: the
    curves side by side when the row's settings change (the earlier record's own ``before`` is dropped)."""
    return {"source": "learning_speed.json", "kind": "previous learning_speed run", "env_id": record.get("env_id"),
            "train_git_revs": record.get("train_git_revs"), "steps_to_95": record.get("env_steps_to_95"),
            "wall_s_to_95": record.get("wall_s_to_95"), "algorithm": record.get("algorithm"),
            "threads": record.get("threads"), "eval_worker": record.get("eval_worker", False),
            "curve": success_curve(record.get("curve", []))}


def plot(records: list[dict], before: dict, path: Path) -> Path:
    from share_rl.harness.figures import save_figure  # first: it selects the Agg backend

    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4))
    for r in records:
        line, = ax.plot([h["env_steps"] for h in r["curve"]], [h["success_rate"] for h in r["curve"]], "-o", ms=3,
                        label=f"now ({r['env_id']}), s{r['seed']}")
        old = before.get(r["seed"])
        if old:
            ax.plot([h["env_steps"] for h in old["curve"]], [h["success_rate"] for h in old["curve"]], "--",
                    color=line.get_color(), label=f"table1.json paper profile ({old['env_id']}), s{r['seed']}")
        if r.get("before"):
            curve = r["before"]["curve"]
            ax.plot([h["env_steps"] for h in curve], [h["success_rate"] for h in curve], ":", color=line.get_color(),
                    label=f"{r['before'].get('kind', 'earlier paper-profile run')} ({r['before']['env_id']}), "
                          f"s{r['seed']}")
    ax.axhline(0.95, color="k", lw=0.6, ls=":")
    ax.set_xlabel("env steps")
    ax.set_ylabel("eval success rate")
    ax.set_title("SHaRe-RL: success per env step, now and in earlier runs of the same seeds")
    ax.legend(fontsize=7)
    fig.tight_layout()
    return save_figure(fig, path)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--seeds", nargs="+", type=int, default=[0, 1])
    parser.add_argument("--threads", type=int, default=None,
                        help="the learner's torch threads (default: all cores, one fewer with the eval worker)")
    parser.add_argument("--run-root", type=Path, default=RUN_ROOT)
    parser.add_argument("--eval-worker", action=argparse.BooleanOptionalAction, default=True,
                        help="evaluate in a worker process while training goes on (default: on; the learner "
                             "leaves about a core idle)")
    parser.add_argument("--before-run-root", type=Path, default=None,
                        help="a run root holding finished paper-profile runs of the row (e.g. runs/zero_shot) to "
                             "compare success per env step with (default: the seed's stored learning_speed record)")
    parser.add_argument("--results-dir", type=Path, default=None, help="where to write (default: benchmarks/results)")
    parser.add_argument("--plot-only", action="store_true", help="redraw the figure from the written JSON, train nothing")
    args = parser.parse_args()
    if args.threads is None:
        args.threads = max(1, (os.cpu_count() or 2) - int(args.eval_worker))
    path = (args.results_dir or RESULTS_DIR) / "learning_speed.json"
    if args.plot_only:
        records = stored_records(path)
        plot(records, before_curves([r["seed"] for r in records]), path.with_suffix(".png"))
        print("wrote", path.with_suffix(".png"))
        return
    # the other seeds' stored records stay (a later `--seeds 2` adds a seed, it does not drop 0 and 1)
    stored = stored_records(path)
    kept = [r for r in stored if r.get("seed") not in args.seeds]
    previous = {r["seed"]: previous_measurement(r) for r in stored if r.get("seed") in args.seeds}
    records = []
    for seed in args.seeds:
        r = measure(seed, args.threads, args.run_root, args.eval_worker)
        if args.before_run_root is not None:
            r["before"] = earlier_run(seed, args.before_run_root)
        elif seed in previous:
            r["before"] = previous[seed]
        records.append(r)
        print(f"s{seed}: 95 % at {r['env_steps_to_95']} env steps, {r['wall_s_to_95']} s "
              f"({r['wall_s_per_1000_steps']:.0f} s per 1000 steps)", flush=True)
        # after each seed: a session that ends mid-way keeps the seeds it finished
        everything = sorted(kept + records, key=lambda rec: rec["seed"])
        path = write_results("learning_speed", everything, args.results_dir, target_wall_s_to_95=TARGET_S)
        plot(everything, before_curves([rec["seed"] for rec in everything]), path.with_suffix(".png"))
        print("wrote", path, "and", path.with_suffix(".png"), flush=True)


if __name__ == "__main__":
    main()
