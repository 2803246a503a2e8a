"""The power spectrum of an error image, and how much of it lies at low frequencies.

Blue-noise error (Sobol's ``blue_noise`` option) does not lower a pixel's error; it moves
the error image's energy from low to high spatial frequencies, where the eye (and any
filter that blurs) sees less of it. The measure here: the periodogram of the error image
e (its mean removed), P(f) = |sum_p e_p exp(-2 pi i f.p)|^2 / N over the N pixels, at the
discrete frequencies f = (fx, fy) in cycles per pixel, |fx|, |fy| <= 1/2 (Nyquist = 1/2);
averaged over images (seeds) and colour channels. Then

    low-frequency ratio = (share of the power at 0 < |f| < cutoff x 1/2)
                          / (share of the frequency bins there),

the share white noise of any variance gives in expectation (its periodogram is flat), so
1.0 is white, below 1 blue, above 1 correlated (clumpy) error. The DC bin is left out of
both shares (the mean error is a bias question, not a spectral one).

Measured against a noisy reference R (the mean of K independent renders), e = X - R
carries R's own noise, white with per-pixel variance var_R, which adds mean(var_R) to
every bin in expectation; ``noise_var`` subtracts it (the error's spectrum alone).
"""

from __future__ import annotations

import numpy as np


def _as_stack(errors) -> np.ndarray:
    """Errors as (images, H, W, channels) float64."""
    a = np.asarray(errors, dtype=np.float64)
    if a.ndim == 2:
        a = a[None, :, :, None]
    elif a.ndim == 3:
        a = a[None]
    if a.ndim != 4:
        raise ValueError(f"errors must be (H, W), (H, W, C) or (S, H, W, C), got shape "
                         f"{np.shape(errors)}")
    return a


def radial_frequency(height: int, width: int) -> np.ndarray:
    """|f| in cycles per pixel at every bin of an unshifted (height, width) FFT."""
    fy = np.fft.fftfreq(height)[:, None]
    fx = np.fft.fftfreq(width)[None, :]
    return np.sqrt(fx * fx + fy * fy)


def power_spectrum(errors, noise_var=None) -> np.ndarray:
    """Mean periodogram (H, W; unshifted, DC at [0, 0]) of error images ``errors`` ((H, W),
    (H, W, C) or (S, H, W, C)), each image's and channel's mean removed, averaged over
    images and channels. ``noise_var`` (scalar, (H, W), (H, W, C)): the per-pixel variance
    of white noise in the errors (a reference's), whose flat mean is subtracted."""
    a = _as_stack(errors)
    _, h, w, _ = a.shape
    a = a - a.mean(axis=(1, 2), keepdims=True)
    f = np.fft.fft2(a, axes=(1, 2))
    p = (np.abs(f) ** 2).mean(axis=(0, 3)) / (h * w)
    if noise_var is not None:
        p = p - float(np.mean(noise_var))
    return p


def low_frequency_ratio(errors, cutoff: float = 0.25, noise_var=None) -> float:
    """Share of the error's power below ``cutoff`` x Nyquist, over white noise's share
    (module doc): 1.0 white, < 1 blue. NaN where no error power is left once the white
    noise ``noise_var`` is subtracted (the measure is undefined there: the error is the
    reference's noise). An image too small to have a frequency bin below the cutoff is
    refused (ValueError naming the cutoff and the size)."""
    if not 0 < cutoff < 1:
        raise ValueError(f"cutoff must be a fraction of Nyquist in (0, 1), got {cutoff!r}")
    p = power_spectrum(errors, noise_var)
    r = radial_frequency(*p.shape)
    ac = r > 0
    low = ac & (r < cutoff * 0.5)
    if not low.any():
        # the lowest non-DC frequency is 1 / max(H, W) cycles per pixel
        need = int(np.floor(1 / (cutoff * 0.5))) + 1
        raise ValueError(f"cutoff {cutoff:g} x Nyquist holds no frequency of a "
                         f"{p.shape[0]}x{p.shape[1]} image (its lowest is 1/{max(p.shape)} "
                         f"cycles per pixel); use images of at least {need} pixels a side "
                         f"or a larger cutoff")
    total = float(p[ac].sum())
    if not total > 0:
        return float("nan")
    return (float(p[low].sum()) / total) / (np.count_nonzero(low) / np.count_nonzero(ac))


def radial_profile(errors, bins: int = 16, noise_var=None):
    """(centres, power): the periodogram averaged over rings of |f| (``bins`` rings from 0
    to the corner, sqrt(2)/2), normalised by its mean over all non-DC bins, so white
    noise is 1 at every ring. Empty rings are NaN."""
    p = power_spectrum(errors, noise_var)
    r = radial_frequency(*p.shape)
    ac = r > 0
    mean = float(p[ac].mean())
    edges = np.linspace(0, np.sqrt(0.5), bins + 1)
    idx = np.clip(np.digitize(r, edges) - 1, 0, bins - 1)
    out = np.full(bins, np.nan)
    for b in range(bins):
        sel = ac & (idx == b)
        if sel.any():
            out[b] = p[sel].mean() / mean
    return 0.5 * (edges[1:] + edges[:-1]), out
