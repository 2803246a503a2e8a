"""The sampler contract that Mitsuba's own sampler tests (src/samplers/tests) assume,
checked for every lowdisc sampler by driving it from Python as they do: ``seed``,
``next_1d`` / ``next_2d``, ``advance``, ``set_sample_count``, ``clone`` and ``fork``
called directly, in the scalar and the llvm variants.

Python calls reach a Python sampler's overrides directly, and an override's ``super()``
call goes back through Mitsuba's binding, which can dispatch to the Python override once
more; Mitsuba's C++ render loop calls each override once. So these tests catch what
rendering alone cannot (``advance()`` moving on two samples, warnings printed twice).

Where lowdisc departs from Mitsuba's contract it says so and a test pins the reason:
in JIT variants ``advance()`` is refused, because a Python sampler cannot see the
per-pass sample count that multi-pass rendering would need (lowdisc.render.render_passes
renders passes correctly).
"""

import numpy as np
import pytest
from conftest import exception_messages, use_variant

from lowdisc import sequences
from lowdisc.sequences import hashing

mi = pytest.importorskip("mitsuba")
dr = pytest.importorskip("drjit")

from lowdisc.mitsuba_plugins import samplers  # noqa: E402

TYPES = samplers.SAMPLER_TYPES
CONFIGS = [(k, s) for k in TYPES for s in sequences.family(k).SCRAMBLES]
VARIANTS = ("scalar_rgb", "llvm_ad_rgb")
# Coordinates of the first pair with exactly one of n points in each interval [i/n, (i+1)/n)
# for every count n used below: both for (0, 2)-sequences and nets and for lattices; the
# base-2 coordinate for Halton (its base-3 one has that property for powers of three);
# none for gfsr and for families not listed.
STRATIFIED = {"sobol": (0, 1), "hammersley": (0, 1), "lattice": (0, 1), "halton": (0,)}


def load(kind, **props):
    return mi.load_dict({"type": kind, **props})


def is_jit():
    return dr.is_jit_v(mi.Float)


def pixel_samples(sampler, seed=0):
    """(spp, 3) samples of one pixel: pair 0 by next_2d (the position, Mitsuba's first
    call), then the first coordinate of pair 1 by next_1d, driven as Mitsuba's tests do."""
    spp = sampler.sample_count()
    if is_jit():
        sampler.seed(seed, spp)
        p, x = sampler.next_2d(), sampler.next_1d()
        return np.stack([np.array(p.x), np.array(p.y), np.array(x)], axis=1).astype(float)
    sampler.seed(seed)
    out = []
    for _ in range(spp):
        p, x = sampler.next_2d(), sampler.next_1d()
        out.append((p.x, p.y, x))
        sampler.advance()
    return np.array(out, dtype=float)


@pytest.mark.parametrize("variant", VARIANTS)
@pytest.mark.parametrize("kind,scramble", CONFIGS)
def test_one_pixel_driven_from_python_is_the_documented_set(variant, kind, scramble):
    """The spp samples of a pixel, one advance() apart in scalar variants or one lane
    apart in a wavefront, are spp distinct points of the family's set: stratified per
    coordinate where the family claims it, and unrandomised exactly the family's own
    points. (An advance() that moved on two samples gives half the indices: points in
    half the strata, or an index beyond a point set.)"""
    use_variant(variant)
    n = 64
    pts = pixel_samples(load(kind, sample_count=n, scramble=scramble))
    assert np.all((pts >= 0) & (pts < 1))
    assert len(np.unique(pts[:, :2], axis=0)) == n
    for c in STRATIFIED.get(kind, ()):
        assert len(np.unique(np.floor(pts[:, c] * n))) == n, (kind, scramble, c)
    if scramble == "none":
        ref = sequences.points(kind, n, 2, scramble="none")
        for c in range(2):
            np.testing.assert_allclose(np.sort(pts[:, c]), np.sort(ref[:, c]), atol=2e-7)


def image_samples(sampler, pixels):
    """(pixels, spp, 2) positions of ``pixels`` pixels: one wavefront in JIT variants
    (lane i is sample i % spp of pixel i // spp), pixel p seeded p in scalar ones (Mitsuba
    seeds each pixel with a number of its own)."""
    spp = sampler.sample_count()
    if is_jit():
        sampler.seed(0, pixels * spp)
        p = sampler.next_2d()
        return np.stack([np.array(p.x), np.array(p.y)], axis=1).reshape(pixels, spp, 2)
    out = np.empty((pixels, spp, 2))
    for pixel in range(pixels):
        sampler.seed(pixel)
        for j in range(spp):
            out[pixel, j] = tuple(sampler.next_2d())
            sampler.advance()
    return out


@pytest.mark.parametrize("variant", VARIANTS)
@pytest.mark.parametrize("kind", TYPES)
@pytest.mark.parametrize("n", [1, 2, 3])
def test_smallest_counts(variant, kind, n):
    """Counts 1, 2 and 3 over many pixels: every value in [0, 1); unrandomised, exactly
    the family's points (a point set: its n points in every pixel; a sequence: distinct
    points of its start, pixels owning aligned blocks); randomised, the pixels' samples
    differ. (A shift by 32 bits once gave arbitrary words at count 1 in
    kernels: all zeros under 'xor', stray bits under 'none'.)"""
    use_variant(variant)
    pixels = 64 if is_jit() else 16
    family = sequences.family(kind)
    for scramble in family.SCRAMBLES:
        pts = image_samples(load(kind, sample_count=n, scramble=scramble), pixels)
        assert np.all(np.isfinite(pts) & (pts >= 0) & (pts < 1)), (scramble, pts)
        if scramble == "none":
            if family.EXTENSIBLE:
                # pixels own aligned blocks of the sequence, at most 2^ceil(log2 n) long
                got = pts.reshape(-1, 2)
                ref = sequences.points(kind, pixels * 2 ** hashing.index_bits(n), 2,
                                       scramble="none")
                assert len(np.unique(got, axis=0)) == len(got)
                gap = np.abs(got[:, None, :] - ref[None, :, :]).max(axis=2).min(axis=1)
                assert gap.max() <= 2e-7, (scramble, got[gap > 2e-7])
            else:
                ref = np.broadcast_to(sequences.points(kind, n, 2, scramble="none"), pts.shape)
                np.testing.assert_allclose(np.sort(pts, axis=-2), np.sort(ref, axis=-2),
                                           atol=2e-7)
        else:
            for c in range(2):
                assert len(np.unique(pts[:, 0, c])) > pixels // 2, (scramble, c, pts[:, 0, c])


@pytest.mark.parametrize("variant", VARIANTS)
def test_set_sample_count_from_python_runs_once(variant, monkeypatch):
    """set_sample_count() called from Python validates and warns once (its super() call
    must not re-enter the override through the binding)."""
    use_variant(variant)
    warnings = []
    real_log = mi.Log
    monkeypatch.setattr(mi, "Log", lambda level, msg: warnings.append(msg)
                        if level == mi.LogLevel.Warn else real_log(level, msg))
    s = load("hammersley", sample_count=4)
    warnings.clear()
    s.set_sample_count(3)
    assert s.sample_count() == 3
    assert len(warnings) == 1 and "not a power of two" in warnings[0], warnings


@pytest.mark.parametrize("variant", VARIANTS)
@pytest.mark.parametrize("kind", TYPES)
def test_seed_from_python_restarts_the_pixel(variant, kind):
    """seed() called again from Python starts the same pixel over: the same samples."""
    use_variant(variant)
    s = load(kind, sample_count=16)
    first = pixel_samples(s, seed=3)
    np.testing.assert_array_equal(pixel_samples(s, seed=3), first)
    assert not np.array_equal(pixel_samples(s, seed=4), first)


@pytest.mark.parametrize("variant", VARIANTS)
@pytest.mark.parametrize("kind", TYPES)
def test_clone_is_a_deep_copy_and_fork_is_fresh(variant, kind):
    """A clone of a seeded sampler has its wavefront size and continues with the same
    values, while the original goes on independently; a fork has the configuration but
    must be seeded."""
    use_variant(variant)
    s = load(kind, sample_count=16, seed=2)
    if is_jit():
        s.seed(1, 64)
    else:
        s.seed(1)
        assert s.wavefront_size() == 1
    for _ in range(3):
        s.next_1d(), s.next_2d()
    c = s.clone()
    assert c.wavefront_size() == s.wavefront_size()
    for _ in range(5):
        assert np.array_equal(np.array(s.next_1d()), np.array(c.next_1d()))
        assert np.array_equal(np.array(s.next_2d()), np.array(c.next_2d()))
    if not is_jit():
        s.advance(), c.advance()
        assert np.array_equal(np.array(s.next_2d()), np.array(c.next_2d()))
    f = s.fork()
    assert f.sample_count() == 16 and f.scramble == s.scramble
    with pytest.raises(RuntimeError, match="seed"):
        f.next_2d()


@pytest.mark.parametrize("kind", TYPES)
def test_jit_advance_is_refused_with_the_reason(kind):
    """In JIT variants advance() means 'next pass', whose layout a Python sampler cannot
    know: refused with the way out, never a silently wrong sample."""
    use_variant("llvm_ad_rgb")
    s = load(kind, sample_count=16)
    s.seed(0, 64)
    with pytest.raises(RuntimeError) as err:
        s.advance()
    assert any("render_passes" in m for m in exception_messages(err.value))


def test_scalar_sampler_states_its_cost_once_before_the_first_render(monkeypatch):
    """A Python sampler in a scalar variant costs ~1 ms a sample dimension: it says so,
    with the fix, once per process, at the first seed (before any sample is drawn)."""
    use_variant("scalar_rgb")
    warnings = []
    real_log = mi.Log
    monkeypatch.setattr(mi, "Log", lambda level, msg: warnings.append(msg)
                        if level == mi.LogLevel.Warn else real_log(level, msg))
    monkeypatch.setattr(samplers, "_scalar_warned", False)
    s = load("sobol", sample_count=4)
    s.seed(0)
    s.seed(1)
    load("halton", sample_count=4).seed(0)
    cost = [w for w in warnings if "scalar variants call Python for every sample" in w]
    assert len(cost) == 1 and "libllvm19" in cost[0] and "sobol" in cost[0], warnings


@pytest.mark.parametrize("variant", VARIANTS)
@pytest.mark.parametrize("kind", TYPES)
def test_sampler_seed_and_render_seed_are_independent(variant, kind):
    """The sampler's ``seed`` property and the render's seed are hashed apart: swapping
    them gives another randomisation, not the same one (they used to add)."""
    use_variant(variant)
    a = pixel_samples(load(kind, sample_count=16, seed=1), seed=0)
    b = pixel_samples(load(kind, sample_count=16, seed=0), seed=1)
    c = pixel_samples(load(kind, sample_count=16, seed=1), seed=0)
    np.testing.assert_array_equal(a, c)
    assert not np.any(np.all(a == b, axis=1)), (a, b)
