"""Collision test (paper, Fig. "forces"): push into a rigid stop with a 20 N command.

The plug, turned 90 deg about z so that it lies across the slot on the housing's
top face (a rigid stop), hangs 2 mm above it and is driven down by a POSITION
command whose target lies 8 mm below the stop, i.e. a 20 N impedance command
(kp = 2500 N/m) once in contact. Free-space bound F_max = 30 N, contact
fixed point F* = 5 N (alpha_min = 0.12). Cases: limiter (adaptive | static |
reference_error) x sensor noise (off | on) x wrist model ("sim": the bare
simulated wrist; "robot_lag": the python backend with a first-order force loop,
tau = ``ROBOT_FORCE_LAG_TAU``, standing in for the UR3e's internal force control).

Metrics per case (force = noise-free contact force on z, sampled at 100 Hz):
``steady_state_N`` (mean over the last 1 s), ``settle_time_s`` (from first contact
to the last exit of the 50 ms moving average from F* +- 1 N; null when it never settles), ``mean_error_N`` and
``std_error_N`` of (F - F*) after settling. Paper, real UR3e: 0.303 s, 0.004 N, 0.37 N.
Impact: ``peak_N``, the largest |F/T reading| on z over the whole run, taken from every 500 Hz
sample of the sensor stream (``sim.last_ft_trace.reading``: the noise-free reading through the
sensor's 200 Hz low-pass, ``SimConfig.ft_bandwidth_hz``), and ``peak_contact_N``, the same for the
unfiltered contact wrench (``.contact``); both for every limiter, so the impact the 100 Hz samples
above miss is on record. The POSITION target is interpolated at 10 mm/s
(``SimConfig.position_speed_limit``), as a robot's interpolator moves it; stepped (v1) the plug met
the stop at ~120 mm/s.

    python benchmarks/collision_test.py            # writes results/collision_test.{json,png}
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass

import numpy as np

from share_rl_envs.core.controller import AxisMode, HybridCommand
from share_rl_envs.core.limiters import FORCE_PRESET, alpha
from share_rl_envs.core.sensor import FTSensorNoise
from share_rl_envs.sim.insertion_sim import InsertionSim, SimConfig

from share_rl.results import write_results

P, F_ = AxisMode.POSITION, AxisMode.FORCE
F_STAR, F_MAX, COMMAND_N = FORCE_PRESET.f_star, FORCE_PRESET.f_max, 20.0
SETTLE_BAND_N = 1.0
SMOOTH_SAMPLES = 5  # 50 ms at 100 Hz
#: Time constant of the robot's force loop used for the "robot_lag" model, s (documented choice, not fitted).
ROBOT_FORCE_LAG_TAU = 0.05


@dataclass
class Case:
    limiter: str
    sensor_noise: bool
    wrist: str  # "sim" | "robot_lag"


def run_case(case: Case, duration_s: float = 3.0, seed: int = 0) -> dict:
    python = case.wrist == "robot_lag"
    cfg = SimConfig(
        ctrl_dt=0.01,
        limiter_dt=0.01,
        limiter=case.limiter,
        backend="python" if python else "actuator",
        force_lag_tau=ROBOT_FORCE_LAG_TAU if python else 0.0,
        sensor_noise=FTSensorNoise(enabled=case.sensor_noise),
    )
    sim = InsertionSim(cfg, seed=seed)
    turn = np.pi / 2  # across the slot: the housing top (z = 0) is the stop
    sim.reset((0.0, 0.0, 2e-3), (0.0, 0.0, turn), seed=seed)
    target = -COMMAND_N / cfg.gains.kp[2]
    command = HybridCommand((P, P, P, P, P, P), (0, 0, target, 0, 0, turn))
    t, force, limit = [], [], []
    peak = peak_contact = 0.0
    for _ in range(int(round(duration_s / cfg.ctrl_dt))):
        sim.step(command)
        trace = sim.last_ft_trace
        peak = max(peak, float(np.abs(trace.reading[:, 2]).max()))
        peak_contact = max(peak_contact, float(np.abs(trace.contact[:, 2]).max()))
        t.append(sim.time)
        force.append(sim.contact_wrench()[2])
        limit.append(sim.active_limits[2])
    t, force, limit = np.array(t), np.array(force), np.array(limit)
    contact = np.flatnonzero(force > 0.5)
    record = {
        "limiter": case.limiter,
        "sensor_noise": case.sensor_noise,
        "wrist": case.wrist,
        "force_lag_tau_s": cfg.force_lag_tau,
        "command_N": COMMAND_N,
        "f_max_N": F_MAX,
        "f_star_N": F_STAR,
        "steady_state_N": float(force[t > t[-1] - 1.0].mean()),
        "peak_N": peak,
        "peak_contact_N": peak_contact,
        "ft_bandwidth_hz": cfg.ft_bandwidth_hz,
        "settle_time_s": None,
        "mean_error_N": None,
        "std_error_N": None,
        "contact_time_s": None,
    }
    if contact.size:
        t0 = t[contact[0]]
        record["contact_time_s"] = float(t0)
        # Settling is judged on a 50 ms moving average so single noisy samples do not count as exits.
        smooth = force.copy()  # trailing average; the first samples stay raw
        smooth[SMOOTH_SAMPLES - 1 :] = np.convolve(force, np.ones(SMOOTH_SAMPLES) / SMOOTH_SAMPLES, mode="valid")
        outside = np.flatnonzero(np.abs(smooth - F_STAR) > SETTLE_BAND_N)
        last_out = outside[-1] if outside.size else contact[0]
        if last_out < len(t) - 10:  # settled with at least 0.1 s of record left
            settled = slice(last_out + 1, None)
            record["settle_time_s"] = float(t[last_out + 1] - t0)
            record["mean_error_N"] = float(np.mean(force[settled] - F_STAR))
            record["std_error_N"] = float(np.std(force[settled] - F_STAR))
    return record | {"_trace": (t, force, limit)}


def cobweb(ax, f0: float = COMMAND_N, steps: int = 12) -> None:
    """Fixed-point iteration F_{k+1} = F_max * alpha(F_k) of the adaptive limit (Eq. 4)."""
    spec = FORCE_PRESET
    f = np.linspace(0, F_MAX, 300)
    g = F_MAX * alpha(f, spec.alpha_min, spec.theta)
    ax.plot(f, g, label=r"$g(F)=F_{max}\,\alpha(F)$")
    ax.plot(f, f, "k--", lw=0.8, label="identity")
    x = f0
    for _ in range(steps):
        y = float(F_MAX * alpha(x, spec.alpha_min, spec.theta))
        ax.plot([x, x], [x, y], "r", lw=0.8)
        ax.plot([x, y], [y, y], "r", lw=0.8)
        x = y
    ax.plot([F_STAR], [F_STAR], "ko")
    ax.set_xlabel("measured opposing force F_k [N]")
    ax.set_ylabel("limit F_{k+1} [N]")
    ax.set_title(f"cobweb: F*={F_STAR} N, g'(F*)={spec.slope:.2f}")
    ax.legend(fontsize=7)


def plot(results: list[dict], path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 3, figsize=(16, 4.5))
    for r in results:
        t, force, limit = r["_trace"]
        ax = axes[0] if r["wrist"] == "sim" else axes[1]
        style = "-" if r["sensor_noise"] else ":"
        line, = ax.plot(t, force, style, lw=1, label=f"{r['limiter']} noise={r['sensor_noise']}")
        if r["limiter"] == "adaptive":
            ax.plot(t, limit, "--", color=line.get_color(), lw=0.8, alpha=0.7, label="adaptive limit" if r["sensor_noise"] else None)
    for ax, title in zip(axes[:2], ("bare simulated wrist", f"robot-like force lag (tau={ROBOT_FORCE_LAG_TAU} s)")):
        ax.axhspan(F_STAR - SETTLE_BAND_N, F_STAR + SETTLE_BAND_N, color="g", alpha=0.1)
        ax.set_xlabel("time [s]")
        ax.set_ylabel("contact force z [N]")
        ax.set_title(title)
        ax.set_ylim(-1, 32)
        ax.legend(fontsize=7)
    cobweb(axes[2])
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--duration", type=float, default=3.0, help="seconds of simulated time per case")
    args = parser.parse_args()
    results = []
    for wrist in ("sim", "robot_lag"):
        for limiter in ("adaptive", "static", "reference_error"):
            for noise in (False, True):
                r = run_case(Case(limiter, noise, wrist), args.duration)
                results.append(r)
                shown = {k: (round(v, 4) if isinstance(v, float) else v) for k, v in r.items() if k != "_trace"}
                print(shown, flush=True)
    path = write_results("collision_test", [{k: v for k, v in r.items() if k != "_trace"} for r in results],
                         paper_ur3e={"settle_time_s": 0.303, "mean_error_N": 0.004, "std_error_N": 0.37})
    plot(results, path.with_suffix(".png"))
    print(f"wrote {path} and {path.with_suffix('.png')}")


if __name__ == "__main__":
    main()
