"""Hammersley point set: point n of N is (n/N, Phi_2(n), Phi_3(n), Phi_5(n), ...).

Hammersley (1960); the paper's 2D form (n/N, Phi_2(n)). Radical inverses come from
``radical_inverse`` (exact words, rounded up); the first coordinate is the word
ceil(n 2^32 / N), rounded up for the same reason: n/N is the lower edge of its column
[n/N, (n+1)/N), and rounding up keeps every point in its column (N-rooks in x) for every
N <= 2^32. For N = 2^m the first two coordinates are bit-reversal partners (n/N holds the
m bits of n, Phi_2(n) the same bits mirrored), so every elementary interval
[i/2^a, (i+1)/2^a) x [k/2^(m-a), (k+1)/2^(m-a)) holds exactly one point: a (0, m, 2)-net in
base 2. Other N are allowed and still give a Hammersley set (n/N equally spaced, Phi_2
balanced on every dyadic scale), but not a net.

Randomisations (``scramble``):

- ``"none"``: the plain set, as the paper used it.
- ``"xor"``: a random digital shift in base 2 of n/N and Phi_2 (XOR with a random word), a
  digital shift in base b of Phi_b for the later dimensions. For N = 2^m the XOR flips a
  random subset of the m bits of n/N, which permutes the N columns (the set stays a net),
  and fills the 32 - m bits below them with the same random bits for every point: all
  points move by one common random offset inside their 1/N column.
- ``"owen"``: nested uniform scrambling (``hashing.nested_uniform_scramble``) of n/N and of
  Phi_2, which keeps the (0, m, 2)-net of N = 2^m (each scrambled coordinate maps
  elementary intervals onto elementary intervals); later dimensions are Owen-scrambled in
  their own bases (``radical_inverse``).

Both randomisations make every point uniform, so estimates are unbiased for every N. For N
not a power of two, n/N has infinite binary expansions and base-2 scrambling breaks their
equal spacing: the randomised first coordinate is no longer one point per column. Use
powers of two where the randomised set's structure matters.
"""

from __future__ import annotations

import numpy as np

from . import arrays, hashing, radical_inverse

SCRAMBLES = ("none", "xor", "owen")
MAX_DIM = len(radical_inverse.PRIMES) + 1
MAX_COUNT = 1 << 32

_TAG_DIM = 0x4A33
_TAG_NONE = 0xD1CE
# What each of our scrambles is in the bases of the later dimensions.
_RADICAL_SCRAMBLE = {"none": "none", "xor": "shift", "owen": "owen"}


def _check_scramble(scramble: str) -> None:
    if scramble not in SCRAMBLES:
        raise ValueError(f"scramble must be one of {', '.join(SCRAMBLES)}, not {scramble!r}")


def _check_n(n, name: str = "n") -> int:
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or not 1 <= n <= MAX_COUNT:
        raise ValueError(f"{name} must be an integer in 1..2^32, got {n!r}")
    return int(n)


def fraction_words(index, n: int):
    """Words ceil(index 2^32 / n) of the first coordinate index/n (index < n), exact.

    For index < n <= 2^32 the word stays below (index + 1) 2^32 / n, so below 2^32.
    """
    n = _check_n(n)
    m = n.bit_length() - 1
    if n == 1:
        # index is 0; a shift by 32 would be poison in a kernel (any value, each run)
        return index & 0
    if n == 1 << m:
        return index << (32 - m) if m < 32 else index
    if arrays.is_jit(index):
        import drjit as dr
        wide = dr.uint64_array_t(type(index))(index)
        return type(index)(((wide << 32) + (n - 1)) // n)
    wide = arrays.u32(index).astype(np.uint64)
    return (((wide << np.uint64(32)) + np.uint64(n - 1)) // np.uint64(n)).astype(np.uint32)


def _coordinate(index, n: int, d: int, scramble: str, seed):
    """Words of dimension ``d`` of the points ``index`` of the n-point set."""
    key = hashing.hash_words(seed, d, _TAG_DIM)
    if d == 0:
        return hashing.scramble_base2(fraction_words(index, n), scramble, key)
    base = int(radical_inverse.PRIMES[d - 1])
    return radical_inverse.scrambled_radical_inverse_words(
        index, base, _RADICAL_SCRAMBLE[scramble], key,
        digits=radical_inverse.digit_count(base, n - 1))


def point_columns(n: int, dim: int = 2, scramble: str = "none", seed: int = 0):
    """``(n, columns)``: the arguments of ``points`` validated, and ``columns(i, seed)``,
    the ``dim`` word columns of points i (numpy or Dr.Jit word arrays; seed an int or a
    word of the same kind): the code ``points`` runs on numpy and the Dr.Jit backend
    (``sequences.backends``) as a kernel."""
    _check_scramble(scramble)
    if isinstance(dim, bool) or not isinstance(dim, (int, np.integer)) or not 1 <= dim <= MAX_DIM:
        raise ValueError(f"dim must be an integer in 1..{MAX_DIM}, got {dim!r}")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)):
        raise ValueError(f"seed must be an integer, got {seed!r}")
    n = 0 if (hashing.is_int(n) and n == 0) else _check_n(n)
    dim = int(dim)

    def columns(index, seed):
        return [_coordinate(index, n, d, scramble, seed) for d in range(dim)]
    return n, columns


def points(n: int, dim: int = 2, scramble: str = "none", seed: int = 0) -> np.ndarray:
    """The ``n``-point Hammersley set in ``dim`` dimensions, float64 in [0, 1)."""
    n, columns = point_columns(n, dim, scramble, seed)
    if n == 0:
        return np.empty((0, dim))
    index = np.arange(n, dtype=np.uint64).astype(np.uint32)
    out = np.empty((n, dim), dtype=np.uint32)
    for d, col in enumerate(columns(index, int(seed))):
        out[:, d] = col
    return arrays.to_float64(out)


# --- the per-pixel form used by the Mitsuba sampler (contract in sequences/__init__.py) ---

DEFAULT_SCRAMBLE = "owen"
EXTENSIBLE = False


def check_count(n, **params) -> int:
    """Any count 1..2^32 gives a Hammersley set; only powers of two give a (0, m, 2)-net."""
    return _check_n(n, "sample_count")


def _check_capacity(n: int, capacity) -> None:
    if capacity is not None and capacity != n:
        raise ValueError(f"capacity must be None or the sample count {n} for hammersley: "
                         f"the set changes with its size and cannot extend (got {capacity!r})")


def base_words(i, n: int, **params):
    """Words of point i of the n-point 2D Hammersley set (i/n, Phi_2(i)), unscrambled."""
    return fraction_words(i, n), radical_inverse.radical_inverse_words(
        i, 2, digits=radical_inverse.digit_count(2, n - 1))


def base_table_length(n: int, scramble: str, capacity: int | None = None, pixels: int = 1,
                      **params) -> int:
    """Points a look-up table of ``base_words`` needs: the whole set."""
    return int(n)


def pixel_words(j, pair, n: int, scramble: str, key, *, capacity: int | None = None,
                pixel=0, base=None, **params):
    """Words of dimension pair ``pair`` of sample ``j`` (< n) of the pixel keyed ``key``.

    Pair 0, the position in the pixel, is point j of the n-point 2D set (j/n, Phi_2(j)),
    randomised per pixel by keys drawn from (key, pair): for n = 2^m and any scramble a
    (0, m, 2)-net. Later pairs are padding (Kollig and Keller 2002): point pi(j) of the same
    set with its own randomisation keys, pi a permutation of [0, n) keyed by
    hash_combine(key, pair) in which every output bit depends on every input bit
    (``hashing.permute_index``). Every pair is the whole set, so it is as well stratified as the
    position, and the pairs are decorrelated by their independent permutations. (A nested
    index shuffle, as Sobol padding uses, would not do here: it keeps the leading bits of
    j and so of j/n.)

    With ``scramble == "none"`` pair 0 is the plain set in its natural order and later
    pairs read it through fixed permutations keyed by the pair alone, identical in every
    pixel, so ``pixel`` is unused (the paper gave every pixel the same point set).
    ``capacity`` must be None or n: a Hammersley set cannot extend. ``base`` (optional)
    replaces the computation of the unscrambled point words by a function of the index
    (e.g. a look-up table of ``base_words``); same result.
    """
    _check_scramble(scramble)
    n = check_count(n)
    _check_capacity(n, capacity)
    pair_word = hashing.word(pair, like=j)
    if scramble == "none":
        pk = hashing.hash_words(pair_word, _TAG_NONE)
    else:
        pk = hashing.hash_combine(hashing.word(key, like=j), pair_word)
    if not arrays.is_jit(pk):
        # permute_index walks cycles lane by lane: it needs one key per lane
        pk = np.broadcast_to(pk, np.broadcast_shapes(pk.shape, np.shape(j))).copy()
    if isinstance(pair, (int, np.integer)) and pair == 0:
        i = j
    else:
        i = hashing.permute_index(j, n, pk)
        if not isinstance(pair, (int, np.integer)):
            i = arrays.select(pair == 0, j, i)
    w0, w1 = base(i) if base is not None else base_words(i, n)
    if scramble == "none":
        return w0, w1
    return (hashing.scramble_base2(w0, scramble, pk ^ 0x2),
            hashing.scramble_base2(w1, scramble, pk ^ 0x3))
