"""Tests for share_rl_envs.core.sensor."""

from __future__ import annotations

import math

import numpy as np
import pytest

from share_rl_envs.core.sensor import FTLowPass, FTSensorModel, FTSensorNoise

WRENCH = np.array([1.0, -2.0, 20.0, 0.1, -0.2, 0.3])


def readings(model: FTSensorModel, n: int, wrench: np.ndarray = WRENCH) -> np.ndarray:
    return np.array([model.apply(wrench) for _ in range(n)])


def test_defaults() -> None:
    noise = FTSensorNoise()
    assert (noise.force_std, noise.torque_std) == (0.3, 0.01)
    assert (noise.force_bias_std, noise.torque_bias_std, noise.enabled) == (0.0, 0.0, True)


def test_same_seed_gives_same_readings() -> None:
    noise = FTSensorNoise(force_bias_std=1.0, torque_bias_std=0.1)
    a, b = FTSensorModel(noise, seed=7), FTSensorModel(noise, seed=7)
    np.testing.assert_array_equal(a.bias, b.bias)
    np.testing.assert_array_equal(readings(a, 20), readings(b, 20))
    assert not np.array_equal(readings(FTSensorModel(noise, seed=8), 20), readings(FTSensorModel(noise, seed=7), 20))


def test_reset_with_seed_replays_the_episode() -> None:
    model = FTSensorModel(FTSensorNoise(force_bias_std=1.0), seed=3)
    first = readings(model, 10)
    model.reset(seed=3)
    np.testing.assert_array_equal(readings(model, 10), first)


def test_noise_std_matches_configuration() -> None:
    model = FTSensorModel(FTSensorNoise(), seed=0)
    samples = readings(model, 20000) - WRENCH
    np.testing.assert_allclose(samples.std(axis=0), [0.3] * 3 + [0.01] * 3, rtol=0.05)
    np.testing.assert_allclose(samples.mean(axis=0), 0.0, atol=0.02)


def test_bias_is_constant_per_episode_and_resampled_on_reset() -> None:
    model = FTSensorModel(FTSensorNoise(force_std=0.0, torque_std=0.0, force_bias_std=2.0, torque_bias_std=0.2), seed=1)
    bias = model.bias
    np.testing.assert_allclose(readings(model, 5) - WRENCH, np.tile(bias, (5, 1)))
    model.reset()
    assert not np.array_equal(model.bias, bias)
    biases = []
    for _ in range(4000):
        model.reset()
        biases.append(model.bias)
    np.testing.assert_allclose(np.std(biases, axis=0), [2.0] * 3 + [0.2] * 3, rtol=0.1)


def test_disabled_is_identity() -> None:
    model = FTSensorModel(FTSensorNoise(force_bias_std=5.0, enabled=False), seed=0)
    out = model.apply(WRENCH)
    np.testing.assert_array_equal(out, WRENCH)
    assert out is not WRENCH


def test_apply_returns_a_new_array_and_keeps_the_input() -> None:
    wrench = WRENCH.copy()
    out = FTSensorModel(seed=0).apply(wrench)
    assert out is not wrench
    np.testing.assert_array_equal(wrench, WRENCH)
    assert not np.array_equal(out, wrench)


@pytest.mark.parametrize("field", ["force_std", "torque_std", "force_bias_std", "torque_bias_std"])
@pytest.mark.parametrize("value", [-0.1, math.nan, math.inf, "x"])
def test_invalid_std_is_rejected(field: str, value: object) -> None:
    with pytest.raises(ValueError, match=field):
        FTSensorNoise(**{field: value})


@pytest.mark.parametrize("wrench", [np.zeros(5), np.zeros((6, 1)), [0.0] * 5 + [math.nan]])
def test_apply_rejects_bad_wrench(wrench: object) -> None:
    with pytest.raises(ValueError, match="wrench"):
        FTSensorModel(seed=0).apply(wrench)


# --------------------------------------------------------------------------- FTLowPass (the bandwidth)


def test_low_pass_step_response_is_the_first_order_one() -> None:
    dt, cutoff = 0.002, 200.0
    lp = FTLowPass(cutoff, dt, max_block=5)
    lp.reset(np.zeros(6))
    out = np.concatenate([lp.filter(np.ones((5, 6))) for _ in range(4)])
    a = math.exp(-2 * math.pi * cutoff * dt)
    expected = 1.0 - a ** np.arange(1, 21)
    np.testing.assert_allclose(out[:, 2], expected, rtol=1e-12)


def test_low_pass_blocks_equal_sample_by_sample() -> None:
    rng = np.random.default_rng(0)
    x = rng.normal(size=(10, 6))
    whole, single = FTLowPass(50.0, 0.002, 10), FTLowPass(50.0, 0.002, 10)
    whole.reset(np.ones(6))
    single.reset(np.ones(6))
    one_by_one = np.concatenate([single.filter(x[i:i + 1]) for i in range(10)])
    np.testing.assert_allclose(whole.filter(x), one_by_one, rtol=1e-12)
    np.testing.assert_allclose(whole.value, single.value)


def test_low_pass_without_cutoff_passes_through_and_checks_its_arguments() -> None:
    lp = FTLowPass(None, 0.002, 3)
    x = np.arange(18.0).reshape(3, 6)
    np.testing.assert_array_equal(lp.filter(x), x)
    with pytest.raises(ValueError, match="1 to 3 samples"):
        lp.filter(np.zeros((4, 6)))
    with pytest.raises(ValueError, match="cutoff_hz must be > 0"):
        FTLowPass(0.0, 0.002, 3)
