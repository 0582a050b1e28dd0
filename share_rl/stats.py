"""Interval estimates over seeds for the result tables.

A row of Table 1 is a handful of seeds, so its tables report the mean over seeds with a 95 %
percentile-bootstrap interval of that mean (the interval estimate rliable recommends, Agarwal et al.
2021, "Deep RL at the Edge of the Statistical Precipice"; one task here, so no stratification).
For up to :data:`EXACT_MAX_SEEDS` seeds the bootstrap distribution is enumerated exactly (every
multiset of ``n`` draws with its multinomial weight), so the interval is exact and needs no random
numbers; above that it is estimated from :data:`RESAMPLES` seeded resamples, so tables regenerate
identically.

Read the interval for what it is: with 2 or 3 seeds it is the range of the values, and with few
seeds the percentile bootstrap covers the true mean less often than its nominal 95 %.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence

import numpy as np

#: Up to this many values the bootstrap distribution is enumerated (C(2n-1, n) multisets: 6435 at 8).
EXACT_MAX_SEEDS = 8
#: Resamples of the Monte-Carlo bootstrap above :data:`EXACT_MAX_SEEDS` values.
RESAMPLES = 20_000


def _weighted_quantile(values: np.ndarray, weights: np.ndarray, q: float) -> float:
    """The smallest value whose cumulative weight reaches ``q`` (the inverse of the CDF)."""
    order = np.argsort(values, kind="stable")
    cdf = np.cumsum(weights[order])
    index = int(np.searchsorted(cdf, q * cdf[-1] - 1e-12, side="left"))
    return float(values[order][min(index, len(values) - 1)])


def _exact_bootstrap_means(v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Every bootstrap mean of ``v`` with its probability: a multiset with counts ``k`` over the ``n``
    values has probability ``n! / (prod k_i! * n**n)``."""
    n = len(v)
    means, weights = [], []
    for draw in itertools.combinations_with_replacement(range(n), n):
        counts = np.bincount(draw, minlength=n)
        means.append(float(counts @ v) / n)
        weights.append(math.factorial(n) / math.prod(math.factorial(int(k)) for k in counts))
    return np.asarray(means), np.asarray(weights) / n**n


def bootstrap_ci(values: Sequence[float], confidence: float = 0.95, seed: int = 0) -> tuple[float, float]:
    """The percentile-bootstrap interval of the mean of ``values``.

    :param values: one value per seed (at least one; a single value gives a zero-width interval).
    :param confidence: the interval's nominal coverage, in (0, 1).
    :param seed: the Monte-Carlo resampler's seed (used above :data:`EXACT_MAX_SEEDS` values only).
    :return: ``(low, high)``.
    """
    v = np.asarray(values, dtype=float)
    if v.ndim != 1 or len(v) == 0:
        raise ValueError(f"bootstrap_ci needs a non-empty list of numbers, got {values!r}")
    if not np.isfinite(v).all():
        raise ValueError(f"bootstrap_ci got a non-finite value in {values!r}; drop missing values first")
    if not 0.0 < confidence < 1.0:
        raise ValueError(f"confidence must lie in (0, 1), got {confidence}")
    tail = (1.0 - confidence) / 2
    if len(v) <= EXACT_MAX_SEEDS:
        means, weights = _exact_bootstrap_means(v)
    else:
        rng = np.random.default_rng(seed)
        means = v[rng.integers(0, len(v), size=(RESAMPLES, len(v)))].mean(axis=1)
        weights = np.ones(RESAMPLES)
    # the upper end mirrors the lower one: a top value holding exactly ``tail`` of the weight is kept
    return _weighted_quantile(means, weights, tail), -_weighted_quantile(-means, weights, tail)


def mean_ci(values: Sequence[float], confidence: float = 0.95) -> tuple[float, float, float]:
    """``(mean, low, high)``: the mean of ``values`` and its :func:`bootstrap_ci`."""
    low, high = bootstrap_ci(values, confidence)
    return float(np.mean(np.asarray(values, dtype=float))), low, high


def format_mean_ci(values: Sequence[float], digits: int = 1) -> str:
    """``mean [low, high]`` with ``digits`` decimals: how the result tables print a row over seeds."""
    mean, low, high = mean_ci(values)
    return f"{mean:.{digits}f} [{low:.{digits}f}, {high:.{digits}f}]"
