"""Tent-transformed (baker's) lattices, lattice scramble ``"baker"``, and the ``korobov2``
generator criterion (lowdisc.sequences.lattice): the tent map on words keeps the uniform
law exactly and stays within 2^-32 of 1 - |2x - 1|; baker points lie in [0, 1) and are
the shifted lattice tent-mapped; numpy, Dr.Jit and the Mitsuba sampler give the same
words; estimates of a smooth non-periodic integrand are unbiased over seeds and their
error falls faster than N^-1.5 where the shifted lattice's does not; the korobov2 figure
of merit is the dual-lattice sum it claims to be and the chosen generator is the best;
bad values are refused naming the parameter and the allowed values."""

import math

import numpy as np
import pytest
from conftest import exception_messages, jit_types, use_variant

from lowdisc import sequences
from lowdisc.sequences import arrays, hashing, lattice

TWO32 = 1 << 32


def untent(t):
    """The inverse of the word tent map, written from its definition: even words come
    from the lower half (w = t / 2), odd ones from the upper half (t = 2 (2^32-1-w) + 1)."""
    t = arrays.u32(t).astype(np.int64)
    return np.where(t % 2 == 0, t // 2, (TWO32 - 1) - (t - 1) // 2).astype(np.uint32)


# --- the tent map on words ----------------------------------------------------------------

def test_tent_keeps_the_uniform_law_exactly_at_2_to_the_minus_20():
    """Every one of the 2^21 cells [c 2^-21, (c+1) 2^-21) of the input is mapped to within
    one output cell of 2^-20, and each of the 2^20 output cells receives exactly two input
    cells: the uniform law is kept exactly at that resolution (exhaustive over the cells,
    with random positions inside them)."""
    rng = np.random.default_rng(1)
    cells = np.arange(1 << 21, dtype=np.uint64)
    for _ in range(3):
        low = rng.integers(0, 1 << 11, cells.size, dtype=np.uint64)
        w = ((cells << np.uint64(11)) | low).astype(np.uint32)
        out = lattice.tent_words(w) >> np.uint32(12)
        counts = np.bincount(out, minlength=1 << 20)
        assert counts.min() == 2 and counts.max() == 2


def test_tent_is_a_bijection_close_to_the_real_map():
    rng = np.random.default_rng(2)
    edges = np.array([0, 1, 2, (1 << 31) - 2, (1 << 31) - 1, 1 << 31, (1 << 31) + 1,
                      TWO32 - 2, TWO32 - 1], dtype=np.uint64)
    w = np.concatenate([edges, rng.integers(0, TWO32, 1 << 20, dtype=np.uint64)]).astype(np.uint32)
    t = lattice.tent_words(w)
    assert t.dtype == np.uint32
    np.testing.assert_array_equal(untent(t), w)
    np.testing.assert_array_equal(lattice.tent_words(untent(w)), w)
    x = w.astype(np.float64) / TWO32
    exact = 1 - np.abs(2 * x - 1)
    assert np.max(np.abs(t.astype(np.float64) / TWO32 - exact)) <= 2.0 ** -32
    assert arrays.to_float32(t).max() < 1 and arrays.to_float64(t).max() < 1


def test_tent_of_a_shifted_power_of_two_lattice_fills_every_double_stratum_twice():
    """N = 2^m: a shifted coordinate has one point in each stratum of width 1/N; after the
    tent each stratum of width 2/N holds exactly two (one from each half)."""
    for n in (16, 256, 1024):
        for seed in range(5):
            pts = lattice.points(n, 2, "baker", seed)
            for d in range(2):
                counts = np.bincount(np.floor(pts[:, d] * n / 2).astype(int), minlength=n // 2)
                assert counts.min() == 2 and counts.max() == 2, (n, seed, d)


# --- the point set and the per-pixel form --------------------------------------------------

@pytest.mark.parametrize("n", [1, 2, 7, 64, 100, 1024])
def test_baker_points_are_the_shifted_lattice_tent_mapped_and_below_one(n):
    for seed in (0, 3):
        baker = lattice.points(n, 2, "baker", seed)
        assert baker.shape == (n, 2) and np.all((baker >= 0) & (baker < 1))
        g = lattice.best_generator(n, "korobov2")
        shifted = lattice.points(n, 2, "shift", seed, generator=g)
        words = (shifted * TWO32).astype(np.uint64).astype(np.uint32)
        np.testing.assert_array_equal(baker, arrays.to_float64(lattice.tent_words(words)))
    # the criterion is the scramble's default, and an explicit one is obeyed
    assert lattice.criterion_for("baker") == "korobov2"
    np.testing.assert_array_equal(
        lattice.points(64, 2, "baker", 1, criterion="mindist"),
        lattice.points(64, 2, "baker", 1, generator=lattice.best_generator(64)))


def _pixel_layout(n, keys):
    j = np.tile(np.arange(n, dtype=np.uint32), len(keys))
    key = np.repeat(np.array(keys, dtype=np.uint32), n)
    return j, key


@pytest.mark.parametrize("n", [16, 100])
def test_numpy_and_drjit_baker_words_agree_bit_for_bit(n):
    UInt32 = jit_types().UInt32
    j, key = _pixel_layout(n, [5, 0xC0FFEE])
    for criterion in (None, "mindist", "korobov2"):
        for pair in range(4):
            host = lattice.pixel_words(j, pair, n, "baker", key, criterion=criterion)
            for kind_pair in (pair, UInt32(np.full(j.size, pair, np.uint32))):
                dev = lattice.pixel_words(UInt32(j), kind_pair, n, "baker", UInt32(key),
                                          criterion=criterion)
                for a, b in zip(host, dev):
                    np.testing.assert_array_equal(np.asarray(b), a)
            # and it is the shifted pixel's words, tent-mapped
            shifted = lattice.pixel_words(j, pair, n, "shift", key,
                                          criterion=lattice.criterion_for("baker", criterion))
            for a, s in zip(host, shifted):
                np.testing.assert_array_equal(a, lattice.tent_words(s))


def test_mitsuba_sampler_from_xml_draws_the_baker_words():
    """``<string name="scramble" value="baker"/>``: the llvm sampler's samples are the
    per-pixel words of the numpy form (generator by korobov2), pair after pair."""
    use_variant("llvm_ad_mono")
    import mitsuba as mi
    n, pixels, seed = 64, 8, 3
    sampler = mi.load_string(
        '<sampler version="3.0.0" type="lattice">'
        f'<integer name="sample_count" value="{n}"/>'
        '<string name="scramble" value="baker"/><integer name="seed" value="9"/></sampler>')
    assert "criterion=korobov2" in str(sampler)
    sampler.set_samples_per_wavefront(n)
    sampler.seed(seed, pixels * n)
    pixel = np.repeat(np.arange(pixels, dtype=np.uint32), n)
    j = np.tile(np.arange(n, dtype=np.uint32), pixels)
    key = hashing.hash_words(np.uint32(seed), np.uint32(9), pixel)
    for pair in range(3):
        p = sampler.next_2d()
        w0, w1 = lattice.pixel_words(j, pair, n, "baker", key)
        np.testing.assert_array_equal(np.array(p.x), arrays.to_float32(w0))
        np.testing.assert_array_equal(np.array(p.y), arrays.to_float32(w1))


# --- what the tent buys: unbiased, and a faster rate on a smooth non-periodic integrand ----

def _estimates(scramble, n, seeds):
    """(1/N) sum f(p) for f(x, y) = x e^x y e^y (exact integral 1), one per seed."""
    out = []
    for seed in seeds:
        p = lattice.points(n, 2, scramble, seed)
        out.append(np.mean(np.prod(p * np.exp(p), axis=1)))
    return np.array(out)


def test_baker_estimates_are_unbiased_and_converge_faster_than_scrambled_nets():
    seeds = range(400)
    rmse = {}
    for scramble in ("baker", "shift"):
        for n in (64, 1024):
            est = _estimates(scramble, n, seeds)
            error = est - 1.0
            # unbiased: the mean over seeds within 4 standard errors of the exact value
            assert abs(error.mean()) < 4 * error.std(ddof=1) / math.sqrt(len(est)), \
                (scramble, n, error.mean(), error.std(ddof=1))
            rmse[scramble, n] = math.sqrt(np.mean(error ** 2))
    gain = {s: rmse[s, 64] / rmse[s, 1024] for s in ("baker", "shift")}
    # N^-1.5 (scrambled nets) would give 16^1.5 = 64 from N = 64 to 1024; baker's lattice
    # is O(N^-2 + e), so beyond 16^1.75 = 128; the plain shift (O(N^-1) here) is not
    assert gain["baker"] > 16 ** 1.75, gain
    assert gain["shift"] < 16 ** 1.5, gain
    assert rmse["baker", 1024] < rmse["shift", 1024] / 100, rmse


# --- the korobov2 criterion ----------------------------------------------------------------

def brute_p4(n, g, top=3000):
    """P_4 = sum over nonzero dual vectors (h1 + g h2 = 0 mod N) of max(1,|h1|)^-4
    max(1,|h2|)^-4, with |h1|, |h2| <= top (the tail beyond is below 4 / (3 top^3) times
    the sum over the other coordinate, under 1e-9 here)."""
    total = 0.0
    for h2 in range(-top, top + 1):
        start = (-g * h2) % n
        h1 = np.arange(start - ((top + start) // n) * n, top + 1, n, dtype=np.float64)
        r = np.maximum(1.0, np.abs(h1)) ** -4.0 * max(1, abs(h2)) ** -4.0
        total += r[h1 != 0].sum() if h2 == 0 else r.sum()
    return total


@pytest.mark.parametrize("n, g", [(1, 1), (8, 3), (16, 7), (21, 13), (64, 13), (64, 19)])
def test_korobov2_figure_of_merit_is_the_dual_lattice_sum(n, g):
    assert lattice.korobov2_figure_of_merit(n, g) == pytest.approx(brute_p4(n, g), rel=1e-6)


def test_korobov2_generator_is_the_best_of_all_and_beats_random_ones():
    for n in (16, 64, 100, 256):
        best = lattice.best_generator(n, "korobov2")
        scores = {g: lattice.korobov2_figure_of_merit(n, g) for g in lattice.coprime_generators(n)}
        low = min(scores.values())
        assert scores[best] == low and best == min(g for g, s in scores.items() if s == low)
    rng = np.random.default_rng(3)
    for n in (1024, 4096):
        best = lattice.korobov2_figure_of_merit(n, lattice.best_generator(n, "korobov2"))
        gs = rng.choice(lattice.coprime_generators(n), 20, replace=False)
        others = [lattice.korobov2_figure_of_merit(n, int(g)) for g in gs]
        assert best <= min(others), (n, best, min(others))
        # and by more than the factor 2 that a random choice's spread would give
        assert best < np.median(others) / 2


def test_sampler_params_resolve_baker_to_korobov2_only_without_a_choice():
    record = sequences.record("lattice")
    assert record.params_for("baker", {}) == {"criterion": "korobov2"}
    assert record.params_for("baker", {"criterion": "mindist"}) == {"criterion": "mindist"}
    assert record.params_for("baker", {"generator": 7}) == {"generator": 7}
    assert record.params_for("shift", {}) == {}
    assert record.params_for("none", {}) == {}
    assert sequences.record("sobol").params_for("owen", {}) == {}


# --- bad values ----------------------------------------------------------------------------

@pytest.mark.parametrize("call, match", [
    (lambda: lattice.points(16, 2, "tent"),
     "scramble must be one of 'none', 'shift', 'baker', got 'tent'"),
    (lambda: lattice.best_generator(16, "korobov"),
     "criterion must be one of 'mindist', 'discrepancy', 'korobov2', got 'korobov'"),
    (lambda: lattice.points(16, 2, "baker", criterion="P4"), "criterion must be one of"),
    (lambda: lattice.best_generator(lattice.KOROBOV_MAX_POINTS + 1, "korobov2"),
     "criterion 'korobov2' needs N <= 16384"),
    (lambda: lattice.check_count(lattice.KOROBOV_MAX_POINTS + 2, criterion="korobov2"),
     "criterion 'korobov2' needs N"),
    (lambda: lattice.korobov2_figure_of_merit(64, 2), "coprime"),
    (lambda: lattice.criterion_for("tent"), "scramble must be one of"),
])
def test_bad_values_raise_naming_the_parameter(call, match):
    with pytest.raises(ValueError, match=match):
        call()


def _load_error(props):
    import mitsuba as mi
    with pytest.raises(Exception) as err:
        mi.load_dict(props)
    return " | ".join(exception_messages(err.value))


def test_sampler_refuses_bad_baker_settings_at_load():
    use_variant("llvm_ad_rgb")
    import mitsuba as mi
    message = _load_error({"type": "lattice", "scramble": "tent"})
    assert "lattice sampler: scramble must be one of 'none', 'shift', 'baker'" in message
    message = _load_error({"type": "lattice", "scramble": "baker", "criterion": "korobov"})
    assert "lattice sampler: criterion must be one of 'mindist', 'discrepancy', 'korobov2'" \
        in message
    # the default criterion of baker has a bound; the message names it and the way out
    message = _load_error({"type": "lattice", "scramble": "baker", "sample_count": 20000})
    assert "lattice sampler: criterion 'korobov2' needs N <= 16384" in message
    assert "explicit generator" in message
    # an explicit generator needs no search, at any count
    mi.load_dict({"type": "lattice", "scramble": "baker", "sample_count": 20000,
                  "generator": 7919})
