"""Tests of the Lewis-Payne GFSR family (lowdisc.sequences.gfsr).

The fast generator is held to a naive bit-by-bit construction written here from the
definition (b_k = b_{k-p} ^ b_{k-q}; bit j of word i is b_{i + d j}); jump-ahead to the
generator and to the word recurrence far beyond any generated block; the primitivity
test to a brute-force period count; the per-pixel form to its contract (numpy equals
Dr.Jit, pair 0 unscrambled reads the table, randomised samples are uniform and unbiased).
"""

import math

import numpy as np
import pytest
from conftest import jit_types
from scipy import stats

from lowdisc import sequences
from lowdisc.sequences import arrays, gf2, gfsr

M32 = 0xFFFFFFFF
DEFAULTS = [(98, 27), (250, 103)]


def py_mix32(x: int) -> int:
    x ^= x >> 16
    x = (x * 0x7FEB352D) & M32
    x ^= x >> 15
    x = (x * 0x846CA68B) & M32
    return x ^ (x >> 16)


def naive_words(n: int, p: int, q: int, d: int) -> list[int]:
    """The definition, one bit at a time, in plain Python."""
    fill = []
    t = 1
    while len(fill) < p:
        w = py_mix32(t)
        fill += [(w >> (31 - k)) & 1 for k in range(32)]
        t += 1
    b = fill[:p]
    assert any(b)
    need = n + d * 31
    while len(b) < need:
        k = len(b)
        b.append(b[k - p] ^ b[k - q])
    out = []
    for i in range(n):
        w = 0
        for j in range(32):
            w = (w << 1) | b[i + d * j]
        out.append(w)
    return out


@pytest.mark.parametrize("trinomial,delay", [((98, 27), None), ((250, 103), None),
                                             ((98, 27), 10007), ((89, 38), None)])
def test_words_equal_naive_bit_by_bit_construction(trinomial, delay):
    p, q = trinomial
    d = gfsr.default_delay(p) if delay is None else delay
    n = 3000
    expected = np.array(naive_words(n, p, q, d), dtype=np.uint32)
    got = gfsr.words(n, trinomial=trinomial, delay=delay)
    assert got.dtype == np.uint32
    np.testing.assert_array_equal(got, expected)


def test_default_delay_follows_lewis_payne_rule():
    for p in (7, 98, 250):
        assert gfsr.default_delay(p) > 100 * p


@pytest.mark.parametrize("trinomial", DEFAULTS)
def test_word_recurrence_holds_over_a_long_block(trinomial):
    # 2^18 words: the generator reaches doubled lags 2^e p far above p, which this
    # checks against the plain recurrence with lags p and q.
    p, q = trinomial
    u = gfsr.words(1 << 18, trinomial=trinomial)
    np.testing.assert_array_equal(u[p:], u[:-p] ^ u[p - q:-q])


@pytest.mark.parametrize("trinomial", DEFAULTS)
def test_word_at_equals_generation(trinomial):
    rng = np.random.default_rng(7)
    u = gfsr.words(20000, trinomial=trinomial)
    idx = rng.integers(0, 20000, 40)
    for i in idx:
        assert gfsr.word_at(int(i), trinomial=trinomial) == u[i]
    np.testing.assert_array_equal(gfsr.word_at(idx, trinomial=trinomial), u[idx])


@pytest.mark.parametrize("trinomial", DEFAULTS)
def test_start_offsets_agree_with_one_long_block(trinomial):
    rng = np.random.default_rng(11)
    u = gfsr.words(30000, trinomial=trinomial)
    for s in [1, trinomial[0] - 1, trinomial[0], *rng.integers(0, 20000, 5)]:
        np.testing.assert_array_equal(gfsr.words(5000, start=int(s), trinomial=trinomial),
                                      u[s:s + 5000])


@pytest.mark.parametrize("trinomial", DEFAULTS)
def test_jump_far_beyond_any_block(trinomial):
    p, q = trinomial
    rng = np.random.default_rng(3)
    for big in [2**64 - 1, 2**63 + 12345, int(rng.integers(2**40, 2**62))]:
        # the word recurrence around a huge index, from random access alone
        for i in (big, big + 17):
            w = gfsr.word_at(i, trinomial=trinomial)
            assert w == gfsr.word_at(i - p, trinomial=trinomial) ^ \
                gfsr.word_at(i - q, trinomial=trinomial)
        block = gfsr.words(3 * p, start=big, trinomial=trinomial)
        np.testing.assert_array_equal(block[p:], block[:-p] ^ block[p - q:-q])
        for k in (0, 1, p - 1, p, 2 * p + 5, 3 * p - 1):
            assert block[k] == gfsr.word_at(big + k, trinomial=trinomial)


def test_word_sequence_has_the_m_sequence_period():
    # x^(2^p - 1) = 1 mod c, so the jump lands back on the first words after one period.
    p = 98
    u = gfsr.words(200)
    period = (1 << p) - 1
    for k in (0, 5, 150):
        assert gfsr.word_at(period + k) == u[k]
    assert gfsr.word_at(period // 3) != u[0]  # a proper divisor of the period is not one


@pytest.mark.parametrize("trinomial", [(7, 1), (7, 3)])
def test_small_m_sequence_has_period_exactly_2_to_p_minus_1(trinomial):
    p, _ = trinomial
    period = (1 << p) - 1
    b = gfsr.m_sequence(3 * period + p, trinomial)
    np.testing.assert_array_equal(b[period:], b[:-period])
    for t in range(1, period):
        assert not np.array_equal(b[t:t + period], b[:period])
    # every nonzero p-bit state appears once per period
    windows = {tuple(b[k:k + p]) for k in range(period)}
    assert len(windows) == period and (0,) * p not in windows
    w = gfsr.words(3 * period, trinomial=trinomial)
    np.testing.assert_array_equal(w[period:], w[:-period])


def lfsr_period(p: int, q: int) -> int:
    """Period of b_k = b_{k-p} ^ b_{k-q} from the state (1, 0, ..., 0), by stepping."""
    start = 1
    state, steps = start, 0
    while True:
        new = ((state >> 0) ^ (state >> (p - q))) & 1  # b_{k-p} ^ b_{k-q}
        state = (state >> 1) | (new << (p - 1))
        steps += 1
        if state == start:
            return steps


def test_primitivity_equals_brute_force_period():
    for p in range(2, 12):
        for q in range(1, p):
            expected = lfsr_period(p, q) == (1 << p) - 1
            assert gfsr.is_primitive_trinomial(p, q) == expected, (p, q)


def test_known_primitive_trinomials_and_reciprocals():
    for p, q in gfsr.KNOWN_PRIMITIVE:
        assert gfsr.is_primitive_trinomial(p, q)
        assert gfsr.is_primitive_trinomial(p, p - q)
    assert gfsr.DEFAULT_TRINOMIAL in gfsr.KNOWN_PRIMITIVE and gfsr.R250 in gfsr.KNOWN_PRIMITIVE
    rng = np.random.default_rng(5)
    for _ in range(40):
        p = int(rng.integers(20, 130))
        q = int(rng.integers(1, p))
        assert gfsr.is_primitive_trinomial(p, q) == gfsr.is_primitive_trinomial(p, p - q)


def test_factoring_of_2_to_p_minus_1():
    for p in list(range(2, 41)) + [60, 64, 98, 250]:
        factors = gf2.mersenne_factors(p)
        m = (1 << p) - 1
        for f in factors:
            assert m % f == 0
            while m % f == 0:
                m //= f
        assert m == 1, p
        if p <= 40:  # small enough for exact trial division of every factor
            for f in factors:
                r = np.arange(2, math.isqrt(f) + 1, dtype=np.int64)
                assert not np.any(f % r == 0), f


@pytest.mark.parametrize("trinomial,reason", [((6, 3), "not primitive"),    # irreducible, order 9
                                              ((4, 2), "not primitive"),    # (x^2 + x + 1)^2
                                              ((98, 28), "not primitive"),
                                              ((250, 102), "not primitive")])
def test_non_primitive_trinomial_is_rejected(trinomial, reason):
    with pytest.raises(ValueError, match=reason) as err:
        gfsr.words(10, trinomial=trinomial)
    assert "trinomial" in str(err.value) and "(98, 27)" in str(err.value)


def test_unverifiable_trinomial_is_rejected(monkeypatch):
    gfsr.is_primitive_trinomial.cache_clear()
    monkeypatch.setattr(gf2, "mersenne_factors", lambda p: None)
    try:
        with pytest.raises(ValueError, match="cannot verify.*(98, 27)"):
            gfsr.is_primitive_trinomial(89, 38)
    finally:
        monkeypatch.undo()
        gfsr.is_primitive_trinomial.cache_clear()


@pytest.mark.parametrize("kwargs,match", [
    (dict(trinomial=(98,)), "trinomial"),
    (dict(trinomial="98,x"), "trinomial"),     # "98,27" is taken, as the sampler property
    (dict(trinomial=(27, 98)), "1 <= q < p"),
    (dict(trinomial=(98, 0)), "1 <= q < p"),
    (dict(trinomial=(1, 0)), "trinomial"),
    (dict(delay=0), "delay"),
    (dict(delay=-5), "delay"),
    (dict(delay=2.5), "delay"),
    (dict(trinomial=(7, 1), delay=127), "delay 127 repeats a bit column"),
    (dict(trinomial=(10, 3), delay=341), "delay 341 repeats a bit column"),  # 3 * 341 = 2^10 - 1
    (dict(start=-1), "start"),
])
def test_bad_parameters_raise(kwargs, match):
    with pytest.raises(ValueError, match=match):
        gfsr.words(10, **kwargs)


def test_bad_counts_and_scrambles_raise():
    with pytest.raises(ValueError, match="n must"):
        gfsr.words(-1)
    with pytest.raises(ValueError, match="scramble must be one of none, xor, owen"):
        gfsr.points(4, 2, "sobol")
    with pytest.raises(ValueError, match="dim"):
        gfsr.points(4, 0)
    with pytest.raises(ValueError, match=r"sample_count must be an integer in 1\.\.262144"):
        gfsr.check_count(0)
    with pytest.raises(ValueError, match=r"sample_count must be an integer in 1\.\.262144"):
        gfsr.check_count(gfsr.MAX_CAPACITY + 1)
    with pytest.raises(ValueError, match="not primitive"):
        gfsr.check_count(16, trinomial=(6, 3))
    with pytest.raises(ValueError, match="trinomial and delay"):
        gfsr.check_count(16, trinomal=(98, 27))
    j = np.arange(4, dtype=np.uint32)
    with pytest.raises(ValueError, match="capacity"):
        gfsr.pixel_words(j, 0, 8, "xor", j, capacity=4)
    with pytest.raises(ValueError, match="scramble"):
        gfsr.pixel_words(j, 0, 8, "rotate", j)
    with pytest.raises(ValueError, match="i must"):
        gfsr.word_at(-3)


def test_floats_stay_below_one():
    top = np.array([M32, M32 - 1, 0xFFFFFF00], dtype=np.uint32)
    assert np.all(arrays.to_float64(top) < 1.0)
    assert np.all(arrays.to_float32(top) < np.float32(1.0))
    for scramble in gfsr.SCRAMBLES:
        x = gfsr.points(1 << 16, 3, scramble, seed=9)
        assert x.dtype == np.float64 and x.shape == (1 << 16, 3)
        assert x.min() >= 0.0 and x.max() < 1.0


def test_points_take_consecutive_words():
    n, dim = 1000, 3
    u = gfsr.words(n * dim + 30 * dim)
    np.testing.assert_array_equal(gfsr.points(n, dim), arrays.to_float64(u[:n * dim]).reshape(n, dim))
    np.testing.assert_array_equal(gfsr.points(n, dim, start=30),
                                  arrays.to_float64(u[30 * dim:]).reshape(n, dim))
    np.testing.assert_array_equal(sequences.points("gfsr", n, dim, trinomial=(250, 103)),
                                  gfsr.points(n, dim, trinomial=(250, 103)))


def words_of(x):
    return (x * 2.0**32).astype(np.uint64).astype(np.uint32)


def test_xor_scramble_is_a_digital_shift_per_coordinate():
    plain = words_of(gfsr.points(4096, 2))
    a = words_of(gfsr.points(4096, 2, "xor", seed=1))
    b = words_of(gfsr.points(4096, 2, "xor", seed=2))
    diff = plain ^ a
    assert np.all(diff == diff[0])          # one shift word per coordinate
    assert diff[0, 0] != diff[0, 1]         # coordinates get different shifts
    assert np.any(a != b)                   # seeds give different shifts


def test_owen_scramble_preserves_common_prefixes():
    # Nested scrambling permutes each digit as a function of the digits above it, so
    # two words agree in their top k bits before scrambling iff they do after.
    plain = words_of(gfsr.points(2048, 2))
    owen = words_of(gfsr.points(2048, 2, "owen", seed=4))
    rng = np.random.default_rng(8)
    a, b = rng.integers(0, 2048, 5000), rng.integers(0, 2048, 5000)
    for c in range(2):
        before = np.floor(np.log2((plain[a, c] ^ plain[b, c]).astype(np.float64) + 0.5))
        after = np.floor(np.log2((owen[a, c] ^ owen[b, c]).astype(np.float64) + 0.5))
        np.testing.assert_array_equal(before, after)
    assert np.any(owen != plain)


# --- the per-pixel form ---

def test_family_contract_constants():
    assert set(gfsr.SCRAMBLES) == {"none", "xor", "owen"}
    assert gfsr.DEFAULT_SCRAMBLE in gfsr.SCRAMBLES
    assert gfsr.EXTENSIBLE is True
    assert gfsr.check_count(13) == 13


def test_table_words_equal_generation_and_are_cached():
    t = gfsr.table_words(512, (250, 103))
    np.testing.assert_array_equal(t, gfsr.words(512, trinomial=(250, 103)))
    assert gfsr.table_words(512, (250, 103)) is t
    assert not t.flags.writeable


def test_pair0_unscrambled_reads_the_table_in_every_pixel():
    n = 16
    u = gfsr.words(2 * 64)
    j = np.tile(np.arange(n, dtype=np.uint32), 3)
    key = np.repeat(np.array([0, 7, 0xDEADBEEF], dtype=np.uint32), n)
    w0, w1 = gfsr.pixel_words(j, 0, n, "none", key, capacity=64)
    np.testing.assert_array_equal(w0, u[0:2 * n:2][j])
    np.testing.assert_array_equal(w1, u[1:2 * n:2][j])


@pytest.mark.parametrize("n,capacity", [(16, None), (16, 128), (32, 64)])
def test_later_unscrambled_pairs_are_aligned_runs_of_the_sequence(n, capacity):
    # The nested shuffle maps samples 0..2^m-1 onto an aligned run of 2^m points, the
    # same in every pixel, and differs between pairs.
    bits = gfsr.index_bits(capacity or n)
    u = gfsr.words(2 << bits)
    where = {(int(u[2 * i]), int(u[2 * i + 1])): i for i in range(1 << bits)}
    assert len(where) == 1 << bits
    j = np.arange(n, dtype=np.uint32)
    seen = []
    for pair in (0, 1, 2, 3):
        w0, w1 = gfsr.pixel_words(j, pair, n, "none", j * 0 + 5, capacity=capacity)
        w0b, w1b = gfsr.pixel_words(j, pair, n, "none", j * 0 + 99, capacity=capacity)
        np.testing.assert_array_equal(w0, w0b)
        np.testing.assert_array_equal(w1, w1b)
        idx = np.array([where[(int(a), int(b))] for a, b in zip(w0, w1)])
        for m in range(int(math.log2(n)) + 1):
            block = np.sort(idx[: 1 << m])
            assert block[0] % (1 << m) == 0
            np.testing.assert_array_equal(block, block[0] + np.arange(1 << m))
        seen.append(tuple(idx))
    assert len(set(seen)) == 4


@pytest.mark.parametrize("scramble", ["xor", "owen"])
def test_randomised_pairs_and_pixels_differ(scramble):
    n = 16
    j = np.arange(n, dtype=np.uint32)
    key = np.full(n, 1234, dtype=np.uint32)
    out = [np.stack(gfsr.pixel_words(j, pair, n, scramble, key)) for pair in range(4)]
    for a in range(4):
        for b in range(a + 1, 4):
            assert np.mean(out[a] == out[b]) < 0.1
    other = np.stack(gfsr.pixel_words(j, 0, n, scramble, key + 1))
    assert np.mean(other == out[0]) < 0.1


def test_numpy_and_drjit_give_identical_words():
    UInt32 = jit_types().UInt32
    rng = np.random.default_rng(2)
    m = 2000
    key = rng.integers(0, 2**32, m, dtype=np.uint64).astype(np.uint32)
    pairs = rng.integers(0, 6, m).astype(np.uint32)
    for n, capacity in [(16, None), (24, 256)]:
        j = rng.integers(0, n, m).astype(np.uint32)
        for scramble in gfsr.SCRAMBLES:
            for pair in (0, 1, 4, pairs):
                ref = gfsr.pixel_words(j, pair, n, scramble, key, capacity=capacity)
                jit_pair = UInt32(pair) if isinstance(pair, np.ndarray) else pair
                got = gfsr.pixel_words(UInt32(j), jit_pair, n, scramble, UInt32(key),
                                       capacity=capacity)
                for r, g in zip(ref, got):
                    assert type(g).__module__.startswith("drjit")
                    np.testing.assert_array_equal(np.array(g, dtype=np.uint32), r)


# Threshold with false-alarm probability 1e-6 per test, from the chi-square law.
@pytest.mark.parametrize("scramble", ["xor", "owen"])
@pytest.mark.parametrize("pair", [0, 3])
def test_randomised_pixel_words_are_uniform(scramble, pair):
    rng = np.random.default_rng(100 + pair)
    keys = rng.integers(0, 2**32, 40000, dtype=np.uint64).astype(np.uint32)
    j = np.full(keys.shape, 5, dtype=np.uint32)
    w0, w1 = gfsr.pixel_words(j, pair, 16, scramble, keys)
    cells = (w0 >> 29).astype(np.int64) * 8 + (w1 >> 29)   # 8 x 8 grid
    counts = np.bincount(cells, minlength=64)
    expected = len(keys) / 64
    chi2 = np.sum((counts - expected) ** 2 / expected)
    assert chi2 < stats.chi2.ppf(1 - 1e-6, 63)
    fine = np.bincount((w0 >> 24).astype(np.int64), minlength=256)   # 256 1D bins
    chi2 = np.sum((fine - len(keys) / 256) ** 2 / (len(keys) / 256))
    assert chi2 < stats.chi2.ppf(1 - 1e-6, 255)


@pytest.mark.parametrize("scramble", ["xor", "owen"])
def test_mean_over_randomised_pixels_is_unbiased(scramble):
    # Each sample is uniform, so a pixel's mean of f estimates its integral without bias.
    # The mean over K independent pixels lies within 5 standard errors of the integral
    # with probability above 1 - 6e-7 (normal approximation; K = 4000 pixel means).
    n, k = 16, 4000
    rng = np.random.default_rng(21)
    keys = np.repeat(rng.integers(0, 2**32, k, dtype=np.uint64).astype(np.uint32), n)
    j = np.tile(np.arange(n, dtype=np.uint32), k)
    exact = (1 - math.exp(-1)) * (2 / math.pi)   # of exp(-x) cos(pi y / 2) on [0,1)^2
    for pair in (0, 2):
        w0, w1 = gfsr.pixel_words(j, pair, n, scramble, keys)
        x, y = arrays.to_float64(w0), arrays.to_float64(w1)
        per_pixel = (np.exp(-x) * np.cos(np.pi * y / 2)).reshape(k, n).mean(axis=1)
        err = abs(per_pixel.mean() - exact)
        assert err < 5 * per_pixel.std(ddof=1) / math.sqrt(k)


def test_randomised_pixels_read_their_own_windows():
    """A digital shift keeps the pairwise XOR differences of a point set, so pixels reading
    the same window would share them; pixels with different keys must not (else every
    pixel repeats one shifted GFSR set)."""
    n = 16
    j = np.arange(n, dtype=np.uint32)

    def signature(key):
        w0, _ = gfsr.pixel_words(j, 0, n, "xor", np.full(n, key, dtype=np.uint32))
        return frozenset(int(a ^ b) for a in w0 for b in w0 if a != b)

    sigs = [signature(k) for k in range(1, 21)]
    assert len(set(sigs)) == len(sigs)


def test_short_trinomial_with_default_delay_renders_unrandomised():
    """A degree-7 trinomial's default delay (701) exceeds its period (127): allowed as the
    default, so the unrandomised kernel's stream table must not pass it back as explicit."""
    from conftest import use_variant
    mi = pytest.importorskip("mitsuba")
    use_variant("llvm_ad_rgb")
    s = mi.load_dict({"type": "gfsr", "sample_count": 4, "scramble": "none",
                      "trinomial": "7,1"})
    s.seed(0, 16)
    x = np.array(s.next_2d().x)
    expected = gfsr.points(16, 2, trinomial=(7, 1))[:, 0]
    np.testing.assert_allclose(np.sort(x), np.sort(expected), atol=2e-7)
