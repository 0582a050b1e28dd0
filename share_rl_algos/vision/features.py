"""Encode each wrist frame once (env side) and learn a spatial embedding on top (policy side).

A 128 x 128 ResNet-10 forward costs milliseconds per image on a CPU, far too much inside every
gradient step; :class:`EncodedImageWrapper` replaces ``obs["image"]`` by the frozen encoder's
feature map (float32, ``(C, h, w)``) once per env step, so buffers hold features, never
re-encoded. :class:`SpatialEmbeddingExtractor` (HIL-SERL's learned spatial embeddings + a
bottleneck, trained with the critic) turns the map into a vector and concatenates the
flattened proprioceptive keys.

Random-shift augmentation (DrQ / HIL-SERL pad-and-crop) within that budget: with
``image_shifts=K`` the wrapper also encodes K randomly shifted copies of each frame
(``obs["image_features_shifted"]``, ``(K, C, h, w)``; one encoder call for the K + 1 frames). The
replay buffers of the off-policy learners hand each gradient step one of a row's K + 1 maps, drawn
per row (:class:`~share_rl_algos.vision.replay.ShiftedMapReplayBuffer`); given all K + 1 (SB3's own
buffers), the extractor in training mode draws one per sample itself. Acting, evaluation and the
target critic (always in eval mode) read the unshifted map. K encodes per env step instead of two per
sample per gradient step.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor
from torch import nn

from share_rl_algos.vision.resnet import ResNet10, inference_encoder, load_encoder

FEATURE_KEY = "image_features"
#: Encoded randomly shifted copies of the frame, ``(K, C, h, w)`` (only with ``image_shifts > 0``).
SHIFTED_KEY = "image_features_shifted"


def shift_images(images: th.Tensor, shifts: th.Tensor) -> th.Tensor:
    """Move each image by its integer shift, edges replicated (pad-and-crop).

    :param images: ``(N, 3, H, W)``.
    :param shifts: ``(N, 2)`` integer ``(dy, dx)``; ``out[:, :, y, x] = images[:, :, y - dy, x - dx]``
        inside the frame, the border pixel beyond it.
    """
    n, c, h, w = images.shape
    pad = int(shifts.abs().max()) if len(shifts) else 0
    if pad == 0:
        return images.float()
    padded = nn.functional.pad(images.float(), (pad, pad, pad, pad), mode="replicate")
    device = images.device
    shifts = shifts.to(device=device, dtype=th.long)
    rows = th.arange(h, device=device) + pad - shifts[:, :1]  # (N, h): the padded row each output row reads
    cols = th.arange(w, device=device) + pad - shifts[:, 1:]  # (N, w)
    return padded[th.arange(n, device=device)[:, None, None, None], th.arange(c, device=device)[:, None, None],
                  rows[:, None, :, None], cols[:, None, None, :]]


def spatial_embedding(fmap: th.Tensor, kernel: th.Tensor) -> th.Tensor:
    """Per channel, ``K`` learned weightings of its spatial map: ``(B, C, h, w), (C, h, w, K) -> (B, C * K)``
    (``einsum("bchw,chwk->bck")`` flattened)."""
    b, c, h, w = fmap.shape
    k = kernel.shape[-1]
    # one matmul per channel with the batch as the wide output dimension: (K, hw) @ (hw, B); einsum's
    # (B, hw) @ (hw, K) form runs narrower, slower products on a CPU
    out = th.bmm(kernel.reshape(c, h * w, k).transpose(1, 2), fmap.reshape(b, c, h * w).permute(1, 2, 0))
    return out.permute(2, 0, 1).reshape(b, c * k)


def encode_frames(encoder: ResNet10, frames: th.Tensor, chunk: int = 128) -> th.Tensor:
    """``(N, 3, H, W)`` pixel tensors -> ``(N, C, h, w)`` feature maps, in chunks (bounded memory).

    A frozen eval-mode :class:`ResNet10` (:func:`load_encoder`'s) runs as its cached fused,
    channels-last copy (:func:`~share_rl_algos.vision.resnet.inference_encoder`, under ``inference_mode``)."""
    net = inference_encoder(encoder)
    with th.no_grad():
        return th.cat([net(part) for part in frames.split(chunk)]) if len(frames) else net(frames)


def encode_images(encoder: ResNet10, images: np.ndarray, chunk: int = 128) -> np.ndarray:
    """HWC uint8 images ``(N, H, W, 3)`` -> float32 feature maps ``(N, C, h, w)``, in chunks (bounded memory)."""
    # (N, H, W, 3) permuted is (N, 3, H, W) in channels-last memory: what the fused encoder runs on, no copy
    frames = th.as_tensor(np.asarray(images)).permute(0, 3, 1, 2)
    return encode_frames(encoder, frames, chunk).numpy().astype(np.float32, copy=False)


def encode_observations(observations: dict, encoder: ResNet10 | None, image_shifts: int = 0, max_shift: int = 4,
                        rng: np.random.Generator | None = None, chunk: int = 128) -> dict:
    """Batched raw observations -> the :class:`EncodedImageWrapper` layout (``image`` -> ``image_features``
    and, with ``image_shifts`` > 0, ``image_features_shifted`` from random shifts in ``[-max_shift, max_shift]``)."""
    if "image" not in observations:
        return observations
    images = np.asarray(observations["image"])
    out = {k: v for k, v in observations.items() if k != "image"}
    if image_shifts <= 0 or len(images) == 0:
        out[FEATURE_KEY] = encode_images(encoder, images, chunk)
        if image_shifts > 0:
            out[SHIFTED_KEY] = np.zeros((0, image_shifts, *out[FEATURE_KEY].shape[1:]), np.float32)
        return out
    rng = rng if rng is not None else np.random.default_rng()
    n = len(images)
    shifts = th.as_tensor(rng.integers(-max_shift, max_shift + 1, (n * image_shifts, 2)))
    plain, shifted = [], []
    # a chunk of frames at a time (bounded memory for a whole demo dataset); within it one encoder call for the
    # frames and their shifted copies (a batch of K + 1 costs less than K + 1 calls)
    step = max(1, chunk // (image_shifts + 1))
    for start in range(0, n, step):
        frames = th.as_tensor(images[start:start + step]).permute(0, 3, 1, 2)
        moved = shift_images(frames.repeat_interleave(image_shifts, dim=0),
                             shifts[start * image_shifts:(start + len(frames)) * image_shifts])
        both = th.cat([frames.float(), moved]).contiguous(memory_format=th.channels_last)
        maps = encode_frames(encoder, both, chunk).numpy().astype(np.float32, copy=False)
        plain.append(maps[:len(frames)])
        shifted.append(maps[len(frames):].reshape(len(frames), image_shifts, *maps.shape[1:]))
    out[FEATURE_KEY] = np.concatenate(plain) if len(plain) > 1 else plain[0]
    out[SHIFTED_KEY] = np.concatenate(shifted) if len(shifted) > 1 else shifted[0]
    return out


#: Mixed into a reset seed for the shifts' generator, so it is not the env's own stream.
_SHIFT_STREAM = 0x5A1F7


class EncodedImageWrapper(gym.ObservationWrapper):
    """``obs["image"]`` -> ``obs["image_features"]``: the frozen encoder's feature map.

    :param env: an env with a uint8 HWC ``image`` key.
    :param encoder: a :class:`ResNet10` (default: the shipped pretrained weights, frozen).
    :param image_shifts: randomly shifted copies encoded per frame for augmentation (0 = off).
    :param max_shift: largest shift in pixels (HIL-SERL pads 4 px of a 128 px frame).
    :param seed: seed of the shifts' generator (its own: the env's random stream is untouched).
        ``reset(seed=s)`` reseeds it from ``s`` too (Gymnasium's convention: a seeded reset fixes all
        of an env's randomness), so a resumed run whose envs are reset with new seeds draws new shifts.
    """

    def __init__(self, env: gym.Env, encoder: ResNet10 | None = None, image_shifts: int = 0, max_shift: int = 4,
                 seed: int | None = None) -> None:
        super().__init__(env)
        space = env.observation_space
        if not isinstance(space, spaces.Dict) or "image" not in space.spaces:
            raise ValueError(f"EncodedImageWrapper needs a Dict observation with an 'image' key, got {space}")
        if image_shifts < 0 or max_shift < 1:
            raise ValueError(f"image_shifts must be >= 0 and max_shift >= 1, got {image_shifts} and {max_shift}")
        self.encoder = encoder or load_encoder()
        self.image_shifts, self.max_shift = int(image_shifts), int(max_shift)
        self._rng = np.random.default_rng(seed)
        h, w, _ = space["image"].shape
        with th.no_grad():
            shape = tuple(self.encoder(th.zeros(1, 3, h, w)).shape[1:])
        others = {k: v for k, v in space.spaces.items() if k != "image"}
        features = {FEATURE_KEY: spaces.Box(-np.inf, np.inf, shape, np.float32)}
        if self.image_shifts:
            features[SHIFTED_KEY] = spaces.Box(-np.inf, np.inf, (self.image_shifts, *shape), np.float32)
        self.observation_space = spaces.Dict({**others, **features})

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        if seed is not None:
            self._rng = np.random.default_rng([int(seed), _SHIFT_STREAM])
        return super().reset(seed=seed, options=options)

    def observation(self, observation: dict) -> dict:
        batch = {k: np.asarray(v)[None] for k, v in observation.items()}
        return {k: v[0] for k, v in self.encode_batch(batch).items()}

    def encode_batch(self, observations: dict) -> dict:
        """Batched raw observations (e.g. a demo dataset) -> this wrapper's observation layout."""
        return encode_observations(observations, self.encoder, self.image_shifts, self.max_shift, self._rng)


class SpatialEmbeddingExtractor(BaseFeaturesExtractor):
    """Learned spatial embeddings of the encoder map + bottleneck, concatenated with the other keys.

    :param observation_space: ``Dict`` with ``image_features`` ``(C, h, w)`` and flat/any-shape Box keys.
    :param num_kernels: spatial kernels per channel (HIL-SERL: 8 for ResNet-10).
    :param bottleneck: width of the image bottleneck (LayerNorm + tanh).
    """

    def __init__(self, observation_space: spaces.Dict, num_kernels: int = 8, bottleneck: int = 256) -> None:
        keys = sorted(k for k in observation_space.spaces if k not in (FEATURE_KEY, SHIFTED_KEY))
        flat = sum(int(np.prod(observation_space[k].shape)) for k in keys)
        has_image = FEATURE_KEY in observation_space.spaces
        super().__init__(observation_space, flat + (bottleneck if has_image else 0))
        self.keys, self.has_image = keys, has_image
        if has_image:
            c, h, w = observation_space[FEATURE_KEY].shape
            self.kernel = nn.Parameter(th.randn(c, h, w, num_kernels) * (1.0 / np.sqrt(h * w)))
            self.bottleneck = nn.Sequential(nn.Linear(c * num_kernels, bottleneck), nn.LayerNorm(bottleneck), nn.Tanh())

    def forward(self, observations: dict[str, th.Tensor]) -> th.Tensor:
        parts = [observations[k].flatten(1) for k in self.keys]
        if self.has_image:
            fmap = observations[FEATURE_KEY]  # (B, C, h, w)
            if self.training and SHIFTED_KEY in observations:  # random-shift augmentation, one map per sample
                maps = th.cat([fmap.unsqueeze(1), observations[SHIFTED_KEY]], dim=1)
                pick = th.randint(0, maps.shape[1], (maps.shape[0],), device=fmap.device)
                fmap = maps[th.arange(maps.shape[0], device=fmap.device), pick]
            parts.append(self.bottleneck(spatial_embedding(fmap, self.kernel)))
        return th.cat(parts, dim=1)
