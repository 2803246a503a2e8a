"""Exact pixel averages of the test patterns (lowdisc.references) against independent
estimates: per-pixel Monte Carlo of the numpy pattern, adaptive quadrature, an exact
polygon-clipping oracle, and the symmetries and averages the patterns must have.

Monte Carlo bounds: each pixel mean of N iid uniform samples is compared with the
reference at 5 standard errors; the variance is the larger of the sample variance and the
exact per-pixel variance (from the references themselves), so a pixel whose few hits make
the sample variance 0 still gets an honest bound. With ~10^3 pixels per test, a correct
reference fails with probability ~10^3 * 6e-7 (Gaussian tail), or less where the larger
variance is used.
"""

import math

import numpy as np
import pytest
from conftest import zoneplate_variance
from scipy import integrate

from lowdisc import patterns, references
from lowdisc.references.zoneplate import axis_integrals


# --- helpers ---



def grid_variance(width, height, spacing, line_width):
    p = references.diagonal_grid(width, height, spacing, line_width)
    return p * (1.0 - p)


def monte_carlo(pattern, rows, cols, n, seed):
    """Mean and sample variance of ``pattern`` over n uniform points in each listed pixel."""
    rng = np.random.default_rng(seed)
    rows = np.asarray(rows)[:, None]
    cols = np.asarray(cols)[:, None]
    x = cols + rng.random((rows.shape[0], n))
    y = rows + rng.random((rows.shape[0], n))
    f = pattern(x, y)
    return f.mean(axis=1), f.var(axis=1, ddof=1)


def assert_within_5_sigma(mean, sample_var, exact_var, reference, n):
    sigma = np.sqrt(np.maximum(sample_var, exact_var) / n)
    z = np.abs(mean - reference) / np.maximum(sigma, 1e-300)
    assert np.all((z <= 5.0) | (mean == reference)), \
        f"max |z| = {z.max():.2f} at pixel {np.argmax(z)}"


def all_pixels(width, height):
    j, i = np.meshgrid(np.arange(height), np.arange(width), indexing="ij")
    return j.ravel(), i.ravel()


def block_average(fine):
    return 0.25 * (fine[0::2, 0::2] + fine[1::2, 0::2] + fine[0::2, 1::2] + fine[1::2, 1::2])


# --- zone plate ---

@pytest.mark.parametrize("width,height,k", [(12, 9, None), (9, 12, None), (10, 10, 3.0)])
def test_zoneplate_matches_monte_carlo(width, height, k):
    n = 4096
    rows, cols = all_pixels(width, height)
    mean, var = monte_carlo(lambda x, y: patterns.zoneplate(x, y, width, height, k),
                            rows, cols, n, seed=11)
    reference = references.zoneplate(width, height, k)[rows, cols]
    exact_var = zoneplate_variance(width, height, k)[rows, cols]
    assert_within_5_sigma(mean, var, exact_var, reference, n)


def selected_pixels(size):
    edge = [0, 1, size // 2 - 1, size // 2, size - 2, size - 1]
    rows, cols = np.meshgrid(edge, edge, indexing="ij")
    return rows.ravel(), cols.ravel()


def test_zoneplate_512_selected_pixels_match_monte_carlo():
    # Corners, edge midpoints, centre: where the local frequency is highest and lowest.
    n = 1 << 15
    rows, cols = selected_pixels(512)
    mean, var = monte_carlo(lambda x, y: patterns.zoneplate(x, y, 512, 512), rows, cols, n, 5)
    reference = references.zoneplate(512, 512)[rows, cols]
    assert_within_5_sigma(mean, var, zoneplate_variance(512, 512)[rows, cols], reference, n)


def dblquad_pixel_average(row, col, width, height, k):
    cx, cy = 0.5 * width, 0.5 * height
    value, _ = integrate.dblquad(
        lambda y, x: 0.5 + 0.5 * math.cos(k * ((x - cx) ** 2 + (y - cy) ** 2)),
        col, col + 1, row, row + 1, epsabs=1e-13, epsrel=1e-13)
    return value


def test_zoneplate_512_matches_2d_quadrature():
    # The 2D integral directly (no separation, no Fresnel): adaptive quadrature of a smooth
    # integrand is good to ~1e-14 here; the bound allows for its double-precision phase.
    k = math.pi / 512
    reference = references.zoneplate(512, 512)
    for row, col in [(0, 0), (0, 511), (511, 0), (511, 511), (256, 256), (255, 255),
                     (0, 256), (256, 0), (511, 300), (100, 400)]:
        assert abs(reference[row, col] - dblquad_pixel_average(row, col, 512, 512, k)) < 1e-12


LONG_DOUBLE_OK = np.finfo(np.longdouble).eps < 1e-18


def long_double_axis_integral(e, n, k):
    """int_e^{e+1} exp(i k (x - n/2)^2) dx by composite 20-node Gauss-Legendre in x87 long
    double (64-bit mantissa): at most 2 rad of phase per panel, so the rule is exact to far
    below 1e-18, and the phase (up to ~3200 rad) is formed with ~1e-19 relative error; the
    result is good to the float64 rounding of its output."""
    t, w = (np.asarray(a, dtype=np.longdouble) for a in np.polynomial.legendre.leggauss(20))
    slope = 2.0 * k * max(abs(e - n / 2), abs(e + 1 - n / 2))
    panels = int(math.ceil(slope / 2.0)) + 1
    start = np.longdouble(e) + np.arange(panels, dtype=np.longdouble)[:, None] / panels
    d = start + (t + 1) / (2 * panels) - np.longdouble(n) / 2
    phase = np.longdouble(k) * d * d
    return complex(float(np.sum(np.cos(phase) * w) / (2 * panels)),
                   float(np.sum(np.sin(phase) * w) / (2 * panels)))


@pytest.mark.skipif(not LONG_DOUBLE_OK, reason="needs an extended-precision numpy longdouble")
@pytest.mark.parametrize("n,k", [(512, math.pi / 512), (513, math.pi / 513),
                                 (4096, math.pi / 4096), (512, 8 * math.pi / 512),
                                 (64, math.pi)])
def test_zoneplate_axis_integrals_match_extended_precision_quadrature(n, k):
    # The 1D integrals behind each pixel, near the centre, at the edges and in between. The
    # large arguments (4096 px, k = pi) are where plain differences of Fresnel values lose
    # accuracy (~6e-13 at the corners of 4096 px); the bound is a few float64 ulps.
    values = axis_integrals(n, k)
    for e in sorted({0, 1, n // 4, n // 2 - 2, n // 2 - 1, n // 2, n // 2 + 1, n - 2, n - 1}):
        assert abs(values[e] - long_double_axis_integral(e, n, k)) < 3e-15, e


@pytest.mark.skipif(not LONG_DOUBLE_OK, reason="needs an extended-precision numpy longdouble")
def test_zoneplate_512_pixels_match_extended_precision_quadrature():
    reference = references.zoneplate(512, 512)
    k = math.pi / 512
    for row, col in zip(*selected_pixels(512)):
        fx = long_double_axis_integral(col, 512, k)
        fy = long_double_axis_integral(row, 512, k)
        assert abs(reference[row, col] - (0.5 + 0.5 * (fx * fy).real)) < 3e-15, (row, col)


@pytest.mark.parametrize("width,height", [(16, 16), (17, 10), (1, 1), (2, 3)])
def test_zoneplate_symmetries_and_range(width, height):
    reference = references.zoneplate(width, height)
    assert reference.shape == (height, width) and reference.dtype == np.float64
    assert np.all((reference >= 0.0) & (reference <= 1.0))
    # x -> W - x and y -> H - y map the pattern onto itself and pixel i onto W - 1 - i.
    assert np.allclose(reference, reference[:, ::-1], rtol=0, atol=1e-14)
    assert np.allclose(reference, reference[::-1, :], rtol=0, atol=1e-14)
    if width == height:
        assert np.allclose(reference, reference.T, rtol=0, atol=1e-14)


@pytest.mark.parametrize("width,height,k", [(12, 8, None), (7, 5, 2.0), (64, 64, None)])
def test_zoneplate_refines_consistently(width, height, k):
    # Doubling the resolution (x -> 2x, so k -> k/4) and averaging 2x2 blocks must give the
    # same pixel averages: a check of edges, centre and scaling at two resolutions.
    k = patterns.zoneplate_k(width, k)
    fine = references.zoneplate(2 * width, 2 * height, k / 4.0)
    assert np.allclose(block_average(fine), references.zoneplate(width, height, k),
                       rtol=0, atol=1e-13)


def test_zoneplate_pattern_values():
    # f = 1 at the centre, 1/2 where k r^2 = pi/2, 0 where k r^2 = pi.
    w, h = 512, 384
    k = math.pi / w
    x = np.array([w / 2, w / 2 + math.sqrt(math.pi / 2 / k), w / 2])
    y = np.array([h / 2, h / 2, h / 2 + math.sqrt(math.pi / k)])
    assert np.allclose(patterns.zoneplate(x, y, w, h), [1.0, 0.5, 0.0], rtol=0, atol=1e-12)


# --- diagonal grid ---

GRIDS = [(16.0, 0.5), (5.3, 1.7), (1.3, 0.8), (3.0, 2.0), (2.0, 0.01)]


@pytest.mark.parametrize("spacing,line_width", GRIDS)
def test_grid_matches_monte_carlo(spacing, line_width):
    width, height, n = 13, 9, 4096
    if spacing == 16.0:
        width, height = 33, 17                    # reach past one period
    rows, cols = all_pixels(width, height)
    mean, var = monte_carlo(lambda x, y: patterns.diagonal_grid(x, y, spacing, line_width),
                            rows, cols, n, seed=23)
    reference = references.diagonal_grid(width, height, spacing, line_width)[rows, cols]
    exact_var = grid_variance(width, height, spacing, line_width)[rows, cols]
    assert_within_5_sigma(mean, var, exact_var, reference, n)


def test_grid_512_selected_pixels_match_monte_carlo():
    n = 1 << 15
    rows, cols = selected_pixels(512)
    mean, var = monte_carlo(lambda x, y: patterns.diagonal_grid(x, y), rows, cols, n, 7)
    reference = references.diagonal_grid(512, 512)[rows, cols]
    exact_var = grid_variance(512, 512, 16.0, 0.5)[rows, cols]
    assert_within_5_sigma(mean, var, exact_var, reference, n)


def clip(polygon, a, b, c):
    """Sutherland-Hodgman: the part of ``polygon`` with a x + b y <= c."""
    out = []
    for k, p in enumerate(polygon):
        q = polygon[(k + 1) % len(polygon)]
        fp, fq = a * p[0] + b * p[1] - c, a * q[0] + b * q[1] - c
        if fp <= 0:
            out.append(p)
        if (fp < 0 < fq) or (fq < 0 < fp):
            s = fp / (fp - fq)
            out.append((p[0] + s * (q[0] - p[0]), p[1] + s * (q[1] - p[1])))
    return out


def polygon_area(polygon):
    return 0.5 * abs(sum(p[0] * q[1] - q[0] * p[1]
                         for p, q in zip(polygon, polygon[1:] + polygon[:1]))) if polygon else 0.0


def oracle_coverage(row, col, spacing, line_width):
    """Union area of the bands in one pixel by clipping the square polygon (inclusion-
    exclusion over the few bands and crossings that can reach it)."""
    half = line_width / math.sqrt(2.0)
    square = [(col, row), (col + 1, row), (col + 1, row + 1), (col, row + 1)]

    def band(poly, a, b, centre):             # |a x + b y - centre| < half
        return clip(clip(poly, a, b, centre + half), -a, -b, -(centre - half))

    u_bands = range(math.floor((col + row - half) / spacing), math.ceil((col + row + 2 + half) / spacing) + 1)
    v_bands = range(math.floor((col - row - 1 - half) / spacing), math.ceil((col - row + 1 + half) / spacing) + 1)
    total = sum(polygon_area(band(square, 1, 1, spacing * m)) for m in u_bands)
    total += sum(polygon_area(band(square, 1, -1, spacing * n)) for n in v_bands)
    total -= sum(polygon_area(band(band(square, 1, 1, spacing * m), 1, -1, spacing * n))
                 for m in u_bands for n in v_bands)
    return total


@pytest.mark.parametrize("spacing,line_width", GRIDS + [(16.0, 11.0), (2.5, 1.7), (0.7, 0.45)])
def test_grid_matches_polygon_clipping(spacing, line_width):
    width, height = 40, 24
    reference = references.diagonal_grid(width, height, spacing, line_width)
    rng = np.random.default_rng(3)
    pixels = [(0, 0), (0, width - 1), (height - 1, 0), (height - 1, width - 1), (8, 8), (7, 9)]
    pixels += [tuple(p) for p in zip(rng.integers(0, height, 40), rng.integers(0, width, 40))]
    for row, col in pixels:
        assert abs(reference[row, col] - oracle_coverage(row, col, spacing, line_width)) < 1e-12, \
            (row, col)


@pytest.mark.parametrize("spacing,line_width,size", [(16.0, 0.5, (32, 48)), (2.5, 0.4, (10, 20)),
                                                     (16 / 3, 1.0, (16, 32)), (4.0, 2.5, (8, 8))])
def test_grid_area_fraction_is_the_period_average(spacing, line_width, size):
    # Over whole periods the bands of each family cover p = sqrt(2) w / s, independently in
    # u = x + y and v = x - y, so the union covers 2p - p^2.
    width, height = size
    p = math.sqrt(2.0) * line_width / spacing
    reference = references.diagonal_grid(width, height, spacing, line_width)
    assert abs(reference.mean() - (2 * p - p * p)) < 1e-12


@pytest.mark.parametrize("spacing,line_width", GRIDS)
def test_grid_symmetries_and_range(spacing, line_width):
    reference = references.diagonal_grid(24, 24, spacing, line_width)
    assert reference.shape == (24, 24) and reference.dtype == np.float64
    assert np.all((reference >= 0.0) & (reference <= 1.0))
    # (x, y) -> (y, x) swaps v = x - y for -v: the grid is symmetric under transposition.
    assert np.allclose(reference, reference.T, rtol=0, atol=1e-13)
    rect = references.diagonal_grid(30, 20, spacing, line_width)
    assert np.allclose(references.diagonal_grid(20, 30, spacing, line_width), rect.T,
                       rtol=0, atol=1e-13)


def test_grid_mirror_symmetry_when_width_is_a_period_multiple():
    # x -> W - x maps the line families onto each other iff W is a multiple of s.
    reference = references.diagonal_grid(32, 20)
    assert np.allclose(reference, reference[:, ::-1], rtol=0, atol=1e-13)
    off = references.diagonal_grid(40, 20)
    assert np.abs(off - off[:, ::-1]).max() > 0.1


@pytest.mark.parametrize("spacing,line_width", [(16.0, 0.5), (5.3, 1.7), (1.3, 0.8)])
def test_grid_refines_consistently(spacing, line_width):
    # At double resolution the band edges cross the coarse pixels' midlines: 2x2 averages
    # of the fine reference must reproduce the coarse one.
    fine = references.diagonal_grid(48, 34, 2 * spacing, 2 * line_width)
    coarse = references.diagonal_grid(24, 17, spacing, line_width)
    assert np.allclose(block_average(fine), coarse, rtol=0, atol=1e-13)


# --- bad input ---

@pytest.mark.parametrize("call,name", [
    (lambda: references.zoneplate(0, 8), "width"),
    (lambda: references.zoneplate(8, 2.5), "height"),
    (lambda: references.zoneplate(True, 8), "width"),
    (lambda: references.zoneplate(8, 8, k=0.0), "k"),
    (lambda: references.zoneplate(8, 8, k=float("nan")), "k"),
    (lambda: references.diagonal_grid(8, -1), "height"),
    (lambda: references.diagonal_grid(8, 8, spacing=0.0), "spacing"),
    (lambda: references.diagonal_grid(8, 8, line_width=0.0), "line_width"),
    (lambda: references.diagonal_grid(8, 8, spacing=4.0, line_width=4 / math.sqrt(2)), "line_width"),
    (lambda: references.diagonal_grid(8, 8, spacing=4.0, line_width=3.0), "line_width"),
    (lambda: patterns.zoneplate(np.zeros(2), np.zeros(2), 8, 8, k=-1.0), "k"),
    (lambda: patterns.diagonal_grid(np.zeros(2), np.zeros(2), spacing=float("inf")), "spacing"),
])
def test_bad_parameters_raise_value_error_naming_them(call, name):
    with pytest.raises(ValueError, match=rf"^{name} must"):
        call()
