"""The two baselines: the counter-based "random" sequence (uniformity, independence,
reproducibility by seed, random access, float safety) and jittered sampling (one point per
cell for square and non-square N, unbiased, variance as stratified-sampling theory says).

Statistical checks use fixed seeds; each threshold is a p-value of 1e-6 (chi-square) or a
5-sigma normal bound, so a correct generator fails one with probability about 1e-6."""

import math
import warnings

import numpy as np
import pytest
from conftest import jit_types
from scipy.stats import chi2

from lowdisc import sequences
from lowdisc.sequences import arrays, hashing, jittered, pseudorandom

P_MIN = 1e-6


def chi_square_p(cells, bins):
    """p-value of the chi-square test that integer ``cells`` are uniform on ``bins``."""
    counts = np.bincount(np.asarray(cells, dtype=np.int64), minlength=bins)
    expected = len(cells) / bins
    return chi2.sf(((counts - expected) ** 2 / expected).sum(), bins - 1)


def grid_cells(u, v, k):
    return np.floor(u * k).astype(np.int64) * k + np.floor(v * k).astype(np.int64)


# --- random -----------------------------------------------------------------------------

@pytest.mark.parametrize("seed", [0, 12345])
def test_random_is_uniform_in_one_dimension(seed):
    p = pseudorandom.points(1 << 16, 3, seed=seed)
    for d in range(3):
        assert chi_square_p(np.floor(p[:, d] * 1024), 1024) > P_MIN, d
        # the low byte too: kernels may use the whole word, not just the top bits
        low = (np.round(p[:, d] * 2.0 ** 32).astype(np.uint64) & 0xFF)
        assert chi_square_p(low, 256) > P_MIN, d


def test_random_consecutive_values_are_independent():
    # non-overlapping pairs (u_2i, u_2i+1), so the cell counts are multinomial
    u = pseudorandom.points(1 << 17, 1, seed=7)[:, 0]
    assert chi_square_p(grid_cells(u[0::2], u[1::2], 32), 1024) > P_MIN
    # and lag 2^k, where a weak counter hash shows structure
    for lag in (2, 16, 1024):
        a = u[: (1 << 16)]
        b = u[lag: lag + (1 << 16)]
        take = (np.arange(1 << 16) // lag) % 2 == 0   # no value used twice
        assert chi_square_p(grid_cells(a[take], b[take], 16), 256) > P_MIN, lag


def test_random_dimensions_are_independent():
    p = pseudorandom.points(1 << 16, 4, seed=3)
    for d, e in [(0, 1), (1, 2), (0, 3)]:
        assert chi_square_p(grid_cells(p[:, d], p[:, e], 32), 1024) > P_MIN, (d, e)


def test_random_seeds_give_different_independent_streams():
    a = pseudorandom.points(1 << 16, 2, seed=0)
    b = pseudorandom.points(1 << 16, 2, seed=1)
    # equal words would occur about 2^17 / 2^32 = 3e-5 times by chance
    assert np.count_nonzero(a == b) <= 1
    assert chi_square_p(grid_cells(a[:, 0], b[:, 0], 32), 1024) > P_MIN


def test_random_same_seed_same_stream_and_random_access():
    a = pseudorandom.points(5000, 3, seed=99)
    np.testing.assert_array_equal(a, sequences.points("random", 5000, 3, seed=99))
    idx = np.array([0, 1, 4999, 1234], dtype=np.uint32)
    for d in range(3):
        np.testing.assert_array_equal(arrays.to_float64(pseudorandom.words(idx, d, 99)),
                                      a[idx, d])


def test_random_drjit_words_equal_numpy_words():
    pytest.importorskip("drjit")
    UInt32 = jit_types().UInt32
    idx = np.arange(0, 1 << 12, 3, dtype=np.uint32)
    for seed in (0, 0xFFFFFFFF):
        for d in (0, 5):
            np.testing.assert_array_equal(pseudorandom.words(idx, d, seed),
                                          np.asarray(pseudorandom.words(UInt32(idx), d, seed)))


def _inverse_mix32(y):
    y ^= y >> 16
    y = (y * pow(0x846CA68B, -1, 1 << 32)) & 0xFFFFFFFF
    y ^= (y >> 15) ^ (y >> 30)
    y = (y * pow(0x7FEB352D, -1, 1 << 32)) & 0xFFFFFFFF
    return y ^ (y >> 16)


def test_random_all_ones_word_gives_floats_below_one():
    # invert the hash chain to find the index whose word is 2^32 - 1 (the worst case)
    mask, golden, seed, dim = 0xFFFFFFFF, hashing.GOLDEN, 5, 1
    h0 = int(hashing.mix32(np.array([seed + golden], dtype=np.uint32))[0])
    a = (_inverse_mix32(mask) - (dim + 1) * golden) & mask
    index = (((_inverse_mix32(a) - h0) * pow(golden, -1, 1 << 32)) - 1) & mask
    w = pseudorandom.words(np.array([index], dtype=np.uint32), dim, seed)
    assert int(w[0]) == mask
    assert arrays.to_float64(w)[0] < 1.0
    assert arrays.to_float32(w)[0] < np.float32(1.0)


@pytest.mark.parametrize("call, match", [
    (lambda: pseudorandom.points(4, 2, "shift"), "scramble must be 'none'"),
    (lambda: pseudorandom.points(4, 2, "none", 1.5), "seed"),
    (lambda: pseudorandom.points(-1, 2), "n must be"),
    (lambda: pseudorandom.points(4, 0), "dim"),
])
def test_random_bad_input(call, match):
    with pytest.raises(ValueError, match=match):
        call()


# --- jittered ---------------------------------------------------------------------------

def cell_of(w, cells):
    """Cell floor(x K) of each word x / 2^32, exactly."""
    return ((arrays.u32(w).astype(np.uint64) * np.uint64(cells)) >> np.uint64(32)).astype(np.int64)


def test_grid_shape_is_the_most_square_factorisation():
    for n in range(1, 400):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            rows, cols = jittered.grid_shape(n)
        assert rows * cols == n and rows <= cols
        assert not any(n % r == 0 for r in range(rows + 1, math.isqrt(n) + 1)), n
        if math.isqrt(n) ** 2 == n:
            assert rows == cols == math.isqrt(n)


def test_grid_shape_warns_only_for_elongated_grids():
    with pytest.warns(UserWarning, match="1 x 7"):
        jittered.points(7, 2)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for n in (1, 2, 3, 8, 12, 16, 60, 64, 256):
            jittered.points(n, 2)
        jittered.points(7, 1)  # 1D: N cells, nothing degenerate


@pytest.mark.parametrize("n", [1, 2, 7, 12, 16, 30, 64, 97, 100, 256])
def test_exactly_one_point_per_cell_in_row_major_order(n):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        rows, cols = jittered.grid_shape(n)
        w = jittered.words(n, 5, seed=n)
    cell = cell_of(w[:, 1], rows) * cols + cell_of(w[:, 0], cols)
    np.testing.assert_array_equal(cell, np.arange(n))
    # pair (2, 3): its own jittered set, every cell once, in a shuffled order
    cell23 = cell_of(w[:, 3], rows) * cols + cell_of(w[:, 2], cols)
    np.testing.assert_array_equal(np.sort(cell23), np.arange(n))
    # the odd last coordinate: 1D jittered with N cells
    np.testing.assert_array_equal(np.sort(cell_of(w[:, 4], n)), np.arange(n))
    if n >= 12:
        assert not np.array_equal(cell23, cell)
        assert not np.array_equal(cell_of(w[:, 4], n), np.arange(n))


@pytest.mark.parametrize("n", [64, 256])
def test_jittered_pairs_are_independent(n):
    # Quartiles of x (and y) of pair 0 and of pair 1 are blocks of whole cells here, so
    # under independent cell orders their 4 x 4 table is that of a random permutation:
    # chi-square with 9 degrees of freedom (fixed margins, mean corrected by (n-1)/n),
    # summed over 200 seeds (x against x for even seeds, y against y for odd ones, so the
    # tables are independent): 1800. A nested shuffle, which keeps the top bit of the cell
    # index, fails this by far.
    seeds, stat = 200, 0.0
    for s in range(seeds):
        p = jittered.points(n, 4, seed=s)
        a, b = (0, 2) if s % 2 == 0 else (1, 3)
        table = np.zeros((4, 4))
        np.add.at(table, (np.floor(p[:, a] * 4).astype(int),
                          np.floor(p[:, b] * 4).astype(int)), 1)
        expected = np.outer(table.sum(1), table.sum(0)) / n
        stat += ((table - expected) ** 2 / expected).sum() * (n - 1) / n
    assert chi2.sf(stat, 9 * seeds) > P_MIN


def test_one_dimensional_jitter_is_in_order():
    w = jittered.words(50, 1, seed=2)
    np.testing.assert_array_equal(cell_of(w[:, 0], 50), np.arange(50))


def test_cell_words_worst_cases_stay_in_their_cell_and_below_one():
    for cells in (1, 2, 3, 7, 1000, (1 << 30) - 1, 1 << 30):
        c = np.array([0, cells // 2, cells - 1], dtype=np.uint32)
        for jitter in (0, 1, 0x7FFFFFFF, 0xFFFFFFFF):
            w = jittered.cell_words(c, cells, np.full(3, jitter, dtype=np.uint32))
            np.testing.assert_array_equal(cell_of(w, cells), c)
            assert arrays.to_float64(w).max() < 1.0
            assert arrays.to_float32(w).max() < 1.0


def test_jittered_points_in_unit_square_and_reproducible():
    a = jittered.points(256, 4, seed=11)
    assert a.min() >= 0.0 and a.max() < 1.0
    np.testing.assert_array_equal(a, sequences.points("jittered", 256, 4, seed=11))
    b = jittered.points(256, 4, seed=12)
    assert np.count_nonzero(a == b) == 0
    # not the "random" stream of the same seed
    assert np.count_nonzero(jittered.words(256, 2, 11) ==
                            np.round(pseudorandom.points(256, 2, seed=11) * 2.0 ** 32)) == 0


def f_smooth(p):
    return np.exp(p[:, 0]) * p[:, 1] ** 2


F_INTEGRAL = (math.e - 1) / 3


def jittered_variance(n):
    """Exact variance of the jittered estimate of f_smooth: (1/N^2) sum of cell variances.
    f is a product, so each cell's moments are products of 1D closed forms."""
    rows, cols = jittered.grid_shape(n, warn=False)
    a = np.arange(cols)[:, None] / cols
    b = a + 1 / cols
    c = np.arange(rows)[None, :] / rows
    d = c + 1 / rows
    ex = (np.exp(b) - np.exp(a)) * cols
    ex2 = (np.exp(2 * b) - np.exp(2 * a)) * cols / 2
    ey2 = (d ** 3 - c ** 3) * rows / 3
    ey4 = (d ** 5 - c ** 5) * rows / 5
    return float((ex2 * ey4 - (ex * ey2) ** 2).sum()) / n ** 2


def random_variance(n):
    second = (math.exp(2) - 1) / 2 / 5
    return (second - F_INTEGRAL ** 2) / n


@pytest.mark.parametrize("n", [7, 12, 16, 64])
def test_jittered_estimate_is_unbiased(n):
    seeds = 1000
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        est = np.array([f_smooth(jittered.points(n, 2, seed=s)).mean() for s in range(seeds)])
    # CLT: the mean of 1000 independent estimates is normal; 5 sigma two-sided
    assert abs(est.mean() - F_INTEGRAL) < 5 * est.std(ddof=1) / math.sqrt(seeds)


@pytest.mark.parametrize("n", [7, 12, 16, 60, 64])
def test_jittered_variance_is_the_stratified_variance_and_beats_random(n):
    seeds = 400
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        jit = np.array([f_smooth(jittered.points(n, 2, seed=s)).mean() for s in range(seeds)])
    rnd = np.array([f_smooth(pseudorandom.points(n, 2, seed=s)).mean() for s in range(seeds)])
    exact_jit, exact_rnd = jittered_variance(n), random_variance(n)
    # stratification with equal cells never raises the variance, and for a composite N
    # (a real 2D grid) it cuts it several-fold for this smooth f
    assert exact_jit < exact_rnd
    if n != 7:
        assert exact_jit < exact_rnd / 4
    # sample variances of 400 near-normal estimates lie within 1 +- 5 sqrt(2/399) = 1 +- 0.36
    # of the truth (5 sigma); we allow a factor 1.6 either way
    assert exact_jit / 1.6 < jit.var(ddof=1) < exact_jit * 1.6
    assert exact_rnd / 1.6 < rnd.var(ddof=1) < exact_rnd * 1.6
    if n != 7:
        assert jit.var(ddof=1) < rnd.var(ddof=1) / 2


@pytest.mark.parametrize("call, match", [
    (lambda: jittered.points(16, 2, "shift"), "scramble must be 'none'"),
    (lambda: jittered.points(0, 2), "n must be an integer in 1.."),
    (lambda: jittered.points(jittered.MAX_POINTS + 1, 2), "n must be an integer in 1.."),
    (lambda: jittered.points(16, 0), "dim"),
    (lambda: jittered.points(16, 2, "none", "a"), "seed"),
])
def test_jittered_bad_input(call, match):
    with pytest.raises(ValueError, match=match):
        call()
