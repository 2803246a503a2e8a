"""Radical inverses Phi_b in exact integer arithmetic, and their digit scramblings.

Phi_b mirrors the base-b digits of n = sum_k d_k b^k about the radix point,
Phi_b(n) = sum_k d_k b^(-k-1) (van der Corput 1935 for b = 2, Halton 1960 for the primes;
the paper's Hammersley points use Phi_2). Base 2 is a bit reversal. Other bases run Horner's
rule from the top digit down, X <- (d_k 2^32 + X) / b, on 32-bit words: the floor of each
step is exact because floor((m + floor(y)) / b) = floor((m + y) / b) for integers m, b, and
a flag records whether any step left a remainder. A step may take k digits at once, as one
digit of radix b^k <= 2^16 (two divisions per step whatever the radix).

Rounding: a word is ceil(x 2^32), clamped to 2^32 - 1, for the exact value x. Rounding
*up* is what keeps points in their strata: every unscrambled point R / b^L sits on the
lower edge of its interval [R/b^L, (R+1)/b^L), and rounding down would move it (the word of
Phi_3(1) = 1/3 would lie just below 1/3, in the wrong third). For indices below b^D <= 2^32
the rounded value stays below the upper edge too, so each interval [i/b^k, (i+1)/b^k),
k <= D, holds exactly the points whose exact value it holds, in float64 as in the words.
The clamp only acts on values within 2^-32 of 1. All of it is 32-bit integer arithmetic
that runs unchanged on numpy uint32 and Dr.Jit UInt32 arrays; in kernels a division by
the host-known base is a multiply-high by Granlund and Montgomery's magic number (1994),
and the digit loop is unrolled on the host for a known digit count.

Randomisations (``scramble``), hash-based and keyed by a seed word:

- ``"shift"``: digital shift in base b, d_k -> (d_k + c_k) mod b (in base 2: XOR).
- ``"permute"``: random digit permutation, one independent permutation per digit position
  k, keyed by (seed, base, k) (Faure and Tezuka 2002; Matousek 1998).
- ``"owen"``: nested uniform scrambling (Owen 1995): the permutation of digit k is keyed by
  (seed, base, k, digits 0..k-1), so points that share a digit prefix share its permutation.
- ``"affine"``: the index n is replaced by a n + c mod b^D, with a a uniform unit (not
  divisible by b) and c uniform, before its radical inverse is taken; the digits beyond
  D get a random tail. This has exactly the *pairwise* law of Owen's scrambling (proof
  below), which is all the variance of an estimator depends on, at the cost of one
  multiply-add where "owen" hashes every digit; see ``affine_digits`` for D.

Why "affine" is Owen's scrambling to second order. Write y = sigma(n) for the scrambled
index, whose digit k is digit k of the point. For two indices whose digits first differ
at position k, Owen's scrambling gives y uniform, and y' agreeing with y in digits 0..k-1,
different in digit k, independent uniform beyond: equivalently (no borrow reaches digit k)
y uniform and y - y' mod b^D uniform over the b^k multiples b^k v with v a unit mod
b^(D-k), independent of y. The affine map gives y - y' = a (n - n') = b^k (a u) with u a
unit, and a u is a uniform unit because a is and units form a group; y is uniform and
independent of a because c is. So every pair of points has the same joint law under
both, hence every estimator sum_i f(x_i) / N has the same mean and variance (triples
differ, which no variance sees). Strata survive too: a n + c mod b^k is a bijection of
the residues mod b^k, so b^k consecutive indices still give one point per interval of
level k.

The permutations are affine maps d -> (a d + c) mod b, a in 1..b-1, c in 0..b-1, for prime
b. They form a sharply 2-transitive group: one digit goes to a uniform digit, two distinct
digits to a uniform pair of distinct digits, exactly as under a uniformly random
permutation. Owen's unbiasedness and variance results for scrambled nets (1995, 1997) use
only these one- and two-point laws, so they hold unchanged (Matousek's "linear" scrambling);
for b = 2, 3 the affine maps are all the permutations. They cost two multiplies and a
reduction per digit, where a stored random permutation would cost a table of b entries per
key. Base 2 uses the package's own base-2 scramblers (``hashing.digital_shift``, which is
the digit permutation and the shift at once since {0, 1} has one non-trivial permutation,
and ``hashing.nested_uniform_scramble`` for Owen); its 32 digits are the whole word.
``"affine"`` in base 2 is a n + c modulo 2^32 (a odd), reversed: all 32 digits at once.

A randomised point has infinitely many digits: those beyond the index's digits are
scrambled zeros, uniform and (for Owen) independent given the prefix. We compute
``digits`` = D digit positions and put a uniform random tail T below the last one (a hash
of the seed for ``shift``/``permute``, of the seed and the whole digit prefix for
``owen``), which gives such a point its distribution at word resolution. When b^D < 2^32, T
is uniform on [0, b^-D - 2^-32] rather than [0, b^-D): the rounded word then stays in the
point's interval of every level k <= D (the strata survive randomisation exactly), at a
cost of at most 2^-32 in any probability. For ``affine`` with b^D <= 2^16 the word is the
lower edge of the cell of the scrambled index (one read of a table of b^D words) plus a
hash of (seed, scrambled index) reduced to floor(2^32 / b^D) words: inside the cell
again, with any probability off by at most b^D / 2^32 relative. The words depend on
``digits``: keep it fixed where points must be reproducible.

Range reduction of a hash h to [0, m) is mulhi(h, m): its bias is below m / 2^32 (< 2e-6
for the bases of ``PRIMES``), far below what any sample count here can resolve.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from . import arrays, hashing
from ..validation import is_int

SCRAMBLES = ("none", "shift", "permute", "owen", "affine")
WORD_BITS = 32
MAX_INDEX = (1 << WORD_BITS) - 1
MAX_BASE = 1 << 16

# Domain tags keep the key streams of the different scramblings apart.
_TAG_SHIFT = 0x5F1F7
_TAG_PERMUTE = 0x9E12
_TAG_OWEN = 0x0E3E


def _first_primes(count: int) -> np.ndarray:
    limit = 16
    while True:
        sieve = np.ones(limit + 1, dtype=bool)
        sieve[:2] = False
        for p in range(2, int(limit ** 0.5) + 1):
            if sieve[p]:
                sieve[p * p::p] = False
        found = np.flatnonzero(sieve)
        if found.size >= count:
            return found[:count].astype(np.uint32)
        limit *= 2


PRIMES = _first_primes(1024)
PRIMES.setflags(write=False)


def _is_prime(b: int) -> bool:
    return b >= 2 and all(b % p for p in range(2, int(b ** 0.5) + 1))


def _check_base(base, scramble: str = "none") -> int:
    # Below 2^16 the Horner step's d (2^32 mod b) + r < b^2 fits in a word.
    if not is_int(base) or not 2 <= base < MAX_BASE:
        raise ValueError(f"base must be an integer in 2..{MAX_BASE - 1}, got {base!r}")
    base = int(base)
    if scramble in ("permute", "owen", "affine") and not _is_prime(base):
        raise ValueError(f"scramble {scramble!r} needs a prime base (its digit maps are "
                         f"affine maps mod b), got base {base}")
    return base


def digit_count(base: int, max_index: int = MAX_INDEX) -> int:
    """Base-``base`` digits of ``max_index`` (at least 1): what indices <= max_index need."""
    base = _check_base(base)
    if not is_int(max_index) or not 0 <= max_index <= MAX_INDEX:
        raise ValueError(f"max_index must be an integer in 0..{MAX_INDEX}, got {max_index!r}")
    count, m = 1, int(max_index) // base
    while m:
        count, m = count + 1, m // base
    return count


def _check_digits(digits, base: int) -> int:
    top = digit_count(base)
    if not is_int(digits) or not 1 <= digits <= top:
        raise ValueError(f"digits must be an integer in 1..{top} for base {base} "
                         f"(the digits of a 32-bit index), got {digits!r}")
    return int(digits)


def _index_words(index):
    """``index`` as words: Dr.Jit arrays pass through, numpy data is range-checked."""
    if arrays.is_jit(index):
        return index
    a = np.asarray(index)
    if a.dtype == np.uint32:
        return a
    if a.dtype.kind not in "iuO" or a.dtype == bool:
        raise ValueError(f"index must hold integers in 0..{MAX_INDEX}, got dtype {a.dtype}")
    if a.size and (a.min() < 0 or a.max() > MAX_INDEX):
        raise ValueError(f"index must lie in 0..{MAX_INDEX}, got values in "
                         f"{a.min()}..{a.max()}")
    return arrays.u32(a)


def _divide_magic(x, d: int):
    """floor(x / d) for every word x and a host integer 2 <= d < 2^31, by multiply-high.

    Granlund and Montgomery (1994), the variant whose 33-bit multiplier is folded into an
    add and a shift, exact for all 32-bit x.
    """
    shift = (d - 1).bit_length()
    magic = ((1 << WORD_BITS) * ((1 << shift) - d)) // d + 1
    t = arrays.mulhi(x, magic)
    return (t + ((x - t) >> 1)) >> (shift - 1)


def _divide(x, d: int):
    if d & (d - 1) == 0:
        return x >> (d.bit_length() - 1)
    if arrays.is_jit(x):
        return _divide_magic(x, d)
    return x // np.uint32(d)  # numpy divides by a scalar with libdivide: fast and exact


_ODD_REMIX = 0x2C9277B5   # odd: a bijective remix of a hash word for a second draw


def _below(h, m: int):
    """A hash word reduced to [0, m) (bias below m / 2^32, see the module docstring)."""
    return arrays.mulhi(h, m)


def _affine_digit(d, h, base: int, unit: bool):
    """(a d + c) mod b with c and (unless ``unit``, i.e. a digital shift) a drawn from h.

    c comes from the top bits of h, a from the top bits of h times an odd constant (every
    bit of h reaches them), so one well-mixed word serves both. The reduction uses that
    a d + c < b^2: a few conditional subtractions in small bases, one division otherwise.
    """
    c = _below(h, base)
    if unit:
        y = d + c
    else:
        a = _below(h * _ODD_REMIX, base - 1) + 1
        y = a * d + c
    if base <= 5:
        # y < b^2; subtract b, 2b, 4b, ... while they fit (b^2 <= 4b for b <= 4; <= 8b)
        step = base
        steps = []
        while step < base * base:
            steps.append(step)
            step *= 2
        for s in reversed(steps):
            y = arrays.select(y >= s, y - s, y)
        return y
    return y - _divide(y, base) * base


def _horner(terms, tail):
    """min(ceil(2^32 V), 2^32 - 1) for V = (e_0 + (e_1 + ... (e_last + tail 2^-32)/B ...)/B)/B.

    ``terms`` lists (e, B) from the top of the fraction down, e < B <= 2^16; a digit is
    (d, b), a block of k digits read in reverse is (R, b^k). ``x`` is the exact floor of the
    running value, ``inexact`` whether any step so far left a remainder.
    """
    x, inexact = tail, None
    for e, big in reversed(terms):
        f, c = divmod(1 << WORD_BITS, big)
        q = _divide(x, big)
        s = e * c + (x - q * big)
        qs = _divide(s, big)
        # floor((e 2^32 + x) / B) = e f + q + floor((e c + r) / B), every term in one word
        x = e * f + q + qs
        rem = s != qs * big
        inexact = rem if inexact is None else inexact | rem
    return arrays.select(inexact & (x != MAX_INDEX), x + 1, x)


def _group_size(base: int) -> int:
    """Digits per Horner step: the most whose radix b^k stays at or below 2^16."""
    k = 1
    while base ** (k + 1) <= MAX_BASE:
        k += 1
    return k


def _digit_terms(digit_list, base: int) -> list:
    """Horner terms of digits listed from the top: k digits joined into one term (R, b^k).

    Each Horner step costs two divisions whatever its radix, so joining digits (by
    integer Horner, exact since R < b^k <= 2^16) cuts the divisions of the accumulation by
    a factor k (10 in base 3) and leaves the words unchanged.
    """
    k = _group_size(base)
    terms = []
    for start in range(0, len(digit_list), k):
        chunk = digit_list[start: start + k]
        r = chunk[0]
        for e in chunk[1:]:
            r = r * base + e
        terms.append((r, base ** len(chunk)))
    return terms


# Device copies of the small tables below (_reversed_digits, _cell_words), per array type,
# keyed by the host table's address: the host tables are cached without eviction, so an
# address is never reused by another table.
_DEVICE_TABLES: dict = {}


def _digits(q, base: int, count: int):
    """The ``count`` lowest base-b digits of words q (lowest first), and q // b^count."""
    digits = []
    for _ in range(count):
        q_next = _divide(q, base)
        digits.append(q - q_next * base)
        q = q_next
    return digits, q


@lru_cache(maxsize=None)
def _reversed_digits(base: int, k: int) -> np.ndarray:
    """R[r]: the k base-b digits of r (r < b^k) read in reverse, as an integer."""
    r = np.arange(base ** k, dtype=np.int64)
    out = np.zeros_like(r)
    for _ in range(k):
        out = out * base + r % base
        r //= base
    out = out.astype(np.uint32)
    out.setflags(write=False)
    return out


def _grouped_terms(index, base: int, digits: int) -> list:
    """Horner terms of unscrambled words, k digits per step instead of one.

    A group of k index digits is one term R (its digits reversed, read from a table of
    b^k <= 2^16 words: a gather in kernels) of radix B = b^k, and the same exact step
    applies. Same words as one digit per step, several times faster in small bases: in
    base 3 a 32-bit index takes 3 divisions and 3 table reads instead of 21 divisions.
    """
    k = _group_size(base)
    sizes = [k] * (digits // k) + ([digits % k] if digits % k else [])
    terms, q = [], index
    for size in sizes:
        big = base ** size
        q_next = _divide(q, big)
        r = q - q_next * big
        # one digit reversed is itself
        terms.append((r if size == 1 else
                      arrays.gather(_reversed_digits(base, size), r, _DEVICE_TABLES), big))
        q = q_next
    return terms


def _as_key(seed, like):
    """``seed`` (an int or word array) as a word array of the kind of ``like``."""
    if arrays.is_jit(like) and not arrays.is_jit(seed):
        if is_int(seed):
            return type(like)(int(seed) & arrays.U32_MASK)
        return type(like)(arrays.u32(seed))
    if is_int(seed):
        return hashing.word(int(seed))
    return seed if arrays.is_jit(seed) else arrays.u32(seed)


def _combine(h, k: int):
    return hashing.hash_combine(h, hashing.word(k, like=h))


def scrambled_radical_inverse_words(index, base: int, scramble: str = "none", seed=0,
                                    digits: int | None = None):
    """Words of the randomised radical inverse of ``index`` in ``base``, rounded up.

    ``index``: numpy integers in 0..2^32-1 or a Dr.Jit UInt32 array; ``seed``: an int, or a
    word array of the same kind broadcast against ``index``; ``scramble``: one of
    ``SCRAMBLES`` (``"permute"``, ``"owen"`` and ``"affine"`` need a prime base). ``digits`` is the number
    of base-b digit positions computed (the loop is unrolled that often): higher digits of
    the index are dropped, so the result is that of index mod b^digits. Default: all
    digits of a 32-bit index; unscrambled numpy input uses as many as its largest value
    needs, which gives the same words.
    """
    if scramble not in SCRAMBLES:
        raise ValueError(f"scramble must be one of {', '.join(SCRAMBLES)}, not {scramble!r}")
    base = _check_base(base, scramble)
    index = _index_words(index)
    if digits is None:
        if scramble == "none" and not arrays.is_jit(index):
            digits = digit_count(base, int(index.max()) if index.size else 0)
        else:
            digits = digit_count(base)
    digits = _check_digits(digits, base)
    if not arrays.is_jit(index) and index.ndim == 0:
        # numpy scalars warn on wrap-around; 1-element arrays wrap silently
        return _words(index.reshape(1), base, scramble, seed, digits).reshape(())
    return _words(index, base, scramble, seed, digits)


def _words(index, base: int, scramble: str, seed, digits: int):
    if scramble == "affine":
        return affine_words(index, base, seed, digits)
    if base == 2:
        w = arrays.brev(index if digits == WORD_BITS else index & ((1 << digits) - 1))
        if scramble == "none":
            return w
        tag = _TAG_OWEN if scramble == "owen" else _TAG_SHIFT
        key = hashing.hash_words(_as_key(seed, index), 2, tag)
        # in base 2 a digit permutation and a digital shift are the same thing (XOR)
        return hashing.scramble_base2(w, "owen" if scramble == "owen" else "xor", key)

    jit = arrays.is_jit(index)
    if scramble == "none":
        zero = type(index)(0) if jit else np.zeros_like(index)
        return _horner(_grouped_terms(index, base, digits), zero)
    digit_list, _ = _digits(index, base, digits)
    seed = _as_key(seed, index)
    if scramble == "owen":
        h = hashing.hash_words(seed, base, _TAG_OWEN)
        scrambled = []
        for d in digit_list:
            scrambled.append(_affine_digit(d, h, base, unit=False))
            h = hashing.hash_combine(h, d)  # the key of the next digit knows this one
        tail_hash = h  # a hash of the whole prefix: an independent tail per point
    else:
        h0 = hashing.hash_words(seed, base, _TAG_PERMUTE if scramble == "permute" else _TAG_SHIFT)
        scrambled = [_affine_digit(d, _combine(h0, 2 * k), base, scramble == "shift")
                     for k, d in enumerate(digit_list)]
        tail_hash = _combine(h0, 2 * digits + 1)
    return _horner(_digit_terms(scrambled, base), _tail(tail_hash, base ** digits))


def affine_digits(base: int) -> int:
    """Digits D that the affine scramble maps with one 32-bit multiply-add: 32 in base 2
    (a n + c wraps modulo 2^32, which 2^D divides), else the most with b^D <= 2^16, so that
    a n + c < b^2D fits a word (10 in base 3, 6 in base 5). Digits beyond it, which only
    indices of b^D and more have, are scrambled digit by digit as in ``"owen"``, keyed by
    the affine part's result, so the pairwise law stays Owen's."""
    base = _check_base(base)
    return WORD_BITS if base == 2 else _group_size(base)


@lru_cache(maxsize=None)
def _cell_words(base: int, digits: int) -> np.ndarray:
    """Words of Phi_b(z) with ``digits`` digits for every z < b^digits (<= 2^16 entries):
    the lower edge of the cell of each scrambled index, read by one gather in kernels."""
    z = np.arange(base ** digits, dtype=np.uint32)
    out = np.ascontiguousarray(radical_inverse_words(z, base, digits=digits))
    out.setflags(write=False)
    return out




def affine_words(index, base: int, seed, digits: int, *, reduced: bool = False):
    """Words of the affine scramble (module doc) of ``index`` with ``digits`` digits, as
    ``scrambled_radical_inverse_words(index, base, "affine", seed, digits)`` gives them;
    ``reduced=True`` promises every index is below b^digits (the per-pixel form's are),
    which skips a reduction in kernels. Inputs are not checked here."""
    key = _as_key(seed, index)
    d_aff = min(digits, affine_digits(base))
    # Hashes of (seed, base) draw a and c; the tail of a point, a hash of (h_c, z), and
    # the digit chain beyond D, from (h_a, z), are per point, as in "owen".
    h_a = hashing.hash_combine(key, 2 * base)
    h_c = hashing.hash_combine(key, 2 * base + 1)
    if base == 2:
        # a uniform odd, c uniform; a n + c wraps modulo 2^32, which 2^D divides
        z = (h_a | 1) * index + h_c
        if d_aff == WORD_BITS:
            return arrays.brev(z)
        # the D digits of z reversed into the top D bits, a uniform tail below them
        z = z & ((1 << d_aff) - 1)
        return arrays.brev(z) | (hashing.hash_combine(h_c, z) >> d_aff)
    big = base ** d_aff
    # a: the u-th unit mod b^D for u uniform below their number (b - 1) b^(D-1)
    u = _below(h_a, (base - 1) * (big // base))
    a = u + _divide(u, base - 1) + 1
    c = _below(h_c, big)
    # indices below b^digits need no reduction mod b^D_aff only when D_aff = digits
    x = index if reduced and digits == d_aff else index - _divide(index, big) * big
    y = a * x + c                                  # < b^2D <= 2^32
    z = y - _divide(y, big) * big
    if digits == d_aff:
        # the lower edge of z's cell at level D, plus a uniform tail of floor(2^32 / b^D)
        # words, all inside the cell (the strata survive exactly)
        lower = arrays.gather(_cell_words(base, digits), z, _DEVICE_TABLES)
        tail = _below(hashing.hash_combine(h_c, z), (1 << WORD_BITS) // big)
        return lower + tail
    # Indices of b^D and more: digits beyond D nested, keyed by z and the digits before
    # them (a pair first differing there agrees on z, so gets Owen's law from the chain).
    scrambled, _ = _digits(z, base, d_aff)
    h = hashing.hash_combine(h_a, z)
    for d in _digits(_divide(index, big), base, digits - d_aff)[0]:
        scrambled.append(_affine_digit(d, h, base, unit=False))
        h = hashing.hash_combine(h, d)
    return _horner(_digit_terms(scrambled, base), _tail(h, base ** digits))


def _tail(h, cell: int):
    """The tail word from a hash: uniform in [0, 2^32 - cell] when cell = b^D < 2^32."""
    return h if cell > MAX_INDEX else _below(h, (1 << WORD_BITS) - cell + 1)


def radical_inverse_words(index, base: int, digits: int | None = None):
    """Words of Phi_base(index): ceil(Phi 2^32) clamped to 2^32 - 1, exact (module doc)."""
    return scrambled_radical_inverse_words(index, base, "none", 0, digits)


def radical_inverse(index, base: int) -> np.ndarray:
    """Phi_base(index) as float64 in [0, 1): the word times 2^-32 (numpy only)."""
    return arrays.to_float64(radical_inverse_words(index, base))
