"""Which RLPD preset, and does random-shift augmentation help? SHaRe-RL variants at equal wall time.

The default preset should be the one that wins at equal wall time on 2 CPU cores; the paper's
random-shift augmentation is measured in a form that fits the CPU budget.
Each variant is SHaRe-RL with a plain BC term (``SHaRe-RL_plain-bc``: HanDD-AMP, vision, 20 demos,
scripted interventions) with one setting changed (:data:`share_rl.harness.configs.VARIANTS`); the
``SHaRe-RL`` arm is the Table-1 row (its BC term Q-filtered, the change that won here). All train for the
``equal-wall`` profile's 15 min of wall time (two runs sharing the two cores, as in the table) and
scored by the same final evaluation (20 deterministic rollouts without interventions).

    python -m benchmarks.share_rl_variants [--seeds 0 1] [--jobs 2]   # runs, then collects
    python -m benchmarks.share_rl_variants --collect                  # collect finished runs only
    python -m benchmarks.share_rl_variants --profile paper --collect  # variants run at the paper budget

Writes ``benchmarks/results/share_rl_variants.json`` (records: ``variant``, ``preset``,
``image_shifts``, ``seed``, ``env_steps``, ``gradient_steps``, ``wall_time_s``, ``success_rate``,
``cycle_time_s``, ``curve``) and ``share_rl_variants.png``. Runs live in
``runs/table1/equal-wall/<variant>/s<seed>/`` and resume like every Table-1 run.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from share_rl.harness.configs import VARIANTS, get_row, settings  # noqa: E402
from share_rl.harness.table1 import (arms_parser, exit_if_failed, load_results, merge_arm_records,  # noqa: E402
                                    run_all)
from share_rl.harness.figures import save_figure  # noqa: E402
from share_rl.harness.train import record_operator_version  # noqa: E402
from share_rl.stats import bootstrap_ci, format_mean_ci  # noqa: E402
from share_rl_algos.rlpd.presets import DEFAULT_PRESET  # noqa: E402

PROFILE = "equal-wall"
ARMS = ["SHaRe-RL", *VARIANTS]
FIELDS = ("seed", "profile", "env_id", "env_steps", "gradient_steps", "wall_time_s", "success_rate", "cycle_time_s",
          "cycle_time_success_s", "final_intervention_rate", "peak_rss_mb", "episodes", "jobs", "curve")


def record(result: dict) -> dict:
    cfg = get_row(result["row"])
    algo = settings(cfg)
    return {"variant": result["row"], "preset": algo.get("preset", DEFAULT_PRESET),
            "image_shifts": result.get("config", {}).get("image_shifts", 0), "encoder": result.get("encoder"),
            "bc_q_filter": bool(algo.get("bc_q_filter", False)), "algorithm": result.get("algorithm"),
            **{k: result.get(k) for k in FIELDS}, "operator": record_operator_version(result)}


def summary(records: list[dict]) -> str:
    lines = ["| Variant | Preset | Shifts | Q-filtered BC | Success [%] [95 % CI] | Time [s] | Env steps | Gradient steps | Seeds |",
             "| --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for arm in ARMS:
        rs = [r for r in records if r["variant"] == arm]
        if not rs:
            continue
        succ = [100 * r["success_rate"] for r in rs]
        known = [r["gradient_steps"] for r in rs if r.get("gradient_steps") is not None]
        grads = f"{np.mean(known):.0f}" if known else "-"  # not recorded by runs older than the field
        lines.append(f"| {arm} | {rs[0]['preset']} | {rs[0]['image_shifts']} | {'yes' if rs[0]['bc_q_filter'] else 'no'} | "
                     f"{format_mean_ci(succ, 0)} | "
                     f"{np.mean([r['cycle_time_s'] for r in rs]):.1f} | {np.mean([r['env_steps'] for r in rs]):.0f} | "
                     f"{grads} | {len(rs)} |")
    return "\n".join(lines)


def figure(records: list[dict], out: Path) -> Path:
    fig, (ax_curve, ax_final) = plt.subplots(1, 2, figsize=(13, 4.5))
    names = [a for a in ARMS if any(r["variant"] == a for r in records)]
    for arm in names:
        rs = [r for r in records if r["variant"] == arm]
        color = f"C{ARMS.index(arm)}"
        for r in rs:
            wall = [h["wall_time_s"] / 60 for h in r["curve"]]
            ax_curve.plot(wall, [h["success_rate"] for h in r["curve"]], marker="o", ms=3, color=color, alpha=0.8,
                          label=arm if r is rs[0] else None)
            # the final 20-rollout evaluation at the end of the budget (arms that never reach
            # eval_every env steps, like the UTD-20 preset, only have this point)
            ax_curve.scatter([r["wall_time_s"] / 60], [r["success_rate"]], marker="*", s=90, color=color, zorder=3)
    ax_curve.set_xlabel("wall time [min] (2 runs sharing 2 cores)")
    ax_curve.set_ylabel("eval success (10 rollouts; star: final, 20)")
    ax_curve.grid(alpha=0.3)
    ax_curve.legend(fontsize=8)
    finals = [[100 * r["success_rate"] for r in records if r["variant"] == a] for a in names]
    means = [np.mean(f) for f in finals]
    intervals = np.array([bootstrap_ci(f) for f in finals]).reshape(-1, 2)
    errors = np.abs(intervals.T - np.asarray(means))  # 95 % bootstrap interval as asymmetric error bars
    ax_final.bar(range(len(names)), means, yerr=errors, capsize=4, color="tab:blue", alpha=0.7)
    for i, a in enumerate(names):
        ax_final.scatter([i] * sum(r["variant"] == a for r in records),
                         [100 * r["success_rate"] for r in records if r["variant"] == a], color="k", zorder=3, s=12)
    ax_final.set_xticks(range(len(names)), [n.replace("SHaRe-RL_", "") for n in names], rotation=15)
    ax_final.set_ylabel("final success [%] (20 rollouts)")
    ax_final.set_ylim(0, 105)
    fig.suptitle("SHaRe-RL variants at equal wall time (15 min of training per run)")
    fig.tight_layout()
    return save_figure(fig, out / "share_rl_variants.png")


def main(argv: list[str] | None = None) -> None:
    parser = arms_parser(__doc__, ARMS, PROFILE)
    args = parser.parse_args(argv)
    failed = [] if args.collect else run_all(args.arms, args.seeds, args.profile, args.jobs, args.run_root)
    records = [record(r) for r in load_results(args.profile, args.run_root) if r["row"] in ARMS]
    records = merge_arm_records("share_rl_variants", parser, args, records)
    for profile in sorted({r["profile"] for r in records}):
        print(f"profile {profile}:\n" + summary([r for r in records if r["profile"] == profile]))
    equal_wall = [r for r in records if r["profile"] == PROFILE]
    print("wrote", args.results_dir / "share_rl_variants.json", figure(equal_wall, args.results_dir) if equal_wall else "")
    exit_if_failed("share_rl_variants", failed)


if __name__ == "__main__":
    main()
