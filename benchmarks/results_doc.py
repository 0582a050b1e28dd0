"""Write ``docs/results.md`` and the README's headline table from ``benchmarks/results/*.json``.

    python -m benchmarks.results_doc           # rewrite docs/results.md and the README block
    python -m benchmarks.results_doc --check   # exit 1 when either differs from what it would write

Every number in ``docs/results.md`` and between the README's ``<!-- table1:start -->`` and
``<!-- table1:end -->`` markers comes from the committed result files, so the documentation cannot
drift from the data; ``tests/benchmarks/test_results_doc.py`` fails when it does. The output is
deterministic: records are sorted, floats have fixed formats and nothing depends on the clock.

Statistics: "mean [low, high]" is the mean over the seeds of a row with its 95 % percentile-bootstrap
interval (``share_rl.stats``; exact for up to 8 seeds, zero width for one), followed by the per-seed
values in parentheses, in seed order.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Callable, Iterable, Sequence
from pathlib import Path

RESULTS_DIR = Path(__file__).resolve().parent / "results"
REPO = RESULTS_DIR.parents[1]
DOC_PATH = REPO / "docs" / "results.md"
README_PATH = REPO / "README.md"
README_START = "<!-- table1:start -->"
README_END = "<!-- table1:end -->"
#: How docs/results.md links to the result files (relative to docs/).
LINK = "../benchmarks/results/"
PROFILE_ORDER = ("paper", "paper-budget", "quick")


def _paper_table1() -> tuple[dict[str, tuple[float, float]], dict]:
    """The paper's Table 1 (row -> (success %, cycle time s)) and the row configs."""
    from share_rl.harness.configs import PAPER_TABLE1, ROWS

    return dict(PAPER_TABLE1), dict(ROWS)


# ---------------------------------------------------------------------------------------- formatting


def num(value: float | None, digits: int = 1) -> str:
    """A fixed-format number, ``-`` for a missing one."""
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "-"
    return f"{value:.{digits}f}"


def pm(values: Sequence[float | None], scale: float = 1.0, digits: int = 1, per_seed: bool = True) -> str:
    """``mean [low, high] (v0, v1, ...)`` of the non-missing values (the interval: 95 % bootstrap,
    :func:`share_rl.stats.bootstrap_ci`), ``-`` when none."""
    from share_rl.stats import format_mean_ci

    kept = [v * scale for v in values if v is not None]
    if not kept:
        return "-"
    text = format_mean_ci(kept, digits)
    if per_seed and len(values) > 1:
        text += " (" + ", ".join(num(None if v is None else v * scale, digits) for v in values) + ")"
    return text


def mean_of(values: Iterable[float | None], scale: float = 1.0, digits: int = 1) -> str:
    kept = [v * scale for v in values if v is not None]
    return num(sum(kept) / len(kept), digits) if kept else "-"


def listed(values: Iterable, fmt: Callable[[object], str] = str) -> str:
    return ", ".join(fmt(v) for v in values)


def steps_k(value: int | None) -> str:
    return "-" if value is None else f"{value / 1000:g}k"


def mark(flag: bool | None) -> str:
    return "-" if flag is None else ("✓" if flag else "✗")


def md_table(header: Sequence[str], rows: Iterable[Sequence[str]]) -> list[str]:
    lines = ["| " + " | ".join(header) + " |", "| " + " | ".join("---" for _ in header) + " |"]
    lines += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
    return lines + [""]


def changes_text(changes: dict | None) -> str:
    if not changes:
        return "-"
    return ", ".join(f"`{k}={json.dumps(v)}`" for k, v in sorted(changes.items()))


# ---------------------------------------------------------------------------------------- data access


def load(name: str, results_dir: Path = RESULTS_DIR) -> dict:
    path = results_dir / f"{name}.json"
    try:
        return json.loads(path.read_text())
    except FileNotFoundError:
        raise FileNotFoundError(f"{path} is missing; the results doc needs every committed result file "
                                "(restore it with git, or rerun the benchmark that writes it)") from None


def source(name: str, data: dict) -> str:
    return f"Source: [`{name}.json`]({LINK}{name}.json), git_rev `{data.get('git_rev', 'unknown')}`."


def figure(results_dir: Path, filename: str, alt: str) -> list[str]:
    return [f"![{alt}]({LINK}{filename})", ""] if (results_dir / filename).is_file() else []


def profiles_of(records: Iterable[dict], order: Sequence[str] = PROFILE_ORDER) -> list[str]:
    found = {r["profile"] for r in records}
    return [p for p in order if p in found] + sorted(found - set(order))


def budget(records: Iterable[dict]) -> int:
    """A profile's env steps per learner (PPO rounds up to whole rollouts, untrained rows have 0)."""
    return min(r["env_steps"] for r in records if r["env_steps"] > 0)


def by_seed(records: Iterable[dict]) -> list[dict]:
    return sorted(records, key=lambda r: r["seed"])


def group(records: Iterable[dict], key: str) -> dict[str, list[dict]]:
    out: dict[str, list[dict]] = {}
    for r in records:
        out.setdefault(r[key], []).append(r)
    return {k: by_seed(v) for k, v in out.items()}


def env_versions(records: Iterable[dict]) -> str:
    versions = sorted({r["env_id"].rsplit("-", 1)[-1] for r in records if r.get("env_id")})
    return ", ".join(versions) or "not recorded"


#: The first env version whose ``info["cycle_time"]`` is the paper's (to the success condition).
PAPER_CYCLE_TIME_VERSION = 2


def operator_versions(records: Iterable[dict]) -> str:
    """``corrective operator v2, unversioned (v1 or older) (mixed); `` for the records of rows with
    interventions, else ``""``."""
    from share_rl.harness.table1 import operator_label, operator_version

    found = sorted({operator_label(v) for v in map(operator_version, records) if v is not None})
    if not found:
        return ""
    return f"corrective operator {', '.join(found)}{' (mixed)' if len(found) > 1 else ''}; "


def version_of(env_id: str | None) -> int | None:
    """The ``-vN`` number of an env id (``None`` for a missing or unversioned id)."""
    if not env_id or "-v" not in env_id:
        return None
    tail = env_id.rsplit("-v", 1)[-1]
    return int(tail) if tail.isdigit() else None


def old_cycle_time_note(records: Iterable[dict]) -> list[str]:
    """A note when any record ran on envs older than v2, whose ``cycle_time`` counted everything."""
    old = sorted({r["env_id"] for r in records
                  if (version_of(r.get("env_id")) or PAPER_CYCLE_TIME_VERSION) < PAPER_CYCLE_TIME_VERSION})
    if not old:
        return []
    return [f"Measured on {listed(old, lambda i: f'`{i}`')}: before v2 `cycle_time` ran to the episode end, the "
            "scripted snap-in and hold after AMP2 included, so a success took longer than AMP2's timeout and "
            "failing rows can show a shorter Time than succeeding ones.", ""]


def train_revs(records: Iterable[dict]) -> str:
    revs = sorted({rev[:7] for r in records for rev in (r.get("train_git_revs") or [])})
    return ", ".join(f"`{rev}`" for rev in revs) if revs else "not recorded (these runs predate `train_git_revs`)"


# ---------------------------------------------------------------------------------------- Table 1


TABLE1_HEADER = ("Method", "Success [%]", "Time [s]", "Time of successes [s]", "Paper success [%]",
                 "Paper time [s]", "Structure", "Demos", "Interventions", "Env steps", "Env steps to ≥ 95 %",
                 "Wall time / run [min]", "Peak RSS [GiB]")


def _row_order(names: Iterable[str], paper: dict) -> list[str]:
    names = set(names)
    return [n for n in paper if n in names] + sorted(names - set(paper))


def table1_rows(records: list[dict], paper: dict, rows_cfg: dict) -> list[list[str]]:
    out = []
    grouped = group(records, "row")
    for name in _row_order(grouped, paper):
        runs = grouped[name]
        cfg = rows_cfg.get(name)
        trains = cfg is not None and cfg.learner is not None
        p_success, p_time = paper.get(name, (None, None))
        rss = [r["peak_rss_mb"] for r in runs if r.get("peak_rss_mb") is not None]
        out.append([
            name,
            pm([r["success_rate"] for r in runs], 100, 0),
            pm([r["cycle_time_s"] for r in runs], 1, 1, per_seed=False),
            mean_of(r.get("cycle_time_success_s") for r in runs),
            num(p_success, 0),
            num(p_time, 1),
            mark(cfg.structured if trains else None),
            mark(cfg.demos > 0 if trains else None),
            mark(cfg.interventions if trains else None),
            listed(sorted({r["env_steps"] for r in runs})),
            listed((r.get("steps_to_95") for r in runs), steps_k) if trains else "-",
            mean_of((r["wall_time_s"] for r in runs), 1 / 60),
            num(max(rss) / 1024, 2) if rss else "-",
        ])
    return out


def section_table1(results_dir: Path) -> list[str]:
    data = load("table1", results_dir)
    paper, rows_cfg = _paper_table1()
    lines = ["## Table 1", "",
             "Each trained row is evaluated after training on 20 deterministic rollouts without "
             "interventions, on start poses no training episode used. Success: mean over seeds "
             "[95 % bootstrap interval] (per seed in parentheses). Time: cycle time from the start of the rollout (approach included) "
             "until the success condition, or the horizon for a failed rollout, as in the paper (envs v2 "
             "and newer; see the note under a profile run on older envs). \"Time of successes\" averages "
             "successful rollouts only. Paper columns: the SHaRe-RL paper's Table 1 (real robot, 3 h budget). "
             "Env steps to ≥ 95 %: per seed, the first periodic evaluation (10 rollouts) at ≥ 95 % "
             "success (- = never).", "",
             source("table1", data), ""]
    for profile in profiles_of(data["records"]):
        records = [r for r in data["records"] if r["profile"] == profile]
        seeds = sorted({r["seed"] for r in records})
        lines += [f"### Profile `{profile}`", "",
                  f"{budget(records)} env steps per learner; seeds {listed(seeds)}; envs {env_versions(records)}; "
                  f"{operator_versions(records)}trained from commits: {train_revs(records)}.", ""]
        lines += old_cycle_time_note(records)
        lines += md_table(TABLE1_HEADER, table1_rows(records, paper, rows_cfg))
        for filename, alt in ((f"table1_curves_{profile}.png", "learning curves"),
                              (f"table1_curves_{profile}_vs_paper.png", "learning curves beside the paper profile's"),
                              (f"occupancy_{profile}.png", "occupancy of the training steps"),
                              (f"forces_{profile}.png", "contact forces of evaluation rollouts"),
                              (f"generalization_{profile}.png", "zero-shot generalization"),
                              (f"insertion_{profile}.gif", "evaluation rollouts")):
            lines += figure(results_dir, filename, f"{alt} ({profile})")
    return lines


def readme_block(results_dir: Path = RESULTS_DIR) -> str:
    """The README's headline table: the paper-profile Table 1, ours next to the paper's."""
    data = load("table1", results_dir)
    paper, _ = _paper_table1()
    records = [r for r in data["records"] if r["profile"] == "paper"]
    grouped = group(records, "row")
    rows = []
    for name in _row_order(grouped, paper):
        runs = grouped[name]
        p_success, p_time = paper.get(name, (None, None))
        success = pm([r["success_rate"] for r in runs], 100, 0, per_seed=False)
        rows.append([f"**{name}**" if name == "SHaRe-RL" else name, success,
                     pm([r["cycle_time_s"] for r in runs], 1, 1, per_seed=False), num(p_success, 0), num(p_time, 1),
                     env_versions(runs), listed(sorted({r["seed"] for r in runs}))])
    steps = budget(records)
    lines = [README_START,
             "<!-- generated by `python -m benchmarks.results_doc` from benchmarks/results/table1.json; do not edit -->",
             "",
             f"Profile `paper` ({steps} env steps per learner, mean over the seeds [95 % bootstrap interval]; "
             f"[`table1.json`](benchmarks/results/table1.json) at `{data.get('git_rev', 'unknown')[:7]}`):", ""]
    lines += md_table(("Method", "Success [%]", "Time [s]", "Paper success [%]", "Paper time [s]", "Env", "Seeds"),
                      rows)
    if len({env_versions([r]) for r in records}) > 1:
        lines += ["", "The rows ran on different env versions, so their times do not compare across versions: "
                      + " ".join(old_cycle_time_note(records)).strip()]
    lines.append(README_END)
    return "\n".join(lines)


# ---------------------------------------------------------------------------------------- experiments


def section_generalization(results_dir: Path) -> list[str]:
    data = load("generalization", results_dir)
    lines = ["## Zero-shot generalization", "",
             "SHaRe-RL policies trained on the HanDD connector, evaluated without further training on "
             "the unseen `wide` and `twin_key` connectors (20 rollouts per seed). Source `table1`: the "
             "Table-1 runs; `zero_shot`: `python -m benchmarks.zero_shot` (targets: ≥ 80 % on each unseen "
             "connector, HanDD ≥ 95 %). Encoder: the frozen image encoder's weights.", "",
             source("generalization", data), ""]
    order = {"handd": 0, "wide": 1, "twin_key": 2}
    runs: dict[tuple, list[dict]] = {}
    for r in data["records"]:
        key = (r.get("source", "table1"), r["profile"], env_versions([r]), r.get("encoder") or "resnet10_handd.pt")
        runs.setdefault(key, []).append(r)
    for (origin, profile, versions, encoder), records in sorted(runs.items()):
        grouped = group(records, "connector")
        rows = [[f"`{c}`", grouped[c][0]["trained_on"], pm([r["success_rate"] for r in grouped[c]], 100, 0),
                 pm([r["cycle_time_s"] for r in grouped[c]], 1, 1, per_seed=False)]
                for c in sorted(grouped, key=lambda c: (order.get(c, 9), c))]
        lines += [f"Source `{origin}`, profile `{profile}`, envs {versions}, encoder `{encoder}`:", ""]
        lines += md_table(("Connector", "Trained on", "Success [%]", "Time [s]"), rows)
    return lines + figure(results_dir, "zero_shot.png", "zero-shot success on the unseen connectors")


def percent(value: float | None, digits: int = 0) -> str:
    return num(None if value is None else 100 * value, digits)


def section_operators(results_dir: Path) -> list[str]:
    data = load("operators", results_dir)
    rows = [[f"`{r['name']}`" + (" (privileged)" if r.get("privileged") else ""), r["env_id"], f"`{r['limiter']}`",
             r["episodes"], percent(r["success_rate"]), num(r["cycle_time_s"], 2), num(r["cycle_time_all_s"], 2),
             num(r.get("full_cycle_time_s"), 2),
             listed(f"{k} {v}" for k, v in sorted(r["failures"].items())) or "-",
             percent(r["paper_success_rate"]), num(r["paper_cycle_time_s"], 1)]
            for r in data["records"]]
    notes = [f"`{r['name']}`: {r['note']}." for r in data["records"] if r.get("note")]
    return (["## Operators", "",
             "The scripted expert (the Human row), uniform random actions, the privileged oracle and the expert "
             "collecting demos under the adaptive and the reference-error limits. Time: the paper's cycle time, "
             "from the rollout start (approach included) to the success condition, a failure counting the "
             "horizon; Time of successes averages successful rollouts, Time, all every rollout. Full time "
             "(successes) adds what runs after the success condition (the scripted snap-in and hold). The "
             "privileged oracle reads the true plug pose: the sim's floor, never a learned row.", "",
             source("operators", data), ""]
            + old_cycle_time_note(data["records"])
            + md_table(("Operator", "Env", "Limiter", "Episodes", "Success [%]", "Time of successes [s]",
                        "Time, all [s]", "Full time, successes [s]", "Failures", "Paper success [%]",
                        "Paper time [s]"), rows)
            + ([" ".join(notes), ""] if notes else []))


def section_collision(results_dir: Path) -> list[str]:
    data = load("collision_test", results_dir)
    ref = data.get("paper_ur3e", {})
    rows = [[f"`{r['limiter']}`", "on" if r["sensor_noise"] else "off", f"`{r['wrist']}`", num(r["force_lag_tau_s"], 2),
             num(r["steady_state_N"], 2), num(r["settle_time_s"], 3), num(r["mean_error_N"], 4), num(r["std_error_N"], 3),
             num(r.get("peak_N"), 1), num(r.get("peak_contact_N"), 1)]
            for r in data["records"]]
    first = data["records"][0]
    bandwidth = first.get("ft_bandwidth_hz")
    stream = (f"Peak: the largest |F/T reading| on z over the run, every 500 Hz sample of the sensor stream "
              f"({num(bandwidth, 0)} Hz low-pass, noise-free); peak contact: the same for the unfiltered "
              "contact wrench. " if bandwidth else "")
    return (["## Collision test", "",
             f"A {num(first['command_N'], 0)} N command into a rigid stop with F_max {num(first['f_max_N'], 0)} N "
             f"and F* {num(first['f_star_N'], 0)} N. Settle time: from first contact until the 50 ms moving "
             "average stays within F* ± 1 N (- = never settles); errors are of (F - F*) after settling. " + stream +
             f"Paper, real UR3e: settle time {num(ref.get('settle_time_s'), 3)} s, mean error "
             f"{num(ref.get('mean_error_N'), 3)} N, std {num(ref.get('std_error_N'), 2)} N.", "",
             source("collision_test", data), ""]
            + md_table(("Limiter", "Sensor noise", "Wrist", "Force lag τ [s]", "Steady state [N]",
                        "Settle time [s]", "Mean error [N]", "Std error [N]", "Peak [N]", "Peak contact [N]"), rows)
            + figure(results_dir, "collision_test.png", "collision test"))


AXES = ("x", "y", "z", "a", "b", "c")


def axes_text(values: dict | None, axes: Sequence[str], digits: int = 1) -> str:
    """``v_x / v_y / v_z`` of a per-axis dict (``-`` for a missing or infinite value)."""
    values = values or {}
    return " / ".join(num(values.get(a), digits) for a in axes)


def absent(title: str, name: str, command: str) -> list[str]:
    return [f"## {title}", "", f"`{name}.json` is not committed yet; `{command}` writes it.", ""]


def section_force_safety(results_dir: Path) -> list[str]:
    if not (results_dir / "force_safety.json").is_file():
        return absent("Force safety", "force_safety", "python -m benchmarks.force_safety")
    data = load("force_safety", results_dir)
    window = data.get("sustained_window_s") or data["records"][0].get("sustained_window_s", 0.1)
    rows = [[r["env_id"], f"`{r['policy']}`", r.get("grasp", "rigid"), r["steps"], axes_text(r["peak_N"], AXES[:3]),
             axes_text(r["peak_N"], AXES[3:], 2), axes_text(r["sustained_excess_N"], AXES[:3], 2),
             axes_text(r["sustained_excess_N"], AXES[3:], 3), mark(r.get("target_applies")),
             mark(r.get("meets_target")) if r.get("target_applies") else "-", r["sim_unstable"],
             f"`{r['git_rev'][:7]}`" if r.get("git_rev") else "-"]
            for r in sorted(data["records"], key=lambda r: (r.get("grasp", "rigid") != "rigid", r["env_id"], r["policy"]))]
    return (["## Force safety", "",
             "Adversarial soak (`python -m benchmarks.force_safety`): random, saturating and sign-flipping "
             "actions on every env id with its own physics (the ids of the version each record measured), the F/T reading of every 500 Hz sample "
             "during the learned part (AMP2 in the AMP envs, the whole episode in 6-DoF envs) against the active "
             f"limits. Peak: max |reading| per axis. Sustained excess: the largest {num(window, 1)} s mean of "
             "|reading| - active limit per axis (≤ 0: the limit held on average; - = no samples). Target, "
             "during AMP2 under the adaptive limiter (the AMP envs): no sustained excess above 1 N (0.1 Nm) "
             "and no peak above f_max (30 N, 10 Nm); the 6-DoF envs are recorded for comparison. Grasp: every env's "
             "rigid one, or the opt-in compliant one (`--grasp compliant`, docs/physics.md; its reading is the "
             "sensor's behind the springs, the plug's contact force can be larger). Unstable: "
             "episodes whose physics blew up.", "", source("force_safety", data), ""]
            + md_table(("Env", "Policy", "Grasp", "Steps", "Peak x / y / z [N]", "Peak a / b / c [Nm]",
                        "Sustained excess x / y / z [N]", "Sustained excess a / b / c [Nm]", "Target applies",
                        "Meets target", "Unstable episodes", "Measured at"), rows))


def section_sliding_contact(results_dir: Path) -> list[str]:
    if not (results_dir / "sliding_contact.json").is_file():
        return absent("Sliding contact", "sliding_contact", "python -m benchmarks.sliding_contact")
    data = load("sliding_contact", results_dir)
    rows = [[r["motion"], r.get("setting", "-"), num(r["friction"], 1), r["samples"], num(r["contact_mean_N"], 2),
             num(r["contact_peak_N"], 1), num(100 * r["zero_fraction"], 0), num(r.get("landing_interval_ms"), 0),
             num(r["reading_peak_N"], 1)] for r in data["records"]]
    return (["## Sliding contact", "",
             "Where the F/T reading's 2 ms spikes come from (`python -m benchmarks.sliding_contact`): HanDD-AMP's "
             "plug on the housing's top under AMP2's 2 N push, resting, sliding in x or turning in yaw at 30 % "
             "of the top speed, or driven by the scripted expert (its AMP2 steps), per setting: the sliding friction "
             "(the scene's 0.3, then 0.1 and 0) and contact-solver variants at the scene's friction. |F_z| of every "
             "500 Hz sample: the contact's mean and peak, the share of samples without contact (the plug in the "
             "air), the median time between touchdowns and the sensor model's peak reading.", "",
             source("sliding_contact", data), ""]
            + md_table(("Motion", "Setting", "Friction", "Samples", "Mean F_z magnitude [N]", "Peak F_z magnitude [N]",
                        "Samples in the air [%]", "Touchdowns every [ms]", "Peak reading [N]"), rows))


def section_perceived_guide(results_dir: Path) -> list[str]:
    if not (results_dir / "perceived_guide.json").is_file():
        return absent("Perceived-pose guide", "perceived_guide", "python -m benchmarks.perceived_guide")
    data = load("perceived_guide", results_dir)
    axes = ("x_mm", "y_mm", "c_deg")
    rows = [[r["connector"], r["guide"], percent(r["success_rate"]), num(r["cycle_time_s"], 2),
             axes_text(r["readout_mae"], axes, 2), axes_text(r.get("near_slot_readout_mae"), axes, 2),
             axes_text(r.get("near_slot_readout_bias"), axes, 2),
             ", ".join(f"{k} {v}" for k, v in r["failures"].items()) or "-"] for r in data["records"]]
    return (["## Perceived-pose guide", "",
             "A diagnostic of zero-shot transfer, never a learned row (`python -m benchmarks.perceived_guide`): the "
             "proportional AMP guide steered by the plug's pose read from the frozen encoder's features by a "
             "spatial-embedding head fitted on frames of the states AMP2 visits, of HanDD (as a policy trained on "
             "HanDD reads it) or of procedural connectors (never Wide or TwinKey), beside the same guide on the true "
             f"pose (privileged), {data['records'][0]['episodes']} seeded rollouts each, the same seeds for every "
             "guide. Read-out error along the rollouts' steps (perceived minus true pose), over every step and over "
             "the steps within 2 mm of the slot axis.", "", source("perceived_guide", data), ""]
            + md_table(("Connector", "Guide", "Success", "Cycle time of successes [s]",
                        "MAE x / y [mm] / yaw [deg]", "MAE near the slot", "Bias near the slot", "Failures"),
                       rows))


def section_interventions(results_dir: Path) -> list[str]:
    if not (results_dir / "interventions.json").is_file():
        return absent("Interventions over training", "interventions", "python -m benchmarks.interventions")
    data = load("interventions", results_dir)
    rows = []
    windows: dict[tuple, list[dict]] = {}
    from share_rl.harness.table1 import operator_label, operator_version

    for r in data["records"]:
        row = r.get("row", "SHaRe-RL")
        operator = operator_version({"row": row, **r})
        windows.setdefault((row, r.get("profile", "-"), r.get("env_id") or "-",
                            "-" if operator is None else operator_label(operator), r["seed"]), []).append(r)
    for (row, profile, env, operator, seed), runs in sorted(windows.items()):
        runs = sorted(runs, key=lambda r: r["env_steps"])
        first, last = runs[0], runs[-1]
        rows.append([row, profile, seed, env, operator, mark(first.get("finished")), len(runs),
                     f"{steps_k(first['env_steps'])} – {steps_k(last['env_steps'])}",
                     num(first["intervention_rate"], 2), num(last["intervention_rate"], 2), mark(first.get("falls")),
                     percent(first["eval_success_rate"]), percent(last["eval_success_rate"]),
                     num(last.get("ent_coef"), 3)])
    figures = figure(results_dir, "interventions_compare.png",
                     "intervention rate and evaluations of the rows compared (python -m benchmarks.interventions "
                     "--compare ...)")
    for row in sorted({r.get("row", "SHaRe-RL") for r in data["records"]}):
        figures += figure(results_dir, f"interventions_{row}.png", f"{row}: intervention rate over training")
    return (["## Interventions over training", "",
             "Training intervention rate per evaluation window: the fraction of training steps the corrective "
             "operator drove since the previous evaluation, next to that evaluation's deterministic success "
             "and the temperature at the window's end. Falls: the second half of the windows averages below "
             "the first half. The figure shows each row's latest collected runs.", "", source("interventions", data), ""]
            + md_table(("Row", "Profile", "Seed", "Env", "Operator", "Finished", "Windows", "Env steps", "First rate",
                        "Last rate", "Falls", "First eval success [%]", "Last eval success [%]",
                        "Last temperature"), rows)
            + figures)


def section_demo_actions(results_dir: Path) -> list[str]:
    title = "What the demonstrations ask the BC term to clone"
    if not (results_dir / "demo_actions.json").is_file():
        return absent(title, "demo_actions", "python -m benchmarks.demo_actions")
    data = load("demo_actions", results_dir)
    rows = [[r["env_id"], r["axis"], r["transitions"], percent(r["zero_share"]), percent(r["full_share"]),
             num(r["mean_abs"], 2), num(r["median_abs_when_moving"], 2)]
            for r in sorted(data["records"], key=lambda r: (r["env_id"], r["axis"]))]
    return (["## " + title, "",
             "Per learned axis, the scripted expert's demo actions (normalised to [-1, 1]): the share exactly 0, "
             "the share at full speed (|a| >= 0.999), the mean |a| and the median |a| of the steps that move the "
             "axis. One axis at a time, as a SpaceMouse user moves, makes each axis a mix of 0 and full speed.",
             "", source("demo_actions", data), ""]
            + md_table(("Env", "Axis", "Transitions", "Zero [%]", "Full speed [%]", "Mean abs.",
                        "Median abs. when moving"), rows))


def section_intervention_triggers(results_dir: Path) -> list[str]:
    from share_rl.harness.table1 import operator_label

    title = "What triggers the corrections of a trained policy"
    if not (results_dir / "intervention_triggers.json").is_file():
        return absent(title, "intervention_triggers", "python -m benchmarks.intervention_triggers")
    data = load("intervention_triggers", results_dir)
    rows = []
    order = lambda r: (r["row"], str(r.get("trained_with_operator")), r["seed"], -r["operator"],  # noqa: E731
                       r["mode"] != "stochastic")
    for r in sorted(data["records"], key=order):
        spread = (r.get("policy_spread") or {}).get("x") or {}
        trained = r.get("trained_with_operator")
        rows.append([r["row"], r["seed"], "-" if trained is None else operator_label(trained), f"v{r['operator']}",
                     r["mode"],
                     num(r["intervention_rate"], 2), num(r["corrections_per_episode"], 2),
                     ", ".join(f"{t} {n}" for t, n in r["triggers"].items() if n) or "-",
                     ", ".join(f"{k} {n}" for k, n in r["endings"].items()),
                     ", ".join(f"{k} {n}" for k, n in r["phases"].items()),
                     percent(spread.get("wide_share")), num(spread.get("median_abs_mean_when_wide"), 1),
                     percent(spread.get("wrong_sign_probability_when_wide")),
                     percent(r["success_rate"]), num(r.get("training_intervention_rate"), 2)])
    return (["## " + title, "",
             "The final policy of each finished run of a SHaRe-RL row or variant drives training episodes (its training env, the "
             "corrective operator) with actions sampled as in training (stochastic) or its deterministic "
             "action, under the newest operator and, with sampled actions, the older one. Rate: the share of "
             "steps the operator drove. Phase: where the plug was when a correction started (above the slot, "
             "or 0.5 mm or more into it). x spread: over the steps the policy drove, the share whose "
             "pre-squash Gaussian on x has a standard deviation above 1, the absolute value of its mean there (median), "
             "and the chance a sample has the wrong sign there. Last training rate: the run's last training "
             "window.", "", source("intervention_triggers", data), ""]
            + md_table(("Row", "Seed", "Trained under", "Operator", "Actions", "Rate", "Corrections / episode",
                        "Triggers", "Endings", "Phase", "x: std > 1 [%]", "x: abs. mean there",
                        "x: wrong sign there [%]", "Success [%]", "Last training rate"), rows))


def section_throughput(results_dir: Path) -> list[str]:
    lines = ["## Throughput", "",
             "Measured on the machine named in each file (`machine`: CPU, cores); compare numbers only "
             "within one file.", ""]
    env = load("env_throughput", results_dir)
    lines += ["### Environments", "",
              "RL steps/s with random actions, resets included; ratio vs bare = wall time per RL step over "
              "the bare physics (50 `mj_step` per control step) + one render with vision. Several envs: "
              "`AsyncVectorEnv` workers.", "", source("env_throughput", env), ""]
    lines += md_table(("Env", "Vision", "Envs", "Steps/s", "Ratio vs bare", "Reset [ms]"),
                      [[r["env_id"], "on" if r["vision"] else "off", r["n_envs"], num(r["steps_per_s"], 0),
                        num(r.get("ratio_vs_bare"), 2), num(r.get("reset_ms"), 0)] for r in env["records"]])
    if any("reset_ms" in r for r in env["records"]):
        lines += ["Reset: one seeded `reset` on its own (the AMP env's scripted MP6 retract and MP1 approach).", ""]
    phys = load("physics_throughput", results_dir)
    lines += ["### Physics", "",
              "One 10 Hz control step of `InsertionSim` (50 physics steps at 500 Hz, limiter at 100 Hz) "
              "against 50 bare `mj_step` calls (+ one 128 × 128 render) from the same states."
              + (" Single core." if phys.get("single_core") else ""), "", source("physics_throughput", phys), ""]
    lines += md_table(("Scenario", "Render", "Steps/s", "Bare steps/s", "Ratio vs bare"),
                      [[r["scenario"], "on" if r["render"] else "off", num(r["steps_per_s"], 0),
                        num(r["bare_steps_per_s"], 0), num(r["ratio_vs_bare"], 2)] for r in phys["records"]])
    learner = load("learner_throughput", results_dir)
    spaces = next((r["observation_space"] for r in learner["records"] if r.get("observation_space")), None)
    space = (", observations " + ", ".join(f"`{k}` {tuple(v)}" for k, v in spaces.items())) if spaces else \
        " (the HanDD-AMP no-vision state)"
    lines += ["### Learner", "",
              f"Cost of a gradient step, batch 256, 2 × 256 SiLU networks{space}; RLPD timed as `learn` runs "
              "it (`train(gradient_steps=UTD)`, actor and temperature once per call) over its UTD.", "",
              source("learner_throughput", learner), ""]
    lines += md_table(("Algorithm", "Critics", "UTD", "Torch threads", "ms per gradient step", "Cost vs SAC",
                       "Target"),
                      [[r["algo"], r["n_critics"], r.get("utd", "-"), r["torch_threads"],
                        num(r["ms_per_grad_step"] if "ms_per_grad_step" in r else 1e3 / r["grad_steps_per_s"], 1), num(r["cost_vs_sac"], 2),
                        f"≤ {r['target_cost_vs_sac']}" if r.get("target_cost_vs_sac") else "-"]
                       for r in learner["records"]])
    dist = load("distributed_throughput", results_dir)
    lines += ["### Distributed (Ray)", "",
              f"Env `{dist.get('env_id')}`, vision {'on' if dist.get('vision') else 'off'}. Phase `collect`: no "
              "gradient steps; `train`: the learner trains while collecting. Transport: cost per transition of "
              "the Ray round trip over the same actor stepped in-process.", "", source("distributed_throughput", dist), ""]
    lines += md_table(("Mode", "Phase", "Actors", "Updates", "Chunk steps", "Env steps/s", "Learner updates/s",
                       "Transport [µs/transition]"),
                      [[r["mode"], r["phase"], r["n_actors"], r.get("updates") or "-", r.get("chunk_steps") or "-",
                        num(r.get("env_steps_per_s"), 0), num(r.get("learner_updates_per_s"), 1),
                        num(r.get("transport_us_per_transition"), 0)] for r in dist["records"]])
    if dist.get("note"):
        lines += [f"Note recorded with the run: {dist['note']}", ""]
    return lines


def section_learning_speed(results_dir: Path) -> list[str]:
    if not (results_dir / "learning_speed.json").is_file():
        return absent("Learning speed", "learning_speed", "python -m benchmarks.learning_speed")
    data = load("learning_speed", results_dir)
    target = data.get("target_wall_s_to_95")
    lines = ["## Learning speed", "",
             "SHaRe-RL with the Table-1 row's settings of the record's commit until the first evaluation (10 "
             "rollouts) at ≥ 95 %, one "
             "run alone on the machine per seed (`speed` profile: evaluated every 500 env steps, at most 20k). "
             "Wall time: the harness's run clock (training and evaluations), from the first env step"
             + (f"; target ≤ {target:.0f} s." if target else "."), "", source("learning_speed", data), ""]
    lines += md_table(("Seed", "Env", "Temperature", "Threads", "Eval worker", "Env steps to 95 %", "Wall to 95 % [s]",
                       "s per 1000 steps", "Probe [ms / gradient step]", "Final success [%]",
                       "Earlier run: steps to 95 %", "Target met"),
                      [[r["seed"], r.get("env_id"), temperature_text(r.get("algorithm")), r["threads"],
                        mark(r.get("eval_worker", False)),
                        r.get("env_steps_to_95") or "not reached",
                        num(r.get("wall_s_to_95"), 0), num(r.get("wall_s_per_1000_steps"), 0),
                        num(r.get("probe_ms_per_grad_step"), 1), percent(r.get("final_success_rate")),
                        ((r.get("before") or {}).get("steps_to_95") or "not reached") if r.get("before") else "-",
                        mark(r.get("meets_target"))] for r in by_seed(data["records"])])
    kinds = sorted({(r.get("before") or {}).get("kind", "earlier paper-profile run")
                    for r in data["records"] if r.get("before")})
    lines += ["Earlier run: the record's `before` (" + "; ".join(kinds or ["none"]) + "), the same seed, its env "
              "id and commits there. A paper-profile run is evaluated every 2000 env steps, a learning-speed run "
              "every 500. Probe: one gradient step of the row's learner on random data, timed just before the seed "
              "trained, a gauge of the machine's speed at the time. Temperature: not recorded before the "
              "records' `algorithm`.", ""]
    return lines + figure(results_dir, "learning_speed.png", "SHaRe-RL success per env step, now and before")


def temperature_text(algorithm: dict | None) -> str:
    """A record's temperature setting: ``auto_0.01 ≤ 0.2`` (learned, capped), ``0.01`` (fixed), ``-`` (not recorded)."""
    if not algorithm or "ent_coef" not in algorithm:
        return "-"
    cap = algorithm.get("ent_coef_max")
    return f"`{algorithm['ent_coef']}`" + ("" if cap is None else f" ≤ {cap:g}")


def section_encoder_probe(results_dir: Path) -> list[str]:
    data = load("encoder_probe", results_dir)
    rows = [[f"`{r['weights']}`", r["pretrain"]["objective"], r["pretrain"].get("data", "variants"),
             listed(r["pretrain"].get("held_out") or ["-"]), r.get("view", "full"), _fitted_on(r),
             r.get("test_connector", "handd"),
             num(r["x_mae_mm"], 3), num(r["y_mae_mm"], 3), num(r["c_mae_deg"], 3),
             " / ".join(num(r.get(k), 2) for k in ("x_bias_mm", "y_bias_mm", "c_bias_deg")),
             num(100 * r["c_within_tolerance"], 1), f"`{r['git_rev'][:7]}`" if r.get("git_rev") else "-"]
            for r in sorted(data["records"], key=lambda r: r.get("train_connector", "handd") != "handd")]
    first = next((r for r in data["records"] if r.get("train_connector", "handd") == "handd"), data["records"][0])
    return (["## Encoder probe", "",
             "How well a fresh spatial-embedding head reads the plug's near-slot pose from frozen encoder "
             f"features: fitted on {first['train_images']} HanDD frames (as the policy learns, on HanDD alone), "
             "scored on held-out HanDD frames and, zero-shot, on the test connectors (`python -m "
             "benchmarks.encoder_probe`). Rows fitted on procedural connectors (`--train-connector procedural`, "
             "the encoder's pretraining distribution, never Wide or TwinKey) ask whether the features hold a pose "
             "read-out that is the same on every connector. Bias: the mean error, where a policy reading these "
             "features would park the plug. Yaw within tolerance: |yaw error| below the slot's ~0.7 deg yaw "
             "tolerance. Held out: connectors the encoder's pretraining never drew.", "",
             source("encoder_probe", data), ""]
            + md_table(("Weights", "Pretraining", "Data", "Held out", "View", "Read-out fitted on", "Test connector",
                        "x MAE [mm]",
                        "y MAE [mm]", "yaw MAE [deg]", "bias x / y [mm] / yaw [deg]", "yaw within tolerance [%]",
                        "Measured at"), rows))


def _fitted_on(record: dict) -> str:
    """What an encoder-probe read-out was fitted on: HanDD, or procedural connectors (how many)."""
    if record.get("train_connector", "handd") == "handd":
        return "HanDD"
    return f"{record.get('train_connectors', '?')} procedural connectors"


def section_encoder_throughput(results_dir: Path) -> list[str]:
    title = "Encoder throughput"
    if not (results_dir / "encoder_throughput.json").is_file():
        return absent(title, "encoder_throughput", "OMP_NUM_THREADS=1 python -m benchmarks.encoder_throughput")
    data = load("encoder_throughput", results_dir)
    rows = [[r["encoder"], r["norm"], f"`{r['stem']}`", mark(r["fused"]), r["weights"], r["threads"], r["batch"],
             num(r["ms_per_frame"], 2), num(r.get("ms_per_frame_min"), 2), num(r["gflop_per_frame"], 3),
             r["params"], mark(r.get("meets_target"))]
            for r in sorted(data["records"], key=lambda r: (r["threads"], r["batch"]))]
    return ([f"## {title}", "",
             "Milliseconds per 128 × 128 wrist frame of the ResNet-10 encoder (`python -m "
             "benchmarks.encoder_throughput`), all encoders timed in turns in one process: median (and fastest) "
             "call over the batch. `shipped`: the shipped weights (GroupNorm, 7 × 7 stem) run as before the "
             "fused path; fused: the input normalisation and BatchNorm folded into the convolutions, "
             "channels-last, `inference_mode` (what `encode_images` runs for a frozen encoder; GroupNorm does "
             "not fold). The other encoders have random weights (the cost does not depend on them). "
             f"GFLOP: 2 × the convolutions' multiply-adds. Target: ≤ {num(data.get('target_ms_per_frame'), 1)} ms "
             "per frame.", "", source("encoder_throughput", data), ""]
            + md_table(("Encoder", "Norm", "Stem", "Fused", "Weights", "Threads", "Batch", "ms / frame",
                        "Fastest ms / frame", "GFLOP / frame", "Parameters", "Meets target"), rows))


def section_classifier(results_dir: Path) -> list[str]:
    data = load("classifier", results_dir)
    rows = [[f"`{k}`", num(v, 3) if isinstance(v, float) else v] for r in data["records"] for k, v in r.items()]
    return (["## Success classifier", "",
             "The success classifier trained on the positive and negative examples, scored on held-out frames "
             "of scripted-expert rollouts; a false positive would end AMP2 before the insertion.", "",
             source("classifier", data), ""] + md_table(("Quantity", "Value"), rows))


def _variant_rows(records: list[dict], alpha: bool = False) -> list[list[str]]:
    rows = []
    for name, runs in sorted(group(records, "variant").items(), key=lambda kv: (kv[1][0].get("base") is not None, kv[0])):
        row = [name, runs[0].get("base") or "-", changes_text(runs[0].get("changes")),
               pm([r["success_rate"] for r in runs], 100, 0)]
        if alpha:
            row.append(listed((r.get("peak_success_rate") for r in runs), lambda v: num(None if v is None else 100 * v, 0)))
        row += [pm([r["cycle_time_s"] for r in runs], 1, 2)]
        if alpha:
            row.append(listed((r["training"][-1]["alpha"] if r.get("training") else None for r in runs),
                              lambda v: num(v, 2)))
        else:
            row.append(mean_of((r.get("expert_cycle_time_s") for r in runs), 1, 2))
        row += [listed((r.get("steps_to_95") for r in runs), steps_k), listed(r["final_intervention_rate"] for r in runs),
                mean_of((r["wall_time_s"] for r in runs), 1 / 60)]
        rows.append(row)
    return rows


def section_cycle_time(results_dir: Path) -> list[str]:
    data = load("cycle_time", results_dir)
    return (["## Cycle time variants", "",
             "SHaRe-RL variants aimed at speed, each its base with the listed settings changed, on the `paper` "
             "profile; the `SHaRe-RL` arm is the Table-1 run of the time (temperature auto-tuned from 0.01 without "
             "a bound, now `SHaRe-RL_auto-temperature`). Expert's time: the scripted expert (the Human "
             "row) from the same start poses.", "", source("cycle_time", data), ""]
            + md_table(("Variant", "Base", "Changes", "Success [%]", "Time [s]", "Expert's time [s]",
                        "Env steps to ≥ 95 %", "Final intervention rate", "Wall time / run [min]"),
                       _variant_rows(data["records"]))
            + figure(results_dir, "cycle_time_paper.png", "cycle time of the periodic evaluations"))


def section_temperature(results_dir: Path) -> list[str]:
    data = load("temperature", results_dir)
    return (["## Temperature", "",
             "Table-1 rows with RLPD's temperature fixed at 0.01 beside the table's auto-tuned runs of the time "
             "(`SHaRe-RL`, `SHaRe-RL_no-interventions`: no bound on the temperature, now the `_auto-temperature` "
             "variants) "
             "(`paper` profile). Best eval: the best periodic evaluation per seed; final alpha: the last "
             "logged temperature per seed.", "", source("temperature", data), ""]
            + md_table(("Variant", "Base", "Changes", "Success [%]", "Best eval [%]", "Time [s]", "Final alpha",
                        "Env steps to ≥ 95 %", "Final intervention rate", "Wall time / run [min]"),
                       _variant_rows(data["records"], alpha=True))
            + figure(results_dir, "temperature_paper.png", "auto-tuned vs fixed temperature"))


def section_variants(results_dir: Path) -> list[str]:
    data = load("share_rl_variants", results_dir)
    lines = ["## SHaRe-RL variants", "",
             "SHaRe-RL variants on the `equal-wall` profile (15 min of wall time per run, two runs sharing "
             "two cores) and, where run, the `paper` profile; scored by the Table-1 final evaluation."
             + (" Runs recorded without `algorithm` predate the temperature cap: their temperature was learned "
                "without a bound." if any(not r.get("algorithm") for r in data["records"]) else ""), "",
             source("share_rl_variants", data), ""]
    for profile in profiles_of(data["records"], ("equal-wall", "paper")):
        records = [r for r in data["records"] if r["profile"] == profile]
        rows = []
        for name, runs in sorted(group(records, "variant").items()):
            first = runs[0]
            rows.append([name, f"`{first['preset']}`", first["image_shifts"], mark(first["bc_q_filter"]),
                         pm([r["success_rate"] for r in runs], 100, 0), pm([r["cycle_time_s"] for r in runs], 1, 2, False),
                         mean_of((r["env_steps"] for r in runs), 1, 0),
                         mean_of((r.get("gradient_steps") for r in runs), 1, 0),
                         num(max(r["peak_rss_mb"] for r in runs) / 1024, 2)])
        lines += [f"Profile `{profile}`:", ""]
        lines += md_table(("Variant", "Preset", "Image shifts", "Q-filtered BC", "Success [%]", "Time [s]",
                           "Env steps", "Gradient steps", "Peak RSS [GiB]"), rows)
    return lines + figure(results_dir, "share_rl_variants.png", "variants at equal wall time")


def section_policy_gain(results_dir: Path) -> list[str]:
    data = load("policy_gain", results_dir)
    rows = []
    for r in sorted(data["records"], key=lambda r: (r["profile"], r["row"], r.get("env_id") or "", r["seed"])):
        slopes = [num(r["fit"][a]["slope"], 3) for a in ("x", "y", "c")]
        operator = [num(r["operator_slope"][a], 3) for a in ("x", "y", "c")]
        amp = [x["amp_steps"] for x in r.get("rollouts", [])]
        expert = r.get("operator_amp_steps") or []
        rows.append([r["row"], r["seed"], f"`{r['profile']}`", r.get("env_id") or "-", r["episodes"],
                     num(100 * r["success_rate"], 0), r["near_steps"], " / ".join(slopes), " / ".join(operator),
                     num(sum(amp) / len(amp), 1) if amp else "-", num(sum(expert) / len(expert), 1) if expert else "-"])
    return (["## Policy gain near the slot", "",
             "A trained AMP2 policy's action slope against the true error where the plug is within 2 mm and 4 deg "
             "of the slot axis (x, y per mm, c per deg, action in [-1, 1] units), next to the scripted "
             "operator's; AMP2 steps of the policy's rollouts and of the scripted expert from the same start "
             "poses. Profile `paper_v0`: runs on the v0 envs.", "", source("policy_gain", data), ""]
            + md_table(("Row", "Seed", "Profile", "Env", "Rollouts", "Success [%]", "Near-slot steps",
                        "Slope x / y / c", "Operator slope x / y / c", "AMP2 steps", "Expert AMP2 steps"), rows))


def section_mpnet_inference(results_dir: Path) -> list[str]:
    if not (results_dir / "mpnet_inference.json").is_file():
        return absent("SHaRe-RL on an inferred MP-Net", "mpnet_inference", "python -m benchmarks.mpnet_inference")
    data = load("mpnet_inference", results_dir)
    rows = [[r["connector"], r["net"], r["seed"], f"`{r['profile']}`", percent(r["success_rate"]),
             num(r["cycle_time_s"], 2), num(r.get("full_cycle_time_s"), 2), steps_k(r.get("env_steps_to_95")),
             steps_k(r["env_steps"]), mark(r.get("meets_target")) if r["net"] == "inferred" else "-"]
            for r in sorted(data["records"], key=lambda r: (r["connector"], r["profile"], r["net"] != "inferred",
                                                           r["seed"]))]
    nets = sorted({(r["net"], r["net_summary"]) for r in data["records"]}, key=lambda n: n[0] != "inferred")
    return (["## SHaRe-RL on an inferred MP-Net", "",
             "SHaRe-RL (the Table-1 row's settings) trained on the MP-Net inferred from 20 demonstrations by the "
             "SpaceMouse person model (`python -m benchmarks.mpnet_inference`, docs/mpnet_inference.md) and on "
             "the hand-written net, same seeds and profile (`speed`: the paper profile's 20k env steps, "
             "evaluated every 500, stopped at the first evaluation at ≥ 95 %), scored by 20 deterministic "
             "rollouts. Cycle time: to the learned primitive's success condition (the inferred net's search "
             "ends at the slot mouth, the hand-written AMP2 4 mm above the seat); full: to the rollout's end, "
             "latch and hold included. Target: the inferred net ≥ 90 %.", "", source("mpnet_inference", data), ""]
            + [f"- {which}: `{summary}`" for which, summary in nets] + [""]
            + md_table(("Connector", "Net", "Seed", "Profile", "Success [%]", "Cycle time [s]", "Full cycle time [s]",
                        "95 % at", "Env steps", "Meets target"), rows)
            + figure(results_dir, "mpnet_inference.png", "SHaRe-RL success on the inferred vs the hand-written net"))


def section_quick_learning(results_dir: Path) -> list[str]:
    data = load("quick_learning", results_dir)
    runs: dict[tuple, dict[int, float]] = {}
    for r in data["records"]:
        runs.setdefault((r["algo"], r["env_id"], r["vision"], r["seed"]), {})[r["env_steps"]] = r["success_rate"]
    steps = sorted({s for curve in runs.values() for s in curve})
    rows = [[algo, env_id, "on" if vision else "off", seed] + [num(None if curve.get(s) is None else 100 * curve[s], 0)
                                                               for s in steps]
            for (algo, env_id, vision, seed), curve in sorted(runs.items())]
    return (["## Quick learning check", "",
             "Periodic evaluations (10 deterministic rollouts, success in %) of short SHaRe-RL runs, with and "
             "without the BC term and the camera.", "", source("quick_learning", data), ""]
            + md_table(("Run", "Env", "Vision", "Seed") + tuple(f"{s} steps" for s in steps), rows)
            + figure(results_dir, "quick_learning.png", "quick learning check"))


def md_text(text: str) -> str:
    """Free text for a table cell: ``<``, ``>`` and ``|`` escaped, so placeholders like ``<run>`` show."""
    return text.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;").replace("|", "\\|")


def section_faults(results_dir: Path) -> list[str]:
    data = load("faults", results_dir)
    rows = [[r["case"], r["trials"], r["recovered"], r["detected"], r["lost_transitions"], md_text(r["message"])]
            for r in data["records"]]
    return (["## Faults", "",
             "What happens to a run when its process is killed or its checkpoint is damaged "
             "(`python -m benchmarks.faults`). Trials: how often the case was run. Recovered: trials after "
             "which training continued from a complete checkpoint (model, buffers and state at one step). "
             "Detected: trials handled as designed, a consistent resume or an error naming the damaged file "
             "and the way out. Lost transitions: the most env steps of collected data a trial lost (a "
             "damaged checkpoint loses the whole run). Message: what the user saw. The checkpoint cases "
             "use SAC on `Pendulum-v1` with a `DemoOnlineReplayBuffer`; the signal cases run "
             "`share-rl train` on the `tiny` profile and resume it.", "", source("faults", data), ""]
            + md_table(("Case", "Trials", "Recovered", "Detected", "Lost transitions", "Message"), rows))


SECTIONS = (section_table1, section_generalization, section_operators, section_collision, section_force_safety,
            section_sliding_contact, section_perceived_guide,
            section_interventions, section_intervention_triggers, section_demo_actions, section_throughput, section_learning_speed,
            section_encoder_probe, section_encoder_throughput, section_classifier, section_variants, section_cycle_time,
            section_temperature,
            section_policy_gain, section_mpnet_inference, section_quick_learning, section_faults)


def render_results(results_dir: Path = RESULTS_DIR) -> str:
    """The whole of ``docs/results.md``."""
    lines = ["# Results", "",
             "<!-- generated by `python -m benchmarks.results_doc` from benchmarks/results/*.json; do not edit -->", "",
             "Every table below is generated from the committed result files in "
             "[`benchmarks/results/`](../benchmarks/results/) and names its source and the commit "
             "(`git_rev`, `+dirty` when the tree had uncommitted changes) it was measured at. What the "
             "experiments are and how to rerun them: [training.md](training.md); what the numbers "
             "showed and why: [notes.md](notes.md). Success and time: mean over seeds "
             "[95 % percentile-bootstrap interval of the mean; with 2 seeds it is their range, and with few "
             "seeds it is narrower than it should be], per-seed values in parentheses.", ""]
    for section in SECTIONS:
        lines += section(results_dir)
    while lines and lines[-1] == "":
        lines.pop()
    return "\n".join(lines) + "\n"


def render_readme(readme: str, results_dir: Path = RESULTS_DIR) -> str:
    """``readme`` with its headline-table block replaced by :func:`readme_block`."""
    start, end = readme.find(README_START), readme.find(README_END)
    if start < 0 or end < start:
        raise ValueError(f"README.md needs the markers {README_START} and {README_END} (in that order) around "
                         "its headline table")
    return readme[:start] + readme_block(results_dir) + readme[end + len(README_END):]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--check", action="store_true", help="only report whether the files are up to date")
    args = parser.parse_args(argv)
    readme = README_PATH.read_text()
    wanted = {DOC_PATH: render_results(), README_PATH: render_readme(readme)}
    stale = [p for p, text in wanted.items() if not p.is_file() or p.read_text() != text]
    if args.check:
        for path in stale:
            print(f"{path.relative_to(REPO)} is out of date; run: python -m benchmarks.results_doc")
        return 1 if stale else 0
    for path in stale:
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(wanted[path])
        print("wrote", path.relative_to(REPO))
    return 0


if __name__ == "__main__":
    sys.exit(main())
