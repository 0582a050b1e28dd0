"""Interventions fading: SHaRe-RL's training intervention rate against env steps, on the newest env.

Reads the SHaRe-RL runs of one profile (``runs/table1/<profile>/SHaRe-RL/s<seed>/``, trained with
``share-rl train SHaRe-RL --seed S --profile paper``) and records, per seed and evaluation window, the
fraction of training steps the corrective operator drove since the last evaluation next to the
deterministic evaluation's success rate. A run still training contributes the windows its checkpoint
history holds (``result.json`` once it is done). Writes ``interventions.json`` and ``interventions.png``.

    python -m benchmarks.interventions --profile paper [--run-root runs/table1]
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path


from share_rl.harness.train import RUN_ROOT, run_dir
from share_rl.results import write_results

ROW = "SHaRe-RL"


def load_history(folder: Path) -> tuple[list[dict], dict]:
    """The evaluation history of a run: from ``result.json`` when finished, else from its checkpoint."""
    result = folder / "result.json"
    if result.is_file():
        record = json.loads(result.read_text())
        return record.get("curve", []), record
    state = folder / "state.json"
    if state.is_file():
        saved = json.loads(state.read_text())
        return saved.get("history", []), {"train_git_revs": saved.get("git_revs")}
    return [], {}


def records_for(profile: str, root: Path) -> list[dict]:
    records = []
    base = Path(root) / profile / ROW
    for folder in sorted(base.glob("s*")):
        seed = int(folder.name[1:])
        history, result = load_history(folder)
        for h in history:
            records.append({
                "row": ROW, "profile": profile, "seed": seed, "env_id": result.get("env_id"),
                "finished": "curve" in result, "env_steps": h["env_steps"], "intervention_rate": h["intervention_rate"],
                "eval_success_rate": h["success_rate"], "train_success_rate": h.get("train_success_rate"),
                "cycle_time_s": h["cycle_time_s"], "train_git_revs": result.get("train_git_revs"),
            })
    return records


def plot(records: list[dict], path: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4))
    for seed in sorted({r["seed"] for r in records}):
        rs = [r for r in records if r["seed"] == seed]
        steps = [r["env_steps"] for r in rs]
        line, = ax.plot(steps, [r["intervention_rate"] for r in rs], "-o", ms=3, label=f"intervention rate s{seed}")
        ax.plot(steps, [r["eval_success_rate"] for r in rs], "--", color=line.get_color(), lw=1,
                label=f"eval success s{seed}")
    ax.set_xlabel("env steps")
    ax.set_ylabel("fraction")
    ax.set_ylim(-0.02, 1.02)
    ax.set_title("SHaRe-RL: operator's share of training steps vs deterministic success")
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--profile", default="paper")
    parser.add_argument("--run-root", type=Path, default=RUN_ROOT)
    args = parser.parse_args()
    records = records_for(args.profile, args.run_root)
    if not records:
        raise SystemExit(f"no {ROW} runs with evaluations under {run_dir(ROW, 0, args.profile, args.run_root).parent}")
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
    path = write_results("interventions", records, profile=args.profile, falls=falls)
    plot(records, path.with_suffix(".png"))
    print("wrote", path, "and", path.with_suffix(".png"))


if __name__ == "__main__":
    main()
