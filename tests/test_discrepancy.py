"""Tests of lowdisc.metrics.discrepancy (exact D*, L2-star, the paper's estimator) and of
lowdisc.metrics.image_error (RMS error, Student-t intervals).

Oracles are independent of the code under test: brute-force counting over every grid box,
closed forms derived by hand (each derivation is in the test's comment), SciPy, and exact
piecewise integration of the local discrepancy.
"""

import math

import numpy as np
import pytest
from scipy import integrate, stats
from scipy.stats import qmc

from lowdisc.metrics import (l2_star_discrepancy, mean_and_ci, paper_discrepancy,
                             relative_rmse, rmse, rmse_per_channel, star_discrepancy)
from lowdisc.metrics.discrepancy import _count_below_left
from lowdisc.sequences import sobol


# --- independent references -------------------------------------------------------------

def brute_star(points):
    """D* by counting every box whose corner is on the coordinate grid, open and closed.

    The counts are explicit comparisons (a matrix product of indicator matrices), O(N^3);
    every value is the local discrepancy of a real box (or a limit of them), and the grid
    holds the maximisers (Niederreiter 1992, Sec. 2.1).
    """
    p = np.asarray(points, dtype=np.float64)
    if p.ndim == 1:
        p = p[:, None]
    n = len(p)
    if p.shape[1] == 1:
        a = np.append(np.unique(p[:, 0]), 1.0)
        open_ = (p[None, :, 0] < a[:, None]).sum(1)
        closed = (p[None, :, 0] <= a[:, None]).sum(1)
        return max(np.abs(open_ / n - a).max(), np.abs(closed / n - a).max())
    a = np.append(np.unique(p[:, 0]), 1.0)
    b = np.append(np.unique(p[:, 1]), 1.0)
    open_ = (p[None, :, 0] < a[:, None]).astype(float) @ (p[None, :, 1] < b[:, None]).T
    closed = (p[None, :, 0] <= a[:, None]).astype(float) @ (p[None, :, 1] <= b[:, None]).T
    volume = a[:, None] * b[None, :]
    return max(np.abs(open_ / n - volume).max(), np.abs(closed / n - volume).max())


def exact_local_moments(points):
    """(E|D|, E D^2) of D(a, b) = #{x < a, y < b}/N - ab for (a, b) uniform on [0,1)^2.

    The count is constant on each cell between consecutive coordinates; on a cell,
    integral of (c - ab)^2 is a polynomial, and integral of |c - ab| is done in b by hand
    (the sign changes at b = c/a) and in a by adaptive quadrature with the kinks given.
    """
    p = np.asarray(points, dtype=np.float64)
    n = len(p)
    ax = np.unique(np.concatenate([[0.0], p[:, 0], [1.0]]))
    by = np.unique(np.concatenate([[0.0], p[:, 1], [1.0]]))
    first = second = 0.0
    for a0, a1 in zip(ax[:-1], ax[1:]):
        for b0, b1 in zip(by[:-1], by[1:]):
            # No coordinate lies strictly inside the cell, so x < a <=> x < a1 there.
            c = np.count_nonzero((p[:, 0] < a1) & (p[:, 1] < b1)) / n
            second += (c * c * (a1 - a0) * (b1 - b0)
                       - c * (a1 ** 2 - a0 ** 2) * (b1 ** 2 - b0 ** 2) / 2
                       + (a1 ** 3 - a0 ** 3) * (b1 ** 3 - b0 ** 3) / 9)

            def inner(a, c=c, b0=b0, b1=b1):
                if a == 0.0:
                    return c * (b1 - b0)
                cut = min(max(c / a, b0), b1)
                f = lambda b: c * b - a * b * b / 2  # noqa: E731  antiderivative of c - ab
                return (f(cut) - f(b0)) - (f(b1) - f(cut))

            kinks = [k for k in (c / b1 if b1 else None, c / b0 if b0 else None)
                     if k is not None and a0 < k < a1]
            value, _ = integrate.quad(inner, a0, a1, points=kinks or None,
                                      epsabs=1e-14, epsrel=1e-12)
            first += value
    return first, second


# --- exact star discrepancy: brute force ------------------------------------------------

def test_star_2d_matches_brute_force_on_random_sets():
    rng = np.random.default_rng(20240501)
    for _ in range(150):
        p = rng.random((int(rng.integers(1, 30)), 2))
        assert star_discrepancy(p) == pytest.approx(brute_star(p), abs=1e-13)


def test_star_2d_matches_brute_force_with_ties_and_zeros():
    # Coordinates on a coarse grid {0, 1/5, ..., 4/5}: repeated x, repeated y, repeated
    # points, and points on the axes, where open and closed boxes differ most.
    rng = np.random.default_rng(7)
    for _ in range(150):
        n = int(rng.integers(1, 30))
        p = rng.integers(0, int(rng.integers(1, 6)), size=(n, 2)) / 5
        assert star_discrepancy(p) == pytest.approx(brute_star(p), abs=1e-13)


def test_star_2d_matches_brute_force_on_larger_sets():
    for p in (sobol.points(512, 2, scramble="owen", seed=3),
              np.random.default_rng(11).random((400, 2)),
              np.random.default_rng(12).integers(0, 37, size=(300, 2)) / 37):
        assert star_discrepancy(p) == pytest.approx(brute_star(p), abs=1e-13)


def test_star_1d_closed_form_matches_brute_force():
    rng = np.random.default_rng(99)
    for trial in range(200):
        n = int(rng.integers(1, 40))
        x = rng.random(n) if trial % 2 else rng.integers(0, 4, n) / 4
        assert star_discrepancy(x) == pytest.approx(brute_star(x), abs=1e-13)
        assert star_discrepancy(x[:, None]) == star_discrepancy(x)


# --- exact star discrepancy: closed forms -------------------------------------------------

@pytest.mark.parametrize("n", [1, 2, 3, 10, 64, 1000])
def test_star_1d_regular_and_centred_sets(n):
    # {i/N}: x_(i) = (i-1)/N sits 1/(2N) below (2i-1)/(2N), so D* = 1/N.
    # {(2i+1)/(2N)}: every x_(i) equals (2i-1)/(2N), so D* = 1/(2N), the least possible.
    i = np.arange(n)
    assert star_discrepancy(i / n) == pytest.approx(1 / n, rel=1e-12)
    assert star_discrepancy((2 * i + 1) / (2 * n)) == pytest.approx(1 / (2 * n), rel=1e-12)


@pytest.mark.parametrize("m", range(0, 13))
def test_star_1d_van_der_corput(m):
    # The first 2^m van der Corput points are a permutation of {i / 2^m} (bit reversal of
    # m-bit integers is a bijection), so D* = 2^-m exactly.
    n = 1 << m
    i = np.arange(n)
    reversed_bits = np.zeros(n, dtype=np.int64)
    for k in range(m):
        reversed_bits |= ((i >> k) & 1) << (m - 1 - k)
    assert star_discrepancy(reversed_bits / n) == 2.0 ** -m
    assert star_discrepancy(sobol.points(n, 1)[:, 0]) == 2.0 ** -m


@pytest.mark.parametrize("point", [(0.0, 0.0), (0.5, 0.5), (0.9, 0.1), (0.3, 0.95),
                                   (0.618, 0.618), (0.0, 0.7)])
def test_star_single_point(point):
    # One point (x, y): the closed box [0,x] x [0,y] gives 1 - xy; the open boxes
    # [0,1) x [0,y) and [0,x) x [0,1) hold nothing and give y and x; every other grid
    # box gives less. So D* = max(1 - xy, x, y).
    x, y = point
    assert star_discrepancy([point]) == pytest.approx(max(1 - x * y, x, y), abs=1e-15)


@pytest.mark.parametrize("n", [1, 2, 3, 5, 8, 13])
def test_star_regular_grids(n):
    # Grid {(i/n, j/n)}: closed box at (k/n, l/n) holds (k+1)(l+1) points of n^2 and has
    # volume kl/n^2, excess (k + l + 1)/n^2, largest at k = l = n-1; open boxes hold
    # exactly their volume. D* = (2n - 1)/n^2.
    # Centred grid {((2i+1)/2n, (2j+1)/2n)}: closed excess (2k + 2l + 3)/(4n^2) <= (4n-1)/(4n^2);
    # open deficits (2k + 2l + 1)/(4n^2) and 1/(2n) are smaller. D* = (4n - 1)/(4n^2).
    g = np.arange(n)
    grid = np.stack(np.meshgrid(g, g, indexing="ij"), -1).reshape(-1, 2)
    assert star_discrepancy(grid / n) == pytest.approx((2 * n - 1) / n ** 2, rel=1e-12)
    assert star_discrepancy((2 * grid + 1) / (2 * n)) == pytest.approx(
        (4 * n - 1) / (4 * n ** 2), rel=1e-12)


def test_star_hammersley_small_cases_by_hand():
    # m = 1: {(0,0), (1/2,1/2)}: the closed box [0,1/2]^2 holds both points in volume 1/4.
    assert star_discrepancy([(0, 0), (0.5, 0.5)]) == 0.75
    # m = 2: {(0,0), (1/4,1/2), (1/2,1/4), (3/4,3/4)}: [0,1/2]^2 holds 3 of 4 in volume 1/4,
    # and no grid box does worse (checked by brute force below for every m).
    assert star_discrepancy([(0, 0), (0.25, 0.5), (0.5, 0.25), (0.75, 0.75)]) == 0.5


@pytest.mark.parametrize("m", range(0, 9))
def test_star_hammersley_matches_brute_force(m):
    n = 1 << m
    hammersley = np.stack([np.arange(n) / n, sobol.points(n, 1)[:, 0]], axis=1)
    assert star_discrepancy(hammersley) == pytest.approx(brute_star(hammersley), abs=1e-14)


# --- exact star discrepancy: properties -------------------------------------------------

def test_star_bounds_and_projection():
    # 0 < D* <= 1; and D* of a 2D set is at least that of each 1D projection, since the
    # boxes [0,a) x [0,1) and [0,1) x [0,b) are anchored boxes (and D* >= 1/(2N) in 1D).
    rng = np.random.default_rng(5)
    sets = [rng.random((n, 2)) for n in (1, 2, 17, 300)]
    sets += [np.zeros((4, 2)), sobol.points(1024, 2), sobol.points(64, 2, "owen", seed=1)]
    for p in sets:
        d = star_discrepancy(p)
        assert 0 < d <= 1
        assert d >= max(star_discrepancy(p[:, 0]), star_discrepancy(p[:, 1])) - 1e-15
        assert d >= 0.5 / len(p)
    assert star_discrepancy(np.zeros((4, 2))) == 1.0  # all points in the null box [0,0]^2


def test_star_is_symmetric_and_order_free():
    rng = np.random.default_rng(8)
    p = np.concatenate([rng.random((200, 2)), rng.integers(0, 7, (50, 2)) / 7])
    d = star_discrepancy(p)
    assert star_discrepancy(p[:, ::-1]) == pytest.approx(d, abs=1e-15)
    assert star_discrepancy(p[rng.permutation(len(p))]) == pytest.approx(d, abs=1e-15)


def test_star_is_unchanged_when_every_point_is_repeated():
    # Repeating each point k times multiplies every box count and N by k, so each local
    # discrepancy, hence D*, is unchanged: a check of tie handling with a known answer.
    rng = np.random.default_rng(10)
    for p in (rng.random((40, 2)), rng.integers(0, 5, (30, 2)) / 5, sobol.points(64, 2),
              rng.random(25)):
        d = star_discrepancy(p)
        for k in (2, 3):
            assert star_discrepancy(np.repeat(p, k, axis=0)) == pytest.approx(d, abs=1e-14)


def test_star_exceeds_every_sampled_box():
    # A lower bound that does not rely on the grid theorem: any box's local discrepancy.
    rng = np.random.default_rng(9)
    p = sobol.points(2048, 2, scramble="owen", seed=4)
    d = star_discrepancy(p)
    corners = np.concatenate([rng.random((2000, 2)), p[rng.integers(0, len(p), 2000)]])
    for a, b in corners:
        inside_open = np.count_nonzero((p[:, 0] < a) & (p[:, 1] < b)) / len(p)
        inside_closed = np.count_nonzero((p[:, 0] <= a) & (p[:, 1] <= b)) / len(p)
        assert abs(inside_open - a * b) <= d + 1e-15
        assert abs(inside_closed - a * b) <= d + 1e-15


@pytest.mark.parametrize("bad", [np.zeros((3, 3)), [[0.5, 1.0]], [[-0.1, 0.2]], [[np.nan, 0.1]],
                                 np.zeros((0, 2)), np.zeros((2, 2, 2))])
def test_star_rejects_bad_input(bad):
    with pytest.raises(ValueError, match="points|dimension"):
        star_discrepancy(bad)


# --- L2-star discrepancy ------------------------------------------------------------------

def test_l2_star_equals_scipy_on_random_sets():
    rng = np.random.default_rng(123)
    for n, d in [(1, 1), (2, 2), (7, 3), (50, 1), (100, 2), (130, 5), (64, 8)]:
        p = rng.random((n, d))
        assert l2_star_discrepancy(p) == pytest.approx(
            qmc.discrepancy(p, method="L2-star"), rel=1e-9, abs=1e-15)


@pytest.mark.parametrize("m,d", [(4, 2), (8, 2), (10, 2), (8, 3), (6, 6)])
def test_l2_star_equals_scipy_on_sobol(m, d):
    p = sobol.points(1 << m, d)
    assert l2_star_discrepancy(p) == pytest.approx(
        qmc.discrepancy(p, method="L2-star"), rel=1e-9)


def test_l2_star_chunking_does_not_change_the_value():
    p = np.random.default_rng(4).random((97, 3))
    ref = l2_star_discrepancy(p)
    for chunk in (1, 7, 96, 97, 1000):
        assert l2_star_discrepancy(p, chunk=chunk) == pytest.approx(ref, rel=1e-12)
    for bad in (0, 2.0, True):        # refused, not truncated to an integer
        with pytest.raises(ValueError, match="chunk"):
            l2_star_discrepancy(p, chunk=bad)


def test_l2_star_is_the_root_mean_square_local_discrepancy():
    # Warnock's formula against the definition, integrated exactly cell by cell.
    rng = np.random.default_rng(31)
    for p in (rng.random((6, 2)), rng.integers(0, 4, (8, 2)) / 4, np.array([[0.3, 0.6]])):
        _, mean_square = exact_local_moments(p)
        assert l2_star_discrepancy(p) == pytest.approx(math.sqrt(mean_square), rel=1e-10)


# --- the paper's estimator ----------------------------------------------------------------

# Two-sided normal bound at z = 5 (tail probability 6e-7) on a mean of 65536 i.i.d.
# bounded values, with their exact standard deviation; the CLT error at this sample size
# is far below that margin.
Z = 5.0


@pytest.mark.parametrize("case", ["random", "ties", "single"])
def test_paper_estimator_matches_exact_average(case):
    rng = np.random.default_rng(2024)
    p = {"random": rng.random((12, 2)),
         "ties": np.concatenate([rng.integers(0, 3, (9, 2)) / 3, [[0.0, 0.5]]]),
         "single": np.array([[0.25, 0.75]])}[case]
    mean_abs, mean_square = exact_local_moments(p)
    sigma = math.sqrt(mean_square - mean_abs ** 2)
    draws = 65536
    for seed in (0, 1):
        estimate = paper_discrepancy(p, draws=draws, seed=seed)
        assert abs(estimate - mean_abs) <= Z * sigma / math.sqrt(draws)


def test_paper_estimator_1d_matches_exact_average():
    # E|#{x < a}/N - a|: on (x_(k), x_(k+1)] the count is constant, integrate |c - a| by hand.
    x = np.array([0.0, 0.1, 0.1, 0.45, 0.8])
    edges = np.concatenate([[0.0], np.unique(x), [1.0]])
    edges = np.unique(edges)
    first = second = 0.0
    for a0, a1 in zip(edges[:-1], edges[1:]):
        c = np.count_nonzero(x < a1) / len(x)
        if c <= a0:
            first += ((a1 - c) ** 2 - (a0 - c) ** 2) / 2
        elif c >= a1:
            first += ((c - a0) ** 2 - (c - a1) ** 2) / 2
        else:
            first += ((c - a0) ** 2 + (a1 - c) ** 2) / 2
        second += ((a1 - c) ** 3 - (a0 - c) ** 3) / 3
    sigma = math.sqrt(second - first ** 2)
    assert abs(paper_discrepancy(x, draws=65536, seed=3) - first) <= Z * sigma / 256


def test_paper_estimator_is_below_star_discrepancy():
    # Every term |n/N - ab| is a local discrepancy, hence <= D*; so is their mean.
    rng = np.random.default_rng(17)
    for p in (sobol.points(256, 2), sobol.points(16, 2, "owen", seed=2), rng.random((64, 2)),
              rng.integers(0, 5, (40, 2)) / 5, np.zeros((3, 2))):
        assert 0 <= paper_discrepancy(p, draws=4096) <= star_discrepancy(p)


def test_paper_estimator_is_reproducible_by_seed():
    p = sobol.points(64, 2)
    assert paper_discrepancy(p, seed=5) == paper_discrepancy(p, seed=5)
    assert paper_discrepancy(p, seed=5) != paper_discrepancy(p, seed=6)


def test_paper_estimator_counts_exactly():
    # The block counting against direct comparison, with ties, query corners exactly on
    # point coordinates, and sizes that leave partial blocks.
    rng = np.random.default_rng(41)
    for n in (1, 2, 3, 5, 17, 64, 101, 500):
        for p in (rng.random((n, 2)), rng.integers(0, 4, (n, 2)) / 4):
            a, b = rng.random(3000), rng.random(3000)
            a[:500] = p[rng.integers(0, n, 500), 0]
            b[250:750] = p[rng.integers(0, n, 500), 1]
            direct = ((p[None, :, 0] < a[:, None]) & (p[None, :, 1] < b[:, None])).sum(1)
            assert np.array_equal(_count_below_left(p, a, b), direct)


@pytest.mark.parametrize("kwargs", [{"draws": 0}, {"draws": 2.5}, {"draws": -3},
                                    {"draws": 2.0}, {"draws": True}])
def test_paper_estimator_rejects_bad_draws(kwargs):
    with pytest.raises(ValueError, match="draws"):
        paper_discrepancy(sobol.points(16, 2), **kwargs)


def test_paper_estimator_rejects_three_dimensions():
    with pytest.raises(ValueError, match="dimension"):
        paper_discrepancy(np.zeros((4, 3)))


# --- image error ------------------------------------------------------------------------

def test_rmse_values():
    rng = np.random.default_rng(1)
    ref = rng.random((8, 9, 3))
    assert rmse(ref + 0.25, ref) == pytest.approx(0.25, rel=1e-12)
    assert rmse(ref, ref) == 0.0
    diff = rng.normal(size=ref.shape)
    assert rmse(ref + diff, ref) ** 2 == pytest.approx(np.sum(diff ** 2) / diff.size, rel=1e-12)
    # float32 data is compared in float64: the error of 1 + 2^-20 against 1 is exact.
    img32 = np.full((4, 4), 1 + 2.0 ** -20, dtype=np.float32)
    assert rmse(img32, np.ones((4, 4), dtype=np.float32)) == 2.0 ** -20


def test_rmse_per_channel_and_relative():
    rng = np.random.default_rng(2)
    ref = rng.random((5, 6, 3)) + 0.5
    offsets = np.array([0.0, 0.1, -0.3])
    assert rmse_per_channel(ref + offsets, ref) == pytest.approx(np.abs(offsets), abs=1e-12)
    img = ref + rng.normal(scale=0.01, size=ref.shape)
    assert relative_rmse(3 * img, 3 * ref) == pytest.approx(relative_rmse(img, ref), rel=1e-12)
    assert relative_rmse(img, ref) == pytest.approx(
        rmse(img, ref) / math.sqrt(np.mean(ref ** 2)), rel=1e-12)


def test_image_error_rejects_bad_input():
    with pytest.raises(ValueError, match="same shape"):
        rmse(np.zeros((4, 4)), np.zeros((4, 5)))
    with pytest.raises(ValueError, match="finite"):
        rmse(np.array([np.nan]), np.array([0.0]))
    with pytest.raises(ValueError, match="height, width, channels"):
        rmse_per_channel(np.zeros((4, 4)), np.zeros((4, 4)))
    with pytest.raises(ValueError, match="all zero"):
        relative_rmse(np.ones(3), np.zeros(3))


def test_mean_and_ci_coverage():
    # 4000 intervals from 5 normal draws each, level 0.9: the number that cover the true
    # mean is Binomial(4000, 0.9), sd 19; accept +-5 sd. A normal-quantile interval
    # (z instead of t with 4 degrees of freedom) would cover only ~82.5%, 15 sd away.
    rng = np.random.default_rng(77)
    samples = rng.normal(loc=3.0, scale=2.0, size=(4000, 5))
    covered = 0
    for row in samples:
        mean, half = mean_and_ci(row, level=0.9)
        covered += abs(mean - 3.0) <= half
    assert abs(covered - 3600) <= 5 * math.sqrt(4000 * 0.9 * 0.1)


def test_mean_and_ci_width_and_errors():
    x = np.random.default_rng(3).random(50)
    m90, h90 = mean_and_ci(x, 0.9)
    m99, h99 = mean_and_ci(x, 0.99)
    assert m90 == m99 == pytest.approx(x.mean())
    assert 0 < h90 < h99
    assert h99 == pytest.approx(stats.t.ppf(0.995, 49) * x.std(ddof=1) / math.sqrt(50))
    with pytest.raises(ValueError, match="level"):
        mean_and_ci(x, 1.0)
    with pytest.raises(ValueError, match="at least 2"):
        mean_and_ci([1.0])
