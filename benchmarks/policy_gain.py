"""How hard does a learned AMP2 policy steer near the slot? Gain and bias of its actions vs the true error.

Loads a finished run's ``model.zip`` (``runs/table1/<profile>/<row>/s<seed>/``), rolls the
deterministic policy out on the evaluation start poses, and fits, over the steps where the plug is
within 2 mm and 4 deg of the slot axis, ``action = slope * error + bias`` per learned axis
(x, y in mm, c in deg; action in the env's [-1, 1] units). The scripted operator's guide commands
``-4/s * error``, i.e. a slope of -0.2 per mm and -0.093 per deg in these units. Also records
each rollout's outcome, AMP2 steps and final pose (privileged sim state, for analysis only), and the
scripted expert's AMP2 steps from the same start poses (what sets the Human row's cycle time).

    python -m benchmarks.policy_gain SHaRe-RL --seed 0 --profile paper [--episodes 10] [--connector wide]
"""

from __future__ import annotations

import argparse
import json

import numpy as np
import torch as th

from share_rl.results import merge_results
from share_rl.harness.configs import get_row
from share_rl.harness.evaluation import controller_policy, eval_seed
from share_rl.harness.train import RUN_ROOT, run_dir, run_settings
from share_rl_algos.baselines import baseline_class, env_id, make_env
from share_rl_envs.sim.connectors import CONNECTORS
from share_rl_envs.tasks.oracles import AMPGuide

AXES = (("x", 0, 1e3), ("y", 1, 1e3), ("c", 5, float(np.degrees(1.0))))  # name, pose index, to mm / deg


def operator_slopes(env) -> dict[str, float]:
    """The guide's action per unit error (mm or deg) in the env's action units."""
    guide, spec = AMPGuide(), env.unwrapped.action_spec
    slopes = {}
    for j, (name, index, unit) in enumerate(AXES):
        twist = np.zeros(6)
        twist[index] = -(guide.yaw_gain if name == "c" else guide.gain) / unit  # 1 mm or 1 deg of error
        slopes[name] = float(spec.to_action(twist[list(spec.indices)])[j])
    return slopes


def operator_amp_steps(row: str, seed: int, episodes: int, connector: str = "handd") -> list[int]:
    """AMP2 steps of the scripted expert (the Human row) from the same start poses, for comparison."""
    env = make_env(get_row(row).learner, vision=False, connector=connector, training=False, seed=seed)
    policy, env = controller_policy("expert", env, seed)
    counts = []
    for k in range(episodes):
        obs, _ = env.reset(seed=eval_seed(seed, k))
        done, n = False, 0
        while not done:
            obs, _, terminated, truncated, _ = env.step(policy(obs))
            done, n = terminated or truncated, n + 1
        counts.append(n)
    return counts


def measure(row: str, seed: int, profile: str, episodes: int, connector: str = "handd") -> dict:
    """Roll the run's final policy out on ``connector`` (``handd``: its training connector; ``wide``,
    ``twin_key``: zero-shot) and fit its near-slot gain; see the module docstring."""
    cfg = get_row(row)
    folder = run_dir(row, seed, profile, RUN_ROOT)
    cfg, encoder, version = run_settings(cfg, json.loads((folder / "result.json").read_text()))
    model = baseline_class(cfg.learner).load(folder / "model.zip", device="cpu")
    env = make_env(cfg.learner, vision=cfg.vision, connector=connector, training=False, seed=seed, encoder=encoder,
                   image_shifts=cfg.image_shifts, version=version)
    steps, rollouts = [], []
    for k in range(episodes):
        obs, info = env.reset(seed=eval_seed(seed, k))  # the evaluation start poses
        sim, done, n = env.unwrapped.sim, False, 0
        while not done:
            action = model.predict(obs, deterministic=True)[0]
            steps.append((*[sim.tcp_pose6()[i] * unit for _, i, unit in AXES], *action))
            obs, _, terminated, truncated, info = env.step(action)
            done, n = terminated or truncated, n + 1
        x, y, z, _, _, c = sim.tcp_pose6()
        rollouts.append({"success": bool(info["is_success"]), "amp_steps": n, "final_x_mm": x * 1e3,
                         "final_y_mm": y * 1e3, "final_z_mm": z * 1e3, "final_c_deg": float(np.degrees(c))})
    data = np.array(steps)
    near = (np.abs(data[:, 0]) < 2) & (np.abs(data[:, 1]) < 2) & (np.abs(data[:, 2]) < 4)
    fits = {}
    for j, (name, _, _) in enumerate(AXES):
        err, act = data[near, j], data[near, 3 + j]
        if len(err) < 3:  # the policy never came near the slot axis (e.g. it went around the housing)
            fits[name] = {"slope": None, "bias": None, "corr": None}
            continue
        slope, bias = np.polyfit(err, act, 1)
        fits[name] = {"slope": float(slope), "bias": float(bias), "corr": float(np.corrcoef(err, act)[0, 1])}
    return {"row": row, "seed": seed, "profile": profile, "env_id": env_id(cfg.learner, connector, version),
            "connector": connector, "episodes": episodes, "near_steps": int(near.sum()),
            "fit": fits, "operator_slope": operator_slopes(env),
            "success_rate": float(np.mean([r["success"] for r in rollouts])), "rollouts": rollouts,
            "operator_amp_steps": operator_amp_steps(row, seed, episodes, connector) if cfg.structured else None}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("row")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--profile", default="paper")
    parser.add_argument("--episodes", type=int, default=10)
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("--connector", default="handd", choices=sorted(CONNECTORS),
                        help="roll out on this connector (the unseen ones test zero-shot transfer)")
    args = parser.parse_args()
    th.set_num_threads(args.threads)
    record = measure(args.row, args.seed, args.profile, args.episodes, args.connector)
    for name, fit in record["fit"].items():
        if fit["slope"] is None:
            print(f"{name}: fewer than 3 steps near the slot axis, no fit")
            continue
        print(f"{name}: slope {fit['slope']:+.4f}/unit (operator {record['operator_slope'][name]:+.4f}), "
              f"bias {fit['bias']:+.4f}, corr {fit['corr']:.2f}")
    print(f"success {record['success_rate']:.2f}; AMP2 steps {[r['amp_steps'] for r in record['rollouts']]} "
          f"(scripted expert: {record['operator_amp_steps']})")
    key = lambda r: (r["row"], r["seed"], r["profile"], r.get("connector", "handd"))  # noqa: E731
    same = lambda r: key(r) == key(record)  # noqa: E731
    merge_results("policy_gain", [record], same)


if __name__ == "__main__":
    main()
