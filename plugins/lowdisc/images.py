"""Image files of the study: EXR for data (OpenEXR), PNG for the report.

EXR keeps the rendered float32 values exactly (ZIP compression, lossless) with a single
``Y`` channel for grey images and ``R``, ``G``, ``B`` for colour. PNG previews are tone
mapped for viewing only; error maps show signed error on a diverging scale. Writes are
atomic (``lowdisc.atomic``: a temporary file renamed into place), so an interrupted study
never leaves a half-written image behind. Reads fail with ``ImageError``, one line naming
the file (missing, truncated, corrupt), which is how the study finds damaged outputs.
"""

from __future__ import annotations

import contextlib
import os
import sys
import tempfile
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


class ImageError(ValueError):
    """An image file that is missing or cannot be read; ``str()`` is one line naming it."""

    def __init__(self, path, problem: str):
        self.path, self.problem = Path(path), problem
        super().__init__(f"{path} {problem}")


@contextlib.contextmanager
def _c_output_captured():
    """Collect what C++ code prints to the process's stdout and stderr (file descriptors 1
    and 2) in this block: OpenEXR prints there why it cannot read a file (a warning on
    stdout, the reason on stderr) and raises a vaguer exception ("file has 0 parts").
    Yields a function returning the text captured so far."""
    sys.stdout.flush()
    sys.stderr.flush()
    with tempfile.TemporaryFile() as buf:
        saved = {fd: os.dup(fd) for fd in (1, 2)}
        for fd in saved:
            os.dup2(buf.fileno(), fd)
        try:
            yield lambda: (buf.seek(0), buf.read().decode(errors="replace"))[1]
        finally:
            for fd, copy in saved.items():
                os.dup2(copy, fd)
                os.close(copy)


def read_exr(path) -> np.ndarray:
    """The pixels of an EXR file written by ``write_exr``, (H, W) or (H, W, 3) float32.
    Raises ImageError (one line naming the file) if it is missing, truncated or corrupt."""
    import OpenEXR
    path = Path(path)
    if not path.is_file():
        raise ImageError(path, "is missing")
    with _c_output_captured() as captured:
        try:
            with OpenEXR.File(str(path)) as f:
                channels = f.channels()
                found = list(channels)
                if "Y" in channels:
                    image = np.array(channels["Y"].pixels, dtype=np.float32)
                elif "RGB" in channels:   # OpenEXR 3's Python API groups R, G, B in one
                    image = np.array(channels["RGB"].pixels, dtype=np.float32)
                elif all(c in channels for c in "RGB"):
                    image = np.stack([np.array(channels[c].pixels, dtype=np.float32)
                                      for c in "RGB"], -1)
                else:
                    image = None
        except (OSError, RuntimeError, ValueError) as err:
            # OpenEXR's reason, the line it prints starting with the file name, says more
            said = [line[len(f"{path}: "):] for line in captured().splitlines()
                    if line.startswith(f"{path}: ")]
            reason = said[-1] if said else str(err).replace(f" '{path}'", "")
            raise ImageError(path, f"is not a readable EXR ({reason})") from None
        text = captured()
    if text:        # what a successful read printed is not ours to swallow
        sys.stderr.write(text)
    if image is None:
        raise ImageError(path, f"has no Y or R, G, B channels (found {found})")
    return image


def check_readable(path) -> None:
    """Raise ImageError unless ``path`` is a file that reads back completely: EXR and PNG
    images are decoded, .npy arrays loaded, anything else read."""
    path = Path(path)
    if not path.is_file():
        raise ImageError(path, "is missing")
    suffix = path.suffix.lower()
    if suffix == ".exr":
        read_exr(path)
        return
    try:
        if suffix == ".png":
            from PIL import Image
            with Image.open(path) as im:
                im.load()
        elif suffix == ".npy":
            np.load(path, allow_pickle=False)
        else:
            path.read_bytes()
    except (OSError, ValueError, SyntaxError) as err:   # PIL raises SyntaxError for bad PNGs
        raise ImageError(path, f"cannot be read ({err})") from None


def pyplot():
    """matplotlib.pyplot on the file-only Agg backend (lowdisc writes figures without a
    display); the one place that sets matplotlib up."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def _save_png(path, rgb_or_grey, **imshow):
    plt = pyplot()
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
