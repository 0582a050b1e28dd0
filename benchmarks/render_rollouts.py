"""Side-by-side GIF of trained policies' evaluation rollouts (default: SHaRe-RL vs SAC_dense) for the README.

    python -m benchmarks.render_rollouts --profile quick --seed 0
    # -> benchmarks/results/insertion_<profile>.gif (one frame per 10 Hz control step, real time)

Loads the final models of ``share-rl table1`` runs; the rollout is deterministic, without
interventions, on the first evaluation seed.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import share_rl_envs  # noqa: F401  (headless GL first)
import cv2
import numpy as np
from PIL import Image

from share_rl.results import RESULTS_DIR
from share_rl.harness.configs import get_row
from share_rl.harness.evaluation import eval_seed
from share_rl.harness.train import RUN_ROOT, run_dir, run_settings
from share_rl_algos.baselines import baseline_class, make_env


def rollout_frames(row: str, seed: int, profile: str, size: int, root: Path = RUN_ROOT) -> tuple[list, dict]:
    cfg = get_row(row)
    folder = run_dir(row, seed, profile, root)
    if not (folder / "model.zip").is_file():
        raise FileNotFoundError(f"no trained model for {row} seed {seed} ({folder}); run "
                                f"`share-rl train {row} --seed {seed} --profile {profile}` first")
    model = baseline_class(cfg.learner).load(folder / "model.zip", device="cpu")
    result = folder / "result.json"
    cfg, encoder, version = run_settings(cfg, json.loads(result.read_text()) if result.is_file() else {})
    env = make_env(cfg.learner, vision=cfg.vision, training=False, seed=seed, encoder=encoder,
                   image_shifts=cfg.image_shifts, version=version, render_mode="rgb_array", render_size=size)
    obs, _ = env.reset(seed=eval_seed(seed, 0))  # the first evaluation start pose
    frames, done, info = [env.render()], False, {}
    while not done:
        obs, _, terminated, truncated, info = env.step(model.predict(obs, deterministic=True)[0])
        frames.append(env.render())
        done = terminated or truncated
    env.close()
    return frames, info


def _label(frame: np.ndarray, text: str) -> np.ndarray:
    frame = np.ascontiguousarray(frame)
    cv2.putText(frame, text, (6, 18), cv2.FONT_HERSHEY_SIMPLEX, 0.45, (255, 255, 255), 1, cv2.LINE_AA)
    return frame


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--profile", default="quick")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--rows", nargs="+", default=["SHaRe-RL", "SAC_dense"])
    parser.add_argument("--size", type=int, default=240, help="frame side in pixels")
    parser.add_argument("--run-root", type=Path, default=RUN_ROOT)
    args = parser.parse_args(argv)
    columns = []
    for row in args.rows:
        frames, info = rollout_frames(row, args.seed, args.profile, args.size, args.run_root)
        outcome = "inserted" if info.get("is_success") else "failed"
        columns.append([_label(f, f"{row}: {outcome} ({info.get('cycle_time', 0):.1f} s)") for f in frames])
    n = max(len(c) for c in columns)
    columns = [c + [c[-1]] * (n - len(c)) for c in columns]
    images = [Image.fromarray(np.concatenate(step, axis=1)) for step in zip(*columns)]
    path = RESULTS_DIR / f"insertion_{args.profile}.gif"
    images[0].save(path, save_all=True, append_images=images[1:], duration=100, loop=0, optimize=True)
    print(f"wrote {path} ({n} frames, {path.stat().st_size / 1e6:.1f} MB)")


if __name__ == "__main__":
    main()
