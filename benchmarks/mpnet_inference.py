"""MP-Net inference end to end: SHaRe-RL trained on a net inferred from demonstrations, next to the hand-written net.

For HanDD (the connector the harness trains on): 20 demonstrations of the 6-DoF env by the SpaceMouse person model
(``share_rl_envs.primitives.inference.SpaceMousePerson``, reset seeds 0..), an MP-Net inferred from
them (``infer_net``; the YAML lands in the run root and a copy in the results folder), then the
SHaRe-RL row (its Table-1 settings) trained on that net (``share-rl train SHaRe-RL --net``) and on
the hand-written net, on the same seeds and profile. The default profile, ``speed``, is the paper
profile's 20k env steps, evaluated every 500 steps (10 deterministic rollouts without
interventions) and stopped at the first evaluation at >= 95 %; the final 20 rollouts score the run.
Runs are resumable (rerun to continue; ``--collect`` only collects).

Records (``mpnet_inference.json``): connector, seed, net (``inferred`` | ``hand-written``),
net_name, net_summary (one line), net_fingerprint, success_rate, cycle_time_s (the paper's: to the
learned primitive's success condition, which the inferred net reaches at the slot mouth and the
hand-written one 4 mm above the seat), full_cycle_time_s (to the end of the rollout, latch and hold
included), env_steps_to_95, env_steps, wall_time_s, the curve and the commits trained from. Target
(the inferred net): success >= 90 %. Figure: ``mpnet_inference.png``.

    python -m benchmarks.mpnet_inference [--connectors handd] [--seeds 0 1] [--jobs 2]
"""

from __future__ import annotations

import json
from pathlib import Path

from share_rl.harness.table1 import exit_if_failed, experiment_parser, run_all
from share_rl.harness.train import net_fingerprint, run_dir
from share_rl.results import RESULTS_DIR, merge_results
from share_rl_envs.primitives import MPNet
from share_rl_envs.registration import env_id

ROW = "SHaRe-RL"
RUN_ROOT = Path("runs") / "mpnet_inference"
NETS = ("inferred", "hand-written")
TARGET_SUCCESS = 0.9
DEMOS, DEMO_SEED = 20, 0


def net_path(connector: str, root: Path = RUN_ROOT) -> Path:
    return Path(root) / f"{connector}_inferred.yaml"


def infer(connector: str, root: Path = RUN_ROOT, results_dir: Path = RESULTS_DIR) -> Path:
    """The connector's inferred net (made once: demos by the person model, then ``infer_net``)."""
    from share_rl_envs.primitives.inference import infer_net, record_demos

    path = net_path(connector, root)
    if not path.is_file():
        demos = record_demos(env_id(connector, "6DoF"), DEMOS, "person", seed=DEMO_SEED)
        result = infer_net(demos, name=f"{connector}_inferred",
                           source=f"{DEMOS} SpaceMousePerson demos of {env_id(connector, '6DoF')}, seeds {DEMO_SEED}..")
        result.write(path)
        path.with_suffix(".summary.txt").write_text(result.summary + "\n")
    shipped = Path(results_dir) / f"mpnet_inference_{connector}.yaml"
    if not shipped.is_file() or shipped.read_text() != path.read_text():
        shipped.write_text(path.read_text())  # the net the runs trained on, with its comments
    print(f"{connector}: {path.with_suffix('.summary.txt').read_text().strip()}", flush=True)
    return path


def outline(net: MPNet) -> str:
    """One line of any net: its primitives in order, the learned one with its axes."""
    parts = []
    for name, p in net.primitives.items():
        if name == net.reset or name in net.terminal:
            continue
        parts.append(f"{name}[learn {','.join(p.action.axes)}]" if p.action is not None else name)
    return f"{net.name}: " + " -> ".join(parts)


def collect(connectors: list[str], seeds: list[int], profile: str, root: Path) -> list[dict]:
    from share_rl_envs.tasks.handd_net import handd_net

    records = []
    for connector in connectors:
        inferred = MPNet.load(net_path(connector, root))
        summary = net_path(connector, root).with_suffix(".summary.txt").read_text().strip()
        for which, net in (("inferred", inferred), ("hand-written", None)):
            for seed in seeds:
                folder = run_dir(ROW, seed, profile, Path(root) / connector, net)
                if not (folder / "result.json").is_file():
                    continue
                r = json.loads((folder / "result.json").read_text())
                shown = net or handd_net()
                records.append({
                    "connector": connector, "seed": seed, "net": which, "net_name": shown.name,
                    "net_summary": summary if net is not None else outline(shown),
                    "net_fingerprint": r["net"]["fingerprint"] if net is not None else net_fingerprint(shown),
                    "row": ROW, "profile": profile,
                    "env_id": r["env_id"], "success_rate": r["success_rate"], "cycle_time_s": r["cycle_time_s"],
                    "full_cycle_time_s": r.get("full_cycle_time_s"), "env_steps_to_95": r.get("steps_to_95"),
                    "env_steps": r["env_steps"], "wall_time_s": r["wall_time_s"], "jobs": r.get("jobs"),
                    "threads": r.get("threads"), "train_git_revs": r["train_git_revs"],
                    "meets_target": which != "inferred" or r["success_rate"] >= TARGET_SUCCESS,
                    "curve": [{k: h.get(k) for k in ("env_steps", "success_rate", "cycle_time_s", "wall_time_s",
                                                     "intervention_rate")} for h in r["curve"]],
                })
    return records


def plot(records: list[dict], path: Path) -> Path:
    from share_rl.harness.figures import save_figure  # first: it selects the Agg backend

    import matplotlib.pyplot as plt

    connectors = sorted({r["connector"] for r in records})
    fig, axes = plt.subplots(1, len(connectors), figsize=(7 * len(connectors), 4), squeeze=False)
    for ax, connector in zip(axes[0], connectors):
        for r in (r for r in records if r["connector"] == connector):
            style = "-o" if r["net"] == "inferred" else "--s"
            ax.plot([h["env_steps"] for h in r["curve"]], [h["success_rate"] for h in r["curve"]], style, ms=3,
                    label=f"{r['net']} net, s{r['seed']} (final {100 * r['success_rate']:.0f} %)")
        ax.axhline(TARGET_SUCCESS, color="k", lw=0.6, ls=":")
        ax.set_xlabel("env steps")
        ax.set_ylabel("eval success rate")
        ax.set_title(f"SHaRe-RL on {connector}: inferred vs hand-written MP-Net")
        ax.legend(fontsize=7)
    fig.tight_layout()
    return save_figure(fig, path)


def main(argv: list[str] | None = None) -> None:
    parser = experiment_parser(__doc__, "speed", RUN_ROOT)
    # the harness trains on HanDD (Table 1's connector); the other connectors' nets are checked by
    # tests/primitives/test_inference.py
    parser.add_argument("--connectors", nargs="+", default=["handd"], choices=["handd"])
    parser.add_argument("--nets", nargs="+", default=list(NETS), choices=NETS)
    args = parser.parse_args(argv)
    failed: list[str] = []
    for connector in args.connectors:
        path = infer(connector, args.run_root, args.results_dir)
        if args.collect:
            continue
        for which in args.nets:
            failed += run_all([ROW], args.seeds, args.profile, args.jobs, args.run_root / connector,
                              net_path=path if which == "inferred" else None)
    records = collect(args.connectors, args.seeds, args.profile, args.run_root)
    if not records:
        parser.error(f"no finished runs under {args.run_root}; run without --collect first")
    stored = merge_results("mpnet_inference", records, lambda r: (r.get("profile"), r.get("connector"), r["seed"]) in
                           {(args.profile, c, s) for c in args.connectors for s in args.seeds}, args.results_dir)
    plot([r for r in stored if r["profile"] == args.profile], args.results_dir / "mpnet_inference.png")
    for r in records:
        print(f"{r['connector']} {r['net']:>12} s{r['seed']}: {100 * r['success_rate']:.0f} %, cycle "
              f"{r['cycle_time_s']:.2f} s, 95 % at {r['env_steps_to_95']} env steps", flush=True)
    exit_if_failed("mpnet_inference", failed)


if __name__ == "__main__":
    main()
