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
- ``permute_index``: a seeded bijection of [0, n) for any n (nested shuffle when n is a
  power of two, cycle walking otherwise).
"""

from __future__ import annotations

import numpy as np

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
    return arrays.brev(prefix_permutation(arrays.brev(x), mix32(seed)))


def digital_shift(x, seed):
    """Random digital shift in base 2: XOR with a word drawn from ``seed``."""
    return x ^ mix32(seed)


def _masked_bijection(x, seed, bits: int):
    """Seeded bijection of [0, 2^bits) (bits >= 1), used for cycle walking."""
    mask = (1 << bits) - 1
    shift = max(1, bits // 2)
    x = (x ^ seed) & mask
    x = (x * 0x2C1B3C6D + (seed >> 3)) & mask
    x = x ^ (x >> shift)
    x = (x * 0x297A2D39) & mask
    x = x ^ (x >> shift)
    x = (x + (seed >> 11)) & mask
    return x ^ (x >> max(1, (bits + 2) // 3))


def permute_index(j, n: int, seed):
    """A seeded permutation of [0, n) applied to ``j`` (all j < n).

    Powers of two use the nested shuffle (aligned sub-blocks stay aligned blocks); other n
    walk the cycle of a bijection of [0, 2^ceil(log2 n)) until they land below n (on
    average fewer than two steps).
    """
    if n < 1:
        raise ValueError(f"n must be >= 1, got {n}")
    if n == 1:
        return j & 0
    bits = (n - 1).bit_length()
    if n == 1 << bits:
        shifted = nested_uniform_scramble(j << (32 - bits), seed)
        return shifted >> (32 - bits)
    seed = mix32(seed)
    y = _masked_bijection(j, seed, bits)
    if arrays.is_jit(y):
        import drjit as dr

        def cond(y):
            return y >= n

        def body(y):
            return (_masked_bijection(y, seed, bits),)

        (y,) = dr.while_loop((y,), cond, body, labels=("y",), label="lowdisc_permute")
        return y
    y = arrays.u32(y).copy()
    todo = y >= n
    while np.any(todo):
        y[todo] = _masked_bijection(y[todo], seed[todo] if np.ndim(seed) else seed, bits)
        todo = y >= n
    return y
