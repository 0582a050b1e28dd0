"""Wrist-camera encoder cost: milliseconds per 128 x 128 frame, today's encoder beside the fast variants.

One process times, in turns (``--repeats`` rounds, every encoder once per round, after ``--warmup``
calls each), each encoder on ``--batch`` random uint8 frames, with ``--threads`` torch threads:

- ``shipped``: the shipped ``resnet10_handd.pt`` (GroupNorm, 7 x 7 stem) as it was encoded before the
  fused path existed: ``encoder(frames)`` under ``no_grad``, NCHW, normalisation in the forward.
- ``shipped (fused)``: the same weights as ``encode_images`` now runs them
  (:class:`~share_rl_algos.vision.resnet.FusedResNet10`: input normalisation folded into the first
  convolution, channels-last, ``inference_mode``; GroupNorm does not fold).
- ``<norm>/<stem>`` with and without ``(fused)``: randomly initialised :class:`ResNet10` variants
  (``norm="batch"`` folds into the convolutions; ``stem="patch4"``: a 4 x 4 stride-4 convolution
  instead of 7 x 7 stride 2 + max-pool). Random weights cost what trained ones do.

Each frame batch is ``(B, 128, 128, 3)`` uint8 permuted to ``(B, 3, 128, 128)``, as
``encode_images`` hands it on. A record holds the median (and fastest) call over ``B``,
``gflop_per_frame`` (2 x the convolutions' multiply-adds, counted with hooks: norms, ReLUs,
pooling and additions are a few percent more and not counted), the parameter count and the largest
difference between the fused and the unfused outputs. Acceptance (issue): <= 2 ms per frame at
batch 1 on one thread for the new variant.

    OMP_NUM_THREADS=1 python -m benchmarks.encoder_throughput   # writes results/encoder_throughput.json

Run it on an otherwise idle machine: another process on the same cores inflates every number.
"""

from __future__ import annotations

import argparse
import statistics
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch as th
from torch import nn

from share_rl.results import write_results
from share_rl_algos.vision.resnet import ResNet10, load_encoder
from share_rl_envs._assets import asset_path

#: Today's encoder before the fast one: the baseline every variant is timed beside.
BASELINE_WEIGHTS = "resnet10_handd.pt"

TARGET_MS_PER_FRAME = 2.0
IMAGE_SIZE = 128
#: The random-weight variants timed beside the shipped file: (norm, stem).
VARIANTS = (("batch", "patch4"), ("batch", "7x7"), ("group", "patch4"))


@dataclass
class Candidate:
    """One encoder to time: what it is and the call that encodes a ``(B, 3, H, W)`` uint8 batch."""

    name: str
    net: ResNet10
    fused: bool
    weights: str
    call: Callable[[th.Tensor], th.Tensor]


def unfused_call(encoder: ResNet10) -> Callable[[th.Tensor], th.Tensor]:
    """How ``encode_images`` ran an encoder before the fused path: its own forward under ``no_grad``."""
    def call(frames: th.Tensor) -> th.Tensor:
        with th.no_grad():
            return encoder(frames)
    return call


def candidates(seed: int) -> list[Candidate]:
    """The shipped encoder (unfused and fused) and the random-weight variants (unfused and fused)."""
    shipped = load_encoder(asset_path("weights", BASELINE_WEIGHTS))
    out = [Candidate("shipped", shipped, False, BASELINE_WEIGHTS, unfused_call(shipped)),
           Candidate("shipped (fused)", shipped, True, BASELINE_WEIGHTS, shipped.fused())]
    for norm, stem in VARIANTS:
        th.manual_seed(seed)
        net = ResNet10(norm=norm, stem=stem).eval().requires_grad_(False)
        out += [Candidate(f"{norm}/{stem}", net, False, "random init", unfused_call(net)),
                Candidate(f"{norm}/{stem} (fused)", net, True, "random init", net.fused())]
    return out


def conv_gflop_per_frame(net: nn.Module, size: int = IMAGE_SIZE) -> float:
    """2 x the multiply-adds of every convolution (and linear layer) for one ``size`` x ``size`` frame."""
    macs = []

    def count(module: nn.Module, inputs: tuple, output: th.Tensor) -> None:
        if isinstance(module, nn.Conv2d):
            kh, kw = module.kernel_size
            macs.append(output[0].numel() * module.in_channels // module.groups * kh * kw)
        else:
            macs.append(output[0].numel() * module.in_features)

    hooks = [m.register_forward_hook(count) for m in net.modules() if isinstance(m, (nn.Conv2d, nn.Linear))]
    try:
        with th.no_grad():
            net(th.zeros(1, 3, size, size))
    finally:
        for hook in hooks:
            hook.remove()
    return 2 * sum(macs) / 1e9


def time_in_turns(calls: dict[str, Callable[[], object]], warmup: int, repeats: int) -> dict[str, list[float]]:
    """Seconds of each call over ``repeats`` rounds, every call once per round (so background load
    drifts hit all alike), after ``warmup`` untimed calls each."""
    for call in calls.values():
        for _ in range(warmup):
            call()
    seconds: dict[str, list[float]] = {name: [] for name in calls}
    for _ in range(repeats):
        for name, call in calls.items():
            start = time.perf_counter()
            call()
            seconds[name].append(time.perf_counter() - start)
    return seconds


def frames_of(batch: int, seed: int) -> th.Tensor:
    """``batch`` random uint8 frames, ``(B, H, W, 3)`` permuted to ``(B, 3, H, W)`` (channels-last memory)."""
    rng = np.random.default_rng(seed)
    return th.as_tensor(rng.integers(0, 256, (batch, IMAGE_SIZE, IMAGE_SIZE, 3), dtype=np.uint8)).permute(0, 3, 1, 2)


def max_fused_error(cands: list[Candidate], seed: int) -> dict[str, float]:
    """Largest |fused - unfused| output of each encoder on a few random frames (0 for the unfused)."""
    frames = frames_of(4, seed + 1)
    reference = {id(c.net): unfused_call(c.net)(frames) for c in cands if not c.fused}
    return {c.name: float((c.call(frames) - reference[id(c.net)]).abs().max()) for c in cands}


def measure(cands: list[Candidate], threads: int, batch: int, warmup: int, repeats: int,
            seed: int) -> list[dict]:
    """One record per encoder at this thread count and batch size."""
    th.set_num_threads(threads)
    frames = frames_of(batch, seed)
    seconds = time_in_turns({c.name: (lambda c=c: c.call(frames)) for c in cands}, warmup, repeats)
    errors = max_fused_error(cands, seed)
    records = []
    for c in cands:
        ms = [1e3 * s / batch for s in seconds[c.name]]
        records.append({"encoder": c.name, "norm": c.net.norm, "stem": c.net.stem_kind, "fused": c.fused,
                        "weights": c.weights, "threads": threads, "batch": batch,
                        "ms_per_frame": statistics.median(ms), "ms_per_frame_min": min(ms),
                        "gflop_per_frame": conv_gflop_per_frame(c.net),
                        "params": sum(p.numel() for p in c.net.parameters()),
                        "max_abs_diff_vs_unfused": errors[c.name],
                        "meets_target": statistics.median(ms) <= TARGET_MS_PER_FRAME})
        print({k: (float(f"{v:.4g}") if isinstance(v, float) else v) for k, v in records[-1].items()}, flush=True)
    return records


def main(argv: list[str] | None = None) -> Path:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--threads", type=int, nargs="+", default=[1])
    parser.add_argument("--batch", type=int, nargs="+", default=[1, 16])
    parser.add_argument("--warmup", type=int, default=20, help="untimed calls per encoder before timing")
    parser.add_argument("--repeats", type=int, default=200, help="timed rounds (every encoder once per round)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--results-dir", type=Path, default=None, help="default: benchmarks/results/")
    parser.add_argument("--out", default="encoder_throughput")
    args = parser.parse_args(argv)
    cands = candidates(args.seed)
    records = [r for threads in args.threads for batch in args.batch
               for r in measure(cands, threads, batch, args.warmup, args.repeats, args.seed)]
    path = write_results(args.out, records, args.results_dir, image_size=IMAGE_SIZE,
                         target_ms_per_frame=TARGET_MS_PER_FRAME, warmup=args.warmup, repeats=args.repeats,
                         note="Random uint8 frames; the variants other than the shipped file have randomly "
                              "initialised weights (the cost does not depend on the values). Medians over "
                              "repeats, timed in turns in one process.")
    print("wrote", path)
    return path


if __name__ == "__main__":
    main()
