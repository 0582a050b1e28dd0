import math

import numpy as np
import pytest

from share_rl import stats


def test_two_seeds_interval_is_their_range():
    # Bootstrap means of (a, b): a, (a+b)/2, b with probabilities 1/4, 1/2, 1/4.
    assert stats.bootstrap_ci([0.6, 1.0]) == pytest.approx((0.6, 1.0))
    assert stats.bootstrap_ci([0.6, 1.0], confidence=0.4) == pytest.approx((0.8, 0.8))


def test_binary_values_follow_the_binomial():
    # With k ones among n values, n * (bootstrap mean) ~ Binomial(n, k / n).
    n, k = 5, 2
    values = [0.0] * (n - k) + [1.0] * k
    cdf = np.cumsum([math.comb(n, j) * 0.4**j * 0.6 ** (n - j) for j in range(n + 1)])
    low = next(j for j in range(n + 1) if cdf[j] >= 0.025) / n
    high = next(j for j in range(n + 1) if cdf[j] >= 0.975) / n
    assert (low, high) == (0.0, 0.8)
    assert stats.bootstrap_ci(values) == pytest.approx((low, high))


def test_exact_weights_are_a_distribution():
    means, weights = stats._exact_bootstrap_means(np.array([1.0, 2.0, 4.0, 8.0]))
    assert weights.sum() == pytest.approx(1.0)
    assert len(means) == math.comb(2 * 4 - 1, 4)
    assert float(means @ weights) == pytest.approx(15.0 / 4)  # the bootstrap mean is unbiased


def test_monte_carlo_agrees_with_the_normal_limit_and_is_reproducible():
    values = np.random.default_rng(1).normal(size=40)
    low, high = stats.bootstrap_ci(values)
    half = 1.96 * values.std(ddof=0) / np.sqrt(len(values))
    assert low == pytest.approx(values.mean() - half, abs=0.06)
    assert high == pytest.approx(values.mean() + half, abs=0.06)
    assert stats.bootstrap_ci(values) == (low, high)


def test_single_value_and_mean_ci():
    assert stats.bootstrap_ci([3.0]) == (3.0, 3.0)
    assert stats.mean_ci([0.6, 1.0]) == pytest.approx((0.8, 0.6, 1.0))


@pytest.mark.parametrize("values, confidence, message", [
    ([], 0.95, "non-empty"), ([1.0, float("nan")], 0.95, "non-finite"), ([1.0], 1.0, "confidence")])
def test_bad_input_is_named(values, confidence, message):
    with pytest.raises(ValueError, match=message):
        stats.bootstrap_ci(values, confidence)
