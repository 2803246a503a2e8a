"""Halton sequence: point n is (Phi_2(n), Phi_3(n), Phi_5(n), ...), dimension d in base p_d.

Halton (1960). Radical inverses come from ``radical_inverse`` (exact 32-bit words). The
base-b coordinate of the first b^k points puts one point in each interval
[i/b^k, (i+1)/b^k), and by the Chinese remainder theorem any b_1^k_1 ... b_s^k_s
consecutive points starting at a multiple of that product put one point in each box of the
b_1^k_1 x ... x b_s^k_s grid. It is a sequence: every prefix is well spread, and adding
points keeps the earlier ones.

Randomisations (``scramble``): ``"none"``; ``"permute"``, an independent random permutation
of the digits at each position of each base (Faure and Tezuka 2002); ``"owen"``, nested
uniform scrambling in each base (Owen 1995), one hash per digit; ``"affine"`` (the
default), the index mapped by a n + c mod b^D in each base before its radical inverse,
which has exactly the pairwise law of Owen's scrambling, hence the same variance for any
integrand, at the cost of a multiply-add instead of a hash per digit. All map the
intervals of every base-b level onto intervals of that level, so the stratification above
survives them, exactly in the words when b^D < 2^32 (the per-pixel form's digit counts);
``points`` carries every digit of a 32-bit index (21 in base 3, b^D > 2^32), where rounding
the random tail can move a point across a cell edge by one word, about once in 10^4 points
per level. See ``radical_inverse`` for the digit maps, the proof, and the random tail.
"""

from __future__ import annotations

import numpy as np

from .. import validation
from . import arrays, hashing, radical_inverse

SCRAMBLES = ("none", "permute", "owen", "affine")
MAX_DIM = len(radical_inverse.PRIMES)
MAX_INDEX = radical_inverse.MAX_INDEX

_TAG_DIM = 0x4A17
_TAG_NONE = 0xD1CF


def _check_scramble(scramble: str) -> None:
    if scramble not in SCRAMBLES:
        raise ValueError(f"scramble must be one of {', '.join(SCRAMBLES)}, not {scramble!r}")


def base(dim: int) -> int:
    """The prime base of dimension ``dim`` (0 -> 2, 1 -> 3, 2 -> 5, ...)."""
    if not validation.is_int(dim) or not 0 <= dim < MAX_DIM:
        raise ValueError(f"dim must be an integer in 0..{MAX_DIM - 1}, got {dim!r}")
    return int(radical_inverse.PRIMES[dim])


def point_columns(n: int, dim: int = 2, scramble: str = "none", seed: int = 0, *,
                  start: int = 0):
    """``(n, columns)``: the arguments of ``points`` validated, and ``columns(i, seed)``,
    the ``dim`` word columns of points ``start + i`` (numpy or Dr.Jit word arrays; seed an
    int or a word of the same kind): the code ``points`` runs on numpy and the Dr.Jit
    backend (``sequences.backends``) as a kernel."""
    _check_scramble(scramble)
    if not validation.is_int(dim) or not 1 <= dim <= MAX_DIM:
        raise ValueError(f"dim must be an integer in 1..{MAX_DIM}, got {dim!r}")
    if not validation.is_int(seed):
        raise ValueError(f"seed must be an integer, got {seed!r}")
    n, start = validation.check_int(n, "n", 0), validation.check_int(start, "start", 0)
    if start + n > MAX_INDEX + 1:
        raise ValueError(f"need start + n <= 2^32; got n={n!r}, start={start!r}")
    dim = int(dim)
    # unscrambled words need only the digits of the largest index (the same words)
    top = max(0, start + n - 1)

    def columns(i, seed):
        index = i + start if start else i
        out = []
        for d in range(dim):
            b = base(d)
            digits = (radical_inverse.digit_count(b, top) if scramble == "none"
                      else radical_inverse.digit_count(b))
            key = hashing.hash_words(seed, d, _TAG_DIM)
            out.append(radical_inverse.scrambled_radical_inverse_words(
                index, b, scramble, key, digits))
        return out
    return n, columns


def points(n: int, dim: int = 2, scramble: str = "none", seed: int = 0, *,
           start: int = 0) -> np.ndarray:
    """Points ``start`` .. ``start + n - 1`` in ``dim`` dimensions, float64 in [0, 1).

    Scrambled points use every digit position of a 32-bit index (the randomised words
    depend on the digit count, see ``radical_inverse``), so a point does not change with
    ``n`` or ``start``: ``points(n)`` is a prefix of ``points(n + k)``.
    """
    n, columns = point_columns(n, dim, scramble, seed, start=start)
    index = np.arange(n, dtype=np.uint64).astype(np.uint32)
    out = np.empty((n, dim), dtype=np.uint32)
    for d, col in enumerate(columns(index, int(seed))):
        out[:, d] = col
    return arrays.to_float64(out)


# --- the per-pixel form used by the Mitsuba sampler (contract in sequences/__init__.py) ---

# "affine" has the variance of "owen" (the same pairwise law: radical_inverse's proof;
# tests/test_hammersley_halton.py checks the law digit by digit and the variance within an
# F test) at a third of its kernel cost
DEFAULT_SCRAMBLE = "affine"
EXTENSIBLE = True


def check_count(n, **params) -> int:
    """Any count 1..2^32 is a prefix of the sequence."""
    return hashing.check_count(n)


index_bits = hashing.index_bits


def _capacity(n: int, capacity) -> int:
    return hashing.check_capacity(n, capacity)


def base_words(i, n: int = 1, **params):
    """Words of point i of the 2D Halton sequence (Phi_2(i), Phi_3(i)), unscrambled, with
    every digit of a 32-bit index."""
    return (radical_inverse.radical_inverse_words(i, 2, digits=radical_inverse.WORD_BITS),
            radical_inverse.radical_inverse_words(i, 3, digits=radical_inverse.digit_count(3)))


def base_table_length(n: int, scramble: str, capacity: int | None = None, pixels: int = 1,
                      **params) -> int:
    """Points a look-up table of ``base_words`` needs (scramble "none" only: Halton's
    scrambles permute digits, which a table of finished words cannot do)."""
    if scramble != "none":
        raise ValueError("a halton look-up table supports scramble 'none' only: its "
                         "scrambles permute the digits of each index (use table=false)")
    cap = _capacity(n, capacity)
    return int(pixels) * cap + (1 << index_bits(cap))


def pixel_words(j, pair, n: int, scramble: str, key, *, capacity: int | None = None,
                pixel=0, pixels: int = 1, base=None, **params):
    """Words of dimension pair ``pair`` of sample ``j`` of the pixel keyed ``key``.

    Every pair is the 2D Halton sequence in bases (2, 3), the best-stratified pair of the
    sequence, each pair with its own scrambles keyed by (key, pair). Pair 0, the position
    in the pixel, reads it in natural order: a pixel's first n samples are the first n
    Halton points, so its first 2^a 3^b samples fill the 2^a x 3^b grid one per box, for
    any n, as the pixel extends. Later pairs are padding (Kollig and Keller 2002): they read
    the sequence at index ``j`` shuffled by a nested base-2 shuffle of [0, 2^bits) keyed by
    (key, pair), with bits = ceil(log2(capacity)). The shuffle maps each aligned block of 2^m
    indices onto an aligned block of 2^m consecutive Halton points, so the first 2^m samples
    of a later pair still hold one base-2 coordinate per 1/2^m interval and a near-even
    base-3 coordinate, and its independent keys decorrelate the pairs: without the shuffle
    two pairs would be two scrambles of the same radical inverses, whose leading digits
    determine each other.

    Why not true high-dimensional Halton (pair k in bases p_2k, p_2k+1)? Its 2D projections
    in large bases are stratified only at scales b^k, far coarser than a pixel's sample
    count needs (bases 53 and 59 form a grid only at 3127 points), and a runtime pair would
    need a runtime base: gathered division constants and a digit loop unrolled for base 2's
    worst case in every pair. The padded (2, 3) pair is both better stratified and cheaper,
    and every pair index is valid. Its cost, per pair, with the default ``"affine"``
    scramble: in base 2 a multiply-add and a bit reversal; in base 3 a multiply-add modulo
    3^D (D = ceil(log3(2^bits)) digits) and one read of a table of 3^D cell words
    (D <= 10, i.e. capacities up to 3^10 = 59049; larger ones add digit-by-digit steps);
    five hashes in all, against one per digit and base with ``"owen"``. Measured in a
    render (experiments/bench_samplers.py), it costs what ``sobol`` costs.

    ``capacity`` (default ``n``) bounds the indices the pixel will ever use (j < capacity);
    the words depend on it (digit count and shuffle width), not on ``n``, so keep it fixed
    while a pixel extends.

    With ``scramble == "none"`` (the paper's set-up) the pixels read one global sequence:
    pixel number ``pixel`` owns the consecutive indices [pixel * capacity,
    (pixel + 1) * capacity), so with capacity = n each pixel takes the next n points, as
    the paper's pixels did. Pair 0 reads its block in natural order, later pairs at the
    block's start plus fixed shuffles of j keyed by the pair alone (these may reach past
    the block by less than 2^bits). Indices wrap modulo 2^32. ``pixels`` > 1 promises
    pixel < pixels, which bounds the digits the kernel computes (not the words). Randomised
    pixels ignore ``pixel``: their keys already tell them apart.
    """
    _check_scramble(scramble)
    n = check_count(n)
    cap = _capacity(n, capacity)
    bits = index_bits(cap)
    digits2, digits3 = bits, radical_inverse.digit_count(3, (1 << bits) - 1)
    pair_word = hashing.word(pair, like=j)
    if scramble == "none":
        pk = hashing.hash_words(pair_word, _TAG_NONE)
    else:
        pk = hashing.hash_combine(hashing.word(key, like=j), pair_word)
    i = hashing.padding_index(j, pair, pk ^ 0x1, bits)
    if scramble == "none":
        if not (validation.is_int(pixel) and pixel == 0):
            i = i + hashing.word(pixel, like=j) * (cap & arrays.U32_MASK)
            # The global index is below pixels * cap + 2^bits when the caller says how
            # many pixels there are (the samplers do); else it can be any word. Digits
            # beyond the index's are zeros, so the words are the same either way: fewer
            # digits only cost less (a 256x256 image at 256 spp needs 16, not 21).
            top = pixels * cap + (1 << bits) - 1 if pixels > 1 else radical_inverse.MAX_INDEX
            digits2 = radical_inverse.WORD_BITS
            digits3 = radical_inverse.digit_count(3, min(top, radical_inverse.MAX_INDEX))
        if base is not None:
            return base(i)
        return (radical_inverse.radical_inverse_words(i, 2, digits=digits2),
                radical_inverse.radical_inverse_words(i, 3, digits=digits3))
    if base is not None:
        raise ValueError("a halton look-up table supports scramble 'none' only")
    if scramble == "affine":
        # base 2 over all 32 digits (a n + c wraps modulo 2^32: no tail to draw); the
        # bases draw from disjoint hash streams of the one key
        # (i < 2^bits <= 3^digits3: no reduction needed)
        return (radical_inverse.affine_words(i, 2, pk, radical_inverse.WORD_BITS),
                radical_inverse.affine_words(i, 3, pk, digits3, reduced=True))
    return (radical_inverse.scrambled_radical_inverse_words(i, 2, scramble, pk ^ 0x2, digits2),
            radical_inverse.scrambled_radical_inverse_words(i, 3, scramble, pk ^ 0x3, digits3))

