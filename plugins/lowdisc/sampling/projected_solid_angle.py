"""Projected-solid-angle (PSA) sampling of convex polygonal lights: density cos(theta) / PSA.

A uniform Lambertian receiver of a uniform light integrates L * rho/pi * cos(theta) over
the light's directions. Sampling those directions with density cos(theta) / PSA (PSA the
light's projected solid angle, Lambert's irradiance form) makes every sample's estimate
the exact irradiance: zero variance for an unoccluded diffuse receiver.

The method (our own formulation of the "Nusselt analog" route; exact, not a warp):

- In the receiver's frame (normal = z) orthographic projection of the unit hemisphere
  onto the unit disk maps projected solid angle to area. A convex polygon seen from x is
  the cone {w : g_k . w >= 0} of its inward edge-plane normals g_k = v_k x v_k+1 (vertices
  relative to x, wound counter-clockwise as seen from x). On the meridian of azimuth phi,
  d = (cos phi, sin phi, 0) and w = (r d, sqrt(1 - r^2)), the constraint g . w >= 0 reads
  a tan(theta) + b >= 0 with a = g . d, b = g_z: a near bound r^2 >= b^2 / (a^2 + b^2) when
  a > 0 > b, a far bound r^2 <= b^2 / (a^2 + b^2) when a < 0 (empty when also b < 0), the
  horizon r^2 <= 1. So at each phi the region is one interval r0^2 <= r^2 <= r1^2.
- The CDF in phi is the PSA of the polygon's part inside the wedge [phi_lo, phi]: by
  Stokes only the polygon's edges contribute (the wedge's meridian sides have g_z = 0),
  each its Lambert term 1/2 (g_z / |g|) * (the edge's arc length inside the wedge). The
  polygon is first clipped to the upper hemisphere edge by edge (each edge keeps its part
  above, empty when both ends are below; each exit crossing is joined to the next entry
  by a horizon edge, a great-circle arc of the horizon with g = +z): N + N // 2 edges, a
  fixed count, no compaction. Azimuths are unwrapped along the clipped chain, so a zenith
  inside the polygon (a 2 pi range) and azimuths that cross +-pi need no special case.
  An edge's arc angle at azimuth phi is one atan2 of two expressions linear in
  (cos phi, sin phi), whose four coefficients are computed once per polygon.
- u0 -> phi by inverting that monotone CDF: a first guess from the trapezoid rule's CDF
  on 8 steps of the azimuth range (the density alone, no arcs), then safeguarded Newton
  (the derivative is (r1^2 - r0^2)/2, from the constraints above) inside a shrinking
  bracket, bisection when a step leaves it, a fixed iteration count (12 in float32, 24
  in float64); u1 -> r^2 = r0^2 + u1 (r1^2 - r0^2),
  with 1 - r^2 formed from 1 - r0^2 and 1 - r1^2 (each a^2 / (a^2 + b^2), no cancellation
  near the horizon). Then direction (r d, sqrt(1 - r^2)), density cos(theta) / PSA.

The map is monotone in u1 exactly and in u0 up to the solver's tolerance, so strata of u
stay strata of projected solid angle. Where float rounding makes it untrustworthy (tiny
and near-hemispherical projected solid angles, lights nearly edge-on to the receiver:
``psa_trusted``, thresholds measured by ``experiments/measure_psa_thresholds.py``) the
caller samples by solid angle instead (the light shape's own sampler, which itself falls
back to area sampling), with that sampler's density, so the estimate stays unbiased.

Like the spherical samplers, one code runs on numpy (float64, component-first arrays)
and on Dr.Jit (float32 in Mitsuba kernels); vertices are passed as a list of vectors
relative to the shading point, ``normal`` a unit vector.
"""

from __future__ import annotations

import math

import numpy as np

from . import vector_math as vm

# Trusted range of the projected solid angle (sr; pi is the whole hemisphere), measured
# by experiments/measure_psa_thresholds.py (float32 kernel against float64 numpy on the
# same inputs; criterion: the 99.9th percentile of the direction error below 1e-3 of the
# light's angular size, as for the spherical samplers). Worst of 12 lights per PSA
# decade, with 12 Newton steps: [1e-4, 1e-3) 8.2e-3, [1e-3, 1e-2) 5.2e-3 (fail),
# [1e-2, 1e-1) 1.4e-4, [0.1, 1) 2.1e-5, [1, pi] 2.1e-6; below 1e-5 the float32
# directions are unrelated to the light (errors > 400x its size). Near the hemisphere
# (large squares overhead, 1 - PSA/pi from 5e-2 down to 7e-9) the error stays at 1e-6
# and nothing is non-finite: no upper bound is needed. float64 is not measured against
# anything more precise: its lower bound extrapolates float32's error (about
# 2e-6 / PSA^0.85 between 1e-2 and pi) by the ratio of the two epsilons (5e-10), which
# crosses 1e-3 near PSA 1e-13; 1e-12 keeps a decade of margin.
MIN_PSA_F32 = 1e-2
MAX_PSA_F32 = math.pi
MIN_PSA_F64 = 1e-12
MAX_PSA_F64 = math.pi

ITERATIONS_F32 = 12      # Newton/bisection steps for phi (measured: see design.md)
ITERATIONS_F64 = 24
GUESS_NODES = 8          # trapezoid nodes of the initial guess (initial_phi)

_TWO_PI = 2.0 * math.pi


# ---------------------------------------------------------------------------------------
# small helpers on 3-tuples of scalar arrays (numpy or Dr.Jit Float)

def _dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def _cross(a, b):
    dp = vm.difference_of_products
    return (dp(a[1], b[2], a[2], b[1]), dp(a[2], b[0], a[0], b[2]),
            dp(a[0], b[1], a[1], b[0]))


def _sel(mask, a, b):
    return tuple(vm.select(mask, x, y) for x, y in zip(a, b))


def _scale(a, s):
    return tuple(x * s for x in a)


def _norm(a):
    return vm.sqrt(_dot(a, a))


def _frame(n):
    """Tangents t, s with (t, s, n) orthonormal, branch-free (Duff et al. 2017)."""
    sign = vm.select(n[2] >= 0, 1.0, -1.0)
    a = -1.0 / (sign + n[2])
    b = n[0] * n[1] * a
    return ((1.0 + sign * n[0] * n[0] * a, sign * b, -sign * n[0]),
            (b, sign + n[1] * n[1] * a, -n[1]))


def _to_local(v, t, s, n):
    return (_dot(t, v), _dot(s, v), _dot(n, v))


def _zero_like(x):
    return x * 0.0


# ---------------------------------------------------------------------------------------
# the clipped polygon and its azimuth CDF

class _Polygon:
    """A convex polygon seen from the receiver, in its local frame (z = normal)."""

    def __init__(self, verts_local):
        v = list(verts_local)
        count = len(v)
        # wind counter-clockwise as seen from x (then g_k are inward normals)
        det = _dot(v[0], _cross(v[1], v[2]))
        ccw = det >= 0
        w = [_sel(ccw, v[k], v[(-k) % count]) for k in range(count)]
        self.g = [_cross(w[k], w[(k + 1) % count]) for k in range(count)]
        self.det = det

        # Clipping to z >= 0 edge by edge (Sutherland-Hodgman, without compaction): edge
        # k keeps its part above the horizon, [a or its crossing, b or its crossing]
        # (empty, a repeated point, when both ends are below), and each exit crossing is
        # joined to the next entry crossing by a horizon edge. A convex polygon has one
        # exit, but rounding can make a polygon lying in the receiver's plane alternate
        # (a ceiling next to its light), so there are count // 2 horizon slots: N + 1
        # edges for a triangle, N + 2 for a rectangle, instead of 2N slots.
        zero_v = tuple(_zero_like(w[0][i]) for i in range(3))
        cuts, exits, entries, clipped, real = [], [], [], [], []
        for k in range(count):
            a, b = w[k], w[(k + 1) % count]
            above_a, above_b = a[2] > 0, b[2] > 0
            crosses = above_a != above_b
            den = a[2] - b[2]
            t = vm.select(crosses, a[2] / vm.select(crosses, den, 1.0), 0.0)
            cut = (a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1]), _zero_like(a[2]))
            cuts.append(cut)
            exits.append(above_a & ~above_b)
            entries.append(~above_a & above_b)
            clipped.append((_sel(above_a, a, cut), _sel(above_b, b, cut)))
            real.append(above_a | above_b)      # else a repeated point off the polygon
        slots = count // 2
        total_exits = _zero_like(w[0][0])
        for e in exits:
            total_exits = total_exits + vm.select(e, 1.0, 0.0)
        h_start = [zero_v] * slots
        h_end = [zero_v] * slots
        seen = _zero_like(total_exits)
        slot_of_exit = []
        for k in range(count):
            # an entry closes the horizon edge of the exit before it (cyclically)
            closes = vm.select(seen > 0, seen - 1.0, total_exits - 1.0)
            for j in range(slots):
                h_end[j] = _sel(entries[k] & (closes == j), cuts[k], h_end[j])
                h_start[j] = _sel(exits[k] & (seen == j), cuts[k], h_start[j])
            slot_of_exit.append(seen)
            seen = seen + vm.select(exits[k], 1.0, 0.0)
        # the edges: the N clipped ones, then the horizon slots (in the chain, slot j
        # follows the edge of the j-th exit: see the cumulative azimuths below)
        edges = clipped + list(zip(h_start, h_end))
        real += [total_exits > j for j in range(slots)]
        self.edges = edges
        m = len(edges)

        # per edge: great-circle normal h, Lambert weight c = h_z / (2|h|), full arc
        # angle, azimuth step (h_z is the xy cross product: the step's sign)
        self.h, self.c, self.theta, self.step = [], [], [], []
        for p, q in edges:
            h = _cross(p, q)
            hl = _norm(h)
            self.h.append(h)
            self.c.append(vm.select(hl > 0, 0.5 * h[2] / vm.select(hl > 0, hl, 1.0), 0.0))
            self.theta.append(vm.atan2(hl, _dot(p, q)))
            self.step.append(vm.atan2(h[2], p[0] * q[0] + p[1] * q[1]))
        # An edge exactly through the zenith (h_z = 0 and the points on opposite sides)
        # has an ambiguous step of +-pi; the loop closes to 0 (zenith not strictly
        # inside: it is on that edge), which fixes it.
        zero = _zero_like(self.c[0])
        degenerate = [(h[2] == 0) & (p[0] * q[0] + p[1] * q[1] < 0)
                      for h, (p, q) in zip(self.h, edges)]
        others = zero
        for d, st in zip(degenerate, self.step):
            others = others + vm.select(d, 0.0, st)
        self.step = [vm.select(d, -others, st) for d, st in zip(degenerate, self.step)]

        self.psa = zero
        for c, th in zip(self.c, self.theta):
            self.psa = self.psa + c * th
        self.psa = vm.maximum(self.psa, 0.0)

        # unwrapped azimuths of each edge's start: cumulative steps in chain order (edge
        # k, then the horizon edge its exit starts, if any)
        start = [zero] * m
        acc = zero
        for k in range(count):
            start[k] = acc
            acc = acc + self.step[k]
            for j in range(slots):
                here = exits[k] & (slot_of_exit[k] == j)
                start[count + j] = vm.select(here, acc, start[count + j])
                acc = acc + vm.select(here, self.step[count + j], 0.0)
        # anchored at the chain point farthest from the zenith (whose absolute azimuth is
        # best defined)
        best_r2, anchor, anchor_cum = zero - 1.0, zero, zero
        for j in range(m):
            p = edges[j][0]
            r2 = p[0] * p[0] + p[1] * p[1]
            better = real[j] & (r2 > best_r2)
            best_r2 = vm.select(better, r2, best_r2)
            anchor = vm.select(better, vm.atan2(p[1], p[0]), anchor)
            anchor_cum = vm.select(better, start[j], anchor_cum)
        offset = anchor - anchor_cum
        self.e_lo, self.e_hi, self.basis = [], [], []
        lo = hi = None
        for j in range(m):
            b0 = start[j] + offset
            b1 = b0 + self.step[j]
            e_lo, e_hi = vm.minimum(b0, b1), vm.maximum(b0, b1)
            self.e_lo.append(e_lo)
            self.e_hi.append(e_hi)
            lo = vm.select(real[j], e_lo, zero + np.inf) if lo is None else \
                vm.select(real[j], vm.minimum(lo, e_lo), lo)
            hi = vm.select(real[j], e_hi, zero - np.inf) if hi is None else \
                vm.select(real[j], vm.maximum(hi, e_hi), hi)
            # The edge's point at azimuth phi is pt = s (cos h_z, sin h_z,
            # -(sin h_y + cos h_x)) (m x h, s = sign h_z: facing d); its angle from the
            # edge's low-azimuth end e0 along the arc, atan2(pt . e1, pt . e0) with e1
            # the arc's unit tangent at e0, is linear in (cos, sin) inside the atan2:
            # four coefficients per edge, computed here once.
            p, q = edges[j]
            h = self.h[j]
            up = self.step[j] >= 0
            e0 = _sel(up, p, q)
            # e1 = (low x high) x e0 / |h|: the tangent towards the high end, |e1| = |e0|
            hl = _norm(h)
            e1 = _scale(_cross(h, e0),
                        vm.select(up, 1.0, -1.0) / vm.select(hl > 0, hl, 1.0))
            sgn = vm.select(h[2] >= 0, 1.0, -1.0)
            self.basis.append(tuple(
                ((h[2] * e[0] - h[0] * e[2]) * sgn, (h[2] * e[1] - h[1] * e[2]) * sgn)
                for e in (e0, e1)))
        some = hi >= lo                         # else nothing above the horizon
        self.lo, self.hi = vm.select(some, lo, 0.0), vm.select(some, hi, 0.0)
        lo, hi = self.lo, self.hi
        self.valid = (self.psa > 0) & (hi > lo)

    def cdf(self, phi):
        """PSA of the part of the polygon with unwrapped azimuth in [lo, phi]."""
        sin_p, cos_p = vm.sincos(phi)
        total = _zero_like(phi)
        for j in range(len(self.edges)):
            (a0, b0), (a1, b1) = self.basis[j]
            part = vm.atan2(cos_p * a1 + sin_p * b1, cos_p * a0 + sin_p * b0)
            part = vm.select(phi >= self.e_hi[j], self.theta[j],
                             vm.select(phi <= self.e_lo[j], 0.0, part))
            total = total + self.c[j] * part
        return total

    def radii(self, phi):
        """(r0^2, r1^2, 1 - r0^2, 1 - r1^2) on the meridian of azimuth phi."""
        sin_p, cos_p = vm.sincos(phi)
        zero = _zero_like(phi)
        r0, r1, c0, c1 = zero, zero + 1.0, zero + 1.0, zero
        empty = phi != phi      # all False, of phi's kind
        for g in self.g:
            a = g[0] * cos_p + g[1] * sin_p
            b = g[2]
            den = a * a + b * b
            den = vm.select(den > 0, den, 1.0)
            q, one_minus_q = b * b / den, a * a / den
            near = (a > 0) & (b < 0)
            far = a < 0
            empty = empty | (far & (b < 0)) | ((a == 0) & (b < 0))
            nearer = near & (q > r0)
            r0 = vm.select(nearer, q, r0)
            c0 = vm.select(nearer, one_minus_q, c0)
            tighter = far & (q < r1)
            r1 = vm.select(tighter, q, r1)
            c1 = vm.select(tighter, one_minus_q, c1)
        ok = ~empty & (r1 > r0)
        return (vm.select(ok, r0, 0.0), vm.select(ok, r1, 0.0),
                vm.select(ok, c0, 1.0), vm.select(ok, c1, 1.0))

    def density_in_phi(self, phi):
        r0, r1, _, _ = self.radii(phi)
        return 0.5 * (r1 - r0)

    def initial_phi(self, u0, nodes):
        """A first phi: the inverse of the trapezoid rule's CDF on ``nodes`` equal steps
        of [lo, hi] (the density at nodes + 1 azimuths: no edge arcs, no atan2), which
        puts Newton's start near the root instead of at u0's share of the range."""
        lo, hi = self.lo, self.hi
        if nodes <= 0:
            return lo + u0 * (hi - lo)
        step = (hi - lo) / nodes
        dens = [self.density_in_phi(lo + step * i) for i in range(nodes + 1)]
        cum = [_zero_like(lo)]
        for i in range(nodes):
            cum.append(cum[-1] + 0.5 * (dens[i] + dens[i + 1]))
        target = u0 * cum[-1]
        phi = lo + u0 * (hi - lo)
        for i in range(nodes):
            width = cum[i + 1] - cum[i]
            t = vm.select(width > 0, (target - cum[i]) / vm.select(width > 0, width, 1.0), 0.0)
            inside = (target >= cum[i]) & (target <= cum[i + 1]) & (width > 0)
            phi = vm.select(inside, lo + step * (i + vm.minimum(vm.maximum(t, 0.0), 1.0)),
                            phi)
        return phi

    def solve_phi(self, u0, iterations, eps):
        """phi with cdf(phi) = u0 * psa: Newton steps kept inside a shrinking bracket,
        bisection when a step would leave it or when |cdf - target| did not at least
        halve (Newton's 2-cycles across the kinks of the density at vertex azimuths);
        the best point seen is returned (a converged lane stays converged)."""
        target = u0 * self.psa
        lo, hi = self.lo, self.hi
        phi = self.initial_phi(u0, GUESS_NODES)
        f_prev = _zero_like(phi) + self.psa + 1.0
        best, best_size = phi, f_prev
        converged = eps * self.psa
        for _ in range(iterations):
            f = self.cdf(phi) - target
            size = vm.abs_(f)
            better = size < best_size
            best = vm.select(better, phi, best)
            best_size = vm.select(better, size, best_size)
            below = f < 0
            lo = vm.select(below, phi, lo)
            hi = vm.select(below, hi, phi)
            slope = self.density_in_phi(phi)
            newton = phi - f / vm.select(slope > 0, slope, 1.0)
            inside = ((slope > 0) & (newton >= lo) & (newton <= hi)
                      & ((size <= 0.5 * f_prev) | (size <= converged)))
            f_prev = size
            phi = vm.select(inside, newton, 0.5 * (lo + hi))
        f = self.cdf(phi) - target
        return vm.select(vm.abs_(f) < best_size, phi, best)


def _sample_local(poly: _Polygon, u, double: bool):
    phi = poly.solve_phi(u[0], ITERATIONS_F64 if double else ITERATIONS_F32,
                         2.2e-16 if double else 1.2e-7)
    r0, r1, c0, c1 = poly.radii(phi)
    u1 = u[1]
    r2 = r0 + u1 * (r1 - r0)
    cos2 = c0 * (1.0 - u1) + c1 * u1          # 1 - r^2 without cancellation
    sin_p, cos_p = vm.sincos(phi)
    r = vm.safe_sqrt(r2)
    cos_theta = vm.safe_sqrt(cos2)
    local = (r * cos_p, r * sin_p, cos_theta)
    pdf = vm.select(poly.valid, cos_theta / vm.select(poly.valid, poly.psa, 1.0), 0.0)
    return local, pdf


def _as_tuple(v):
    return (v[0], v[1], v[2])


def _prepare(vertices, normal):
    n = _as_tuple(normal)
    t, s = _frame(n)
    local = [_to_local(_as_tuple(v), t, s, n) for v in vertices]
    return _Polygon(local), (t, s, n)


def _numpy_inputs(vertices, normal, extra=None, extra_k=2):
    """numpy (..., 3) vertices, normal (and u (..., 2)) broadcast, component-first."""
    named = {f"vertex{k}": (v, 3) for k, v in enumerate(vertices)}
    named["normal"] = (normal, 3)
    if extra is not None:
        named["extra"] = (extra, extra_k)
    batch, comp = vm.broadcast_inputs(**named)
    n = comp["normal"]
    n = n / np.maximum(np.sqrt(np.sum(n * n, axis=0)), 1e-300)
    verts = [comp[f"vertex{k}"] for k in range(len(vertices))]
    return batch, verts, n, comp.get("extra")


# ---------------------------------------------------------------------------------------
# public API (vertices relative to the shading point)

def projected_solid_angle(vertices, normal):
    """Projected solid angle (sr; pi is the whole hemisphere) of the convex polygon with
    ``vertices`` (a list of >= 3 vectors relative to the shading point, either winding)
    above the plane of ``normal``: the unit-radiance irradiance of Lambert's form.

    numpy: each (..., 3), broadcast, result (...); Dr.Jit: vectors, result Float."""
    if not vm.any_jit(normal, *vertices):
        _, vertices, normal, _ = _numpy_inputs(vertices, normal)
    poly, _ = _prepare(vertices, normal)
    return poly.psa


def sample_projected_polygon(vertices, normal, u):
    """Direction with density cos(theta) / PSA over the polygon's part above the receiver.

    Returns (direction, pdf in solid angle, psa): numpy direction (..., 3), pdf and psa
    (...); Dr.Jit vectors and Floats. pdf is 0 where the polygon has no part above the
    receiver's plane (psa = 0)."""
    if vm.any_jit(normal, u, *vertices):
        batch = None
        double = vm.is_double(u[0])
    else:
        batch, vertices, normal, uu = _numpy_inputs(vertices, normal, u, 2)
        u = uu
        double = True
    poly, (t, s, n) = _prepare(vertices, normal)
    local, pdf = _sample_local(poly, u, double)
    world = tuple(t[i] * local[0] + s[i] * local[1] + n[i] * local[2] for i in range(3))
    if batch is None:
        direction = vm.vec3(*world, kind=normal if vm.is_jit(normal) else None)
        return direction, pdf, poly.psa
    return np.moveaxis(np.stack(world), 0, -1), np.asarray(pdf), np.asarray(poly.psa)


def phi_cdf(vertices, normal, phi):
    """(cdf(phi) / psa, lo, hi): the azimuth CDF of the sampler (numpy, for tests)."""
    _, vertices, normal, _ = _numpy_inputs(vertices, normal)
    poly, _ = _prepare(vertices, normal)
    phi = np.asarray(phi, dtype=np.float64)
    return poly.cdf(phi) / np.where(poly.psa > 0, poly.psa, 1.0), poly.lo, poly.hi


def psa_trusted(psa, double: bool):
    """Per-lane mask: may PSA sampling be used for a polygon of projected solid angle psa?
    Only inside [MIN_PSA, MAX_PSA] of the precision computed in; the choice depends only
    on the geometry (never on u), so the caller's density can repeat it."""
    lo, hi = (MIN_PSA_F64, MAX_PSA_F64) if double else (MIN_PSA_F32, MAX_PSA_F32)
    return (psa >= lo) & (psa <= hi)


def pdf_direction(psa, normal, direction):
    """Density cos(theta) / psa of a (unit) direction, 0 below the horizon or psa = 0."""
    cos = _dot(_as_tuple(normal), _as_tuple(direction))
    ok = (cos > 0) & (psa > 0)
    return vm.select(ok, cos / vm.select(psa > 0, psa, 1.0), 0.0)
