"""Does RLPD's auto-tuned temperature cause SHaRe-RL's late slowdown and the no-interventions collapse?

In the paper-profile Table 1 the SHaRe-RL rows auto-tune the SAC temperature alpha from 0.01 towards
an entropy target of -|A|/2. The BC term holds the policy's entropy far below that target, so alpha
only grows: to ~0.8 in SHaRe-RL and ~1.2 without interventions. Once alpha * log(pi) and the BC loss
(both O(1)) outweigh the sparse reward's Q (<= 1), the critic stops steering: SHaRe-RL's episodes
lengthen, and the no-interventions policy, which reached 90 / 70 % at 6k steps, collapses to 0 %.
Each arm is the row as it was then (its ``base``: ``SHaRe-RL_auto-temperature``,
``SHaRe-RL_no-interventions_auto-temperature``, the temperature learned without a bound) with alpha fixed
at 0.01 (:data:`share_rl.harness.configs.FIXED_TEMPERATURE`), on the ``paper`` profile. The Table-1 rows
have learned a capped temperature since; the committed records from before that name the unbounded
runs by the rows' names (``SHaRe-RL``, ``SHaRe-RL_no-interventions``).

    python -m benchmarks.temperature [--seeds 0 1] [--jobs 2]   # runs the missing arms, then collects
    python -m benchmarks.temperature --collect                  # collect finished runs only

Writes ``benchmarks/results/temperature.json`` (one record per run, arms and bases: ``variant``,
``base``, ``changes``, ``seed``, ``profile``, ``success_rate``, ``peak_success_rate`` (best periodic
evaluation), ``cycle_time_s``, ``env_steps``, ``wall_time_s``, ``steps_to_95``, ``curve`` and
``training``: alpha, mean Q and BC loss against env steps from the run's ``progress.csv``) and
``temperature_<profile>.png`` (evaluation success, alpha and mean Q against env steps).
"""

from __future__ import annotations

import csv
import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from share_rl.harness.configs import changes_from_base, get_row  # noqa: E402
from share_rl.harness.table1 import (arm_records, arms_parser, exit_if_failed, load_results, merge_arm_records,  # noqa: E402
                                    run_all)
from share_rl.harness.figures import save_figure  # noqa: E402
from share_rl.stats import format_mean_ci  # noqa: E402
from share_rl.harness.train import record_operator_version, run_dir  # noqa: E402

PROFILE = "paper"
#: The fixed-temperature arms; each is compared with its base, the auto-tuned run.
ARMS = ["SHaRe-RL_fixed-temperature", "SHaRe-RL_no-interventions_fixed-temperature"]
BASES = [get_row(arm).base for arm in ARMS]
FIELDS = ("seed", "profile", "env_id", "success_rate", "cycle_time_s", "cycle_time_success_s", "env_steps",
          "wall_time_s", "steps_to_95", "final_intervention_rate", "jobs", "train_git_revs", "curve")
#: progress.csv column -> record key of the training trace.
TRAINING_COLUMNS = {"time/total_timesteps": "env_steps", "train/ent_coef": "alpha", "train/q_mean": "q_mean",
                    "train/bc_nll": "bc_nll"}


def training_trace(progress_csv: Path) -> list[dict]:
    """Alpha, mean Q and BC loss at each of SB3's log points (rows without an update are skipped)."""
    if not progress_csv.is_file():
        return []
    trace = []
    with progress_csv.open(newline="") as f:
        for row in csv.DictReader(f):
            point = {}
            for column, key in TRAINING_COLUMNS.items():
                value = row.get(column, "")
                point[key] = float(value) if value not in ("", None) else None
            if point["env_steps"] is not None and point["alpha"] is not None:
                point["env_steps"] = int(point["env_steps"])
                trace.append(point)
    return trace


def record(result: dict, run_root: Path) -> dict:
    """One run (arm or base) as a ``temperature.json`` record."""
    cfg = get_row(result["row"])
    curve = result.get("curve") or []
    return {"variant": result["row"], "base": cfg.base, "changes": changes_from_base(cfg),
            **{k: result.get(k) for k in FIELDS},
            "operator": record_operator_version(result),
            "peak_success_rate": max((p["success_rate"] for p in curve), default=None),
            "training": training_trace(run_dir(result["row"], result["seed"], result["profile"], run_root)
                                       / "progress.csv")}


def _final_alpha(r: dict) -> float:
    return r["training"][-1]["alpha"] if r["training"] else math.nan


def summary(records: list[dict]) -> str:
    lines = ["| Variant | Changes | Success [%] [95 % CI] (seeds) | Best periodic eval [%] | Cycle time [s] | Final alpha | "
             "Steps to 95 % | Wall time / run [min] |",
             "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    for arm, base in zip(ARMS, BASES):
        for variant in (base, arm):
            rs = arm_records(records, variant)
            if not rs:
                continue
            succ = [100 * r["success_rate"] for r in rs]
            changes = ", ".join(f"{k} {v}" for k, v in rs[0]["changes"].items())
            what = f"{rs[0]['base']} with {changes}" if changes else "- (the Table-1 row)"
            seeds = ", ".join(f"{s:.0f}" for s in succ)
            peaks = ", ".join("-" if r["peak_success_rate"] is None else f"{100 * r['peak_success_rate']:.0f}"
                              for r in rs)
            alphas = ", ".join(f"{_final_alpha(r):.3g}" for r in rs)
            cycle = np.mean([r["cycle_time_s"] for r in rs])
            wall = np.mean([r["wall_time_s"] for r in rs]) / 60
            lines.append(f"| {variant} | {what} | {format_mean_ci(succ, 0)} ({seeds}) | {peaks} | "
                         f"{cycle:.2f} | {alphas} | {[r['steps_to_95'] for r in rs]} | {wall:.1f} |")
    return "\n".join(lines)


def figure(records: list[dict], out: Path, profile: str) -> Path:
    fig, axes = plt.subplots(len(ARMS), 3, figsize=(15, 3.8 * len(ARMS)), squeeze=False)
    for (ax_s, ax_a, ax_q), arm, base in zip(axes, ARMS, BASES):
        for variant, color in ((base, "C3"), (arm, "C0")):
            for r, ls in zip(arm_records(records, variant), ("-", "--", ":")):
                label = f"{variant} s{r['seed']}"
                steps = [p["env_steps"] for p in r["curve"]]
                ax_s.plot(steps, [100 * p["success_rate"] for p in r["curve"]], ls, marker="o", ms=3, color=color,
                          label=label)
                t = r["training"]
                if t:
                    ax_a.plot([p["env_steps"] for p in t], [p["alpha"] for p in t], ls, color=color, label=label)
                    q = [np.nan if p["q_mean"] is None else p["q_mean"] for p in t]
                    ax_q.plot([p["env_steps"] for p in t], q, ls, color=color, label=label)
        ax_s.set_ylabel("eval success [%] (10 rollouts)")
        ax_s.set_ylim(-3, 105)
        ax_s.set_title(f"{base}: auto-tuned vs fixed alpha", fontsize=10)
        ax_a.set_yscale("log")
        ax_a.set_ylabel("temperature alpha")
        ax_q.set_ylabel("mean Q of the batch")
        for ax in (ax_s, ax_a, ax_q):
            ax.set_xlabel("env steps")
            ax.grid(alpha=0.3)
        ax_a.legend(fontsize=7, loc="upper left")  # the alpha panel's upper left stays empty
    fig.suptitle(f"Auto-tuned vs fixed temperature ({profile} profile)")
    fig.tight_layout()
    return save_figure(fig, out / f"temperature_{profile}.png")


def main(argv: list[str] | None = None) -> None:
    parser = arms_parser(__doc__, ARMS, PROFILE)
    args = parser.parse_args(argv)
    bases = list(dict.fromkeys(get_row(arm).base for arm in args.arms))  # two arms may share a base
    failed = [] if args.collect else run_all([*args.arms, *bases], args.seeds, args.profile, args.jobs,
                                              args.run_root)
    wanted = set(ARMS) | set(BASES)
    records = [record(r, args.run_root) for r in load_results(args.profile, args.run_root) if r["row"] in wanted]
    mine = [r for r in merge_arm_records("temperature", parser, args, records) if r["profile"] == args.profile]
    print(summary(mine))
    print("wrote", args.results_dir / "temperature.json", figure(mine, args.results_dir, args.profile))
    exit_if_failed("temperature", failed)


if __name__ == "__main__":
    main()
