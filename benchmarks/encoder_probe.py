"""How finely can a policy read the plug's pose near the slot from a frozen encoder's features, on connectors
neither the encoder nor the read-out has seen?

For each encoder (weights files), render wrist frames of near-slot poses (the last millimetres
above the slot, where the insertion is decided: x, y ~ N(0, 1 mm), yaw c ~ N(0, 2 deg), tilt
~ N(0, 1 deg), 0.3-5 mm high) of HanDD and of each test connector (``--test-connectors``, by
default the unseen Wide and TwinKey), in the view the encoder was pretrained for (the local view,
or the full view for the earlier ``variants`` recipe), encode them once, and train the policy's
own head - a fresh :class:`~share_rl_algos.vision.SpatialEmbeddingExtractor` + linear read-out -
to regress x, y (mm) and yaw c (deg) on HanDD frames only, as SHaRe-RL learns on HanDD only. It is
scored on held-out HanDD frames and on every test connector's frames (zero-shot): MAE, the mean
error (the bias a policy would park the plug at) and the share of frames with |c error| below the
slot's ~0.7 deg yaw tolerance.

With ``--train-connector procedural`` the read-out is fitted instead on frames of procedurally drawn
connectors (``share_rl_envs.sim.procedural.random_connector``, ``--per-connector`` frames each, randomized
looks, never Wide or TwinKey nor anything like them), the encoder's own pretraining distribution. That
asks whether the encoder's features hold a pose read-out that is the same on every connector: if such a
read-out is unbiased on the held-out connectors, a perception module fitted the same way could give the
policy a pose that transfers, which a head fitted on HanDD alone does not.

    python -m benchmarks.encoder_probe [--weights A.pt B.pt ...] [--train-connector handd|procedural]

Writes ``results/encoder_probe.json``, replacing the records of the (weights, train connector) pairs
measured. Records: weights, pretrain (objective, data, held-out connectors, images, epochs, seed), view,
train_connector (with ``procedural``: train_connectors, how many were drawn), test_connector,
train_images, test_images, probe_steps, label_std (of the read-out's training labels), x/y/c MAE and
bias, c_p90_deg, c_within_tolerance, git_rev (the commit that measured the record).
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
import torch as th
from gymnasium import spaces
from torch import nn

from share_rl_algos.vision import SpatialEmbeddingExtractor, load_encoder
from share_rl_algos.vision.features import FEATURE_KEY, encode_images
from share_rl_algos.vision.resnet import DEFAULT_WEIGHTS
import share_rl_envs  # noqa: F401  (headless GL before mujoco)
from share_rl_envs._assets import asset_path
from share_rl_envs.sim.insertion_sim import InsertionSim, SimConfig
from share_rl_envs.sim.connectors import CONNECTORS
from share_rl_envs.sim.procedural import HELD_OUT, Looks, random_connector
from share_rl_envs.sim.scene import LOCAL_VIEW, SceneConfig

from share_rl.results import merge_results

YAW_TOLERANCE_DEG = 0.7  # what the HanDD slot admits (measured, issue #6 failure analysis)


def _near_slot_frame(sim: InsertionSim, rng: np.random.Generator, size: int) -> tuple[np.ndarray, tuple]:
    x, y, z = rng.normal(0.0, 1e-3), rng.normal(0.0, 1e-3), rng.uniform(0.3e-3, 5e-3)
    rot = np.radians(rng.normal(0.0, [1.0, 1.0, 2.0]))
    sim.reset((x, y, z), rot)
    return sim.render("wrist_cam", size, size), (x * 1e3, y * 1e3, np.degrees(rot[2]))


def collect_near_slot(n: int, seed: int, size: int = 128, connector: str = "handd",
                      camera_crop=LOCAL_VIEW) -> tuple[np.ndarray, np.ndarray]:
    """``n`` wrist frames of ``connector`` at near-slot poses and their (x mm, y mm, c deg) labels."""
    rng = np.random.default_rng(seed)
    sim = InsertionSim(SimConfig(scene=SceneConfig(connector=connector, camera_crop=camera_crop)))
    images = np.empty((n, size, size, 3), np.uint8)
    labels = np.empty((n, 3), np.float32)
    for i in range(n):
        images[i], labels[i] = _near_slot_frame(sim, rng, size)
    sim.close()
    return images, labels


def collect_near_slot_procedural(n: int, seed: int, per_connector: int = 40, size: int = 128,
                                 camera_crop=LOCAL_VIEW, held_out=HELD_OUT) -> tuple[np.ndarray, np.ndarray, list]:
    """:func:`collect_near_slot` over procedural connectors (never one like ``held_out``), a new one every
    ``per_connector`` frames, each frame with randomized looks (:class:`~share_rl_envs.sim.procedural.Looks`,
    the camera's mounting jitter included, as in the encoder's pretraining); also returns the connectors drawn."""
    if per_connector < 1:
        raise ValueError(f"per_connector must be >= 1 frame per connector, got {per_connector}")
    rng = np.random.default_rng(seed)
    images = np.empty((n, size, size, 3), np.uint8)
    labels = np.empty((n, 3), np.float32)
    drawn = []
    for start in range(0, n, per_connector):
        spec = random_connector(rng, held_out, name=f"procedural{len(drawn)}")
        sim = InsertionSim(SimConfig(scene=SceneConfig(connector=spec, camera_crop=camera_crop)))
        looks = Looks(sim.model)
        drawn.append(spec)
        for i in range(start, min(n, start + per_connector)):
            looks.apply(rng)
            images[i], labels[i] = _near_slot_frame(sim, rng, size)
        sim.close()
    return images, labels, drawn


def fit_readout(features: np.ndarray, labels: np.ndarray, steps: int, seed: int) -> nn.Module:
    """A spatial-embedding read-out of (x, y, c), fitted on ``features``."""
    th.manual_seed(seed)
    space = spaces.Dict({FEATURE_KEY: spaces.Box(-np.inf, np.inf, features.shape[1:], np.float32)})
    extractor = SpatialEmbeddingExtractor(space)
    model = nn.Sequential(extractor, nn.Linear(extractor.features_dim, 3))
    feats, target = th.as_tensor(features), th.as_tensor(labels)
    opt = th.optim.Adam(model.parameters(), lr=1e-3)
    sched = th.optim.lr_scheduler.CosineAnnealingLR(opt, steps)
    for _ in range(steps):
        idx = th.randint(0, len(feats), (256,))
        loss = nn.functional.l1_loss(model({FEATURE_KEY: feats[idx]}), target[idx])
        opt.zero_grad()
        loss.backward()
        opt.step()
        sched.step()
    return model.eval()


def score(model: nn.Module, features: np.ndarray, labels: np.ndarray) -> dict:
    """MAE, bias (mean error) and the yaw-tolerance share of a read-out on ``features``."""
    with th.no_grad():
        signed = (model({FEATURE_KEY: th.as_tensor(features)}) - th.as_tensor(labels)).numpy()
    err = np.abs(signed)
    return {"x_mae_mm": float(err[:, 0].mean()), "y_mae_mm": float(err[:, 1].mean()),
            "c_mae_deg": float(err[:, 2].mean()), "x_bias_mm": float(signed[:, 0].mean()),
            "y_bias_mm": float(signed[:, 1].mean()), "c_bias_deg": float(signed[:, 2].mean()),
            "c_p90_deg": float(np.percentile(err[:, 2], 90)),
            "c_within_tolerance": float((err[:, 2] < YAW_TOLERANCE_DEG).mean())}


def view_of(payload: dict) -> str:
    """The view an encoder is for: its record's ``view``, else ``local`` for the procedural recipe and
    ``full`` for the earlier one (no ``data`` in its record)."""
    record = payload.get("record", {})
    return record.get("view") or ("local" if record.get("data", "variants") == "procedural" else "full")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--weights", type=Path, nargs="+", default=[asset_path(*DEFAULT_WEIGHTS)])
    parser.add_argument("--images", type=int, default=4000, help="HanDD frames (a quarter held out for the test)")
    parser.add_argument("--test-images", type=int, default=1000, help="frames per test connector")
    parser.add_argument("--test-connectors", nargs="+", default=["wide", "twin_key"])
    parser.add_argument("--test-fraction", type=float, default=0.25)
    parser.add_argument("--steps", type=int, default=3000)
    parser.add_argument("--seed", type=int, default=1234)
    parser.add_argument("--train-connector", choices=("handd", "procedural"), default="handd",
                        help="what the read-out is fitted on: HanDD frames (as the policy learns) or procedural "
                             "connectors' (the encoder's pretraining distribution; HanDD then only scored)")
    parser.add_argument("--per-connector", type=int, default=40, help="frames per procedural connector")
    parser.add_argument("--out", default="encoder_probe")
    args = parser.parse_args()
    if args.per_connector < 1:
        parser.error(f"--per-connector must be >= 1, got {args.per_connector}")
    records, frames = [], {}
    for path in args.weights:
        t0 = time.perf_counter()
        payload = th.load(path, map_location="cpu", weights_only=True)
        view = view_of(payload)
        crop = LOCAL_VIEW if view == "local" else None
        if view not in frames:
            frames[view] = {c: collect_near_slot(args.images if c == "handd" else args.test_images,
                                                 args.seed + i, connector=c, camera_crop=crop)
                            for i, c in enumerate(["handd", *args.test_connectors])}
        encoder = load_encoder(path)
        images, labels = frames[view]["handd"]
        n_train = int(len(images) * (1 - args.test_fraction))
        features = encode_images(encoder, images)
        tests = {"handd": (features[n_train:], labels[n_train:])}
        drawn = {}
        if args.train_connector == "procedural":
            key = f"procedural-{view}"
            if key not in frames:
                tested = tuple(CONNECTORS[c] for c in args.test_connectors if c != "handd")
                held_out = HELD_OUT + tuple(c for c in tested if c not in HELD_OUT)
                frames[key] = collect_near_slot_procedural(n_train, args.seed + 100, args.per_connector,
                                                           camera_crop=crop, held_out=held_out)
            train_images, train_labels, connectors = frames[key]
            train_features, drawn = encode_images(encoder, train_images), {"train_connectors": len(connectors)}
        else:
            train_features, train_labels = features[:n_train], labels[:n_train]
        readout = fit_readout(train_features, train_labels, args.steps, args.seed)
        trained = payload.get("record", {})
        base = {"weights": Path(path).name,
                "pretrain": {"objective": trained.get("objective", "supervised"),  # the first file predates the field
                             "data": trained.get("data", "variants"), "held_out": trained.get("held_out", []),
                             **{k: trained.get(k) for k in ("images", "epochs", "seed")}},
                "view": view, "region": "near", "train_connector": args.train_connector, **drawn,
                "train_images": len(train_labels), "probe_steps": args.steps,
                "label_std": dict(zip(("x_mm", "y_mm", "c_deg"), train_labels.std(0).tolist()))}
        for c in args.test_connectors:
            tests[c] = (encode_images(encoder, frames[view][c][0]), frames[view][c][1])
        for connector, (feats, labs) in tests.items():
            record = {**base, "test_connector": connector, "test_images": len(labs), **score(readout, feats, labs)}
            record["seconds"] = time.perf_counter() - t0
            print({k: (round(v, 3) if isinstance(v, float) else v) for k, v in record.items() if k != "label_std"},
                  flush=True)
            records.append(record)
    measured = {(r["weights"], r["train_connector"]) for r in records}
    merge_results(args.out, records, lambda r: (r["weights"], r.get("train_connector", "handd")) in measured,
                  record_git_rev=True)
    print("merged", len(records), f"records into {args.out}.json")


if __name__ == "__main__":
    main()
