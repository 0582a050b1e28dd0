"""Can SHaRe-RL beat the scripted expert's cycle time? SHaRe-RL variants aimed at speed, at the paper budget.

The target is a SHaRe-RL cycle time below the scripted expert's (the Human row; paper 3.5 s vs
4.5 s). The Table-1 policy inserts (98 %) but takes more AMP2 steps than the expert from the same
start poses (``policy_gain.json``), and its evaluations slowed from 9.4 s at 12k env steps while
its auto-tuned temperature kept rising (see :data:`share_rl.harness.configs.CYCLE_TIME_VARIANTS`). The
arms train on the ``paper`` profile (20k env steps, two runs sharing the two cores) and are scored
by the same final evaluation as the table. ``SHaRe-RL_auto-temperature`` is the row before its
temperature was capped (auto-tuned from 0.01 without a bound); each further arm changes one setting of the
arm before it. The committed records, from before the cap, name that arm ``SHaRe-RL``.

    python -m benchmarks.cycle_time [--seeds 0 1] [--jobs 2]   # runs the missing arms, then collects
    python -m benchmarks.cycle_time --collect                  # collect finished runs only

Writes ``benchmarks/results/cycle_time.json`` (records: ``variant``, ``base``, ``changes`` (the
settings it changes from ``base``), ``seed``, ``profile``, ``success_rate``, ``cycle_time_s``,
``cycle_time_success_s``, ``expert_cycle_time_s`` and ``expert_cycle_time_success_s`` (the Human
row: same seed, same start poses), ``env_steps``, ``wall_time_s``, ``steps_to_95``, ``curve``) and
``cycle_time_<profile>.png`` (cycle time of the periodic evaluations against env steps, the
expert's as a line).
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from share_rl.harness.configs import CYCLE_TIME_VARIANTS, changes_from_base, get_row  # noqa: E402
from share_rl.harness.table1 import (arm_records, arms_parser, exit_if_failed, load_results, merge_arm_records,  # noqa: E402
                                    run_all)
from share_rl.harness.figures import save_figure  # noqa: E402
from share_rl.harness.train import record_operator_version  # noqa: E402
from share_rl.stats import format_mean_ci  # noqa: E402

PROFILE = "paper"
ARMS = list(CYCLE_TIME_VARIANTS)
FIELDS = ("seed", "profile", "env_id", "success_rate", "cycle_time_s", "cycle_time_success_s", "env_steps",
          "wall_time_s", "steps_to_95", "wall_time_to_95_s", "final_intervention_rate", "jobs", "train_git_revs",
          "curve")


def record(result: dict, expert: dict[int, dict]) -> dict:
    """One arm's run as a ``cycle_time.json`` record; ``expert``: seed -> the Human row's result."""
    cfg = get_row(result["row"])
    human = expert.get(result["seed"], {})
    return {"variant": result["row"], "base": cfg.base, "changes": changes_from_base(cfg),
            **{k: result.get(k) for k in FIELDS},
            "operator": record_operator_version(result),
            "expert_cycle_time_s": human.get("cycle_time_s"),
            "expert_cycle_time_success_s": human.get("cycle_time_success_s")}


def _changes(record: dict) -> str:
    if not record["changes"]:
        return "- (the Table-1 row)"
    return f"{record.get('base') or 'SHaRe-RL'} with " + ", ".join(f"{k} {v}" for k, v in record["changes"].items())


def _mean(values: list) -> str:
    known = [v for v in values if v is not None]
    return f"{np.mean(known):.2f}" if known else "-"


def summary(records: list[dict]) -> str:
    lines = ["| Variant | Changes | Success [%] [95 % CI] | Time [s] [95 % CI] | Expert time [s] | Time of successes [s] | "
             "Expert's [s] | Steps to 95 % | Wall time / run [min] | Seeds |",
             "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for arm in ARMS:
        rs = arm_records(records, arm)
        if not rs:
            continue
        succ = [100 * r["success_rate"] for r in rs]
        cyc = [r["cycle_time_s"] for r in rs]
        lines.append(
            f"| {arm} | {_changes(rs[0])} | {format_mean_ci(succ, 0)} | {format_mean_ci(cyc, 2)} | "
            f"{_mean([r['expert_cycle_time_s'] for r in rs])} | {_mean([r['cycle_time_success_s'] for r in rs])} | "
            f"{_mean([r['expert_cycle_time_success_s'] for r in rs])} | {[r['steps_to_95'] for r in rs]} | "
            f"{np.mean([r['wall_time_s'] for r in rs]) / 60:.1f} | {','.join(str(r['seed']) for r in rs)} |")
    return "\n".join(lines)


def figure(records: list[dict], out: Path, profile: str) -> Path:
    fig, (ax_time, ax_success) = plt.subplots(1, 2, figsize=(13, 4.5))
    for arm in ARMS:
        rs = arm_records(records, arm)
        color = f"C{ARMS.index(arm)}"
        for r, marker in zip(rs, "os^v"):
            steps = [h["env_steps"] for h in r["curve"]]
            ok = [np.nan if h["cycle_time_success_s"] is None else h["cycle_time_success_s"] for h in r["curve"]]
            label = f"{arm} s{r['seed']}"
            ax_time.plot(steps, ok, marker=marker, ms=4, color=color, alpha=0.8, label=label)
            ax_success.plot(steps, [100 * h["success_rate"] for h in r["curve"]], marker=marker, ms=4, color=color,
                            alpha=0.8, label=label)
    experts = [r["expert_cycle_time_success_s"] for r in records if r["expert_cycle_time_success_s"] is not None]
    if experts:
        ax_time.axhline(float(np.mean(experts)), color="k", ls="--", label="scripted expert (Human row, 20 rollouts)")
    ax_time.set_xlabel("env steps")
    ax_time.set_ylabel("cycle time of the successes [s] (10 rollouts)")
    ax_time.legend(fontsize=7)
    ax_success.set_xlabel("env steps")
    ax_success.set_ylabel("eval success [%] (10 rollouts)")
    ax_success.set_ylim(0, 105)
    for ax in (ax_time, ax_success):
        ax.grid(alpha=0.3)
    fig.suptitle(f"SHaRe-RL against the scripted expert's cycle time ({profile} profile, periodic evaluations)")
    fig.tight_layout()
    return save_figure(fig, out / f"cycle_time_{profile}.png")


def main(argv: list[str] | None = None) -> None:
    parser = arms_parser(__doc__, ARMS, PROFILE)
    args = parser.parse_args(argv)
    failed = [] if args.collect else run_all([*args.arms, "Human"], args.seeds, args.profile, args.jobs,
                                              args.run_root)
    results = load_results(args.profile, args.run_root)
    expert = {r["seed"]: r for r in results if r["row"] == "Human"}
    records = [record(r, expert) for r in results if r["row"] in ARMS]
    mine = [r for r in merge_arm_records("cycle_time", parser, args, records) if r["profile"] == args.profile]
    print(summary(mine))
    print("wrote", args.results_dir / "cycle_time.json", figure(mine, args.results_dir, args.profile))
    exit_if_failed("cycle_time", failed)


if __name__ == "__main__":
    main()
