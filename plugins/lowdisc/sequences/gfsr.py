"""Lewis-Payne GFSR sequence: 32-bit words whose bit columns are one m-sequence, delayed.

Lewis and Payne (1973), as Doi, Yamaguchi and Chiba (1997, section 3.2) use it. A bit
sequence over GF(2) obeys the trinomial recurrence

    b_k = b_{k-p} XOR b_{k-q}        (k >= p, 1 <= q < p),

whose characteristic polynomial is c(x) = x^p + x^(p-q) + 1, the reciprocal of the
trinomial x^p + x^q + 1 by which we name it: ``trinomial=(p, q)``. A polynomial and its
reciprocal are primitive together, so when x^p + x^q + 1 is primitive the bits form an
m-sequence of period 2^p - 1. Word i holds in bit j (j = 0 the most significant) the bit
b_{i + d j}: every bit column is the same m-sequence delayed by d (Lewis and Payne ask for
d > 100 p; the default is ``100 p + 1``). The m-sequence has period 2^p - 1, so delays
repeat modulo it: a given ``delay`` must lie in 1..2^p - 2 (a large one costs a jump-ahead
to each column's start, not the p + 31 d bits before it). The columns inherit the
recurrence, so the words obey u_i = u_{i-p} XOR u_{i-q}, and u_i 2^-32 is the fraction.

Initial bits: b_0..b_{p-1} are the bits of mix32(1), mix32(2), ... (``hashing``), most
significant first. Any nonzero fill gives a shift of the same m-sequence; a pseudo-random
one rather than a single 1 keeps the top bit of the first words from being a run of zeros.

Generation, not a matrix per number (the paper's slow method): squaring c(x) over GF(2)
gives c(x)^(2^e) = c(x^(2^e)), so u_i = u_{i - 2^e p} XOR u_{i - 2^e q} for every e; with
the largest lag that the words already made allow, each numpy XOR adds 2^e q words at once
and a block of n words takes O(log n) array operations. Random access: the word sequence
is annihilated by c, so u_i = XOR of the u_k (k < p) selected by the coefficients of
x^i mod c(x) (square-and-multiply on Python ints used as bit vectors).
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from .. import validation
from . import arrays, gf2, hashing

BITS = 32
MIN_DEGREE, MAX_DEGREE = 2, 4096
DEFAULT_TRINOMIAL = (98, 27)   # a classic GFSR choice since Lewis and Payne (1973)
R250 = (250, 103)              # Kirkpatrick and Stoll's R250 generator (1981)

# Trinomials x^p + x^q + 1 that ``is_primitive_trinomial`` proves primitive (the tests
# re-prove every entry). Other primitive trinomials are accepted when the proof succeeds.
KNOWN_PRIMITIVE = ((7, 1), (7, 3), (31, 3), (31, 13), (89, 38), (98, 27), (127, 1),
                   (127, 63), (250, 103), (521, 32), (607, 105), (1279, 418))

def default_delay(p: int) -> int:
    """The default column delay for degree ``p``: 100 p + 1, just above Lewis-Payne's 100 p."""
    return 100 * int(p) + 1


@lru_cache(maxsize=None)
def is_primitive_trinomial(p: int, q: int) -> bool:
    """True when x^p + x^q + 1 is primitive over GF(2) (1 <= q < p).

    Irreducible by Rabin's test (x^(2^p) = x mod c, and gcd(x^(2^(p/r)) - x, c) = 1 for
    each prime r | p), then of order 2^p - 1: x^((2^p - 1)/r) != 1 for each prime r of
    2^p - 1. Raises ValueError when 2^p - 1 cannot be factored quickly enough to decide.
    """
    p, q = int(p), int(q)
    if not (MIN_DEGREE <= p and 1 <= q < p):
        raise ValueError(f"trinomial (p, q) needs p >= {MIN_DEGREE} and 1 <= q < p, got ({p}, {q})")
    # We test c(x) = x^p + x^(p-q) + 1, the reciprocal: primitive exactly when x^p + x^q + 1 is.
    c = (1 << p) | (1 << (p - q)) | 1
    x_power = [2]  # x^(2^k) mod c for k = 0..p
    for _ in range(p):
        x_power.append(gf2.reduce(gf2.square(x_power[-1]), p, q))
    if x_power[p] != 2:
        return False
    for r in (f for f in gf2.SMALL_PRIMES if p % f == 0):
        if gf2.poly_gcd(c, x_power[p // r] ^ 2) != 1:
            return False
    factors = gf2.mersenne_factors(p)
    if factors is None:
        raise ValueError(
            f"cannot verify that trinomial ({p}, {q}) is primitive: 2^{p} - 1 was not factored "
            f"in the work limit; use one of the known primitive trinomials {KNOWN_PRIMITIVE}")
    order = (1 << p) - 1
    return all(gf2.power_of_x(order // r, p, q) != 1 for r in factors)


def trinomial_from_text(text: str) -> tuple[int, ...] | None:
    """The integers of a trinomial written "p,q" (or "p q"), or None unless it is two
    numbers of ASCII digits (str.isdigit() also takes digits int() refuses or reads from
    other scripts). Shared by ``points`` and the sampler's ``trinomial`` property."""
    parts = text.replace(",", " ").split()
    if len(parts) != 2 or not all(v.isascii() and v.isdigit() for v in parts):
        return None
    return tuple(int(v) for v in parts)


def _params(trinomial, delay) -> tuple[int, int, int]:
    """Validated (p, q, d). ``trinomial``: a pair of integers, or the sampler property's
    string form "p,q" (e.g. "250,103")."""
    given = trinomial
    if isinstance(trinomial, str):
        trinomial = trinomial_from_text(trinomial) or ()
    try:
        if isinstance(trinomial, (bool, np.bool_)) or any(
                isinstance(v, (bool, np.bool_)) for v in trinomial):
            raise TypeError
        p, q = (int(v) for v in trinomial)
        if (p, q) != tuple(trinomial):
            raise TypeError
    except (TypeError, ValueError):
        raise ValueError(f"trinomial must be a pair of integers (p, q) or a string 'p,q', "
                         f"naming x^p + x^q + 1, e.g. one of {KNOWN_PRIMITIVE}; got "
                         f"{given!r}") from None
    if not (MIN_DEGREE <= p <= MAX_DEGREE and 1 <= q < p):
        raise ValueError(f"trinomial (p, q) needs {MIN_DEGREE} <= p <= {MAX_DEGREE} and "
                         f"1 <= q < p, got ({p}, {q}); known primitive: {KNOWN_PRIMITIVE}")
    if not is_primitive_trinomial(p, q):
        raise ValueError(f"trinomial ({p}, {q}): x^{p} + x^{q} + 1 is not primitive over GF(2); "
                         f"choose a primitive one, e.g. one of {KNOWN_PRIMITIVE}")
    d = default_delay(p) if delay is None else delay
    d = validation.check_int(d, "delay", 1, what=" (default 100 p + 1)")
    period = (1 << p) - 1
    clash = next((k for k in range(1, BITS) if d * k % period == 0), None)
    if clash is not None:
        raise ValueError(f"delay {d} repeats a bit column: {clash} * delay is a multiple of the "
                         f"period 2^{p} - 1; choose a delay with k * delay not divisible by "
                         f"{period} for k = 1..{BITS - 1}")
    if delay is not None and d >= period:
        # b has period 2^p - 1, so delays d and d mod (2^p - 1) give the same words: a
        # larger delay only repeats a smaller one. (The default 100 p + 1 exceeds the
        # period for p <= 9, where it stands for (100 p + 1) mod (2^p - 1).)
        raise ValueError(f"delay must be an integer in 1..2^{p} - 2 for trinomial ({p}, {q}): "
                         f"the bit columns repeat with the period 2^{p} - 1 of its "
                         f"m-sequence, so a larger delay only repeats a smaller one "
                         f"(default 100 p + 1 = {default_delay(p)}); got {d}")
    return p, q, d


# --- fast generation (numpy) ---

def _recur(buf: np.ndarray, filled: int, p: int, q: int) -> None:
    """Fill buf[filled:] from buf[:filled] (filled >= p) by x_i = x_{i-2^e p} ^ x_{i-2^e q}."""
    total = len(buf)
    while filled < total:
        lag_p, lag_q = p, q
        while lag_p * 2 <= filled:
            lag_p, lag_q = lag_p * 2, lag_q * 2
        # Entries i < filled + lag_q read only entries below filled: one vector XOR.
        c = min(lag_q, total - filled)
        np.bitwise_xor(buf[filled - lag_p: filled - lag_p + c],
                       buf[filled - lag_q: filled - lag_q + c], out=buf[filled: filled + c])
        filled += c


def _fill(p: int) -> np.ndarray:
    words = hashing.mix32(np.arange(1, (p + BITS - 1) // BITS + 1, dtype=np.uint32))
    bits = np.unpackbits(words.astype(">u4").view(np.uint8))[:p]
    if not bits.any():
        bits[0] = 1
    return bits


def m_sequence(n: int, trinomial=DEFAULT_TRINOMIAL) -> np.ndarray:
    """Bits b_0 .. b_{n-1} (uint8) of the trinomial's m-sequence from the documented fill."""
    p, q, _ = _params(trinomial, None)
    return _m_sequence(int(n), p, q)


def _m_sequence(n: int, p: int, q: int) -> np.ndarray:
    if n < 0:
        raise ValueError(f"n must be a non-negative integer, got {n}")
    buf = np.empty(max(n, p), dtype=np.uint8)
    buf[:p] = _fill(p)
    _recur(buf, p, p, q)
    return buf[:n]


# Up to this many bits, the columns b_{i + d j} are read from the generated m-sequence
# (p + 31 d bytes, 4 MiB at the default delay of degree 1279); beyond, each column's p
# bits come from a jump-ahead to bit d j, so any delay below the period costs
# milliseconds, not p + 31 d bytes (31 TiB at d = 2^40).
_DIRECT_COLUMN_BITS = 1 << 24


def _column_bits(start: int, p: int, q: int) -> np.ndarray:
    """Bits b_start .. b_{start+p-1} by jump-ahead: b_k = sum_t [x^k mod c]_t b_t (the
    bit sequence is annihilated by c, like the words in ``_jump_block``)."""
    c = (1 << p) | (1 << (p - q)) | 1
    fill = int("".join(str(int(b)) for b in _fill(p)[::-1]), 2)   # bit t = b_t
    poly = gf2.power_of_x(start, p, q)
    out = np.empty(p, dtype=np.uint8)
    for i in range(p):
        out[i] = (poly & fill).bit_count() & 1
        poly <<= 1
        if poly >> p:
            poly ^= c
    return out


@lru_cache(maxsize=None)
def _initial_words(p: int, q: int, d: int) -> np.ndarray:
    """u_0 .. u_{p-1} assembled from the bit columns b_{i + d j}."""
    if p + d * (BITS - 1) <= _DIRECT_COLUMN_BITS:
        b = _m_sequence(p + d * (BITS - 1), p, q)
        columns = b[np.arange(p)[:, None] + d * np.arange(BITS)[None, :]]
    else:
        columns = np.stack([_column_bits(d * j, p, q) for j in range(BITS)], axis=1)
    packed = np.packbits(columns, axis=1)  # big-endian: column 0 lands in the top bit
    out = np.ascontiguousarray(packed).view(">u4").reshape(p).astype(np.uint32)
    out.setflags(write=False)
    return out


@lru_cache(maxsize=None)
def _initial_ints(p: int, q: int, d: int) -> tuple[int, ...]:
    return tuple(int(w) for w in _initial_words(p, q, d))


def _jump_block(start: int, p: int, q: int, d: int) -> np.ndarray:
    """u_start .. u_{start+p-1} by jump-ahead."""
    c = (1 << p) | (1 << (p - q)) | 1
    poly = gf2.power_of_x(start, p, q)
    rows = []
    for _ in range(p):
        rows.append(poly)
        poly <<= 1
        if poly >> p:
            poly ^= c
    nbytes = (p + 7) // 8
    raw = np.frombuffer(b"".join(r.to_bytes(nbytes, "little") for r in rows), dtype=np.uint8)
    select = np.unpackbits(raw.reshape(p, nbytes), axis=1, bitorder="little")[:, :p].astype(bool)
    u0 = _initial_words(p, q, d)
    return np.bitwise_xor.reduce(np.where(select, u0[None, :], np.uint32(0)), axis=1)


def words(n: int, start: int = 0, *, trinomial=DEFAULT_TRINOMIAL, delay=None) -> np.ndarray:
    """Words u_start .. u_{start+n-1} (numpy uint32); any start >= 0 (a jump, then XORs)."""
    p, q, d = _params(trinomial, delay)
    n, start = validation.check_int(n, "n", 0), validation.check_int(start, "start", 0)
    buf = np.empty(max(n, p), dtype=np.uint32)
    buf[:p] = _initial_words(p, q, d) if start == 0 else _jump_block(start, p, q, d)
    _recur(buf, p, p, q)
    return buf[:n]


def word_at(i, *, trinomial=DEFAULT_TRINOMIAL, delay=None):
    """Word u_i by jump-ahead: an int for an int ``i`` (any i >= 0), else a uint32 array."""
    p, q, d = _params(trinomial, delay)
    u0 = _initial_ints(p, q, d)

    def one(k) -> int:
        poly, w, t = gf2.power_of_x(validation.check_int(k, "i", 0), p, q), 0, 0
        while poly:
            if poly & 1:
                w ^= u0[t]
            poly >>= 1
            t += 1
        return w

    if isinstance(i, (int, np.integer)):
        return one(i)
    flat = [one(k) for k in np.asarray(i, dtype=object).ravel()]
    return np.array(flat, dtype=np.uint32).reshape(np.shape(i))


# --- the classic point set ---

SCRAMBLES = ("none", "xor", "owen")


def scramble_words(x, dim: int, scramble: str, seed):
    """Randomisation ``scramble`` of the words of coordinate ``dim``, keyed by ``seed``."""
    if scramble == "none":
        return x
    return hashing.scramble_base2(x, scramble, hashing.hash_words(seed, dim, 0x6F5F))


def point_columns(n: int, dim: int = 2, scramble: str = "none", seed: int = 0, *,
                  trinomial=DEFAULT_TRINOMIAL, delay=None, start: int = 0):
    """``(n, columns)`` for the Dr.Jit backend of ``points`` (``sequences.backends``).

    Only part of it is a kernel: a GFSR word depends on the words before it, so the word
    stream is made here, on the host, by ``words`` (numpy XORs of whole blocks, memory
    bound); ``columns(i, seed)`` gathers the words of points i from a device copy of it
    and applies the scramble, which is the same code as ``points``' (the family record's
    ``host_part`` says so). The stream is indexed by one word: n dim <= 2^32.
    """
    if scramble not in SCRAMBLES:
        raise ValueError(f"scramble must be one of {', '.join(SCRAMBLES)}, not {scramble!r}")
    dim = validation.check_int(dim, "dim", 1)
    n, start = validation.check_int(n, "n", 0), validation.check_int(start, "start", 0)
    if n * dim > 1 << 32:
        raise ValueError(f"n * dim must be at most 2^32 for gfsr points (the kernel indexes "
                         f"the word stream by one word), got n={n}, dim={dim}")
    stream = words(int(n) * dim, int(start) * dim, trinomial=trinomial, delay=delay)
    uploaded: dict = {}   # one device copy of the stream for every chunk and column

    def columns(i, seed):
        first = i * dim if dim > 1 else i
        return [scramble_words(arrays.gather(stream, first + c if c else first, uploaded),
                               c, scramble, seed) for c in range(dim)]
    return n, columns


def points(n: int, dim: int = 2, scramble: str = "none", seed: int = 0, *,
           trinomial=DEFAULT_TRINOMIAL, delay=None, start: int = 0) -> np.ndarray:
    """Points start .. start+n-1 in ``dim`` dimensions, float64 in [0, 1).

    Point i takes ``dim`` consecutive words, (u_{i dim}, ..., u_{i dim + dim - 1}), as
    Doi et al. use the sequence. ``scramble``: ``"none"``; ``"xor"``, a random digital
    shift per coordinate; ``"owen"``, hash-based nested uniform scrambling per coordinate.
    The Dr.Jit backend makes the same word stream here and scrambles it in a kernel
    (``point_columns``).
    """
    if scramble not in SCRAMBLES:
        raise ValueError(f"scramble must be one of {', '.join(SCRAMBLES)}, not {scramble!r}")
    dim = validation.check_int(dim, "dim", 1)
    n, start = validation.check_int(n, "n", 0), validation.check_int(start, "start", 0)
    w = words(int(n) * dim, int(start) * dim, trinomial=trinomial, delay=delay).reshape(-1, dim)
    if scramble != "none":
        for c in range(dim):
            w[:, c] = scramble_words(w[:, c], c, scramble, seed)
    return arrays.to_float64(w)


# --- the per-pixel form used by the Mitsuba sampler (contract in sequences/__init__.py) ---

# A digital shift maps every elementary interval onto one of the same shape, so it keeps
# all of the GFSR set's equidistribution and makes each sample uniform, for one XOR. Owen
# scrambling's extra variance reduction rests on (t, m, s)-net structure that GFSR lacks.
DEFAULT_SCRAMBLE = "xor"
EXTENSIBLE = True
MAX_CAPACITY = 1 << 18  # points a pixel may index (the randomised window table's size)

_TABLES: dict[tuple[int, int, int, int], np.ndarray] = {}
# Device copies for arrays.gather, keyed by the host table's data address: the two caches
# are only ever cleared together (release_tables), so an address cannot be reused by
# another table while its device copy is cached.
_DEVICE_TABLES: dict = {}


def release_tables() -> None:
    """Forget the cached tables and their device copies (memory comes back once no kernel
    argument refers to them)."""
    _TABLES.clear()
    _DEVICE_TABLES.clear()


def table_words(count: int, trinomial=DEFAULT_TRINOMIAL, delay=None) -> np.ndarray:
    """The first ``count`` words u_0 .. u_{count-1} (read-only numpy uint32, cached)."""
    p, q, d = _params(trinomial, delay)
    key = (p, q, d, validation.check_int(count, "count", 0))
    table = _TABLES.get(key)
    if table is None:
        # delay as given, not d: a default delay may exceed the period, an explicit one not
        table = words(int(count), trinomial=(p, q), delay=delay)
        table.setflags(write=False)
        _TABLES[key] = table
    return table


def check_count(n: int, **params) -> int:
    """Any count 1..MAX_CAPACITY (a prefix of the sequence); validates the trinomial too."""
    unknown = set(params) - {"trinomial", "delay"}
    if unknown:
        raise ValueError(f"gfsr takes the parameters trinomial and delay, not {sorted(unknown)}")
    n = hashing.check_count(n, limit=MAX_CAPACITY)
    _params(params.get("trinomial", DEFAULT_TRINOMIAL), params.get("delay"))
    return int(n)


index_bits = hashing.index_bits


MAX_STREAM_WORDS = 1 << 28  # the unrandomised global stream's table: at most 1 GiB
WINDOW_POINTS = 1 << 18     # randomised pixels read windows of the first 2^18 points (2 MiB)


def kernel_table_words(n: int, scramble: str, capacity: int | None = None,
                       pixels: int = 1) -> int:
    """Words of the table a kernel reads for these pixel parameters."""
    bits = index_bits(hashing.check_capacity(n, capacity, MAX_CAPACITY))
    return (2 * int(pixels) << bits) if scramble == "none" else 2 * WINDOW_POINTS


def pixel_words(j, pair, n: int, scramble: str, key, *, capacity: int | None = None,
                pixel=0, pixels: int = 1, trinomial=DEFAULT_TRINOMIAL, delay=None,
                base=None):
    """Words of dimension pair ``pair`` of sample ``j`` of the pixel keyed ``key``.

    Point i of the stream is (u_{2i}, u_{2i+1}), read from a table (``table_words``;
    inside a kernel a ``dr.gather`` from a device copy). A randomised pixel owns the window
    of 2^bits consecutive points (bits = ceil(log2(capacity))) at an offset drawn from its
    key, among the first WINDOW_POINTS points; sample j reads window point i = j in pair 0
    and a nested shuffle of j within [0, 2^bits) keyed by (pixel, pair) in later pairs,
    then each word gets the per-pair randomisation ``scramble``: the padding of
    ``sobol.pixel_words``. The shuffle
    maps the first 2^m samples of a pixel onto an aligned run of 2^m consecutive points,
    so a pixel extended from 2^m to 2^(m+1) samples keeps its points and adds the adjacent
    run.

    With ``scramble == "none"`` (the paper's set-up) the pixels read one global GFSR
    stream: pixel ``pixel`` owns points [pixel * 2^bits, (pixel + 1) * 2^bits), pair 0 in
    natural order and later pairs through fixed, pixel-independent shuffles of that block.
    A kernel gathers from a table of the whole stream, 2 * pixels * 2^bits words for
    ``pixels`` pixels (at most MAX_STREAM_WORDS); numpy callers get random access by
    jump-ahead for any pixel number.
    """
    if scramble not in SCRAMBLES:
        raise ValueError(f"scramble must be one of {', '.join(SCRAMBLES)}, not {scramble!r}")
    if base is not None:
        raise ValueError("gfsr reads its words from its own table; base must be None")
    bits = index_bits(hashing.check_capacity(n, capacity, MAX_CAPACITY))
    pair_word = hashing.word(pair, like=j)
    if scramble == "none":
        i = hashing.padding_index(j, pair, hashing.hash_words(pair_word, 0x6F5E), bits)
        g = (hashing.word(pixel, like=j) << bits) | i
        if not arrays.is_jit(g):
            g = arrays.u32(g).astype(np.uint64) * 2
            return (word_at(g, trinomial=trinomial, delay=delay),
                    word_at(g + 1, trinomial=trinomial, delay=delay))
        length = kernel_table_words(n, scramble, capacity, pixels)
        if length > MAX_STREAM_WORDS:
            raise ValueError(
                f"gfsr with scramble 'none' reads one global stream of 2 * pixels * "
                f"2^ceil(log2(samples)) = {length} words, more than the {MAX_STREAM_WORDS} "
                "allowed; render fewer pixels or samples, or use scramble 'xor' or 'owen'")
        return _gather_point(table_words(length, trinomial, delay), g)
    pk = hashing.hash_combine(key, pair_word)
    i = hashing.padding_index(j, pair, pk ^ 0x11, bits)
    # Each pixel reads its own window of the stream, at an offset drawn from its key (the
    # same for all its pairs), in whole blocks of 2^bits points so that a pixel's prefixes
    # stay runs of consecutive points. With one shared window every pixel would get a
    # digital shift of the same few points; GFSR's first points are no better spread than
    # random ones, and a bad set repeated in every pixel made 16 spp worse than random.
    blocks = WINDOW_POINTS >> bits
    start = arrays.mulhi(hashing.hash_combine(key, hashing.word(0x6F5F, like=j)), blocks) << bits
    w0, w1 = _gather_point(table_words(2 * WINDOW_POINTS, trinomial, delay), start + i)
    return (hashing.scramble_base2(w0, scramble, pk ^ 0x12),
            hashing.scramble_base2(w1, scramble, pk ^ 0x13))


def _gather_point(table: np.ndarray, i):
    first = i * 2
    return (arrays.gather(table, first, _DEVICE_TABLES),
            arrays.gather(table, first + 1, _DEVICE_TABLES))
