"""Image files of the study: EXR for data (OpenEXR), PNG for the report.

EXR keeps the rendered float32 values exactly (ZIP compression, lossless) with a single
``Y`` channel for grey images and ``R``, ``G``, ``B`` for colour. PNG previews are tone
mapped for viewing only; error maps show signed error on a diverging scale. Writes are
atomic (``lowdisc.atomic``: a temporary file renamed into place), so an interrupted study
never leaves a half-written image behind.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from . import atomic


def as_array(image) -> np.ndarray:
    """A Mitsuba tensor/bitmap or array as float32 (H, W) or (H, W, C)."""
    a = np.array(image, dtype=np.float32)
    if a.ndim == 3 and a.shape[2] == 1:
        a = a[:, :, 0]
    return a


def write_exr(path, image) -> Path:
    import OpenEXR
    a = as_array(image)
    if a.ndim == 2:
        channels = {"Y": a}
    elif a.ndim == 3 and a.shape[2] == 3:
        channels = {"R": a[..., 0].copy(), "G": a[..., 1].copy(), "B": a[..., 2].copy()}
    else:
        raise ValueError(f"image must be (H, W), (H, W, 1) or (H, W, 3), got shape {a.shape}")
    header = {"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage}
    with atomic.replacing(path) as tmp:
        OpenEXR.File(header, channels).write(str(tmp))
    return Path(path)


def read_exr(path) -> np.ndarray:
    import OpenEXR
    with OpenEXR.File(str(path)) as f:
        channels = f.channels()
        if "Y" in channels:
            return np.array(channels["Y"].pixels, dtype=np.float32)
        if "RGB" in channels:   # OpenEXR 3's Python API groups R, G, B into one channel
            return np.array(channels["RGB"].pixels, dtype=np.float32)
        if all(c in channels for c in "RGB"):
            return np.stack([np.array(channels[c].pixels, dtype=np.float32) for c in "RGB"], -1)
        raise ValueError(f"{path}: expected a Y or R, G, B channels, found {list(channels)}")


def _save_png(path, rgb_or_grey, **imshow):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    with atomic.replacing(path) as tmp:
        plt.imsave(tmp, rgb_or_grey, format="png", **imshow)
    return Path(path)


def save_figure(fig, path, **savefig) -> Path:
    """``fig.savefig`` as an atomic write (the format follows the name of ``path``)."""
    path = Path(path)
    with atomic.replacing(path) as tmp:
        fig.savefig(tmp, format=path.suffix.lstrip(".") or "png", **savefig)
    return path


def write_png(path, image, exposure: float = 1.0) -> Path:
    """sRGB preview of a linear image (values clipped to [0, 1] after exposure)."""
    a = np.clip(as_array(image) * exposure, 0.0, 1.0)
    srgb = np.where(a <= 0.0031308, 12.92 * a, 1.055 * np.power(a, 1 / 2.4) - 0.055)
    if srgb.ndim == 2:
        return _save_png(path, srgb, cmap="gray", vmin=0.0, vmax=1.0)
    return _save_png(path, srgb)


def write_error_png(path, image, reference, scale: float | None = None) -> Path:
    """Signed error image - reference, blue (below) to red (above), symmetric range."""
    err = as_array(image).astype(np.float64) - np.asarray(reference, dtype=np.float64)
    if err.ndim == 3:
        err = err.mean(axis=2)
    scale = scale or float(np.max(np.abs(err))) or 1.0
    return _save_png(path, err, cmap="coolwarm", vmin=-scale, vmax=scale)
