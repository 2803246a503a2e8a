"""Exact pixel averages of the diagonal grid: the area of each pixel square covered by the
union of the bands |x + y - s m| < h and |x - y - s n| < h, with h = w / sqrt(2).

Inclusion-exclusion: area(B1 u B2) = area(B1) + area(B2) - area(B1 n B2), with B1 the
bands in u = x + y and B2 those in v = x - y. In (u, v) the pixel (column i, row j) is the
diamond |u - u0| + |v - v0| <= 1 about (u0, v0) = (i + j + 1, i - j), and dx dy = du dv / 2.
Both terms come from one closed form per coordinate: for the band set
V = union_n (s n - h, s n + h) (disjoint: ``patterns.check_grid`` requires w < s / sqrt(2)),
the cumulative measure K(t) = |V n [-h, t]| and its integral E(t) = int_{-h}^t K are exact
piecewise polynomials of t (``_second_antiderivative``).

- One family: the area of B1 in the pixel is int 1_U(u0 + a) (1 - |a|) da, the second
  difference E(u0 + 1) - 2 E(u0) + E(u0 - 1): O(1) per pixel however many bands cross it.
- Both: area(B1 n B2) = 1/2 int_{-1}^{1} 1_U(u0 + a) L(1 - |a|) da, with
  L(z) = |V n [v0 - z, v0 + z]| = M'(z) and M(z) = E(v0 + z) + E(v0 - z) - 2 E(v0). Each
  u-band meeting the diamond contributes differences of M at its clipped ends (split at
  a = 0): a pixel costs one item per u-band in it (about 2 / s + 3), and only pixels that
  both families reach are visited. (The previous route visited every pixel-crossing pair,
  about W H (2 / s)^2 of them: minutes at 16 x 16 and s = 0.001.)

Rounding. V is symmetric about each band centre, so each centre is first reduced to
-|c|, c = centre - s round(centre / s): the nearest band edge is then -h. Pixels with no
band edge within reach of the diamond are exactly 0 or 1 (inside a band); the others see
t + h in [-2, 2] (plus whole periods when s < 2), where E is a sum of terms of one sign
(``_second_antiderivative``), so its values stay of order 1 + h / s and the differences
lose nothing to cancellation.
"""

from __future__ import annotations

import math

import numpy as np

from ..patterns import check_grid, check_size

# (pixel, u-band) items handled per vectorised step, to bound the temporary arrays.
_CHUNK = 1 << 20


def _second_antiderivative(t, spacing: float, half: float):
    """E(t) = int_{-h}^t K, K(t) = |V n [-h, t]| (signed), V = union_n (s n - h, s n + h).

    With t + h = q s + r (q integer, 0 <= r < s), K = 2 h q + min(r, 2 h) and

        E = h s q (q - 1) + q (2 h s - 2 h^2) + 2 h q r + phi(r)          (q >= 0)
          = h s q (q + 1) + 2 h (q + 1) (r - h) + psi(r)                  (q < 0)

    with phi(r) = int_0^r min(., 2 h) (r^2 / 2 up to 2 h, then 2 h r - 2 h^2) and
    psi(r) = phi(r) - 2 h r + 2 h^2 = max(2 h - r, 0)^2 / 2. Each form is a sum of
    nonnegative terms where it is used near the band at 0 (q = 0: phi; q = -1: psi), so
    no large terms cancel.
    """
    s, h = spacing, half
    q = np.floor((t + h) / s)
    r = np.clip(t + h - q * s, 0.0, s)           # E is continuous: rounding stays small
    up = h * s * q * (q - 1.0) + q * (2.0 * h * s - 2.0 * h * h) + 2.0 * h * q * r + \
        np.where(r <= 2.0 * h, 0.5 * r * r, 2.0 * h * (r - h))
    down = h * s * q * (q + 1.0) + 2.0 * h * (q + 1.0) * (r - h) + \
        0.5 * np.square(np.maximum(2.0 * h - r, 0.0))
    return np.where(q >= 0, up, down)


def _reduced(centre, spacing: float):
    """-|c|, c = ``centre`` about its nearest band centre s m: in [-s/2, 0]. The band set
    is symmetric about each band centre, so the areas depend on |c| only; at -|c| the
    nearest band edge is -h (that of band 0)."""
    centre = np.asarray(centre, dtype=np.float64)
    return -np.abs(centre - spacing * np.round(centre / spacing))


def _family_area(centre, spacing: float, half: float):
    """Area of a pixel covered by the bands |t - spacing m| < half of one family, where the
    pixel's diamond is centred at t = ``centre`` of the family's coordinate (x + y, or
    x - y) and spans centre +- 1."""
    c = _reduced(centre, spacing)
    # no band edge within reach (the nearest is -h): the pixel is inside a band or outside
    area = np.where(c > -half, 1.0, 0.0)
    near = np.abs(c + half) < 1.0
    t = c[near]
    e = lambda x: _second_antiderivative(x, spacing, half)  # noqa: E731
    area[near] = e(t + 1.0) - 2.0 * e(t) + e(t - 1.0)
    return area


def _crossings(width: int, height: int, spacing: float, half: float) -> np.ndarray:
    """Area of each pixel covered by both families (shape (height, width))."""
    s, h = spacing, half
    out = np.zeros((height, width))
    reach = 1.0 + h                                    # a band centre the diamond meets
    # u0 = i + j + 1 and v0 = i - j about their nearest bands: functions of one index each
    mu_of = _reduced(np.arange(width + height - 1) + 1.0, s)
    nu_of = _reduced(np.arange(-(height - 1), width, dtype=np.float64), s)
    i = np.arange(width)[None, :]
    j = np.arange(height)[:, None]
    rows, cols = np.nonzero((mu_of > -reach)[i + j] & (nu_of > -reach)[i - j + height - 1])
    mu, nu = mu_of[rows + cols], nu_of[cols - rows + height - 1]
    if len(rows) == 0:
        return out
    # L(z) = 2 z for all z <= 1 when the v-diamond lies inside the band: M(z) = z^2 exactly
    inside = nu + half >= 1.0
    # the u-bands meeting a in [-1, 1]: centres s m - mu relative to the pixel centre
    m_lo = np.floor((mu - reach) / s)
    count = (np.ceil((mu + reach) / s) - m_lo + 1).astype(np.int64)
    e = lambda x: _second_antiderivative(x, s, h)  # noqa: E731
    area = np.zeros(len(rows))
    ends = np.cumsum(count)
    start = 0
    while start < len(rows):
        # pixels [start, stop), at most _CHUNK items (at least one pixel)
        base = ends[start] - count[start]
        stop = max(start + 1, int(np.searchsorted(ends, base + _CHUNK, side="right")))
        k = np.repeat(np.arange(start, stop), count[start:stop])
        first = np.repeat(ends[start:stop] - count[start:stop], count[start:stop])
        m = m_lo[k] + (np.arange(len(k)) + base - first)
        centre = s * m - mu[k]
        lo = np.clip(centre - h, -1.0, 1.0)
        hi = np.clip(centre + h, -1.0, 1.0)
        v, ev, full = nu[k], 2.0 * e(nu[k]), inside[k]

        def big_m(z):       # M(z) = int_0^z |V n [v0 - z', v0 + z']| dz'
            return np.where(full, z * z, e(v + z) + e(v - z) - ev)

        p0, p1 = np.maximum(lo, 0.0), np.maximum(hi, 0.0)      # the part with a >= 0
        n0, n1 = np.minimum(lo, 0.0), np.minimum(hi, 0.0)      # the part with a <= 0
        value = (big_m(1.0 - p0) - big_m(1.0 - p1)) + (big_m(1.0 + n1) - big_m(1.0 + n0))
        area[start:stop] = 0.5 * np.bincount(k - start, weights=value,
                                             minlength=stop - start)
        start = stop
    out[rows, cols] = area
    return out


def diagonal_grid(width: int, height: int, spacing: float = 16.0,
                  line_width: float = 0.5) -> np.ndarray:
    """Exact pixel averages of the grid of ``lowdisc.patterns.diagonal_grid``.

    float64 array of shape (height, width), values in [0, 1]. ``spacing`` > 0 and
    0 < ``line_width`` < spacing / sqrt(2) (pixels). Cost: O(W H) for the single
    families, plus one item per (pixel, band) where both families reach a pixel.
    """
    width, height = check_size("width", width), check_size("height", height)
    spacing, line_width = check_grid(spacing, line_width)
    half = line_width / math.sqrt(2.0)
    i = np.arange(width)[None, :]
    j = np.arange(height)[:, None]
    # a family's area depends on one index, i + j (u0 = i + j + 1) or i - j (v0)
    along_u = _family_area(np.arange(width + height - 1) + 1.0, spacing, half)
    along_v = _family_area(np.arange(-(height - 1), width, dtype=np.float64), spacing, half)
    covered = (along_u[i + j] + along_v[i - j + height - 1]
               - _crossings(width, height, spacing, half))
    # Exact areas lie in [0, 1]; rounding (~1e-15) may step just outside.
    return np.clip(covered, 0.0, 1.0)
