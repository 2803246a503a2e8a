"""Discrepancy of point sets in the unit cube: exact star, L2-star, and the paper's estimator.

- ``star_discrepancy``: the exact D* = sup over anchored boxes of |count/N - volume|, in 1D
  by Niederreiter's closed form (Niederreiter 1992, Thm 2.6) and in 2D by a sweep over the
  grid of point coordinates, on which the supremum is attained (the standard
  discretisation; cf. Dobkin, Eppstein and Mitchell 1996), O(N^2) time, O(N) memory.
- ``l2_star_discrepancy``: Warnock's (1972) closed form of the L2 norm of the local
  discrepancy, any dimension.
- ``paper_discrepancy``: the Monte-Carlo average of |n/N - ab| over random anchored boxes
  that Doi, Yamaguchi and Chiba (1997) report as "discrepancy" in their Table 3.
"""

from __future__ import annotations

import math

import numpy as np

from ..validation import is_int   # 2.0 and True are refused, not truncated


def as_unit_points(points, name: str = "points") -> np.ndarray:
    """``points`` as a float64 array of shape (N, d), N >= 1, every value in [0, 1).

    A 1D array of N values is N points in one dimension. Raises ValueError naming
    ``name`` otherwise (empty set, wrong rank, NaN or inf, values outside [0, 1)).
    """
    p = np.asarray(points, dtype=np.float64)
    if p.ndim == 1:
        p = p[:, None]
    if p.ndim != 2:
        raise ValueError(f"{name} must have shape (N,) or (N, d), got shape {p.shape}")
    if p.shape[0] < 1 or p.shape[1] < 1:
        raise ValueError(f"{name} must hold at least one point of at least one dimension, "
                         f"got shape {p.shape}")
    if not np.all(np.isfinite(p)):
        raise ValueError(f"{name} must be finite; it contains NaN or inf")
    if p.min() < 0.0 or p.max() >= 1.0:
        raise ValueError(f"{name} must lie in [0, 1); got values in "
                         f"[{p.min()!r}, {p.max()!r}]")
    return p


def star_discrepancy(points) -> float:
    """Exact star discrepancy D* of a 1D or 2D point set.

    D* = sup over a in (0, 1]^d of |#{x_i in [0, a)}/N - vol([0, a))|; closed boxes
    [0, a] give the same supremum (each closed count is a limit of open ones), and both
    are searched, so D* is attained exactly, ties and points at 0 included. 1D:
    D* = 1/(2N) + max_i |x_(i) - (2i - 1)/(2N)| on the sorted points (valid with ties).
    2D: O(N^2) time, O(N) memory. Dimensions above 2 raise ValueError: exact algorithms
    there cost time exponential in d (Dobkin-Eppstein-Mitchell: O(N^(1 + d/2))) and the
    study does not need them; use ``l2_star_discrepancy`` instead.
    """
    p = as_unit_points(points)
    n, d = p.shape
    if d == 1:
        x = np.sort(p[:, 0])
        centres = (2.0 * np.arange(1, n + 1) - 1.0) / (2.0 * n)
        return float(0.5 / n + np.max(np.abs(x - centres)))
    if d == 2:
        return _star_discrepancy_2d(p)
    raise ValueError(f"star_discrepancy needs points of dimension 1 or 2, got dimension {d}; "
                     f"use l2_star_discrepancy for higher dimensions")


def _star_discrepancy_2d(p: np.ndarray) -> float:
    # Between consecutive point coordinates the count is constant and the volume grows,
    # so the supremum lies on the grid: "too few points" (volume - count) is largest for open
    # boxes [0,a) x [0,b) with a, b a coordinate or 1; "too many" (count - volume) for
    # closed boxes [0,a] x [0,b] with a, b coordinates. Sweep a over the distinct x
    # values, keeping for every grid b the number of points already passed with y < b.
    n = len(p)
    order = np.lexsort((p[:, 1], p[:, 0]))
    x, y = p[order, 0], p[order, 1]
    ys, y_index = np.unique(y, return_inverse=True)
    grid_b = np.append(ys, 1.0)
    # below[j] = #{swept points with y < grid_b[j]}; below[j + 1] = #{... with y <= ys[j]}
    below = np.zeros(len(grid_b), dtype=np.float64)
    xs, starts = np.unique(x, return_index=True)
    ends = np.append(starts[1:], n)
    nb_open, nb_closed = n * grid_b, n * ys
    worst = 0.0  # in units of 1/N
    for a, s, e in zip(xs, starts, ends):
        worst = max(worst, float(np.max(a * nb_open - below)))
        if e - s == 1:
            below[y_index[s] + 1:] += 1.0
        else:  # tied x: add the whole group before judging the closed boxes at a
            below += np.cumsum(np.bincount(y_index[s:e] + 1, minlength=len(grid_b)))
        worst = max(worst, float(np.max(below[1:] - a * nb_closed)))
    worst = max(worst, float(np.max(nb_open - below)))  # a = 1
    return worst / n


def l2_star_discrepancy(points, chunk: int | None = None) -> float:
    """Warnock's L2-star discrepancy T = (integral over a in [0,1]^d of local disc.^2)^(1/2).

    T^2 = 3^-d - (2^(1-d)/N) sum_i prod_k (1 - x_ik^2)
          + (1/N^2) sum_i sum_j prod_k (1 - max(x_ik, x_jk))      (Warnock 1972).
    This is the square root, unscaled: it equals ``scipy.stats.qmc.discrepancy(points,
    method="L2-star")`` (SciPy takes the root for this method only; its "CD", "WD" and
    "MD" are squares). O(N^2 d) time; the double sum runs over blocks of ``chunk`` rows
    (default: about 2^20 / N), so memory stays O(N * chunk).
    """
    p = as_unit_points(points)
    n, d = p.shape
    if chunk is None:
        chunk = max(1, (1 << 20) // n)
    if not is_int(chunk) or chunk < 1:
        raise ValueError(f"chunk must be a positive integer, got {chunk!r}")
    chunk = int(chunk)
    single = np.prod(1.0 - p * p, axis=1).sum()
    double = 0.0
    for start in range(0, n, chunk):
        block = p[start:start + chunk]
        prod = 1.0 - np.maximum(block[:, None, 0], p[None, :, 0])
        for k in range(1, d):
            prod *= 1.0 - np.maximum(block[:, None, k], p[None, :, k])
        double += float(prod.sum())
    t2 = 3.0 ** -d - 2.0 ** (1 - d) / n * single + double / (n * n)
    # Cancellation can leave a tiny negative T^2 for very uniform sets.
    return math.sqrt(max(t2, 0.0))


def paper_discrepancy(points, draws: int = 65536, seed: int = 0) -> float:
    """The paper's discrepancy estimator (Doi, Yamaguchi and Chiba 1997, Table 3).

    Draws ``draws`` anchored boxes [0, a) x [0, b) with a, b independent and uniform on
    [0, 1) (generator ``numpy.random.default_rng(seed)``), counts the n points inside each
    and returns the mean of |n/N - ab|. This is a Monte-Carlo estimate of the *average*
    local discrepancy (the L1-star discrepancy), not the supremum D*, so it never exceeds
    ``star_discrepancy``. The paper averaged 256 x 256 draws, the default. 1D sets use
    boxes [0, a). The counts are exact (integer ranks), in O(N^1.5 log N + draws sqrt N)
    time and O(N^1.5) memory.

    The paper's step (3) prints n/N - ab without bars, but the signed mean of a
    well-spread set is close to 0 (about 1e-4 over aligned Sobol' blocks of 16 points),
    while its Table 3 reports values of the size of the mean absolute value, so the
    absolute value is what it averaged. Averaged over the 256 aligned blocks
    [16k, 16k + 16) of unscrambled Sobol' points (one block per pixel, as a renderer reads a
    continuing sequence), this estimator gives 0.0275 for N = 16 against the paper's 0.027519.
    """
    p = as_unit_points(points)
    n, d = p.shape
    if not is_int(draws) or draws < 1:
        raise ValueError(f"draws must be a positive integer, got {draws!r}")
    if d > 2:
        raise ValueError(f"paper_discrepancy needs points of dimension 1 or 2, got dimension {d}")
    rng = np.random.default_rng(seed)
    corners = rng.random((int(draws), d))
    if d == 1:
        counts = np.searchsorted(np.sort(p[:, 0]), corners[:, 0], side="left")
        return float(np.mean(np.abs(counts / n - corners[:, 0])))
    counts = _count_below_left(p, corners[:, 0], corners[:, 1])
    return float(np.mean(np.abs(counts / n - corners[:, 0] * corners[:, 1])))


def _count_below_left(p: np.ndarray, a: np.ndarray, b: np.ndarray,
                      query_chunk: int = 8192) -> np.ndarray:
    """#{i : x_i < a_q and y_i < b_q} for every query q (2D dominance counting)."""
    n = len(p)
    order = np.argsort(p[:, 0], kind="stable")
    x = p[order, 0]
    y_sorted = np.sort(p[:, 1])
    # y_i < b  <=>  #{y < y_i} < #{y < b}: integer ranks make the keys below exact.
    rank = np.searchsorted(y_sorted, p[order, 1], side="left")
    # Points sorted by x, in blocks of B. For each whole-block prefix t*B, its y ranks
    # sorted and offset by t*(N+1), all in one array: one searchsorted answers "how many
    # of the first t*B points lie below b" for every query at once; the < B points of the
    # partial block are compared directly.
    block = max(1, math.isqrt(n))
    full = n // block
    keys = np.concatenate([np.sort(rank[:t * block]) + t * (n + 1)
                           for t in range(1, full + 1)])
    row_start = block * np.arange(full + 1) * (np.arange(full + 1) - 1) // 2
    padded = np.full((full + 1) * block, n, dtype=np.int64)  # rank n is below no b
    padded[:n] = rank
    rows = padded.reshape(full + 1, block)
    lane = np.arange(block)
    counts = np.empty(len(a), dtype=np.int64)
    for s in range(0, len(a), query_chunk):
        k = np.searchsorted(x, a[s:s + query_chunk], side="left")
        rb = np.searchsorted(y_sorted, b[s:s + query_chunk], side="left")
        t = k // block
        whole = np.searchsorted(keys, t * (n + 1) + rb, side="left") - row_start[t]
        rest = (rows[t] < rb[:, None]) & (lane < (k - t * block)[:, None])
        counts[s:s + query_chunk] = whole + rest.sum(axis=1)
    return counts
