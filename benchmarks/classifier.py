"""Success classifier lambda(o): trained on the 20 + 20 examples, measured on held-out rollouts.

Held-out frames come from 10 scripted-expert rollouts on unseen seeds; each AMP2 frame is
labelled with the privileged truth "inserted" (the plug below AMP2's exit height, where the
learned termination should fire). Reports frame accuracy, false-positive and false-negative
rates, and how many episodes a false positive would have ended early (before insertion).

    python benchmarks/classifier.py         # writes results/classifier.json
"""

from __future__ import annotations

import argparse
from pathlib import Path

import share_rl_envs  # noqa: F401
import gymnasium as gym
import numpy as np
import torch as th

from share_rl_algos.classifiers import train_success_classifier
from share_rl_algos.common.demos import demo_root_for
from share_rl_envs.hil import InterventionWrapper, ScriptedOperator
from share_rl_envs.hil.generate import generate, load_classifier_examples

from share_rl.results import write_results
from share_rl_envs.registration import env_id

ROOT = Path(__file__).resolve().parents[1]
ENV_ID = env_id("handd", "AMP")


def held_out_frames(episodes: int, seed: int):
    env = InterventionWrapper(gym.make(ENV_ID), ScriptedOperator("expert", seed=seed))
    exit_z = -(env.unwrapped.connector.depth - env.unwrapped.net_params.amp_exit_height)
    frames = []
    for k in range(episodes):
        obs, _ = env.reset(seed=seed + k)
        done = False
        while not done:
            frames.append((k, obs, bool(env.unwrapped.sim.tcp_pose6()[2] < exit_z + 1e-3)))
            obs, _, terminated, truncated, info = env.step(np.zeros(3, np.float32))
            done = terminated or truncated
        frames.append((k, obs, bool(info["is_success"])))  # the final (latched or timed-out) frame
    return frames


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--episodes", type=int, default=10)
    args = parser.parse_args()
    th.set_num_threads(2)
    demo_root = demo_root_for(ENV_ID, ROOT / "runs")
    if not (demo_root / "classifier_examples.npz").is_file():
        generate(demo_root, ENV_ID, demos=20, examples=20, seed=0)
    examples = load_classifier_examples(demo_root / "classifier_examples.npz", env_id=ENV_ID)
    clf = train_success_classifier(examples, gym.make(ENV_ID).observation_space)
    frames = held_out_frames(args.episodes, seed=5000)
    probs = np.array([clf.prob(obs) for _, obs, _ in frames])
    truth = np.array([t for *_, t in frames])
    pred = probs > 0.5
    early = sum(1 for k in {f[0] for f in frames}
                if any(p and not t for (kk, _, t), p in zip(frames, pred) if kk == k))
    record = {
        "examples": int(len(examples["label"])), "held_out_frames": int(len(frames)),
        "held_out_positives": int(truth.sum()), "accuracy": float((pred == truth).mean()),
        "false_positive_rate": float((pred & ~truth).sum() / max(1, (~truth).sum())),
        "false_negative_rate": float((~pred & truth).sum() / max(1, truth.sum())),
        "episodes": args.episodes, "episodes_ended_early_by_false_positive": int(early),
    }
    print(record)
    print("wrote", write_results("classifier", [record]))


if __name__ == "__main__":
    main()
