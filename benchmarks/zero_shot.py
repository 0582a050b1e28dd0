"""Zero-shot transfer: SHaRe-RL trained on HanDD alone, evaluated on the unseen Wide and TwinKey connectors.

Runs the SHaRe-RL row (its Table-1 settings: the newest env, the shipped encoder, random shifts)
on HanDD for each seed with the ``paper`` profile (resumable: rerun to continue; ``--collect``
only collects), in ``runs/zero_shot/``. The final evaluation scores 20 deterministic rollouts on
HanDD and 20 on each unseen connector with the same policy, no retraining. Records in
``generalization.json`` (``source: zero_shot``; the Table-1 collect's own records stay): env_id,
connector, seed, success_rate, cycle_time_s, episodes, profile, trained_on, encoder,
train_git_revs. Targets: >= 80 % on each unseen connector, HanDD >= 95 %. Figure:
``zero_shot.png``.

    python -m benchmarks.zero_shot [--seeds 0 1] [--jobs 2] [--profile paper]
"""

from __future__ import annotations

from pathlib import Path

from share_rl.harness.table1 import exit_if_failed, experiment_parser, generalization_records, load_results, run_all
from share_rl.results import merge_results

ROW = "SHaRe-RL"
RUN_ROOT = Path("runs") / "zero_shot"
TARGETS = {"handd": 0.95, "wide": 0.8, "twin_key": 0.8}


def plot(records: list[dict], path: Path) -> Path:
    from share_rl.harness.figures import save_figure  # first: it selects the Agg backend

    import matplotlib.pyplot as plt

    connectors = list(TARGETS)
    seeds = sorted({r["seed"] for r in records})
    fig, ax = plt.subplots(figsize=(6, 3.5))
    width = 0.8 / max(1, len(seeds))
    for i, seed in enumerate(seeds):
        rates = [next((100 * r["success_rate"] for r in records if r["seed"] == seed and r["connector"] == c), 0.0)
                 for c in connectors]
        ax.bar([j + i * width for j in range(len(connectors))], rates, width, label=f"seed {seed}")
    for j, c in enumerate(connectors):
        ax.hlines(100 * TARGETS[c], j - width / 2, j + 0.8 - width / 2, colors="k", linestyles=":")
    ax.set_xticks([j + 0.4 - width / 2 for j in range(len(connectors))],
                  ["HanDD (trained)", "Wide (unseen)", "TwinKey (unseen)"])
    ax.set_ylabel("success [%] (20 rollouts)")
    ax.set_ylim(0, 105)
    ax.set_title(f"SHaRe-RL trained on HanDD, zero-shot ({records[0]['env_id'].rsplit('-', 1)[-1]})")
    ax.legend(fontsize=7)
    fig.tight_layout()
    return save_figure(fig, path)


def main(argv: list[str] | None = None) -> None:
    parser = experiment_parser(__doc__, "paper", RUN_ROOT)
    args = parser.parse_args(argv)
    failed = [] if args.collect else run_all([ROW], args.seeds, args.profile, args.jobs, args.run_root)
    results = [r for r in load_results(args.profile, args.run_root) if r["row"] == ROW and r["seed"] in args.seeds]
    if not results:
        parser.error(f"no finished runs under {args.run_root / args.profile}; run without --collect first")
    records = [{**g, "meets_target": g["success_rate"] >= TARGETS[g["connector"]]}
               for r in results for g in generalization_records(r, source="zero_shot")]
    merge_results("generalization", records,
                  lambda r: r.get("source") == "zero_shot" and r.get("profile") == args.profile and r["seed"] in args.seeds,
                  args.results_dir)
    plot(records, args.results_dir / "zero_shot.png")
    for g in records:
        print(f"s{g['seed']} {g['connector']:>8}: {100 * g['success_rate']:.0f} % (target "
              f"{100 * TARGETS[g['connector']]:.0f} %), cycle {g['cycle_time_s']:.2f} s", flush=True)
    exit_if_failed("zero_shot", failed)


if __name__ == "__main__":
    main()
