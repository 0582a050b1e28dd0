"""Where the F/T reading's 2 ms spikes come from: a plug sliding on the housing's top under AMP2's push.

AMP2 pushes the plug onto the housing with 2 N while the policy moves it in x, y and c. Resting, the
reading is a steady 2 N; sliding, the contact breaks into impacts - single 2 ms samples of 4-14 N with
no contact between them, the same 2 N on average. This benchmark measures it per motion (rest, x slide,
yaw turn; the learned axes at 30 % of their top speed) and per friction coefficient (the scene's 0.3,
then 0.1 and 0): if the spikes vanish without friction, they are friction-driven chatter of the rigid
chain plug - F/T sensor - wrist, which a real gripper's compliance between the contact and the sensor
would filter (see docs/physics.md, "Force safety").

    python -m benchmarks.sliding_contact        # writes results/sliding_contact.json

Records: env_id, motion, friction, samples (500 Hz F/T samples measured, after the first
``--settle`` env steps), contact_mean_N / contact_peak_N (|F_z| of the instantaneous contact wrench),
zero_fraction (share of samples with |F_z| < 0.05 N: the plug in the air), reading_mean_N /
reading_peak_N (the sensor model's filtered reading).
"""

from __future__ import annotations

import argparse

import gymnasium as gym
import numpy as np

import share_rl_envs  # noqa: F401  (headless GL before mujoco)
from share_rl_envs.registration import env_id

from share_rl.results import write_results

#: motion -> the AMP action (x, y, c in [-1, 1]) held during the measurement
MOTIONS = {"rest": (0.0, 0.0, 0.0), "slide_x": (0.3, 0.0, 0.0), "yaw": (0.0, 0.0, 0.3)}
FRICTIONS = (0.3, 0.1, 0.0)
IN_AIR_N = 0.05


def measure(motion: str, friction: float, steps: int, settle: int, seed: int) -> dict:
    """Hold ``motion``'s action for ``settle + steps`` env steps of HanDD-AMP at sliding friction ``friction``."""
    eid = env_id("handd", "AMP")
    env = gym.make(eid, vision=False)
    sim = env.unwrapped.sim
    env.reset(seed=seed)
    sim.model.geom_friction[:, 0] = friction
    action = np.array(MOTIONS[motion], np.float32)
    contact, reading = [], []
    for k in range(settle + steps):
        _, _, terminated, truncated, _ = env.step(action)
        if k >= settle:
            contact.append(np.abs(sim.last_ft_trace.contact[:, 2]))
            reading.append(np.abs(sim.last_ft_trace.reading[:, 2]))
        if terminated or truncated:
            break
    env.close()
    contact, reading = np.concatenate(contact), np.concatenate(reading)
    return {"env_id": eid, "motion": motion, "action": list(MOTIONS[motion]), "friction": friction,
            "samples": len(contact), "contact_mean_N": float(contact.mean()), "contact_peak_N": float(contact.max()),
            "zero_fraction": float((contact < IN_AIR_N).mean()), "reading_mean_N": float(reading.mean()),
            "reading_peak_N": float(reading.max())}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--steps", type=int, default=10, help="env steps measured (100 ms each)")
    parser.add_argument("--settle", type=int, default=5, help="env steps held before measuring")
    parser.add_argument("--seed", type=int, default=1000, help="reset seed (the start pose on the housing's top)")
    args = parser.parse_args()
    records = []
    for motion in MOTIONS:
        for friction in FRICTIONS:
            r = measure(motion, friction, args.steps, args.settle, args.seed)
            records.append(r)
            print(f"{motion:8s} friction {friction:.1f}: contact mean {r['contact_mean_N']:.2f} N, peak "
                  f"{r['contact_peak_N']:.1f} N, in the air {100 * r['zero_fraction']:.0f} % of samples; reading "
                  f"peak {r['reading_peak_N']:.1f} N", flush=True)
    print("wrote", write_results("sliding_contact", records, quantity="|F_z| in the task frame, every 500 Hz sample"))


if __name__ == "__main__":
    main()
