"""What the policy sees: the full wrist view with the local view marked, the 128 x 128 local view
(``obs["image"]`` of the v3 envs) and one randomly shifted copy, as the training augmentation makes it.

    python -m benchmarks.policy_view
    # -> benchmarks/results/policy_view.png (HanDD, Wide, TwinKey at four AMP2 poses; seconds)

The frames come from the registered envs' own wrist camera (``camera_crop=None`` for the full view,
the default ``LOCAL_VIEW`` for the local one), with the plug teleported to each pose. The shift is
``share_rl_algos.vision.features.shift_images`` with a shift drawn in ``[-4, 4]`` px per axis, as
``encode_observations`` draws them.
"""

from __future__ import annotations

import argparse
import warnings
from dataclasses import dataclass
from pathlib import Path

from share_rl.harness.figures import save_figure  # first: it selects the Agg backend

import gymnasium as gym  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import torch as th  # noqa: E402
from matplotlib.patches import Rectangle  # noqa: E402

from share_rl.results import RESULTS_DIR  # noqa: E402
from share_rl_algos.vision.features import shift_images  # noqa: E402
from share_rl_envs.registration import CONNECTOR_NAMES, OutdatedEnvWarning, env_id  # noqa: E402
from share_rl_envs.sim.scene import LOCAL_VIEW, SceneConfig  # noqa: E402

#: The augmentation's largest shift per axis, px (``encode_observations``' ``max_shift``).
MAX_SHIFT = 4
#: Side of the full-view frame drawn, px (the local view is the env's 128 px).
FULL_PX = 320
DEG = np.pi / 180


@dataclass(frozen=True)
class Pose:
    """A plug pose in AMP2, task frame (origin at the slot's mouth, +z up).

    :param label: the panel title.
    :param position: TCP (plug tip) position, m.
    :param yaw: rotation about z, rad.
    """

    label: str
    position: tuple[float, float, float]
    yaw: float = 0.0


POSES = (
    Pose("AMP2 start, x +20 mm", (20e-3, 0.0, 0.5e-3), 6 * DEG),  # on the housing, at the reset mean's offset
    Pose("5 mm above, (3, -2) mm", (3e-3, -2e-3, 5e-3), -4 * DEG),
    Pose("at the mouth", (0.0, 0.0, 0.3e-3)),
    Pose("8 mm inside", (0.0, 0.0, -8e-3)),
)


def _make(connector: str, **kwargs):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", OutdatedEnvWarning)  # camera_crop=None is v2's view: wanted here
        return gym.make(env_id(connector, "AMP"), **kwargs).unwrapped


def views(connector: str, pose: Pose) -> tuple[np.ndarray, np.ndarray]:
    """The full wrist view (``FULL_PX``) and the policy's local view (the env's ``image_size``) at ``pose``."""
    frames = []
    for env in (_make(connector, camera_crop=None, image_size=FULL_PX), _make(connector)):
        env.sim.reset(pose.position, (0.0, 0.0, pose.yaw))
        frames.append(env.sim.render("wrist_cam", env.image_size, env.image_size))
        env.close()
    return frames[0], frames[1]


def shifted(image: np.ndarray, rng: np.random.Generator) -> tuple[np.ndarray, tuple[int, int]]:
    """``image`` moved by a random ``(dy, dx)`` in ``[-MAX_SHIFT, MAX_SHIFT]``, edges replicated."""
    shift = rng.integers(-MAX_SHIFT, MAX_SHIFT + 1, 2)
    frames = th.as_tensor(image).permute(2, 0, 1)[None]
    out = shift_images(frames, th.as_tensor(shift)[None])[0].permute(1, 2, 0)
    return out.round().clamp(0, 255).to(th.uint8).numpy(), (int(shift[0]), int(shift[1]))


def _mark_local_view(ax, size: int) -> None:
    u, v, side = LOCAL_VIEW
    ax.add_patch(Rectangle(((u - side / 2) * size - 0.5, (v - side / 2) * size - 0.5), side * size, side * size,
                           fill=False, edgecolor="#ff3b30", lw=1.5))


def figure(seed: int = 0, out: Path = RESULTS_DIR / "policy_view.png") -> Path:
    """Draw every connector at every pose: full view (local view marked), local view, shifted copy.

    :param seed: seeds the shifts.
    :param out: the PNG written.
    """
    rng = np.random.default_rng(seed)
    per_row = 2  # poses side by side
    rows = len(CONNECTOR_NAMES) * int(np.ceil(len(POSES) / per_row))
    fig, axes = plt.subplots(rows, 3 * per_row, figsize=(3 * per_row * 1.75, rows * 1.95))
    for i, (connector, name) in enumerate(CONNECTOR_NAMES.items()):
        for j, pose in enumerate(POSES):
            row, col = i * (len(POSES) // per_row) + j // per_row, 3 * (j % per_row)
            full, local = views(connector, pose)
            moved, (dy, dx) = shifted(local, rng)
            titles = (f"{name}: {pose.label}", f"local view, {local.shape[0]} px", f"shifted ({dy:+d}, {dx:+d}) px")
            for k, (image, title) in enumerate(zip((full, local, moved), titles)):
                ax = axes[row, col + k]
                ax.imshow(image, interpolation="nearest" if k else "antialiased")
                ax.set_title(title, fontsize=6.5, fontweight="bold" if k == 0 else "normal")
                ax.set_xticks([])
                ax.set_yticks([])
            _mark_local_view(axes[row, col], full.shape[0])
    u, v, side = LOCAL_VIEW
    fig.suptitle(f"What the policy sees (v3): the full {SceneConfig().camera_fovy:g} deg wrist view with the local "
                 f"view marked (LOCAL_VIEW: centre ({u:g}, {v:g}), side {side:g}),\nthe local view the policy gets "
                 f"(obs['image']) and a randomly shifted copy (augmentation: at most {MAX_SHIFT} px per axis, edges "
                 "replicated)", fontsize=8)
    fig.tight_layout(rect=(0, 0, 1, 0.975))
    return save_figure(fig, out)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--seed", type=int, default=0, help="seeds the random shifts")
    parser.add_argument("--out", type=Path, default=RESULTS_DIR / "policy_view.png")
    args = parser.parse_args(argv)
    print(figure(args.seed, args.out))


if __name__ == "__main__":
    main()
