"""Drive a ShareRL env live and record demonstrations.

A window shows the wrist image (enlarged) with the force readout; keys w/s a/d r/f q/e move
x, y, z, c (held = intervene), ``n`` ends the episode, ``Esc`` quits. With ``--device
spacemouse`` the puck drives while its button is held. Recorded episodes (executed actions)
are written as a Minari dataset with ``--record``.

    python -m share_rl_envs.hil.teleop --env ShareRL/HanDD-AMP-v1 --device keyboard --record data/ --episodes 5
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path

import numpy as np


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--env", default="ShareRL/HanDD-AMP-v1")
    parser.add_argument("--device", choices=("keyboard", "spacemouse"), default="keyboard")
    parser.add_argument("--episodes", type=int, default=5)
    parser.add_argument("--record", type=Path, default=None, help="write a Minari dataset under this folder")
    parser.add_argument("--dataset-id", default=None)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    if not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        raise SystemExit("teleop needs a display (DISPLAY is unset). For scripted demos without one, run "
                         "python -m share_rl_envs.hil.generate")
    import cv2
    import gymnasium as gym

    import share_rl_envs  # noqa: F401
    from share_rl_envs.hil.datasets import Episode, _info_subset, write_dataset
    from share_rl_envs.hil.devices import KeyboardOperator, SpaceMouseOperator
    from share_rl_envs.hil.generate import dataset_id_for
    from share_rl_envs.hil.intervention import InterventionWrapper

    operator = KeyboardOperator() if args.device == "keyboard" else SpaceMouseOperator()
    env = InterventionWrapper(gym.make(args.env), operator)
    dim = env.action_space.shape[0]
    episodes = []
    for i in range(args.episodes):
        obs, info = env.reset(seed=args.seed + i)
        ep = Episode(args.seed + i, [obs], [], [], [], [], [_info_subset(info, dim)])
        done, quit_ = False, False
        while not done:
            image = cv2.resize(obs["image"], (384, 384), interpolation=cv2.INTER_NEAREST)[:, :, ::-1].copy()
            fz = obs["wrench"][-1][2]
            cv2.putText(image, f"ep {i}  Fz {fz:5.1f} N  t {info['cycle_time']:4.1f}s  {info['primitive']}", (6, 18),
                        cv2.FONT_HERSHEY_SIMPLEX, 0.45, (255, 255, 255), 1, cv2.LINE_AA)
            cv2.imshow("ShareRL teleop", image)
            key = cv2.waitKey(100) & 0xFF  # 10 Hz, the policy rate
            if key == 27:
                quit_ = True
                break
            if key == ord("n"):
                break
            if key != 255 and isinstance(operator, KeyboardOperator):
                operator.feed(chr(key))
            obs, reward, terminated, truncated, info = env.step(np.zeros(dim, dtype=np.float32))
            for seq, value in ((ep.observations, obs), (ep.actions, info["executed_action"]), (ep.rewards, reward),
                               (ep.terminations, terminated), (ep.truncations, truncated),
                               (ep.infos, _info_subset(info, dim))):
                seq.append(value)
            done = terminated or truncated
        if ep.actions and done:
            episodes.append(ep)
            print(f"episode {i}: success={info['is_success']} cycle={info['cycle_time']:.1f}s")
        if quit_:
            break
    cv2.destroyAllWindows()
    if args.record and episodes:
        dataset_id = args.dataset_id or dataset_id_for(args.env, "teleop")
        print("wrote", write_dataset(episodes, dataset_id, args.record, args.env, description="teleoperated demos"))


if __name__ == "__main__":
    main()
