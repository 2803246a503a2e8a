"""The handful of array operations in which numpy and Dr.Jit differ.

Every sequence in this package is written once, as integer arithmetic on arrays of
unsigned 32-bit words, and runs unchanged on ``numpy.ndarray`` (dtype uint32, for
analysis and tests) and on Dr.Jit ``UInt32`` arrays (inside Mitsuba kernels, where the
same code is traced into the renderer's fused kernel). Both wrap modulo 2^32 on ``+``,
``*`` and ``<<``, so the two forms compute identical words; only the few operations here
need spelling out per backend.

Floats: a word ``x`` becomes ``x * 2^-32`` in float64 (exact) and, in float32, the 24-bit
fraction at or just above it, capped at 1 - 2^-24. Both are below 1 for every word:
rounding ``x * 2^-32`` to float32 instead would give 1.0 for the top 128 words (Mitsuba's
float ``sobol_2`` does). Rounding up rather than truncating keeps a point that sits exactly
on a stratum boundary (words of k/N are rounded up, see radical_inverse and lattice) inside
its stratum in float32 too.
"""

from __future__ import annotations

import numpy as np

U32_MASK = 0xFFFFFFFF


def is_jit(x) -> bool:
    """True for a Dr.Jit array (any backend, Mitsuba's types included), False otherwise."""
    kind = type(x)
    if kind.__module__.startswith("drjit"):
        return True
    if kind.__module__.startswith(("numpy", "builtins")):
        return False
    import drjit as dr
    return isinstance(x, dr.ArrayBase)


def u32(x):
    """numpy uint32 array of ``x``; wider integers are reduced modulo 2^32."""
    a = np.asarray(x)
    if a.dtype == np.uint32:
        return a
    if a.dtype.kind in "iu":
        return (a.astype(np.int64) & U32_MASK).astype(np.uint32)
    if a.dtype == object:  # Python ints beyond 64 bits
        flat = [int(v) & U32_MASK for v in a.ravel()]
        return np.array(flat, dtype=np.uint32).reshape(a.shape)
    raise TypeError(f"expected integer data, got dtype {a.dtype}")




def select(mask, a, b):
    if is_jit(mask) or is_jit(a) or is_jit(b):
        import drjit as dr
        return dr.select(mask, a, b)
    return np.where(mask, a, b).astype(np.uint32, copy=False)


def brev(x):
    """Reverse the 32 bits of each word."""
    if is_jit(x):
        import drjit as dr
        return dr.brev(x)
    x = u32(x)
    x = ((x >> 1) & 0x55555555) | ((x & 0x55555555) << 1)
    x = ((x >> 2) & 0x33333333) | ((x & 0x33333333) << 2)
    x = ((x >> 4) & 0x0F0F0F0F) | ((x & 0x0F0F0F0F) << 4)
    x = ((x >> 8) & 0x00FF00FF) | ((x & 0x00FF00FF) << 8)
    return ((x >> 16) | (x << 16)).astype(np.uint32, copy=False)


def mulhi(a, b):
    """High 32 bits of the 64-bit product of two words."""
    if is_jit(a) or is_jit(b):
        import drjit as dr
        if not is_jit(a):
            a = type(b)(a)
        return dr.mul_hi(a, type(a)(b) if not is_jit(b) else b)
    return ((u32(a).astype(np.uint64) * u32(b).astype(np.uint64)) >> np.uint64(32)).astype(np.uint32)


def gather(table: np.ndarray, index, cache: dict | None = None):
    """``table[index]``: numpy indexing, or ``dr.gather`` from a device copy of the table.

    ``cache`` (a dict owned by the caller) keeps one device copy per Dr.Jit array type, so
    a table is uploaded once, not once per call.
    """
    if not is_jit(index):
        return table[np.asarray(index, dtype=np.int64)]
    import drjit as dr
    kind = type(index)
    key = (kind, table.ctypes.data, table.shape)
    device = None if cache is None else cache.get(key)
    if device is None:
        device = kind(table.astype(np.uint32, copy=False))
        if cache is not None:
            cache[key] = device
    return dr.gather(kind, device, index)


def to_float64(x) -> np.ndarray:
    """Words to float64 in [0, 1), exactly ``x / 2^32`` (numpy only)."""
    return u32(x).astype(np.float64) * (2.0 ** -32)


def to_float32(x):
    """Words to float32 in [0, 1): the 24-bit fraction at or above x / 2^32, capped."""
    if is_jit(x):
        import drjit as dr
        float_type = dr.float32_array_t(type(x))
        one = type(x)(1)
        top = dr.minimum((x >> 8) + dr.select((x & 0xFF) != 0, one, one - 1), 0xFFFFFF)
        return float_type(top) * (2.0 ** -24)
    x = u32(x)
    top = np.minimum((x >> 8) + ((x & 0xFF) != 0), 0xFFFFFF)
    return top.astype(np.float32) * np.float32(2.0 ** -24)
