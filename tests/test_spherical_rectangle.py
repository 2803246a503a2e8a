"""Spherical-rectangle sampling (Urena-Fajardo-King map, robust form): solid angle,
uniformity, inverse, stratification, hard cases and the area-sampling fallback, in float64
(numpy) and float32 (Dr.Jit, llvm backend)."""

import math

import drjit as dr
import numpy as np
import pytest
from conftest import use_variant
from spherical_common import (EDGE_TOL, ONE_F32, ONE_F64, PDF_RTOL, PRECISIONS, Array2f,
                              Float, UInt32, as_inputs, exact, host, jit2, jit3,
                              u_grid_with_edges)
from scipy import stats

from lowdisc.sampling.polygon_irradiance import polygon_irradiance
from lowdisc.sampling import spherical_rectangle as sr


def corner_formula_solid_angle(x0, x1, y0, y1, h):
    """Independent reference: inclusion-exclusion of the solid angle of the rectangle
    [0, x] x [0, y] at height h seen from the origin's foot, atan(xy / (h r))."""
    f = lambda x, y: math.atan2(x * y, h * math.sqrt(x * x + y * y + h * h))
    return f(x1, y1) - f(x0, y1) - f(x1, y0) + f(x0, y0)


def corner_formula_error(x0, x1, y0, y1, h):
    """Rounding bound of that reference: it cancels four O(1) angles (float64)."""
    f = lambda x, y: abs(math.atan2(x * y, h * math.sqrt(x * x + y * y + h * h)))
    return 8 * 2.2e-16 * (f(x1, y1) + f(x0, y1) + f(x1, y0) + f(x0, y0) + 1e-300)


def local(corner, ex, ey, point):
    """(x0, x1, y0, y1, h) of an axis-aligned-in-its-frame rectangle, float64."""
    xh, yh = ex / np.linalg.norm(ex), ey / np.linalg.norm(ey)
    d = corner - point
    x0, y0 = d @ xh, d @ yh
    return x0, x0 + np.linalg.norm(ex), y0, y0 + np.linalg.norm(ey), abs(d @ np.cross(xh, yh))


def outside_angle(corner, ex, ey, point, w):
    """Angle (rad) by which each direction lies outside the rectangle's four edge planes
    (normals c_i x e_i from the exact edges): the ray-rectangle test, as an angle."""
    c0 = corner - point
    corners = [c0, c0 + ex, c0 + ex + ey, c0 + ey]
    normals = [np.cross(c, e) for c, e in zip(corners, (ex, ey, -ex, -ey))]
    side = np.sign(normals[0] @ corners[2])
    worst = np.zeros(len(w))
    for n in normals:
        worst = np.maximum(worst, -(w @ (side * n / np.linalg.norm(n))))
    return np.maximum(worst, 0.0)


# A tilted 1.5 x 0.75 rectangle below the shading point: corner, ex, ey, shading point.
# ex.ey = 0 exactly in float32 (dyadic components); the sampler assumes perpendicular
# edges, and float32 rounding of a rotated pair would shear it by ~1e-8.
ORDINARY = (np.array([-0.6, -0.7, -1.1]), np.array([0.5, 1.0, 1.0]),
            np.array([0.5, 0.25, -0.5]), np.zeros(3))


# ---------------------------------------------------------------------------------------
# solid angle

def test_solid_angle_matches_corner_formula():
    rng = np.random.default_rng(1)
    for _ in range(50):
        x0, y0 = rng.normal(size=2)
        lx, ly, h = rng.uniform(0.1, 2.0, size=3)
        om = sr.spherical_rectangle_solid_angle([x0, y0, -h], [lx, 0, 0], [0, ly, 0], [0, 0, 0])
        assert om == pytest.approx(corner_formula_solid_angle(x0, x0 + lx, y0, y0 + ly, h),
                                   rel=1e-10)


def test_solid_angle_is_the_same_from_either_side_and_in_any_frame():
    om = sr.spherical_rectangle_solid_angle(*ORDINARY)
    ref = corner_formula_solid_angle(*local(*ORDINARY))
    assert om == pytest.approx(ref, rel=1e-12)
    corner, ex, ey, x = ORDINARY
    n = np.cross(ex, ey)
    mirrored = x + 2 * ((corner - x) @ n) / (n @ n) * n       # reflected through the plane
    assert sr.spherical_rectangle_solid_angle(corner, ey, ex, mirrored) == pytest.approx(
        om, rel=1e-12)


def test_solid_angle_float32_keeps_relative_precision_for_tiny_and_far():
    for size, dist in ((1e-6, 1.0), (1.0, 1e6), (1e-3, 1e3)):
        geom = ([-0.3 * size, -0.2 * size, -dist], [size, 0, 0], [0, size, 0], [0, 0, 0])
        ref = corner_formula_solid_angle(*local(*exact(*geom)))
        for precision in PRECISIONS:
            om = host(sr.spherical_rectangle_solid_angle(*as_inputs(precision, *geom)))
            om = float(np.ravel(om)[0])
            assert om == pytest.approx(ref, rel=2e-6)


# ---------------------------------------------------------------------------------------
# the map

@pytest.mark.parametrize("precision", PRECISIONS)
def test_samples_hit_the_rectangle_with_pdf_one_over_omega(precision):
    u = u_grid_with_edges(20000, 3)
    w, pdf = (host(v) for v in sr.sample_spherical_rectangle(*as_inputs(precision, *ORDINARY, u)))
    geom = exact(*ORDINARY)
    omega = corner_formula_solid_angle(*local(*geom))
    assert np.all(np.isfinite(w)) and np.all(np.isfinite(pdf))
    np.testing.assert_allclose(np.linalg.norm(w, axis=1), 1.0, rtol=1e-6)
    np.testing.assert_allclose(pdf * omega, 1.0, rtol=PDF_RTOL[precision])
    assert outside_angle(*geom, w).max() <= EDGE_TOL[precision]


def _cell_of_hit(corner, ex, ey, point, w, levels):
    n = np.cross(ex, ey)
    t = ((corner - point) @ n) / (w @ n)
    hit = point + t[:, None] * w - corner
    s, q = hit @ ex / (ex @ ex), hit @ ey / (ey @ ey)
    i = np.clip(np.floor(s * levels), 0, levels - 1).astype(int)
    j = np.clip(np.floor(q * levels), 0, levels - 1).astype(int)
    return i * levels + j


@pytest.mark.parametrize("precision", PRECISIONS)
@pytest.mark.parametrize("case", ["ordinary", "large close"])
def test_chi_square_uniform_in_solid_angle(precision, case):
    # Bins: a 4 x 4 grid of sub-rectangles, expected counts from the corner formula (not
    # the code under test). With this fixed seed a correct sampler fails with probability
    # 1e-3 (the p-value is uniform under uniformity).
    geom = ORDINARY if case == "ordinary" else (np.array([-3.0, -2.5, -0.3]), np.array([6.0, 0, 0]),
                                                  np.array([0, 5.0, 0]), np.zeros(3))
    levels, n = 4, 160000
    u = np.random.default_rng(4).random((n, 2))
    w = host(sr.sample_spherical_rectangle(*as_inputs(precision, *geom, u))[0])
    g = exact(*geom)
    counts = np.bincount(_cell_of_hit(*g, w, levels), minlength=levels * levels)
    x0, x1, y0, y1, h = local(*g)
    xs, ys = np.linspace(x0, x1, levels + 1), np.linspace(y0, y1, levels + 1)
    omegas = np.array([corner_formula_solid_angle(xs[i], xs[i + 1], ys[j], ys[j + 1], h)
                       for i in range(levels) for j in range(levels)])
    assert stats.chisquare(counts, n * omegas / omegas.sum()).pvalue > 1e-3


@pytest.mark.parametrize("precision", PRECISIONS)
def test_inverse_round_trips(precision):
    # float64 within 1e-11; float32 within 2e-5 (measured ~1e-6).
    u = np.random.default_rng(5).random((20000, 2))
    args = as_inputs(precision, *ORDINARY, u)
    w, _ = sr.sample_spherical_rectangle(*args)
    back = host(sr.invert_spherical_rectangle(*args[:4], w))
    assert np.abs(back - np.asarray(u, np.float32)).max() <= (1e-11 if precision == "f64" else 2e-5)


def test_u_axes_follow_ex_and_ey():
    corner, ex, ey, x = ORDINARY
    w, _ = sr.sample_spherical_rectangle(*ORDINARY, [[0.0, 0.0], [ONE_F64, 0.0], [0.0, ONE_F64],
                                                     [ONE_F64, ONE_F64]])
    for k, p in enumerate((corner, corner + ex, corner + ey, corner + ex + ey)):
        np.testing.assert_allclose(w[k], (p - x) / np.linalg.norm(p - x), atol=1e-9)


@pytest.mark.parametrize("levels", [8, 32])
def test_stratification_survives_exactly_one_direction_per_stratum_image(levels):
    rng = np.random.default_rng(7)
    i, j = np.meshgrid(np.arange(levels), np.arange(levels), indexing="ij")
    u = (np.stack([i.ravel(), j.ravel()], 1) + rng.random((levels * levels, 2))) / levels
    w, _ = sr.sample_spherical_rectangle(*ORDINARY, u)
    cell = np.floor(sr.invert_spherical_rectangle(*ORDINARY, w) * levels).astype(int)
    counts = np.bincount(cell[:, 0] * levels + cell[:, 1], minlength=levels * levels)
    assert np.all(counts == 1)


def test_stratification_survives_in_float32():
    levels = 32
    i, j = np.meshgrid(np.arange(levels), np.arange(levels), indexing="ij")
    u = (np.stack([i.ravel(), j.ravel()], 1) + 0.5) / levels
    args = as_inputs("f32", *ORDINARY, u)
    w, _ = sr.sample_spherical_rectangle(*args)
    cell = np.floor(host(sr.invert_spherical_rectangle(*args[:4], w)) * levels).astype(int)
    counts = np.bincount(cell[:, 0] * levels + cell[:, 1], minlength=levels * levels)
    assert np.all(counts == 1)


@pytest.mark.parametrize("case", ["ordinary", "thin in x, off the foot", "thin in y, off the foot",
                                  "hair above the interior"])
def test_float32_samples_sit_where_the_exact_map_puts_them(case):
    # The float64 inverse of the float32 directions must return u: within 5e-4 (measured
    # at most 9e-5 for the thin slabs, 7e-7 for the others; the trusted-range criterion
    # of measure_spherical_thresholds.py is 1e-3 at the 99.9th percentile). Without the
    # Newton steps the thin slabs err by ~1e-3.
    corner, ex, ey = {"ordinary": ORDINARY[:3],
                      "thin in x, off the foot": ([-0.5, -0.3, -1.0], [1e-3, 0, 0], [0, 0.7, 0]),
                      "thin in y, off the foot": ([-0.5, 0.6, -1.0], [1.0, 0, 0], [0, 1e-3, 0]),
                      "hair above the interior": ([-0.4, -0.3, -1e-6], [1.0, 0, 0],
                                                  [0, 0.7, 0])}[case]
    u = u_grid_with_edges(20000, 12)
    w = host(sr.sample_spherical_rectangle(*as_inputs("f32", corner, ex, ey, np.zeros(3), u))[0])
    back = sr.invert_spherical_rectangle(*exact(corner, ex, ey, np.zeros(3)), w)
    assert np.abs(back - u).max() <= 5e-4


def test_inverse_of_directions_missing_the_rectangle_is_clamped_and_finite():
    w = np.random.default_rng(6).normal(size=(5000, 3))
    u = sr.invert_spherical_rectangle(*ORDINARY, w)
    assert np.all(np.isfinite(u)) and np.all((u >= 0) & (u <= 1))


# ---------------------------------------------------------------------------------------
# hard cases: (corner, ex, ey) seen from the origin; planes axis-aligned where the case is
# about the plane, so that the float32 inputs fix the height exactly

def _hard_cases():
    ex, ey = np.array([1.0, 0, 0]), np.array([0, 0.7, 0])
    return {
        "tiny 1e-12 sr": (np.array([-3e-7, -2e-7, -1.0]), ex * 1e-6, ey * 1e-6),
        "far 1e6": (np.array([-0.5, -0.35, -1e6]), ex, ey),
        "hair above interior": (np.array([-0.4, -0.3, -1e-6]), ex, ey),
        "hair above edge": (np.array([-0.3, 0.0, -1e-6]), ex, ey),
        "hair above corner": (np.array([0.0, 0.0, -1e-6]), ex, ey),
        "hair above plane, outside": (np.array([2.0, -0.3, -1e-6]), ex, ey),
        "in plane, outside": (np.array([2.0, -0.3, 0.0]), ex, ey),
        "in plane, inside": (np.array([-0.4, -0.3, 0.0]), ex, ey),
        "zero width": (np.array([-0.4, -0.3, -1.0]), ex * 0.0, ey),
        "thin": (np.array([-0.5, -0.3, -1.0]), ex, ey * 1e-5),
        "large and close": (np.array([-40.0, -30.0, -1.0]), ex * 80, ey * 90),
        "far off-axis": (np.array([1e3, -0.3, -1.0]), ex, ey),
    }


HARD = _hard_cases()


@pytest.mark.parametrize("precision", PRECISIONS)
@pytest.mark.parametrize("name", list(HARD))
def test_hard_case_is_finite_pdf_exact_and_directions_hit(precision, name):
    corner, ex, ey = HARD[name]
    x = np.zeros(3)
    u = u_grid_with_edges(2000, 9)
    if precision == "f64":
        u = np.where(u == ONE_F32, ONE_F64, u.astype(np.float64))
    args = as_inputs(precision, corner, ex, ey, x) + ([u] if precision == "f64" else [jit2(u)])
    w, pdf = (host(v) for v in sr.sample_spherical_rectangle(*args))
    back = host(sr.invert_spherical_rectangle(*args[:4], jit3(w) if precision == "f32" else w))
    assert np.all(np.isfinite(w)) and np.all(np.isfinite(pdf)) and np.all(np.isfinite(back))
    g = exact(corner, ex, ey, x)
    x0, x1, y0, y1, h = local(*g) if np.linalg.norm(g[1]) > 0 else (0, 0, 0, 0, 0)
    omega = corner_formula_solid_angle(x0, x1, y0, y1, h) if h > 0 and x1 > x0 else 0.0
    if omega == 0.0:
        assert np.all(pdf == 0.0)
        return
    ref_err = corner_formula_error(x0, x1, y0, y1, h) / omega
    np.testing.assert_allclose(pdf * omega, 1.0, rtol=PDF_RTOL[precision] + ref_err)
    assert outside_angle(*g, w).max() <= EDGE_TOL[precision]


@pytest.mark.parametrize("name", list(HARD))
def test_hard_case_sample_rectangle_follows_the_rule(name):
    corner, ex, ey = HARD[name]
    x = np.zeros(3)
    u = u_grid_with_edges(2000, 10)
    args = as_inputs("f32", corner, ex, ey, x, u)
    w, pdf, dist, used = (host(v) for v in sr.sample_rectangle(*args))
    omega32 = float(host(sr.spherical_rectangle_solid_angle(*args[:4]))[0])
    trusted = sr.MIN_SOLID_ANGLE_F32 <= omega32 <= sr.MAX_SOLID_ANGLE_F32
    assert np.all(used.astype(bool) == trusted)
    assert np.all(np.isfinite(w)) and np.all(np.isfinite(pdf)) and np.all(np.isfinite(dist))
    live = pdf > 0
    g = exact(corner, ex, ey, x)
    if not live.any():
        assert omega32 == 0.0 or np.linalg.norm(g[1]) == 0
        return
    assert outside_angle(*g, w[live]).max() <= EDGE_TOL["f32"]
    n = np.cross(g[1], g[2])
    if not trusted:
        np.testing.assert_allclose(pdf[live], dist[live] ** 2 / np.abs(w[live] @ n), rtol=1e-4)
    hit = dist[live, None] * w[live]
    np.testing.assert_allclose((hit - g[0]) @ n / np.linalg.norm(n), 0.0,
                               atol=1e-5 * max(1.0, np.abs(g[0]).max()))


def test_fallback_thresholds_are_ordered_and_inside_zero_two_pi():
    for lo, hi in ((sr.MIN_SOLID_ANGLE_F32, sr.MAX_SOLID_ANGLE_F32),
                   (sr.MIN_SOLID_ANGLE_F64, sr.MAX_SOLID_ANGLE_F64)):
        assert 0 < lo < hi < 2 * math.pi
    assert sr.MIN_SOLID_ANGLE_F64 < sr.MIN_SOLID_ANGLE_F32
    assert sr.MAX_SOLID_ANGLE_F64 > sr.MAX_SOLID_ANGLE_F32


# ---------------------------------------------------------------------------------------
# unbiasedness against Lambert's closed form

@pytest.mark.parametrize("precision", PRECISIONS)
@pytest.mark.parametrize("strategy", sr.STRATEGIES)
@pytest.mark.parametrize("case", ["ordinary", "large close", "tiny (falls back)"])
def test_irradiance_estimate_is_unbiased(precision, strategy, case):
    # Receiver at x (normal +z) under a unit-radiance rectangle light: within 5 standard
    # errors (two-sided normal tail 6e-7) plus the float32 pdf error.
    geom = {"ordinary": ([-0.6, -0.5, 1.0], [1.5, 0, 0], [0, 1.2, 0]),
            "large close": ([-6.0, -5.0, 0.3], [12.0, 0, 0], [0, 11.0, 0]),
            "tiny (falls back)": ([0.0, 0.0, 2e4], [1.0, 0, 0], [0, 1.0, 0])}[case]
    x = np.array([0.1, -0.2, 0.0])
    n = 1 << 17
    u = np.random.default_rng(11).random((n, 2))
    w, pdf, _, used = (host(v) for v in sr.sample_rectangle(*as_inputs(precision, *geom, x, u),
                                                             strategy=strategy))
    f = np.where(pdf > 0, np.maximum(w[:, 2], 0.0) / np.where(pdf > 0, pdf, 1.0), 0.0)
    corner, ex, ey = exact(*geom)
    poly = np.array([corner, corner + ex, corner + ex + ey, corner + ey])
    ref = float(polygon_irradiance(poly, exact(x)[0], [0, 0, 1]))
    assert abs(f.mean() - ref) <= 5 * f.std() / math.sqrt(n) + 2e-6 * ref
    if case == "tiny (falls back)" and precision == "f32":
        assert not used.any()               # Omega = 2.5e-9 < MIN_SOLID_ANGLE_F32
    if case == "ordinary" and strategy == "solid_angle":
        assert used.all()


# ---------------------------------------------------------------------------------------
# Dr.Jit and bad input

def test_traces_inside_a_symbolic_loop():
    corner, ex, ey, x = (jit3(v) for v in ORDINARY)

    def body(i, acc):
        u = Array2f(Float(i) * 0.125 + 0.03, 0.6)
        w, pdf = sr.sample_spherical_rectangle(corner, ex, ey, x, u)
        back = sr.invert_spherical_rectangle(corner, ex, ey, x, w)
        _, p, dist, _ = sr.sample_rectangle(corner, ex, ey, x, u)
        return i + 1, acc + back[0] + w[2] * pdf + 0 * dist

    _, acc = dr.while_loop((UInt32(0), Float(0)), lambda i, acc: i < 8, body)
    w, pdf = sr.sample_spherical_rectangle(*ORDINARY, [[0.125 * k + 0.03, 0.6] for k in range(8)])
    expected = sum(0.125 * k + 0.03 for k in range(8)) + float((w[:, 2] * pdf).sum())
    assert float(acc[0]) == pytest.approx(expected, rel=1e-5)


def test_mitsuba_types_in_a_loop_for_both_strategies():
    mi = pytest.importorskip("mitsuba")
    use_variant("llvm_ad_rgb")   # checks libLLVM before Mitsuba can abort; maps the backend
    corner, ex, ey, x = (mi.Point3f(*map(float, v)) for v in ORDINARY)
    results = {}
    for strategy in sr.STRATEGIES:
        def body(i, acc):
            u = mi.Point2f(mi.Float(i) * 0.2 + 0.1, 0.3)
            w, pdf, dist, used = sr.sample_rectangle(corner, ex, ey, x, u, strategy=strategy)
            return i + 1, acc + w[0] / pdf + dr.select(used, 1.0, 0.0)
        _, acc = dr.while_loop((mi.UInt32(0), mi.Float(0)), lambda i, acc: i < 4, body)
        results[strategy] = float(acc[0])
    u = np.array([[0.2 * k + 0.1, 0.3] for k in range(4)])
    for strategy, used in (("solid_angle", 1.0), ("area", 0.0)):
        w, pdf, _, _ = sr.sample_rectangle(*ORDINARY, u, strategy=strategy)
        assert results[strategy] == pytest.approx(float((w[:, 0] / pdf).sum()) + 4 * used, rel=1e-5)


def test_bad_input_raises_value_error_naming_the_parameter():
    corner, ex, ey, x = ORDINARY
    with pytest.raises(ValueError, match="perpendicular"):
        sr.sample_spherical_rectangle(corner, ex, ex + ey, x, [0.5, 0.5])
    with pytest.raises(ValueError, match="strategy"):
        sr.sample_rectangle(corner, ex, ey, x, [0.5, 0.5], strategy="uniform")
    with pytest.raises(ValueError, match="ey must have shape"):
        sr.spherical_rectangle_solid_angle(corner, ex, [1.0, 0.0], x)
