"""Z-order (Morton) sample indices: the blue-noise layout of Sobol's ``blue_noise`` option.

Ahmed and Wonka (2020, "Screen-space blue-noise diffusion of Monte Carlo sampling error
via hierarchical ordering of pixels") give consecutive pixels along a Morton curve
consecutive blocks of *one* scrambled (0, 2)-sequence, instead of an independent
randomisation per pixel; pbrt-v4's ZSobolSampler does the same with a random permutation
of every base-4 digit of the Morton index. The four pixels of a 2x2 quad then share an
aligned block of 4 spp indices, the sixteen of a 4x4 quad an aligned block of 16 spp, and
so on: their samples together form a larger net, so their errors are negatively
correlated and the error image's spectrum moves to high frequencies, while each pixel
alone keeps an aligned 2^m block (a (0, m, 2)-net) and so its own error law.

The index of sample j of the pixel with Morton code z, in one dimension pair:

    i = (pi(z) << bits) | sigma_z(j)

- ``pi``, a *nested* random permutation of the base-4 digits of z (digit l, the quadrant
  of the pixel at level l, is permuted by a permutation drawn from the hash of the key and
  the digits above it). Every random permutation of {0, 1, 2, 3} is an affine map
  d -> A d + c over GF(2)^2 (A one of the 6 invertible 2x2 binary matrices, c one of 4
  shifts: 24 maps, the whole symmetric group S4), so one hash per digit picks (A, c)
  uniformly. A bit-flip (XOR) alone, as base-2 Owen scrambling of the index would do, keeps
  the two pixels of a quad that differ in x always on the two halves of their block,
  which makes the layout anisotropic; the full S4 treats the four quadrants alike.
- ``sigma_z``, the nested base-2 shuffle of the ``bits`` sample bits keyed by (key, z):
  it maps every aligned block of 2^a sample indices onto an aligned block, so every 2^a
  prefix of a pixel (a pass, a progressive round) stays a net. (Base 2, not base 4: a
  base-4 digit straddling the prefix boundary would break it when a is odd.)

Each dimension pair gets its own key (so its own pi and sigma): the pairs of a pixel are
decorrelated as by the default padding. The map is a bijection of [0, 2^(2 levels + bits)),
so the pixel's samples are an aligned block whatever the key; with a uniformly random key
(and an Owen scramble of the point, keyed per pair but *not* per pixel) every sample point
is uniform, so estimates stay unbiased.

Indices are 32-bit words, so ``levels`` (the Morton digits) is at most (32 - bits) // 2:
an image larger than 2^levels pixels a side is cut into tiles of 2^levels x 2^levels
pixels, each randomised by its own key (``tile_levels``; the Sobol sampler keys each tile
separately). Within a tile the error is blue; between tiles it is independent, which only
matters for the lowest frequencies of large images at high counts (64x64 tiles need
counts above 2^20; a 1920x1080 image stays one tile up to 1024 spp).
"""

from __future__ import annotations

from . import hashing

MAX_SIDE_BITS = 16   # x and y are words of at most 16 bits each in a 32-bit Morton code


def _spread(v):
    """Bits 0..15 of v moved to the even bits 0, 2, ..., 30."""
    v = v & 0x0000FFFF
    v = (v | (v << 8)) & 0x00FF00FF
    v = (v | (v << 4)) & 0x0F0F0F0F
    v = (v | (v << 2)) & 0x33333333
    return (v | (v << 1)) & 0x55555555


def _compact(v):
    """The even bits of v gathered into bits 0..15 (the inverse of ``_spread``)."""
    v = v & 0x55555555
    v = (v | (v >> 1)) & 0x33333333
    v = (v | (v >> 2)) & 0x0F0F0F0F
    v = (v | (v >> 4)) & 0x00FF00FF
    return (v | (v >> 8)) & 0x0000FFFF


def encode(x, y):
    """Morton code of pixel (x, y) (words below 2^16): x in the even bits, y in the odd.
    Base-4 digit l of the code is the pixel's quadrant (x bit l, y bit l) at level l."""
    return _spread(x) | (_spread(y) << 1)


def decode(code):
    """(x, y) of Morton code ``code``."""
    return _compact(code), _compact(code >> 1)


def levels(width: int, height: int) -> int:
    """Morton levels of the power-of-two square that holds a width x height image:
    ceil(log2(max(width, height))) (0 for one pixel)."""
    side = max(int(width), int(height))
    if side < 1:
        raise ValueError(f"an image needs at least one pixel, got {width}x{height}")
    k = (side - 1).bit_length()
    if k > MAX_SIDE_BITS:
        raise ValueError(f"a {width}x{height} image is beyond the 2^{MAX_SIDE_BITS} pixels "
                         "a side that a 32-bit Morton code holds")
    return k


def tile_levels(width: int, height: int, bits: int) -> int:
    """Morton levels used for an image of width x height pixels whose pixels take
    ``bits`` index bits each: all of them (``levels``) where 2 levels + bits <= 32, else
    (32 - bits) // 2 (tiles of 2^that pixels a side, see the module doc)."""
    if not 1 <= bits <= 32:
        raise ValueError(f"bits must be in 1..32, got {bits}")
    return min(levels(width, height), (32 - int(bits)) // 2)


# The six invertible 2x2 matrices over GF(2), each as 4 bits (a00, a01, a10, a11) from
# bit 0 up, packed 4 bits apiece into one word: (A d)_0 = a00 d0 + a01 d1, (A d)_1 =
# a10 d0 + a11 d1 (mod 2), d0 the x bit and d1 the y bit of a digit.
_GL2 = tuple(a for a in range(16)
             if ((a & 1) & (a >> 3 & 1)) ^ ((a >> 1 & 1) & (a >> 2 & 1)))
assert len(_GL2) == 6
_GL2_PACKED = sum(a << (4 * k) for k, a in enumerate(_GL2))


def permute_digit(d, h):
    """Digit d (0..3) under the permutation of {0..3} drawn from hash word h: the affine
    map A d + c with A = the (h's top 24 bits * 6 >> 24)-th invertible matrix (uniform
    over the 6 up to 2^-24) and c = the low 2 bits of h."""
    sel = ((h >> 8) * 6) >> 24
    a = (hashing.word(_GL2_PACKED, like=h) >> (sel * 4)) & 0xF
    d0, d1 = d & 1, (d >> 1) & 1
    out0 = ((a & 1) & d0) ^ (((a >> 1) & 1) & d1) ^ (h & 1)
    out1 = (((a >> 2) & 1) & d0) ^ (((a >> 3) & 1) & d1) ^ ((h >> 1) & 1)
    return out0 | (out1 << 1)


def permute_digits(code, levels: int, key):
    """The nested random permutation of the ``levels`` base-4 digits of Morton code
    ``code`` (module doc), keyed by ``key`` (a word, or one per lane). Bits above
    2 levels must be zero."""
    out = code & 0
    for level in range(levels - 1, -1, -1):
        shift = 2 * level + 2
        above = code >> shift if shift < 32 else code & 0
        # the digits above, with a leading 1 marking how many there are: one tag per
        # (level, prefix), so no two digits of any code share a permutation by accident
        tag = above | (1 << (2 * (levels - 1 - level)))
        h = hashing.hash_combine(key, tag)
        out = out | (permute_digit((code >> (2 * level)) & 3, h) << (2 * level))
    return out


def sample_index(j, code, levels: int, bits: int, key):
    """The sequence index of sample j (j < 2^bits) of the pixel of Morton code ``code``
    (< 4^levels), keyed by ``key``: ``(permute_digits(code) << bits) | shuffled j``, with
    2 levels + bits <= 32 (module doc)."""
    if not 1 <= bits <= 32 or 2 * levels + bits > 32:
        raise ValueError(f"need 1 <= bits and 2 levels + bits <= 32, got levels={levels}, "
                         f"bits={bits}")
    s = hashing.shuffle_low_bits(j, hashing.hash_combine(key ^ 0x5EED, code), bits)
    if levels == 0:
        return s
    return (permute_digits(code, levels, key) << bits) | s


def identity_index(j, code, levels: int, bits: int):
    """The unrandomised index: Morton block ``code``, sample j in order (the paper's
    consecutive blocks, along the Z curve instead of scanlines)."""
    if levels == 0:
        return j
    return (code << bits) | j
