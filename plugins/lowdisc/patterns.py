"""The two analytic test images of Doi, Yamaguchi and Chiba (1997, section 4) as functions
of film points, in pixel units: x = column (to the right), y = row (downward); pixel
(row j, column i) covers [i, i+1] x [j, j+1] of a W x H image.

- Circular zone plate: f = (1 + cos(k r^2)) / 2, r^2 = (x - W/2)^2 + (y - H/2)^2. The local
  frequency is k r / pi cycles per pixel, so the default k = pi / W reaches 0.5 (Nyquist)
  at r = W/2 and the corners alias.
- Diagonal grid: f = 1 where the perpendicular distance to the nearest line x + y = s m or
  x - y = s m (m integer) is below w/2, else 0. Along u = x + y (or v = x - y) a band is
  |u - s m| < w / sqrt(2).

Each pattern runs unchanged on numpy arrays (computed in float64) and on Dr.Jit Float
arrays (float32, traced into Mitsuba's kernels): the Mitsuba textures and the numpy
analysis evaluate one formula.

Float32 zone plate. k r^2 reaches about 800 rad at W = 512, so forming it directly in
float32 loses ~1e-4 rad, and the cosine's own range reduction adds more. Instead the phase
is kept in turns, c r^2 with c = k / (2 pi), and reduced modulo 1 exactly where it is
large: each coordinate is split into a half-integer offset a from the centre and a
fraction t (x - W/2 = a + t, both exact), so r^2 = sum(a^2) + sum((2a + t) t). The large
part c a^2 is reduced with no rounding error at all (c is carried as c_hi + c_lo with c_hi
a float32; fused multiply-adds recover the rounding errors of a^2, inexact in float32 for
|a| > 2048 at odd sizes, and of c_hi a^2 exactly); only the small part c (2a + t) t, about
the local frequency in size, is rounded. Measured against float64 at the same float32
points (a test checks it): the error of f is below 5e-7 for the default k (2.7e-7 at
W = 512 and 4096, 3.8e-7 at 513 x 511; forming k r^2 directly gives 6e-5 and 5e-4) and
grows with the local frequency (2e-6 at k = 8 pi / W), in proportion to k (W + H): the
bound ``zoneplate_max_k`` derives from it is what the textures accept. The renderer's own
float32 film coordinates (~3e-5 px near x = 512) move the sample points by more than that.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass
from typing import Callable

import numpy as np

from .sequences.arrays import is_jit

TWO_PI = 2.0 * math.pi


# --- parameter checks shared by the patterns, the references and the textures ---

def check_size(name: str, value) -> int:
    """``value`` as an image size: an integer >= 1 (integral floats accepted)."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real) or \
            not math.isfinite(value) or value != int(value) or value < 1:
        raise ValueError(f"{name} must be a positive integer (pixels), got {value!r}")
    return int(value)


def zoneplate_k(width: int, k=None) -> float:
    """The zone plate's chirp rate: ``k`` if given (a finite number > 0), else pi / width."""
    if k is None:
        return math.pi / check_size("width", width)
    if isinstance(k, bool) or not isinstance(k, numbers.Real) or not math.isfinite(k) or k <= 0:
        raise ValueError(f"k must be a finite number > 0 (rad per px^2), or None for "
                         f"pi / width; got {k!r}")
    return float(k)


# The zone plate a renderer's precision can render: the largest k for which (1) the error
# of f made by the pattern's arithmetic stays below ZONEPLATE_MAX_ERROR everywhere on the
# W x H film, and (2) the phase turns by at most ZONEPLATE_MAX_TURN between neighbouring
# film coordinates (the samples' positions are floats: beyond, a pixel's samples land on a
# grid too coarse for the rings and the image aliases onto the float grid, not the pixels).
#
# (1) Error model (patterns module doc), with u the unit roundoff of the arithmetic (2^-24
# float32, 2^-53 float64): the small part c (2a + t) t of each axis, up to c (W + 1) turns,
# is rounded a few times, and the whole phase c r^2 <= c (W^2 + H^2) / 4 carries a
# relative error below 2^-51 (the float64 rate c = k / (2 pi), with 2 pi rounded, and in
# float64 arithmetic the rounding of c_hi a^2 once a^2 c_hi needs over 53 bits); with
# |df| <= pi |d turns|,
#     |df| <= k [2 u (W + H + 2) + 2^-54 (W^2 + H^2)].
# Beyond 2^24 turns (the brief's "~2^24") float32 keeps no fraction of the small part and
# f comes out as a constant-looking pattern: at k = 1e30 every value is 1.0.
# (2) Film coordinates up to D = max(W, H) are spaced by at most 2 u_c D (u_c: the unit
# roundoff of the coordinates) and the phase moves by at most c D turns per pixel there,
# so at most 2 u_c c D^2 turns per spacing: k <= 2 pi ZONEPLATE_MAX_TURN / (2 u_c D^2).
ZONEPLATE_MAX_ERROR = 1e-4
ZONEPLATE_MAX_TURN = 1.0 / 8.0
_UNIT_ROUNDOFF = {"float32": 2.0 ** -24, "float64": 2.0 ** -53}


def zoneplate_max_k(width: int, height: int, arithmetic: str = "float32",
                    coordinates: str | None = None) -> float:
    """The largest zone plate k (rad per px^2) that a ``width`` x ``height`` film renders
    right when the pattern is evaluated in ``arithmetic`` ("float32": JIT variants;
    "float64": numpy, scalar variants) at film coordinates of precision ``coordinates``
    (default: the same). See ZONEPLATE_MAX_ERROR and ZONEPLATE_MAX_TURN."""
    width, height = check_size("width", width), check_size("height", height)
    coordinates = arithmetic if coordinates is None else coordinates
    if arithmetic not in _UNIT_ROUNDOFF or coordinates not in _UNIT_ROUNDOFF:
        raise ValueError(f"arithmetic and coordinates must be one of "
                         f"{', '.join(map(repr, _UNIT_ROUNDOFF))}; got {arithmetic!r}, "
                         f"{coordinates!r}")
    u, uc = _UNIT_ROUNDOFF[arithmetic], _UNIT_ROUNDOFF[coordinates]
    per_k = 2.0 * u * (width + height + 2) + 2.0 ** -54 * (width * width + height * height)
    arithmetic_bound = ZONEPLATE_MAX_ERROR / per_k
    d = max(width, height)
    grid_bound = TWO_PI * ZONEPLATE_MAX_TURN / (2.0 * uc * d * d)
    return min(arithmetic_bound, grid_bound)


def check_zoneplate_k(width: int, height: int, k, arithmetic: str = "float32",
                      coordinates: str | None = None, where: str = "") -> float:
    """The zone plate's k (``zoneplate_k``: pi / width when None), or ValueError when it
    exceeds ``zoneplate_max_k`` for this film and precision (``where`` names the variant
    in the message): beyond it the rings cannot be rendered (at k = 1e30 a float32 kernel
    returned 1.0 everywhere)."""
    k = zoneplate_k(width, k)
    coordinates = arithmetic if coordinates is None else coordinates
    limit = zoneplate_max_k(width, height, arithmetic, coordinates)
    if k > limit:
        raise ValueError(
            f"k must be at most {limit:.4g} rad per px^2 for a {width} x {height} zoneplate"
            f"{where} ({arithmetic} arithmetic, {coordinates} film coordinates): beyond it "
            f"the pattern's error exceeds {ZONEPLATE_MAX_ERROR:g} or its phase turns by more "
            f"than {ZONEPLATE_MAX_TURN:g} between neighbouring film coordinates "
            f"(lowdisc.patterns.zoneplate_max_k); got {k!r}")
    return k


def check_grid(spacing, line_width) -> tuple[float, float]:
    """``(spacing, line_width)`` as floats, with 0 < spacing and 0 < line_width < spacing/sqrt(2).

    At line_width = spacing / sqrt(2) neighbouring lines of one family merge and the grid
    becomes a constant 1; the exact coverage in ``references`` relies on the bands of one
    family being disjoint.
    """
    for name, value in (("spacing", spacing), ("line_width", line_width)):
        if isinstance(value, bool) or not isinstance(value, numbers.Real) or \
                not math.isfinite(value):
            raise ValueError(f"{name} must be a finite number, got {value!r}")
    spacing, line_width = float(spacing), float(line_width)
    if spacing <= 0:
        raise ValueError(f"spacing must be > 0 (pixels), got {spacing!r}")
    limit = spacing / math.sqrt(2.0)
    if not 0 < line_width < limit:
        raise ValueError(f"line_width must satisfy 0 < line_width < spacing/sqrt(2) = {limit:g} "
                         f"(wider lines of one family merge), got {line_width!r}")
    return spacing, line_width


# --- the per-backend operations the two formulas need ---

class _NumpyOps:
    floor = staticmethod(np.floor)
    rint = staticmethod(np.rint)
    cos = staticmethod(np.cos)
    abs = staticmethod(np.abs)

    @staticmethod
    def fma(a, b, c):
        # float64 here: the zone plate's products (a float32 factor times a quarter-integer
        # below 2^29, i.e. sizes below 2^14) are exact, so a * b + c rounds once, like fma;
        # beyond, and elsewhere, one more rounding at 1e-16 relative is immaterial (it is
        # in zoneplate_max_k's error bound).
        return a * b + c

    @staticmethod
    def indicator(mask, like):
        return mask.astype(np.float64)

    @staticmethod
    def coords(x, y):
        return np.asarray(x, dtype=np.float64), np.asarray(y, dtype=np.float64)


class _JitOps:
    def __init__(self):
        import drjit as dr
        self.dr = dr
        self.floor, self.rint, self.cos, self.abs = dr.floor, dr.round, dr.cos, dr.abs
        self.fma = dr.fma

    def indicator(self, mask, like):
        return self.dr.select(mask, type(like)(1.0), type(like)(0.0))

    @staticmethod
    def coords(x, y):
        kind = type(x) if is_jit(x) else type(y)
        return (x if is_jit(x) else kind(x)), (y if is_jit(y) else kind(y))


_JIT_OPS = None


def _ops(x, y):
    global _JIT_OPS
    if is_jit(x) or is_jit(y):
        if _JIT_OPS is None:
            _JIT_OPS = _JitOps()
        return _JIT_OPS
    return _NumpyOps


# --- the patterns ---

def _split_rate(c: float) -> tuple[float, float]:
    """c as c_hi + c_lo with c_hi exactly representable in float32."""
    hi = float(np.float32(c))
    return hi, c - hi


def _square_turns(ops, d, centre: float, c_hi: float, c_lo: float):
    """c (d - centre)^2 in turns, as (large part mod 1, small part, tiny correction).

    d = i + t with i = floor(d), so d - centre = a + t with a = i - centre a half-integer
    and t in [0, 1), both exact; (d - centre)^2 = a^2 + (2a + t) t. The large part is
    c_hi a^2 modulo 1, exactly; the small part c (2a + t) t is the only rounded one.
    """
    i = ops.floor(d)
    t = d - i
    a = i - centre
    big = a * a
    big_err = ops.fma(a, a, -big)            # exact: big + big_err = a^2 (0 while |a| < 2048)
    p = big * c_hi
    p_err = ops.fma(big, c_hi, -p)           # exact: p + p_err = c_hi big
    large = p - ops.rint(p)                  # exact (Sterbenz)
    s = (2.0 * a + t) * t
    small = ops.fma(s, c_lo, s * c_hi)       # c s: c_lo s is as large as c_hi s's rounding
    return large, small, p_err + big * c_lo + big_err * c_hi


def _reduce(turns, ops):
    return turns - ops.rint(turns)


def zoneplate(x, y, width: int, height: int, k: float | None = None):
    """The circular zone plate (1 + cos(k r^2)) / 2 at film points (x, y).

    ``r^2 = (x - width/2)^2 + (y - height/2)^2``; ``k`` defaults to pi / width. Values in
    [0, 1]; same kind of array as the input (numpy float64, or Dr.Jit Float).
    """
    width, height = check_size("width", width), check_size("height", height)
    c_hi, c_lo = _split_rate(zoneplate_k(width, k) / TWO_PI)
    ops = _ops(x, y)
    x, y = ops.coords(x, y)
    large_x, small_x, tiny_x = _square_turns(ops, x, 0.5 * width, c_hi, c_lo)
    large_y, small_y, tiny_y = _square_turns(ops, y, 0.5 * height, c_hi, c_lo)
    # Reduce each sum while it is below 2 in magnitude, so no term is rounded at a
    # magnitude above 1 turn (float32 ulp 1.2e-7 there).
    turns = _reduce(large_x + large_y, ops) + _reduce(small_x + small_y, ops) + (tiny_x + tiny_y)
    return 0.5 + 0.5 * ops.cos(TWO_PI * _reduce(turns, ops))


def _distance_to_multiple(ops, u, spacing: float):
    """|u - spacing m| for the nearest integer m."""
    m = ops.rint(u * (1.0 / spacing))
    return ops.abs(ops.fma(m, -spacing, u))


def diagonal_grid(x, y, spacing: float = 16.0, line_width: float = 0.5):
    """The diagonal grid at film points (x, y): 1 within line_width/2 of a line
    x + y = spacing m or x - y = spacing m, else 0 (numpy float64 or Dr.Jit Float)."""
    spacing, line_width = check_grid(spacing, line_width)
    half = line_width / math.sqrt(2.0)       # band half-width measured along u = x +- y
    ops = _ops(x, y)
    x, y = ops.coords(x, y)
    on_line = (_distance_to_multiple(ops, x + y, spacing) < half) | \
        (_distance_to_multiple(ops, x - y, spacing) < half)
    return ops.indicator(on_line, x)


# --- the registry: one record per pattern ---
#
# Everything that lists or branches on pattern names (the study's specs and jobs, the
# command line's --scenes, progressive rendering, the report, the tests) reads this
# registry, so a new pattern is one ``register(Pattern(...))``: an image function and its
# exact pixel averages. Without its own texture and scene file it renders through the
# generic ``lowdisc_pattern`` texture (lowdisc.mitsuba_plugins.textures), which looks the pattern
# up here by name, in ``scenes/pattern.xml``.

GENERIC_TEXTURE = "lowdisc_pattern"
GENERIC_SCENE = "pattern"


@dataclass(frozen=True)
class Pattern:
    """One analytic test pattern.

    ``image(x, y, width, height)``: the pattern at film points (pixel units, numpy float64
    or Dr.Jit Float, as ``zoneplate``), values in [0, 1]. ``reference(width, height)``:
    its exact pixel averages, float64 [row, column]. ``texture``: the Mitsuba texture type
    that renders it; ``scene``: its scene in scenes/ (without .xml), which takes
    ``$sampler``, ``$spp``, ``$width``, ``$height`` (and ``$pattern`` for the generic one).
    """
    name: str
    image: Callable
    reference: Callable
    texture: str = GENERIC_TEXTURE
    scene: str = GENERIC_SCENE

    @property
    def scene_params(self) -> dict:
        """The scene's XML parameters beyond sampler, spp and size."""
        return {"pattern": self.name} if self.scene == GENERIC_SCENE else {}

    def load(self, sampler: str, spp: int, size: int, sampler_props: dict | None = None):
        """This pattern's scene at ``size`` x ``size`` pixels (``mitsuba.scenes.load_scene``)."""
        from .mitsuba_plugins.scenes import load_scene
        return load_scene(self.scene, sampler=sampler, spp=spp, sampler_props=sampler_props,
                          width=size, height=size, **self.scene_params)


_REGISTRY: dict[str, Pattern] = {}


def register(pattern: Pattern, replace: bool = False) -> Pattern:
    """Add ``pattern`` to the registry (``replace``: allow overwriting a name)."""
    if not isinstance(pattern, Pattern):
        raise TypeError(f"register() takes a Pattern, got {type(pattern).__name__}")
    if pattern.name in _REGISTRY and not replace:
        raise ValueError(f"pattern {pattern.name!r} is already registered")
    _REGISTRY[pattern.name] = pattern
    return pattern


def unregister(name: str) -> None:
    """Remove pattern ``name`` (tests register toy patterns for one test)."""
    _REGISTRY.pop(name, None)


def names() -> tuple[str, ...]:
    """The registered patterns' names, in registration order."""
    return tuple(_REGISTRY)


def get(name: str) -> Pattern:
    if name not in _REGISTRY:
        raise ValueError(f"unknown pattern {name!r}; choose from {', '.join(_REGISTRY)}")
    return _REGISTRY[name]


def _zoneplate_image(x, y, width, height):
    return zoneplate(x, y, width, height)


def _zoneplate_reference(width, height):
    from . import references        # references import this module's checks
    return references.zoneplate(width, height)


def _grid_image(x, y, width, height):
    return diagonal_grid(x, y)


def _grid_reference(width, height):
    from . import references
    return references.diagonal_grid(width, height)


# The paper's two, with their own textures (they take parameters: k; spacing, line_width)
# and scene files; in the study at their defaults.
register(Pattern("zoneplate", _zoneplate_image, _zoneplate_reference, texture="zoneplate",
                 scene="zoneplate"))
register(Pattern("diagonal_grid", _grid_image, _grid_reference, texture="diagonal_grid",
                 scene="diagonal_grid"))
