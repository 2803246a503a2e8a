"""Helpers that every part's report section shares: number formatting, grouping rows,
sampler order, and the log-log error plots' axes and files.

Each part writes its own section (its module's ``report``, registered in ``parts``);
``report.write_report`` assembles them. These helpers live here so that the sections do
not copy them.
"""

from __future__ import annotations

from collections import defaultdict
from pathlib import Path

import numpy as np

from .. import images
from ..images import pyplot  # noqa: F401  (the report sections draw with it)


def fmt(x, digits=4):
    if x is None or (isinstance(x, float) and not np.isfinite(x)):
        return "-"
    if isinstance(x, (int, np.integer)):
        return str(x)
    return f"{x:.{digits}g}"


def group(rows, *keys):
    out = defaultdict(list)
    for r in rows:
        out[tuple(r.get(k) for k in keys)].append(r)
    return out


def order(labels, config):
    """Sampler labels in the order of ``config.samplers`` (others last)."""
    rank = {s: i for i, s in enumerate(config.samplers)}
    return sorted(labels, key=lambda s: rank.get(s, 999))


def label_axes(ax, title: str, xlabel: str, ylabel: str, legend_size: int,
               title_size: int | None = None) -> None:
    """Title, labels, log grid and legend of one error-against-time panel."""
    ax.set_title(title, **({"fontsize": title_size} if title_size else {}))
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=legend_size)


def save_plot(fig, out_dir, name: str, dpi: int) -> str:
    """Lay out, write plots/``name`` under ``out_dir`` and close ``fig``; returns the path
    relative to ``out_dir``, as the report links it."""
    fig.tight_layout()
    images.save_figure(fig, Path(out_dir) / "plots" / name, dpi=dpi)
    pyplot().close(fig)
    return f"plots/{name}"
