"""Figures of the Table-1 reproduction (matplotlib, PNG): learning curves, occupancy, forces, generalization.

Called by ``share-rl table1``; every figure is drawn from the runs' ``result.json``
files, nothing is typed in by hand.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from share_rl.harness.configs import ROWS  # noqa: E402
from share_rl.results import RESULTS_DIR  # noqa: E402
from share_rl_envs.sim.connectors import HANDD  # noqa: E402

CURVE_ROWS = [r for r, cfg in ROWS.items() if cfg.trains]
CLEARANCE_MM = 0.2  # the envs' default (insertion_env.InsertionEnv's clearance)


def _mean_sem(curves: list[list[float]]) -> tuple[np.ndarray, np.ndarray]:
    n = min(len(c) for c in curves)
    a = np.array([[np.nan if v is None else v for v in c[:n]] for c in curves], dtype=float)
    mean = np.nanmean(a, axis=0)
    sem = np.nanstd(a, axis=0, ddof=1) / np.sqrt(len(curves)) if len(curves) > 1 else np.zeros(n)
    return mean, np.nan_to_num(sem)


def learning_curves(profile: str, results: list[dict], out: Path = RESULTS_DIR) -> Path:
    """Success, cycle time and intervention rate vs env steps (top) and wall time (bottom), mean ± s.e.m."""
    keys = [("success_rate", "eval success rate"), ("cycle_time_s", "eval cycle time [s]"),
            ("intervention_rate", "training intervention rate")]
    fig, axes = plt.subplots(2, 3, figsize=(15, 8), sharey="col")
    for row in CURVE_ROWS:
        runs = [r for r in results if r["row"] == row and r.get("curve")]
        if not runs:
            continue
        n = min(len(r["curve"]) for r in runs)
        steps = np.array([h["env_steps"] for h in runs[0]["curve"][:n]])
        wall = np.mean([[h["wall_time_s"] / 60 for h in r["curve"][:n]] for r in runs], axis=0)
        for j, (key, label) in enumerate(keys):
            mean, s = _mean_sem([[h.get(key) for h in r["curve"]] for r in runs])
            for i, x in enumerate((steps, wall)):
                ax = axes[i, j]
                line, = ax.plot(x, mean, marker="o", ms=3, label=f"{row} ({len(runs)} seeds)",
                                lw=2.5 if row == "SHaRe-RL" else 1.2)
                ax.fill_between(x, mean - s, mean + s, color=line.get_color(), alpha=0.15)
                ax.set_ylabel(label)
                ax.set_xlabel("env steps" if i == 0 else "wall time [min] (this machine)")
                ax.grid(alpha=0.3)
    axes[0, 0].legend(fontsize=7)
    fig.suptitle(f"Learning curves, profile '{profile}' (deterministic evals without interventions; mean ± s.e.m.)")
    fig.tight_layout()
    return save_figure(fig, out / f"table1_curves_{profile}.png")


def occupancy(profile: str, results: list[dict], out: Path = RESULTS_DIR) -> Path | None:
    """x-z occupancy of autonomous training steps: SAC_dense vs SHaRe-RL, with the slot outline."""
    pairs = [(row, [p for r in results if r["row"] == row for p in r.get("occupancy", [])])
             for row in ("SAC_dense", "SHaRe-RL")]
    if not any(points for _, points in pairs):
        return None
    fig, axes = plt.subplots(1, 2, figsize=(12, 5), sharey=True)
    depth = HANDD.depth * 1e3
    for ax, (row, points) in zip(axes, pairs):
        if points:
            p = np.asarray(points)
            ax.hist2d(p[:, 0], p[:, 1], bins=[np.linspace(-30, 30, 121), np.linspace(-depth - 2, 40, 85)],
                      cmap="magma", norm=matplotlib.colors.LogNorm())
        ax.fill_between([-30, -CLEARANCE_MM], -depth - 2, 0, color="0.6", alpha=0.4,
                        label="blocked for an aligned plug (a turned plug\nfits other offsets: 34 x 16 mm slot)")
        ax.fill_between([CLEARANCE_MM, 30], -depth - 2, 0, color="0.6", alpha=0.4)
        ax.plot([-CLEARANCE_MM, -CLEARANCE_MM, CLEARANCE_MM, CLEARANCE_MM], [0, -depth, -depth, 0], color="cyan",
                lw=1, label=f"slot channel of the TCP (±{CLEARANCE_MM} mm)")
        ax.set_title(f"{row}: {len(points)} autonomous training steps")
        ax.set_xlabel("x [mm] (TCP, slot frame)")
        ax.set_xlim(-30, 30)
    axes[0].set_ylabel("z [mm] (0 = housing top)")
    axes[0].legend(loc="upper right", fontsize=8)
    fig.suptitle(f"State-space occupancy during training (profile '{profile}', all seeds)")
    fig.tight_layout()
    return save_figure(fig, out / f"occupancy_{profile}.png")


def forces(profile: str, results: list[dict], out: Path = RESULTS_DIR) -> Path | None:
    """Contact force and force limit along a final-evaluation rollout of SHaRe-RL."""
    runs = [r for r in results if r["row"] == "SHaRe-RL" and r.get("trace")]
    if not runs:
        return None
    trace = runs[0]["trace"]
    t = np.array([s["t"] for s in trace])
    fz = np.array([s["max_abs_wrench"][2] for s in trace])
    fx = np.array([s["max_abs_wrench"][0] for s in trace])
    limit = np.array([s["active_limits"][2] for s in trace])
    z = np.array([s["z_mm"] for s in trace])
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(10, 6), sharex=True)
    ax1.plot(t, fz, label="max |F_z| per step (one 2 ms sample)")
    if all("mean_abs_wrench" in s for s in trace):  # traces recorded before the field have only the peak
        ax1.plot(t, [s["mean_abs_wrench"][2] for s in trace], color="C0", ls=":", label="mean |F_z| per step")
    ax1.plot(t, fx, label="max |F_x| per step", alpha=0.7)
    ax1.step(t, limit, where="post", ls="--", color="k",
             label="smallest active F_z limit per step (it bounds the commanded wrench)")
    ax1.set_ylabel("force [N]")
    ax1.legend(fontsize=8)
    ax2.plot(t, z, color="C2")
    ax2.set_ylabel("TCP z [mm]")
    ax2.set_xlabel("time since rollout start [s]")
    prims = [s["primitive"] for s in trace]
    dt = float(np.median(np.diff(t))) if len(t) > 2 else 0.1
    for i in np.flatnonzero(np.diff(t) > 2.5 * dt):  # unlearned primitives run inside one env step
        for ax in (ax1, ax2):
            ax.axvspan(t[i], t[i + 1], color="0.92", zorder=0)
        ax1.text(0.5 * (t[i] + t[i + 1]), ax1.get_ylim()[1] * 0.6, "unlearned primitives inside one env step\n"
                 "(its max force plotted at the end)", fontsize=8, ha="center", va="center")
    for i in range(1, len(prims)):
        if prims[i] != prims[i - 1]:
            for ax in (ax1, ax2):
                ax.axvline(t[i], color="0.7", lw=0.8)
            ax2.text(t[i], ax2.get_ylim()[1], prims[i], fontsize=7, rotation=90, va="top")
    fig.suptitle(f"SHaRe-RL final-evaluation rollout (seed {runs[0]['seed']}, profile '{profile}', "
                 f"{'inserted' if runs[0].get('episode_success', [False])[0] else 'failed'}):\nmeasured contact force vs the "
                 "limit on the commanded wrench")
    fig.tight_layout()
    return save_figure(fig, out / f"forces_{profile}.png")


def generalization(profile: str, results: list[dict], out: Path = RESULTS_DIR) -> Path | None:
    runs = [r for r in results if r["row"] == "SHaRe-RL" and r.get("generalization")]
    if not runs:
        return None
    names = ["handd"] + [g["connector"] for g in runs[0]["generalization"]]
    succ = [[r["success_rate"] for r in runs]] + [[g["success_rate"] for r in runs for g in r["generalization"]
                                                   if g["connector"] == n] for n in names[1:]]
    cyc = [[r["cycle_time_s"] for r in runs]] + [[g["cycle_time_s"] for r in runs for g in r["generalization"]
                                                  if g["connector"] == n] for n in names[1:]]
    fig, axes = plt.subplots(1, 2, figsize=(9, 4))
    for ax, values, label in ((axes[0], succ, "success rate"), (axes[1], cyc, "cycle time [s]")):
        means = [np.mean(v) for v in values]
        errs = [np.std(v, ddof=1) / np.sqrt(len(v)) if len(v) > 1 else 0 for v in values]
        ax.bar(names, means, yerr=errs, color=["C0", "C1", "C2"], capsize=4)
        ax.set_ylabel(label)
    fig.suptitle(f"Zero-shot on unseen connectors (SHaRe-RL trained on HanDD, profile '{profile}')")
    fig.tight_layout()
    return save_figure(fig, out / f"generalization_{profile}.png")


def reference_rows(rows: list[str]) -> list[str]:
    """The rows :func:`budget_curves` draws from the reference profile: each budget row, then SHaRe-RL's."""
    return list(dict.fromkeys([*rows, "SHaRe-RL"]))


def budget_curves(profile: str, results: list[dict], reference: list[dict], reference_profile: str = "paper",
                  out: Path = RESULTS_DIR) -> Path | None:
    """Each row of a longer-budget profile next to the same row's curve in ``reference_profile`` and
    SHaRe-RL's there: evaluation success and training intervention rate against env steps, mean ± s.e.m."""
    rows = [row for row in CURVE_ROWS if any(r["row"] == row and r.get("curve") for r in results)]
    if not rows:
        return None
    keys = [("success_rate", "eval success rate"), ("intervention_rate", "training intervention rate")]
    fig, axes = plt.subplots(1, 2, figsize=(13, 4.5))
    series = [(row, profile, results, "-") for row in rows]
    series += [(row, reference_profile, reference, "--") for row in reference_rows(rows)]
    colors = {row: f"C{i}" for i, row in enumerate(dict.fromkeys(r for r, *_ in series))}
    for row, name, pool, style in series:
        runs = [r for r in pool if r["row"] == row and r.get("curve")]
        if not runs:
            continue
        n = min(len(r["curve"]) for r in runs)
        steps = np.array([h["env_steps"] for h in runs[0]["curve"][:n]]) / 1000
        for ax, (key, label) in zip(axes, keys):
            mean, s = _mean_sem([[h.get(key) for h in r["curve"]] for r in runs])
            ax.plot(steps, mean, style, marker="o", ms=3, color=colors[row], label=f"{row}, {name} ({len(runs)} seeds)")
            ax.fill_between(steps, mean - s, mean + s, color=colors[row], alpha=0.12)
            ax.set_xlabel("env steps [thousands]")
            ax.set_ylabel(label)
            ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7)
    fig.suptitle(f"Profile '{profile}' (solid) next to '{reference_profile}' (dashed): deterministic evaluations "
                 "without interventions; mean ± s.e.m.")
    fig.tight_layout()
    return save_figure(fig, out / f"table1_curves_{profile}_vs_{reference_profile}.png")


def make_figures(profile: str, results: list[dict], out: Path = RESULTS_DIR,
                 reference: list[dict] | None = None, reference_profile: str = "paper") -> list[Path]:
    """Every figure of ``profile``'s runs; with ``reference`` (another profile's runs, e.g. the paper profile's
    beside the paper-budget's) also :func:`budget_curves`."""
    out.mkdir(parents=True, exist_ok=True)
    made = [learning_curves(profile, results, out), occupancy(profile, results, out), forces(profile, results, out),
            generalization(profile, results, out)]
    if reference:
        made.append(budget_curves(profile, results, reference, reference_profile, out))
    return [p for p in made if p is not None]


def save_figure(fig, path: Path) -> Path:
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
