"""Lambert's closed-form irradiance from a polygon, horizon-clipped: against closed forms
for rectangles and disks, against Monte Carlo integration by area, and its edge cases."""

import math

import numpy as np
import pytest

from lowdisc.sampling.polygon_irradiance import polygon_irradiance


def corner_rectangle_irradiance(a, b, h):
    """Closed form (the classic differential-area-to-parallel-rectangle form factor times pi)
    for an a x b rectangle at height h with one corner straight above the receiver."""
    A, B = a / h, b / h
    return 0.5 * (A / math.sqrt(1 + A * A) * math.atan(B / math.sqrt(1 + A * A))
                  + B / math.sqrt(1 + B * B) * math.atan(A / math.sqrt(1 + B * B)))


def area_monte_carlo(poly, x, n, samples, seed):
    """E = integral over the polygon of max(cos_x, 0) |cos_light| / r^2 dA, by uniform area
    sampling of a fan of triangles; returns (mean, standard error)."""
    rng = np.random.default_rng(seed)
    tris = [(poly[0], poly[i], poly[i + 1]) for i in range(1, len(poly) - 1)]
    areas = np.array([0.5 * np.linalg.norm(np.cross(b - a, c - a)) for a, b, c in tris])
    pick = rng.choice(len(tris), size=samples, p=areas / areas.sum())
    r1, r2 = np.sqrt(rng.random(samples)), rng.random(samples)
    p0, p1, p2 = (np.array([t[k] for t in tris])[pick] for k in range(3))
    p = p0 * (1 - r1)[:, None] + p1 * (r1 * (1 - r2))[:, None] + p2 * (r1 * r2)[:, None]
    normal = np.cross(poly[1] - poly[0], poly[2] - poly[0])
    normal /= np.linalg.norm(normal)
    d = p - x
    dist = np.linalg.norm(d, axis=1)
    w = d / dist[:, None]
    f = np.maximum(w @ n, 0.0) * np.abs(w @ normal) / dist ** 2 * areas.sum()
    return f.mean(), f.std() / math.sqrt(samples)


def test_matches_corner_rectangle_closed_form():
    for a, b, h in ((2.0, 3.0, 1.0), (0.1, 5.0, 0.3), (1e3, 1e3, 1.0), (1e-3, 2e-3, 1.0)):
        rect = np.array([[0, 0, h], [a, 0, h], [a, b, h], [0, b, h]])
        assert polygon_irradiance(rect, [0, 0, 0], [0, 0, 1]) == pytest.approx(
            corner_rectangle_irradiance(a, b, h), rel=1e-12)


def test_centred_square_is_four_corner_rectangles_and_tends_to_pi():
    h = 0.7
    sq = np.array([[-1, -1, h], [1, -1, h], [1, 1, h], [-1, 1, h]], float)
    assert polygon_irradiance(sq, [0, 0, 0], [0, 0, 1]) == pytest.approx(
        4 * corner_rectangle_irradiance(1, 1, h), rel=1e-12)
    big = sq * [1e6, 1e6, 1]
    assert polygon_irradiance(big, [0, 0, 0], [0, 0, 1]) == pytest.approx(math.pi, rel=1e-5)


def test_disk_lies_between_inscribed_and_circumscribed_polygons():
    # A coaxial disk of radius R at height h: E = pi R^2 / (R^2 + h^2). Irradiance grows
    # with the emitter, so the inscribed and circumscribed regular K-gons bracket it.
    R, h = 1.3, 0.8
    disk = math.pi * R * R / (R * R + h * h)
    for k in (16, 256):
        t = 2 * math.pi * np.arange(k) / k
        ring = np.stack([np.cos(t), np.sin(t), np.full(k, h / R)], 1) * R
        inner = polygon_irradiance(ring, [0, 0, 0], [0, 0, 1])
        grow = 1 / math.cos(math.pi / k)           # the circumscribed K-gon
        outer = polygon_irradiance(ring * [grow, grow, 1], [0, 0, 0], [0, 0, 1])
        assert inner < disk < outer
        assert outer - inner < 4 * math.pi ** 3 / k ** 2        # the gap closes as 1/K^2


@pytest.mark.parametrize("case", ["above, tilted receiver", "partly below the horizon",
                                  "concave, partly below"])
def test_matches_monte_carlo_integration_by_area(case):
    # Within 5 standard errors (two-sided normal tail 6e-7; fixed seed).
    x = np.array([0.05, -0.1, 0.0])
    if case == "above, tilted receiver":
        poly = np.array([[-1.0, -0.5, 1.2], [1.5, -0.3, 0.9], [0.3, 1.4, 1.6]])
        n = np.array([0.4, -0.3, 1.0])
    elif case == "partly below the horizon":
        poly = np.array([[-1.0, -0.5, 0.6], [2.0, -0.2, -0.9], [0.2, 1.5, 1.1]])
        n = np.array([0.2, -0.1, 1.0])
    else:       # a planar L shape (concave) in the plane z = 0.4 - 0.45 x, cut by the horizon
        xy = np.array([[-1, -1], [2, -1], [2, 0], [0, 0], [0, 2], [-1, 2]], float)
        poly = np.column_stack([xy, 0.4 - 0.45 * xy[:, 0]])
        n = np.array([0.0, 0.3, 1.0])
    n = n / np.linalg.norm(n)
    est, err = area_monte_carlo(poly, x, n, 1_000_000, 3)
    assert abs(polygon_irradiance(poly, x, n) - est) <= 5 * err


def test_zero_for_a_polygon_entirely_below_the_horizon_and_either_winding_agrees():
    tri = np.array([[-1.0, -1.0, -0.5], [1.0, -1.0, -0.2], [0.0, 1.0, -0.8]])
    assert polygon_irradiance(tri, [0, 0, 0], [0, 0, 1]) == 0.0
    above = tri * [1, 1, -1]
    e1 = polygon_irradiance(above, [0, 0, 0], [0, 0, 1])
    e2 = polygon_irradiance(above[::-1], [0, 0, 0], [0, 0, 1])
    assert e1 > 0 and e1 == pytest.approx(e2, rel=1e-14)


def test_vectorised_over_shading_points_matches_one_at_a_time():
    rng = np.random.default_rng(4)
    tri = np.array([[-2.0, -1.0, 1.0], [2.0, -1.5, 1.2], [0.0, 2.0, 0.4]])
    xs = rng.uniform(-3, 3, size=(7, 5, 3)) * [1, 1, 0]
    ns = np.array([0.1, 0.2, 1.0])
    e = polygon_irradiance(tri, xs, ns)
    assert e.shape == (7, 5)
    for idx in np.ndindex(7, 5):
        assert e[idx] == polygon_irradiance(tri, xs[idx], ns)


def test_bad_input_raises_value_error():
    with pytest.raises(ValueError, match="vertices"):
        polygon_irradiance(np.zeros((2, 3)), [0, 0, 0], [0, 0, 1])
    with pytest.raises(ValueError, match="normal"):
        polygon_irradiance(np.eye(3), [0, 0, 0], [0, 0, 0])
    with pytest.raises(ValueError, match="shading_point"):
        polygon_irradiance(np.eye(3), [0, 0], [0, 0, 1])
