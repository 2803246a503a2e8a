"""Integer hashes, and the randomisations built from them.

All functions take and return 32-bit words as numpy ``uint32`` arrays or Dr.Jit ``UInt32``
arrays (see ``arrays``) and are pure: the same words in, the same words out, on either
backend.

- ``mix32``: a bijective avalanche finaliser (the "lowbias32" multiply-xorshift constants
  found by C. Wellons' hash-prospector, released into the public domain).
- ``hash_combine``: a seed stream from (seed, value) pairs.
- ``nested_uniform_scramble``: a hash-based approximation of Owen's nested uniform
  scrambling in base 2, after Laine and Karras (2011) and Burley (2020): reverse the bits,
  apply a permutation in which each bit depends only on the bits *below* it (so, after the
  reversal back, each binary digit is permuted as a function of the digits above it:
  exactly the nested structure of Owen's scrambling), reverse again. Applied to a point
  coordinate it is Owen scrambling; applied to a sample *index* it is an index shuffle that
  maps every aligned block of 2^m indices onto an aligned block of 2^m indices.
- ``shuffle_low_bits``: the nested (prefix-keeping) shuffle of [0, 2^bits) with which
  sequences pad their later dimension pairs.
- ``permute_index``: a keyed pseudo-random permutation of [0, n) for any n (multiply-
  xorshift rounds and cycle walking), with which point sets pad theirs.
"""

from __future__ import annotations

import numpy as np

from ..validation import check_int, is_int

from . import arrays

GOLDEN = 0x9E3779B9


def mix32(x):
    """Bijective 32-bit finaliser with full avalanche."""
    x = x ^ (x >> 16)
    x = x * 0x7FEB352D
    x = x ^ (x >> 15)
    x = x * 0x846CA68B
    return x ^ (x >> 16)


def hash_combine(h, v):
    """Hash of the pair (h, v); a bijection in each argument for the other fixed."""
    if isinstance(v, (int, np.integer)):
        v = word(v, like=h)
    return mix32(h + (v + 1) * GOLDEN)


def word(value, like=None):
    """A Python int as a word array: of the Dr.Jit type of ``like`` when that is a Dr.Jit
    array, else a one-element numpy uint32 array (so numpy wraps instead of warning)."""
    if not isinstance(value, (int, np.integer)):
        return value
    if like is not None and arrays.is_jit(like):
        return type(like)(int(value) & arrays.U32_MASK)
    return np.array([int(value) & arrays.U32_MASK], dtype=np.uint32)


def hash_words(*words):
    """Hash of a tuple of words (ints or arrays, all numpy or all Dr.Jit), left to right."""
    like = next((w for w in words if arrays.is_jit(w)), None)
    h = mix32(word(words[0], like) + GOLDEN)
    for w in words[1:]:
        h = hash_combine(h, word(w, like))
    return h


# Multipliers of the prefix-preserving permutation. An even multiplier only carries lower
# bits upward, an odd one is a bijection, an addition only carries upward: so each output
# bit is a bijective function of the input bits at and below it. The three even constants
# were the best of 120 random candidates for avalanche over random seeds (flipping input
# bit i flips each higher output bit with probability closest to 1/2); all candidates were
# within sampling noise of each other. tests/test_hashing.py holds them to that property.
_LK_EVEN = (0x2ECA1F3C, 0x712B214C, 0x085DA9E6)


def prefix_permutation(x, seed):
    """Seeded bijection of words in which output bit k depends only on input bits 0..k."""
    x = x ^ (x * _LK_EVEN[0])
    x = x + seed
    x = x * ((seed >> 16) | 1)
    x = x ^ (x * _LK_EVEN[1])
    x = x + (seed >> 7)
    return x ^ (x * _LK_EVEN[2])


def nested_uniform_scramble(x, seed):
    """Owen-style nested uniform scramble of 32-bit binary fractions (see module doc)."""
    return arrays.brev(prefix_permutation(arrays.brev(x), mix32(word(seed, like=x))))


def digital_shift(x, seed):
    """Random digital shift in base 2: XOR with a word drawn from ``seed``."""
    return x ^ mix32(word(seed, like=x))


def index_bits(n: int) -> int:
    """Bits that indices below ``n`` need (at least 1)."""
    return max(1, (int(n) - 1).bit_length())


MAX_COUNT = 1 << 32   # a pixel's samples are indexed by one word


def check_count(n, name: str = "sample_count", limit: int = MAX_COUNT) -> int:
    """``n`` as an int, or ValueError unless it is an integer in 1..limit."""
    if not is_int(n) or not 1 <= n <= limit:
        top = "2^32" if limit == MAX_COUNT else str(limit)
        raise ValueError(f"{name} must be an integer in 1..{top}, got {n!r}")
    return int(n)


def check_capacity(n: int, capacity, limit: int = MAX_COUNT) -> int:
    """The index bound of a pixel: ``n`` when ``capacity`` is None, else ``capacity``,
    which must be an integer in n..limit (a pixel extends, it never shrinks)."""
    if capacity is None:
        return int(n)
    if not is_int(capacity) or not n <= capacity <= limit:
        top = "2^32" if limit == MAX_COUNT else str(limit)
        raise ValueError(f"capacity must be None or an integer in {n}..{top} (at least the "
                         f"sample count), got {capacity!r}")
    return int(capacity)


BASE2_SCRAMBLES = ("none", "xor", "owen")


def scramble_base2(x, scramble: str, key):
    """Base-2 randomisation ``scramble`` of words x keyed by ``key``: ``"none"``, ``"xor"``
    (a random digital shift) or ``"owen"`` (nested uniform scrambling)."""
    if scramble == "none":
        return x
    if scramble == "xor":
        return digital_shift(x, key)
    if scramble == "owen":
        return nested_uniform_scramble(x, key)
    raise ValueError(f"scramble must be one of {', '.join(BASE2_SCRAMBLES)}, not {scramble!r}")


def shuffle_low_bits(j, key, bits: int):
    """Nested shuffle of [0, 2^bits): bit k of the result depends only on bits >= k of j.

    So every aligned block of 2^m indices maps onto an aligned block of 2^m indices: the
    index shuffle of padded sequences (Burley 2020), which keeps each 2^m prefix of a
    pixel an aligned block of the sequence (a net, for Sobol). Not a good shuffle of a
    point set whose coordinate is j/n itself: the leading bits of j survive (use
    ``permute_index``).
    """
    return nested_uniform_scramble(j << (32 - bits), key) >> (32 - bits)


def padding_index(j, pair, key, bits: int):
    """The index a padded sequence reads for sample j in dimension pair ``pair``: j itself
    in pair 0 (the position in the pixel is the sequence's own prefix), ``shuffle_low_bits``
    of j keyed by ``key`` in later pairs. ``pair`` is a Python int, or a JIT word inside
    symbolic loops, where the choice is made per lane."""
    if is_int(pair):
        return j if pair == 0 else shuffle_low_bits(j, key, bits)
    return arrays.select(pair == 0, j, shuffle_low_bits(j, key, bits))


PERMUTE_ROUNDS = 6


def _masked_rounds(x, key, bits: int):
    """Keyed bijection of [0, 2^bits): rounds of (odd multiply, add, xorshift) mod 2^bits.

    An odd multiply and an add carry low bits upward, the xorshift carries high bits
    down; each is a bijection of [0, 2^bits). The multipliers and addends come from a
    per-lane key schedule (a Weyl sequence on the key word), so different keys give
    unrelated permutations.
    """
    mask = (1 << bits) - 1
    shift = max(1, (bits + 1) // 2)
    x = (x ^ key) & mask
    k = key
    for _ in range(PERMUTE_ROUNDS):
        k = k * GOLDEN + 0x7F4A7C15
        x = (x * ((k >> 8) | 1)) & mask
        x = (x + (k >> 20)) & mask
        x = x ^ (x >> shift)
    return x


def permute_index(j, n: int, key):
    """A keyed pseudo-random permutation of [0, n) applied to ``j`` (all j < n).

    Every output bit depends on every input bit: six rounds of odd multiplies, adds and
    xorshifts modulo 2^ceil(log2 n) (``_masked_rounds``), restricted to [0, n) by cycle
    walking (Black and Rogaway 2002) in under two steps on average. With fewer rounds the
    block counts of (j, pi(j)) over many keys fail a pooled chi-square test of
    independence (4 rounds: worst p ~ 0.01 over block sizes 2..8 and n = 16..4096; 6
    rounds: 0.19; see tests/test_lattice.py). About a quarter of the cost of the 8-round
    Feistel network used before, which cost lattice and Hammersley 20% in a path tracer.
    Point sets pad their later dimension pairs with it. ``key`` is a word or one word per
    lane. Indices must be below n (numpy checks; in a kernel it is the caller's contract,
    as every point set has j < n).
    """
    check_int(n, "n", 1)
    if not arrays.is_jit(j) and np.any(arrays.u32(j) >= n):
        # outside [0, n) cycle walking may never return below n
        raise ValueError(f"j must be in 0..{n - 1} (indices of the {n}-point set)")
    if n <= 1:
        return j & 0
    bits = (n - 1).bit_length()
    like = key if arrays.is_jit(key) else j
    key = mix32(word(key, like))
    if not arrays.is_jit(key):
        key = np.broadcast_to(key, np.broadcast_shapes(np.shape(key), np.shape(j))).copy()
    y = _masked_rounds(j, key, bits)
    if n == 1 << bits:
        return y
    if arrays.is_jit(y):
        import drjit as dr
        (y,) = dr.while_loop((y,), lambda y: y >= n,
                             lambda y: (_masked_rounds(y, key, bits),),
                             labels=("y",), label="lowdisc_permute_index")
        return y
    y = arrays.u32(y).copy()
    todo = y >= n
    while np.any(todo):
        y[todo] = _masked_rounds(y[todo], key[todo], bits)
        todo = y >= n
    return y
