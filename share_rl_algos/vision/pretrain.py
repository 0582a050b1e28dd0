"""Pretrain the ResNet-10 wrist encoder on simulated wrist images.

``--objective supervised`` (the shipped weights): from a wrist frame, regress the plug's offset to
the slot (x, y in mm, yaw c in degrees, height z in mm), privileged labels from the sim.
``--objective contrastive``: self-supervised SimCLR (NT-Xent over two augmented views of each frame:
random shifts and brightness/contrast jitter), no labels. Images come from random poses around the
slot drawn like the paper's reset noise (wider), with the connector variants mixed in. Which transfers
better to what the policy needs is measured by ``python -m benchmarks.encoder_probe``.
Output: ``assets/weights/resnet10_handd.pt`` (fp16 state dict + widths + the training record), < 1 MB.

    python -m share_rl_algos.vision.pretrain [--images 4000] [--epochs 6] [--objective supervised|contrastive]
                                            [--out assets/weights/resnet10_handd.pt]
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
from share_rl_algos.vision.resnet import ResNet10
from share_rl_envs.sim.connectors import CONNECTORS
from share_rl_envs.sim.insertion_sim import InsertionSim, SimConfig
from share_rl_envs.sim.scene import SceneConfig


def collect(n: int, seed: int, size: int = 128) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    sims = [InsertionSim(SimConfig(scene=SceneConfig(connector=c))) for c in CONNECTORS.values()]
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


def train(images: np.ndarray, labels: np.ndarray, epochs: int, seed: int, val_fraction: float = 0.15) -> tuple[ResNet10, dict]:
    th.manual_seed(seed)
    n_val = int(len(images) * val_fraction)
    x = th.as_tensor(images).permute(0, 3, 1, 2)
    scale = th.as_tensor(labels[n_val:].std(axis=0) + 1e-6)
    y = th.as_tensor(labels) / scale
    encoder = ResNet10()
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


def train_contrastive(images: np.ndarray, epochs: int, seed: int, batch_size: int = 128) -> tuple[ResNet10, dict]:
    """Self-supervised SimCLR pretraining (labels unused); reports the loss per epoch."""
    th.manual_seed(seed)
    x = th.as_tensor(images).permute(0, 3, 1, 2)
    encoder = ResNet10()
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


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--images", type=int, default=4000)
    parser.add_argument("--epochs", type=int, default=6)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--objective", choices=("supervised", "contrastive"), default="supervised")
    parser.add_argument("--out", type=Path, default=Path(__file__).resolve().parents[2] / "assets" / "weights" / "resnet10_handd.pt")
    args = parser.parse_args()
    th.set_num_threads(max(1, th.get_num_threads()))
    t0 = time.perf_counter()
    images, labels = collect(args.images, args.seed)
    print(f"collected {len(images)} images in {time.perf_counter() - t0:.1f} s", flush=True)
    if args.objective == "supervised":
        encoder, record = train(images, labels, args.epochs, args.seed)
    else:
        encoder, record = train_contrastive(images, args.epochs, args.seed)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    payload = {"widths": list(encoder.widths), "state_dict": {k: v.half() for k, v in encoder.state_dict().items()},
               "record": {"objective": args.objective, **record, "images": args.images, "epochs": args.epochs, "seed": args.seed,
                          "seconds": time.perf_counter() - t0}}
    th.save(payload, args.out)
    print(f"wrote {args.out} ({args.out.stat().st_size / 1e6:.1f} MB) in {time.perf_counter() - t0:.0f} s")


if __name__ == "__main__":
    main()
