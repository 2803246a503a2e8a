"""Solid-angle sampling of rectangles: the Urena-Fajardo-King map, made robust, its inverse.

Urena, Fajardo and King (EGSR 2013, "An area-preserving parametrization for spherical
rectangles") sample the rectangle corner + s ex + t ey (s, t in [0,1], ex perpendicular
to ey) seen from a shading point, uniformly in solid angle. In the rectangle's frame
(x along ex, y along ey, the rectangle in the plane z = -h): u0 picks the x for which the
slab [x0, x] x [y0, y1] holds u0 * Omega of the solid angle; u1 then picks y on that
vertical line uniformly in y / sqrt(x^2 + y^2 + h^2), the sine of its elevation.

The paper gets x from the slab's angle sum minus 2 pi, which cancels for small or distant
rectangles, and from sin(psi) = x / sqrt(x^2 + h^2), which rounds to 1 when the shading
point is close to the rectangle's plane. We solve the same equation in another form
(derived for this module). With L and R the solid angles of the infinite strips
(-inf, x] x [y0, y1] and [x, inf) x [y0, y1], and eta_i = atan(y_i / h):

    x = h sin((L - R)/2) / (2 sqrt(sin(L/2) sin(R/2) cos(eta_0 + L/2) cos(eta_0 + R/2))),

where L = L(x0) + u0 Omega and R = R(x1) + (1 - u0) Omega are sums of positive terms, the
strip solid angles come from Van Oosterom-Strackee on the triangle (+-x axis, two corners)
with Lagrange's identity where its denominator would cancel, and every factor is the sine
of the smaller of two angles that sum to pi (each a sum of accurate positive terms). One
Newton step on x against the slab solid angle, then one on y against the exact difference
of elevation sines, polish what the closed forms lose for slabs narrow next to their
distance. Slab solid angles, Omega included, are two Van Oosterom-Strackee triangles with
the exact triple product h lx ly and the cancellation-free denominator of
``spherical_triangle.unit_solid_angle``. The second step forms 1 -+ y/r as d^2/(r (r +- y)).

The edges must be perpendicular: a relative deviation delta (|ex.ey| / |ex||ey|) displaces
the samples by about delta |corner - x| (numpy inputs beyond 1e-5 raise ValueError).

Inputs are world-space: rectangle corner, edges ex, ey and the shading point. pdf = 1/Omega;
pdf 0 marks a lane with nothing to sample (zero-size rectangle, or the shading point in its
plane). ``sample_rectangle`` falls back to area sampling outside the measured trusted range
(``MIN_SOLID_ANGLE_F32`` ...; experiments/measure_spherical_thresholds.py).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from . import vector_math as vm
from .spherical_triangle import unit_solid_angle

# Trusted solid-angle ranges, measured by experiments/measure_spherical_thresholds.py
# with the criteria used for triangles (see spherical_triangle), over rectangles of aspect
# ratio up to 50 at any distance and with the shading point at any height above the
# interior. Below MIN the float32 direction (~6e-8 rad) is too coarse for the rectangle's
# narrow side. No configuration failed near 2 pi: MAX is the closest to 2 pi measured
# (a shading point 1e-7 above the interior), not a measured failure.
MIN_SOLID_ANGLE_F32 = 2e-8
MAX_SOLID_ANGLE_F32 = 2.0 * math.pi - 2e-6
# The same criteria for the float64 (numpy) form, against a long-double reference.
MIN_SOLID_ANGLE_F64 = 5e-25
MAX_SOLID_ANGLE_F64 = 2.0 * math.pi - 2e-14

STRATEGIES = ("solid_angle", "area")
# ex.ey may be off zero by float32 rounding of an orthogonal pair; beyond this it is not
# a rectangle (relative to |ex||ey|).
ORTHOGONALITY_TOLERANCE = 1e-5


class _Rect(NamedTuple):
    xhat: object
    yhat: object
    zhat: object        # points from the rectangle's plane towards the shading point
    scale: object       # local lengths are world lengths times scale (keeps them O(1))
    x0: object
    x1: object
    y0: object
    y1: object
    h: object
    lx: object
    ly: object
    width: object       # W = eta1 - eta0, eta_i = atan(y_i / h)
    gap: object         # pi - W = gamma0 + gamma1
    gamma0: object      # pi/2 + eta0
    gamma1: object      # pi/2 - eta1
    left0: object       # solid angle of the strip (-inf, x0] x [y0, y1]
    right1: object      # solid angle of the strip [x1, inf) x [y0, y1]
    omega: object
    valid: object


def _two_triangle_solid_angle(x0, x1, y0, y1, h, lx, ly):
    """Solid angle of [x0, x1] x [y0, y1] at z = -h, as two triangles split at a diagonal.

    Van Oosterom-Strackee per triangle with its cancellation-free denominator
    (``spherical_triangle.unit_solid_angle``) and the exact triple product h lx ly.
    """
    corners = [vm.vec3(x, y, -h) for x, y in ((x0, y0), (x1, y0), (x1, y1), (x0, y1))]
    units = [vm.normalize(v) for v in corners]
    (n00, r00), (n10, r10), (n11, r11), (n01, r01) = units

    def plus(i, j):
        return vm.unit_difference_and_sum(corners[i], corners[j], units[i][1], units[j][1],
                                          units[i][0], units[j][0])[1]

    s_diag = plus(0, 2)
    volume = h * lx * ly
    first = unit_solid_angle(n00, n10, n11, plus(0, 1), s_diag, plus(1, 2),
                             volume / (r00 * r10 * r11))
    second = unit_solid_angle(n00, n11, n01, s_diag, plus(0, 3), plus(2, 3),
                              volume / (r00 * r11 * r01))
    return first + second


def _far_strip(xi, y0, y1, h, ly):
    """Solid angle of [|xi|, inf) x [y0, y1]: the triangle (x axis, two corners); <= W.

    With corners c0, c1: tan(S/2) = h ly / (|xi|(r0 + r1) + r0 r1 + c0.c1). When c0.c1 < 0
    the last two cancel; then r0 r1 + c0.c1 = |c0 x c1|^2 / (r0 r1 - c0.c1) (Lagrange's
    identity), with |c0 x c1|^2 = ly^2 (h^2 + xi^2) exactly.
    """
    xi = vm.abs_(xi)
    hh = h * h
    xx = xi * xi
    r0 = vm.sqrt(xx + y0 * y0 + hh)
    r1 = vm.sqrt(xx + y1 * y1 + hh)
    rr = r0 * r1
    c01 = xx + y0 * y1 + hh
    pair = vm.select(c01 >= 0, rr + c01, ly * ly * (hh + xx) / vm.select(c01 >= 0, 1.0, rr - c01))
    return 2.0 * vm.atan2(h * ly, xi * (r0 + r1) + pair)


def _left_strip(x, far, width):
    """Solid angle of (-inf, x] x [y0, y1] from ``far`` = _far_strip(x): exact-er side."""
    return vm.select(x <= 0, far, 2.0 * width - far)


def _slab(x0, x, y0, y1, h, ly, lx=None):
    """Solid angle of [x0, x] x [y0, y1]; ``lx`` the exact width where known, else x - x0."""
    return _two_triangle_solid_angle(x0, x, y0, y1, h, x - x0 if lx is None else lx, ly)


def _rectangle(corner, ex, ey, x) -> _Rect:
    xhat, lx = vm.normalize(ex)
    yhat, ly = vm.normalize(ey)
    zhat = vm.cross(xhat, yhat)
    d = corner - x
    dz = vm.dot(d, zhat)
    zhat = vm.select(dz > 0, -zhat, zhat)
    dist = vm.sqrt(vm.squared_norm(d))
    size = vm.maximum(dist, vm.maximum(lx, ly))
    scale = 1.0 / vm.select(size > 0, size, 1.0)
    x0 = vm.dot(d, xhat) * scale
    y0 = vm.dot(d, yhat) * scale
    h = vm.abs_(dz) * scale
    lx = lx * scale
    ly = ly * scale
    # A lane with nothing to sample (no area, or the shading point in the plane) computes
    # on a stand-in unit square below it instead, so that every later step stays finite;
    # its pdf is 0.
    degenerate = (h <= 0) | (lx <= 0) | (ly <= 0)
    x0 = vm.select(degenerate, -0.5, x0)
    y0 = vm.select(degenerate, -0.5, y0)
    h = vm.select(degenerate, 1.0, h)
    lx = vm.select(degenerate, 1.0, lx)
    ly = vm.select(degenerate, 1.0, ly)
    x1 = x0 + lx
    y1 = y0 + ly
    width = vm.atan2(h * ly, h * h + y0 * y1)
    gap = vm.atan2(h * ly, -(h * h + y0 * y1))
    gamma0 = vm.atan2(h, -y0)
    gamma1 = vm.atan2(h, y1)
    left0 = _left_strip(x0, _far_strip(x0, y0, y1, h, ly), width)
    far1 = _far_strip(x1, y0, y1, h, ly)
    right1 = vm.select(x1 >= 0, far1, 2.0 * width - far1)
    omega = _slab(x0, x1, y0, y1, h, ly, lx)
    valid = ~degenerate & (omega > 0)
    omega = vm.select(valid, omega, 0.0)
    return _Rect(xhat, yhat, zhat, scale, x0, x1, y0, y1, h, lx, ly, width, gap, gamma0,
                 gamma1, left0, right1, omega, valid)


def _elevation_sines(x, rect: _Rect, y0, y1):
    """On the vertical line through x: d^2, r0, r1 and the exact y1/r1 - y0/r0."""
    d2 = x * x + rect.h * rect.h
    r0 = vm.sqrt(d2 + y0 * y0)
    r1 = vm.sqrt(d2 + y1 * y1)
    same_sign = y0 * y1 > 0
    # y1 r0 - y0 r1 = d^2 (y1 - y0)(y1 + y0) / (y1 r0 + y0 r1) when y0, y1 share a sign
    den = y1 * r0 + y0 * r1
    num = vm.select(same_sign, d2 * (y1 - y0) * (y0 + y1) / vm.select(same_sign, den, 1.0),
                    y1 * r0 - y0 * r1)
    return d2, r0, r1, num / (r0 * r1)


def _sine_of_smaller(theta, other):
    """sin(theta) for theta + other = pi, from whichever angle is the smaller.

    Both are sums of accurate positive terms; sin of the one below pi/2 keeps relative
    precision, sin of the one near pi would not.
    """
    return vm.sincos(vm.select(theta <= other, theta, other))[0]


def _sample_local(rect: _Rect, u):
    """Local (x, y) of the sample for u, with z = -h."""
    u0, u1 = u[0], u[1]
    y0, y1, h, ly = rect.y0, rect.y1, rect.h, rect.ly
    hl = 0.5 * (rect.left0 + u0 * rect.omega)             # L/2
    hr = 0.5 * (rect.right1 + (1.0 - u0) * rect.omega)    # R/2; L/2 + R/2 = W
    gap = rect.gap
    # Each factor of the closed form is the sine of an angle in (0, pi) that has an equal
    # partner summing to pi (L/2 + g + R/2 = pi, gamma0 + L/2 + gamma1 + R/2 = pi).
    sin_l = _sine_of_smaller(hl, gap + hr)
    sin_r = _sine_of_smaller(hr, gap + hl)
    cos_a = _sine_of_smaller(rect.gamma0 + hl, rect.gamma1 + hr)     # cos(eta0 + L/2)
    cos_b = _sine_of_smaller(rect.gamma0 + hr, rect.gamma1 + hl)     # cos(eta0 + R/2)
    p = hl - hr                                                       # (L - R)/2
    half_pi = 0.5 * math.pi
    sin_p = vm.select(p > half_pi, vm.sincos(gap + 2.0 * hr)[0],
                      vm.select(p < -half_pi, -vm.sincos(gap + 2.0 * hl)[0],
                                vm.sincos(p)[0]))
    tiny = vm.smallest_normal(h)
    den = 2.0 * vm.sqrt(vm.maximum(sin_l * sin_r, tiny)) * vm.sqrt(vm.maximum(cos_a * cos_b, tiny))
    x = vm.clamp(h * sin_p / den, rect.x0, rect.x1)

    # One Newton step on the offset x - x0 against the slab solid angle, exact to a few
    # ulps of itself: the closed form carries ~10 ulps of |x|, a lot for a slab much
    # narrower than its distance from the foot point. The step is capped so that a point
    # where the closed form was not accurate is not sent far away.
    residual = _slab(rect.x0, x, y0, y1, h, ly) - u0 * rect.omega
    d2, r0, r1, ds = _elevation_sines(x, rect, y0, y1)
    density = h * ds / vm.maximum(d2, tiny)                  # dOmega/dx at x
    cap = 1e-3 * (vm.abs_(x) + h)
    step = vm.clamp(residual / vm.maximum(density, tiny), -cap, cap)
    x = vm.clamp(x - step, rect.x0, rect.x1)

    # y uniform in the sine of elevation between y0/r0 and y1/r1 on the line through x;
    # 1 -+ hv from d^2 / (r (r +- y)), the forms without cancellation
    d2, r0, r1, ds = _elevation_sines(x, rect, y0, y1)
    one_minus_s1 = vm.select(y1 > 0, d2 / (r1 * (r1 + y1)), 1.0 - y1 / r1)
    one_plus_s0 = vm.select(y0 < 0, d2 / (r0 * (r0 - y0)), 1.0 + y0 / r0)
    hv = y0 / r0 + u1 * ds
    cos_v = vm.sqrt(vm.maximum((one_minus_s1 + (1.0 - u1) * ds) * (one_plus_s0 + u1 * ds), 0.0))
    y = vm.clamp(hv * vm.sqrt(d2) / vm.maximum(cos_v, tiny), y0, y1)
    # and the same Newton polish of y - y0 against the exact sine difference
    _, _, ry, part = _elevation_sines(x, rect, y0, y)
    step = (part - u1 * ds) * ry * ry * ry / vm.maximum(d2, tiny)   # d(y/r)/dy = d^2/r^3
    cap = 1e-3 * (vm.abs_(y) + vm.sqrt(d2))
    y = vm.clamp(y - vm.clamp(step, -cap, cap), y0, y1)
    return x, y


def _to_world(rect: _Rect, x, y):
    offset = rect.xhat * x + rect.yhat * y - rect.zhat * rect.h
    direction, length = vm.normalize(offset)
    return direction, length / rect.scale


def _world_inputs(corner, ex, ey, shading_point, pair, pair_name):
    if vm.any_jit(corner, ex, ey, shading_point, pair):
        return None, corner, ex, ey, shading_point, pair
    named = dict(corner=(corner, 3), ex=(ex, 3), ey=(ey, 3),
                 shading_point=(shading_point, 3))
    if pair is not None:
        named[pair_name] = (pair, 3 if pair_name == "direction" else 2)
    batch, comp = vm.broadcast_inputs(**named)
    ex_, ey_ = comp["ex"], comp["ey"]
    skew = np.abs(vm.dot(ex_, ey_))
    bound = ORTHOGONALITY_TOLERANCE * np.sqrt(vm.squared_norm(ex_) * vm.squared_norm(ey_))
    if np.any(skew > bound):
        raise ValueError("ex and ey must be perpendicular (|ex.ey| <= "
                         f"{ORTHOGONALITY_TOLERANCE:g} |ex||ey|); got |ex.ey| up to "
                         f"{float(np.max(skew)):.3g}")
    return (batch, comp["corner"], ex_, ey_, comp["shading_point"],
            comp.get(pair_name))


def _finish(batch, *values):
    if batch is None:
        return values
    return tuple(vm.batch_last(v) if i == 0 else np.asarray(v) for i, v in enumerate(values))


# ---------------------------------------------------------------------------------------
# public API

def spherical_rectangle_solid_angle(corner, ex, ey, shading_point):
    """Solid angle (sr) of the rectangle corner + s ex + t ey seen from ``shading_point``.

    numpy (..., 3) arrays broadcast together, or Dr.Jit vectors. 0 for a zero-size
    rectangle or a shading point in the rectangle's plane.
    """
    batch, corner, ex, ey, x, _ = _world_inputs(corner, ex, ey, shading_point, None, "u")
    omega = _rectangle(corner, ex, ey, x).omega
    return omega if batch is None else np.asarray(omega)


def sample_spherical_rectangle(corner, ex, ey, shading_point, u):
    """(direction, pdf): a direction uniform in the rectangle's solid angle, pdf = 1/Omega.

    u in [0,1)^2: u0 sweeps along ex, u1 along ey. numpy (..., 3) / (..., 2) inputs
    broadcast (one rectangle against many samples works), or Dr.Jit vectors and a
    ``Point2f``. Raises ValueError (numpy) if ex and ey are not perpendicular.
    """
    batch, corner, ex, ey, x, u = _world_inputs(corner, ex, ey, shading_point, u, "u")
    rect = _rectangle(corner, ex, ey, x)
    lx, ly = _sample_local(rect, u)
    direction, _ = _to_world(rect, lx, ly)
    pdf = vm.select(rect.valid, 1.0 / vm.select(rect.valid, rect.omega, 1.0), 0.0)
    return _finish(batch, direction, pdf)


def invert_spherical_rectangle(corner, ex, ey, shading_point, direction):
    """The u in [0,1]^2 that ``sample_spherical_rectangle`` maps to ``direction``.

    Directions that miss the rectangle give the u of the nearest point of the boundary
    along each coordinate (clamped); never NaN.
    """
    batch, corner, ex, ey, x, w = _world_inputs(corner, ex, ey, shading_point, direction,
                                                "direction")
    rect = _rectangle(corner, ex, ey, x)
    w, _ = vm.normalize(w)
    down = -vm.dot(w, rect.zhat)
    tiny = vm.smallest_normal(down)
    t = rect.h / vm.maximum(down, tiny)
    px = vm.clamp(vm.select(down > 0, t * vm.dot(w, rect.xhat), rect.x0), rect.x0, rect.x1)
    py = vm.clamp(vm.select(down > 0, t * vm.dot(w, rect.yhat), rect.y0), rect.y0, rect.y1)
    sub = _slab(rect.x0, px, rect.y0, rect.y1, rect.h, rect.ly)
    u0 = vm.select(rect.valid, sub / vm.select(rect.valid, rect.omega, 1.0), 0.0)
    # the exact difference of elevation sines from y0 to py, over that from y0 to y1
    _, _, _, ds = _elevation_sines(px, rect, rect.y0, rect.y1)
    _, _, _, part = _elevation_sines(px, rect, rect.y0, py)
    u1 = vm.select(ds > 0, part / vm.select(ds > 0, ds, 1.0), 0.0)
    return vm.vec2_last(vm.clamp(u0, 0.0, 1.0), vm.clamp(u1, 0.0, 1.0))


def solid_angle_trusted(omega, double: bool):
    """Per-lane mask: may solid-angle sampling be used for a rectangle of solid angle omega?

    Only inside [MIN_SOLID_ANGLE, MAX_SOLID_ANGLE] of the precision computed in; outside,
    the caller samples by area (unbiased at any size). Depends on geometry only, not on u.
    """
    lo, hi = ((MIN_SOLID_ANGLE_F64, MAX_SOLID_ANGLE_F64) if double
              else (MIN_SOLID_ANGLE_F32, MAX_SOLID_ANGLE_F32))
    return (omega >= lo) & (omega <= hi)


def _area_sample(corner, ex, ey, x, u):
    offset = (corner - x) + ex * u[0] + ey * u[1]
    direction, distance = vm.normalize(offset)
    proj = vm.abs_(vm.dot(vm.cross(ex, ey), direction))     # area |cos theta_light|
    pdf = vm.select((proj > 0) & (distance > 0),
                    distance * distance / vm.select(proj > 0, proj, 1.0), 0.0)
    return direction, pdf, distance


def sample_rectangle_area(corner, ex, ey, shading_point, u):
    """Area sampling: (direction, pdf in solid angle, distance) to corner + u0 ex + u1 ey.

    pdf = dist^2 / (area |cos theta_light|); 0 where the rectangle is seen edge-on or has
    no area.
    """
    batch, corner, ex, ey, x, u = _world_inputs(corner, ex, ey, shading_point, u, "u")
    return _finish(batch, *_area_sample(corner, ex, ey, x, u))


def sample_rectangle(corner, ex, ey, shading_point, u, strategy: str = "solid_angle"):
    """Sample a direction to the rectangle, by solid angle where trusted, else by area.

    Returns (direction, pdf, distance, used_solid_angle) per lane, as
    ``spherical_triangle.sample_triangle`` does; ``strategy="area"`` always samples by
    area. Both branches are finite everywhere, so the select never yields NaN.
    """
    if strategy not in STRATEGIES:
        raise ValueError(f"strategy must be one of {', '.join(map(repr, STRATEGIES))}, "
                         f"got {strategy!r}")
    batch, corner, ex, ey, x, u = _world_inputs(corner, ex, ey, shading_point, u, "u")
    direction, pdf, distance = _area_sample(corner, ex, ey, x, u)
    if strategy == "solid_angle":
        rect = _rectangle(corner, ex, ey, x)
        used = rect.valid & solid_angle_trusted(rect.omega, vm.is_double(rect.omega))
        lx, ly = _sample_local(rect, u)
        sa_dir, sa_dist = _to_world(rect, lx, ly)
        sa_pdf = 1.0 / vm.select(rect.valid, rect.omega, 1.0)
        direction = vm.select(used, sa_dir, direction)
        pdf = vm.select(used, sa_pdf, pdf)
        distance = vm.select(used, sa_dist, distance)
    else:
        used = vm.false_like(pdf)
    return _finish(batch, direction, pdf, distance, used)
