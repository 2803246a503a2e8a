"""Exact pixel averages of the diagonal grid: the area of each pixel square covered by the
union of the bands |x + y - s m| < h and |x - y - s n| < h, with h = w / sqrt(2).

Inclusion-exclusion: area(B1 u B2) = area(B1) + area(B2) - area(B1 n B2). The bands of one
family are disjoint (``patterns.check_grid`` requires w < s / sqrt(2)), so each term is a
sum over single bands, or over single crossings.

- One band inside the unit square is a slab between two lines x +- y = const. The area of
  the square below x + y = tau is the triangular distribution's CDF
  G(tau) = tau^2/2 - (tau - 1)_+^2 (tau clipped to [0, 2]), exact and vectorised.
- A crossing B1_m n B2_n is a square turned 45 degrees (half-diagonal h) about
  (s(m+n)/2, s(m-n)/2). Its overlap with the pixel is the integral over x of the covered
  height L(x) = max(0, min(1, u1 - x, x - v0) - max(0, u0 - x, x - v1)), a piecewise-linear
  function whose kinks all lie where two of its six lines cross: so the trapezoid rule on
  those 12 crossings (and the pixel's two sides) integrates it exactly. Only the few
  pixels near each crossing are visited.
"""

from __future__ import annotations

import math

import numpy as np

from ..patterns import check_grid, check_size

# Items (pixel, crossing) handled per vectorised step, to bound the temporary arrays.
_CHUNK = 1 << 18


def _below_diagonal(tau):
    """Area of the unit square under the line x + y = tau."""
    t = np.clip(tau, 0.0, 2.0)
    return 0.5 * t * t - np.square(np.maximum(t - 1.0, 0.0))


def _family_area(offset, spacing: float, half: float):
    """Area of a pixel covered by the bands |t - spacing m| < half of one family, where the
    family's coordinate t (x + y, or x - y) spans [offset, offset + 2] over the pixel."""
    first = np.floor((offset - half) / spacing)
    count = int(math.floor((2.0 + 2.0 * half) / spacing)) + 2
    area = np.zeros(np.broadcast(offset, first).shape)
    for r in range(count):
        centre = spacing * (first + r) - offset
        area += _below_diagonal(centre + half) - _below_diagonal(centre - half)
    return area


def _crossing_area(u0, u1, v0, v1):
    """Area of the unit square with u0 < x + y < u1 and v0 < x - y < v1 (arrays, 1-D)."""
    c = np.array([0.0, 1.0])
    u = np.stack([u0, u1], axis=1)
    v = np.stack([v0, v1], axis=1)
    knots = np.concatenate([
        (u[:, :, None] - c).reshape(-1, 4),                       # y = u - x meets y = c
        (v[:, :, None] + c).reshape(-1, 4),                       # y = x - v meets y = c
        (0.5 * (u[:, :, None] + v[:, None, :])).reshape(-1, 4),   # y = u - x meets y = x - v
        np.zeros((len(u0), 1)), np.ones((len(u0), 1))], axis=1)
    x = np.sort(np.clip(knots, 0.0, 1.0), axis=1)
    top = np.minimum(np.minimum(1.0, u1[:, None] - x), x - v0[:, None])
    bottom = np.maximum(np.maximum(0.0, u0[:, None] - x), x - v1[:, None])
    height = np.maximum(top - bottom, 0.0)
    return np.sum(np.diff(x, axis=1) * 0.5 * (height[:, 1:] + height[:, :-1]), axis=1)


def _crossing_items(width: int, height: int, spacing: float, half: float):
    """(i, j, m, n): each pixel (column i, row j) that crossing (m, n) may reach, in chunks
    of bounded size (their number grows like W H / s^2)."""
    # Centre of crossing (m, n): x = s (m + n) / 2, y = s (m - n) / 2; it reaches h beyond.
    reach = int(math.floor(2.0 * half)) + 2
    di, dj = (a.ravel() for a in np.meshgrid(np.arange(reach), np.arange(reach)))
    grow = 2.0 * half / spacing
    m_all = np.arange(math.floor(-grow) - 1, math.ceil((width + height) / spacing + grow) + 2)
    per_m = 2 * int(math.ceil(min(width, height) / spacing + 2 * grow)) + 4
    step = max(1, _CHUNK // (per_m * reach * reach))
    for start in range(0, len(m_all), step):
        m = m_all[start:start + step]
        # 0 - h < x < W + h and 0 - h < y < H + h, solved for n at fixed m (widened by one).
        lo = np.maximum(np.floor(-grow - m), np.floor(m - 2.0 * height / spacing - grow)) - 1
        hi = np.minimum(np.ceil(2.0 * width / spacing + grow - m), np.ceil(m + grow)) + 1
        count = np.maximum(hi - lo + 1, 0).astype(np.int64)
        if count.sum() == 0:
            continue
        mm = np.repeat(m, count).astype(np.float64)
        nn = np.repeat(lo, count) + (np.arange(count.sum()) - np.repeat(np.cumsum(count) - count, count))
        xc = 0.5 * spacing * (mm + nn)
        yc = 0.5 * spacing * (mm - nn)
        near = (xc > -half) & (xc < width + half) & (yc > -half) & (yc < height + half)
        mm, nn, xc, yc = mm[near], nn[near], xc[near], yc[near]
        # The crossing's bounding box is [xc - h, xc + h] x [yc - h, yc + h].
        i = (np.floor(xc - half)[:, None] + di).ravel()
        j = (np.floor(yc - half)[:, None] + dj).ravel()
        mm = np.repeat(mm, reach * reach)
        nn = np.repeat(nn, reach * reach)
        keep = (i >= 0) & (i < width) & (j >= 0) & (j < height)
        yield i[keep], j[keep], mm[keep], nn[keep]


def _crossings(width: int, height: int, spacing: float, half: float) -> np.ndarray:
    """Area of each pixel covered by both families (shape (height, width))."""
    out = np.zeros((height, width))
    for i, j, m, n in _crossing_items(width, height, spacing, half):
        u_centre = spacing * m - (i + j)                  # in the pixel's own frame
        v_centre = spacing * n - (i - j)
        area = _crossing_area(u_centre - half, u_centre + half, v_centre - half, v_centre + half)
        np.add.at(out, (j.astype(np.int64), i.astype(np.int64)), area)
    return out


def diagonal_grid(width: int, height: int, spacing: float = 16.0,
                  line_width: float = 0.5) -> np.ndarray:
    """Exact pixel averages of the grid of ``lowdisc.patterns.diagonal_grid``.

    float64 array of shape (height, width), values in [0, 1]. ``spacing`` > 0 and
    0 < ``line_width`` < spacing / sqrt(2) (pixels).
    """
    width, height = check_size("width", width), check_size("height", height)
    spacing, line_width = check_grid(spacing, line_width)
    half = line_width / math.sqrt(2.0)
    i = np.arange(width, dtype=np.float64)[None, :]
    j = np.arange(height, dtype=np.float64)[:, None]
    covered = (_family_area(i + j, spacing, half)
               + _family_area(i - j - 1.0, spacing, half)
               - _crossings(width, height, spacing, half))
    # Exact areas lie in [0, 1]; rounding (~1e-15) may step just outside.
    return np.clip(covered, 0.0, 1.0)
