"""The Mitsuba sampler plugins, exercised the way Mitsuba calls them.

Wavefront tests seed a wavefront of ``pixels * spp`` lanes and read the lanes of one
pixel, as the render loop lays them out (lane i = sample i % spp of pixel i // spp) and
as Mitsuba's own src/samplers/tests/utils.py does. Render tests use tiny scenes.
"""

import numpy as np
import pytest
from conftest import exception_messages, use_variant

from lowdisc import sequences
from lowdisc.metrics import nets

mi = pytest.importorskip("mitsuba")
dr = pytest.importorskip("drjit")

from lowdisc.mitsuba_plugins import samplers  # noqa: E402

TYPES = samplers.SAMPLER_TYPES
NET_TYPES = tuple(k for k in TYPES if sequences.record(k).net_at_powers_of_two)


@pytest.fixture(scope="module", autouse=True)
def llvm_variant():
    use_variant("llvm_ad_rgb")


def load(kind, **props):
    return mi.load_dict({"type": kind, **props})


def pixel_pairs(sampler, pixels, pairs, seed=0):
    """Samples (pixels, spp, pairs, 2) of a seeded wavefront, as Mitsuba lays lanes out."""
    spp = sampler.sample_count()
    sampler.set_samples_per_wavefront(spp)
    sampler.seed(seed, pixels * spp)
    out = np.empty((pixels, spp, pairs, 2))
    for k in range(pairs):
        p = sampler.next_2d()
        out[:, :, k, 0] = np.array(p.x).reshape(pixels, spp)
        out[:, :, k, 1] = np.array(p.y).reshape(pixels, spp)
    return out


def scrambles(kind):
    return sequences.family(kind).SCRAMBLES


ALL_CONFIGS = [(k, s) for k in TYPES for s in scrambles(k)]


@pytest.mark.parametrize("kind,scramble", [c for c in ALL_CONFIGS if c[0] in NET_TYPES])
@pytest.mark.parametrize("m", [2, 4, 6, 8])
def test_pixel_position_is_a_net(kind, scramble, m):
    """2^m samples of a pixel (first pair, the position) form a (0, m, 2)-net, in every
    pixel; later pairs too (padding keeps the per-pair stratification; for sobol in its 2d
    layout, the family's ``pair_net_params``: 4d's blocks are tests/test_sobol_layout.py's)."""
    s = load(kind, sample_count=2 ** m, scramble=scramble,
             **dict(sequences.record(kind).pair_net_params))
    pts = pixel_pairs(s, pixels=5, pairs=3)
    for p in range(5):
        for k in range(3):
            assert nets.is_net(pts[p, :, k], m), (kind, scramble, m, p, k,
                                                  nets.net_defects(pts[p, :, k], m))


# the translations of the lattice; "baker" tent-maps them (two points per stratum of
# width 2/N: tests/test_baker.py, with its sampler's words checked bit for bit there)
@pytest.mark.parametrize("scramble", [s for s in scrambles("lattice") if s != "baker"])
@pytest.mark.parametrize("n", [16, 64, 100])
def test_lattice_pixel_is_n_rooks(scramble, n):
    """Lattice samples of a pixel form an N-rooks pattern: each row and column of the
    N x N grid holds one point. A Cranley-Patterson rotation shifts every point by the same
    offset modulo 1, so the property holds on the grid shifted by that offset: there every
    coordinate times N is an integer (up to float32 rounding) and the integers are a
    permutation of 0..N-1."""
    s = load("lattice", sample_count=n, scramble=scramble)
    pts = pixel_pairs(s, pixels=3, pairs=2)
    for p in range(3):
        for k in range(2):
            for c in range(2):
                v = pts[p, :, k, c] * n
                offset = np.mod(v[0], 1.0)
                cells = np.mod(np.round(v - offset), n).astype(int)
                assert np.allclose(v - offset, np.round(v - offset), atol=1e-3 * n)
                assert np.array_equal(np.sort(cells), np.arange(n)), (scramble, n, p, k, c)


@pytest.mark.parametrize("kind,scramble", ALL_CONFIGS)
def test_samples_in_unit_interval(kind, scramble):
    s = load(kind, sample_count=64, scramble=scramble)
    pts = pixel_pairs(s, pixels=16, pairs=4)
    assert np.all(pts >= 0) and np.all(pts < 1)
    s.seed(1, 64 * 16)
    x = np.array(s.next_1d())
    assert np.all(x >= 0) and np.all(x < 1)


@pytest.mark.parametrize("kind,scramble", ALL_CONFIGS)
def test_pairs_are_decorrelated(kind, scramble):
    """Later dimension pairs are not copies of the first, nor of each other: the estimate of
    P(x_a < 1/2 and x_b < 1/2) = 1/4 over all samples of many pixels must hold for every
    two coordinates of different pairs (a copy would give 1/2, an anti-copy 0)."""
    # Unrandomised samplers are deterministic and may repeat across pixels, so give them
    # more samples per pixel: the estimate then averages over 256 distinct pairings.
    spp, pixels = (256, 16) if scramble == "none" else (16, 256)
    s = load(kind, sample_count=spp, scramble=scramble)
    pts = pixel_pairs(s, pixels=pixels, pairs=4).reshape(-1, 8)
    low = pts < 0.5
    n = low.shape[0] if scramble != "none" else spp
    # Binomial standard error at p = 1/4 over n independent pairings; 6 sigma. (A copy of
    # a coordinate would give 1/2, an anti-copy 0: both far outside.)
    bound = 6 * np.sqrt(0.25 * 0.75 / n)
    for a in range(8):
        for b in range(a + 1, 8):
            if a // 2 == b // 2:
                continue
            est = np.mean(low[:, a] & low[:, b])
            assert abs(est - 0.25) < bound, (kind, scramble, a, b, est)


@pytest.mark.parametrize("kind", TYPES)
def test_randomised_samples_are_uniform_over_pixels(kind):
    """Default (randomised) samplers: one sample of a given index, taken across many
    pixels, is uniform on the unit square (chi-square on an 8x8 histogram)."""
    from scipy import stats
    s = load(kind, sample_count=16)
    pts = pixel_pairs(s, pixels=4096, pairs=2)
    for k in range(2):
        xy = pts[:, 5, k]
        hist, _, _ = np.histogram2d(xy[:, 0], xy[:, 1], bins=8, range=[[0, 1], [0, 1]])
        assert stats.chisquare(hist.ravel()).pvalue > 1e-4, (kind, k)


@pytest.mark.parametrize("kind,scramble", ALL_CONFIGS)
def test_same_seed_same_samples_other_seed_other(kind, scramble):
    s = load(kind, sample_count=16, scramble=scramble)
    a = pixel_pairs(s, pixels=8, pairs=2, seed=3)
    b = pixel_pairs(s, pixels=8, pairs=2, seed=3)
    c = pixel_pairs(s, pixels=8, pairs=2, seed=4)
    assert np.array_equal(a, b)
    if scramble == "none":
        assert np.array_equal(a, c)  # deterministic: the paper's unrandomised form
    else:
        assert np.mean(a != c) > 0.99


@pytest.mark.parametrize("kind", [k for k in TYPES if not sequences.family(k).EXTENSIBLE])
def test_unrandomised_point_sets_are_the_same_in_every_pixel(kind):
    """With scramble none, a point set gives every pixel the same points (the paper)."""
    s = load(kind, sample_count=16, scramble="none")
    pts = pixel_pairs(s, pixels=4, pairs=1)
    for p in range(1, 4):
        assert np.array_equal(pts[0], pts[p])


@pytest.mark.parametrize("kind", [k for k in TYPES if sequences.family(k).EXTENSIBLE])
def test_unrandomised_sequences_give_pixels_consecutive_blocks(kind):
    """With scramble none, a sequence gives pixel p its points p*N .. p*N + N-1 in order
    (how the paper sampled; its Table 3 discrepancies are reproduced only this way)."""
    n, pixels = 16, 6
    s = load(kind, sample_count=n, scramble="none")
    pts = pixel_pairs(s, pixels=pixels, pairs=1)[:, :, 0]
    whole = sequences.points(kind, n * pixels, 2)
    assert np.allclose(pts, whole.reshape(pixels, n, 2), atol=2 ** -24)


def test_seed_change_reuses_the_kernel():
    """Renders that differ only in seed do not recompile (the seed is an opaque variable)."""
    s = load("sobol", sample_count=16)
    hashes = []
    with dr.scoped_set_flag(dr.JitFlag.KernelHistory, True):
        for seed in range(3):
            s.seed(seed, 64)
            dr.eval(s.next_2d())
            hashes.append(dr.kernel_history([dr.KernelType.JIT])[-1]["hash"])
    assert len(set(hashes)) == 1


def test_clone_continues_identically_and_fork_is_fresh():
    s = load("sobol", sample_count=16)
    s.seed(7, 64)
    s.next_2d()
    c = s.clone()
    for _ in range(3):
        assert np.array_equal(np.array(s.next_2d()), np.array(c.next_2d()))
    f = s.fork()
    assert f.sample_count() == 16 and f.scramble == s.scramble
    with pytest.raises(RuntimeError, match="seed"):
        f.next_2d()


@pytest.mark.parametrize("props,match", [
    ({"sample_count": 0}, "sample_count"),
    ({"scramble": "bogus"}, "scramble must be one of"),
    ({"seed": -1}, "seed"),
    ({"max_sample_count": 2.5}, "max_sample_count must be an integer"),
])
def test_bad_parameters_raise_at_load(props, match):
    with pytest.raises(Exception, match=match):
        load("sobol", **props)


def test_lattice_generator_must_be_coprime():
    with pytest.raises(Exception, match="generator"):
        load("lattice", sample_count=16, generator=6)


def test_unknown_property_is_an_error():
    with pytest.raises(Exception, match="scrambel"):
        load("sobol", scrambel="owen")


def test_set_sample_count_refuses_a_float():
    s = load("sobol", sample_count=16)
    # (Mitsuba keeps the count in a uint32_t: 2^32 - 1 at most)
    with pytest.raises(ValueError, match=r"sobol sampler: sample_count must be an integer "
                       r"in 1\.\.4294967295 \(Mitsuba keeps the sample count in 32 bits\), "
                       r"got 4\.0"):
        s.set_sample_count(4.0)


def test_point_sets_refuse_sample_offset():
    s = load("lattice", sample_count=16)
    with pytest.raises(ValueError, match="cannot be extended"):
        s.set_sample_offset(16)


# -- rendering ------------------------------------------------------------------------

def furnace_scene(sampler, spp, **integrator):
    return mi.load_dict({
        "type": "scene",
        "integrator": {"type": "path", **integrator},
        "sensor": {"type": "perspective", "fov": 40,
                   "film": {"type": "hdrfilm", "width": 8, "height": 8},
                   "sampler": {"type": sampler, "sample_count": spp}},
        "emitter": {"type": "constant"},
    })


def test_multipass_render_is_refused_not_wrong():
    scene = furnace_scene("sobol", 16, samples_per_pass=4)
    with pytest.raises(Exception) as info:
        mi.render(scene)
    chain = exception_messages(info.value)
    assert any("several passes" in c for c in chain), chain


def test_render_spp_override_and_seeds():
    scene = furnace_scene("sobol", 4)
    img16 = mi.render(scene, spp=16, seed=1)
    assert scene.sensors()[0].sampler().sample_count() == 16
    again = mi.render(scene, spp=16, seed=1)
    other = mi.render(scene, spp=16, seed=2)
    assert np.array_equal(np.array(img16), np.array(again))
    assert np.all(np.isfinite(np.array(img16)))
    # A constant environment seen directly is noise-free: seeds cannot differ here, so
    # compare the sampler's own samples instead.
    s = scene.sensors()[0].sampler()
    a = pixel_pairs(s, 4, 1, seed=1)
    b = pixel_pairs(s, 4, 1, seed=2)
    assert not np.array_equal(a, b)
    assert np.allclose(np.array(other), np.array(img16))


def cornell(sampler, spp, res=32, depth=8):
    d = mi.cornell_box()
    d["integrator"] = {"type": "path", "max_depth": depth}
    d["sensor"]["film"]["width"] = d["sensor"]["film"]["height"] = res
    d["sensor"]["sampler"] = {"type": sampler, "sample_count": spp}
    return mi.load_dict(d)


@pytest.mark.parametrize("kind", TYPES)
def test_path_tracer_depth8_unbiased(kind):
    """Mean image brightness of a depth-8 Cornell box under each (randomised) sampler
    equals the one under Mitsuba's independent sampler, within a 4-sigma bound from the
    spread over seeds: a reused or correlated dimension biases it by several percent."""
    seeds = range(6)
    means = {}
    for name in ("independent", kind):
        scene = cornell(name, 32)
        means[name] = np.array([np.mean(np.array(mi.render(scene, seed=s))) for s in seeds])
    a, b = means["independent"], means[kind]
    se = np.sqrt(a.var(ddof=1) / len(a) + b.var(ddof=1) / len(b))
    assert abs(a.mean() - b.mean()) < 4 * se + 1e-4 * a.mean(), (a.mean(), b.mean(), se)


@pytest.mark.parametrize("kind,scramble", ALL_CONFIGS)
def test_samples_inside_a_symbolic_loop_equal_those_outside(kind, scramble):
    """Outside loops the sampler passes the dimension pair to the sequence as a constant;
    inside a symbolic loop (a path tracer's bounce loop) as a JIT counter. Both must give
    the same samples: draw pairs 1..9 in a dr.while_loop and compare (sobol's 8d layout
    has four pairs per block: pairs 4..9 reach blocks 1 and 2 from inside the loop)."""
    spp, pixels, drawn = 16, 4, 9
    s = load(kind, sample_count=spp, scramble=scramble)
    outside = pixel_pairs(s, pixels, drawn + 1)
    s.set_samples_per_wavefront(spp)
    s.seed(0, pixels * spp)
    first = s.next_2d()
    acc = [mi.Float(0.0) for _ in range(2 * drawn)]
    i = mi.UInt32(0)

    def body(i, s, *acc):
        p = s.next_2d()
        acc = list(acc)
        for k in range(drawn):
            on = i == k
            acc[2 * k] = dr.select(on, p.x, acc[2 * k])
            acc[2 * k + 1] = dr.select(on, p.y, acc[2 * k + 1])
        return (i + 1, s, *acc)

    i, s, *acc = dr.while_loop((i, s, *acc), lambda i, s, *a: i < drawn, body)
    inside = np.stack([np.array(a) for a in acc], -1).reshape(pixels, spp, drawn, 2)
    assert np.array_equal(np.array(first.x).reshape(pixels, spp), outside[:, :, 0, 0])
    assert np.array_equal(inside, outside[:, :, 1:, :])


@pytest.mark.parametrize("name", sequences.NAMES)
def test_every_family_refuses_non_integer_counts_alike(name):
    # one rule (validation.check_int): integers only, never a float or bool converted
    from lowdisc import sequences
    # both through the front door and the family's own points()
    for points in (lambda n, d: sequences.points(name, n, d),
                   lambda n, d: sequences.family(name).points(n, d)):
        for bad in (4.0, True, "4"):
            with pytest.raises(ValueError, match=r"n( \(.*\))? must be an integer"):
                points(bad, 2)
            with pytest.raises(ValueError, match="dim must be an integer"):
                points(4, bad if bad is not True else 2.0)
    assert sequences.points(name, np.int64(4), np.int32(2)).shape == (4, 2)
