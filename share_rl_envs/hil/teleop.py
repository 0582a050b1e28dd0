"""Drive a ShareRL env live and record demonstrations.

A pygame window shows the wrist camera image (or, for envs without one or with ``--view
scene``, the scene camera), enlarged, with the force readout. Keys w/s a/d r/f q/e move x, y,
z, c while held (held = intervene; axes the env does not learn are masked out), ``n`` ends the
episode without keeping it, ``Esc`` or closing the window quits. With ``--device spacemouse``
the puck drives while its button is held. Finished episodes (executed actions) are written as
a Minari dataset with ``--record``.

Needs a display (on a machine without one: ``xvfb-run python -m share_rl_envs.hil.teleop ...``),
pygame (``pip install "pygame>=2.5"``; nothing else in the package imports it) and MuJoCo on its
display backend: leave ``MUJOCO_GL`` unset (or ``glfw``), as ``MUJOCO_GL=egl`` cannot share a
process with an X11 window.

    python -m share_rl_envs.hil.teleop --env ShareRL/HanDD-AMP-v3 --device keyboard --record data/ --episodes 5
"""

from __future__ import annotations

import argparse
from collections.abc import Callable
from pathlib import Path

import numpy as np

from share_rl_envs.core.validation import positive_int_argument
from share_rl_envs.registration import env_id
from share_rl_envs.viewer import NO_DISPLAY, DisplayError, FrameWindow, has_display  # noqa: F401

#: The window's title (tests and window managers find it by this name).
WINDOW_TITLE = "ShareRL teleop"


class TeleopWindow(FrameWindow):
    """The teleop's :class:`~share_rl_envs.viewer.FrameWindow`; a display failure ends the command
    (``SystemExit`` with the message saying what to do).

    :param title: window title.
    :param size: side of the (square) window in pixels.
    :param fps: frames, and so control steps, per second; 0 = no wait.
    """

    def __init__(self, title: str = WINDOW_TITLE, size: int = 384, fps: float = 10.0) -> None:
        try:
            super().__init__(title, size, fps)
        except DisplayError as error:
            raise SystemExit(str(error)) from error


#: The env teleoperated by default: the newest HanDD-AMP id.
DEFAULT_ENV_ID = env_id("handd", "AMP")

def _frame(env, obs, view: str) -> np.ndarray:
    if view == "wrist":
        return np.asarray(obs["image"])
    frame = env.render()
    return np.zeros((64, 64, 3), np.uint8) if frame is None else np.asarray(frame)


def teleoperate(env, operator, window: TeleopWindow, episodes: int = 5, seed: int = 0, view: str = "auto",
                log: Callable[[str], None] = print) -> list:
    """Run ``episodes`` live episodes on ``env`` (an :class:`InterventionWrapper` around ``operator``).

    The policy action is zero, so the env moves only while the person intervenes. Ctrl-C ends the
    session like ``Esc`` does: the finished episodes are kept.

    :param env: the wrapped env; with ``view="scene"`` made with ``render_mode="rgb_array"``.
    :param operator: its operator; a :class:`~share_rl_envs.hil.devices.KeyboardOperator` gets the window's keys.
    :param window: where frames go and keys come from.
    :param episodes: episodes to run (reset seeds ``seed``, ``seed + 1``, ...).
    :param seed: first reset seed.
    :param view: ``"wrist"`` (the observation's image), ``"scene"`` (``env.render()``) or ``"auto"``
        (wrist when the observation has an image).
    :param log: where one line per finished episode goes.
    :returns: the finished episodes (ended by the env, not by ``n`` or quitting), as
        :class:`~share_rl_envs.hil.datasets.Episode`.
    """
    from share_rl_envs.hil.datasets import Episode, _info_subset
    from share_rl_envs.hil.devices import KeyboardOperator

    if view not in ("auto", "wrist", "scene"):
        raise ValueError(f"view must be 'auto', 'wrist' or 'scene', got {view!r}")
    if view == "auto":
        view = "wrist" if "image" in getattr(env.observation_space, "spaces", {}) else "scene"
    keyboard = operator if isinstance(operator, KeyboardOperator) else None
    dim = env.action_space.shape[0]
    finished = []
    quit_ = False
    try:
        for i in range(episodes):
            obs, info = env.reset(seed=seed + i)
            ep = Episode(seed + i, [obs], [], [], [], [], [_info_subset(info, dim)])
            done = ended = False
            while not done:
                fz = float(np.asarray(obs["wrench"])[-1][2]) if isinstance(obs, dict) and "wrench" in obs else 0.0
                status = (f"ep {i}  Fz {fz:5.1f} N  t {info.get('cycle_time', 0.0):4.1f}s  {info.get('primitive', '')}"
                          + ("  [intervening]" if info.get("intervention") else ""))
                window.show(_frame(env, obs, view), status)
                for kind, key in window.events():
                    if kind == "quit" or (kind == "down" and key == "escape"):
                        quit_ = True
                    elif kind == "down" and key == "n":
                        ended = True
                    elif keyboard is not None:
                        (keyboard.press if kind == "down" else keyboard.release)(key)
                if quit_ or ended:
                    break
                obs, reward, terminated, truncated, info = env.step(np.zeros(dim, dtype=np.float32))
                for seq, value in ((ep.observations, obs), (ep.actions, info["executed_action"]), (ep.rewards, reward),
                                   (ep.terminations, terminated), (ep.truncations, truncated),
                                   (ep.infos, _info_subset(info, dim))):
                    seq.append(value)
                done = terminated or truncated
                window.tick()
            if done:
                finished.append(ep)
                log(f"episode {i}: success={bool(info['is_success'])} cycle={info['cycle_time']:.1f}s "
                    f"steps={len(ep.actions)} intervened={sum(bool(x['intervention']) for x in ep.infos[1:])}")
            if quit_:
                break
    except KeyboardInterrupt:
        log(f"interrupted: keeping the {len(finished)} finished episode(s)")
    return finished



def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0],
                                     epilog="Without a display: xvfb-run python -m share_rl_envs.hil.teleop ... "
                                            "Recorded datasets open with Minari via MINARI_DATASETS_PATH=<--record> "
                                            "minari show <dataset id>.")
    parser.add_argument("--env", default=DEFAULT_ENV_ID)
    parser.add_argument("--device", choices=("keyboard", "spacemouse"), default="keyboard")
    parser.add_argument("--episodes", type=positive_int_argument, default=5)
    parser.add_argument("--record", type=Path, default=None, help="write a Minari dataset under this folder")
    parser.add_argument("--dataset-id", default=None, help="default: sharerl/<env>/teleop-v0")
    parser.add_argument("--overwrite", action="store_true", help="replace an existing dataset of that id")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--view", choices=("auto", "wrist", "scene"), default="auto",
                        help="camera shown: wrist image or scene render (auto: wrist when the env has one)")
    parser.add_argument("--fps", type=float, default=10.0, help="control steps per second (default 10, the policy "
                                                                "rate; 0 = as fast as possible)")
    parser.add_argument("--max-steps", type=positive_int_argument, default=None,
                        help="end (truncate) each episode after this many steps (default: the env's own limit)")
    args = parser.parse_args(argv)
    if not has_display():
        raise SystemExit(f"{NO_DISPLAY}. For scripted demos without one, run share-rl demos")
    import gymnasium as gym

    import share_rl_envs  # noqa: F401
    from share_rl_envs.hil.datasets import minari_hint, write_dataset
    from share_rl_envs.hil.devices import KeyboardOperator, SpaceMouseOperator
    from share_rl_envs.hil.generate import dataset_id_for
    from share_rl_envs.hil.intervention import InterventionWrapper

    dataset_id = args.dataset_id or dataset_id_for(args.env, "teleop")
    if args.record and (args.record / dataset_id).exists() and not args.overwrite:  # before the person's work
        parser.error(f"dataset {dataset_id!r} already exists under {args.record}; pass --overwrite to replace it "
                     "or --dataset-id to name another")
    operator = KeyboardOperator() if args.device == "keyboard" else SpaceMouseOperator()
    make_kwargs = {"max_episode_steps": args.max_steps} if args.max_steps else {}
    env = InterventionWrapper(gym.make(args.env, render_mode="rgb_array", **make_kwargs), operator)
    try:
        window = TeleopWindow(fps=args.fps)  # opened last: keys pressed once it shows reach the first step
        try:
            episodes = teleoperate(env, operator, window, args.episodes, args.seed, args.view)
        finally:
            window.close()
    finally:
        env.close()
    if args.record and episodes:
        folder = write_dataset(episodes, dataset_id, args.record, args.env, description="teleoperated demos",
                               overwrite=args.overwrite, algorithm_name=f"ShareRL teleoperation ({args.device})")
        print(f"wrote {len(episodes)} episode(s) to {folder}")
        print(f"load with minari: {minari_hint(args.record, dataset_id)}")
    elif args.record:
        print("no finished episode: nothing written")


if __name__ == "__main__":
    main()
