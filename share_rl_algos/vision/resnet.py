"""ResNet-10 (one basic block per stage, as HIL-SERL's ``resnetv1-10``), defined here, no hub weights.

Input ``(B, 3, H, W)`` uint8-range floats are scaled to [0, 1] and normalised per channel;
the output is the last stage's feature map ``(B, C, H/32, W/32)`` (``(B, 128, 4, 4)`` for a
128 x 128 image with the default widths), which a learned spatial embedding turns into features.

Two knobs, both stored in the weights file: ``norm`` (``"group"``: GroupNorm, the shipped weights;
``"batch"``: BatchNorm, which folds into the convolutions at inference) and ``stem`` (``"7x7"``:
HIL-SERL's 7 x 7 stride-2 convolution + 3 x 3 stride-2 max-pool; ``"patch4"``: a 4 x 4 stride-4
patchify convolution, a third of the network's arithmetic less). Both stems reach H/4 after the stem,
so every variant ends at H/32.

:meth:`ResNet10.fused` gives the eval-only inference module (:class:`FusedResNet10`): the input's
/255 and /std folded into the first convolution, BatchNorm folded into every convolution,
channels-last; :func:`inference_encoder` caches one per frozen encoder (what ``encode_images`` runs).
"""

from __future__ import annotations

import operator
import weakref
from dataclasses import dataclass
from pathlib import Path

import torch as th
from torch import nn

#: Shipped weights (produced by ``python -m share_rl_algos.vision.pretrain``).
DEFAULT_WEIGHTS = ("weights", "resnet10_procedural.pt")
NORMS = ("group", "batch")
STEMS = ("7x7", "patch4")
#: What a weights file without ``norm`` / ``stem`` keys holds (everything saved before they existed).
LEGACY_ARCH = {"norm": "group", "stem": "7x7"}
IMAGENET_MEAN = (0.485, 0.456, 0.406)
IMAGENET_STD = (0.229, 0.224, 0.225)


def make_norm(norm: str, channels: int) -> nn.Module:
    """The normalisation layer after a convolution: GroupNorm (4 groups) or BatchNorm.

    :raises ValueError: an unknown ``norm``.
    """
    if norm == "group":
        return nn.GroupNorm(4, channels)
    if norm == "batch":
        return nn.BatchNorm2d(channels)
    raise ValueError(f"norm must be one of {NORMS}, got {norm!r}")


def make_stem(stem: str, norm: str, width: int) -> nn.Sequential:
    """Image -> ``width`` channels at a quarter of the resolution (conv, norm, ReLU[, max-pool]).

    :raises ValueError: an unknown ``stem``.
    """
    if stem == "7x7":
        return nn.Sequential(nn.Conv2d(3, width, 7, 2, 3, bias=False), make_norm(norm, width), nn.ReLU(),
                             nn.MaxPool2d(3, 2, 1))
    if stem == "patch4":
        return nn.Sequential(nn.Conv2d(3, width, 4, 4, 0, bias=False), make_norm(norm, width), nn.ReLU())
    raise ValueError(f"stem must be one of {STEMS}, got {stem!r}")


class BasicBlock(nn.Module):
    def __init__(self, cin: int, cout: int, stride: int, norm: str = "group") -> None:
        super().__init__()
        self.conv1 = nn.Conv2d(cin, cout, 3, stride, 1, bias=False)
        self.norm1 = make_norm(norm, cout)
        self.conv2 = nn.Conv2d(cout, cout, 3, 1, 1, bias=False)
        self.norm2 = make_norm(norm, cout)
        self.skip = (nn.Sequential(nn.Conv2d(cin, cout, 1, stride, bias=False), make_norm(norm, cout))
                     if stride != 1 or cin != cout else nn.Identity())

    def forward(self, x: th.Tensor) -> th.Tensor:
        y = nn.functional.relu(self.norm1(self.conv1(x)))
        return nn.functional.relu(self.norm2(self.conv2(y)) + self.skip(x))


class ResNet10(nn.Module):
    """ResNet-10 feature extractor.

    :param widths: channels of the stem and the four stages.
    :param norm: ``"group"`` (GroupNorm, the shipped weights) or ``"batch"`` (BatchNorm: folds away at inference).
    :param stem: ``"7x7"`` (conv 7 x 7 / 2 + max-pool 3 x 3 / 2) or ``"patch4"`` (conv 4 x 4 / 4).
    """

    def __init__(self, widths: tuple[int, ...] = (16, 16, 32, 64, 128), norm: str = "group",
                 stem: str = "7x7") -> None:
        super().__init__()
        self.widths, self.norm, self.stem_kind = tuple(widths), norm, stem
        first, *stages = self.widths
        self.stem = make_stem(stem, norm, first)
        blocks, cin = [], first
        for i, cout in enumerate(stages):
            blocks.append(BasicBlock(cin, cout, 1 if i == 0 else 2, norm))
            cin = cout
        self.stages = nn.Sequential(*blocks)
        self.register_buffer("mean", th.tensor(IMAGENET_MEAN).view(1, 3, 1, 1))
        self.register_buffer("std", th.tensor(IMAGENET_STD).view(1, 3, 1, 1))

    @property
    def out_channels(self) -> int:
        return self.widths[-1]

    def arch(self) -> dict:
        """What a weights file records to rebuild this network: ``widths``, ``norm``, ``stem``."""
        return {"widths": list(self.widths), "norm": self.norm, "stem": self.stem_kind}

    def forward(self, images: th.Tensor) -> th.Tensor:
        x = (images.float() / 255.0 - self.mean) / self.std
        return self.stages(self.stem(x))

    def fused(self) -> FusedResNet10:
        """An eval-only copy for inference: normalisations folded into the convolutions, channels-last.

        Equal to this network's eval-mode output up to float rounding (BatchNorm's running statistics,
        whatever the mode now); later changes to its weights do not reach the copy (build a new one)."""
        return FusedResNet10(self)


# ---------------------------------------------------------------------------------------- folding maths


def fold_batchnorm(weight: th.Tensor, bias: th.Tensor | None, mean: th.Tensor, var: th.Tensor,
                   gamma: th.Tensor, beta: th.Tensor, eps: float) -> tuple[th.Tensor, th.Tensor]:
    """Weight and bias of one convolution equal to ``conv(weight, bias)`` followed by eval-mode BatchNorm.

    ``bn(z) = gamma (z - mean) / sqrt(var + eps) + beta`` is affine per output channel, so with
    ``s = gamma / sqrt(var + eps)``: ``weight' = s weight``, ``bias' = s (bias - mean) + beta``.

    :param weight: ``(Cout, Cin, kh, kw)``; ``bias``: ``(Cout,)`` or ``None`` (zero).
    :param mean: BatchNorm's running mean ``(Cout,)``; ``var`` its running variance; ``gamma`` / ``beta``
        its affine weight and bias.
    """
    scale = gamma / th.sqrt(var + eps)
    bias = th.zeros_like(mean) if bias is None else bias
    return weight * scale.view(-1, 1, 1, 1), (bias - mean) * scale + beta


def fold_input_scale(weight: th.Tensor, mean: th.Tensor, std: th.Tensor,
                     pixel_max: float = 255.0) -> tuple[th.Tensor, th.Tensor]:
    """Fold ``x = (images / pixel_max - mean) / std`` into the first convolution, exactly at the borders too.

    Returns ``(weight', offset)`` with ``conv(x, weight) == conv(images - offset, weight')`` for any
    zero padding: ``weight' = weight / (pixel_max std)`` per input channel and ``offset = pixel_max mean``
    (``(1, C, 1, 1)``). Folding the offset into a bias instead would be wrong at the borders, where the
    zero padding of the normalised image is ``pixel_max mean``, not 0, in pixel units; subtracting it
    from the pixels is the uint8 -> float conversion the input needs anyway (one pass).

    :param weight: ``(Cout, Cin, kh, kw)``; ``mean``, ``std``: ``Cin`` values (any shape that flattens to them).
    """
    mean, std = mean.reshape(-1), std.reshape(-1)
    return weight / (pixel_max * std).view(1, -1, 1, 1), (pixel_max * mean).view(1, -1, 1, 1)


def fold_input_offset(weight: th.Tensor, bias: th.Tensor | None, offset: th.Tensor) -> th.Tensor:
    """The bias of a convolution *without padding* equal to subtracting ``offset`` from its input:
    ``conv(x - offset, weight, bias) == conv(x, weight, bias')`` with ``bias' = bias - sum(weight * offset)``.

    Not exact for a zero-padded convolution (the padded taps see 0, not ``-offset``); there, subtract
    the offset from the pixels (:func:`fold_input_scale`).

    :param weight: ``(Cout, Cin, kh, kw)``; ``bias``: ``(Cout,)`` or ``None`` (zero); ``offset``: ``Cin`` values.
    """
    shift = (weight * offset.reshape(1, -1, 1, 1)).sum((1, 2, 3))
    return -shift if bias is None else bias - shift


def fuse_conv_norm(conv: nn.Conv2d, norm: nn.Module, weight: th.Tensor | None = None,
                   bias: th.Tensor | None = None) -> nn.Module:
    """A convolution followed by its norm as one eval-only module: one biased conv for BatchNorm,
    the conv + a copy of the GroupNorm otherwise (per-sample statistics do not fold).

    :param weight: the convolution's weight to use instead of ``conv.weight`` (e.g. input-scaled);
        ``bias`` likewise instead of ``conv.bias``.
    """
    weight = (conv.weight if weight is None else weight).detach()
    bias = conv.bias if bias is None else bias
    bias = None if bias is None else bias.detach()
    if isinstance(norm, nn.BatchNorm2d):
        weight, bias = fold_batchnorm(weight, bias, norm.running_mean, norm.running_var, norm.weight.detach(),
                                      norm.bias.detach(), norm.eps)
    out = nn.Conv2d(conv.in_channels, conv.out_channels, conv.kernel_size, conv.stride, conv.padding,
                    bias=bias is not None)
    out.weight.data.copy_(weight)
    if bias is not None:
        out.bias.data.copy_(bias)
    if isinstance(norm, nn.BatchNorm2d):
        return out
    if isinstance(norm, nn.GroupNorm):
        copy = nn.GroupNorm(norm.num_groups, norm.num_channels, norm.eps, norm.affine)
        copy.load_state_dict(norm.state_dict())
        return nn.Sequential(out, copy)
    raise TypeError(f"cannot fuse a {type(norm).__name__}")


# ---------------------------------------------------------------------------------------- inference


class FusedBlock(nn.Module):
    """:class:`BasicBlock` with each conv + norm fused (:func:`fuse_conv_norm`)."""

    def __init__(self, block: BasicBlock) -> None:
        super().__init__()
        self.conv1 = fuse_conv_norm(block.conv1, block.norm1)
        self.conv2 = fuse_conv_norm(block.conv2, block.norm2)
        self.skip = (fuse_conv_norm(block.skip[0], block.skip[1]) if isinstance(block.skip, nn.Sequential)
                     else nn.Identity())

    def forward(self, x: th.Tensor) -> th.Tensor:
        y = nn.functional.relu(self.conv1(x), inplace=True)
        return nn.functional.relu(self.conv2(y) + self.skip(x), inplace=True)


class FusedResNet10(nn.Module):
    """Eval-only :class:`ResNet10` for inference (no gradients, no training mode).

    The input normalisation's ``1 / (255 std)`` is folded into the first convolution's weight
    (:func:`fold_input_scale`) and its ``255 mean`` into that convolution's bias where the stem has no
    padding (``patch4``, :func:`fold_input_offset`), else subtracted from the pixels as they become
    floats (exact at the zero-padded borders); BatchNorm is folded into every convolution
    (:func:`fold_batchnorm`), GroupNorm kept as it is. Weights and activations are channels-last
    (NHWC: what oneDNN's convolutions run natively, and how ``(B, H, W, 3)`` frames permuted to
    ``(B, 3, H, W)`` already lie in memory). Output: contiguous ``(B, C, H/32, W/32)`` float32.

    :param encoder: the network to copy (its mode and weights are not changed).
    """

    def __init__(self, encoder: ResNet10) -> None:
        super().__init__()
        self.widths, self.norm, self.stem_kind = encoder.widths, encoder.norm, encoder.stem_kind
        conv, norm, *rest = encoder.stem
        weight, offset = fold_input_scale(conv.weight.detach(), encoder.mean, encoder.std)
        bias = None
        if not any(conv.padding):
            bias, offset = fold_input_offset(weight, conv.bias, offset), None
        self.register_buffer("offset", None if offset is None else offset.clone())
        self.stem = nn.Sequential(fuse_conv_norm(conv, norm, weight, bias), *rest)
        self.stages = nn.Sequential(*(FusedBlock(b) for b in encoder.stages))
        self.eval().requires_grad_(False)
        self.to(memory_format=th.channels_last)
        self._offset_maps: dict[tuple[int, int], th.Tensor] = {}

    @property
    def out_channels(self) -> int:
        return self.widths[-1]

    def train(self, mode: bool = True) -> FusedResNet10:
        if mode:
            raise RuntimeError("FusedResNet10 is inference-only; train the ResNet10 it came from")
        return super().train(False)

    def forward(self, images: th.Tensor) -> th.Tensor:
        """:param images: ``(B, 3, H, W)`` pixels in [0, 255], any dtype and memory layout."""
        with th.inference_mode():
            images = images if images.dtype in (th.uint8, th.float32) else images.float()
            x = images.float() if self.offset is None else th.sub(images, self._offset_map(*images.shape[-2:]))
            return self.stages(self.stem(x.contiguous(memory_format=th.channels_last))).contiguous()

    def _offset_map(self, h: int, w: int) -> th.Tensor:
        # a full (1, 3, h, w) channels-last map: the (1, 3, 1, 1) broadcast over NHWC runs ~3x slower
        if (h, w) not in self._offset_maps:
            self._offset_maps[h, w] = self.offset.expand(1, 3, h, w).contiguous(memory_format=th.channels_last)
        return self._offset_maps[h, w]


@dataclass
class _Fused:
    """A :class:`FusedResNet10` and what its encoder's tensors were when it was built."""

    slots: list[dict]  # every module's _parameters and _buffers dict
    tensors: tuple
    versions: tuple
    net: FusedResNet10


#: encoder -> its fused copy
_FUSED: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()
_VERSION, _REQUIRES_GRAD = operator.attrgetter("_version"), operator.attrgetter("requires_grad")


def _tensors(slots: list[dict]) -> tuple:
    return tuple(t for slot in slots for t in slot.values() if t is not None)


def _is_current(cached: _Fused, tensors: tuple) -> bool:
    """The same tensor objects as when fused, none changed in place since (their version counters)."""
    return (len(tensors) == len(cached.tensors) and all(map(operator.is_, tensors, cached.tensors))
            and tuple(map(_VERSION, tensors)) == cached.versions)


def inference_encoder(encoder: nn.Module) -> nn.Module:
    """The module to encode frames with: for a frozen :class:`ResNet10` in eval mode (what
    :func:`load_encoder` returns), its cached :class:`FusedResNet10`, rebuilt whenever a parameter or
    buffer was changed in place (``load_state_dict``, optimiser steps) or replaced; any other encoder
    (in training mode, trainable or not a ResNet10) as it is. Same outputs up to float rounding.

    The check costs ~15 us per call (``parameters()`` would cost ~200 us), reading the modules'
    parameter and buffer dicts as they were when first fused (a replaced submodule is not seen).
    """
    if not isinstance(encoder, ResNet10) or encoder.training:
        return encoder
    cached = _FUSED.get(encoder)
    slots = cached.slots if cached is not None else [d for m in encoder.modules() for d in (m._parameters, m._buffers)]
    tensors = _tensors(slots)
    if any(map(_REQUIRES_GRAD, tensors)):
        return encoder
    if cached is None or not _is_current(cached, tensors):
        cached = _Fused(slots, tensors, tuple(map(_VERSION, tensors)), encoder.fused())
        _FUSED[encoder] = cached
    return cached.net


def weights_payload(encoder: ResNet10, record: dict | None = None) -> dict:
    """What a weights file holds: the architecture (:meth:`ResNet10.arch`), the ``state_dict`` (floats as
    fp16; BatchNorm's integer batch count as it is) and ``record``."""
    state = {k: v.half() if v.is_floating_point() else v for k, v in encoder.state_dict().items()}
    return {**encoder.arch(), "state_dict": state, "record": dict(record or {})}


def load_encoder(path: str | Path | None = None, frozen: bool = True) -> ResNet10:
    """The shipped pretrained encoder (or weights from a local ``path``), in eval mode, frozen.

    A file without ``norm`` / ``stem`` keys (saved before they existed, like ``resnet10_handd.pt``) is
    GroupNorm with the 7 x 7 stem (:data:`LEGACY_ARCH`).

    :raises FileNotFoundError: no weights at ``path`` (or the shipped file is missing).
    :raises ValueError: the file does not hold ResNet10 weights of a known shape.
    """
    from share_rl_envs._assets import asset_path

    path = Path(path) if path is not None else asset_path(*DEFAULT_WEIGHTS)
    if not path.is_file():
        raise FileNotFoundError(f"no encoder weights at {path}; train them with python -m share_rl_algos.vision.pretrain")
    try:
        payload = th.load(path, map_location="cpu", weights_only=True)
        arch = {k: payload.get(k, default) for k, default in LEGACY_ARCH.items()}
        encoder = ResNet10(tuple(payload["widths"]), **arch)
        encoder.load_state_dict({k: v.float() for k, v in payload["state_dict"].items()})
    except (KeyError, RuntimeError, TypeError, ValueError, AttributeError) as error:
        raise ValueError(f"{path} does not hold ShareRL ResNet10 weights ({error})") from error
    encoder.eval()
    if frozen:
        for p in encoder.parameters():
            p.requires_grad_(False)
    return encoder
