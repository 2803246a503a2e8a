"""Sobol' sequence in base 2 with Joe-Kuo direction numbers.

Point i, dimension d, as a 32-bit binary fraction: the XOR of the direction numbers
V[d][k] over the set bits k of i (Sobol' 1967; Bratley and Fox 1988, the ``sobseq`` the
paper used). That is a pure function of (i, d), so the same code gives random access in a
Mitsuba kernel and, in numpy, whole blocks at once by doubling: for i < 2^k,
x(i + 2^k) = x(i) XOR V[k].

Order: we use the natural order i = 0, 1, 2, ...; SciPy's ``qmc.Sobol`` emits the same
points in Gray-code order (its point i is our point i XOR (i >> 1)). The two agree as sets
on every aligned block of 2^m points; ``points(..., order="gray")`` gives SciPy's order.
SciPy keeps 30 bits, we keep 32; for i < 2^30 the values agree exactly.

Randomisations (``scramble``): ``"none"``; ``"xor"``, a random digital shift per dimension;
``"owen"``, hash-based nested uniform scrambling per dimension (``hashing``). Independently,
``shuffle=True`` permutes the index with the nested shuffle, which maps every aligned block
of 2^m indices onto an aligned block of 2^m indices, so every 2^m-prefix stays a net.
"""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path

import numpy as np

from .. import validation
from . import arrays, hashing, zorder

MAX_DIM = 1024
BITS = 32
SCRAMBLES = ("none", "xor", "owen")
_DATA = Path(__file__).with_name("data") / "new-joe-kuo-6.21201-first1024.txt"


@lru_cache(maxsize=1)
def _joe_kuo_rows() -> list[tuple[int, int, list[int]]]:
    rows = []
    for line in _DATA.read_text().splitlines():
        if not line or line.startswith("#") or line.startswith("d "):
            continue
        d, s, a, *m = map(int, line.split())
        rows.append((s, a, m))
    return rows


@lru_cache(maxsize=8)
def direction_numbers(ndim: int = MAX_DIM) -> np.ndarray:
    """V[d, k] (uint32, shape (ndim, 32)): the k-th direction number of dimension d."""
    if not 1 <= ndim <= MAX_DIM:
        raise ValueError(f"ndim must be in 1..{MAX_DIM}, got {ndim}")
    v = np.zeros((ndim, BITS), dtype=np.uint64)
    v[0] = [1 << (BITS - 1 - k) for k in range(BITS)]
    for d, (s, a, m_init) in enumerate(_joe_kuo_rows()[: ndim - 1], start=1):
        m = list(m_init)
        for k in range(s, BITS):
            # m_k = 2 a_1 m_{k-1} ^ 4 a_2 m_{k-2} ^ ... ^ 2^s m_{k-s} ^ m_{k-s}
            new = m[k - s] ^ (m[k - s] << s)
            for j in range(1, s):
                if (a >> (s - 1 - j)) & 1:
                    new ^= m[k - j] << j
            m.append(new)
        v[d] = [m[k] << (BITS - 1 - k) for k in range(BITS)]
    out = v.astype(np.uint32)
    out.setflags(write=False)
    return out


def _check_dim(dim: int) -> None:
    if not 0 <= dim < MAX_DIM:
        raise ValueError(f"Sobol dimension must be in 0..{MAX_DIM - 1}, got {dim}")


def words(index, dim: int, bits: int = BITS):
    """Unscrambled Sobol words of dimension ``dim`` for ``index`` (numpy or Dr.Jit).

    ``bits`` bounds the index (index < 2^bits): inside a kernel that unrolls only as many
    conditional XORs as the sample count needs.
    """
    _check_dim(dim)
    if dim == 0:
        return arrays.brev(index) if bits >= BITS else arrays.brev(index & ((1 << bits) - 1))
    if dim == 1 and bits > PASCAL_FROM_BITS:
        return second_from_first(words(index, 0, bits), bits)
    return matrix_words(index, direction_numbers(dim + 1)[dim], bits)


def matrix_words(index, v, bits: int = BITS):
    """The XOR of the direction numbers ``v[k]`` over the set bits k < ``bits`` of
    ``index``: one conditional XOR per bit, the generic form of every dimension."""
    if not arrays.is_jit(index):
        index = arrays.u32(index)
    x = index & 0
    for k in range(bits):
        # (0 - bit) is all ones when bit k is set: a branch-free conditional XOR.
        x = x ^ ((0 - ((index >> k) & 1)) & int(v[k]))
    return x


# Dimension 1's generator matrix (primitive polynomial x + 1, all initial numbers 1) is
# Pascal's triangle mod 2: point i is the binomial transform of dimension 0's word
# brev(i). With Lucas' theorem, C(a, b) is odd iff b's bits are a subset of a's, so the
# transform factors over the bit positions of the exponent: one masked shift-XOR per bit
# of the position, ceil(log2(bits)) steps (3 ops each, 5 steps at 32 bits) instead of
# ``bits`` conditional XORs (4 ops each); dimension 0's brev(i) is computed for the pair
# anyway (Dr.Jit reuses it). Up to this many index bits the loop is as short.
PASCAL_FROM_BITS = 2
_PASCAL_MASKS = (0x55555555, 0x33333333, 0x0F0F0F0F, 0x00FF00FF, 0x0000FFFF)


def second_from_first(w0, bits: int = BITS):
    """Sobol dimension 1's words from dimension 0's (``w0 = brev(i)``, i < 2^bits),
    equal bit for bit to ``matrix_words`` with dimension 1's direction numbers
    (tests/test_sobol.py). Bit p of w0 (from the top: position 31 - p) feeds bit q iff
    the binomial coefficient of the two exponents is odd; step j moves the bits whose
    exponent has bit j clear by 2^j toward the top. Only steps with 2^j < bits act on
    words whose low 32 - bits bits are zero."""
    x = w0 if arrays.is_jit(w0) else arrays.u32(w0)
    for j, mask in enumerate(_PASCAL_MASKS):
        if (1 << j) >= bits:
            break
        x = x ^ ((x & mask) << (1 << j))
    return x


def block_columns(n: int, dims, start: int = 0) -> list[np.ndarray]:
    """Words of points start .. start+n-1, one contiguous uint32 array per dimension.

    Uses x(i + 2^k) = x(i) ^ V[k] for i < 2^k, and x(s + i) = x(s) ^ x(i) when s is a
    multiple of a power of two above n; any other start falls back to random access.
    """
    dims = list(dims)
    for d in dims:
        _check_dim(d)
    if n < 0 or start < 0 or start + n > 1 << BITS:
        raise ValueError(f"need 0 <= start, 0 <= n and start + n <= 2^32; got start={start}, n={n}")
    if n == 0:
        return [np.empty(0, dtype=np.uint32) for _ in dims]
    m = max(0, (n - 1).bit_length())
    if start % (1 << m):
        idx = np.arange(start, start + n, dtype=np.uint64).astype(np.uint32)
        return [words(idx, d) for d in dims]
    v = direction_numbers(max(dims) + 1)
    out = []
    for d in dims:
        col = np.empty(1 << m, dtype=np.uint32)
        col[0] = 0
        for k in range(m):
            np.bitwise_xor(col[: 1 << k], v[d, k], out=col[1 << k: 2 << k])
        if start:
            col ^= words(np.array([start], dtype=np.uint32), d)[0]
        out.append(col[:n])
    return out


def block_words(n: int, dims, start: int = 0) -> np.ndarray:
    """Words of points start .. start+n-1 (numpy, shape (n, len(dims))), generated fast."""
    dims = list(dims)
    cols = block_columns(n, dims, start)
    return np.stack(cols, axis=1) if cols else np.empty((n, 0), dtype=np.uint32)


def scramble_words(x, dim: int, scramble: str, seed):
    """Apply randomisation ``scramble`` to words of dimension ``dim``, keyed by ``seed``."""
    if scramble == "none":
        return x
    return hashing.scramble_base2(x, scramble, hashing.hash_words(seed, dim, 0x50B0))


def shuffle_index(index, seed):
    """Nested index shuffle: aligned blocks of 2^m indices map onto aligned blocks."""
    return hashing.nested_uniform_scramble(index, hashing.hash_words(seed, 0x5A0F))


def gray(index):
    """Gray code of ``index``: SciPy's point ``index`` is our point ``gray(index)``."""
    return index ^ (index >> 1)


def point_columns(n: int, dim: int = 2, scramble: str = "none", seed: int = 0, *,
                  shuffle: bool = False, order: str = "natural", start: int = 0):
    """``(n, columns)``: the arguments of ``points`` validated, and ``columns(i, seed)``,
    the ``dim`` word columns of points ``start + i`` (i a numpy or Dr.Jit word array, seed
    an int or a word of the same kind): what ``sequences.backends`` evaluates as a kernel.
    Kernels unroll only the conditional XORs that indices below start + n need."""
    if scramble not in SCRAMBLES:
        raise ValueError(f"scramble must be one of {', '.join(SCRAMBLES)}, not {scramble!r}")
    if order not in ("natural", "gray"):
        raise ValueError(f"order must be 'natural' or 'gray', not {order!r}")
    if not isinstance(shuffle, (bool, np.bool_)):
        raise ValueError(f"shuffle must be True or False, got {shuffle!r}")
    if not validation.is_int(dim) or not 1 <= dim <= MAX_DIM:
        raise ValueError(f"dim must be an integer in 1..{MAX_DIM}, got {dim!r}")
    n = hashing.check_count(n, "n")
    if not validation.is_int(start) or not 0 <= start <= hashing.MAX_COUNT - n:
        raise ValueError(f"start must be an integer in 0..2^32 - n (n = {n}: the points are "
                         f"indexed by one word), got {start!r}")
    n, dim, start = int(n), int(dim), int(start)
    # gray(i) has the bit length of i; a shuffled index may be any word
    bits = BITS if shuffle else index_bits(start + n)

    def columns(i, seed):
        idx = i + start if start else i
        if order == "gray":
            idx = gray(idx)
        if shuffle:
            idx = shuffle_index(idx, seed)
        return [scramble_words(words(idx, d, bits), d, scramble, seed) for d in range(dim)]
    return n, columns


def points(n: int, dim: int = 2, scramble: str = "none", seed: int = 0, *,
           shuffle: bool = False, order: str = "natural", start: int = 0) -> np.ndarray:
    """The first ``n`` points (from ``start``) in ``dim`` dimensions, float64 in [0, 1).

    Sequential (natural order, no shuffle) blocks take numpy's fast route to the words
    (``block_columns``: one XOR of a block per bit); everything else evaluates
    ``point_columns``, the code the Dr.Jit backend runs as a kernel.
    """
    n, columns = point_columns(n, dim, scramble, seed, shuffle=shuffle, order=order,
                               start=start)
    if order == "natural" and not shuffle:
        cols = [scramble_words(col, d, scramble, seed)
                for d, col in enumerate(block_columns(n, range(dim), start))]
    else:
        cols = columns(np.arange(n, dtype=np.uint64).astype(np.uint32), seed)
    out = np.empty((n, dim), dtype=np.float64)
    for d, col in enumerate(cols):
        # straight into the float64 result: one pass, no intermediate (n, dim) copy
        np.multiply(col, 2.0 ** -32, out=out[:, d], casting="unsafe")
    return out


# --- the per-pixel form used by the Mitsuba sampler (contract in sequences/__init__.py) ---

DEFAULT_SCRAMBLE = "owen"
EXTENSIBLE = True


def check_count(n: int, **params) -> int:
    """Any count 1..2^32 works (a prefix of the sequence); only powers of two give a
    (0, m, 2)-net."""
    return hashing.check_count(n)


index_bits = hashing.index_bits


def base_words(i, n: int = 1, **params):
    """Unscrambled words of point i of the 2D (0, 2)-sequence (Sobol dimensions 0, 1)."""
    return words(i, 0), words(i, 1)


def base_table_length(n: int, scramble: str, capacity: int | None = None, pixels: int = 1,
                      **params) -> int:
    """Points a look-up table of ``base_words`` needs for ``pixel_words`` to read from it."""
    span = 1 << index_bits(hashing.check_capacity(check_count(n), capacity))
    return span * pixels if scramble == "none" else span


LAYOUTS = ("2d", "4d", "8d")
# dimension pairs per block: "8d" (an option, measured in docs/results.md) reads the 8D
# Sobol point of dimensions 0..7 in four consecutive pairs
PAIRS_PER_BLOCK = {"2d": 1, "4d": 2, "8d": 4}
# The default since STORE_PROTOCOL 3: on the path-traced benchmark scenes (16 seeds) 4d's
# error is 0.81-0.91x 2d's where the pixel and the lens, the wavelength or the sky's light
# sample matter jointly, and within 2% of it elsewhere (docs/results.md, docs/design.md)
DEFAULT_LAYOUT = "4d"


def check_layout(layout, label: str = "layout") -> str:
    """``layout`` if it is one of LAYOUTS, else ValueError naming ``label`` and the values."""
    if not isinstance(layout, str) or layout not in LAYOUTS:
        raise ValueError(f"{label} must be one of {', '.join(map(repr, LAYOUTS))}; "
                         f"got {layout!r}")
    return layout


def check_blue_noise(value, label: str = "blue_noise") -> bool:
    """``value`` if it is a bool, else ValueError naming ``label`` (XML
    ``<boolean name="blue_noise" value="true"/>``, or True / False in a dict)."""
    if not isinstance(value, bool):
        raise ValueError(f"{label} must be a boolean (true or false; in a dict True or "
                         f"False), got {value!r}")
    return value


def pixel_words(j, pair, n: int, scramble: str, key, *, capacity: int | None = None,
                pixel=0, base=None, layout: str = DEFAULT_LAYOUT, blue_noise: bool = False,
                zorder_levels: int = 0, **params):
    """Words of dimension pair ``pair`` of sample ``j`` of the pixel keyed ``key``.

    ``layout="2d"`` (padding in pairs): every pair reads the 2D (0, 2)-sequence formed by
    Sobol dimensions 0 and 1, through a
    nested shuffle of the index within [0, 2^bits) and a per-coordinate scramble, both keyed
    by (pixel, pair). This is padding (Kollig and Keller 2002, Burley 2020): each pair is as
    well stratified as the pixel position, and pairs are decorrelated by their independent
    shuffles. The shuffle keeps aligned blocks, so the first 2^m samples of a pixel form an
    aligned 2^m block of the sequence: a (0, m, 2)-net in every pair. ``capacity``
    (default ``n``) bounds the indices a pixel will ever use (j < capacity, e.g. the cap of
    progressive rendering); kernels unroll ceil(log2(capacity)) conditional XORs.

    ``layout="4d"`` (padding in blocks of two pairs, after Burley 2020): pairs 2b and
    2b + 1 form block b, which reads the 4D Sobol points of dimensions 0..3 at one index
    (pair 2b dimensions 0, 1; pair 2b + 1 dimensions 2, 3), shuffled by the nested index
    shuffle keyed by (pixel, block) (block 0 unshuffled and scrambled as pair 0 of "2d":
    the same pixel positions, bit for bit) and each of the
    four coordinates scrambled with its own key (Owen's nested scramble, or a digital
    shift with ``scramble="xor"``). So the 2^m samples of a pixel form a
    4D digital net in every block: a (3, m, 4)-net by Sobol's construction (t = sum of
    degrees - 1 of the polynomials x, x + 1, x^2 + x + 1, x^3 + x + 1), whose pairs (0, 1)
    is a (0, m, 2)-net and the other projections nets of small t (tests/test_sobol_layout.py
    measures them); blocks are decorrelated by their independent shuffles. A look-up table
    (``base``) serves dimensions 0, 1; dimensions 2, 3 are computed.

    ``layout="8d"`` (an option): blocks of four pairs, pairs 4b .. 4b + 3 reading Sobol
    dimensions 0..7 at one index, shuffled and scrambled as in "4d" (a block's first two
    pairs are the "4d" block, bit for bit): a (5, m, 8)-net for m <= 10, measured.

    With ``scramble == "none"`` (the paper's set-up) the pixels read one global sequence:
    pixel ``pixel`` owns the aligned block of indices [pixel * 2^bits, (pixel + 1) * 2^bits)
    in natural order, so with 2^m samples each pixel's positions form a (0, m, 2)-net, and
    pixels differ. Later pairs (blocks) use fixed, pixel-independent shuffles within the
    block so that they are not copies of the first. Indices wrap modulo 2^32 (images beyond
    2^32 samples repeat blocks).

    ``base`` (optional) replaces the computation of the unscrambled point words by a
    function of the index, e.g. a look-up table of ``base_words`` (``lowdisc.mitsuba_plugins``'s
    ``table`` option); the result is identical.

    ``blue_noise=True`` (the sampler's ``blue_noise`` option; ``sequences.zorder``): the
    pixels share one randomised sequence instead of one each. ``pixel`` is then the
    pixel's Morton code within its tile of 2^zorder_levels x 2^zorder_levels pixels and
    ``key`` the tile's key (the same for all its pixels); pair (or block) p reads index
    ``zorder.sample_index(j, pixel, zorder_levels, bits, key_p)``: the pixel's own aligned
    block of 2^bits indices, placed along the Z curve by a nested random permutation of
    the Morton digits, with the sample bits shuffled by a nested shuffle, both keyed per
    pair, and the point Owen-scrambled (or shifted) by a per-pair key, not per pixel.
    ``scramble="none"``: group 0 (pair 0 in "2d"; block 0, pairs 0 and 1, in "4d") in
    plain Morton order, later groups through fixed keyed permutations, no point scramble.
    No look-up table (``base``) serves this layout: its indices span the whole tile.
    """
    bits = index_bits(hashing.check_capacity(check_count(n), capacity))
    if scramble not in SCRAMBLES:
        raise ValueError(f"scramble must be one of {', '.join(SCRAMBLES)}, not {scramble!r}")
    check_layout(layout)
    if check_blue_noise(blue_noise):
        if base is not None:
            raise ValueError("blue_noise: a look-up table cannot serve the blue-noise "
                             "layout (its indices span the whole tile of pixels)")
        if not validation.is_int(zorder_levels) or \
                not 0 <= zorder_levels <= (32 - bits) // 2:
            raise ValueError(f"zorder_levels must be an integer in 0..{(32 - bits) // 2} "
                             f"(2 levels + {bits} index bits <= 32), got {zorder_levels!r}")
        return _pixel_words_zorder(j, pair, bits, scramble, key, pixel, int(zorder_levels),
                                   layout)
    if layout != "2d":
        return _pixel_words_blocks(j, pair, bits, scramble, key, pixel, base,
                                   PAIRS_PER_BLOCK[layout])
    if scramble == "none":
        # keyed by the pair alone; a word of j's kind (a numpy key would be converted to a
        # fresh one-element device array, a new kernel input, at every render)
        pk = hashing.hash_words(hashing.word(pair, like=j), 0xD1CE)
        i = hashing.padding_index(j, pair, pk, bits)
        g = (hashing.word(pixel, like=j) << bits) | i
        return base(g) if base is not None else (words(g, 0), words(g, 1))
    pk = hashing.hash_combine(key, pair)
    i = hashing.padding_index(j, pair, pk ^ 0x1, bits)
    w0, w1 = base(i) if base is not None else (words(i, 0, bits), words(i, 1, bits))
    return (hashing.scramble_base2(w0, scramble, pk ^ 0x2),
            hashing.scramble_base2(w1, scramble, pk ^ 0x3))


def _slot_words(g, slot, static: bool, b: int, base=None, per_block: int = 2):
    """The two Sobol dimensions of a block's ``slot`` at index g (b: index bits):
    dimensions 2 slot, 2 slot + 1 (slot 0's from the look-up table ``base`` if given); a
    Python int slot traces only its own, a JIT one computes the block's ``per_block``
    slots and selects per lane."""
    def own(s):
        if s == 0 and base is not None:
            return base(g)
        return words(g, 2 * s, b), words(g, 2 * s + 1, b)
    if static:
        return own(slot)
    w0, w1 = own(0)
    for s in range(1, per_block):
        here = slot == s
        v0, v1 = own(s)
        w0, w1 = arrays.select(here, v0, w0), arrays.select(here, v1, w1)
    return w0, w1


def _pixel_words_blocks(j, pair, bits: int, scramble: str, key, pixel, base,
                        per_block: int = 2):
    """``pixel_words`` with ``layout="4d"`` (``per_block`` 2) or ``"8d"`` (4): pair ->
    (block pair // per_block, slot pair % per_block). ``pair`` is a Python int (the
    slot's code alone is traced) or a JIT word inside symbolic loops (every slot of the
    block is computed and selected per lane)."""
    static = validation.is_int(pair)
    shift = per_block.bit_length() - 1
    block, slot = pair >> shift, pair & (per_block - 1)
    full = bits if scramble != "none" else BITS

    def dims(g, b):
        return _slot_words(g, slot, static, b, base, per_block)

    if scramble == "none":
        bk = hashing.hash_words(hashing.word(block, like=j), 0xD1CE)
        i = hashing.padding_index(j, block, bk, bits)
        g = (hashing.word(pixel, like=j) << bits) | i
        return dims(g, full)
    # keyed as pair ``block`` of "2d" is: block 0's positions are "2d"'s, bit for bit
    bk = hashing.hash_combine(key, block)
    i = hashing.padding_index(j, block, bk ^ 0x1, bits)
    w0, w1 = dims(i, bits)
    # coordinate c = 2 slot + {0, 1} of the block has its own scramble key (so the
    # first two pairs of an "8d" block are the "4d" block's, bit for bit)
    c = 2 * slot if static else hashing.word(2, like=j) * slot
    return (hashing.scramble_base2(w0, scramble, bk ^ (c + 0x2)),
            hashing.scramble_base2(w1, scramble, bk ^ (c + 0x3)))


def _pixel_words_zorder(j, pair, bits: int, scramble: str, key, code, levels: int,
                        layout: str):
    """``pixel_words`` with ``blue_noise=True``, any layout: "2d" reads the 2D
    (0, 2)-sequence (Sobol dimensions 0, 1) in every pair, "4d" the 4D Sobol point of
    block pair >> 1 (dimensions 0, 1 in slot 0, 2, 3 in slot 1), "8d" the 8D point of
    block pair >> 2, keyed as the plain layouts key them but with the tile's key in place
    of the pixel's."""
    total = 2 * levels + bits
    per_block = PAIRS_PER_BLOCK[layout]
    shift = per_block.bit_length() - 1
    static = validation.is_int(pair)
    group, slot = (pair >> shift, pair & (per_block - 1)) if per_block > 1 else (pair, 0)
    if scramble == "none":
        if static and group == 0:
            i = zorder.identity_index(j, code, levels, bits)
        else:
            gk = hashing.hash_words(hashing.word(group, like=j), 0xD1CE)
            i = zorder.sample_index(j, code, levels, bits, gk)
            if not static:
                i = arrays.select(group == 0, zorder.identity_index(j, code, levels, bits),
                                  i)
    else:
        gk = hashing.hash_combine(key, group)
        i = zorder.sample_index(j, code, levels, bits, gk ^ 0x1)
    w0, w1 = _slot_words(i, slot, static or per_block == 1, total, None, per_block)
    if scramble == "none":
        return w0, w1
    c = (2 * slot if static else hashing.word(2, like=j) * slot) if per_block > 1 else 0
    return (hashing.scramble_base2(w0, scramble, gk ^ (c + 0x2)),
            hashing.scramble_base2(w1, scramble, gk ^ (c + 0x3)))
