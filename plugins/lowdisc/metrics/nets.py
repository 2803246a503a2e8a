"""Combinatorial stratification tests: (t, m, d)-nets, N-rooks (Latin hypercube), strata.

A (t, m, d)-net in base b (Niederreiter 1992, Def. 4.1) is a set of b^m points in which
every elementary interval prod_k [i_k b^-q_k, (i_k + 1) b^-q_k) of volume b^(t-m), that is
with q_1 + ... + q_d = m - t, holds exactly b^t points. An N-rooks set (Shirley 1991; a
Latin hypercube in d dimensions) has one point in each of the N equal slabs of every axis.

Cells [i/n, (i+1)/n) are bounded by the doubles nearest i/n, so that a point computed as
i/n in floating point (a lattice point, say) lies in cell i as intended; for n a power of
two the boundaries are exact and a cell is floor(x n).
"""

from __future__ import annotations

import operator
from itertools import combinations

import numpy as np

from .discrepancy import as_unit_points


def _cells(x: np.ndarray, n: int) -> np.ndarray:
    """Index i of the cell [i/n, (i+1)/n) that holds each value of ``x`` (in [0, 1))."""
    if n & (n - 1) == 0:
        return np.floor(x * n).astype(np.int64)
    return np.searchsorted(np.arange(1, n) / n, x, side="right").astype(np.int64)


def _check_int(value, name: str, low: int) -> int:
    try:
        number = operator.index(value)
    except TypeError:
        number = None
    if number is None or isinstance(value, bool) or number < low:
        raise ValueError(f"{name} must be an integer >= {low}, got {value!r}")
    return number


def _shapes(total: int, d: int):
    """Every (q_1, ..., q_d) of non-negative integers with sum ``total`` (stars and bars)."""
    for bars in combinations(range(total + d - 1), d - 1):
        edges = (-1,) + bars + (total + d - 1,)
        yield tuple(edges[k + 1] - edges[k] - 1 for k in range(d))


def net_defects(points, m: int, t: int = 0, base: int = 2) -> list[tuple[int, ...]]:
    """The elementary-interval shapes (q_1, ..., q_d) in which ``points`` fail to be a net.

    ``points`` (N, d) must hold N = base^m points. A shape fails when some elementary
    interval with side base^-q_k on axis k (q_1 + ... + q_d = m - t) does not hold
    exactly base^t points. An empty list means a (t, m, d)-net in base ``base``.
    """
    m = _check_int(m, "m", 0)
    t = _check_int(t, "t", 0)
    base = _check_int(base, "base", 2)
    if t > m:
        raise ValueError(f"t must be in 0..m = 0..{m}, got {t}")
    p = as_unit_points(points)
    n, d = p.shape
    if n != base ** m:
        raise ValueError(f"points must hold base^m = {base}^{m} = {base ** m} points, got {n}")
    depth = m - t
    cells = [[_cells(p[:, k], base ** q) for q in range(depth + 1)] for k in range(d)]
    defects = []
    for shape in _shapes(depth, d):
        index = np.zeros(n, dtype=np.int64)
        for k, q in enumerate(shape):
            index = index * base ** q + cells[k][q]
        counts = np.bincount(index, minlength=base ** depth)
        if np.any(counts != base ** t):
            defects.append(shape)
    return defects


def is_net(points, m: int, t: int = 0, base: int = 2) -> bool:
    """True iff the base^m ``points`` form a (t, m, d)-net in base ``base`` (all shapes)."""
    return not net_defects(points, m, t, base)


def is_n_rooks(points) -> bool:
    """True iff each of the N slabs [i/N, (i+1)/N) of every axis holds exactly one point.

    In 2D: one point in every row and every column (N-rooks); in d dimensions, a Latin
    hypercube.
    """
    p = as_unit_points(points)
    n = len(p)
    return all(np.array_equal(np.bincount(_cells(p[:, k], n), minlength=n), np.ones(n))
               for k in range(p.shape[1]))


def is_stratified(points, nx: int, ny: int) -> bool:
    """True iff each of the nx x ny strata of the unit square holds N / (nx ny) points.

    ``points`` (N, 2); N must be a multiple of nx * ny (else ValueError).
    """
    nx = _check_int(nx, "nx", 1)
    ny = _check_int(ny, "ny", 1)
    p = as_unit_points(points)
    n, d = p.shape
    if d != 2:
        raise ValueError(f"points must have shape (N, 2), got shape {p.shape}")
    if n % (nx * ny):
        raise ValueError(f"the number of points ({n}) must be a multiple of nx * ny = {nx * ny}")
    counts = np.bincount(_cells(p[:, 0], nx) * ny + _cells(p[:, 1], ny), minlength=nx * ny)
    return bool(np.all(counts == n // (nx * ny)))
