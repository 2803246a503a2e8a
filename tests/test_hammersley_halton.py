"""Tests of the radical-inverse families: radical_inverse, hammersley, halton.

Exactness against fractions.Fraction; the stratification that theory promises (Hammersley
2^m sets are (0, m, 2)-nets, the first b^k Halton points fill the b^k intervals of base b,
the first 2^a 3^b fill the 2^a x 3^b grid) before and after every randomisation, checked on
the returned words, whose float64 values are exactly word / 2^32; statistical properties of
the randomisations with fixed seeds and stated bounds; numpy against Dr.Jit; the per-pixel
contract of sequences/__init__.py; and bad input.
"""

from fractions import Fraction
import math

import numpy as np
import pytest
from conftest import jit_types
from scipy import stats

from lowdisc.sequences import arrays, halton, hammersley, points, radical_inverse as ri

TWO32 = 1 << 32

# Statistical checks use fixed seeds, so each is deterministic; the bounds are chosen so that
# a correct implementation would fail one with probability about 1e-6 had the seeds been drawn
# at random (chi-square upper quantile 1e-6; 5 standard errors for means and correlations).
P_FAIL = 1e-6
Z_BOUND = 5.0


def exact_word(index: int, base: int) -> int:
    """ceil(Phi_base(index) 2^32) clamped to 2^32 - 1, from exact rational arithmetic."""
    x, scale = Fraction(0), Fraction(1, base)
    while index:
        index, d = divmod(index, base)
        x += d * scale
        scale /= base
    return min(math.ceil(x * TWO32), TWO32 - 1)


def words_of(p: np.ndarray) -> np.ndarray:
    """Float64 points back to their words (exact: every value is word / 2^32)."""
    w = p * TWO32
    assert np.array_equal(w, np.floor(w))
    return w.astype(np.uint64)


def cells(w: np.ndarray, count: int) -> np.ndarray:
    """Interval i of [i/count, (i+1)/count) holding the float word / 2^32, exactly."""
    return (np.asarray(w, dtype=np.uint64) * np.uint64(count)) >> np.uint64(32)


def is_binary_net(xw, yw, m: int) -> bool:
    """Every elementary interval 2^-a x 2^-(m-a) holds exactly one of the 2^m points."""
    xw, yw = np.asarray(xw, np.uint64), np.asarray(yw, np.uint64)
    if len(xw) != 1 << m:
        return False
    for a in range(m + 1):
        code = (cells(xw, 1 << a) << np.uint64(m - a)) | cells(yw, 1 << (m - a))
        if len(np.unique(code)) != 1 << m:
            return False
    return True


def one_per_cell(w, count: int) -> bool:
    return np.array_equal(np.sort(cells(w, count)), np.arange(count, dtype=np.uint64))


def keys(k: int, n: int) -> np.ndarray:
    """Pixel key k for each of n lanes."""
    return np.full(n, k, dtype=np.uint32)


# --- radical inverse: exactness and range ------------------------------------------------

def test_primes_are_the_first_1024_primes():
    p = [int(v) for v in ri.PRIMES]
    assert len(p) >= 1024 and p[0] == 2
    is_prime = [all(k % q for q in range(2, math.isqrt(k) + 1)) for k in range(2, p[-1] + 1)]
    assert p == [k for k, prime in zip(range(2, p[-1] + 1), is_prime) if prime]


BASES = (2, 3, 5, 7, 11, 13, 31, 97, 257, 1021, 8161, 65521, 4, 10, 6)


def edge_indices(base: int) -> list[int]:
    """0, 1, the largest words, and every all-(b-1) digit pattern b^k - 1 below 2^32."""
    out = [0, 1, base - 1, base, TWO32 - 1, TWO32 - 2, 1 << 31, (1 << 31) - 1]
    k = 1
    while base ** k - 1 < TWO32:
        out += [base ** k - 1, base ** k]
        k += 1
    return [i for i in out if i < TWO32]


@pytest.mark.parametrize("base", BASES)
def test_words_equal_exact_fractions(base):
    rng = np.random.default_rng(base)
    idx = [int(i) for i in rng.integers(0, TWO32, 300, dtype=np.uint64)]
    idx += [int(i) for i in rng.integers(0, 5000, 100)] + edge_indices(base)
    want = np.array([exact_word(i, base) for i in idx], dtype=np.uint64)
    got = ri.radical_inverse_words(np.array(idx, dtype=np.uint64), base)
    assert got.dtype == np.uint32
    assert np.array_equal(got.astype(np.uint64), want)
    # Dr.Jit runs the digit-by-digit loop with multiply-high divisions
    UInt32 = jit_types().UInt32
    jit = ri.radical_inverse_words(UInt32(np.array(idx, dtype=np.uint64).astype(np.uint32)), base)
    assert np.array_equal(np.array(jit, dtype=np.uint64), want)


def test_all_ones_digit_patterns_stay_below_one():
    # 2^32 - 1 in base 2 and 3^20 - 1 in base 3 are the largest all-ones patterns of a word
    assert int(ri.radical_inverse_words(TWO32 - 1, 2)) == TWO32 - 1
    assert int(ri.radical_inverse_words(3 ** 20 - 1, 3)) == exact_word(3 ** 20 - 1, 3)
    for base in [int(b) for b in ri.PRIMES[:40]] + [int(ri.PRIMES[-1])]:
        d = ri.digit_count(base, TWO32 - 1)
        ones = [base ** k - 1 for k in range(1, d + 1) if base ** k - 1 < TWO32]
        idx = np.array(ones + [TWO32 - 1], dtype=np.uint64)
        w = ri.radical_inverse_words(idx, base)
        # Phi_b(b^k - 1) = 1 - b^-k; a word that rounded past 2^32 - 1 would wrap to ~0
        assert np.all(w[: len(ones)].astype(np.float64) >= (1 - 1 / base) * TWO32 - 1)
        assert np.all(arrays.to_float64(w) < 1.0)
        assert np.all(arrays.to_float32(w) < np.float32(1.0))
        assert np.all(ri.radical_inverse(idx, base) < 1.0)


def test_worst_case_horner_inputs_clamp_below_one():
    # The largest scrambled value: every digit b - 1 and the largest tail word, one digit
    # per step and joined into blocks of radix b^k; the exact value is within 2^-32 of 1
    tail = np.array([TWO32 - 1], dtype=np.uint32)
    for base in (3, 5, 8161, 65521):
        for count in (1, 5, 21):
            digits = [np.array([base - 1], dtype=np.uint32)] * count
            assert int(ri._horner([(d, base) for d in digits], tail)[0]) == TWO32 - 1
            assert int(ri._horner(ri._digit_terms(digits, base), tail)[0]) == TWO32 - 1


def test_digits_drop_the_higher_digits():
    idx = np.arange(0, 3 ** 9, 7, dtype=np.uint32)
    for digits in (1, 4, 8):
        want = [exact_word(int(i) % 3 ** digits, 3) for i in idx]
        assert ri.radical_inverse_words(idx, 3, digits).tolist() == want


@pytest.mark.parametrize("d", [3, 5, 7, 11, 3 ** 5, 8161, 65521, 1 << 20, (1 << 31) - 1])
def test_magic_division_is_exact(d):
    rng = np.random.default_rng(d)
    x = rng.integers(0, TWO32, 20000, dtype=np.uint64)
    special = [0, 1, d - 1, d, d + 1, TWO32 - 1, TWO32 - d, (TWO32 // d) * d,
               (TWO32 // d) * d - 1]
    x = np.concatenate([x, np.array([s for s in special if 0 <= s < TWO32], dtype=np.uint64)])
    assert np.array_equal(ri._divide_magic(x.astype(np.uint32), d).astype(np.uint64), x // d)


# --- radical inverse: scrambles ----------------------------------------------------------

def level_digit(w, base: int, k: int) -> np.ndarray:
    """Digit k (0 = most significant) of the float word / 2^32 in base b."""
    return cells(w, base ** (k + 1)) % np.uint64(base)


@pytest.mark.parametrize("base", [3, 5, 13])
def test_permute_maps_each_digit_position_by_one_bijection(base):
    idx = np.arange(base ** 4, dtype=np.uint32)
    for seed in range(4):
        w = ri.scrambled_radical_inverse_words(idx, base, "permute", seed, digits=4)
        for k in range(4):
            orig = (idx // base ** k) % base
            new = level_digit(w, base, k)
            pairs = set(zip(orig.tolist(), new.tolist()))
            assert len(pairs) == base and len({b for _, b in pairs}) == base


@pytest.mark.parametrize("base", [3, 5])
def test_owen_is_nested_and_depends_on_the_prefix(base):
    idx = np.arange(base ** 4, dtype=np.uint32)
    depends = {k: 0 for k in range(1, 4)}
    for seed in range(8):
        w = ri.scrambled_radical_inverse_words(idx, base, "owen", seed, digits=4)
        for k in range(4):
            prefix = idx % base ** k
            maps = {}
            for p, d, e in zip(prefix.tolist(), ((idx // base ** k) % base).tolist(),
                               level_digit(w, base, k).tolist()):
                maps.setdefault(p, {}).setdefault(d, set()).add(e)
            # given the prefix, digit k is mapped by one bijection
            for m in maps.values():
                assert all(len(v) == 1 for v in m.values())
                assert len({next(iter(v)) for v in m.values()}) == base
            if k >= 1:
                depends[k] += len({tuple(sorted((d, next(iter(v))) for d, v in m.items()))
                                   for m in maps.values()}) > 1
    # A scramble keyed by the position alone never differs between prefixes. With
    # independent affine maps, the b prefixes of level 1 all get one map with probability
    # (b (b - 1))^-(b - 1) <= 1/36; five or more of 8 seeds doing so has probability < 1e-6.
    assert depends[1] >= 4 and depends[2] >= 4 and depends[3] >= 4


@pytest.mark.parametrize("scramble", ["permute", "owen", "affine"])
@pytest.mark.parametrize("base", [5, 7])
def test_digit_maps_send_two_digits_to_a_uniform_pair(scramble, base):
    # the affine maps are 2-transitive: for digits 0 and 1 (indices 0 and 1, first digit,
    # empty prefix) the images differ by a uniform nonzero amount mod b; a digital shift
    # would always differ by 1
    seeds = np.arange(3000, dtype=np.uint32)
    first = [level_digit(ri.scrambled_radical_inverse_words(
        np.full(3000, i, np.uint32), base, scramble, seeds, digits=3), base, 0).astype(np.int64)
        for i in (0, 1)]
    diff = (first[1] - first[0]) % base
    assert np.all(diff != 0)
    counts = np.bincount(diff, minlength=base)[1:]
    assert stats.chisquare(counts).statistic < stats.chi2.isf(P_FAIL, base - 2)
    shifted = [level_digit(ri.scrambled_radical_inverse_words(
        np.full(100, i, np.uint32), base, "shift", seeds[:100], digits=3), base, 0)
        .astype(np.int64) for i in (0, 1)]
    assert np.all((shifted[1] - shifted[0]) % base == 1)


@pytest.mark.parametrize("scramble", ["shift", "permute", "owen", "affine"])
@pytest.mark.parametrize("base", [2, 3, 5, 31])
def test_scrambled_point_is_uniform(scramble, base):
    seeds = np.arange(4000, dtype=np.uint32)
    for index in (5, 2 ** 20 + 3):
        w = ri.scrambled_radical_inverse_words(np.full(4000, index, np.uint32), base,
                                               scramble, seeds)
        counts = np.bincount(cells(w, 20).astype(np.int64), minlength=20)
        assert stats.chisquare(counts).statistic < stats.chi2.isf(P_FAIL, 19)


@pytest.mark.parametrize("scramble", ["shift", "permute", "owen", "affine"])
def test_random_tail_is_uniform_within_the_last_digit(scramble):
    # with 2 digits in base 3 the point's position inside its 1/9 cell is the tail
    seeds = np.arange(4000, dtype=np.uint32)
    w = ri.scrambled_radical_inverse_words(np.full(4000, 4, np.uint32), 3, scramble, seeds,
                                           digits=2)
    inside = (w.astype(np.uint64) * np.uint64(9)) % np.uint64(TWO32)
    counts = np.bincount(cells(inside, 16).astype(np.int64), minlength=16)
    assert stats.chisquare(counts).statistic < stats.chi2.isf(P_FAIL, 15)


@pytest.mark.parametrize("scramble", ["permute", "owen", "affine"])
@pytest.mark.parametrize("base", [3, 7])
def test_scrambled_strata_survive_at_float_resolution(scramble, base):
    # the first b^k points keep one point per interval at every level k <= digits
    k = 5 if base == 3 else 3
    idx = np.arange(base ** k, dtype=np.uint32)
    for seed in range(20):
        w = ri.scrambled_radical_inverse_words(idx, base, scramble, seed, digits=k)
        for level in range(1, k + 1):
            assert one_per_cell(w[: base ** level], base ** level)


def pair_digit_counts(scramble, base, x, x2, k, digits, levels, seeds=6000):
    """Counts of the joint digits at positions ``levels`` (all >= k) of the points of
    indices x and x2, which first differ in digit k, over ``seeds`` seeds; asserts that
    digits 0..k-1 agree."""
    s = np.arange(seeds, dtype=np.uint32)
    w = [ri.scrambled_radical_inverse_words(np.full(seeds, i, np.uint32), base, scramble, s,
                                            digits=digits) for i in (x, x2)]
    for level in range(k):
        assert np.array_equal(level_digit(w[0], base, level), level_digit(w[1], base, level))
    code = np.zeros(seeds, dtype=np.int64)
    for level in levels:
        for v in w:
            code = code * base + level_digit(v, base, level).astype(np.int64)
    return np.bincount(code, minlength=base ** (2 * len(levels)))


def owen_pair_statistic(counts, base, levels, k):
    """Chi-square of the counts against Owen's pairwise law at digit positions ``levels``
    of two points whose indices first differ in digit k: digit k a uniform pair of
    distinct digits, every later digit an independent uniform pair. Cells the law forbids
    must be empty."""
    allowed = np.ones((base,) * (2 * len(levels)), dtype=bool)
    if k in levels:
        at = 2 * levels.index(k)
        for d in range(base):
            index = [slice(None)] * (2 * len(levels))
            index[at] = index[at + 1] = d
            allowed[tuple(index)] = False  # digit k: the two points never agree
    allowed = allowed.ravel()
    assert counts[~allowed].sum() == 0
    return stats.chisquare(counts[allowed]).statistic, allowed.sum() - 1


AFFINE_PAIRS = [  # (base, digits, index, index, first differing digit)
    (3, 4, 5, 5 + 3 * 2, 1),            # fast path: a n + c mod 3^4
    (3, 4, 0, 1, 0),
    (3, 4, 20, 20 + 27, 3),
    (5, 3, 7, 7 + 25 * 4, 2),
    (2, 32, 6, 6 + 8, 3),               # base 2 over the whole word
    (3, 13, 100, 100 + 3 ** 10, 10),    # beyond the affine digits: the nested chain
    (3, 13, 100, 100 + 3 ** 11, 11),
    (3, 13, 100, 100 + 2 * 3 ** 4, 4),  # first difference inside the affine part: the
]                                       # chain's digits must be independent uniform too


@pytest.mark.parametrize("base,digits,x,x2,k", AFFINE_PAIRS)
def test_affine_scramble_has_owens_pairwise_law(base, digits, x, x2, k):
    # What makes its variance Owen's (radical_inverse's proof), checked on every digit from
    # k on, two positions at a time (so the top digits of the multiplier and the chain
    # beyond the affine digits are covered). A random digit permutation ("permute", not
    # nested) fails the same check: it maps equal later digits of the two points to equal
    # digits.
    windows = [list(range(lo, min(lo + 2, digits))) for lo in range(k, digits, 2)]
    for levels in windows:
        counts = pair_digit_counts("affine", base, x, x2, k, digits, levels)
        stat, dof = owen_pair_statistic(counts, base, levels, k)
        assert stat < stats.chi2.isf(P_FAIL, dof), (levels, stat, dof)
    if base > 2 and len(windows[0]) == 2:
        counts = pair_digit_counts("permute", base, x, x2, k, digits, windows[0])
        stat, dof = owen_pair_statistic(counts, base, windows[0], k)
        assert stat > stats.chi2.isf(P_FAIL, dof)


def test_affine_and_owen_halton_variances_agree():
    # Same pairwise law, so the same variance: the estimator variance of a smooth
    # integrand over 72 pixel samples agrees between "affine" and "owen" (two-sided F test
    # at P_FAIL), while both beat plain Monte Carlo by far.
    n, pixels = 72, 20000
    j = np.tile(np.arange(n, dtype=np.uint32), pixels)
    key = np.repeat(np.arange(pixels, dtype=np.uint32) * np.uint32(2654435761), n)

    def f(x, y):
        return np.exp(x * y) + np.sin(3 * x + y)

    var = {}
    for scramble in ("affine", "owen"):
        for pair in (0, 2):
            x, y = (arrays.to_float64(w) for w in halton.pixel_words(j, pair, n, scramble,
                                                                      key))
            est = f(x, y).reshape(pixels, n).mean(axis=1)
            var[scramble, pair] = est.var(ddof=1)
    lo, hi = stats.f.ppf([P_FAIL / 2, 1 - P_FAIL / 2], pixels - 1, pixels - 1)
    rng = np.random.default_rng(1)
    u = rng.random((pixels, n, 2))
    mc = f(u[..., 0], u[..., 1]).mean(axis=1).var(ddof=1)
    for pair in (0, 2):
        ratio = var["affine", pair] / var["owen", pair]
        assert lo < ratio < hi, (pair, ratio)
        assert var["affine", pair] < mc / 20, (pair, var["affine", pair], mc)


def test_numpy_and_drjit_words_are_identical():
    import drjit as dr
    UInt32 = jit_types().UInt32
    rng = np.random.default_rng(7)
    idx = rng.integers(0, TWO32, 3000, dtype=np.uint64).astype(np.uint32)
    idx[:4] = [0, TWO32 - 1, 3 ** 20 - 1, 1]
    seeds = rng.integers(0, TWO32, 3000, dtype=np.uint64).astype(np.uint32)
    for base in (2, 3, 5, 7, 8161):
        for scramble in ri.SCRAMBLES:
            for digits in (None, 1, min(5, ri.digit_count(base))):
                for seed, jseed in ((12345, 12345), (seeds, UInt32(seeds))):
                    a = ri.scrambled_radical_inverse_words(idx, base, scramble, seed, digits)
                    b = ri.scrambled_radical_inverse_words(UInt32(idx), base, scramble, jseed,
                                                           digits)
                    assert isinstance(b, UInt32)
                    assert np.array_equal(a, np.array(b)), (base, scramble, digits)
    dr.eval()


# --- Hammersley --------------------------------------------------------------------------

def test_hammersley_points_are_n_over_n_and_radical_inverses():
    n = 20
    p = hammersley.points(n, 5)
    w = words_of(p)
    for j in range(n):
        assert w[j, 0] == math.ceil(Fraction(j, n) * TWO32)
        for d, base in enumerate((2, 3, 5, 7), start=1):
            assert w[j, d] == exact_word(j, base)


@pytest.mark.parametrize("n", [1, 3, 7, 100, 1000, 4095, TWO32 - 1])
def test_hammersley_first_coordinate_is_n_rooks_and_below_one(n):
    j = np.unique(np.concatenate([np.arange(min(n, 5000)), [n - 1, n // 2]])).astype(np.uint64)
    w = hammersley.fraction_words(j.astype(np.uint32), n).astype(np.uint64)
    assert np.array_equal(cells(w, n), j)  # point j in column j: [j/n, (j+1)/n)
    assert np.all(arrays.to_float32(w.astype(np.uint32)) < 1) and np.all(w < TWO32)


@pytest.mark.parametrize("scramble", ["none", "xor", "owen"])
def test_hammersley_power_of_two_sets_are_nets(scramble):
    for m in range(0, 13):
        for seed in (range(1) if scramble == "none" else range(3)):
            w = words_of(hammersley.points(1 << m, 2, scramble, seed))
            assert is_binary_net(w[:, 0], w[:, 1], m), (m, seed)


def test_hammersley_net_check_detects_a_broken_set():
    # swapping two y values of a net breaks it (the check can fail)
    w = words_of(hammersley.points(64, 2))
    w[[1, 2], 1] = w[[2, 1], 1]
    assert not is_binary_net(w[:, 0], w[:, 1], 6)


@pytest.mark.parametrize("scramble", ["none", "xor", "owen"])
def test_hammersley_higher_dimensions_keep_their_strata(scramble):
    # dims 2, 3 are Phi_3, Phi_5 of j < 81: 81 = 3^4 points fill the 3^4 intervals of base 3,
    # and in base 5 every interval of level k holds floor or ceil of 81 / 5^k points
    for seed in range(3):
        w = words_of(hammersley.points(81, 4, scramble, seed))
        assert one_per_cell(w[:, 2], 81)
        for k in (1, 2):
            counts = np.bincount(cells(w[:, 3], 5 ** k).astype(np.int64), minlength=5 ** k)
            assert set(counts.tolist()) <= {81 // 5 ** k, 81 // 5 ** k + 1}


def smooth(p: np.ndarray) -> np.ndarray:
    """prod_d (e^x_d) / (e - 1)^dim: integral exactly 1 over the unit cube."""
    return np.prod(np.exp(p) / (math.e - 1), axis=1)


def assert_unbiased(estimates, truth: float):
    estimates = np.asarray(estimates)
    se = estimates.std(ddof=1) / math.sqrt(len(estimates))
    assert se > 0
    assert abs(estimates.mean() - truth) < Z_BOUND * se


@pytest.mark.parametrize("scramble", ["xor", "owen"])
@pytest.mark.parametrize("n", [64, 48])
def test_hammersley_scrambled_estimates_are_unbiased(scramble, n):
    assert_unbiased([smooth(hammersley.points(n, 3, scramble, s)).mean() for s in range(300)],
                    1.0)


@pytest.mark.parametrize("scramble", ["xor", "owen"])
def test_hammersley_scrambled_points_are_uniform(scramble):
    # point 5 of 64 over 3000 seeds, jointly in a 5 x 5 grid of (x, y)
    w = np.array([words_of(hammersley.points(64, 2, scramble, s))[5] for s in range(3000)])
    counts = np.bincount((cells(w[:, 0], 5) * 5 + cells(w[:, 1], 5)).astype(np.int64),
                         minlength=25)
    assert stats.chisquare(counts).statistic < stats.chi2.isf(P_FAIL, 24)


# --- Halton ------------------------------------------------------------------------------

@pytest.mark.parametrize("scramble", ["none", "permute", "owen", "affine"])
def test_halton_prefixes_fill_the_intervals_of_each_base(scramble):
    dims = 6  # bases 2, 3, 5, 7, 11, 13
    for seed in (range(1) if scramble == "none" else range(3)):
        w = words_of(halton.points(4096, dims, scramble, seed))
        for d in range(dims):
            b = halton.base(d)
            k = 1
            while b ** k <= 4096:
                assert one_per_cell(w[: b ** k, d], b ** k), (b, k, seed)
                # an aligned later block of b^k points does the same
                start = (4096 // b ** k - 1) * b ** k
                assert one_per_cell(w[start: start + b ** k, d], b ** k), (b, k, seed)
                k += 1


@pytest.mark.parametrize("scramble", ["none", "permute", "owen", "affine"])
def test_halton_2d_prefixes_fill_the_crt_grid(scramble):
    for seed in (range(1) if scramble == "none" else range(3)):
        w = words_of(halton.points(3456, 2, scramble, seed))
        for a in range(8):
            for b in range(6):
                n = 2 ** a * 3 ** b
                if n > 3456:
                    continue
                code = cells(w[:n, 0], 2 ** a) * np.uint64(3 ** b) + cells(w[:n, 1], 3 ** b)
                assert len(np.unique(code)) == n, (a, b, seed)


def test_halton_is_extensible_and_start_is_consistent():
    for scramble in halton.SCRAMBLES:
        full = halton.points(500, 4, scramble, 11)
        assert np.array_equal(halton.points(37, 4, scramble, 11), full[:37])
        assert np.array_equal(halton.points(100, 4, scramble, 11, start=400), full[400:])


def test_halton_unscrambled_equals_exact_radical_inverses():
    w = words_of(halton.points(50, 4, start=TWO32 - 50))
    for row, j in enumerate(range(TWO32 - 50, TWO32)):
        assert [int(v) for v in w[row]] == [exact_word(j, b) for b in (2, 3, 5, 7)]


def test_halton_largest_index_below_one_in_every_dimension():
    for scramble in halton.SCRAMBLES:
        p = halton.points(1, halton.MAX_DIM, scramble, 3, start=TWO32 - 1)
        assert p.shape == (1, halton.MAX_DIM) and np.all(p < 1.0) and np.all(p >= 0.0)


@pytest.mark.parametrize("scramble", ["permute", "owen", "affine"])
def test_halton_scrambled_estimates_are_unbiased(scramble):
    assert_unbiased([smooth(halton.points(50, 4, scramble, s)).mean() for s in range(300)], 1.0)


@pytest.mark.parametrize("scramble", ["permute", "owen", "affine"])
def test_halton_scrambled_points_are_uniform(scramble):
    w = np.array([words_of(halton.points(1, 3, scramble, s, start=7))[0] for s in range(1500)])
    for d in range(3):
        counts = np.bincount(cells(w[:, d], 10).astype(np.int64), minlength=10)
        assert stats.chisquare(counts).statistic < stats.chi2.isf(P_FAIL, 9)


# --- per-pixel form (contract in sequences/__init__.py) ----------------------------------

FAMILIES = (hammersley, halton)


def pixel(family, n, pair, scramble, key, capacity=None):
    """Words (x, y) of samples 0..n-1 of pair ``pair`` of the pixel keyed ``key``."""
    j = np.arange(n, dtype=np.uint32)
    x, y = family.pixel_words(j, pair, n, scramble, keys(key, n), capacity=capacity)
    return x.astype(np.uint64), y.astype(np.uint64)


def test_contract_constants():
    for family in FAMILIES:
        assert family.DEFAULT_SCRAMBLE in family.SCRAMBLES and "none" in family.SCRAMBLES
    assert hammersley.EXTENSIBLE is False and halton.EXTENSIBLE is True
    assert hammersley.check_count(12) == 12 and halton.check_count(1) == 1


@pytest.mark.parametrize("scramble", hammersley.SCRAMBLES)
def test_hammersley_pixel_pairs_are_nets(scramble):
    for m in range(0, 9):
        for key in range(3):
            for pair in (0, 1, 7):
                x, y = pixel(hammersley, 1 << m, pair, scramble, key)
                assert is_binary_net(x, y, m), (m, key, pair)


def test_hammersley_pixel_none_is_the_plain_set_in_every_pixel():
    for n in (16, 12):
        plain = words_of(hammersley.points(n, 2))
        x, y = pixel(hammersley, n, 0, "none", 1)
        assert np.array_equal(x, plain[:, 0]) and np.array_equal(y, plain[:, 1])
        for pair in (0, 1, 2):
            assert all(np.array_equal(a, b) for a, b in
                       zip(pixel(hammersley, n, pair, "none", 1),
                           pixel(hammersley, n, pair, "none", 99)))
        # later pairs are the same set in another order, not a copy of pair 0
        for pair in (1, 2):
            x1, y1 = pixel(hammersley, n, pair, "none", 1)
            assert sorted(zip(x1.tolist(), y1.tolist())) == sorted(zip(x.tolist(), y.tolist()))
            assert not np.array_equal(x1, x)


@pytest.mark.parametrize("family", FAMILIES, ids=["hammersley", "halton"])
def test_pixel_keys_randomise_the_position(family):
    for scramble in family.SCRAMBLES[1:]:
        for n in (16, 12):
            assert not np.array_equal(pixel(family, n, 0, scramble, 1)[0],
                                      pixel(family, n, 0, scramble, 2)[0])


@pytest.mark.parametrize("family", FAMILIES, ids=["hammersley", "halton"])
def test_pixel_pairs_are_not_coupled_within_a_pixel(family):
    # Within one pixel the samples of two pairs, (x_a(j), x_b(j)) over j, must spread over
    # the square. Two scrambles of the same radical inverse would not: their leading 4 bits
    # determine each other, so 256 samples would fill 16 of the 16 x 16 cells. Independent
    # index shuffles fill about 256 (1 - 1/e) = 162 (standard deviation about 5 for random
    # placement); 100 is far from both.
    # (200 samples: about 256 (1 - e^(-200/256)) = 140 cells, standard deviation about 5.)
    for n, bound in ((256, 100), (200, 90)):
        for scramble in family.SCRAMBLES:
            for key in range(3):
                w = {pair: pixel(family, n, pair, scramble, key) for pair in (0, 1, 2)}
                for a, b in ((0, 1), (1, 2), (0, 2)):
                    for ca in (0, 1):
                        for cb in (0, 1):
                            code = cells(w[a][ca], 16) * np.uint64(16) + cells(w[b][cb], 16)
                            occupied = len(np.unique(code))
                            assert occupied > bound, (n, scramble, key, a, b, ca, cb, occupied)


def test_horner_tail_keeps_the_point_in_its_last_digit_cell():
    # the safe tail range [0, 2^32 - b^D] keeps the rounded word inside the point's interval
    # of level D (module docstring), for the largest and the smallest tail
    rng = np.random.default_rng(2)
    for base, digits in ((3, 5), (5, 4), (3, 20), (8161, 2)):
        e = [rng.integers(0, base, 2000).astype(np.uint32) for _ in range(digits)]
        e[0][:1] = base - 1
        cell = np.zeros(2000, dtype=np.uint64)
        for d in e:
            cell = cell * np.uint64(base) + d
        for tail in (0, TWO32 - base ** digits):
            w = ri._horner([(d, base) for d in e], np.full(2000, tail, dtype=np.uint32))
            assert np.array_equal(cells(w, base ** digits), cell), (base, digits, tail)
        # and the tail drawn from a hash never leaves that range
        extremes = np.array([0, 1, TWO32 - 2, TWO32 - 1], dtype=np.uint32)
        tails = ri._tail(extremes, base ** digits).astype(np.int64)
        assert tails.min() == 0 and tails.max() == TWO32 - base ** digits


def test_halton_pixel_none_is_the_sequence_prefix():
    plain = words_of(halton.points(40, 2))
    for capacity in (None, 64, 1000):
        x, y = pixel(halton, 40, 0, "none", 5, capacity)
        assert np.array_equal(x, plain[:, 0]) and np.array_equal(y, plain[:, 1])
        x2, y2 = pixel(halton, 40, 0, "none", 6, capacity)
        assert np.array_equal(x, x2) and np.array_equal(y, y2)
    for pair in (1, 2):
        assert all(np.array_equal(a, b) for a, b in zip(pixel(halton, 40, pair, "none", 1, 64),
                                                       pixel(halton, 40, pair, "none", 2, 64)))


def test_halton_pixel_none_reads_consecutive_blocks_of_one_sequence():
    # the paper's set-up: pixel p takes points p * capacity .. p * capacity + n - 1
    for n, capacity in ((16, None), (10, None), (10, 24)):
        cap = n if capacity is None else capacity
        for p in (0, 1, 7, 123456):
            j = np.arange(n, dtype=np.uint32)
            x, y = halton.pixel_words(j, 0, n, "none", keys(0, n), capacity=capacity,
                                      pixel=np.full(n, p, np.uint32))
            want = words_of(halton.points(n, 2, start=p * cap))
            assert np.array_equal(x, want[:, 0]) and np.array_equal(y, want[:, 1])
            x1, _ = halton.pixel_words(j, 1, n, "none", keys(0, n), capacity=capacity, pixel=p)
            assert not np.array_equal(x1, x)
    # randomised pixels are told apart by their keys, not by their number
    j = np.arange(16, dtype=np.uint32)
    a = halton.pixel_words(j, 0, 16, "owen", keys(3, 16), pixel=0)
    b = halton.pixel_words(j, 0, 16, "owen", keys(3, 16), pixel=np.full(16, 9, np.uint32))
    assert np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1])


def test_halton_pixel_affine_beyond_the_affine_digits_keeps_its_strata():
    # capacities above 3^10 take the digit-by-digit chain after the affine part: every
    # aligned block of 3^k samples still fills the 3^k base-3 cells (here the first 3^11
    # and the 3^10 after them, where a multiply-add left unreduced would wrap), numpy and
    # Dr.Jit alike
    UInt32 = jit_types().UInt32
    cap = 1 << 18
    n = 3 ** 11 + 3 ** 10
    j = np.arange(n, dtype=np.uint32)
    for key in (5, 6):
        _, y = halton.pixel_words(j, 0, n, "affine", keys(key, n), capacity=cap)
        y = y.astype(np.uint64)
        assert one_per_cell(y[: 3 ** 11], 3 ** 11)
        assert one_per_cell(y[3 ** 11:], 3 ** 10)
        _, yj = halton.pixel_words(UInt32(j), 0, n, "affine", UInt32(keys(key, n)),
                                   capacity=cap)
        assert np.array_equal(np.array(yj), y)


def test_halton_pixel_none_digit_bound_keeps_the_words():
    # with the pixel count given the kernel computes fewer base-3 digits; the words of the
    # last pixels (largest global indices) must not change, numpy and Dr.Jit alike
    import drjit as dr
    UInt32 = jit_types().UInt32
    j = np.arange(256, dtype=np.uint32)
    for pixels, n in ((65536, 256), (300, 48), (2 ** 25, 256)):  # the last wraps 2^32
        for pixel in (pixels - 1, pixels // 2):
            for pair in (0, 1, 1000):
                full = halton.pixel_words(j[:n], pair, n, "none", keys(0, n), pixel=pixel)
                for jj, pp in ((j[:n], pixel), (UInt32(j[:n]), UInt32(np.full(n, pixel)))):
                    got = halton.pixel_words(jj, pair, n, "none", keys(0, n), pixel=pp,
                                             pixels=pixels)
                    assert all(np.array_equal(np.array(a), b) for a, b in zip(got, full))
    dr.eval()


@pytest.mark.parametrize("scramble", halton.SCRAMBLES)
def test_halton_pixel_pair_zero_fills_the_crt_grid(scramble):
    for key in range(4):
        x, y = pixel(halton, 72, 0, scramble, key, capacity=256)
        for a, b in ((3, 2), (2, 2), (1, 1), (0, 2), (3, 0)):
            n = 2 ** a * 3 ** b
            code = cells(x[:n], 2 ** a) * np.uint64(3 ** b) + cells(y[:n], 3 ** b)
            assert len(np.unique(code)) == n, (key, a, b)


@pytest.mark.parametrize("scramble", halton.SCRAMBLES)
def test_halton_pixel_later_pairs_keep_binary_strata(scramble):
    # The first 2^m samples of a later pair are an aligned block of 2^m Halton points: one
    # x per 1/2^m interval, and y in every base-3 interval floor or ceil of 2^m / 3^k times
    for key in range(3):
        for pair in (1, 2, 1000):
            x, y = pixel(halton, 64, pair, scramble, key, capacity=256)
            for m in range(7):
                assert one_per_cell(x[: 1 << m], 1 << m), (key, pair, m)
                for k in range(1, 4):
                    counts = np.bincount(cells(y[: 1 << m], 3 ** k).astype(np.int64),
                                         minlength=3 ** k)
                    lo = (1 << m) // 3 ** k
                    assert set(counts.tolist()) <= {lo, lo + 1}, (key, pair, m, k)


@pytest.mark.parametrize("scramble", halton.SCRAMBLES)
def test_halton_pixel_extends_with_fixed_capacity(scramble):
    for pair in (0, 1, 3):
        short = pixel(halton, 16, pair, scramble, 9, capacity=128)
        long = pixel(halton, 128, pair, scramble, 9, capacity=128)
        assert np.array_equal(short[0], long[0][:16]) and np.array_equal(short[1], long[1][:16])
        # an extended pixel never repeats a sample
        assert len(set(zip(long[0].tolist(), long[1].tolist()))) == 128


def test_halton_pixel_later_pair_is_not_pair_zero():
    x0, y0 = pixel(halton, 32, 0, "owen", 4)
    x1, y1 = pixel(halton, 32, 1, "owen", 4)
    assert not np.array_equal(x0, x1) and not np.array_equal(y0, y1)


SCRAMBLED = [(hammersley, s, n) for s in ("xor", "owen") for n in (16, 12)] + \
            [(halton, s, n) for s in ("permute", "owen") for n in (16, 10)]


@pytest.mark.parametrize("family,scramble,n", SCRAMBLED,
                         ids=[f"{f.__name__.rsplit('.', 1)[1]}-{s}-{n}" for f, s, n in SCRAMBLED])
def test_pixel_pairs_are_decorrelated(family, scramble, n):
    # Over K pixels, one sample's coordinates in different pairs are independent uniforms:
    # the sample correlation is about N(0, 1/K), so |r| < 5 / sqrt(K)
    big = 4096
    j = np.full(big, 3, dtype=np.uint32)
    k = np.arange(big, dtype=np.uint32) * np.uint32(2654435761)
    cap = None if family is hammersley else 4 * n
    coords = {}
    for pair in (0, 1, 2, 9):
        x, y = family.pixel_words(j, pair, n, scramble, k, capacity=cap)
        coords[pair] = (arrays.to_float64(x), arrays.to_float64(y))
    for a, b in ((0, 1), (1, 2), (0, 9)):
        for ca in (0, 1):
            for cb in (0, 1):
                r = np.corrcoef(coords[a][ca], coords[b][cb])[0, 1]
                assert abs(r) < Z_BOUND / math.sqrt(big), (a, b, ca, cb)


@pytest.mark.parametrize("family,scramble,n", SCRAMBLED,
                         ids=[f"{f.__name__.rsplit('.', 1)[1]}-{s}-{n}" for f, s, n in SCRAMBLED])
def test_integral_coupling_two_pairs_is_unbiased(family, scramble, n):
    # g = x0 x1 + y0 y1 + x0 y1 over (pair 0, pair 1) integrates to 3/4 when the pairs are
    # independent uniforms; were pair 1 a copy of pair 0 it would give 1/3 + 1/3 + 1/4
    cap = None if family is hammersley else 4 * n
    est = []
    for key in range(400):
        x0, y0 = (arrays.to_float64(w) for w in pixel(family, n, 0, scramble, key, cap))
        x1, y1 = (arrays.to_float64(w) for w in pixel(family, n, 1, scramble, key, cap))
        est.append(np.mean(x0 * x1 + y0 * y1 + x0 * y1))
    assert_unbiased(est, 0.75)


@pytest.mark.parametrize("family", FAMILIES, ids=["hammersley", "halton"])
def test_pixel_position_is_uniform_over_pixels(family):
    # sample 5 of a 16-sample pixel, over 3000 pixels, in a 5 x 5 grid
    k = np.arange(3000, dtype=np.uint32)
    x, y = family.pixel_words(np.full(3000, 5, np.uint32), 0, 16, "owen", k)
    counts = np.bincount((cells(x, 5) * 5 + cells(y, 5)).astype(np.int64), minlength=25)
    assert stats.chisquare(counts).statistic < stats.chi2.isf(P_FAIL, 24)


@pytest.mark.parametrize("family", FAMILIES, ids=["hammersley", "halton"])
def test_pixel_runtime_pair_array_equals_python_pair(family):
    rng = np.random.default_rng(5)
    for n in (16, 12):
        j = np.tile(np.arange(n, dtype=np.uint32), 8)
        pairs = np.repeat(np.array([0, 1, 2, 0, 5, 1000, 3, 0], dtype=np.uint32), n)
        key = rng.integers(0, TWO32, len(j), dtype=np.uint64).astype(np.uint32)
        cap = None if family is hammersley else 64
        for scramble in family.SCRAMBLES:
            xa, ya = family.pixel_words(j, pairs, n, scramble, key, capacity=cap)
            for p in np.unique(pairs):
                sel = pairs == p
                xp, yp = family.pixel_words(j[sel], int(p), n, scramble, key[sel],
                                            capacity=cap)
                assert np.array_equal(xa[sel], xp) and np.array_equal(ya[sel], yp)


@pytest.mark.parametrize("family", FAMILIES, ids=["hammersley", "halton"])
def test_pixel_words_numpy_and_drjit_are_identical(family):
    import drjit as dr
    UInt32 = jit_types().UInt32
    rng = np.random.default_rng(9)
    for n in (16, 12):  # 12: Hammersley's permute_index walks cycles in a dr.while_loop
        j = np.tile(np.arange(n, dtype=np.uint32), 6)
        pairs = np.repeat(np.array([0, 1, 2, 7, 0, 3], dtype=np.uint32), n)
        key = rng.integers(0, TWO32, len(j), dtype=np.uint64).astype(np.uint32)
        cap = None if family is hammersley else 100
        pixel = rng.integers(0, 1 << 20, len(j), dtype=np.uint64).astype(np.uint32)
        for scramble in family.SCRAMBLES:
            want = family.pixel_words(j, pairs, n, scramble, key, capacity=cap, pixel=pixel)
            got = family.pixel_words(UInt32(j), UInt32(pairs), n, scramble, UInt32(key),
                                     capacity=cap, pixel=UInt32(pixel))
            assert all(isinstance(g, UInt32) for g in got)
            assert np.array_equal(want[0], np.array(got[0]))
            assert np.array_equal(want[1], np.array(got[1]))
            for p in (0, 2):  # a Python int pair inside a kernel as well
                sel = pairs == p
                got = family.pixel_words(UInt32(j[sel]), p, n, scramble, UInt32(key[sel]),
                                         capacity=cap, pixel=UInt32(pixel[sel]))
                assert np.array_equal(want[0][sel], np.array(got[0]))
                assert np.array_equal(want[1][sel], np.array(got[1]))
    dr.eval()


# --- bad input ---------------------------------------------------------------------------

@pytest.mark.parametrize("call,match", [
    (lambda: ri.radical_inverse_words(3, 1), "base"),
    (lambda: ri.radical_inverse_words(3, 2.5), "base"),
    (lambda: ri.radical_inverse_words(3, 1 << 16), "base"),
    (lambda: ri.scrambled_radical_inverse_words(3, 4, "owen"), "prime base"),
    (lambda: ri.scrambled_radical_inverse_words(3, 9, "permute"), "prime base"),
    (lambda: ri.scrambled_radical_inverse_words(3, 3, "xor"), "scramble must be one of"),
    (lambda: ri.radical_inverse_words(3, 3, digits=0), "digits"),
    (lambda: ri.radical_inverse_words(3, 3, digits=22), "digits"),
    (lambda: ri.radical_inverse_words([-1], 3), "index"),
    (lambda: ri.radical_inverse_words([1 << 32], 3), "index"),
    (lambda: ri.radical_inverse_words([0.5], 3), "index"),
    (lambda: ri.digit_count(3, -1), "max_index"),
    (lambda: hammersley.points(8, 2, "permute"), "scramble must be one of"),
    (lambda: hammersley.points(8, 0), "dim"),
    (lambda: hammersley.points(8, hammersley.MAX_DIM + 1), "dim"),
    (lambda: hammersley.points(8, 2, "owen", seed=1.5), "seed"),
    (lambda: points("hammersley", -1), "n must be"),
    (lambda: hammersley.check_count(0), "sample_count"),
    (lambda: hammersley.check_count(2.5), "sample_count"),
    (lambda: hammersley.check_count((1 << 32) + 1), "sample_count"),
    (lambda: hammersley.pixel_words(np.arange(4, dtype=np.uint32), 0, 4, "permute",
                                    keys(0, 4)), "scramble must be one of"),
    (lambda: hammersley.pixel_words(np.arange(4, dtype=np.uint32), 0, 4, "owen",
                                    keys(0, 4), capacity=8), "capacity"),
    (lambda: halton.points(8, 2, "xor"), "scramble must be one of"),
    (lambda: halton.points(8, halton.MAX_DIM + 1), "dim"),
    (lambda: halton.points(8, start=(1 << 32) - 4), "start"),
    (lambda: halton.base(-1), "dim"),
    (lambda: halton.check_count(0), "sample_count"),
    (lambda: halton.pixel_words(np.arange(4, dtype=np.uint32), 0, 8, "owen", keys(0, 4),
                                capacity=4), "capacity"),
    (lambda: halton.pixel_words(np.arange(4, dtype=np.uint32), 0, 8, "xor", keys(0, 4)),
     "scramble must be one of"),
])
def test_bad_input_raises_a_clear_error(call, match):
    with pytest.raises(ValueError, match=match):
        call()
