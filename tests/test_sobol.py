"""Sobol': SciPy's points, Joe-Kuo direction numbers, randomisations that keep nets, the
per-pixel kernel form, float safety."""

import numpy as np
import pytest
from conftest import jit_types
from scipy import stats
from scipy.stats import qmc

from lowdisc.metrics import nets
from lowdisc.sequences import arrays, sobol


@pytest.mark.parametrize("dim", [1, 2, 8, 64])
def test_gray_order_equals_scipy_point_for_point(dim):
    ours = sobol.points(4096, dim, order="gray")
    ref = qmc.Sobol(dim, scramble=False).random(4096)
    assert np.array_equal(ours, ref)


def test_natural_order_equals_scipy_as_sets_on_aligned_blocks():
    """Gray code permutes every aligned block of 2^m indices onto the aligned block
    gray(k): SciPy's k-th block is our gray(k)-th as a set (the prefixes, k = 0, agree)."""
    ref = qmc.Sobol(6, scramble=False).random(2048)
    ours = sobol.points(2048, 6)
    for m in range(12):
        n = 1 << m
        for k in range(2048 // n):
            g = k ^ (k >> 1)
            a = ours[g * n:(g + 1) * n]
            b = ref[k * n:(k + 1) * n]
            assert np.array_equal(a[np.lexsort(a.T)], b[np.lexsort(b.T)]), (m, k)


def test_1024_dimensions_match_scipys_joe_kuo_table():
    ours = sobol.points(256, 1024, order="gray")
    ref = qmc.Sobol(1024, scramble=False).random(256)
    assert np.array_equal(ours, ref)


def test_direction_numbers_have_the_triangular_structure():
    """V[d][k] has its lowest set bit at position 31 - k (m_k odd), which is what makes
    every 2^m prefix a net."""
    v = sobol.direction_numbers(1024).astype(np.uint64)
    for k in range(32):
        assert np.all((v[:, k] >> np.uint64(31 - k)) & np.uint64(1) == 1)
        assert np.all(v[:, k] & np.uint64((1 << (31 - k)) - 1) == 0)


def test_random_access_equals_block_generation():
    rng = np.random.default_rng(5)
    idx = rng.integers(0, 2 ** 32, 500, dtype=np.uint64).astype(np.uint32)
    for d in (0, 1, 5, 1023):
        direct = sobol.words(idx, d)
        for i, w in zip(idx[:20], direct[:20]):
            assert sobol.block_words(1, [d], int(i))[0, 0] == w
    assert np.array_equal(sobol.block_words(3000, range(4), 12345),
                          np.stack([sobol.words(np.arange(12345, 15345, dtype=np.uint32), d)
                                    for d in range(4)], 1))


@pytest.mark.parametrize("scramble", ["xor", "owen"])
@pytest.mark.parametrize("shuffle", [False, True])
def test_randomised_prefixes_stay_nets(scramble, shuffle):
    for seed in range(4):
        pts = sobol.points(1024, 2, scramble, seed, shuffle=shuffle)
        for m in (4, 7, 10):
            assert nets.is_net(pts[: 1 << m], m), (scramble, shuffle, seed, m)


def test_index_shuffle_maps_aligned_blocks_onto_aligned_blocks():
    i = np.arange(1 << 12, dtype=np.uint32)
    for seed in range(3):
        j = sobol.shuffle_index(i, seed)
        for m in (3, 6, 9):
            blocks = (j >> m).reshape(-1, 1 << m)
            assert np.all(blocks == blocks[:, :1])       # one aligned block per block


def test_owen_scrambled_point_is_uniform_over_seeds():
    """A fixed point under random scrambles is uniform (Kolmogorov-Smirnov, p > 1e-4)."""
    vals = np.array([sobol.points(8, 2, "owen", seed)[5] for seed in range(3000)])
    for d in range(2):
        assert stats.kstest(vals[:, d], "uniform").pvalue > 1e-4


def test_owen_scrambling_converges_faster_than_monte_carlo():
    """For a smooth integrand the RMSE over scrambles falls faster than N^-1/2 (Owen's
    scrambled nets reach N^-3/2); fitted over N = 16..1024, the slope is below -1."""
    f = lambda p: np.exp(p[:, 0] * p[:, 1])            # noqa: E731
    exact = 1.3179021514544038                          # integral of exp(xy), unit square
    ns = [16, 64, 256, 1024]
    rmse = [np.sqrt(np.mean([(f(sobol.points(n, 2, "owen", s)).mean() - exact) ** 2
                             for s in range(60)])) for n in ns]
    slope = np.polyfit(np.log(ns), np.log(rmse), 1)[0]
    assert slope < -1.0, (slope, rmse)


def test_floats_stay_below_one_for_the_worst_words():
    worst = np.array([0xFFFFFFFF, 0xFFFFFF80, 0xFFFFFF7F, 0x7FFFFFFF], dtype=np.uint32)
    assert np.all(arrays.to_float64(worst) < 1.0)
    assert np.all(arrays.to_float32(worst) < np.float32(1.0))
    # the all-ones index gives all-ones words in dimension 0
    assert sobol.words(np.array([0xFFFFFFFF], dtype=np.uint32), 0)[0] == 0xFFFFFFFF
    assert np.all(sobol.points(1 << 12, 8, "owen", 3) < 1.0)


def test_pixel_words_numpy_equals_drjit():
    pytest.importorskip("drjit")
    UInt32 = jit_types().UInt32
    rng = np.random.default_rng(1)
    j = np.tile(np.arange(16, dtype=np.uint32), 8)
    key = np.repeat(rng.integers(0, 2 ** 32, 8, dtype=np.uint64).astype(np.uint32), 16)
    pixel = np.repeat(np.arange(8, dtype=np.uint32), 16)
    for scramble in sobol.SCRAMBLES:
        for pair in (0, 1, 5):
            a = sobol.pixel_words(j, pair, 16, scramble, key, pixel=pixel)
            b = sobol.pixel_words(UInt32(j), UInt32(pair), 16, scramble, UInt32(key),
                                  pixel=UInt32(pixel))
            assert all(np.array_equal(x, np.array(y)) for x, y in zip(a, b)), (scramble, pair)


def test_bad_arguments():
    with pytest.raises(ValueError, match="scramble"):
        sobol.points(4, 2, "bogus")
    with pytest.raises(ValueError, match="dim"):
        sobol.points(4, 1025)
    with pytest.raises(ValueError, match="order"):
        sobol.points(4, 2, order="random")


def test_counts_capacities_and_index_ranges_are_checked():
    """Indices are one word: counts beyond 2^32, a capacity below the count and a point
    range past 2^32 are refused (they used to wrap or fail deep inside a shift)."""
    for bad in (0, -3, 2 ** 32 + 1, 2.5):
        with pytest.raises(ValueError, match=r"sample_count must be an integer in 1\.\.2\^32"):
            sobol.check_count(bad)
    assert sobol.check_count(2 ** 32) == 2 ** 32
    with pytest.raises(ValueError, match=r"capacity must be None or an integer in 8\.\.2\^32"):
        sobol.pixel_words(np.arange(8, dtype=np.uint32), 0, 8, "owen", 1, capacity=4)
    with pytest.raises(ValueError, match=r"start must be an integer in 0\.\.2\^32 - n"):
        sobol.points(4, start=2 ** 32 - 2, order="gray")
    with pytest.raises(ValueError, match=r"n must be an integer in 1\.\.2\^32"):
        sobol.points(2.5)


@pytest.mark.parametrize("backend", ["numpy", "drjit"])
def test_dimension_1_by_the_binomial_transform_equals_the_matrix_loop(backend):
    # words(i, 1, bits) takes dimension 1 from dimension 0 in log2(bits) masked shifts
    # (Pascal's triangle mod 2); it must be the generator-matrix product for every bit
    # count and every index below 2^bits, including the all-ones and top-bit indices
    v = sobol.direction_numbers(2)[1]
    rng = np.random.default_rng(7)
    if backend == "drjit":
        pytest.importorskip("drjit")
        UInt32 = jit_types().UInt32
    for bits in range(1, 33):
        top = (1 << bits) - 1
        i = np.concatenate([rng.integers(0, top + 1, 4000, dtype=np.uint64),
                            [0, 1, top, top >> 1, 1 << (bits - 1)]]).astype(np.uint32)
        expected = sobol.matrix_words(i, v, bits)
        got = sobol.words(UInt32(i) if backend == "drjit" else i, 1, bits)
        assert np.array_equal(np.array(got, dtype=np.uint32), expected), bits
    assert bits > sobol.PASCAL_FROM_BITS          # the shortcut itself was exercised


@pytest.mark.parametrize("bad", ["no", 1, None])
def test_shuffle_must_be_a_boolean(bad):
    # any truthy value shuffled before
    with pytest.raises(ValueError, match="shuffle must be True or False"):
        sobol.points(4, 1, shuffle=bad)
