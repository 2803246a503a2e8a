"""Jittered (stratified) sampling: one uniform random point in each cell of a grid.

For N points the unit square is cut into rows x cols = N equal cells, and point s (in
row-major order: row s // cols, column s % cols) is uniform in its cell (Cook 1986; the
paper's "jittered" baseline). When N is a perfect square the grid is sqrt(N) x sqrt(N).
Otherwise it is the most nearly square factorisation: rows = the largest divisor of N not
above sqrt(N), cols = N / rows >= rows, so x gets the finer division (12 -> 3 x 4,
8 -> 2 x 4). A prime N degenerates to 1 x N, stratified in x only; ``grid_shape`` warns
whenever cols > 4 rows, because such a grid is little better than random in y.

The jitter words are counter-based hashes (``hashing.hash_words``) of (seed, a tag of this
module, point, coordinate), so a set is reproduced by its seed and is independent of the
"random" stream of the same seed. Coordinates are 32-bit fixed point: cell c of K along an
axis spans the words [ceil(c 2^32 / K), ceil((c+1) 2^32 / K)), and the jitter maps a
uniform word into that span with one high multiply, so a point never leaves its cell,
whatever the rounding, and every value is below 1.

More dimensions: coordinates are taken in pairs (0, 1), (2, 3), ...; each pair is its own
jittered set, and pair p >= 1 lists its cells in an order shuffled by a seeded
pseudo-random permutation (``hashing.permute_index``; the nested ``hashing.shuffle_low_bits``
would keep the top bit of the cell index, so y of pair p would follow y of pair 0), so
pairs are stratified but not correlated with each other (padding). An odd last coordinate
is 1D jittered with N cells, likewise shuffled (dim = 1: N cells in order). ``scramble``
accepts only ``"none"``: the jitter itself is the randomisation.
"""

from __future__ import annotations

import math
import warnings

import numpy as np

from .. import validation
from . import arrays, hashing

SCRAMBLES = ("none",)
EXTENSIBLE = False   # a point set fixed by N (its grid)
MAX_POINTS = 1 << 30
ASPECT_WARNING = 4  # warn when a non-square N forces cols > ASPECT_WARNING * rows

_JITTER_TAG = 0x717E
_ORDER_TAG = 0x0D3E


def grid_shape(n: int, warn: bool = True) -> tuple[int, int]:
    """(rows, cols) of the jittering grid for N points: rows <= cols, rows * cols = N,
    rows the largest divisor of N not above sqrt(N)."""
    n = validation.check_int(n, "n", 1, MAX_POINTS, " (at most 2^30)")
    rows = next(r for r in range(math.isqrt(n), 0, -1) if n % r == 0)
    cols = n // rows
    if warn and cols > ASPECT_WARNING * rows:
        warnings.warn(f"jittered: N = {n} has no factorisation closer to square than "
                      f"{rows} x {cols}, so its points are stratified in {cols} columns "
                      f"but only {rows} row(s)", stacklevel=2)
    return rows, cols


def cell_words(cell, cells: int, jitter):
    """Words of a point placed by the word ``jitter`` inside cell ``cell`` of ``cells``
    equal cells of [0, 1) (numpy or Dr.Jit word arrays; cell < cells <= 2^30); the
    intermediates take 64 bits (numpy uint64, Dr.Jit UInt64)."""
    k = int(cells)
    if arrays.is_jit(cell):
        import drjit as dr
        wide = dr.uint64_array_t(type(cell))
        c = wide(cell)
        lo = ((c << 32) + (k - 1)) // k
        hi = (((c + 1) << 32) + (k - 1)) // k
        offset = (wide(jitter) * (hi - lo)) >> 32
        return type(cell)(lo + offset)
    c = arrays.u32(cell).astype(np.uint64)
    k = np.uint64(k)
    lo = ((c << np.uint64(32)) + k - np.uint64(1)) // k
    hi = (((c + np.uint64(1)) << np.uint64(32)) + k - np.uint64(1)) // k
    offset = (arrays.u32(jitter).astype(np.uint64) * (hi - lo)) >> np.uint64(32)
    return (lo + offset).astype(np.uint32)


def _jitter(seed, index, coordinate: int):
    return hashing.hash_combine(hashing.hash_words(seed, _JITTER_TAG, index),
                                hashing.word(coordinate, like=index))


def _check_seed(seed) -> None:
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)):
        raise ValueError(f"seed must be an integer (used modulo 2^32), got {seed!r}")


def point_columns(n: int, dim: int = 2, scramble: str = "none", seed: int = 0):
    """``(N, columns)``: the arguments of ``points`` validated, and ``columns(s, seed)``,
    the ``dim`` word columns of the points of cells s (numpy or Dr.Jit word arrays; seed
    an int or a word of the same kind). No stratum depends on another (each point is a
    hash of its own cell index), so this is the code ``points`` runs on numpy and the
    Dr.Jit backend (``sequences.backends``) as a kernel; the padding permutations walk
    their cycles in a symbolic loop there."""
    if scramble not in SCRAMBLES:
        raise ValueError(f"scramble must be 'none' for jittered sampling (the jitter is "
                         f"already random; change seed instead), got {scramble!r}")
    dim = validation.check_int(dim, "dim", 1)
    _check_seed(seed)
    dim = int(dim)
    rows, cols = grid_shape(n, warn=dim >= 2)
    n = rows * cols

    def columns(index, seed):
        out = [None] * dim
        for p in range((dim + 1) // 2):
            if p == 0:
                cell = index
            else:
                order = hashing.hash_words(seed, _ORDER_TAG, p)
                if not arrays.is_jit(order):
                    order = np.broadcast_to(order, index.shape)
                cell = hashing.permute_index(index, n, order)
            d = 2 * p
            if d + 1 < dim:
                out[d] = cell_words(cell % cols, cols, _jitter(seed, index, d))
                out[d + 1] = cell_words(cell // cols, rows, _jitter(seed, index, d + 1))
            else:
                out[d] = cell_words(cell, n, _jitter(seed, index, d))
        return out
    return n, columns


def words(n: int, dim: int = 2, seed: int = 0) -> np.ndarray:
    """The N jittered points as words, numpy uint32, shape (N, dim) (see module doc)."""
    n, columns = point_columns(n, dim, "none", seed)
    index = np.arange(n, dtype=np.uint32)
    out = np.empty((n, int(dim)), dtype=np.uint32)
    for d, col in enumerate(columns(index, seed)):
        out[:, d] = col
    return out


def points(n: int, dim: int = 2, scramble: str = "none", seed: int = 0) -> np.ndarray:
    """N jittered points in ``dim`` dimensions, float64 in [0, 1); row s is cell s."""
    if scramble not in SCRAMBLES:
        raise ValueError(f"scramble must be 'none' for jittered sampling (the jitter is "
                         f"already random; change seed instead), got {scramble!r}")
    return arrays.to_float64(words(n, dim, seed))
