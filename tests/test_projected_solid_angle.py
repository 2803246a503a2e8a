"""Projected-solid-angle sampling (lowdisc.sampling.projected_solid_angle and the light
shapes' ``sample_projected``/``pdf_projected``): its total is Lambert's irradiance, its
samples have density cos(theta) / PSA (a chi-square that plain solid-angle sampling fails),
a diffuse receiver's estimate is exact per sample, the map is monotone in each coordinate,
and hard geometry gives finite, consistent, unbiased results in float32 and float64."""

import math

import numpy as np
import pytest
from conftest import jit_variant, use_variant
from scipy import stats

from lowdisc.sampling import projected_solid_angle as psa
from lowdisc.sampling.polygon_irradiance import polygon_irradiance
from lowdisc.sampling.spherical_triangle import sample_spherical_triangle


def random_polygon(rng, corners):
    """Vertices (corners, 3) relative to the shading point: a random triangle, or a
    random rectangle (perpendicular edges), about 1 away, anywhere around."""
    if corners == 3:
        return rng.normal(size=(3, 3))
    c, e1, e2 = rng.normal(size=(3, 3))
    e2 = e2 - e1 * (e1 @ e2) / (e1 @ e1)
    return np.array([c, c + e1, c + e1 + e2, c + e2])


def unit(v):
    return v / np.linalg.norm(v)


def horizon_crossing_triangle():
    return np.array([[-1.0, -0.5, 0.6], [1.5, -0.4, -0.5], [0.2, 1.2, 0.4]])


def zenith_inside_triangle():
    return np.array([[-1.0, -1.0, 0.5], [1.5, -0.6, 0.8], [0.1, 1.4, 0.3]])


@pytest.mark.parametrize("corners", [3, 4])
def test_total_is_lamberts_irradiance(corners):
    """Over random polygons in every position (crossing the horizon, behind the
    receiver, zenith inside), the PSA equals polygon_irradiance to 1e-10 relative."""
    rng = np.random.default_rng(corners)
    for _ in range(200):
        v = random_polygon(rng, corners)
        n = unit(rng.normal(size=3))
        ours = psa.projected_solid_angle(list(v), n)
        ref = polygon_irradiance(v, np.zeros(3), n)
        assert abs(ours - ref) <= 1e-10 * max(ref, 1e-3), (v, n, ours, ref)


def test_named_cases_cross_the_horizon_and_contain_the_zenith():
    """The two fixed cases are what their names say (so the tests using them can fail)."""
    z = np.array([0.0, 0.0, 1.0])
    h = horizon_crossing_triangle()
    assert (h[:, 2] > 0).any() and (h[:, 2] < 0).any()
    v = zenith_inside_triangle()
    det = np.linalg.det(v)
    g = [np.cross(v[k], v[(k + 1) % 3]) * np.sign(det) for k in range(3)]
    assert all(gk @ z > 0 for gk in g)


def _sub_triangles(v, levels):
    """The triangle split into 4^levels congruent sub-triangles (barycentric grid)."""
    tris = [v]
    for _ in range(levels):
        out = []
        for a, b, c in tris:
            ab, bc, ca = (a + b) / 2, (b + c) / 2, (c + a) / 2
            out += [np.array(t) for t in ((a, ab, ca), (ab, b, bc), (ca, bc, c), (ab, bc, ca))]
        tris = out
    return tris


def _cell_of(directions, tris):
    """Index of the sub-triangle (cone) each direction lies in, -1 if none."""
    cell = np.full(len(directions), -1)
    for k, t in enumerate(tris):
        m = np.linalg.inv(t.T)                  # direction = t.T @ weights
        w = directions @ m.T
        inside = (w >= -1e-12).all(axis=1)
        cell[inside & (cell < 0)] = k
    return cell


@pytest.mark.parametrize("case", ["above", "horizon", "zenith"])
def test_density_is_cosine_over_psa_chi_square(case):
    """Directions binned by 64 sub-triangles of the light: the counts follow each cell's
    share of the PSA (polygon_irradiance of the cell: independent of the sampler); the
    same test rejects uniform solid-angle sampling (Arvo) of the same light."""
    v = {"above": np.array([[0.2, -0.3, 1.0], [1.8, 0.1, 0.4], [0.1, 1.5, 0.3]]),
         "horizon": horizon_crossing_triangle(), "zenith": zenith_inside_triangle()}[case]
    n = np.array([0.0, 0.0, 1.0])
    tris = _sub_triangles(v, 3)
    expected = np.array([polygon_irradiance(t, np.zeros(3), n) for t in tris])
    expected /= expected.sum()
    keep = expected > 2e-4
    u = np.random.default_rng(11).random((40000, 2))
    d, pdf, total = psa.sample_projected_polygon(list(v), n, u)
    assert np.all(d[:, 2] >= 0)
    np.testing.assert_allclose(pdf, d[:, 2] / total, rtol=1e-12)

    def p_value(directions):
        counts = np.bincount(_cell_of(directions, tris) + 1, minlength=len(tris) + 1)
        assert counts[0] < 1e-3 * len(directions)      # outside every cell: rounding only
        obs = counts[1:][keep]
        exp = expected[keep] / expected[keep].sum() * obs.sum()
        return stats.chisquare(obs, exp).pvalue

    assert p_value(d) > 1e-3
    if case == "above":         # solid-angle sampling of a light wholly above the receiver
        d_sa, _ = sample_spherical_triangle(v[0], v[1], v[2], u)
        assert p_value(d_sa) < 1e-6


def _well_conditioned(rng, corners, count):
    """Polygons wholly above the receiver (elevations of their corners above ~10
    degrees), PSA well inside the float32 trusted range."""
    out = []
    while len(out) < count:
        v = random_polygon(rng, corners)
        v[:, 2] = np.abs(v[:, 2])
        if corners == 4 and not (v[:, 2] > 0).all():
            continue
        v = v + np.array([0, 0, 0.4])
        if corners == 4:        # keep it a rectangle: lift it as a whole, rebuilt
            c, e1, e2 = v[0], v[1] - v[0], v[3] - v[0]
            e2 = e2 - e1 * (e1 @ e2) / (e1 @ e1)
            v = np.array([c, c + e1, c + e1 + e2, c + e2])
        elev = v[:, 2] / np.linalg.norm(v, axis=1)
        total = polygon_irradiance(v, np.zeros(3), [0, 0, 1])
        if elev.min() > 0.17 and 1e-2 < total < 2.5:
            out.append(v)
    return out


@pytest.mark.parametrize("corners", [3, 4])
def test_diffuse_receiver_estimate_is_exact_float64(corners):
    """cos(theta) / pdf, the estimate of a unit-radiance light's irradiance, equals the
    exact value for every sample (1e-10 relative)."""
    rng = np.random.default_rng(20 + corners)
    u = rng.random((500, 2))
    for v in _well_conditioned(rng, corners, 10):
        n = np.array([0.0, 0.0, 1.0])
        d, pdf, _ = psa.sample_projected_polygon(list(v), n, u)
        exact = polygon_irradiance(v, np.zeros(3), n)
        np.testing.assert_allclose(d[:, 2] / pdf, exact, rtol=1e-10)


@pytest.mark.parametrize("corners", [3, 4])
def test_diffuse_receiver_estimate_is_exact_float32(corners):
    """The same in the integrator's float32 kernel types, the cosine taken from the
    returned direction as a BSDF would (1e-5 relative)."""
    use_variant(jit_variant("rgb"))
    import mitsuba as mi
    rng = np.random.default_rng(30 + corners)
    u = rng.random((2, 4000)).astype(np.float32)
    for v in _well_conditioned(rng, corners, 6):
        v = v.astype(np.float32).astype(np.float64)
        rot = np.linalg.qr(rng.normal(size=(3, 3)))[0]        # an arbitrary normal
        vw, n = v @ rot.T, rot[:, 2]
        verts = [mi.Vector3f(*map(float, p)) for p in vw]
        nv = mi.Vector3f(*map(float, n))
        d, pdf, _ = psa.sample_projected_polygon(verts, nv, mi.Point2f(u[0], u[1]))
        d, pdf = np.array(d).T, np.array(pdf)
        exact = polygon_irradiance(vw, np.zeros(3), n)
        est = (d @ n.astype(np.float32)) / pdf
        assert np.isfinite(est).all()
        np.testing.assert_allclose(est, exact, rtol=1e-5)


@pytest.mark.parametrize("case", ["above", "horizon", "zenith"])
def test_map_is_monotone_in_each_coordinate(case):
    """Along a line of increasing u0 (u1 fixed) the azimuth never turns back (beyond the
    solver's 1e-9 rad), along increasing u1 (u0 fixed) sin^2(theta) never decreases: the
    map keeps the sampler's strata in order."""
    v = {"above": np.array([[0.2, -0.3, 1.0], [1.8, 0.1, 0.4], [0.1, 1.5, 0.3]]),
         "horizon": horizon_crossing_triangle(), "zenith": zenith_inside_triangle()}[case]
    n = np.array([0.0, 0.0, 1.0])
    t = np.linspace(0.0, 1.0 - 1e-12, 2001)
    for fixed in (0.05, 0.5, 0.95):
        d, _, _ = psa.sample_projected_polygon(list(v), n, np.stack([t, np.full_like(t, fixed)], 1))
        turn = np.arctan2(d[:-1, 0] * d[1:, 1] - d[:-1, 1] * d[1:, 0],
                          d[:-1, 0] * d[1:, 0] + d[:-1, 1] * d[1:, 1])
        assert turn.min() > -1e-9
        d, _, _ = psa.sample_projected_polygon(list(v), n, np.stack([np.full_like(t, fixed), t], 1))
        r2 = d[:, 0] ** 2 + d[:, 1] ** 2
        assert np.diff(r2).min() >= -1e-15


def test_solver_inverts_the_azimuth_cdf():
    """The sampled azimuth satisfies cdf(phi) = u0 to 1e-9 over random polygons (the
    fixed iteration count is enough for float64)."""
    rng = np.random.default_rng(5)
    for k in range(40):
        v = random_polygon(rng, 3 + k % 2)
        n = unit(rng.normal(size=3))
        if polygon_irradiance(v, np.zeros(3), n) < 1e-6:
            continue
        poly, _ = psa._prepare([tuple(p) for p in v], tuple(n))
        u0 = rng.random(500)
        phi = poly.solve_phi(u0, psa.ITERATIONS_F64, 2.2e-16)
        np.testing.assert_allclose(poly.cdf(phi) / poly.psa, u0, atol=1e-9)


# ---------------------------------------------------------------------------------------
# hard cases through the light-shape records (float32 kernel and float64 kernel types)

def hard_cases():
    """(name, record name, p0, e1, e2, x, normal): float64 geometry of hard cases."""
    z = np.array([0.0, 0.0, 1.0])
    cases = []
    for shape in ("triangle", "rectangle"):
        def add(name, p0, e1, e2, n=z):
            e1, e2 = np.array(e1, float), np.array(e2, float)
            if shape == "rectangle":
                # a rectangle's edges are perpendicular (the solid-angle fallback, Urena
                # et al.'s sampler, assumes it: on a parallelogram it misses the light)
                e2 = e2 - e1 * (e1 @ e2) / (e1 @ e1)
            cases.append((f"{shape}-{name}", shape, np.array(p0, float), e1, e2,
                          np.zeros(3), unit(np.array(n, float))))
        add("tiny-1e-12sr", [0.3, 0.2, 1.0], [1e-6, 0, 0], [0, 1e-6, 0])
        add("far", [3e3, 1e3, 2e3], [1.0, 0, 0], [0, 1.0, 0.3])
        add("sliver", [-0.5, 0.3, 0.8], [1.5, 0.02, 0], [0.0, 1e-3, 1e-4])
        add("grazing", [-0.5, 0.5, 1e-4], [1.0, 0, 0], [0, 0.5, 0])
        add("edge-on", [0.5, -0.5, 0.2], [0.5, 0, 0], [0, 1.0, 1e-6])
        add("horizon-crossing", [-1.0, 0.5, -0.3], [2.0, 0, 0.1], [0, 0.2, 0.9])
        add("zenith-inside", [-1.0, -1.0, 0.5], [2.0, 0, 0], [0, 2.0, 0])
        add("near-hemisphere", [-300.0, -300.0, 1e-2], [600, 0, 0], [0, 600, 0])
        add("behind", [-0.5, -0.5, -0.5], [1.0, 0, 0], [0, 1.0, 0])
    return cases


HARD = hard_cases()


@pytest.mark.parametrize("case", HARD, ids=[c[0] for c in HARD])
def test_hard_cases_float64_finite_and_exact_where_trusted(case):
    """numpy float64: no NaN or infinity, the pdf is cos / PSA of the returned direction,
    directions stay above the horizon, and where float64 is trusted each sample's
    estimate cos / pdf is the PSA (1e-8), itself Lambert's value (the fallback is the solid-angle sampler,
    tested in test_spherical_*)."""
    name, record_name, p0, e1, e2, x, n = case
    corners = np.array([p0, p0 + e1, p0 + e2] if record_name == "triangle"
                       else [p0, p0 + e1, p0 + e1 + e2, p0 + e2]) - x
    u = np.random.default_rng(4).random((4000, 2))
    d, pdf, total = psa.sample_projected_polygon(list(corners), n, u)
    assert np.isfinite(d).all() and np.isfinite(pdf).all() and np.isfinite(total).all()
    exact = polygon_irradiance(corners, np.zeros(3), n)
    # both Lambert sums cancel for tiny or grazing lights (edge terms ~ the angular size,
    # the total ~ its square): 1e-5 relative covers 1e-12 sr; elsewhere see
    # test_total_is_lamberts_irradiance (1e-10)
    np.testing.assert_allclose(total, exact, rtol=1e-5, atol=1e-300)
    np.testing.assert_allclose(pdf, psa.pdf_direction(total, n, d.T), rtol=1e-12)
    trusted = psa.psa_trusted(total, True)
    if trusted.any():
        assert (d @ n >= 0).all()
        np.testing.assert_allclose((d @ n / pdf)[trusted], total[trusted], rtol=1e-8)


@pytest.mark.parametrize("precision", ["f32"])
@pytest.mark.parametrize("case", HARD, ids=[c[0] for c in HARD])
def test_hard_cases_finite_consistent_unbiased(case, precision):
    """No NaN or infinity; the returned pdf equals pdf_projected of the sampled point;
    the estimate of the PSA (cos / pdf over the samples that hit the light above the
    horizon) is within 5 standard errors (plus float rounding) of Lambert's value, with
    PSA sampling where trusted and the solid-angle / area fallback elsewhere."""
    name, record_name, p0, e1, e2, x, n = case
    use_variant(jit_variant("rgb"))
    import drjit as dr
    import mitsuba as mi
    from lowdisc.sampling import light_shapes
    record = {"triangle": light_shapes.TRIANGLE, "rectangle": light_shapes.RECTANGLE}[record_name]
    vec = lambda a: mi.Vector3f(*map(float, a))      # noqa: E731
    P0, E1, E2, X, N = map(vec, (p0, e1, e2, x, n))
    m = 20000
    u = np.random.default_rng(3).random((2, m))
    pair = mi.Point2f(u[0], u[1])
    d, pdf, dist, used = record.sample_projected(P0, E1, E2, X, N, pair)
    point = X + d * dist
    back = record.pdf_projected(P0, E1, E2, X, N, point)
    hit, _ = record.hit(P0, E1, E2, X, d, 1e-3)
    d_h, pdf_h, back_h = np.array(d).T, np.array(pdf), np.array(back)
    hit_h = np.array(hit)
    assert np.isfinite(d_h).all() and np.isfinite(pdf_h).all() and (pdf_h >= 0).all()
    assert np.isfinite(back_h).all()
    ok = pdf_h > 0
    # PSA lanes: the density of the returned direction; fallback lanes: the area density
    # of a point rebuilt from a float32 distance to a light 1e-6 across (1% in float32)
    used_h = np.array(used)
    for lanes, rtol in ((used_h, 2e-3 if precision == "f32" else 1e-8),
                        (~used_h, 2e-2 if precision == "f32" else 1e-6)):
        sel = ok & hit_h & lanes
        np.testing.assert_allclose(back_h[sel], pdf_h[sel], rtol=rtol)
    corners = np.array([p0, p0 + e1, p0 + e2] if record_name == "triangle"
                       else [p0, p0 + e1, p0 + e1 + e2, p0 + e2])
    exact = polygon_irradiance(corners, x, n)
    cos = d_h @ n
    est = np.where(ok & hit_h & (cos > 0), cos / np.where(ok, pdf_h, 1.0), 0.0)
    se = est.std() / math.sqrt(m)
    float_tol = (1e-3 if precision == "f32" else 1e-9) * exact
    assert abs(est.mean() - exact) <= 5 * se + float_tol + 1e-30, \
        (name, est.mean(), exact, se, np.array(used).mean())


def test_trust_rule_uses_psa_where_it_should():
    """The fallback is taken where the rule says and only there: a moderate light uses
    PSA sampling on every lane, a 1e-12 sr one never does in float32."""
    use_variant(jit_variant("rgb"))
    import mitsuba as mi
    from lowdisc.sampling import light_shapes
    vec = lambda a: mi.Vector3f(*map(float, a))      # noqa: E731
    u = mi.Point2f(np.full(4, 0.3), np.full(4, 0.6))
    z, o = vec([0, 0, 1]), vec([0, 0, 0])
    _, _, _, used = light_shapes.TRIANGLE.sample_projected(
        vec([0.2, 0.1, 1.0]), vec([1, 0, 0]), vec([0, 1, 0]), o, z, u)
    assert np.array(used).all()
    _, _, _, used = light_shapes.TRIANGLE.sample_projected(
        vec([0.3, 0.2, 1.0]), vec([1e-6, 0, 0]), vec([0, 1e-6, 0]), o, z, u)
    assert not np.array(used).any()
    assert psa.psa_trusted(np.array([1.0]), True).all()
    assert not psa.psa_trusted(np.array([psa.MIN_PSA_F32 / 2]), False).any()


@pytest.mark.parametrize("height", [1e-4, 1e-2])
def test_quad_crossing_the_horizon_four_times(height):
    """A quad whose corners alternate above and below the receiver's plane (what rounding
    makes of a light lying in that plane, e.g. a ceiling beside its light) has two exit
    crossings, each closed by its own horizon edge: the PSA is Lambert's value (1e-9
    relative) and samples are finite directions above the horizon with density cos / PSA
    (float64)."""
    v = np.array([(1, 0, height), (2, 0, -height), (2, 1, height), (1, 1, -height)], float)
    assert np.sum(v[:, 2] > 0) == 2 and v[0, 2] > 0 > v[1, 2]
    n = np.array([0.0, 0.0, 1.0])
    exact = polygon_irradiance(v, np.zeros(3), n)
    total = psa.projected_solid_angle(list(v), n)
    assert exact > 0
    np.testing.assert_allclose(total, exact, rtol=1e-9)
    u = np.random.default_rng(8).random((2000, 2))
    d, pdf, _ = psa.sample_projected_polygon(list(v), n, u)
    assert np.isfinite(d).all() and (pdf > 0).all() and (d[:, 2] >= 0).all()
    np.testing.assert_allclose(d[:, 2] / pdf, exact, rtol=1e-8)
