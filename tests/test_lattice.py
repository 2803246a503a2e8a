"""Good lattice points (lowdisc.sequences.lattice): the N-rooks property, what a
Cranley-Patterson rotation keeps, the generator criteria against brute force, the paper's
(16, 7) and (64, 13), the per-pixel form in numpy and Dr.Jit, float safety and errors."""

import math
import warnings

import numpy as np
import pytest
from conftest import jit_types

from lowdisc import sequences
from lowdisc.sequences import arrays, lattice

TWO32 = 1 << 32


def coprime(n):
    return [g for g in range(1, n) if math.gcd(g, n) == 1] or [1]


def is_rooks(cols, n):
    """Every column index 0..n-1 occurs exactly once."""
    return np.array_equal(np.sort(np.asarray(cols, dtype=np.int64)), np.arange(n))


def strata(w, n):
    """Stratum floor(x N) of each word x / 2^32, in exact integer arithmetic."""
    return (arrays.u32(w).astype(np.uint64) * np.uint64(n)) >> np.uint64(32)


def brute_min_dist2(n, g):
    """N^2 times the squared minimal toroidal distance, from every pair of points."""
    k = np.arange(n)
    x, y = k, (k * g) % n
    dx = np.abs(x[:, None] - x[None, :])
    dy = np.abs(y[:, None] - y[None, :])
    d2 = np.minimum(dx, n - dx) ** 2 + np.minimum(dy, n - dy) ** 2
    return int(d2[~np.eye(n, dtype=bool)].min())


def brute_scaled_dstar(n, g):
    """N^2 D* by counting the points in every anchored box with corners on the grid i/N
    (the supremum is attained there: counts change only at point coordinates)."""
    k = np.arange(n)
    x, y = k, (k * g) % n
    i = np.arange(n + 1)[:, None, None]
    j = np.arange(n + 1)[None, :, None]
    closed = ((x <= i) & (y <= j)).sum(axis=2)
    opened = ((x < i) & (y < j)).sum(axis=2)
    area = (i * j)[:, :, 0]
    return int(max((n * closed - area).max(), (area - n * opened).max()))


# --- the point set ----------------------------------------------------------------------

def test_every_glp_set_is_an_n_rooks_pattern_in_float64_and_float32():
    cases = [(n, g) for n in range(1, 97) for g in coprime(n)]
    cases += [(1000, 1), (1000, 999), (1000, 377), (4099, 1234), ((1 << 20) + 7, 1 << 19)]
    for n, g in cases:
        w = lattice.words(n, 2, generator=g)
        for axis in (0, 1):
            assert is_rooks(strata(w[:, axis], n), n), (n, g, axis)
            # float32 keeps the top 24 bits; times N it is exact in float64
            f32 = arrays.to_float32(w[:, axis]).astype(np.float64)
            assert is_rooks(np.floor(f32 * n), n), (n, g, axis, "float32")


def test_points_are_the_exact_lattice_k_over_n_and_kg_over_n():
    # each word is the smallest 24-bit fraction not below m / N (m = k g mod N)
    for n, g in [(16, 7), (64, 13), (100, 37), (999, 2), (4097, 3)]:
        w = lattice.words(n, 2, generator=g).astype(np.int64)
        k = np.arange(n, dtype=np.int64)
        for axis, m in enumerate((k, (k * g) % n)):
            f24 = w[:, axis] >> 8
            assert np.all(w[:, axis] & 0xFF == 0)
            assert np.all(f24 * n >= m << 24)            # f24 / 2^24 >= m / N
            assert np.all((f24 - 1) * n < m << 24)       # and it is the smallest such


def test_paper_generators_reproduced_exactly():
    for n, g in [(16, 7), (64, 13)]:
        p = sequences.points("lattice", n, 2, generator=g)
        k = np.arange(n)
        np.testing.assert_array_equal(p[:, 0], k / n)
        np.testing.assert_array_equal(p[:, 1], ((k * g) % n) / n)
        np.testing.assert_array_equal(lattice.points(n, 2, "none", 0, generator=g), p)


def test_korobov_coordinates_are_powers_of_the_generator_and_each_is_stratified():
    n, g, dim = 101, 12, 5
    p = lattice.points(n, dim, generator=g)
    k = np.arange(n)
    for d in range(dim):
        m = (k * pow(g, d, n)) % n
        assert is_rooks(strata(lattice.words(n, dim, generator=g)[:, d], n), n)
        assert np.all(np.floor(p[:, d] * n) == m)


def test_korobov_warns_when_coordinates_repeat():
    # 7^2 = 49 = 1 (mod 16): coordinate 2 would equal coordinate 0
    with pytest.warns(UserWarning, match="repeats coordinate 0"):
        p = lattice.points(16, 3, generator=7)
    np.testing.assert_array_equal(p[:, 2], p[:, 0])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        lattice.points(16, 2, generator=7)
        lattice.points(101, 5, generator=12)


# --- Cranley-Patterson rotation ---------------------------------------------------------

def test_rotation_is_a_translation_modulo_one():
    # a rotated lattice minus its rotated point 0 (wrapping) is the lattice again, so
    # every difference, hence every toroidal distance, is kept exactly
    for n, g in [(16, 7), (64, 13), (100, 37), (257, 5)]:
        plain = lattice.words(n, 2, generator=g)
        for seed in range(5):
            rotated = plain + np.array([lattice.rotation_word(seed, d)[0] for d in (0, 1)],
                                       dtype=np.uint32)
            got = lattice.points(n, 2, "shift", seed, generator=g)
            np.testing.assert_array_equal(got, arrays.to_float64(rotated))
            w = np.round(got * TWO32).astype(np.uint64).astype(np.uint32)
            np.testing.assert_array_equal(w - w[0], plain)
            # still one point per column and row of the grid shifted with it
            for axis in (0, 1):
                assert is_rooks(strata(w[:, axis] - w[0, axis], n), n)


def test_rotation_keeps_the_fixed_grid_rooks_property_for_powers_of_two():
    # for N = 2^m the coordinates are exactly k/N: shifted by u they are still spaced
    # exactly 1/N apart, so every fixed column [i/N, (i+1)/N) still holds one point
    for n, g in [(16, 7), (64, 13), (256, 5)]:
        for seed in range(10):
            p = lattice.points(n, 2, "shift", seed, generator=g)
            for axis in (0, 1):
                assert is_rooks(np.floor(p[:, axis] * n), n)


def test_rotation_is_uniform_over_seeds():
    # point 0 of the rotated set is the shift itself; over 4096 seeds it must look uniform
    # on a 16 x 16 grid. Chi-square with 255 degrees of freedom; threshold at p = 1e-6.
    from scipy.stats import chi2
    shifts = np.array([lattice.points(2, 2, "shift", s, generator=1)[0] for s in range(4096)])
    cell = np.floor(shifts[:, 0] * 16) * 16 + np.floor(shifts[:, 1] * 16)
    counts = np.bincount(cell.astype(int), minlength=256)
    stat = ((counts - 16.0) ** 2 / 16.0).sum()
    assert chi2.sf(stat, 255) > 1e-6


# --- generator criteria -----------------------------------------------------------------

def test_min_toroidal_distance_matches_brute_force():
    for n in range(2, 61):
        for g in coprime(n):
            assert math.isclose(lattice.min_toroidal_distance(n, g),
                                math.sqrt(brute_min_dist2(n, g)) / n, rel_tol=1e-12), (n, g)
    assert lattice.min_toroidal_distance(1, 1) == math.inf


def test_mindist_choice_beats_or_ties_every_generator_and_is_the_smallest_best():
    for n in list(range(2, 70)) + [97, 128, 144, 233]:
        best = lattice.best_generator(n, "mindist")
        scores = {g: brute_min_dist2(n, g) for g in coprime(n)}
        assert scores[best] == max(scores.values()), n
        assert best == min(g for g, s in scores.items() if s == scores[best]), n


def test_lattice_star_discrepancy_matches_brute_force():
    for n in range(1, 22):
        for g in coprime(n):
            assert lattice.lattice_star_discrepancy(n, g) == brute_scaled_dstar(n, g) / n ** 2


def test_lattice_star_discrepancy_agrees_with_metrics_module():
    discrepancy = pytest.importorskip("lowdisc.metrics.discrepancy")
    for n, g in [(16, 7), (64, 13), (89, 55), (100, 37)]:
        p = lattice.points(n, 2, generator=g)
        # words are exact for powers of two and within 2^-24 of m/N otherwise
        tol = 0 if n & (n - 1) == 0 else 4 * 2.0 ** -24
        assert abs(discrepancy.star_discrepancy(p) - lattice.lattice_star_discrepancy(n, g)) \
            <= tol + 1e-15


def test_discrepancy_choice_is_the_smallest_minimiser():
    for n in list(range(2, 34)) + [64]:
        best = lattice.best_generator(n, "discrepancy")
        scores = {g: lattice.lattice_star_discrepancy(n, g) for g in coprime(n)}
        assert scores[best] == min(scores.values()), n
        assert best == min(g for g, s in scores.items() if s == scores[best]), n


def test_which_criterion_reproduces_the_paper_generators():
    # Derived from brute force, not assumed. N = 16: g = 7 has the strictly smallest D*
    # of all generators, so the discrepancy criterion picks it; the minimal-distance
    # criterion does not (g = 3 spreads the points further). N = 64: g = 13 is picked by
    # neither: other generators have both a larger minimal distance and a smaller D*.
    d16 = {g: brute_scaled_dstar(16, g) for g in coprime(16)}
    assert all(d16[7] < d for g, d in d16.items() if g != 7)
    assert lattice.best_generator(16, "discrepancy") == 7
    m16 = {g: brute_min_dist2(16, g) for g in coprime(16)}
    assert max(m16.values()) > m16[7]
    assert lattice.best_generator(16, "mindist") != 7
    m64 = {g: brute_min_dist2(64, g) for g in coprime(64)}
    d64 = {g: lattice.lattice_star_discrepancy(64, g) for g in coprime(64)}
    assert max(m64.values()) > m64[13] and min(d64.values()) < d64[13]
    assert lattice.best_generator(64, "mindist") != 13
    assert lattice.best_generator(64, "discrepancy") != 13


def test_default_generator_is_the_mindist_choice():
    for n in (16, 64, 100):
        g = lattice.best_generator(n, "mindist")
        np.testing.assert_array_equal(lattice.points(n, 2), lattice.points(n, 2, generator=g))


# --- the per-pixel form -----------------------------------------------------------------

def _pixels(n, keys):
    j = np.tile(np.arange(n, dtype=np.uint32), len(keys))
    key = np.repeat(np.asarray(keys, dtype=np.uint32), n)
    return j, key


def test_pixel_words_numpy_and_drjit_identical():
    pytest.importorskip("drjit")
    UInt32 = jit_types().UInt32
    for n, g in [(16, None), (64, 13), (37, None), (100, 37), (1, None)]:
        j, key = _pixels(n, [0, 7, 123456789, 0xFFFFFFFF])
        for scramble in lattice.SCRAMBLES:
            for pair in range(4):
                ref = lattice.pixel_words(j, pair, n, scramble, key, generator=g)
                as_int = lattice.pixel_words(UInt32(j), pair, n, scramble, UInt32(key),
                                             generator=g)
                as_array = lattice.pixel_words(UInt32(j), UInt32(np.full(j.size, pair)), n,
                                               scramble, UInt32(key), generator=g)
                for a, b, c in zip(ref, as_int, as_array):
                    assert isinstance(b, UInt32)
                    np.testing.assert_array_equal(a, np.asarray(b))
                    np.testing.assert_array_equal(a, np.asarray(c))


def test_pixel_pair0_is_the_lattice_and_none_is_pixel_independent():
    n, g = 64, 13
    j, key = _pixels(n, [1, 2, 99])
    plain = lattice.words(n, 2, generator=g)
    for pair in range(3):
        w = lattice.pixel_words(j, pair, n, "none", key, generator=g)
        a = np.stack(w, axis=1).reshape(3, n, 2)
        assert np.array_equal(a[0], a[1]) and np.array_equal(a[0], a[2])
        if pair == 0:
            np.testing.assert_array_equal(a[0], plain)


def lattice_order(words_xy, plain):
    """The lattice index of each point of ``words_xy`` when that set is the lattice
    ``plain`` translated modulo 2^32 (one shift per axis), else None."""
    index = {tuple(r): k for k, r in enumerate(plain.tolist())}
    for anchor in plain:
        shift = words_xy[0] - anchor
        ks = [index.get(tuple(r)) for r in (words_xy - shift).tolist()]
        if None not in ks:
            return np.array(ks)
    return None


def untent(t):
    """The inverse of ``lattice.tent_words`` (a bijection of the words)."""
    t = arrays.u32(t)
    return np.where(t & 1, (~t >> 1) | np.uint32(1 << 31), t >> 1).astype(np.uint32)


def test_later_pairs_are_reordered_copies_of_the_lattice():
    # as sets every pair is the lattice (translated by the rotation under "shift", and
    # then tent-mapped under "baker"); the order differs from pair 0's, and under "shift"
    # and "baker" from pixel to pixel
    for n, g in [(16, 7), (64, 13), (50, 7), (37, None)]:
        g = g or lattice.best_generator(n)
        plain = lattice.words(n, 2, generator=g)
        keys = [3, 0xDEADBEEF]
        j, key = _pixels(n, keys)
        for scramble in lattice.SCRAMBLES:
            order = {}
            for pair in range(4):
                w = np.stack(lattice.pixel_words(j, pair, n, scramble, key, generator=g), axis=1)
                if scramble == "baker":
                    w = untent(w)
                for p, w_pixel in enumerate(w.reshape(len(keys), n, 2)):
                    if scramble == "none":
                        assert {tuple(r) for r in w_pixel.tolist()} == \
                            {tuple(r) for r in plain.tolist()}
                    order[pair, p] = lattice_order(w_pixel, plain)
                    assert order[pair, p] is not None, (n, scramble, pair, p)
            for p in range(len(keys)):
                np.testing.assert_array_equal(order[0, p], np.arange(n))
                for pair in range(1, 4):
                    assert not np.array_equal(order[pair, p], order[0, p]), (n, pair)
                    assert not np.array_equal(order[pair, p], order[pair % 3 + 1, p])
            for pair in range(1, 4):
                same = np.array_equal(order[pair, 0], order[pair, 1])
                assert same == (scramble == "none"), (n, scramble, pair)


def test_shift_differs_between_pixels_and_pairs():
    n = 64
    j, key = _pixels(n, [11, 12])
    seen = set()
    for pair in range(3):
        w0, w1 = lattice.pixel_words(j, pair, n, "shift", key)
        for p in range(2):
            seen.add((int(w0[p * n]), int(w1[p * n])))
    assert len(seen) == 6


def test_pixel_floats_below_one_and_family_constants():
    n = 1 << 12
    j, key = _pixels(n, [0, 1, 2, 3])
    for pair in range(3):
        for w in lattice.pixel_words(j, pair, n, "shift", key):
            assert arrays.to_float32(w).max() < 1.0
            assert arrays.to_float64(w).max() < 1.0
    assert lattice.DEFAULT_SCRAMBLE in lattice.SCRAMBLES
    assert lattice.EXTENSIBLE is False
    assert lattice.check_count(16, generator=7) == 16
    assert lattice.check_count(37) == 37


# --- float safety and errors ------------------------------------------------------------

def test_largest_sizes_and_last_index_stay_below_one_in_their_stratum():
    for n in (lattice.MAX_POINTS - 1, lattice.MAX_POINTS, (1 << 23) + 1):
        for g in (1, n - 1):
            k = np.array([n - 1, n - 2, 0], dtype=np.uint32)
            for a in (1, g):
                w = lattice.coordinate_words(k, a, n)
                m = (k.astype(np.int64) * a) % n
                np.testing.assert_array_equal(strata(w, n), m)
                assert arrays.to_float32(w).max() < 1.0
                assert arrays.to_float64(w).max() < 1.0
    # the top word after rotation is 2^32 - 1; floats of it stay below one
    top = np.array([0xFFFFFFFF], dtype=np.uint32)
    assert arrays.to_float32(top)[0] < 1.0 and arrays.to_float64(top)[0] < 1.0


@pytest.mark.parametrize("call, match", [
    (lambda: lattice.points(16, 2, generator=4), "coprime"),
    (lambda: lattice.points(16, 2, generator=0), "generator must be an integer in 1..15"),
    (lambda: lattice.points(16, 2, generator=16), "generator must be an integer in 1..15"),
    (lambda: lattice.points(16, 2, generator=-3), "generator"),
    (lambda: lattice.points(16, 2, generator=2.5), "generator"),
    (lambda: lattice.points(0, 2), "n .*1..16777216"),
    (lambda: lattice.points(lattice.MAX_POINTS + 1, 2), "n .*1..16777216"),
    (lambda: lattice.points(16, 2, "owen"), "scramble must be one of 'none', 'shift'"),
    (lambda: lattice.points(16, 0), "dim"),
    (lambda: lattice.best_generator(16, "zaremba"), "criterion must be one of"),
    (lambda: lattice.best_generator(2048, "discrepancy"), "criterion 'discrepancy' needs N"),
    (lambda: lattice.check_count(0), "n .*1..16777216"),
    (lambda: lattice.check_count(64, generator=32), "coprime"),
    (lambda: lattice.pixel_words(np.zeros(4, np.uint32), 0, 16, "xor", np.zeros(4, np.uint32)),
     "scramble"),
    (lambda: lattice.pixel_words(np.array([16], np.uint32), 1, 16, "shift",
                                 np.zeros(1, np.uint32)), "j must be in 0..15"),
    (lambda: lattice.pixel_words(np.zeros(4, np.uint32), 0, 16, "shift", np.zeros(4, np.uint32),
                                 capacity=8), "capacity"),
])
def test_bad_input_raises_value_error_naming_the_parameter(call, match):
    with pytest.raises(ValueError, match=match):
        call()


def test_single_point_lattice():
    np.testing.assert_array_equal(lattice.points(1, 2), np.zeros((1, 2)))
    assert lattice.best_generator(1) == 1
    assert lattice.best_generator(1, "discrepancy") == 1


# --- the padding permutation ------------------------------------------------------------

def _quadrant_statistic(n, perm, k=4):
    """Chi-square statistic of the k x k table of (j, pi(j)) blocks over one permutation."""
    j = np.arange(n, dtype=np.int64)
    table = np.zeros((k, k))
    np.add.at(table, (j * k // n, perm.astype(np.int64) * k // n), 1)
    expected = table.sum(1, keepdims=True) * table.sum(0, keepdims=True) / n
    return ((table - expected) ** 2 / expected).sum()


def test_shuffle_index_is_a_permutation():
    for n in list(range(1, 40)) + [64, 100, 256, 1000, 4096]:
        j = np.arange(n, dtype=np.uint32)
        for key in (0, 1, 0xFFFFFFFF):
            p = lattice.shuffle_index(j, n, np.full(n, key, dtype=np.uint32))
            np.testing.assert_array_equal(np.sort(p), j)


@pytest.mark.parametrize("n", [64, 100, 256, 1000])
@pytest.mark.parametrize("k", [4, 8])
def test_shuffle_index_blocks_are_independent(n, k):
    # For a uniformly random permutation the k x k block table of (j, pi(j)) is
    # asymptotically chi-square with (k-1)^2 degrees of freedom (fixed margins); summed
    # over 400 independent keys it is chi-square with 400 (k-1)^2. A nested shuffle (which
    # keeps the top bit of j) or too few mixing rounds fails this by far.
    from scipy.stats import chi2
    keys = 400
    j = np.arange(n, dtype=np.uint32)
    stat = sum(_quadrant_statistic(n, lattice.shuffle_index(j, n, np.full(n, key, np.uint32)), k)
               for key in range(keys))
    assert chi2.sf(stat * (n - 1) / n, (k - 1) ** 2 * keys) > 1e-6


def test_shuffle_index_drjit_equals_numpy():
    pytest.importorskip("drjit")
    UInt32 = jit_types().UInt32
    for n in (1, 2, 37, 64, 100):
        j = np.tile(np.arange(n, dtype=np.uint32), 3)
        key = np.repeat(np.array([0, 5, 0xFFFFFFFF], dtype=np.uint32), n)
        np.testing.assert_array_equal(lattice.shuffle_index(j, n, key),
                                      np.asarray(lattice.shuffle_index(UInt32(j), n, UInt32(key))))
