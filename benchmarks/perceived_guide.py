"""Can a pose read from the frozen encoder's features steer AMP2 on connectors the read-out never saw?

A diagnostic of the zero-shot question, never a learned row: the AMP guide of
:mod:`share_rl_envs.tasks.oracles` (proportional on x, y and c, what AMP2 has to learn) driven by a pose
*perceived* from the wrist image instead of the sim's true pose. The perception is the shipped encoder's
feature map read out by a spatial-embedding head (:func:`benchmarks.encoder_probe.fit_readout`, the
policy's own head plus a linear layer) fitted on frames of the states AMP2 visits (:func:`amp2_poses`:
the poses along rollouts of a noisy privileged guide on HanDD, from AMP2's start 15-25 mm off the slot
to inside it, rendered again with the connector and looks at hand) of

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
failures (by outcome), readout_mae and readout_bias (x mm, y mm, c deg: perceived minus true) over all
the rollouts' steps and, ``near_slot_*``, over the steps within ``NEAR_SLOT_MM`` of the slot axis}.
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
from share_rl_envs.sim.insertion_sim import InsertionSim, SimConfig
from share_rl_envs.sim.procedural import HELD_OUT, Looks, random_connector
from share_rl_envs.sim.scene import SceneConfig
from share_rl_envs.tasks.oracles import AMPGuide, to_env_action

from benchmarks.encoder_probe import fit_readout
from benchmarks.operators import mean_or_none, outcome_of
from share_rl.results import write_results

CONNECTORS_TESTED = ("handd", "wide", "twin_key")
GUIDES = ("privileged", "handd", "procedural")
#: Steps whose plug is within this of the slot axis (x, y) count as near the slot, mm.
NEAR_SLOT_MM = 2.0


def amp2_poses(n: int, seed: int, noise: float = 0.3) -> np.ndarray:
    """``n`` task-frame TCP poses (x, y, z, rotation vector; m, rad) that AMP2 visits on HanDD: every step of
    rollouts of the privileged guide with a gain drawn per rollout (0.5-1.5x) and Gaussian action noise
    (``noise``, in action units), so the states spread beyond the guide's own path."""
    rng = np.random.default_rng(seed)
    env = gym.make(env_id("handd", "AMP"), vision=False)
    guide, poses, episode = AMPGuide(), [], 0
    while len(poses) < n:
        env.reset(seed=seed + episode)
        sim, done, gain = env.unwrapped.sim, False, rng.uniform(0.5, 1.5)
        while not done and len(poses) < n:
            poses.append(sim.tcp_pose6())
            action = gain * to_env_action(env, guide.twist(env)) + rng.normal(0.0, noise, 3)
            _, _, terminated, truncated, _ = env.step(np.clip(action, -1, 1).astype(np.float32))
            done = terminated or truncated
        episode += 1
    env.close()
    return np.array(poses)


def render_poses(poses: np.ndarray, connectors, per_connector: int, seed: int, looks: bool) -> tuple:
    """Wrist frames of each pose (the connector changing every ``per_connector`` frames, from the
    ``connectors()`` iterator; randomized looks with ``looks``) and their (x mm, y mm, c deg) labels."""
    rng = np.random.default_rng(seed)
    images = np.empty((len(poses), 128, 128, 3), np.uint8)
    sim = randomizer = None
    for i, pose in enumerate(poses):
        if i % per_connector == 0:
            if sim is not None:
                sim.close()
            sim = InsertionSim(SimConfig(scene=SceneConfig(connector=next(connectors))))
            randomizer = Looks(sim.model) if looks else None
        if randomizer is not None:
            randomizer.apply(rng)
        sim.reset(tuple(pose[:3]), pose[3:])
        images[i] = sim.render("wrist_cam", 128, 128)
    sim.close()
    labels = np.column_stack([poses[:, 0] * 1e3, poses[:, 1] * 1e3, np.degrees(poses[:, 5])]).astype(np.float32)
    return images, labels


class PerceivedPose:
    """``pose(image) -> (x m, y m, c rad)`` from an encoder and a read-out of (x mm, y mm, c deg)."""

    def __init__(self, encoder, readout) -> None:
        self.encoder, self.readout = encoder, readout

    def __call__(self, image: np.ndarray) -> np.ndarray:
        features = th.as_tensor(encode_images(self.encoder, image[None]))
        with th.no_grad():
            x_mm, y_mm, c_deg = self.readout({FEATURE_KEY: features})[0].tolist()
        return np.array([x_mm * 1e-3, y_mm * 1e-3, np.radians(c_deg)])


def rollout(env: gym.Env, guide: AMPGuide, perceive: PerceivedPose | None, seed: int) -> tuple:
    """One episode; returns the last info, whether it truncated, the per-step (perceived - true) errors
    (x mm, y mm, c deg) and the true (x, y, c) poses (m, rad)."""
    obs, info = env.reset(seed=seed)
    sim = env.unwrapped.sim
    errors, poses, done, truncated = [], [], False, False
    while not done:
        true = sim.tcp_pose6()[[0, 1, 5]]
        pose = true if perceive is None else perceive(obs["image"])
        errors.append((pose - true) * [1e3, 1e3, np.degrees(1.0)])
        poses.append(true)
        x, y, c = pose
        twist = np.array([-guide.gain * x, -guide.gain * y, 0.0, 0.0, 0.0, -guide.yaw_gain * c])
        obs, _, terminated, truncated, info = env.step(to_env_action(env, twist))
        done = terminated or truncated
    return info, truncated, errors, np.array(poses)


def evaluate(connector: str, guide_name: str, perceive: PerceivedPose | None, episodes: int, seed: int) -> dict:
    """Run one guide for ``episodes`` seeded rollouts on ``connector``'s newest AMP env."""
    eid = env_id(connector, "AMP")
    env = gym.make(eid)
    guide = AMPGuide()
    success, cycle, outcomes, errors, near = [], [], [], [], []
    for k in range(episodes):
        info, truncated, errs, true = rollout(env, guide, perceive, seed + k)
        success.append(bool(info["is_success"]))
        cycle.append(info["cycle_time"])
        outcomes.append(outcome_of(info, truncated))
        errors.extend(errs)
        near.extend(np.hypot(true[:, 0], true[:, 1]) * 1e3 < NEAR_SLOT_MM)
    env.close()
    success, cycle, errors, near = np.array(success), np.array(cycle), np.array(errors), np.array(near)
    axes = ("x_mm", "y_mm", "c_deg")

    def stats(e: np.ndarray) -> dict:
        return {"mae": dict(zip(axes, np.abs(e).mean(0).tolist())) if len(e) else None,
                "bias": dict(zip(axes, e.mean(0).tolist())) if len(e) else None}

    every, close = stats(errors), stats(errors[near])
    return {"env_id": eid, "connector": connector, "guide": guide_name, "privileged": perceive is None,
            "episodes": episodes, "success_rate": float(success.mean()),
            "cycle_time_s": mean_or_none(cycle[success]), "cycle_time_all_s": float(cycle.mean()),
            "failures": {o: outcomes.count(o) for o in sorted(set(outcomes)) if o != "success"},
            "readout_mae": every["mae"], "readout_bias": every["bias"], "near_slot_steps": int(near.sum()),
            "near_slot_readout_mae": close["mae"], "near_slot_readout_bias": close["bias"]}


def _rounded(values: dict | None) -> dict | None:
    return None if values is None else {k: round(v, 2) for k, v in values.items()}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--episodes", type=int, default=20)
    parser.add_argument("--frames", type=int, default=3000, help="AMP2 frames each read-out is fitted on")
    parser.add_argument("--per-connector", type=int, default=40, help="frames per procedural connector")
    parser.add_argument("--steps", type=int, default=3000, help="read-out fitting steps")
    parser.add_argument("--seed", type=int, default=1234, help="frames' and fitting seed")
    parser.add_argument("--rollout-seed", type=int, default=0, help="first reset seed of the rollouts")
    args = parser.parse_args()
    encoder = load_encoder()
    held_out = HELD_OUT + tuple(CONNECTORS[c] for c in CONNECTORS_TESTED[1:] if CONNECTORS[c] not in HELD_OUT)
    t0 = time.perf_counter()
    # shuffled, so each procedural connector's frames come from all over AMP2's states, not from one rollout
    poses = np.random.default_rng(args.seed).permutation(amp2_poses(args.frames, args.seed))
    print(f"{len(poses)} AMP2 poses from noisy privileged rollouts, {time.perf_counter() - t0:.0f} s", flush=True)
    procedural = np.random.default_rng(args.seed + 100)
    sources = {"handd": (iter(lambda: CONNECTORS["handd"], None), len(poses), False),
               "procedural": (iter(lambda: random_connector(procedural, held_out), None), args.per_connector, True)}
    fitted = {}
    for name, (connectors, per_connector, looks) in sources.items():
        t0 = time.perf_counter()
        images, labels = render_poses(poses, connectors, per_connector, args.seed, looks)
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
                  f"mae {_rounded(r['readout_mae'])} near the slot {_rounded(r['near_slot_readout_mae'])}  "
                  f"bias {_rounded(r['readout_bias'])} near {_rounded(r['near_slot_readout_bias'])}  "
                  f"failures {r['failures']}  {time.perf_counter() - t0:.0f} s", flush=True)
    print("wrote", write_results("perceived_guide", records,
                                 guide="AMPGuide on x, y, c; the pose true (privileged) or read from the image",
                                 encoder="the shipped default (share_rl_algos.vision.resnet.DEFAULT_WEIGHTS)"))


if __name__ == "__main__":
    main()
