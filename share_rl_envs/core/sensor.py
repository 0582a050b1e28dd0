"""Noise model for a wrist force/torque sensor reading a 6-D wrench ``(fx, fy, fz, tx, ty, tz)``.

A reading is ``wrench + bias + white Gaussian noise``. The bias is drawn once per
episode (an imperfect tare), the noise once per sample. Pure numpy, no MuJoCo.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

__all__ = ["FTLowPass", "FTSensorModel", "FTSensorNoise"]

_STD_FIELDS = ("force_std", "torque_std", "force_bias_std", "torque_bias_std")


@dataclass
class FTSensorNoise:
    """Standard deviations of the F/T sensor model, per axis.

    The defaults imitate the UR3e's built-in wrist sensor. Its datasheet gives a
    force precision of about 1.0 N (30 N range) and a torque precision of a few
    hundredths of a Nm (10 Nm range). Read as a band of about +/-3 sigma, that is
    roughly 0.3 N per sample for force, which is the value the project chose,
    and 0.01 Nm for torque. With 0.3 N noise the simulated adaptive limit settles
    with an error std of about 0.4 N, close to the 0.37 N the paper measured on
    the real robot. The bias terms default to 0
    (a perfectly tared sensor).

    :param force_std: white-noise std on fx, fy, fz (N), >= 0.
    :param torque_std: white-noise std on tx, ty, tz (Nm), >= 0.
    :param force_bias_std: std of the per-episode force bias (N), >= 0.
    :param torque_bias_std: std of the per-episode torque bias (Nm), >= 0.
    :param enabled: if False the model returns the wrench unchanged.
    :raises ValueError: if a std is negative or not finite.
    """

    force_std: float = 0.3
    torque_std: float = 0.01
    force_bias_std: float = 0.0
    torque_bias_std: float = 0.0
    enabled: bool = True

    def __post_init__(self) -> None:
        for name in _STD_FIELDS:
            value = getattr(self, name)
            if not (isinstance(value, numbers.Real) and math.isfinite(value) and value >= 0.0):
                raise ValueError(f"{name} must be a finite number >= 0, got {value!r}")

    @property
    def noise_std(self) -> np.ndarray:
        """Per-axis white-noise std, shape (6,)."""
        return np.repeat([self.force_std, self.torque_std], 3).astype(float)

    @property
    def bias_std(self) -> np.ndarray:
        """Per-axis bias std, shape (6,)."""
        return np.repeat([self.force_bias_std, self.torque_bias_std], 3).astype(float)


class FTSensorModel:
    """Applies :class:`FTSensorNoise` to true wrenches; deterministic given a seed.

    :param noise: noise parameters.
    :param seed: seed for :func:`numpy.random.default_rng`; ``None`` = fresh entropy.
    """

    def __init__(self, noise: FTSensorNoise | None = None, seed: int | None = None) -> None:
        self.noise = FTSensorNoise() if noise is None else noise
        self._rng = np.random.default_rng(seed)
        self._bias = self._sample_bias()

    @property
    def _noise_std(self) -> np.ndarray:
        # cached per noise setting: add_noise runs at every limiter tick
        key = (self.noise.force_std, self.noise.torque_std)
        if getattr(self, "_std_key", None) != key:
            self._std_key, self._std = key, self.noise.noise_std
        return self._std

    @property
    def bias(self) -> np.ndarray:
        """Current per-episode bias, shape (6,)."""
        return self._bias.copy()

    def _sample_bias(self) -> np.ndarray:
        """Draw a new per-episode bias."""
        return self._rng.normal(0.0, self.noise.bias_std)

    def reset(self, seed: int | None = None) -> None:
        """Start an episode: optionally reseed, then draw a new bias.

        :param seed: new seed; ``None`` continues the current random stream.
        """
        if seed is not None:
            self._rng = np.random.default_rng(seed)
        self._bias = self._sample_bias()

    def apply(self, wrench: ArrayLike) -> np.ndarray:
        """Return a noisy reading of ``wrench`` (a new array; the input is not modified).

        :param wrench: true wrench, shape (6,).
        :return: ``wrench + bias + noise``, or a copy of ``wrench`` when disabled.
        :raises ValueError: if ``wrench`` does not have shape (6,) or is not finite.
        """
        reading = np.array(wrench, dtype=float)
        if reading.shape != (6,):
            raise ValueError(f"wrench must have shape (6,), got shape {reading.shape}")
        if not np.all(np.isfinite(reading)):
            raise ValueError(f"wrench must be finite on every axis, got {reading}")
        return self.add_noise(reading)

    def add_noise(self, reading: np.ndarray) -> np.ndarray:
        """Unchecked :meth:`apply` for trusted per-tick callers (a float array of shape (6,))."""
        if not self.noise.enabled:
            return reading.copy()
        return reading + self._bias + self._noise_std * self._rng.standard_normal(6)


class FTLowPass:
    """The sensor's bandwidth: an exact first-order low-pass over blocks of uniformly spaced samples.

    ``y_k = a * y_{k-1} + (1 - a) * x_k`` with ``a = exp(-2 pi f_c dt)``. A block of ``n`` samples
    moves the output to ``a^n y + sum_j w_j x_j`` (:meth:`decay`, :meth:`block_weights`), so a
    control loop that reads the sensor every few physics steps needs only the weighted sum of the
    new samples; :meth:`response` gives every sample's output at once (``L @ x + decay * y0``,
    ``L`` lower-triangular).

    :param cutoff_hz: -3 dB frequency ``f_c``, Hz (> 0); ``None`` passes samples through unchanged.
    :param dt: sample period, s (> 0).
    :param max_block: largest block accepted.
    :raises ValueError: for a non-positive cutoff, period or block size.
    """

    def __init__(self, cutoff_hz: float | None, dt: float, max_block: int) -> None:
        if cutoff_hz is not None and not (math.isfinite(cutoff_hz) and cutoff_hz > 0):
            raise ValueError(f"cutoff_hz must be > 0 or None (no filter), got {cutoff_hz!r}")
        if not (math.isfinite(dt) and dt > 0):
            raise ValueError(f"dt must be > 0, got {dt!r}")
        if int(max_block) < 1:
            raise ValueError(f"max_block must be >= 1, got {max_block!r}")
        self.cutoff_hz, self.dt, self.max_block = cutoff_hz, float(dt), int(max_block)
        self.a = 0.0 if cutoff_hz is None else math.exp(-2.0 * math.pi * cutoff_hz * dt)
        k = np.arange(self.max_block)
        lag = k[:, None] - k[None, :]
        self._gain = np.where(lag >= 0, (1.0 - self.a) * self.a ** np.maximum(lag, 0), 0.0)
        self._decay = self.a ** (k + 1.0)
        self._y = np.zeros(6)

    @property
    def value(self) -> np.ndarray:
        """The latest output (a copy)."""
        return self._y.copy()

    def reset(self, value: ArrayLike) -> None:
        """Set the output (a sensor at rest reads its input)."""
        self._y = np.array(value, dtype=float)

    def _check(self, n: int) -> None:
        if not 1 <= n <= self.max_block:
            raise ValueError(f"a block has 1 to {self.max_block} samples, got {n}")

    def decay(self, n: int) -> float:
        """Weight of the previous output after a block of ``n`` samples, ``a^n``."""
        self._check(n)
        return float(self._decay[n - 1])

    def block_weights(self, n: int) -> np.ndarray:
        """Weights of a block's ``n`` samples (oldest first) in the output after it; they sum to ``1 - a^n``."""
        self._check(n)
        return self._gain[n - 1, :n]

    def response(self, samples: np.ndarray, start: ArrayLike) -> np.ndarray:
        """Output at every sample of ``samples`` (``(n, d)``, oldest first) from output ``start``; no state change."""
        n = len(samples)
        self._check(n)
        if self.cutoff_hz is None:
            return np.array(samples, dtype=float)
        return self._gain[:n, :n] @ samples + self._decay[:n, None] * np.asarray(start, dtype=float)

    def filter(self, samples: np.ndarray) -> np.ndarray:
        """Filter a block of samples (``(n, d)``, oldest first) and move the output to its last one."""
        out = self.response(samples, self._y)
        self._y = out[-1].copy()
        return out
