"""Interventions fading: a SHaRe-RL row's training intervention rate against env steps.

Reads the runs of one row and profile (``runs/table1/<profile>/<row>/s<seed>/``, trained with
``share-rl train <row> --seed S --profile paper``) and records, per seed and evaluation window, the
fraction of training steps the corrective operator drove since the last evaluation, next to the
deterministic evaluation's success rate, the training episodes' success rate and the temperature
(``ent_coef``, from ``progress.csv``). A run still training contributes the windows its checkpoint
history holds (``result.json`` once it is done). Each record names the corrective operator's version
(``operator``). Merges the row's records into ``interventions.json`` (replacing the row's stored records on
the same env id and operator) and draws ``interventions_<row>.png``.

    python -m benchmarks.interventions --row SHaRe-RL --profile paper [--run-root runs/table1]

``--compare ROW [ROW ...]`` collects nothing: it draws the stored curves of those rows on one figure
(``interventions_compare.png``; the newest env version and operator only), per seed and their mean, e.g.
``--compare SHaRe-RL_wide-std SHaRe-RL_std-1 SHaRe-RL``.
"""

from __future__ import annotations

import argparse
import csv
import json
from pathlib import Path


from share_rl.harness.configs import get_row
from share_rl.harness.train import RUN_ROOT, run_dir, run_operator_version
from share_rl.results import RESULTS_DIR, merge_results


def load_history(folder: Path) -> tuple[list[dict], dict]:
    """The evaluation history of a run: from ``result.json`` when finished, else from its checkpoint."""
    result = folder / "result.json"
    if result.is_file():
        record = json.loads(result.read_text())
        return record.get("curve", []), record
    state = folder / "state.json"
    if state.is_file():
        saved = json.loads(state.read_text())
        return saved.get("history", []), {"train_git_revs": saved.get("git_revs"), "inputs": saved.get("inputs"),
                                          "env_id": (saved.get("inputs") or {}).get("env_id")}
    return [], {}


def temperature(folder: Path) -> list[tuple[int, float]]:
    """``(env_steps, ent_coef)`` per logged training episode (``progress.csv``); empty when not logged."""
    path = folder / "progress.csv"
    if not path.is_file():
        return []
    rows = []
    with path.open() as f:
        for row in csv.DictReader(f):
            if row.get("train/ent_coef"):
                rows.append((int(float(row["time/total_timesteps"])), float(row["train/ent_coef"])))
    return rows


def operator_of(row: str, result: dict) -> int | str | None:
    """The corrective operator's version that trained a run of ``row`` (``result``: its result or checkpoint
    state); ``None`` for a row without interventions."""
    return run_operator_version(get_row(row).interventions, result.get("inputs"))


def records_for(row: str, profile: str, root: Path) -> list[dict]:
    records = []
    base = Path(root) / profile / row
    for folder in sorted(base.glob("s*")):
        seed = int(folder.name[1:])
        history, result = load_history(folder)
        alpha = temperature(folder)
        for h in history:
            logged = [a for step, a in alpha if step <= h["env_steps"]]
            records.append({
                "row": row, "profile": profile, "seed": seed, "env_id": result.get("env_id"),
                "finished": "curve" in result, "env_steps": h["env_steps"], "intervention_rate": h["intervention_rate"],
                "eval_success_rate": h["success_rate"], "train_success_rate": h.get("train_success_rate"),
                "cycle_time_s": h["cycle_time_s"], "ent_coef": logged[-1] if logged else None,
                "train_git_revs": result.get("train_git_revs"), "operator": operator_of(row, result),
            })
    return records


def plot(records: list[dict], path: Path) -> Path:
    from share_rl.harness.figures import save_figure  # first: it selects the Agg backend

    import matplotlib.pyplot as plt

    fig, (ax, ax2) = plt.subplots(1, 2, figsize=(12, 4))
    for seed in sorted({r["seed"] for r in records}):
        rs = [r for r in records if r["seed"] == seed]
        steps = [r["env_steps"] for r in rs]
        line, = ax.plot(steps, [r["intervention_rate"] for r in rs], "-o", ms=3, label=f"intervention rate s{seed}")
        ax.plot(steps, [r["eval_success_rate"] for r in rs], "--", color=line.get_color(), lw=1,
                label=f"eval success (deterministic) s{seed}")
        ax.plot(steps, [r["train_success_rate"] for r in rs], ":", color=line.get_color(), lw=1.5,
                label=f"training success (stochastic, corrected) s{seed}")
        ax2.plot(steps, [r["ent_coef"] for r in rs], "-o", ms=3, color=line.get_color(), label=f"s{seed}")
    ax.set_xlabel("env steps")
    ax.set_ylabel("fraction")
    ax.set_ylim(-0.02, 1.02)
    ax.set_title(f"{records[0]['row']}: operator's share of training steps")
    ax.legend(fontsize=7)
    ax2.set_xlabel("env steps")
    ax2.set_ylabel("entropy coefficient (temperature)")
    ax2.set_title("temperature of the training policy")
    ax2.legend(fontsize=7)
    fig.tight_layout()
    return save_figure(fig, path)


def plot_comparison(records: list[dict], rows: list[str], path: Path) -> Path:
    """The intervention rate and the deterministic evaluations' success of ``rows`` against env steps, one
    colour per row: each seed thin, the mean over seeds thick.

    :raises ValueError: a row has no records.
    """
    from share_rl.harness.figures import save_figure  # first: it selects the Agg backend

    import matplotlib.pyplot as plt

    missing = [row for row in rows if not any(r["row"] == row for r in records)]
    if missing:
        raise ValueError(f"no stored interventions records for {missing}: collect them first with "
                         f"`python -m benchmarks.interventions --row {missing[0]}`")
    fig, (ax, ax2) = plt.subplots(1, 2, figsize=(12, 4))
    for row in rows:
        rs = [r for r in records if r["row"] == row]
        seeds = sorted({r["seed"] for r in rs})
        color = None
        for key, axis in (("intervention_rate", ax), ("eval_success_rate", ax2)):
            for seed in seeds:
                mine = sorted((r for r in rs if r["seed"] == seed), key=lambda r: r["env_steps"])
                line, = axis.plot([r["env_steps"] for r in mine], [r[key] for r in mine], "-", lw=0.8, alpha=0.5,
                                  color=color)
                color = line.get_color()
            steps = sorted({r["env_steps"] for r in rs})
            means = [sum(r[key] for r in rs if r["env_steps"] == x) / sum(1 for r in rs if r["env_steps"] == x)
                     for x in steps]
            axis.plot(steps, means, "-o", ms=3, lw=2, color=color, label=f"{row} (mean of {len(seeds)} seeds)")
    for axis, label, title in ((ax, "share of training steps the operator drove", "intervention rate"),
                               (ax2, "success rate", "deterministic evaluations (no interventions)")):
        axis.set_xlabel("env steps")
        axis.set_ylabel(label)
        axis.set_ylim(-0.02, 1.02)
        axis.set_title(title)
        axis.legend(fontsize=7)
    fig.tight_layout()
    return save_figure(fig, path)


def compare(rows: list[str], profile: str, results_dir: Path = RESULTS_DIR) -> Path:
    """:func:`plot_comparison` of the stored records of ``rows`` on ``profile``, the newest env version and
    corrective operator only, to ``interventions_compare.png``."""
    from share_rl.results import stored_records
    from share_rl_algos.baselines import env_id
    from share_rl_envs.hil.operators import CORRECTIVE_OPERATOR_VERSION

    newest = env_id("SHaRe-RL")
    records = [r for r in stored_records(Path(results_dir) / "interventions.json")
               if r["row"] in rows and r["profile"] == profile and r.get("env_id") == newest
               and r.get("operator") == CORRECTIVE_OPERATOR_VERSION]
    return plot_comparison(records, rows, Path(results_dir) / "interventions_compare.png")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--row", default="SHaRe-RL")
    parser.add_argument("--profile", default="paper")
    parser.add_argument("--run-root", type=Path, default=RUN_ROOT)
    parser.add_argument("--compare", nargs="+", metavar="ROW", default=None,
                        help="only draw the stored curves of these rows on one figure")
    args = parser.parse_args()
    if args.compare:
        try:
            print("wrote", compare(args.compare, args.profile))
        except ValueError as exc:
            parser.error(str(exc))
        return
    records = records_for(args.row, args.profile, args.run_root)
    if not records:
        raise SystemExit(f"no {args.row} runs with evaluations under "
                         f"{run_dir(args.row, 0, args.profile, args.run_root).parent}")
    rates = {}
    for seed in sorted({r["seed"] for r in records}):
        rs = [r["intervention_rate"] for r in records if r["seed"] == seed]
        rates[seed] = (rs[0], rs[-1])
        print(f"s{seed}: intervention rate {rs[0]:.2f} -> {rs[-1]:.2f} over {len(rs)} windows", flush=True)
    # falls: the mean of the second half of the windows is below the first half's (robust to one window)
    falls = {}
    for seed in rates:
        rs = [r["intervention_rate"] for r in records if r["seed"] == seed]
        half = len(rs) // 2
        falls[str(seed)] = bool(half and sum(rs[half:]) / len(rs[half:]) < sum(rs[:half]) / half)
    for r in records:
        r["falls"] = falls[str(r["seed"])]
    # runs of the row on another env version or under another operator stay (the curves before and after)
    kinds = {(r["env_id"], r["operator"]) for r in records}
    merge_results("interventions", records,
                  lambda r: r["row"] == args.row and r["profile"] == args.profile
                  and (r.get("env_id"), r.get("operator", operator_of(r["row"], {}))) in kinds)
    figure = plot(records, RESULTS_DIR / f"interventions_{args.row}.png")
    print("wrote", RESULTS_DIR / "interventions.json", "and", figure)


if __name__ == "__main__":
    main()
