"""Encoder inference path: the folding maths against their definitions, fused == unfused for every
norm and stem, channels-last, weights files with and without the architecture keys."""

from __future__ import annotations

import numpy as np
import pytest
import torch as th
from torch import nn
from torch.nn import functional as F

from share_rl_algos.vision.features import encode_images
from share_rl_algos.vision.resnet import (IMAGENET_MEAN, IMAGENET_STD, FusedResNet10, ResNet10, fold_batchnorm,
                                          fold_input_offset, fold_input_scale, inference_encoder, load_encoder,
                                          weights_payload)

MEAN, STD = th.tensor(IMAGENET_MEAN), th.tensor(IMAGENET_STD)
ARCHS = [(norm, stem) for norm in ("group", "batch") for stem in ("7x7", "patch4")]


def pixels(n: int, size: int = 128, seed: int = 0) -> th.Tensor:
    """``n`` random uint8 frames ``(N, H, W, 3)`` permuted to ``(N, 3, H, W)``, as ``encode_images`` passes them."""
    rng = np.random.default_rng(seed)
    return th.as_tensor(rng.integers(0, 256, (n, size, size, 3), dtype=np.uint8)).permute(0, 3, 1, 2)


def normalised(images: th.Tensor) -> th.Tensor:
    return (images.float() / 255.0 - MEAN.view(1, 3, 1, 1)) / STD.view(1, 3, 1, 1)


def random_batchnorms(net: nn.Module, seed: int = 0) -> nn.Module:
    """Give every BatchNorm non-trivial running statistics and affine parameters (fresh ones fold to identity)."""
    gen = th.Generator().manual_seed(seed)
    for m in net.modules():
        if isinstance(m, nn.BatchNorm2d):
            c = m.num_features
            m.running_mean.copy_(th.randn(c, generator=gen))
            m.running_var.copy_(th.rand(c, generator=gen) * 2 + 0.1)
            m.weight.data.copy_(th.rand(c, generator=gen) + 0.5)
            m.bias.data.copy_(th.randn(c, generator=gen) * 0.5)
    return net


def network(norm: str, stem: str, seed: int = 0) -> ResNet10:
    th.manual_seed(seed)
    return random_batchnorms(ResNet10(norm=norm, stem=stem), seed).eval()


def assert_close(actual: th.Tensor, expected: th.Tensor, atol: float = 1e-4) -> None:
    th.testing.assert_close(actual, expected, rtol=1e-4, atol=atol)


# --------------------------------------------------------------------------------------- folding maths

@pytest.mark.parametrize("with_bias", [False, True])
@pytest.mark.parametrize("kernel, stride, padding", [(3, 1, 1), (3, 2, 1), (1, 2, 0), (7, 2, 3)])
def test_folded_batchnorm_equals_conv_then_batchnorm(with_bias, kernel, stride, padding) -> None:
    th.manual_seed(1)
    conv = nn.Conv2d(8, 12, kernel, stride, padding, bias=with_bias)
    bn = random_batchnorms(nn.BatchNorm2d(12)).eval()
    x = th.randn(3, 8, 17, 17)
    weight, bias = fold_batchnorm(conv.weight, conv.bias, bn.running_mean, bn.running_var, bn.weight, bn.bias, bn.eps)
    with th.no_grad():
        assert_close(F.conv2d(x, weight, bias, stride, padding), bn(conv(x)), atol=1e-5)


@pytest.mark.parametrize("kernel, stride, padding", [(7, 2, 3), (3, 1, 1), (3, 2, 1)])
def test_folded_input_scale_equals_normalising_first_border_pixels_included(kernel, stride, padding) -> None:
    th.manual_seed(2)
    weight = th.randn(16, 3, kernel, kernel)
    images = pixels(2, 32).float()
    expected = F.conv2d(normalised(images), weight, None, stride, padding)
    scaled, offset = fold_input_scale(weight, MEAN, STD)
    folded = F.conv2d(images - offset, scaled, None, stride, padding)
    assert_close(folded, expected)
    # the output pixels whose receptive field reaches into the zero padding, each border on its own
    rim = -(-padding // stride)
    for sl in ((..., slice(0, rim), slice(None)), (..., slice(-rim, None), slice(None)),
               (..., slice(None), slice(0, rim)), (..., slice(None), slice(-rim, None))):
        assert_close(folded[sl], expected[sl])


def test_an_offset_folded_into_the_bias_is_wrong_only_at_a_padded_border() -> None:
    """Why the offset is subtracted from the pixels for padded stems: as a bias it is exact inside, not at the rim."""
    th.manual_seed(3)
    weight = th.randn(16, 3, 7, 7)
    images = pixels(2, 32).float()
    expected = F.conv2d(normalised(images), weight, None, 2, 3)
    scaled, offset = fold_input_scale(weight, MEAN, STD)
    as_bias = F.conv2d(images, scaled, fold_input_offset(scaled, None, offset), 2, 3)
    assert_close(as_bias[..., 2:-2, 2:-2], expected[..., 2:-2, 2:-2])
    assert (as_bias[..., 0, :] - expected[..., 0, :]).abs().max() > 0.1


def test_folded_input_offset_is_exact_without_padding() -> None:
    th.manual_seed(4)
    weight, bias = th.randn(16, 3, 4, 4), th.randn(16)
    images = pixels(2, 32).float()
    expected = F.conv2d(normalised(images), weight, bias, 4)
    scaled, offset = fold_input_scale(weight, MEAN, STD)
    assert_close(F.conv2d(images, scaled, fold_input_offset(scaled, bias, offset), 4), expected)


# --------------------------------------------------------------------------------------- fused networks

@pytest.mark.parametrize("norm, stem", ARCHS)
def test_fused_equals_unfused(norm, stem) -> None:
    net = network(norm, stem)
    fused = net.fused()
    images = pixels(3)
    with th.no_grad():
        expected = net(images)
    out = fused(images)
    assert out.shape == expected.shape == (3, 128, 4, 4) and out.is_contiguous()
    assert_close(out, expected)
    assert_close(fused(images.float().contiguous()), expected)  # NCHW float input too
    if norm == "batch":  # every BatchNorm folded away: convolutions, ReLUs and the stem's max-pool only
        assert not any(isinstance(m, (nn.BatchNorm2d, nn.GroupNorm)) for m in fused.modules())
    else:
        assert sum(isinstance(m, nn.GroupNorm) for m in fused.modules()) == \
            sum(isinstance(m, nn.GroupNorm) for m in net.modules())


@pytest.mark.parametrize("norm, stem", ARCHS)
def test_channels_last_outputs_equal(norm, stem) -> None:
    net = network(norm, stem, seed=5)
    fused = net.fused()
    convs = [m for m in fused.modules() if isinstance(m, nn.Conv2d)]
    assert convs and all(c.weight.is_contiguous(memory_format=th.channels_last) for c in convs)
    images = pixels(2, seed=6)
    assert images.is_contiguous(memory_format=th.channels_last)  # how HWC frames arrive
    nchw = images.contiguous()
    assert_close(fused(images), fused(nchw), atol=1e-5)
    with th.no_grad():
        assert_close(net(images), net(nchw), atol=1e-5)


def test_fused_network_is_inference_only_and_a_copy() -> None:
    net = network("batch", "patch4")
    fused = net.fused()
    with pytest.raises(RuntimeError, match="inference-only"):
        fused.train()
    assert not fused.training and not any(p.requires_grad for p in fused.parameters())
    out = fused(pixels(1))
    assert not out.requires_grad
    with th.no_grad():
        net.stages[0].conv1.weight.mul_(2)  # a copy: later changes to the source do not reach it
    assert_close(fused(pixels(1)), out, atol=0)


def test_batchnorm_network_trains() -> None:
    net = ResNet10(norm="batch", stem="patch4")
    opt = th.optim.SGD(net.parameters(), lr=0.1)
    before = net.stages[0].norm1.running_mean.clone()
    loss = net(pixels(4).float()).square().mean()
    loss.backward()
    opt.step()
    assert not th.equal(net.stages[0].norm1.running_mean, before)
    assert all(p.grad is not None for p in net.parameters())


def test_unknown_norm_or_stem_is_an_error() -> None:
    with pytest.raises(ValueError, match="norm"):
        ResNet10(norm="layer")
    with pytest.raises(ValueError, match="stem"):
        ResNet10(stem="5x5")


# --------------------------------------------------------------------------------------- weights files

def legacy_forward(state: dict, images: th.Tensor) -> th.Tensor:
    """The shipped encoder's forward written out with functional ops (GroupNorm, 7 x 7 stem), as it
    was before ``norm`` / ``stem`` existed."""
    def gn(x, prefix):
        return F.group_norm(x, 4, state[f"{prefix}.weight"], state[f"{prefix}.bias"])

    x = (images.float() / 255.0 - state["mean"]) / state["std"]  # the file's (fp16-rounded) buffers
    x = F.max_pool2d(F.relu(gn(F.conv2d(x, state["stem.0.weight"], None, 2, 3), "stem.1")), 3, 2, 1)
    for i in range(4):
        p, stride = f"stages.{i}", 1 if i == 0 else 2
        y = F.relu(gn(F.conv2d(x, state[f"{p}.conv1.weight"], None, stride, 1), f"{p}.norm1"))
        y = gn(F.conv2d(y, state[f"{p}.conv2.weight"], None, 1, 1), f"{p}.norm2")
        skip = gn(F.conv2d(x, state[f"{p}.skip.0.weight"], None, stride), f"{p}.skip.1") \
            if f"{p}.skip.0.weight" in state else x
        x = F.relu(y + skip)
    return x


def test_the_shipped_encoder_is_the_fast_one() -> None:
    encoder = load_encoder()
    assert (encoder.norm, encoder.stem_kind) == ("batch", "patch4")
    assert load_encoder().fused() is not None


def test_the_earlier_file_loads_as_group_7x7_with_its_old_forward() -> None:
    from share_rl_envs._assets import asset_path

    encoder = load_encoder(asset_path("weights", "resnet10_handd.pt"))
    assert (encoder.norm, encoder.stem_kind) == ("group", "7x7")
    images = pixels(2, seed=7)
    with th.no_grad():
        th.testing.assert_close(encoder(images), legacy_forward(encoder.state_dict(), images), rtol=0, atol=0)


def test_old_payload_without_arch_keys_loads_as_group_7x7(tmp_path) -> None:
    net = network("group", "7x7", seed=8)
    th.save({"widths": list(net.widths), "state_dict": {k: v.half() for k, v in net.state_dict().items()}},
            tmp_path / "old.pt")
    loaded = load_encoder(tmp_path / "old.pt")
    assert (loaded.norm, loaded.stem_kind, loaded.widths) == ("group", "7x7", net.widths)


@pytest.mark.parametrize("norm, stem", ARCHS)
def test_payload_round_trip(tmp_path, norm, stem) -> None:
    net = network(norm, stem, seed=9)
    payload = weights_payload(net, {"epochs": 1})
    assert (payload["norm"], payload["stem"], payload["record"]) == (norm, stem, {"epochs": 1})
    th.save(payload, tmp_path / "w.pt")
    loaded = load_encoder(tmp_path / "w.pt")
    assert (loaded.norm, loaded.stem_kind) == (norm, stem)
    net.load_state_dict({k: v.half().float() for k, v in net.state_dict().items()})  # the file's fp16 rounding
    images = pixels(2, seed=10)
    with th.no_grad():
        assert_close(loaded(images), net(images), atol=1e-5)


def test_payload_of_another_arch_fails_clearly(tmp_path) -> None:
    payload = weights_payload(network("batch", "7x7"))
    th.save({**payload, "norm": "group"}, tmp_path / "mislabelled.pt")
    with pytest.raises(ValueError, match="ResNet10 weights"):
        load_encoder(tmp_path / "mislabelled.pt")
    th.save({**payload, "stem": "9x9"}, tmp_path / "unknown.pt")
    with pytest.raises(ValueError, match="ResNet10 weights"):
        load_encoder(tmp_path / "unknown.pt")


# --------------------------------------------------------------------------------------- encode path

def test_encode_images_runs_the_cached_fused_copy_and_follows_new_weights(tmp_path) -> None:
    encoder = load_encoder()
    images = np.asarray(pixels(3, seed=11).permute(0, 2, 3, 1))  # HWC uint8, as envs render
    fast = inference_encoder(encoder)
    assert isinstance(fast, FusedResNet10) and inference_encoder(encoder) is fast
    with th.no_grad():
        expected = encoder(th.as_tensor(images).permute(0, 3, 1, 2)).numpy()
    out = encode_images(encoder, images)
    assert out.dtype == np.float32 and out.shape == (3, 128, 4, 4)
    np.testing.assert_allclose(out, expected, rtol=1e-4, atol=1e-4)
    # weights changed in place (load_state_dict) -> refused and rebuilt
    other = network(encoder.norm, encoder.stem_kind, seed=12)
    encoder.load_state_dict(other.state_dict())
    assert inference_encoder(encoder) is not fast
    with th.no_grad():
        np.testing.assert_allclose(encode_images(encoder, images),
                                   other(th.as_tensor(images).permute(0, 3, 1, 2)).numpy(), rtol=1e-4, atol=1e-4)


def test_trainable_or_training_encoders_run_unfused() -> None:
    trainable = ResNet10(norm="batch").eval()
    assert inference_encoder(trainable) is trainable
    training = ResNet10(norm="batch").requires_grad_(False)
    assert inference_encoder(training) is training
    other = nn.Identity()
    assert inference_encoder(other) is other
