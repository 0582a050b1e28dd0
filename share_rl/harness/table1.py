"""Reproduce the paper's Table 1 and figures in simulation: run every row x seed, then collect.

    share-rl table1 --profile quick            # all 10 rows x 2 seeds, ~40 min on 2 cores
    share-rl table1 --profile paper            # the full budget (resumable: rerun to continue)
    share-rl table1 --profile quick --collect  # only rebuild tables/figures from finished runs

Each (row, seed) runs as its own ``python -m share_rl.harness.train ... --resume`` process (log in
its run folder, ``train.log``); ``--jobs`` of them at a time share the machine's cores. Finished
runs (``result.json``) are skipped, killed ones continue from their checkpoint. Collecting writes
``table1.json`` (one record per row, seed and profile; the collected runs replace their own earlier
records, every other record is kept),
``table1.md`` (ours next to the paper's), ``generalization.json`` and the figures
``table1_curves_<profile>.png``, ``occupancy_<profile>.png``, ``forces_<profile>.png``,
``generalization_<profile>.png`` into the results folder (:data:`share_rl.results.RESULTS_DIR`); the
``paper-budget`` profile also ``table1_curves_paper-budget_vs_paper.png``, its rows next to the paper profile's
runs of the same rows (:data:`REFERENCE_PROFILES`).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from share_rl.harness.configs import PAPER_TABLE1, PROFILES, ROWS, get_profile, get_row
from share_rl.harness.train import (LEGACY_ENCODER, RUN_ROOT, record_env_version, record_operator_version, run_dir,
                                    run_operator_version)
from share_rl.results import RESULTS_DIR, merge_results, same_runs
from share_rl.stats import bootstrap_ci
from share_rl_envs.hil.operators import UNVERSIONED_OPERATOR
from share_rl_envs.primitives import MPNet

DEFAULT_SEEDS = (0, 1)
#: Profile -> the profile whose runs of the same rows its figures show beside its own (``table1_curves_<a>_vs_<b>.png``).
REFERENCE_PROFILES = {"paper-budget": "paper"}
#: Fields of a run's result.json that go into table1.json (the bulky occupancy and trace stay in runs/).
RECORD_FIELDS = ("row", "seed", "profile", "env_id", "encoder", "success_rate", "cycle_time_s", "cycle_time_success_s",
                 "full_cycle_time_s", "env_steps",
                 "wall_time_s", "final_intervention_rate", "steps_to_95", "wall_time_to_95_s", "peak_rss_mb",
                 "episodes", "threads", "jobs", "train_git_revs", "algorithm", "curve")


# ---------------------------------------------------------------------------- running

def pending(rows: list[str], seeds: list[int], profile: str, root: Path,
            net: MPNet | None = None) -> list[tuple[str, int]]:
    return [(r, s) for r in rows for s in seeds if not (run_dir(r, s, profile, root, net) / "result.json").is_file()]


def run_all(rows: list[str], seeds: list[int], profile: str, jobs: int, root: Path = RUN_ROOT,
            net_path: Path | None = None) -> list[str]:
    """Run every unfinished (row, seed) with ``jobs`` processes at a time; returns failed runs.

    :param net_path: train the rows on this MP-Net (``share-rl train --net``) instead of the hand-written one.
    """
    net = None if net_path is None else MPNet.load(Path(net_path))
    todo = pending(rows, seeds, profile, root, net)
    threads = max(1, (os.cpu_count() or 2) // jobs)
    print(f"table1 [{profile}]: {len(todo)} runs to do, {jobs} at a time, {threads} torch thread(s) each", flush=True)
    running: list[tuple[subprocess.Popen, str, int, float]] = []
    failed: list[str] = []
    env = dict(os.environ, SHARE_RL_TABLE1_JOBS=str(jobs))
    while todo or running:
        while todo and len(running) < jobs:
            row, seed = todo.pop(0)
            folder = run_dir(row, seed, profile, root, net)
            folder.mkdir(parents=True, exist_ok=True)
            cmd = [sys.executable, "-m", "share_rl.harness.train", row, "--seed", str(seed), "--profile", profile,
                   "--resume", "--threads", str(threads), "--run-root", str(Path(root).resolve()),
                   "--no-progress-bar"]
            if net_path is not None:
                cmd += ["--net", str(Path(net_path).resolve())]
            log = open(folder / "train.log", "a")
            running.append((subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT, env=env),
                            row, seed, time.perf_counter()))
            print(f"  started {row} s{seed} (log {folder / 'train.log'})", flush=True)
        time.sleep(2)
        for item in list(running):
            proc, row, seed, start = item
            if proc.poll() is None:
                continue
            running.remove(item)
            status = "done" if proc.returncode == 0 else f"FAILED (exit {proc.returncode})"
            print(f"  {status}: {row} s{seed} in {time.perf_counter() - start:.0f}s", flush=True)
            if proc.returncode:
                failed.append(f"{row} s{seed}")
    return failed


def experiment_parser(doc: str, profile: str, run_root: Path = RUN_ROOT) -> argparse.ArgumentParser:
    """The command line every multi-run experiment shares (runs the missing runs, then collects): ``--seeds``,
    ``--jobs``, ``--profile``, ``--collect``, ``--run-root``, ``--results-dir``."""
    parser = argparse.ArgumentParser(description=doc.split("\n")[0])
    parser.add_argument("--seeds", nargs="+", type=int, default=list(DEFAULT_SEEDS))
    parser.add_argument("--jobs", type=int, default=2, help="runs at a time (each gets cores/jobs torch threads)")
    parser.add_argument("--profile", default=profile, help=f"the budget (default: {profile}; tiny to smoke-test)")
    parser.add_argument("--collect", action="store_true", help="do not train: only collect finished runs")
    parser.add_argument("--run-root", type=Path, default=run_root)
    parser.add_argument("--results-dir", type=Path, default=RESULTS_DIR)
    return parser


def arms_parser(doc: str, arms: list[str], profile: str) -> argparse.ArgumentParser:
    """:func:`experiment_parser` for an experiment that compares SHaRe-RL ``arms`` (``--arms``)."""
    parser = experiment_parser(doc, profile)
    parser.add_argument("--arms", nargs="+", default=arms, choices=arms)
    return parser


def merge_arm_records(name: str, parser: argparse.ArgumentParser, args: argparse.Namespace,
                      records: list[dict]) -> list[dict]:
    """Merge an :func:`arms_parser` experiment's collected ``records`` into ``<results-dir>/<name>.json``,
    replacing the stored records of the same variant, seed and profile (the runs these supersede; others,
    such as an arm's records under the name it had then, stay); returns all stored records after the merge."""
    if not records:
        parser.error(f"no finished runs under {args.run_root / args.profile}; run without --collect first")
    return merge_results(name, records, same_runs(records, ("variant", "seed", "profile")), args.results_dir)


def arm_records(records: list[dict], variant: str) -> list[dict]:
    """An experiment's records of one ``variant``, by seed."""
    return sorted((r for r in records if r["variant"] == variant), key=lambda r: r["seed"])


def exit_if_failed(name: str, failed: list[str]) -> None:
    """Exit 1, naming the runs, when any of an experiment's runs failed (rerun to resume them)."""
    if failed:
        print(f"{name}: {len(failed)} run(s) failed: {failed} (see their train.log; rerun to resume)", file=sys.stderr)
        sys.exit(1)


# ---------------------------------------------------------------------------- collecting

def load_results(profile: str, root: Path = RUN_ROOT) -> list[dict]:
    """The finished runs of a profile, each under the row its folder names (``<root>/<profile>/<row>/s<seed>``:
    a run moved to the variant that now names its settings counts as that variant); runs on another MP-Net
    than the paper's (``--net``) are not Table 1's."""
    found = []
    for path in sorted((Path(root) / profile).glob("*/s*/result.json")):
        record = json.loads(path.read_text())
        if "net" not in record:
            found.append({**record, "row": path.parent.parent.name})
    return found


def summarize(results: list[dict]) -> dict[str, dict]:
    """Row -> mean over seeds of success (%), cycle time, env steps and wall time, and the 95 % bootstrap
    intervals (:func:`share_rl.stats.bootstrap_ci`) of success and cycle time."""
    table = {}
    for row in ROWS:
        runs = [r for r in results if r["row"] == row]
        if not runs:
            continue
        succ = [100 * r["success_rate"] for r in runs]
        cyc = [r["cycle_time_s"] for r in runs]
        cyc_ok = [r["cycle_time_success_s"] for r in runs if r.get("cycle_time_success_s") is not None]
        table[row] = {"seeds": sorted(r["seed"] for r in runs), "success": np.mean(succ), "success_ci": bootstrap_ci(succ),
                      "cycle": np.mean(cyc), "cycle_ci": bootstrap_ci(cyc),
                      "cycle_success": float(np.mean(cyc_ok)) if cyc_ok else None, "env_steps": int(np.mean([r["env_steps"] for r in runs])),
                      "wall_min": np.mean([r["wall_time_s"] for r in runs]) / 60,
                      "rss_mb": max((r.get("peak_rss_mb") or 0) for r in runs),
                      "steps_to_95": [r.get("steps_to_95") for r in runs]}
    return table


def operator_version(record: dict) -> int | str | None:
    """The corrective operator's version that trained a ``table1.json`` record's run (``None``: no
    interventions); records from before the field: :data:`~share_rl_envs.hil.operators.UNVERSIONED_OPERATOR`."""
    if "operator" in record:
        return record["operator"]
    try:
        cfg = get_row(record["row"])  # a Table-1 row or a variant
    except ValueError:
        return None
    return run_operator_version(cfg.trains and cfg.interventions, None)


def operator_label(version: int | str) -> str:
    """``v2``, or ``unversioned (v1 or older)``."""
    return "unversioned (v1 or older)" if version == UNVERSIONED_OPERATOR else f"v{version}"


def env_version(record: dict) -> str:
    """``v1`` for a record of ``ShareRL/...-v1``; records without ``env_id`` predate it and are all v0."""
    return f"v{record_env_version(record)}"


#: What a reader must know about an env version's results.
VERSION_NOTES = {"v0": "v0's success check also accepted a plug pushed down beside the housing (fixed in v1)"}


def checkouts_line(records: list[dict]) -> str:
    """Which commits trained which rows (records before ``train_git_revs`` existed: "not recorded")."""
    rows_by_rev: dict[str, set[str]] = {}
    for r in records:
        for rev in r.get("train_git_revs") or ["not recorded"]:
            short = rev if rev == "not recorded" else rev[:7] + ("+dirty" if rev.endswith("+dirty") else "")
            rows_by_rev.setdefault(short, set()).add(r["row"])
    unrecorded = rows_by_rev.pop("not recorded", None)
    if not rows_by_rev:
        return "Trained from commits: not recorded (these runs predate the records' `train_git_revs`)."
    order = {row: i for i, row in enumerate(ROWS)}
    named = lambda rows: ", ".join(sorted(rows, key=lambda n: order.get(n, len(order))))  # noqa: E731
    parts = [f"`{rev}` {named(rows)}" for rev, rows in rows_by_rev.items()]
    parts += [f"`not recorded` {named(unrecorded)}"] if unrecorded else []
    return "Trained from commits: " + "; ".join(parts) + "."


def markdown(profile: str, table: dict[str, dict], versions: set[str] = frozenset({"v1"}),
             checkouts: str = "", operators: set[int | str] = frozenset()) -> str:
    prof = get_profile(profile)
    tick = lambda b: "✓" if b else "✗"  # noqa: E731
    notes = "".join(f" ({VERSION_NOTES[v]})" for v in sorted(versions) if v in VERSION_NOTES)
    lines = [f"## Profile `{profile}`: {prof.total_steps} env steps per learner, final evaluation "
             f"{prof.final_eval_episodes} deterministic rollouts without interventions, mean over seeds "
             "[95 % bootstrap interval]",
             "",
             f"Envs: {', '.join(sorted(versions))}{notes}."
             + (" **Mixed env versions: rerun the older rows.**" if len(versions) > 1 else ""),
             *(["", f"Corrective operator versions: {', '.join(sorted(map(operator_label, operators)))} "
                    "(share_rl_envs.hil.operators.CORRECTIVE_OPERATOR_VERSIONS)"
                    + (". **Mixed: the rows with interventions were corrected differently.**"
                       if len(operators) > 1 else ".")] if operators else []),
             *(["", checkouts] if checkouts else []),
             "",
             "| Method | Success [%] | Time [s] | Time of successes [s] | Paper success [%] | Paper time [s] | "
             "Structure | Demos | Interventions | Seeds | Env steps | Wall time / run [min] |",
             "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for row, t in table.items():
        cfg = get_row(row)
        paper = PAPER_TABLE1[row]
        learned = cfg.trains
        lines.append(
            f"| {row} | {t['success']:.0f} [{t['success_ci'][0]:.0f}, {t['success_ci'][1]:.0f}] | "
            f"{t['cycle']:.1f} [{t['cycle_ci'][0]:.1f}, {t['cycle_ci'][1]:.1f}] | "
            f"{'-' if t['cycle_success'] is None else format(t['cycle_success'], '.1f')} | {paper[0]:.0f} | {paper[1]:.1f} | {tick(cfg.structured) if learned else '-'} | "
            f"{tick(cfg.demos) if learned else '-'} | {tick(cfg.interventions) if learned else '-'} | "
            f"{','.join(map(str, t['seeds']))} | {t['env_steps']} | {t['wall_min']:.1f} |")
    if "SHaRe-RL" in table:
        t = table["SHaRe-RL"]
        lines += ["", f"SHaRe-RL: env steps to the first evaluation at ≥ 95 % success per seed: "
                      f"{t['steps_to_95']} (None = not reached); peak RSS {t['rss_mb']:.0f} MB."]
    return "\n".join(lines) + "\n"


def table1_record(result: dict) -> dict:
    """A run's ``table1.json`` record: :data:`RECORD_FIELDS`, the version of the corrective operator that
    trained it (``None`` without interventions) and the training intervention rate per evaluation window, ``intervention_curve`` ``[[env_steps, rate], ...]`` (empty for the evaluated-only rows)."""
    return {**{k: result.get(k) for k in RECORD_FIELDS}, "operator": record_operator_version(result),
            "intervention_curve": [[h["env_steps"], h["intervention_rate"]] for h in result.get("curve") or []
                                   if h.get("intervention_rate") is not None]}


def write_table(profile: str, results: list[dict], results_dir: Path = RESULTS_DIR) -> None:
    """Merge the collected runs into ``table1.json`` and ``generalization.json``, replacing the stored records
    of the same row, seed and profile (the runs these supersede; rows not collected keep their records),
    and rewrite ``table1.md`` from everything stored."""
    superseded = same_runs(results, ("row", "seed", "profile"))
    records = merge_results("table1", [table1_record(r) for r in results], superseded, results_dir)
    sections = {}
    for p in PROFILES:
        rs = [r for r in records if r.get("profile") == p]
        if rs:
            sections[p] = markdown(p, summarize(rs), {env_version(r) for r in rs}, checkouts_line(rs),
                                   {v for v in map(operator_version, rs) if v is not None})
    header = ("# Table 1 in simulation\n\nRegenerate with `share-rl table1 --profile <profile> --collect`. "
              "Paper columns: the SHaRe-RL paper's Table 1 (real robot, 3 h budget). Time: cycle time from the "
              "start of the rollout, approach included, until success or the timeout (paper definition). In our "
              "sim a success takes longer than the learned primitive's timeout (~9.4 s: the snap-in runs after "
              "AMP2), so failing rows can show a shorter Time than succeeding ones; \"Time of successes\" "
              "averages successful rollouts only.\n\n")
    (results_dir / "table1.md").write_text(header + "\n".join(sections.values()))

    gen = [g for r in results if r["row"] == "SHaRe-RL" for g in generalization_records(r)]
    merge_results("generalization", gen,
                  lambda r: r.get("source", "table1") == "table1" and superseded({"row": "SHaRe-RL", **r}),
                  results_dir)


def generalization_records(result: dict, source: str = "table1") -> list[dict]:
    """A SHaRe-RL run's ``generalization.json`` records: its final evaluation on HanDD (the connector it
    trained on) and on each unseen connector, zero-shot.

    :param source: what ran it (``table1`` or ``zero_shot``); a collect replaces only its own records.
    """
    from share_rl_envs.registration import env_id

    version = record_env_version(result)
    trained = {"connector": "handd", **{k: result[k] for k in ("success_rate", "cycle_time_s", "episodes")}}
    return [{"env_id": env_id(g["connector"], "AMP", version=version),
             **{k: g.get(k) for k in ("connector", "success_rate", "cycle_time_s", "episodes")},
             "seed": result["seed"], "profile": result["profile"], "row": result["row"], "trained_on": "handd",
             "encoder": result.get("encoder") or (LEGACY_ENCODER if result.get("config", {}).get("vision", True) else None),
             "train_git_revs": result.get("train_git_revs"), "source": source}
            for g in [trained, *result.get("generalization", [])]]


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description="Run and collect the paper's Table 1 (see module docstring)")
    parser.add_argument("--profile", default="quick", help=f"one of {list(PROFILES)}")
    parser.add_argument("--rows", nargs="+", default=list(ROWS), help="subset of rows")
    parser.add_argument("--seeds", nargs="+", type=int, default=list(DEFAULT_SEEDS))
    parser.add_argument("--jobs", type=int, default=2, help="runs at a time (each gets cores/jobs torch threads)")
    parser.add_argument("--collect", action="store_true", help="do not train: only collect finished runs")
    parser.add_argument("--run-root", type=Path, default=RUN_ROOT)
    parser.add_argument("--results-dir", type=Path, default=RESULTS_DIR)
    parser.add_argument("--no-figures", action="store_true")
    args = parser.parse_args(argv)
    try:
        get_profile(args.profile)
        for row in args.rows:
            get_row(row)
    except ValueError as exc:
        parser.error(str(exc))
    if args.jobs < 1:
        parser.error(f"--jobs must be >= 1, got {args.jobs}")
    failed = [] if args.collect else run_all(args.rows, args.seeds, args.profile, args.jobs, args.run_root)
    results = [r for r in load_results(args.profile, args.run_root) if r["row"] in ROWS]  # not the VARIANTS
    if not results:
        parser.error(f"no finished runs under {args.run_root / args.profile}; run without --collect first")
    write_table(args.profile, results, args.results_dir)
    if not args.no_figures:
        from share_rl.harness.figures import make_figures

        reference = REFERENCE_PROFILES.get(args.profile)
        beside = [r for r in load_results(reference, args.run_root) if r["row"] in ROWS] if reference else None
        for path in make_figures(args.profile, results, args.results_dir, beside, reference or "paper"):
            print("wrote", path)
    print("wrote", args.results_dir / "table1.json", args.results_dir / "table1.md")
    exit_if_failed("table1", failed)


if __name__ == "__main__":
    main()
