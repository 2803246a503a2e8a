"""Spherical-triangle sampling (Arvo's map, robust form): solid angle, uniformity, inverse,
stratification, hard cases and the area-sampling fallback, in float64 (numpy) and float32
(Dr.Jit, llvm backend)."""

import math

import drjit as dr
import numpy as np
import pytest
from conftest import use_variant
from spherical_common import (EDGE_TOL, ONE_F32, ONE_F64, PDF_RTOL, PRECISIONS, Array2f,
                              Array3f, Float, UInt32, as_inputs, exact, host, jit2, jit3,
                              u_grid_with_edges)
from scipy import stats

from lowdisc.sampling.polygon_irradiance import polygon_irradiance
from lowdisc.sampling import spherical_triangle as st


# ---------------------------------------------------------------------------------------
# helpers


def girard_solid_angle(a, b, c):
    """Independent reference: spherical excess alpha + beta + gamma - pi (float64)."""
    a, b, c = (v / np.linalg.norm(v) for v in (a, b, c))

    def angle(p, q, r):
        n1, n2 = np.cross(p, q), np.cross(p, r)
        return math.acos(np.clip(n1 @ n2 / np.linalg.norm(n1) / np.linalg.norm(n2), -1, 1))

    return angle(a, b, c) + angle(b, c, a) + angle(c, a, b) - math.pi


def outside_angle(a, b, c, w):
    """Angle (rad) by which each direction w lies outside the triangle's edge planes; 0 inside.

    This is the ray-triangle test for rays from the shading point: a ray hits the
    triangle iff its direction is on the inner side of the three planes through the
    shading point and an edge."""
    # plane normals from the edge vectors (c_i x e_i), which do not cancel for far triangles
    normals = [np.cross(a, b - a), np.cross(b, c - b), np.cross(c, a - c)]
    side = np.sign(normals[0] @ c)
    worst = np.zeros(len(w))
    for n in normals:
        worst = np.maximum(worst, -(w @ (side * n / np.linalg.norm(n))))
    return np.maximum(worst, 0.0)


ORDINARY = np.array([[1.0, 0.2, -1.0], [-0.3, 1.1, -1.3], [-0.6, -0.8, -0.9]])


# ---------------------------------------------------------------------------------------
# solid angle

def test_solid_angle_matches_girard_formula():
    rng = np.random.default_rng(1)
    for _ in range(50):
        a, b, c = rng.normal(size=(3, 3)) + [0, 0, -2.0]
        assert st.spherical_triangle_solid_angle(a, b, c) == pytest.approx(
            girard_solid_angle(a, b, c), rel=1e-10)


def test_solid_angle_float32_matches_float64():
    rng = np.random.default_rng(2)
    tris = (rng.normal(size=(200, 3, 3)) + [0, 0, -2.0]).astype(np.float32)
    om32 = host(st.spherical_triangle_solid_angle(*(jit3(tris[:, i]) for i in range(3))))
    a, b, c = exact(tris[:, 0], tris[:, 1], tris[:, 2])
    om64 = st.spherical_triangle_solid_angle(a, b, c)
    # Seen nearly edge-on, Omega is ill-conditioned: one float32 ulp of the inputs moves it
    # by ~eps kappa relative, kappa = |a||n| / |a.n| (n the triangle's normal). Allow that.
    n = np.cross(b - a, c - a)
    kappa = np.linalg.norm(a, axis=1) * np.linalg.norm(n, axis=1) / np.abs(np.sum(a * n, axis=1))
    assert np.all(np.abs(om32 / om64 - 1) <= 2e-6 + 6e-8 * kappa)
    assert np.abs(om32 / om64 - 1)[kappa < 10].max() <= 2e-6


def test_solid_angle_of_tiny_and_distant_triangles_keeps_relative_precision():
    # Omega = area cos / d^2 to first order; exact to ~1e-12 relative at these sizes.
    for size, dist in ((1e-6, 1.0), (1.0, 1e6), (1e-3, 1e3)):
        tri = np.array([[0, 0, -dist], [size, 0, -dist], [0, size, -dist]])
        expected = 0.5 * size * size / dist ** 2
        for precision in PRECISIONS:
            om = host(st.spherical_triangle_solid_angle(*as_inputs(precision, *tri)))
            assert float(np.ravel(om)[0]) == pytest.approx(expected, rel=1e-5)


@pytest.mark.parametrize("precision", PRECISIONS)
def test_degenerate_triangles_have_zero_solid_angle(precision):
    cases = {
        "coincident": [[1, 0, -1], [1, 0, -1], [0, 1, -1]],
        "collinear": [[1, 0, -1], [2, 0, -1], [3, 0, -1]],
        "vertex at the shading point": [[0, 0, 0], [1, 0, -1], [0, 1, -1]],
        "in plane, outside": [[1, 0, 0], [2, 0, 0], [1, 1, 0]],
        "in plane, inside": [[-1, -1, 0], [2, -1, 0], [-1, 2, 0]],
    }
    for name, tri in cases.items():
        om = host(st.spherical_triangle_solid_angle(*as_inputs(precision, *tri)))
        assert np.ravel(om)[0] == 0.0, name


# ---------------------------------------------------------------------------------------
# the map

@pytest.mark.parametrize("precision", PRECISIONS)
def test_samples_hit_the_triangle_with_pdf_one_over_omega(precision):
    u = u_grid_with_edges(20000, 3)
    w, pdf = st.sample_spherical_triangle(*as_inputs(precision, *ORDINARY, u))
    w, pdf = host(w), host(pdf)
    a, b, c = exact(*ORDINARY)
    omega = girard_solid_angle(a, b, c)
    assert np.all(np.isfinite(w)) and np.all(np.isfinite(pdf))
    np.testing.assert_allclose(np.linalg.norm(w, axis=1), 1.0, rtol=1e-6)
    np.testing.assert_allclose(pdf * omega, 1.0, rtol=PDF_RTOL[precision])
    assert outside_angle(a, b, c, w).max() <= EDGE_TOL[precision]


def test_corners_of_u_map_to_the_documented_vertices_and_arcs():
    a, b, c = ORDINARY / np.linalg.norm(ORDINARY, axis=1, keepdims=True)
    w, _ = st.sample_spherical_triangle(*ORDINARY, [[0.3, 0.0], [0.0, ONE_F64], [ONE_F64, ONE_F64]])
    np.testing.assert_allclose(w[0], b, atol=1e-12)          # u1 = 0 -> vertex b
    np.testing.assert_allclose(w[1], a, atol=1e-7)           # u0 = 0, u1 -> 1 -> vertex a
    np.testing.assert_allclose(w[2], c, atol=1e-7)           # u0, u1 -> 1 -> vertex c


def _sub_triangles(p0, p1, p2, levels=4):
    """Planar subdivision into levels^2 sub-triangles, with a bin index for barycentrics."""
    e1, e2 = p1 - p0, p2 - p0
    point = lambda i, j: p0 + (i / levels) * e1 + (j / levels) * e2
    tris = {}
    for i in range(levels):
        for j in range(levels - i):
            tris[(i, j, 0)] = (point(i, j), point(i + 1, j), point(i, j + 1))
            if i + j < levels - 1:
                tris[(i, j, 1)] = (point(i + 1, j), point(i + 1, j + 1), point(i, j + 1))
    return tris


def _bin_by_sub_triangle(p0, p1, p2, w, levels=4):
    """Which planar sub-triangle the ray from the origin along w hits."""
    n = np.cross(p1 - p0, p2 - p0)
    t = (n @ p0) / (w @ n)
    hit = t[:, None] * w - p0
    m = np.array([p1 - p0, p2 - p0]).T
    bary = np.linalg.lstsq(m, hit.T, rcond=None)[0].T * levels
    i = np.clip(np.floor(bary[:, 0]), 0, levels - 1).astype(int)
    j = np.clip(np.floor(bary[:, 1]), 0, levels - 1).astype(int)
    upper = (bary[:, 0] - i) + (bary[:, 1] - j) > 1
    return list(zip(i, j, upper.astype(int)))


@pytest.mark.parametrize("precision", PRECISIONS)
@pytest.mark.parametrize("tri", [ORDINARY,
                                 np.array([[-3.0, -2.0, -0.4], [4.0, -1.5, -0.4],
                                           [0.2, 3.5, -0.4]])],
                         ids=["ordinary", "large"])
def test_chi_square_uniform_in_solid_angle(precision, tri):
    # Bins: 16 planar sub-triangles, expected counts from Girard's formula (independent of
    # the code under test). Under uniformity the p-value is uniform on [0, 1]; with this
    # fixed seed the test fails wrongly with probability 1e-3.
    n = 160000
    u = np.random.default_rng(4).random((n, 2))
    w, _ = st.sample_spherical_triangle(*as_inputs(precision, *tri, u))
    p0, p1, p2 = exact(*tri)
    subs = _sub_triangles(p0, p1, p2)
    keys = list(subs)
    index = {k: i for i, k in enumerate(keys)}
    bins = np.array([index[k] for k in _bin_by_sub_triangle(p0, p1, p2, host(w))])
    counts = np.bincount(bins, minlength=len(keys))
    omegas = np.array([girard_solid_angle(*subs[k]) for k in keys])
    expected = n * omegas / omegas.sum()
    assert omegas.sum() == pytest.approx(girard_solid_angle(p0, p1, p2), rel=1e-9)
    assert stats.chisquare(counts, expected).pvalue > 1e-3


@pytest.mark.parametrize("precision", PRECISIONS)
def test_inverse_round_trips(precision):
    # Tolerance: float64 1e-11, float32 2e-5 (measured ~2e-6), away from u1 = 0 where the
    # map squeezes all of u0 into vertex b (u1 >= 1e-2).
    u = np.random.default_rng(5).random((20000, 2))
    u[:, 1] = 0.01 + 0.99 * u[:, 1]
    args = as_inputs(precision, *ORDINARY, u)
    w, _ = st.sample_spherical_triangle(*args)
    back = host(st.invert_spherical_triangle(*args[:3], w))
    tol = 1e-11 if precision == "f64" else 2e-5
    assert np.abs(back - np.asarray(u, np.float32)).max() <= tol


@pytest.mark.parametrize("case", ["ordinary", "small and far", "hair above the interior",
                                  "hair above an edge"])
def test_float32_samples_sit_where_the_exact_map_puts_them(case):
    # The float64 inverse of the float32 directions must return u (u1 >= 0.01, see
    # test_inverse_round_trips): within 1e-3, the trusted-range criterion of
    # measure_spherical_thresholds.py; all cases here lie in the trusted range (measured:
    # 2e-4 for the hair above the interior, below 1e-6 for the others).
    unit = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.3, 0.9, 0.0]])
    tri = {"ordinary": ORDINARY,
           "small and far": unit - unit.mean(0) + [0, 0, -300.0],
           "hair above the interior": unit - unit.mean(0) - [0, 0, 1e-4],
           "hair above an edge": unit - (unit[0] + unit[1]) / 2 - [0, 0, 1e-6]}[case]
    omega = float(st.spherical_triangle_solid_angle(*exact(*tri)))
    assert st.MIN_SOLID_ANGLE_F32 <= omega <= st.MAX_SOLID_ANGLE_F32
    u = u_grid_with_edges(20000, 12)
    u = u[u[:, 1] >= 0.01]
    w = host(st.sample_spherical_triangle(*as_inputs("f32", *tri, u))[0])
    back = st.invert_spherical_triangle(*exact(*tri), w)
    assert np.abs(back - u).max() <= 1e-3


def test_inverse_of_directions_outside_is_clamped_and_finite():
    rng = np.random.default_rng(6)
    w = rng.normal(size=(5000, 3))
    u = st.invert_spherical_triangle(*ORDINARY, w)
    assert np.all(np.isfinite(u)) and np.all((u >= 0) & (u <= 1))


@pytest.mark.parametrize("levels", [8, 32])
def test_stratification_survives_exactly_one_direction_per_stratum_image(levels):
    # One jittered point per stratum of [0,1)^2 maps to one direction; the inverse puts
    # every direction back in its own stratum: each stratum's image holds exactly one.
    rng = np.random.default_rng(7)
    i, j = np.meshgrid(np.arange(levels), np.arange(levels), indexing="ij")
    u = (np.stack([i.ravel(), j.ravel()], 1) + rng.random((levels * levels, 2))) / levels
    w, _ = st.sample_spherical_triangle(*ORDINARY, u)
    back = st.invert_spherical_triangle(*ORDINARY, w)
    cell = np.floor(back * levels).astype(int)
    counts = np.bincount(cell[:, 0] * levels + cell[:, 1], minlength=levels * levels)
    assert np.all(counts == 1)


def test_stratification_survives_in_float32():
    # Stratum centres are 1/64 from every boundary; float32 round trips err by ~1e-6.
    levels = 32
    i, j = np.meshgrid(np.arange(levels), np.arange(levels), indexing="ij")
    u = (np.stack([i.ravel(), j.ravel()], 1) + 0.5) / levels
    args = as_inputs("f32", *ORDINARY, u)
    w, _ = st.sample_spherical_triangle(*args)
    cell = np.floor(host(st.invert_spherical_triangle(*args[:3], w)) * levels).astype(int)
    counts = np.bincount(cell[:, 0] * levels + cell[:, 1], minlength=levels * levels)
    assert np.all(counts == 1)


def test_numpy_broadcasts_one_triangle_against_many_samples():
    u = np.random.default_rng(8).random((100, 2))
    w1, p1 = st.sample_spherical_triangle(*ORDINARY, u)
    w2, p2 = st.sample_spherical_triangle(*(np.tile(v, (100, 1)) for v in ORDINARY), u)
    assert w1.shape == (100, 3) and p1.shape == (100,)
    np.testing.assert_array_equal(w1, w2)
    np.testing.assert_array_equal(p1, p2)


# ---------------------------------------------------------------------------------------
# hard cases

def _hard_cases():
    unit = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.3, 0.9, 0.0]])
    centroid = unit.mean(0)
    return {
        # ~1e-12 sr: a 1e-6 triangle at distance 1, and a unit one 1e6 away
        "tiny 1e-12 sr": unit * 2e-6 + [0, 0, -1.0],
        "far 1e6": unit - centroid + [0, 0, -1e6],
        # nearly 2 pi: a hair above the interior; pi: above an edge; angle: above a vertex
        "hair above interior": unit - centroid - [0, 0, 1e-6],
        "hair above edge": unit - (unit[0] + unit[1]) / 2 - [0, 0, 1e-6],
        "hair above vertex": unit - unit[2] - [0, 0, 1e-6],
        "hair above plane, outside": unit - [2.0, 0.5, 1e-6],
        "in plane, outside": unit - [2.0, 0.5, 0.0],
        "in plane, inside": unit - centroid,
        "collinear": np.array([[0.0, 0.0, -1.0], [1.0, 0.0, -1.0], [3.0, 0.0, -1.0]]),
        "nearly collinear": np.array([[0.0, 0.0, -1.0], [1.0, 1e-5, -1.0], [3.0, 0.0, -1.0]]),
        "coincident": np.array([[0.5, 0.0, -1.0], [0.5, 0.0, -1.0], [0.0, 1.0, -1.0]]),
        "vertex at the shading point": unit,
        "large and close": np.array([[-30.0, -20.0, -1.0], [40.0, -15.0, -1.0], [2.0, 35.0, -1.0]]),
    }


HARD = _hard_cases()
# cases whose solid angle is exactly 0 by geometry (no area, or seen edge-on, or a vertex
# at the shading point)
ZERO_SOLID_ANGLE = {"in plane, outside", "in plane, inside", "collinear", "coincident",
                    "vertex at the shading point"}


def reference_solid_angle(name, a, b, c):
    """The solid angle of hard case ``name`` by a method independent of the code's
    Van Oosterom-Strackee formula: 0 by geometry; for triangles far smaller than their
    distance the planar limit area |cos| / d^2 (relative error ~ (size / d)^2 < 1e-11);
    for slivers, large triangles and triangles seen from afar at a grazing angle a
    quadrature of h / r^3 over the triangle; else (near 2 pi and pi) Girard's spherical
    excess."""
    if name in ZERO_SOLID_ANGLE:
        return 0.0
    if name in ("tiny 1e-12 sr", "far 1e6"):
        n = np.cross(b - a, c - a)
        g = (a + b + c) / 3
        return 0.5 * abs(n @ g) / np.linalg.norm(g) ** 3
    if name in ("nearly collinear", "large and close", "hair above plane, outside"):
        from scipy import integrate
        h = -a[2]
        assert b[2] == c[2] == -h                # the triangle lies in the plane z = -h
        pts = [a[:2], b[:2], c[:2]]
        e1, e2 = pts[1] - pts[0], pts[2] - pts[0]
        jac = abs(e1[0] * e2[1] - e1[1] * e2[0])

        def f(t, s):                             # (s, t) barycentric, t <= 1 - s
            x, y = pts[0] + s * e1 + t * e2
            return h / (x * x + y * y + h * h) ** 1.5
        val, err = integrate.dblquad(f, 0, 1, 0, lambda s: 1 - s, epsabs=0, epsrel=1e-12)
        return val * jac
    return girard_solid_angle(a, b, c)


# relative agreement of the code's solid angle with the independent reference: float64
# to the reference's own accuracy; float32 to the trust criterion of
# experiments/measure_spherical_thresholds.py, inside the trusted range only
OMEGA_RTOL = {"f64": 1e-9, "f32": 1e-4}


@pytest.mark.parametrize("precision", PRECISIONS)
@pytest.mark.parametrize("name", list(HARD))
def test_hard_case_is_finite_pdf_exact_and_directions_hit(precision, name):
    tri = HARD[name]
    u = u_grid_with_edges(2000, 9)
    if precision == "f64":
        u = np.where(u == ONE_F32, ONE_F64, u.astype(np.float64))
    args = as_inputs(precision, *tri) + ([u] if precision == "f64" else [jit2(u)])
    w, pdf = st.sample_spherical_triangle(*args)
    w, pdf = host(w), host(pdf)
    back = host(st.invert_spherical_triangle(*args[:3], jit3(w) if precision == "f32" else w))
    assert np.all(np.isfinite(w)) and np.all(np.isfinite(pdf)) and np.all(np.isfinite(back))
    a, b, c = exact(*tri)
    ref = reference_solid_angle(name, a, b, c)
    if ref == 0.0:
        assert np.all(pdf == 0.0)
        return
    omega = float(st.spherical_triangle_solid_angle(a, b, c))
    assert omega == pytest.approx(ref, rel=OMEGA_RTOL["f64"])
    if precision == "f32":
        omega32 = float(host(st.spherical_triangle_solid_angle(*as_inputs("f32", *tri)))[0])
        if st.MIN_SOLID_ANGLE_F32 <= ref <= st.MAX_SOLID_ANGLE_F32:
            assert omega32 == pytest.approx(ref, rel=OMEGA_RTOL["f32"])
    # pdf = 1 / Omega, the float64 solid angle of the same input floats
    np.testing.assert_allclose(pdf * omega, 1.0, rtol=PDF_RTOL[precision])
    assert outside_angle(a, b, c, w).max() <= EDGE_TOL[precision]


@pytest.mark.parametrize("name", list(HARD))
def test_hard_case_sample_triangle_follows_the_rule(name):
    tri = HARD[name]
    x = np.zeros(3)
    u = u_grid_with_edges(2000, 10)
    args = as_inputs("f32", *tri, x, u)
    w, pdf, dist, used = (host(v) for v in st.sample_triangle(*args))
    a, b, c = exact(*tri)
    omega32 = float(host(st.spherical_triangle_solid_angle(*as_inputs("f32", *tri)))[0])
    trusted = st.MIN_SOLID_ANGLE_F32 <= omega32 <= st.MAX_SOLID_ANGLE_F32
    assert np.all(used.astype(bool) == trusted)
    assert np.all(np.isfinite(w)) and np.all(np.isfinite(pdf)) and np.all(np.isfinite(dist))
    live = pdf > 0
    if reference_solid_angle(name, a, b, c) == 0.0:
        assert not live.any()
        return
    assert live.all()
    assert outside_angle(a, b, c, w[live]).max() <= EDGE_TOL["f32"]
    if not trusted:
        # area pdf = dist^2 / (area |cos theta_light|), recomputed in float64
        n = np.cross(b - a, c - a)
        expected = 2 * dist[live] ** 2 / np.abs(w[live] @ n)
        np.testing.assert_allclose(pdf[live], expected, rtol=1e-4)
    # the distance reaches the triangle's plane
    n = np.cross(b - a, c - a)
    hit = dist[live, None] * w[live]
    np.testing.assert_allclose((hit - a) @ n / np.linalg.norm(n), 0.0,
                               atol=1e-5 * max(1.0, np.abs(a).max()))


def test_fallback_thresholds_are_ordered_and_inside_zero_two_pi():
    for lo, hi in ((st.MIN_SOLID_ANGLE_F32, st.MAX_SOLID_ANGLE_F32),
                   (st.MIN_SOLID_ANGLE_F64, st.MAX_SOLID_ANGLE_F64)):
        assert 0 < lo < hi < 2 * math.pi
    assert st.MIN_SOLID_ANGLE_F64 < st.MIN_SOLID_ANGLE_F32
    assert st.MAX_SOLID_ANGLE_F64 > st.MAX_SOLID_ANGLE_F32


# ---------------------------------------------------------------------------------------
# unbiasedness against Lambert's closed form

def _irradiance_estimate(precision, tri, x, strategy, n, seed):
    u = np.random.default_rng(seed).random((n, 2))
    args = as_inputs(precision, *tri, x, u)
    w, pdf, _, used = (host(v) for v in st.sample_triangle(*args, strategy=strategy))
    f = np.where(pdf > 0, np.maximum(w[:, 2], 0.0) / np.where(pdf > 0, pdf, 1.0), 0.0)
    return f.mean(), f.std() / math.sqrt(n), used


@pytest.mark.parametrize("precision", PRECISIONS)
@pytest.mark.parametrize("strategy", st.STRATEGIES)
@pytest.mark.parametrize("case", ["ordinary", "large close", "tiny (falls back)"])
def test_irradiance_estimate_is_unbiased(precision, strategy, case):
    # A diffuse receiver at x with normal +z under a unit-radiance triangle light. The
    # estimate must match Lambert's formula within 5 standard errors (two-sided normal
    # tail 6e-7) plus the float32 pdf error (2e-6 relative).
    tri = {"ordinary": np.array([[-0.5, -0.4, 1.0], [0.8, -0.2, 1.3], [0.1, 0.9, 0.8]]),
           "large close": np.array([[-6.0, -5.0, 0.3], [7.0, -4.0, 0.3], [0.5, 8.0, 0.3]]),
           "tiny (falls back)": np.array([[0.0, 0.0, 3000.0], [1.0, 0.0, 3000.0],
                                          [0.0, 1.0, 3000.0]])}[case]
    x = np.array([0.1, -0.2, 0.0])
    est, err, used = _irradiance_estimate(precision, tri, x, strategy, 1 << 17, 11)
    ref = float(polygon_irradiance(np.array(exact(*tri)), exact(x)[0], [0, 0, 1]))
    assert abs(est - ref) <= 5 * err + 2e-6 * ref
    if case == "tiny (falls back)" and precision == "f32":
        assert not used.any()          # Omega = 5.6e-8 < MIN_SOLID_ANGLE_F32
    if case == "ordinary" and strategy == "solid_angle":
        assert used.all()


# ---------------------------------------------------------------------------------------
# Dr.Jit: kernels, symbolic loops, Mitsuba types

def test_traces_inside_a_symbolic_loop():
    a, b, c = (jit3(v) for v in ORDINARY)

    def body(i, acc):
        u = Array2f(Float(i) * 0.125 + 0.03, 0.6)
        w, pdf = st.sample_spherical_triangle(a, b, c, u)
        back = st.invert_spherical_triangle(a, b, c, w)
        d, p, dist, used = st.sample_triangle(a, b, c, Array3f(0, 0, 0), u)
        return i + 1, acc + back[0] + w[2] * pdf + dist * 0

    i, acc = dr.while_loop((UInt32(0), Float(0)), lambda i, acc: i < 8, body)
    expected = sum(0.125 * k + 0.03 for k in range(8))
    w, pdf = st.sample_spherical_triangle(*ORDINARY, [[0.125 * k + 0.03, 0.6] for k in range(8)])
    expected += float((w[:, 2] * pdf).sum())
    assert float(acc[0]) == pytest.approx(expected, rel=1e-5)


def test_accepts_mitsuba_vector_types():
    mi = pytest.importorskip("mitsuba")
    use_variant("llvm_ad_rgb")   # checks libLLVM before Mitsuba can abort; maps the backend
    a, b, c = (mi.Vector3f(*map(float, v)) for v in ORDINARY)
    w, pdf = st.sample_spherical_triangle(a, b, c, mi.Point2f(0.25, 0.75))
    assert isinstance(w, mi.Vector3f) and isinstance(pdf, mi.Float)
    ref, ref_pdf = st.sample_spherical_triangle(*ORDINARY, [0.25, 0.75])
    np.testing.assert_allclose(np.ravel(np.array(w)), ref, atol=1e-6)
    assert float(pdf[0]) == pytest.approx(float(ref_pdf), rel=1e-6)
    d, p, dist, used = st.sample_triangle(mi.Point3f(*map(float, ORDINARY[0])),
                                          mi.Point3f(*map(float, ORDINARY[1])),
                                          mi.Point3f(*map(float, ORDINARY[2])),
                                          mi.Point3f(0.0), mi.Point2f(0.25, 0.75))
    assert bool(used[0]) and float(p[0]) == pytest.approx(float(ref_pdf), rel=1e-6)


# ---------------------------------------------------------------------------------------
# bad input

def test_bad_input_raises_value_error_naming_the_parameter():
    with pytest.raises(ValueError, match="strategy"):
        st.sample_triangle(*ORDINARY, np.zeros(3), [0.5, 0.5], strategy="cosine")
    with pytest.raises(ValueError, match="u must have shape"):
        st.sample_spherical_triangle(*ORDINARY, [0.5, 0.5, 0.5])
    with pytest.raises(ValueError, match="b must have shape"):
        st.spherical_triangle_solid_angle(ORDINARY[0], [1.0, 2.0], ORDINARY[2])
    with pytest.raises(ValueError, match="broadcast"):
        st.sample_spherical_triangle(np.tile(ORDINARY[0], (4, 1)), *ORDINARY[1:], np.zeros((3, 2)))
