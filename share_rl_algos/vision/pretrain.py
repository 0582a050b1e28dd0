"""Pretrain the ResNet-10 wrist encoder on simulated wrist images of connectors it will not be tested on.

Images (``--data procedural``, the shipped weights): local views (``share_rl_envs.sim.scene.LOCAL_VIEW``)
of HanDD (``--handd-share`` of them) and of procedurally drawn connectors
(``share_rl_envs.sim.procedural.random_connector``: footprints, depths, keys, latches; a new one every
``--per-connector`` images), each image with randomized looks (colours, textures, lights, camera
mounting; ``Looks``). The zero-shot test connectors (Wide, TwinKey) and anything that resembles them
are never drawn (``procedural.HELD_OUT``). Poses follow the AMP2 phase: the plug resting on or
hovering over the housing, offset like the paper's reset (x from -10 to 32 mm, the 20 mm calibration
offset included; y ~ N(0, 6 mm); yaw ~ N(0, 10 deg)), or inside the slot when aligned.
``--data variants`` is the recipe of the weights shipped before: full wrist views of HanDD with the
named variants mixed in, default looks.

``--objective supervised``: from a frame, regress the plug's offset to the slot (x, y in mm, yaw c
in degrees, height z in mm), privileged labels from the sim. ``--objective contrastive``:
self-supervised SimCLR (NT-Xent over two augmented views of each frame: random shifts and
brightness/contrast jitter), no labels. Which transfers better to what the policy needs, on the
held-out connectors, is measured by ``python -m benchmarks.encoder_probe``. Output: fp16 state dict +
architecture + the training record, < 1 MB.

    python -m share_rl_algos.vision.pretrain [--images 12000] [--epochs 8] [--objective supervised|contrastive]
                                            [--data procedural|variants] [--out assets/weights/NAME.pt]
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np
import torch as th
from torch import nn

import share_rl_envs  # noqa: F401  (headless GL before mujoco)
from share_rl_algos.vision.resnet import DEFAULT_WEIGHTS, STEMS, ResNet10, weights_payload
from share_rl_envs.sim.connectors import CONNECTORS, HANDD
from share_rl_envs.sim.insertion_sim import InsertionSim, SimConfig
from share_rl_envs.sim.procedural import HELD_OUT, Looks, random_connector
from share_rl_envs.sim.scene import SceneConfig


def amp2_pose(rng: np.random.Generator, clearance: float = 0.2e-3) -> tuple[tuple, np.ndarray]:
    """A plug pose of the AMP2 phase: resting on / hovering over the housing, or inside the slot when aligned."""
    rot = np.radians(rng.normal(0.0, [1.5, 1.5, 10.0]))
    if rng.random() < 0.2:  # inside the slot: aligned within the clearance
        x, y = rng.normal(0.0, clearance, 2)
        rot[2] = np.radians(rng.normal(0.0, 0.5))
        return (x, y, rng.uniform(-16e-3, 0.0)), rot
    x, y = rng.uniform(-10e-3, 32e-3), rng.normal(0.0, 6e-3)
    return (x, y, rng.uniform(0.3e-3, 6e-3) if rng.random() < 0.7 else rng.uniform(6e-3, 15e-3)), rot


def collect_procedural(n: int, seed: int, size: int = 128, handd_share: float = 0.3, per_connector: int = 40,
                       held_out=HELD_OUT) -> tuple[np.ndarray, np.ndarray, dict]:
    """``n`` local-view frames of HanDD and of procedural connectors (never ``held_out``), randomized looks.

    :returns: images ``(n, size, size, 3)`` uint8, labels ``(n, 4)`` (x mm, y mm, c deg, z mm) and a recipe record.
    """
    rng = np.random.default_rng(seed)
    images = np.empty((n, size, size, 3), np.uint8)
    labels = np.empty((n, 4), np.float32)
    handd_sim = InsertionSim(SimConfig(scene=SceneConfig(connector=HANDD)))
    handd_looks = Looks(handd_sim.model)
    sim, looks, left, drawn = None, None, 0, []
    for i in range(n):
        if rng.random() < handd_share:
            current, current_looks = handd_sim, handd_looks
        else:
            if left == 0:
                if sim is not None:
                    sim.close()
                spec = random_connector(rng, held_out, name=f"procedural{len(drawn)}")
                drawn.append(spec)
                sim = InsertionSim(SimConfig(scene=SceneConfig(connector=spec)))
                looks, left = Looks(sim.model), per_connector
            current, current_looks, left = sim, looks, left - 1
        current_looks.apply(rng)
        (x, y, z), rot = amp2_pose(rng)
        current.reset((x, y, z), rot)
        images[i] = current.render("wrist_cam", size, size)
        labels[i] = (x * 1e3, y * 1e3, np.degrees(rot[2]), z * 1e3)
    for s in (handd_sim, sim):
        if s is not None:
            s.close()
    recipe = {"data": "procedural", "handd_share": handd_share, "per_connector": per_connector,
              "procedural_connectors": len(drawn), "held_out": [c.name for c in held_out],
              "footprints_mm": [[round(c.size_x * 1e3, 1), round(c.size_y * 1e3, 1)] for c in drawn]}
    return images, labels, recipe


def collect(n: int, seed: int, size: int = 128) -> tuple[np.ndarray, np.ndarray]:
    """The earlier recipe (``--data variants``): full wrist views, mostly HanDD, the variants mixed in."""
    rng = np.random.default_rng(seed)
    sims = [InsertionSim(SimConfig(scene=SceneConfig(connector=c, camera_crop=None))) for c in CONNECTORS.values()]
    images = np.empty((n, size, size, 3), np.uint8)
    labels = np.empty((n, 4), np.float32)
    for i in range(n):
        sim = sims[i % len(sims)] if rng.random() < 0.3 else sims[0]  # mostly HanDD, some variants
        x, y = rng.normal(0.0, 12e-3), rng.normal(0.0, 8e-3)
        z = rng.uniform(0.5e-3, 15e-3) if rng.random() < 0.8 else rng.uniform(-10e-3, 0.0)
        if z < 0:
            x, y = rng.normal(0, 0.3e-3), rng.normal(0, 0.3e-3)  # inside the slot only when aligned
        rot = np.radians(rng.normal(0.0, [4.0, 4.0, 15.0]))
        sim.reset((x, y, z), rot)
        images[i] = sim.render("wrist_cam", size, size)
        labels[i] = (x * 1e3, y * 1e3, np.degrees(rot[2]), z * 1e3)
    for sim in sims:
        sim.close()
    return images, labels


def train(images: np.ndarray, labels: np.ndarray, epochs: int, seed: int, val_fraction: float = 0.15,
          arch: dict | None = None) -> tuple[ResNet10, dict]:
    """Supervised pretraining: regress (x, y, c, z) from a frame; reports the validation MAE per epoch.

    :param arch: ``ResNet10`` constructor arguments (the architecture).
    """
    th.manual_seed(seed)
    n_val = int(len(images) * val_fraction)
    x = th.as_tensor(images).permute(0, 3, 1, 2)
    scale = th.as_tensor(labels[n_val:].std(axis=0) + 1e-6)
    y = th.as_tensor(labels) / scale
    encoder = ResNet10(**(arch or {}))
    head = nn.Sequential(nn.AdaptiveAvgPool2d(1), nn.Flatten(), nn.Linear(encoder.out_channels, 4))
    params = list(encoder.parameters()) + list(head.parameters())
    opt = th.optim.AdamW(params, lr=2e-3, weight_decay=1e-4)
    sched = th.optim.lr_scheduler.OneCycleLR(opt, max_lr=2e-3, total_steps=epochs * ((len(x) - n_val) // 64 + 1))
    history = []
    for epoch in range(epochs):
        encoder.train(), head.train()
        perm = th.randperm(len(x) - n_val) + n_val
        losses = []
        for batch in perm.split(64):
            xb = x[batch]
            shift = th.randint(-4, 5, (2,))  # random-shift augmentation (pad-and-crop style)
            xb = th.roll(xb, shifts=(int(shift[0]), int(shift[1])), dims=(2, 3))
            loss = nn.functional.smooth_l1_loss(head(encoder(xb)), y[batch])
            opt.zero_grad()
            loss.backward()
            opt.step()
            sched.step()
            losses.append(loss.item())
        encoder.eval(), head.eval()
        with th.no_grad():
            pred = th.cat([head(encoder(xb)) for xb in x[:n_val].split(128)]) * scale
        mae = (pred - th.as_tensor(labels[:n_val])).abs().mean(0).tolist()
        history.append({"epoch": epoch, "train_loss": float(np.mean(losses)), "val_mae": dict(zip(("x_mm", "y_mm", "c_deg", "z_mm"), mae))})
        print(json.dumps(history[-1]), flush=True)
    return encoder, {"history": history, "label_std": dict(zip(("x_mm", "y_mm", "c_deg", "z_mm"), scale.tolist()))}


def augment(x: th.Tensor, max_shift: int = 8) -> th.Tensor:
    """One random view per image: a shift (roll) and brightness/contrast jitter, in the uint8 range."""
    n = len(x)
    dy, dx = (int(v) for v in th.randint(-max_shift, max_shift + 1, (2,)))
    x = th.roll(x.float(), shifts=(dy, dx), dims=(2, 3))
    gain = 1.0 + 0.2 * (th.rand(n, 1, 1, 1) - 0.5) * 2
    offset = 20.0 * (th.rand(n, 1, 1, 1) - 0.5) * 2
    mean = x.mean(dim=(1, 2, 3), keepdim=True)
    return ((x - mean) * gain + mean + offset).clamp(0, 255)


def nt_xent(z1: th.Tensor, z2: th.Tensor, temperature: float = 0.1) -> th.Tensor:
    """SimCLR's loss: each view must pick its partner among the 2N - 1 other views of the batch."""
    z = nn.functional.normalize(th.cat([z1, z2]), dim=1)
    sim = z @ z.T / temperature
    sim.fill_diagonal_(float("-inf"))
    n = len(z1)
    target = th.cat([th.arange(n, 2 * n), th.arange(0, n)])
    return nn.functional.cross_entropy(sim, target)


def train_contrastive(images: np.ndarray, epochs: int, seed: int, batch_size: int = 128,
                      arch: dict | None = None) -> tuple[ResNet10, dict]:
    """Self-supervised SimCLR pretraining (labels unused); reports the loss per epoch.

    :param arch: ``ResNet10`` constructor arguments (the architecture).
    """
    th.manual_seed(seed)
    x = th.as_tensor(images).permute(0, 3, 1, 2)
    encoder = ResNet10(**(arch or {}))
    head = nn.Sequential(nn.AdaptiveAvgPool2d(1), nn.Flatten(), nn.Linear(encoder.out_channels, 128), nn.ReLU(),
                         nn.Linear(128, 64))
    params = list(encoder.parameters()) + list(head.parameters())
    opt = th.optim.AdamW(params, lr=2e-3, weight_decay=1e-4)
    sched = th.optim.lr_scheduler.OneCycleLR(opt, max_lr=2e-3, total_steps=epochs * (len(x) // batch_size + 1))
    history = []
    for epoch in range(epochs):
        encoder.train(), head.train()
        losses = []
        for batch in th.randperm(len(x)).split(batch_size):
            if len(batch) < 2:
                continue
            loss = nt_xent(head(encoder(augment(x[batch]))), head(encoder(augment(x[batch]))))
            opt.zero_grad()
            loss.backward()
            opt.step()
            sched.step()
            losses.append(loss.item())
        history.append({"epoch": epoch, "train_loss": float(np.mean(losses))})
        print(json.dumps(history[-1]), flush=True)
    encoder.eval()
    return encoder, {"history": history, "objective": "contrastive"}


WEIGHTS_DIR = Path(__file__).resolve().parents[2] / "assets" / "weights"


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--images", type=int, default=12000)
    parser.add_argument("--epochs", type=int, default=8)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--objective", choices=("supervised", "contrastive"), default="supervised")
    parser.add_argument("--data", choices=("procedural", "variants"), default="procedural",
                        help="procedural: local views of HanDD and drawn connectors, random looks (default); "
                             "variants: the earlier recipe (full views, HanDD + the named variants)")
    parser.add_argument("--handd-share", type=float, default=0.3, help="share of HanDD images (procedural data)")
    parser.add_argument("--per-connector", type=int, default=40, help="images per drawn connector (procedural data)")
    # BatchNorm and the 4 x 4 patchify stem fold into a fast inference network (ResNet10.fused)
    parser.add_argument("--norm", choices=("group", "batch"), default="batch", help="normalisation (default: batch)")
    parser.add_argument("--stem", choices=STEMS, default="patch4", help="the stem (default: patch4)")
    parser.add_argument("--out", type=Path, default=WEIGHTS_DIR / DEFAULT_WEIGHTS[-1],
                        help="weights file (default: the shipped one, which load_encoder() reads)")
    args = parser.parse_args(argv)
    th.set_num_threads(max(1, th.get_num_threads()))
    arch = {"norm": args.norm, "stem": args.stem}
    t0 = time.perf_counter()
    if args.data == "procedural":
        images, labels, recipe = collect_procedural(args.images, args.seed, handd_share=args.handd_share,
                                                    per_connector=args.per_connector)
    else:
        images, labels = collect(args.images, args.seed)
        recipe = {"data": "variants", "held_out": []}
    print(f"collected {len(images)} images in {time.perf_counter() - t0:.1f} s", flush=True)
    if args.objective == "supervised":
        encoder, record = train(images, labels, args.epochs, args.seed, arch=arch)
    else:
        encoder, record = train_contrastive(images, args.epochs, args.seed, arch=arch)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    payload = weights_payload(encoder, {"objective": args.objective, **record, **recipe, "images": args.images,
                                        "epochs": args.epochs, "seed": args.seed,
                                        "seconds": time.perf_counter() - t0})
    th.save(payload, args.out)
    print(f"wrote {args.out} ({args.out.stat().st_size / 1e6:.1f} MB) in {time.perf_counter() - t0:.0f} s")


if __name__ == "__main__":
    main()
