"""Solid-angle sampling of spherical triangles: Arvo's map, made robust, and its inverse.

Arvo (SIGGRAPH 1995, "Stratified sampling of spherical triangles") maps u in [0,1)^2 to
the spherical triangle abc uniformly in solid angle: u0 picks the point c' on arc ac for
which the sub-triangle abc' has area u0 * Omega, u1 picks a point on arc bc' uniformly in
1 - cos(angle from b). So u1 = 0 maps to b, u0 = 0 to arc ab and u0 = 1 to arc bc. The map
is area preserving, so strata of u become regions of equal solid angle.

Inputs are vertex positions relative to the shading point (p_i - x), not necessarily
unit: that is what a renderer has, and the raw differences make the geometry more exact.

How it stays accurate (everything below is our own formulation, derived for this module):

- Solid angle by Van Oosterom and Strackee (1983): tan(Omega/2) = |a.(b x c)| /
  (1 + a.b + b.c + c.a), with atan2. The denominator and one form of the triple product
  are built from differences b - a and sums b + a of unit vectors that keep relative
  precision (``vector_math.unit_difference_and_sum``), the other form of the triple from
  the raw edges; the better conditioned one is used. So Omega keeps its relative
  precision for tiny, distant, thin and near-the-plane triangles, where the usual angle
  sum alpha + beta + gamma - pi cancels (absolute error ~eps, relative eps / Omega).
- Arvo's first step in closed form without angles: writing c' = a cos t + e sin t (e the
  unit vector along arc ac, perpendicular to a), Van Oosterom-Strackee for abc' gives
  tan(t/2) = (1 + a.b) sin(A'/2) / (T cos(A'/2) - (b.e) sin(A'/2)), with A' = u0 * Omega
  and T = |a.(b x e)|; c' - a then follows from the half angle with no cancellation.
- The second step uses 1 - cos and 1 + cos of the arc from b, each from a chord length.
- Every sqrt argument is clamped, every division guarded: no NaN or Inf for any input.

pdf = 1 / Omega; a pdf of 0 marks a lane that cannot be sampled (Omega = 0: a degenerate
triangle, a vertex at the shading point, or the shading point in the triangle's plane).

Where float rounding makes the map untrustworthy (tiny and near-hemispherical triangles),
``sample_triangle`` falls back to area sampling: see ``MIN_SOLID_ANGLE_F32`` and the rule
in ``solid_angle_trusted``. The thresholds are measured by
``experiments/measure_spherical_thresholds.py``.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from . import vector_math as vm

# Trusted solid-angle range, measured by experiments/measure_spherical_thresholds.py. In
# it, for triangles of aspect ratio up to 20 at any distance and with the shading point at
# any height above the interior, the float32 (Dr.Jit) form gives a solid angle within 1e-4
# (relative) of the float64 value for the same floats, directions within 1e-3 of the
# triangle's angular size of its edges, and samples within 1e-3 in u (99.9th percentile)
# of where the exact map puts them. Below MIN the float32 direction itself (~6e-8 rad)
# is too coarse for the triangle; above MAX (near 2 pi) Arvo's first step turns so steep
# that float32 cannot place c' finely enough.
MIN_SOLID_ANGLE_F32 = 5e-7
MAX_SOLID_ANGLE_F32 = 2.0 * math.pi - 5e-4
# The same criteria for the float64 (numpy) form, against a long-double reference.
MIN_SOLID_ANGLE_F64 = 1e-24
MAX_SOLID_ANGLE_F64 = 2.0 * math.pi - 1e-12

STRATEGIES = ("solid_angle", "area")
_TINY = 1e-30      # guards divisions by quantities that are 0 only in degenerate lanes


# ---------------------------------------------------------------------------------------
# shared geometry

def _smaller(u, v):
    """The shorter of two vectors, lane by lane (the one with more relative precision)."""
    return vm.select(vm.squared_norm(u) <= vm.squared_norm(v), u, v)


def unit_solid_angle(a, b, c, s_ab, s_ac, s_bc, triple):
    """Van Oosterom-Strackee solid angle of unit vectors a, b, c, given accurate pieces.

    ``s_xy`` are the sums x + y (from ``vm.unit_difference_and_sum``), ``triple`` is
    |a.(b x c)|. The denominator 1 + a.b + b.c + c.a equals (1 + x.y) + z.(x + y) for any
    labelling, and 1 + x.y = |x + y|^2 / 2; the pair with the shortest sum is the one whose
    1 + x.y would otherwise cancel (a shading point next to that edge, at small height).
    Shared with the rectangle sampler, whose slabs are two such triangles.
    """
    q_ab, q_ac, q_bc = vm.squared_norm(s_ab), vm.squared_norm(s_ac), vm.squared_norm(s_bc)
    den_ab = 0.5 * q_ab + vm.dot(c, s_ab)
    den_ac = 0.5 * q_ac + vm.dot(b, s_ac)
    den_bc = 0.5 * q_bc + vm.dot(a, s_bc)
    den = vm.select((q_ab <= q_ac) & (q_ab <= q_bc), den_ab,
                    vm.select(q_ac <= q_bc, den_ac, den_bc))
    return 2.0 * vm.atan2(triple, den)


class _Triangle(NamedTuple):
    a: object
    b: object
    d_ab: object        # b - a
    s_ab: object        # b + a
    valid: object       # all vertices away from the shading point, Omega > 0
    omega: object
    e: object           # unit tangent of arc ac at a
    tangent_triple: object   # |a . (b x e)|
    one_plus_ab: object
    b_dot_e: object
    half_ac: tuple      # (cos, sin) of half the arc ac, up to a common factor


def _triangle(A, B, C) -> _Triangle:
    a, la = vm.normalize(A)
    b, lb = vm.normalize(B)
    c, lc = vm.normalize(C)
    d_ab, s_ab = vm.unit_difference_and_sum(A, B, la, lb, a, b)
    d_ac, s_ac = vm.unit_difference_and_sum(A, C, la, lc, a, c)
    _, s_bc = vm.unit_difference_and_sum(B, C, lb, lc, b, c)

    # |a.(b x c)| two ways, taking the better conditioned: from unit vectors,
    # a.((b -+ a) x (c -+ a)) for any signs (the shorter factors are exact-er; good for a
    # shading point near the plane), or from the raw edges, a.((B - A) x (C - A)) / |B||C|,
    # whose edges are exact floats for small triangles (good for thin ones). Each one's
    # relative error is about eps times its condition number kappa.
    x, y = _smaller(d_ab, s_ab), _smaller(d_ac, s_ac)
    unit = vm.abs_(vm.dot(a, vm.cross(x, y)))
    kappa_unit = vm.sqrt(vm.squared_norm(x) * vm.squared_norm(y)) / vm.maximum(unit, _TINY)
    normal = vm.cross(B - A, C - A)
    a_dot_n = vm.abs_(vm.dot(a, normal))
    kappa_raw = vm.sqrt(vm.squared_norm(normal)) / vm.maximum(a_dot_n, _TINY)
    lbc = lb * lc
    raw = a_dot_n / vm.select(lbc > 0, lbc, 1.0)
    triple = vm.select(kappa_raw < kappa_unit, raw, unit)
    valid = (la > 0) & (lb > 0) & (lc > 0) & (triple > 0)
    omega = vm.select(valid, unit_solid_angle(a, b, c, s_ab, s_ac, s_bc, triple), 0.0)
    valid = valid & (omega > 0)

    # e: c - (c.a) a = (c - a) + (1 - c.a) a = (c + a) - (1 + c.a) a; take the exact-er.
    q_dac = vm.squared_norm(d_ac)
    q_ab, q_ac = vm.squared_norm(s_ab), vm.squared_norm(s_ac)
    c_perp = vm.select(q_dac <= q_ac, d_ac + a * (0.5 * q_dac), s_ac - a * (0.5 * q_ac))
    e, sin_ac = vm.normalize(c_perp)
    tangent_triple = triple / vm.select(sin_ac > 0, sin_ac, 1.0)
    # b.e = (b - a).e = (b + a).e since a.e = 0
    b_dot_e = vm.dot(_smaller(d_ab, s_ab), e)
    return _Triangle(a, b, d_ab, s_ab, valid, omega, e, tangent_triple, 0.5 * q_ab,
                     b_dot_e, (vm.sqrt(q_ac), vm.sqrt(q_dac)))


def _point_on_ac(tri: _Triangle, x, y):
    """c' - a for the point c' on arc ac with tan(t/2) = y / x, clamped to the arc."""
    xc, yc = tri.half_ac
    beyond = y * xc > yc * x          # t/2 past the half arc (also catches x < 0)
    x = vm.select(beyond, xc, x)
    y = vm.select(beyond, yc, y)
    n2 = x * x + y * y
    k = 2.0 / vm.select(n2 > 0, n2, 1.0)    # n2 == 0 only for degenerate lanes: t = 0
    return tri.a * (-k * y * y) + tri.e * (k * x * y)   # (cos t - 1) a + (sin t) e


def _as_kernel_or_components(a, b, c, pair, pair_name):
    """numpy inputs broadcast to component-first float64; Dr.Jit inputs pass through."""
    if vm.any_jit(a, b, c, pair):
        return None, a, b, c, pair
    batch, comp = vm.broadcast_inputs(a=(a, 3), b=(b, 3), c=(c, 3),
                                      **{pair_name: (pair, 3 if pair_name == "direction" else 2)})
    return batch, comp["a"], comp["b"], comp["c"], comp[pair_name]


# ---------------------------------------------------------------------------------------
# public API

def spherical_triangle_solid_angle(a, b, c):
    """Solid angle (sr) of the triangle with vertices a, b, c relative to the shading point.

    numpy: arrays of shape (..., 3), broadcast together, result (...), float64. Dr.Jit:
    ``Array3f``-like vectors, result ``Float``. 0 where a vertex is at the shading point,
    the triangle is degenerate, or the shading point lies in its plane.
    """
    if not vm.any_jit(a, b, c):
        _, comp = vm.broadcast_inputs(a=(a, 3), b=(b, 3), c=(c, 3))
        a, b, c = comp["a"], comp["b"], comp["c"]
    return _triangle(a, b, c).omega


def _sample(tri: _Triangle, u):
    """Arvo's map on prepared geometry (component-first vectors): (direction, pdf)."""
    u0, u1 = u[0], u[1]
    # Step 1: c' on arc ac with area(a, b, c') = u0 * Omega (closed form, see module doc).
    sin_h, cos_h = vm.sincos(0.5 * u0 * tri.omega)
    cp_a = _point_on_ac(tri, tri.tangent_triple * cos_h - tri.b_dot_e * sin_h,
                        tri.one_plus_ab * sin_h)
    d_cb = cp_a - tri.d_ab           # c' - b
    s_cb = cp_a + tri.s_ab           # c' + b
    one_minus = 0.5 * vm.squared_norm(d_cb)   # 1 - b.c'
    one_plus = 0.5 * vm.squared_norm(s_cb)    # 1 + b.c'

    # Step 2: 1 - cos(theta) = u1 (1 - b.c'), theta measured from b along arc bc'.
    z = u1 * one_minus
    sin_theta = vm.safe_sqrt(z * (one_plus + (1.0 - u1) * one_minus))
    tangent, _ = vm.normalize(vm.select(one_minus <= one_plus, d_cb + tri.b * one_minus,
                                        s_cb - tri.b * one_plus))
    direction, _ = vm.normalize(tri.b * (1.0 - z) + tangent * sin_theta)
    pdf = vm.select(tri.valid, 1.0 / vm.select(tri.valid, tri.omega, 1.0), 0.0)
    return direction, pdf


def sample_spherical_triangle(a, b, c, u):
    """Arvo's map: (direction, pdf) for u in [0,1)^2 over the triangle a, b, c.

    a, b, c are vertex positions relative to the shading point (any length); numpy
    (..., 3) and u (..., 2) broadcast together (one triangle against many samples, or one
    triangle per sample), giving direction (..., 3) unit vectors and pdf (...) = 1/Omega.
    Dr.Jit: ``Array3f``-like a, b, c and a ``Point2f``-like u, traced without evaluation.
    pdf is 0 (and the direction some finite unit vector or 0) where Omega = 0.
    """
    batch, a, b, c, u = _as_kernel_or_components(a, b, c, u, "u")
    direction, pdf = _sample(_triangle(a, b, c), u)
    if batch is None:
        return direction, pdf
    return vm.batch_last(direction), np.asarray(pdf)


def invert_spherical_triangle(a, b, c, direction):
    """The u in [0,1]^2 that ``sample_spherical_triangle`` maps to ``direction``.

    Same conventions as the forward map; ``direction`` need not be unit. Directions outside
    the triangle give the u of a nearby boundary point (clamped), never NaN. Near u1 = 0 the
    map squeezes every u0 into the vertex b, so u0 is ill-conditioned there (in float64 the
    round-trip error grows like 1e-16 / sqrt(u1)).
    """
    batch, a, b, c, direction = _as_kernel_or_components(a, b, c, direction, "direction")
    tri = _triangle(a, b, c)
    w, _ = vm.normalize(direction)
    d_wb = w - tri.b
    s_wb = w + tri.b
    normal = vm.cross(tri.b, _smaller(d_wb, s_wb))       # normal of the great circle bw
    # c' = a cos t + e sin t lies on that circle: (cos t, sin t) ~ (e.n, -a.n), sin t >= 0.
    # a.n = -(b - a).n = (b + a).n because b.n = 0.
    use_diff = vm.squared_norm(tri.d_ab) <= vm.squared_norm(tri.s_ab)
    a_dot_n = vm.select(use_diff, -vm.dot(tri.d_ab, normal), vm.dot(tri.s_ab, normal))
    p = vm.dot(tri.e, normal)
    q = -a_dot_n
    r = vm.sqrt(p * p + q * q)
    # Two antipodal candidates +-c'; pick by geometry: t in [0, pi], then, if that lies
    # past c by more than its antipode lies before a, the antipode. That is ambiguous only
    # when arc ac is nearly a half circle; then take the candidate ahead of w as seen from
    # b, a test that is ambiguous only when c' is nearly antipodal to b.
    back = (q < 0) | ((q == 0) & (p < 0))
    p_up = vm.select(back, -p, p)
    back = back ^ (p_up < -r * (0.5 * tri.half_ac[1]))      # half_ac[1] = 2 sin(t_c / 2)
    ahead = vm.select(vm.squared_norm(d_wb) <= vm.squared_norm(s_wb),
                      d_wb + tri.b * (0.5 * vm.squared_norm(d_wb)),
                      s_wb - tri.b * (0.5 * vm.squared_norm(s_wb)))   # w - (w.b) b
    g = vm.dot(tri.a, ahead) * p + vm.dot(tri.e, ahead) * q
    clear = vm.abs_(g) > 1e-2 * r * vm.sqrt(vm.squared_norm(ahead))
    near_half_circle = tri.half_ac[0] < 1e-2 * tri.half_ac[1]
    flip = vm.select(near_half_circle & clear, g < 0, back)
    p = vm.select(flip, -p, p)
    q = vm.select(flip, -q, q)
    # half angle (cos t/2, sin t/2) ~ (r + p, q) ~ (|q|, sign(q) (r - p)), each free of
    # cancellation on its own side of |t| = pi/2; t < 0 (just past arc ab) clamps to a
    x = vm.select(p >= 0, r + p, vm.abs_(q))
    y = vm.select(p >= 0, q, vm.select(q >= 0, r - p, p - r))
    y = vm.maximum(y, 0.0)
    xc, yc = tri.half_ac
    beyond = y * xc > yc * x
    x = vm.select(beyond, xc, x)
    y = vm.select(beyond, yc, y)

    half_area = vm.atan2(tri.tangent_triple * y, tri.one_plus_ab * x + tri.b_dot_e * y)
    u0 = vm.select(tri.valid, 2.0 * half_area / vm.select(tri.valid, tri.omega, 1.0), 0.0)
    cp_a = _point_on_ac(tri, x, y)
    one_minus = 0.5 * vm.squared_norm(cp_a - tri.d_ab)
    u1 = vm.select(one_minus > 0,
                   0.5 * vm.squared_norm(d_wb) / vm.select(one_minus > 0, one_minus, 1.0), 0.0)
    u0 = vm.clamp(u0, 0.0, 1.0)
    u1 = vm.clamp(u1, 0.0, 1.0)
    return vm.vec2_last(u0, u1)


# ---------------------------------------------------------------------------------------
# area sampling and the fallback rule

def solid_angle_trusted(omega, double: bool):
    """Per-lane mask: may solid-angle sampling be used for a triangle of solid angle omega?

    The rule: only inside [MIN_SOLID_ANGLE, MAX_SOLID_ANGLE] of the precision computed in
    (float32 in Dr.Jit kernels, float64 in numpy). Outside it the caller samples by area,
    which is unbiased at any size; the choice depends only on the geometry, never on u.
    """
    lo, hi = ((MIN_SOLID_ANGLE_F64, MAX_SOLID_ANGLE_F64) if double
              else (MIN_SOLID_ANGLE_F32, MAX_SOLID_ANGLE_F32))
    return (omega >= lo) & (omega <= hi)


def _area_sample(p0, e1, e2, x, u):
    """Uniform point p0 + s((1 - u1) e1 + u1 e2), s = sqrt(u0), seen from x."""
    s = vm.sqrt(u[0])
    offset = (p0 - x) + e1 * (s * (1.0 - u[1])) + e2 * (s * u[1])
    direction, distance = vm.normalize(offset)
    normal2 = vm.cross(e1, e2)                          # twice the area times the normal
    proj = vm.abs_(vm.dot(normal2, direction))          # 2 area |cos theta_light|
    pdf = vm.select((proj > 0) & (distance > 0),
                    2.0 * distance * distance / vm.select(proj > 0, proj, 1.0), 0.0)
    return direction, pdf, distance


def _world_inputs(p0, p1, p2, shading_point, u):
    if vm.any_jit(p0, p1, p2, shading_point, u):
        return None, p0, p1, p2, shading_point, u
    batch, comp = vm.broadcast_inputs(p0=(p0, 3), p1=(p1, 3), p2=(p2, 3),
                                      shading_point=(shading_point, 3), u=(u, 2))
    return batch, comp["p0"], comp["p1"], comp["p2"], comp["shading_point"], comp["u"]


def sample_triangle_area(p0, p1, p2, shading_point, u):
    """Area sampling of triangle p0 p1 p2 seen from ``shading_point``.

    Returns (direction, pdf, distance): the unit direction to a uniformly distributed point
    of the triangle, its density in solid angle, dist^2 / (area |cos theta_light|), and the
    distance to it. pdf is 0 where the triangle has no area or is seen edge-on.
    """
    batch, p0, p1, p2, x, u = _world_inputs(p0, p1, p2, shading_point, u)
    direction, pdf, distance = _area_sample(p0, p1 - p0, p2 - p0, x, u)
    if batch is None:
        return direction, pdf, distance
    return vm.batch_last(direction), np.asarray(pdf), np.asarray(distance)


def sample_triangle(p0, p1, p2, shading_point, u, strategy: str = "solid_angle"):
    """Sample a direction to triangle p0 p1 p2 from ``shading_point``, robustly.

    ``strategy="solid_angle"`` uses Arvo's map where ``solid_angle_trusted`` says it is
    accurate and area sampling elsewhere (per lane); ``"area"`` always samples by area.
    Returns (direction, pdf, distance, used_solid_angle): pdf in solid angle (0 marks a
    lane with nothing to sample), distance along the direction to the triangle's plane.
    Both branches are finite for every input, so the per-lane select never yields NaN.
    """
    if strategy not in STRATEGIES:
        raise ValueError(f"strategy must be one of {', '.join(map(repr, STRATEGIES))}, "
                         f"got {strategy!r}")
    batch, p0, p1, p2, x, u = _world_inputs(p0, p1, p2, shading_point, u)
    e1, e2 = p1 - p0, p2 - p0
    direction, pdf, distance = _area_sample(p0, e1, e2, x, u)
    if strategy == "solid_angle":
        A = p0 - x
        tri = _triangle(A, p1 - x, p2 - x)
        used = tri.valid & solid_angle_trusted(tri.omega, vm.is_double(tri.omega))
        sa_dir, sa_pdf = _sample(tri, u)
        normal2 = vm.cross(e1, e2)
        along = vm.dot(normal2, sa_dir)
        sa_dist = vm.select(along != 0, vm.dot(normal2, A) / vm.select(along != 0, along, 1.0), 0.0)
        direction = vm.select(used, sa_dir, direction)
        pdf = vm.select(used, sa_pdf, pdf)
        distance = vm.select(used, vm.abs_(sa_dist), distance)
    else:
        used = vm.false_like(pdf)
    if batch is None:
        return direction, pdf, distance, used
    return (vm.batch_last(direction), np.asarray(pdf), np.asarray(distance),
            np.asarray(used))
