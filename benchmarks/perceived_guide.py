"""Can a pose read from the frozen encoder's features steer AMP2 on connectors the read-out never saw?

A diagnostic of the zero-shot question, never a learned row: the AMP guide of
:mod:`share_rl_envs.tasks.oracles` (proportional on x, y and c, what AMP2 has to learn) driven by a pose
*perceived* from the wrist image instead of the sim's true pose. The perception is the shipped encoder's
feature map read out by a spatial-embedding head (:func:`benchmarks.encoder_probe.fit_readout`, the
policy's own head plus a linear layer) fitted on near-slot frames of

- ``handd``: the HanDD connector, as a SHaRe-RL policy trained on HanDD learns to read it;
- ``procedural``: procedurally drawn connectors (randomized looks, never Wide, TwinKey or anything like
  them), the encoder's own pretraining distribution.

Each guide runs 20 seeded rollouts (the same seeds for every guide) on the HanDD, Wide and TwinKey
AMP envs, beside the guide reading the true pose (``privileged``, the sim's floor). If the
procedural read-out inserts where the HanDD one parks the plug at a bias, a policy given a pose
fitted that way (or trained to read the image as that head does) has a route to zero-shot transfer;
if it fails on HanDD too, its per-frame error is what stops it.

    python -m benchmarks.perceived_guide [--episodes 20] [--frames 3000]

Writes ``results/perceived_guide.json``: records {env_id, connector, guide, readout_fitted_on,
train_frames, episodes, success_rate, cycle_time_s (the paper's, successes), cycle_time_all_s,
failures (by outcome), readout_mae and readout_bias along the rollouts' steps (x mm, y mm, c deg:
perceived minus true)}.
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym
import numpy as np
import torch as th

import share_rl_envs  # noqa: F401  (headless GL before mujoco)
from share_rl_algos.vision import load_encoder
from share_rl_algos.vision.features import FEATURE_KEY, encode_images
from share_rl_envs.registration import env_id
from share_rl_envs.sim.connectors import CONNECTORS
from share_rl_envs.sim.procedural import HELD_OUT
from share_rl_envs.tasks.oracles import AMPGuide, to_env_action

from benchmarks.encoder_probe import collect_near_slot, collect_near_slot_procedural, fit_readout
from benchmarks.operators import mean_or_none, outcome_of
from share_rl.results import write_results

CONNECTORS_TESTED = ("handd", "wide", "twin_key")
GUIDES = ("privileged", "handd", "procedural")


class PerceivedPose:
    """``pose(image) -> (x m, y m, c rad)`` from an encoder and a read-out of (x mm, y mm, c deg)."""

    def __init__(self, encoder, readout) -> None:
        self.encoder, self.readout = encoder, readout

    def __call__(self, image: np.ndarray) -> np.ndarray:
        features = th.as_tensor(encode_images(self.encoder, image[None]))
        with th.no_grad():
            x_mm, y_mm, c_deg = self.readout({FEATURE_KEY: features})[0].tolist()
        return np.array([x_mm * 1e-3, y_mm * 1e-3, np.radians(c_deg)])


def rollout(env: gym.Env, guide: AMPGuide, perceive: PerceivedPose | None, seed: int) -> tuple[dict, bool, list]:
    """One episode; returns the last info, whether it truncated and the per-step (perceived - true) errors."""
    obs, info = env.reset(seed=seed)
    sim = env.unwrapped.sim
    errors, done, truncated = [], False, False
    while not done:
        true = sim.tcp_pose6()[[0, 1, 5]]
        pose = true if perceive is None else perceive(obs["image"])
        errors.append((pose - true) * [1e3, 1e3, np.degrees(1.0)])
        x, y, c = pose
        twist = np.array([-guide.gain * x, -guide.gain * y, 0.0, 0.0, 0.0, -guide.yaw_gain * c])
        obs, _, terminated, truncated, info = env.step(to_env_action(env, twist))
        done = terminated or truncated
    return info, truncated, errors


def evaluate(connector: str, guide_name: str, perceive: PerceivedPose | None, episodes: int, seed: int) -> dict:
    """Run one guide for ``episodes`` seeded rollouts on ``connector``'s newest AMP env."""
    eid = env_id(connector, "AMP")
    env = gym.make(eid)
    guide = AMPGuide()
    success, cycle, outcomes, errors = [], [], [], []
    for k in range(episodes):
        info, truncated, errs = rollout(env, guide, perceive, seed + k)
        success.append(bool(info["is_success"]))
        cycle.append(info["cycle_time"])
        outcomes.append(outcome_of(info, truncated))
        errors.extend(errs)
    env.close()
    success, cycle, errors = np.array(success), np.array(cycle), np.array(errors)
    axes = ("x_mm", "y_mm", "c_deg")
    return {"env_id": eid, "connector": connector, "guide": guide_name, "privileged": perceive is None,
            "episodes": episodes, "success_rate": float(success.mean()),
            "cycle_time_s": mean_or_none(cycle[success]), "cycle_time_all_s": float(cycle.mean()),
            "failures": {o: outcomes.count(o) for o in sorted(set(outcomes)) if o != "success"},
            "readout_mae": dict(zip(axes, np.abs(errors).mean(0).tolist())),
            "readout_bias": dict(zip(axes, errors.mean(0).tolist()))}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--episodes", type=int, default=20)
    parser.add_argument("--frames", type=int, default=3000, help="near-slot frames each read-out is fitted on")
    parser.add_argument("--per-connector", type=int, default=40, help="frames per procedural connector")
    parser.add_argument("--steps", type=int, default=3000, help="read-out fitting steps")
    parser.add_argument("--seed", type=int, default=1234, help="frames' and fitting seed")
    parser.add_argument("--rollout-seed", type=int, default=0, help="first reset seed of the rollouts")
    args = parser.parse_args()
    th.set_num_threads(max(1, th.get_num_threads()))
    encoder = load_encoder()
    held_out = HELD_OUT + tuple(CONNECTORS[c] for c in CONNECTORS_TESTED[1:] if CONNECTORS[c] not in HELD_OUT)
    fitted = {}
    for name in GUIDES[1:]:
        t0 = time.perf_counter()
        if name == "handd":
            images, labels = collect_near_slot(args.frames, args.seed)
        else:
            images, labels, _ = collect_near_slot_procedural(args.frames, args.seed + 100, args.per_connector,
                                                             held_out=held_out)
        fitted[name] = PerceivedPose(encoder, fit_readout(encode_images(encoder, images), labels, args.steps,
                                                          args.seed))
        print(f"read-out fitted on {name}: {len(labels)} frames, {time.perf_counter() - t0:.0f} s", flush=True)
    records = []
    for connector in CONNECTORS_TESTED:
        for name in GUIDES:
            t0 = time.perf_counter()
            r = evaluate(connector, name, fitted.get(name), args.episodes, args.rollout_seed)
            r.update(readout_fitted_on=None if name == "privileged" else name,
                     train_frames=None if name == "privileged" else args.frames)
            records.append(r)
            print(f"{connector:9s} {name:11s} success {r['success_rate']:.2f}  cycle {r['cycle_time_s']}  "
                  f"mae {({k: round(v, 2) for k, v in r['readout_mae'].items()})}  "
                  f"bias {({k: round(v, 2) for k, v in r['readout_bias'].items()})}  "
                  f"failures {r['failures']}  {time.perf_counter() - t0:.0f} s", flush=True)
    print("wrote", write_results("perceived_guide", records,
                                 guide="AMPGuide on x, y, c; the pose true (privileged) or read from the image",
                                 encoder="the shipped default (share_rl_algos.vision.resnet.DEFAULT_WEIGHTS)"))


if __name__ == "__main__":
    main()
