"""Float and 3-vector operations that numpy and Dr.Jit spell differently.

The sampling code in this package is written once on *component-first* vectors and runs
unchanged on both backends: a numpy vector is a float64 array of shape (3, *batch) (so
``v * s`` broadcasts a batch of scalars without reshaping, and ``v[0]`` is the x component
of every lane), a Dr.Jit vector is an ``Array3f``-like array (``mi.Vector3f`` included)
whose ``v[0]`` is a ``Float``. Public functions take numpy data with the vector on the last
axis, (..., 3), and convert at the boundary with ``broadcast_inputs`` / ``batch_last``.

``difference_of_products`` evaluates ``a*b - c*d`` with Kahan's fused-multiply-add trick
(error within 1.5 ulp even under cancellation; Jeannerod, Louvet and Muller 2013) in
Dr.Jit and with Dekker's exact products in numpy float64; ``cross`` is built on it, and
``unit_difference_and_sum`` on that.
"""

from __future__ import annotations

import sys

import numpy as np

from lowdisc.sequences import arrays


is_jit = arrays.is_jit   # Dr.Jit arrays, Mitsuba's vector types included


def any_jit(*xs) -> bool:
    return any(is_jit(x) for x in xs)


def is_double(x) -> bool:
    """True when ``x`` (a float array or vector) computes in 64-bit floats."""
    if is_jit(x):
        import drjit as dr
        return dr.type_v(x) == dr.VarType.Float64
    return np.asarray(x).dtype in (np.float64, np.longdouble)


# ---------------------------------------------------------------------------------------
# numpy boundary: (..., k) arrays in, component-first arrays out, and back

def broadcast_inputs(**named):
    """Validate and broadcast numpy inputs given as ``name=(array, k)``.

    Each array must have last axis ``k`` (3 for vectors, 2 for sample pairs). Returns the
    common batch shape and a dict of component-first arrays of shape (k, *batch), float64,
    or long double if any input is long double (a higher-precision reference for
    measuring the float64 form). Raises ValueError naming the offending parameter.
    """
    wide = any(np.asarray(v).dtype == np.longdouble for v, _ in named.values())
    dtype = np.longdouble if wide else np.float64
    arrays_ = {}
    for name, (value, k) in named.items():
        a = np.asarray(value, dtype=dtype)
        if a.ndim == 0 or a.shape[-1] != k:
            raise ValueError(f"{name} must have shape (..., {k}), got shape {a.shape}")
        arrays_[name] = a
    try:
        batch = np.broadcast_shapes(*(a.shape[:-1] for a in arrays_.values()))
    except ValueError as err:
        shapes = ", ".join(f"{n}: {a.shape}" for n, a in arrays_.items())
        raise ValueError(f"input batch shapes do not broadcast ({shapes})") from err
    out = {name: np.moveaxis(np.broadcast_to(a, batch + a.shape[-1:]), -1, 0)
           for name, a in arrays_.items()}
    return batch, out


def batch_last(v):
    """A component-first numpy vector (k, *batch) as (*batch, k); Dr.Jit passes through."""
    if is_jit(v):
        return v
    return np.moveaxis(np.asarray(v), 0, -1)


# ---------------------------------------------------------------------------------------
# construction

def vec3(x, y, z, kind=None):
    """A vector from three components; ``kind`` is a vector of the wanted Dr.Jit type."""
    if kind is not None and is_jit(kind):
        return type(kind)(x, y, z)
    if any_jit(x, y, z):
        ref = next(v for v in (x, y, z) if is_jit(v))
        return _backend_module(ref).Array3f64(x, y, z) if is_double(ref) \
            else _backend_module(ref).Array3f(x, y, z)
    return np.stack(np.broadcast_arrays(x, y, z))


def vec2_last(x, y):
    """A pair as numpy (..., 2) or the backend's ``Array2f``."""
    if any_jit(x, y):
        ref = x if is_jit(x) else y
        mod = _backend_module(ref)
        return (mod.Array2f64 if is_double(ref) else mod.Array2f)(x, y)
    return np.stack(np.broadcast_arrays(x, y), axis=-1)


def _backend_module(scalar):
    return sys.modules[type(scalar).__module__]


# ---------------------------------------------------------------------------------------
# float operations

def sqrt(x):
    if is_jit(x):
        import drjit as dr
        return dr.sqrt(x)
    return np.sqrt(x)


def safe_sqrt(x):
    """sqrt(max(x, 0)): rounding can push a mathematically non-negative value below 0."""
    if is_jit(x):
        import drjit as dr
        return dr.safe_sqrt(x)
    return np.sqrt(np.maximum(x, 0.0))


def atan2(y, x):
    if any_jit(y, x):
        import drjit as dr
        return dr.atan2(y, x)
    return np.arctan2(y, x)


def sincos(x):
    if is_jit(x):
        import drjit as dr
        return dr.sincos(x)
    return np.sin(x), np.cos(x)


def abs_(x):
    if is_jit(x):
        import drjit as dr
        return dr.abs(x)
    return np.abs(x)


def minimum(a, b):
    if any_jit(a, b):
        import drjit as dr
        return dr.minimum(a, b)
    return np.minimum(a, b)


def maximum(a, b):
    if any_jit(a, b):
        import drjit as dr
        return dr.maximum(a, b)
    return np.maximum(a, b)


def clamp(x, lo, hi):
    return minimum(maximum(x, lo), hi)


def select(mask, a, b):
    """Per-lane ``a if mask else b``; for numpy vectors the mask broadcasts over (3, ...)."""
    if any_jit(mask, a, b):
        import drjit as dr
        return dr.select(mask, a, b)
    return np.where(mask, a, b)


def difference_of_products(a, b, c, d):
    """a*b - c*d without catastrophic cancellation.

    Dr.Jit: Kahan's algorithm with fused multiply-adds. numpy has no fma; for float64 (and
    x87 long double) the exact products come from Dekker's splitting (TwoProduct), and
    their leading parts cancel exactly (Sterbenz) when the difference is small. Other
    dtypes: plain.
    """
    if any_jit(a, b, c, d):
        import drjit as dr
        cd = c * d
        err = dr.fma(-c, d, cd)          # exact rounding error of c*d
        return dr.fma(a, b, -cd) + err
    dtype = np.result_type(a, b, c, d)
    if dtype in _SPLIT:
        split = _SPLIT[dtype]
        p1, e1 = _two_product(a, b, split)
        p2, e2 = _two_product(c, d, split)
        return (p1 - p2) + (e1 - e2)
    return a * b - c * d


# 2^s + 1 with s = ceil(mantissa bits / 2) splits a float into two halves whose products
# are exact; float64 (53 bits) and x87 long double (64 bits, the measurement reference).
_SPLIT = {np.dtype(np.float64): np.float64(2.0 ** 27 + 1)}
if np.finfo(np.longdouble).nmant == 63:
    _SPLIT[np.dtype(np.longdouble)] = np.longdouble(2.0 ** 32 + 1)


def _two_product(a, b, split):
    """p, e with p + e = a*b exactly (Dekker 1971)."""
    p = a * b
    t = split * a
    ah = t - (t - a)
    al = a - ah
    t = split * b
    bh = t - (t - b)
    bl = b - bh
    return p, ((ah * bh - p) + ah * bl + al * bh) + al * bl


def smallest_normal(x) -> float:
    """The smallest positive normal float of the precision ``x`` computes in."""
    return float(np.finfo(np.float64 if is_double(x) else np.float32).tiny)


# ---------------------------------------------------------------------------------------
# vectors (component-first)

def dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def squared_norm(a):
    return dot(a, a)


def cross(a, b):
    kind = a if is_jit(a) else (b if is_jit(b) else None)
    return vec3(difference_of_products(a[1], b[2], a[2], b[1]),
                difference_of_products(a[2], b[0], a[0], b[2]),
                difference_of_products(a[0], b[1], a[1], b[0]), kind)


def normalize(v):
    """(v / |v|, |v|); a zero vector gives (0, 0) instead of NaN."""
    length = sqrt(squared_norm(v))
    safe = select(length > 0, length, 1.0)
    return v * (1.0 / safe), length


def false_like(x):
    """An all-False mask with the kind and shape of ``x``."""
    if is_jit(x):
        import drjit as dr
        return dr.zeros(dr.mask_t(x), dr.width(x))
    return np.zeros(np.shape(x), dtype=bool)


def unit_difference_and_sum(A, B, la, lb, a, b):
    """(b - a, b + a) for a = A/|A|, b = B/|B| (la, lb the lengths), each to a few ulps
    of its own length, for nearly parallel and nearly opposite directions alike.

    Subtracting (adding) normalised vectors loses everything for nearby (opposite)
    directions. Instead split b = (a.b) a + b_perp: with c = (B x A) / (|A||B|), exact to
    rounding for exact input floats, b_perp = a x c (a product of perpendicular vectors)
    and 1 -+ a.b = |c|^2 / (1 +- a.b) where 1 -+ a.b would cancel (Lagrange's identity).
    Then b - a = b_perp - (1 - a.b) a and b + a = b_perp + (1 + a.b) a.
    """
    prod = la * lb
    c = cross(B, A) * (1.0 / select(prod > 0, prod, 1.0))
    perp = cross(a, c)
    ab = dot(a, b)
    q = squared_norm(c)
    one_minus = select(ab > 0, q / (1.0 + maximum(ab, 0.0)), 1.0 - ab)
    one_plus = select(ab < 0, q / (1.0 - minimum(ab, 0.0)), 1.0 + ab)
    return perp - a * one_minus, perp + a * one_plus
