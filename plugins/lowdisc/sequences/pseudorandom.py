"""The pseudo-random baseline ("random"): a counter-based generator.

Value (seed, index, dimension) is the word hash_words(seed, index, dimension) of
``hashing``: three chained rounds of the bijective ``mix32`` finaliser. Nothing is
sequential, so every value is random access (the same number in a numpy loop or a Dr.Jit
kernel lane) and a stream is reproduced exactly by its seed; this is the counter-based
idea of Salmon et al. (2011, "Parallel random numbers: as easy as 1, 2, 3"), here with a
hash instead of a block cipher. It stands in for the paper's HP-UX ``rand()``.

The index is hashed before the dimension is mixed in, so dimension d is not a shifted copy
of dimension 0 (as it would be with mix32(c_d + index * constant) for any constants c_d).

There is no randomisation to choose (``scramble`` accepts only ``"none"``) and no per-pixel
form: inside Mitsuba the built-in ``independent`` sampler plays this role.
"""

from __future__ import annotations

import numpy as np

from .. import validation
from . import arrays, hashing

SCRAMBLES = ("none",)
EXTENSIBLE = True    # a sequence: values start.. follow the first start (lowdisc.sequences.engine)
MAX_POINTS = 1 << 32


def _check_seed(seed) -> int:
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)):
        raise ValueError(f"seed must be an integer (used modulo 2^32), got {seed!r}")
    return int(seed) & arrays.U32_MASK


def words(index, dim, seed=0):
    """Words of dimension ``dim`` at ``index`` (numpy uint32 or Dr.Jit UInt32 arrays, or
    ints) under ``seed``: the random-access form of the generator."""
    return hashing.hash_words(seed, index, dim)


def point_columns(n: int, dim: int = 2, scramble: str = "none", seed: int = 0, *,
                  start: int = 0):
    """``(n, columns)``: the arguments of ``points`` validated, and ``columns(i, seed)``,
    the ``dim`` word columns of values ``start + i`` (numpy or Dr.Jit word arrays; seed an
    int or a word of the same kind): the code ``points`` runs on numpy and the Dr.Jit
    backend (``sequences.backends``) as a kernel."""
    if scramble not in SCRAMBLES:
        raise ValueError(f"scramble must be 'none' for the random sequence (its values are "
                         f"already random; change seed instead), got {scramble!r}")
    n = validation.check_int(n, "n", 0, MAX_POINTS, " (at most 2^32)")
    dim = validation.check_int(dim, "dim", 1)
    start = validation.check_int(start, "start", 0, MAX_POINTS - n,
                                 f" (the values are indexed by one word: n = {n})")
    _check_seed(seed)

    def columns(index, seed):
        if start:
            index = index + start
        per_index = hashing.hash_words(seed, index)  # shared by every dimension
        return [hashing.hash_combine(per_index, hashing.word(d, like=per_index))
                for d in range(dim)]
    return n, columns


def points(n: int, dim: int = 2, scramble: str = "none", seed: int = 0, *,
           start: int = 0) -> np.ndarray:
    """Values start..start+n-1 of dimensions 0..dim-1 under ``seed``, float64 in [0, 1).

    Row i, column d is ``words(i, d, seed) / 2^32``. ``scramble`` must be ``"none"``: the
    values are already random; ``seed`` (an integer, used modulo 2^32) selects the stream.
    """
    n, columns = point_columns(n, dim, scramble, seed, start=start)
    index = np.arange(n, dtype=np.uint64).astype(np.uint32)
    w = np.empty((n, dim), dtype=np.uint32)
    for d, col in enumerate(columns(index, _check_seed(seed))):
        w[:, d] = col
    return arrays.to_float64(w)
