"""Where the F/T reading's 2 ms spikes come from: a plug sliding on the housing's top under AMP2's push.

AMP2 pushes the plug onto the housing with 2 N while the policy moves it in x, y and c. Resting, the
reading is a steady 2 N; sliding, the contact breaks into impacts - single 2 ms samples of several
newtons with no contact between them, the same 2 N on average. This benchmark measures it per motion
(rest, x slide, yaw turn, the learned axes held at 30 % of their top speed; and the scripted expert
driving AMP2 at its own speeds) and per setting: the scene's sliding friction 0.3, then 0.1 and 0; and,
for the x slide and the expert, contact-solver variants (``solref`` damping ratio 2 and 4, a contact
time constant of 8 ms instead of 4 ms, a pyramidal friction cone, ``impratio`` 10, 10 no-slip
iterations). If the spikes vanish without friction and survive the solver variants, they are
friction-driven chatter of the rigid chain plug - F/T sensor - wrist, which a real gripper's compliance
between the contact and the sensor would filter (see docs/physics.md, "Sliding contact"). Last, the
same command on the sim itself with the rigid grasp every env has and with a compliant one
(:class:`~share_rl_envs.sim.scene.GraspCompliance`, which no env uses yet; its sensor sits behind the
springs, as a wrist sensor does): does the compliance filter the chatter the sensor reads?

    python -m benchmarks.sliding_contact        # writes results/sliding_contact.json

Records: env_id, motion, setting, friction, samples (500 Hz F/T samples measured: after the first
``--settle`` env steps of a held motion, or every AMP2 step of the expert's rollout), contact_mean_N /
contact_peak_N (|F_z| of the instantaneous contact wrench), zero_fraction (share of samples with
|F_z| < 0.05 N: the plug in the air), landing_interval_ms (median time between touchdowns, a sample in
contact after one in the air; ``None`` without any), reading_mean_N / reading_peak_N (the sensor model's
filtered reading); the grasp records add grasp, command, reading_std_N and max_penetration_mm (the deepest
contact penetration at the limiter ticks). In the grasp records the contact_* fields and zero_fraction are of
the sensor's unfiltered samples: the contact itself with the rigid grasp, the force the springs pass on with
the compliant one (whose sensor sits behind them).
"""

from __future__ import annotations

import argparse

import gymnasium as gym
import numpy as np

import share_rl_envs  # noqa: F401  (headless GL before mujoco)
import mujoco
from share_rl_envs.core.controller import AxisMode, HybridCommand
from share_rl_envs.hil import InterventionWrapper, ScriptedOperator
from share_rl_envs.registration import env_id
from share_rl_envs.sim.insertion_sim import InsertionSim, SimConfig
from share_rl_envs.sim.scene import GraspCompliance, SceneConfig

from share_rl.results import write_results

#: motion -> the AMP action (x, y, c in [-1, 1]) held during the measurement; "expert": the scripted expert drives
MOTIONS = {"rest": (0.0, 0.0, 0.0), "slide_x": (0.3, 0.0, 0.0), "yaw": (0.0, 0.0, 0.3), "expert": None}
FRICTIONS = {"scene": 0.3, "friction 0.1": 0.1, "friction 0": 0.0}


def _solver(**option):
    def apply(model) -> None:
        for key, value in option.items():
            setattr(model.opt, key, value)
    return apply


def _solref(column: int, value: float):
    def apply(model) -> None:
        model.geom_solref[:, column] = value
    return apply


#: contact-solver variants (at the scene's friction), each a change to the compiled model
SOLVER_VARIANTS = {
    "solref damping ratio 2": _solref(1, 2.0),
    "solref damping ratio 4": _solref(1, 4.0),
    "contact time constant 8 ms": _solref(0, 0.008),
    "pyramidal cone": _solver(cone=mujoco.mjtCone.mjCONE_PYRAMIDAL),
    "impratio 10": _solver(impratio=10.0),
    "noslip 10 iterations": _solver(noslip_iterations=10),
}
IN_AIR_N = 0.05
P, V, F = AxisMode.POSITION, AxisMode.VELOCITY, AxisMode.FORCE


def landing_interval_ms(contact: np.ndarray, dt: float) -> float | None:
    """Median time between touchdowns (a sample in contact right after one in the air), ms."""
    air = contact < IN_AIR_N
    landings = np.flatnonzero(air[:-1] & ~air[1:]) + 1
    return float(np.median(np.diff(landings)) * dt * 1e3) if len(landings) > 1 else None


def measure(motion: str, setting: str, steps: int, settle: int, seed: int) -> dict:
    """HanDD-AMP under ``setting`` (a :data:`FRICTIONS` or :data:`SOLVER_VARIANTS` name): hold ``motion``'s action
    for ``settle + steps`` env steps, or let the scripted expert drive AMP2 (``motion="expert"``)."""
    eid = env_id("handd", "AMP")
    env = gym.make(eid, vision=False)
    sim = env.unwrapped.sim
    if motion == "expert":
        env = InterventionWrapper(env, ScriptedOperator("expert", seed=seed))
    env.reset(seed=seed)
    friction = FRICTIONS.get(setting, FRICTIONS["scene"])
    sim.model.geom_friction[:, 0] = friction
    if setting in SOLVER_VARIANTS:
        SOLVER_VARIANTS[setting](sim.model)
    action = np.zeros(3, np.float32) if motion == "expert" else np.array(MOTIONS[motion], np.float32)
    contact, reading = [], []
    for k in range(90 if motion == "expert" else settle + steps):
        _, _, terminated, truncated, info = env.step(action)
        measured = info["primitive"] == "AMP2_insert" if motion == "expert" else k >= settle
        if measured:  # the step that ends AMP2 runs the snap-in too: the trace is then MP4's, not measured
            contact.append(np.abs(sim.last_ft_trace.contact[:, 2]))
            reading.append(np.abs(sim.last_ft_trace.reading[:, 2]))
        if terminated or truncated:
            break
    env.close()
    if not contact:
        raise RuntimeError(f"{motion!r} ended its episode (seed {seed}) before any step was measured; "
                           "pass a smaller --settle or another --seed")
    contact, reading = np.concatenate(contact), np.concatenate(reading)
    return {"env_id": eid, "motion": motion, "action": None if MOTIONS[motion] is None else list(MOTIONS[motion]),
            "setting": setting, "friction": friction, **sample_stats(contact, reading, sim.config.scene.timestep)}


def sample_stats(contact: np.ndarray, reading: np.ndarray, dt: float) -> dict:
    """A record's figures of the |F_z| samples: contact mean and peak, the share in the air, touchdown interval,
    reading mean and peak."""
    return {"samples": len(contact), "contact_mean_N": float(contact.mean()), "contact_peak_N": float(contact.max()),
            "zero_fraction": float((contact < IN_AIR_N).mean()), "landing_interval_ms": landing_interval_ms(contact, dt),
            "reading_mean_N": float(reading.mean()), "reading_peak_N": float(reading.max())}


#: grasp -> the scene's GraspCompliance (None: rigid, every env's)
GRASPS = {"rigid": None, "compliant": GraspCompliance()}
#: motion -> AMP2's command at the sim level: (vx m/s, wc rad/s), z pushed with 2 N (30 % of the top speeds)
SIM_MOTIONS = {"rest": (0.0, 0.0), "slide_x": (6e-3, 0.0), "yaw": (0.0, 0.225)}
#: the plug's start for the sim-level measurement: on the housing's top, 20 mm from the slot axis, 0.5 mm above
SIM_START = (20e-3, 0.0, 0.5e-3)


def measure_grasp(grasp: str, motion: str, steps: int, settle: int) -> dict:
    """AMP2's command (``motion``'s x and yaw speeds, z pushed with 2 N) on the HanDD scene with a rigid or a
    compliant grasp (:class:`~share_rl_envs.sim.scene.GraspCompliance`), straight on the sim (no env exposes the
    grasp): |F_z| of every sample after ``settle`` control steps."""
    sim = InsertionSim(SimConfig(scene=SceneConfig(grasp=GRASPS[grasp])))
    sim.reset(SIM_START)
    vx, wc = SIM_MOTIONS[motion]
    command = HybridCommand((V, V, F, P, P, V), (vx, 0.0, -2.0, 0.0, 0.0, wc))
    contact, reading, penetration = [], [], 0.0
    for k in range(settle + steps):
        stats = sim.step(command)
        if k >= settle:
            contact.append(np.abs(sim.last_ft_trace.contact[:, 2]))
            reading.append(np.abs(sim.last_ft_trace.reading[:, 2]))
            penetration = max(penetration, stats.max_penetration)
    contact, reading = np.concatenate(contact), np.concatenate(reading)
    dt = sim.config.scene.timestep
    sim.close()
    return {"env_id": None, "motion": motion, "command": {"vx_m_s": vx, "wc_rad_s": wc, "fz_N": -2.0},
            "setting": f"{grasp} grasp", "grasp": grasp, "friction": FRICTIONS["scene"],
            **sample_stats(contact, reading, dt), "reading_std_N": float(reading.std()),
            "max_penetration_mm": penetration * 1e3}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--steps", type=int, default=10, help="env steps measured (100 ms each)")
    parser.add_argument("--settle", type=int, default=5, help="env steps held before measuring")
    parser.add_argument("--seed", type=int, default=1000, help="reset seed (the start pose on the housing's top)")
    args = parser.parse_args()
    records = []
    cases = [(m, f) for m in MOTIONS for f in FRICTIONS] + [(m, v) for m in ("slide_x", "expert") for v in SOLVER_VARIANTS]
    for motion, setting in cases:
        r = measure(motion, setting, args.steps, args.settle, args.seed)
        records.append(r)
        print(f"{motion:8s} {setting:28s}: contact mean {r['contact_mean_N']:.2f} N, peak {r['contact_peak_N']:.1f} N, "
              f"in the air {100 * r['zero_fraction']:.0f} % of samples, touchdowns every {r['landing_interval_ms']} "
              f"ms; reading peak {r['reading_peak_N']:.1f} N", flush=True)
    for grasp in GRASPS:
        for motion in SIM_MOTIONS:
            r = measure_grasp(grasp, motion, args.steps, args.settle)
            records.append(r)
            print(f"{motion:8s} {r['setting']:28s}: sensor mean {r['reading_mean_N']:.2f} N, peak "
                  f"{r['reading_peak_N']:.1f} N, std {r['reading_std_N']:.2f} N; deepest penetration "
                  f"{r['max_penetration_mm']:.3f} mm", flush=True)
    print("wrote", write_results("sliding_contact", records, quantity="|F_z| in the task frame, every 500 Hz sample"))


if __name__ == "__main__":
    main()
