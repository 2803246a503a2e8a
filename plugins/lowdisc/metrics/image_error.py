"""Image error against a reference, and confidence intervals for averaged measurements.

RMS error as in the paper's Tables 4-5, RMS = sqrt(sum (V_ref - V)^2 / count), accumulated
in float64 whatever the input type; ``mean_and_ci`` gives the Student-t interval
mean +- t_{(1+level)/2, n-1} s / sqrt(n) used to judge repeated, independently randomised runs.
"""

from __future__ import annotations

import math

import numpy as np
from scipy import stats


def _as_image(values, name: str) -> np.ndarray:
    a = np.asarray(values, dtype=np.float64)
    if a.size == 0:
        raise ValueError(f"{name} must not be empty")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} must be finite; it contains NaN or inf")
    return a


def _pair(image, reference) -> tuple[np.ndarray, np.ndarray]:
    a, b = _as_image(image, "image"), _as_image(reference, "reference")
    if a.shape != b.shape:
        raise ValueError(f"image and reference must have the same shape, got {a.shape} "
                         f"and {b.shape}")
    return a, b


def rmse(image, reference) -> float:
    """Root-mean-square difference over every value (pixels and channels alike)."""
    a, b = _pair(image, reference)
    return math.sqrt(float(np.mean(np.square(a - b))))


def rmse_per_channel(image, reference) -> np.ndarray:
    """RMS difference of each channel of (height, width, channels) images, shape (channels,)."""
    a, b = _pair(image, reference)
    if a.ndim != 3:
        raise ValueError(f"image must have shape (height, width, channels), got {a.shape}")
    return np.sqrt(np.mean(np.square(a - b), axis=(0, 1)))


def relative_rmse(image, reference) -> float:
    """``rmse(image, reference)`` divided by the RMS of the reference (scale-free)."""
    a, b = _pair(image, reference)
    scale = math.sqrt(float(np.mean(np.square(b))))
    if scale == 0.0:
        raise ValueError("reference must not be all zero for a relative error")
    return math.sqrt(float(np.mean(np.square(a - b)))) / scale


def mean_and_ci(values, level: float = 0.99) -> tuple[float, float]:
    """(mean, half-width) of the two-sided Student-t confidence interval at ``level``.

    Assumes the values are independent draws of one distribution (e.g. errors of runs
    with independent scrambling seeds); the interval is exact for normal data and
    asymptotically right otherwise. Needs at least two values.
    """
    x = _as_image(values, "values").ravel()
    if not 0.0 < level < 1.0:
        raise ValueError(f"level must lie strictly between 0 and 1, got {level!r}")
    if x.size < 2:
        raise ValueError(f"values must hold at least 2 numbers for an interval, got {x.size}")
    n = x.size
    half = stats.t.ppf(0.5 + 0.5 * level, n - 1) * x.std(ddof=1) / math.sqrt(n)
    return float(x.mean()), float(half)
