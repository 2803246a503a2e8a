"""Passes, progressive and adaptive rendering (lowdisc.render), and extending samplers."""

import numpy as np
import pytest
from conftest import use_variant

mi = pytest.importorskip("mitsuba")

from lowdisc import render, sequences  # noqa: E402
from lowdisc.metrics import image_error, nets  # noqa: E402


@pytest.fixture(scope="module", autouse=True)
def mono():
    use_variant("llvm_ad_mono")


def zoneplate(sampler="sobol", spp=16, size=32, **props):
    from lowdisc.mitsuba_plugins.scenes import load_scene
    return load_scene("zoneplate", sampler=sampler, spp=spp, sampler_props=props,
                      width=size, height=size)


def reference(size=32):
    from lowdisc import references
    return references.zoneplate(size, size)


def test_passes_equal_one_pass():
    """Four passes of 16 continue each pixel's sequence: the image equals one 64 spp pass."""
    scene = zoneplate(spp=64)
    one = np.array(mi.render(scene, seed=3), dtype=np.float64)[..., 0]
    four = render.render_passes(scene, 64, 4, seed=3)[..., 0]
    assert np.abs(one - four).max() < 1e-5


def test_passes_need_a_divisor_and_a_lowdisc_sampler():
    with pytest.raises(ValueError, match="divisor"):
        render.render_passes(zoneplate(), 64, 3)
    with pytest.raises(TypeError, match="lowdisc sampler"):
        render.render_passes(zoneplate("independent"), 64, 4)


def pixel_rounds(kind, rounds, size, scramble=None):
    props = {"type": kind, "sample_count": size}
    if scramble:
        props["scramble"] = scramble
    s = mi.load_dict(props)
    s.set_max_sample_count(rounds * size)
    out = []
    for r in range(rounds):
        s.set_sample_offset(r * size)
        s.set_samples_per_wavefront(size)
        s.seed(1, size * 4)
        p = s.next_2d()
        out.append(np.stack([np.array(p.x), np.array(p.y)], -1).reshape(4, size, 2))
    return np.concatenate(out, axis=1)        # (pixels, rounds * size, 2)


@pytest.mark.parametrize("kind", [k for k in sequences.SAMPLER_NAMES
                                  if sequences.record(k).extensible])
@pytest.mark.parametrize("scramble", [None, "none"])
def test_extending_never_repeats_a_point(kind, scramble):
    pts = pixel_rounds(kind, 4, 16, scramble)
    for p in range(pts.shape[0]):
        assert len(np.unique(pts[p], axis=0)) == pts.shape[1]


@pytest.mark.parametrize("scramble", [None, "none", "xor"])
def test_sobol_prefixes_stay_nets_as_a_pixel_extends(scramble):
    """Rounds of 16: every round, and every 2^m prefix of the extended pixel, is a net."""
    pts = pixel_rounds("sobol", 4, 16, scramble)
    for p in range(pts.shape[0]):
        for r in range(4):
            assert nets.is_net(pts[p, 16 * r:16 * (r + 1)], 4)
        assert nets.is_net(pts[p, :32], 5)
        assert nets.is_net(pts[p, :64], 6)


def test_halton_prefix_keeps_its_strata():
    """The first 2^a 3^b Halton samples of an extended pixel fill the 2^a x 3^b grid."""
    pts = pixel_rounds("halton", 3, 24, None)[0, :72]   # 72 = 8 x 9
    cells = set(zip(np.floor(pts[:, 0] * 8).astype(int), np.floor(pts[:, 1] * 9).astype(int)))
    assert len(cells) == 72


def test_point_sets_extend_only_in_table_order():
    s = mi.load_dict({"type": "lattice", "sample_count": 16})
    with pytest.raises(ValueError, match="table order"):
        s.set_sample_offset(16)
    s.set_max_sample_count(64)
    s.set_sample_offset(16)     # allowed once the set is fixed
    # Four rounds of 16 read the fixed 64-point lattice in table order: together they are
    # the whole lattice, an N-rooks set on the 64 x 64 grid.
    pts = pixel_rounds("lattice", 4, 16, "none")
    for p in range(pts.shape[0]):
        assert nets.is_n_rooks(pts[p])


def test_uniform_progressive_matches_its_equivalent_renders():
    """Uniform progressive rendering to 64 spp with 4 replicates is the mean of four
    independently scrambled 16-sample renders: unbiased (image mean error within 4
    standard errors of 0) and, over several seeds, as accurate as averaging four plain
    16 spp renders (RMSE ratio within a factor 1.5). (It is less accurate than one 64 spp
    render: the price of an error estimate from replicates.)"""
    ref = reference()
    prog, plain = [], []
    for seed in range(3):
        res = render.render_progressive(zoneplate(), start_spp=8, max_spp=64, replicates=4,
                                        seed=seed)
        assert res.counts.min() == res.counts.max() == 64
        err = res.image - ref
        assert abs(err.mean()) < 4 * err.std(ddof=1) / np.sqrt(err.size)
        prog.append(image_error.rmse(res.image, ref))
        four = np.mean([np.array(mi.render(zoneplate(spp=16), seed=100 * seed + k),
                                 dtype=np.float64)[..., 0] for k in range(4)], axis=0)
        plain.append(image_error.rmse(four, ref))
    ratio = np.mean(prog) / np.mean(plain)
    assert 1 / 1.5 < ratio < 1.5, (prog, plain)


def test_adaptive_spends_samples_where_needed_and_its_bias_is_small():
    """Adaptive rendering to an absolute standard error: pixels differ in count, every
    count is a power-of-two multiple of the replicates, the target is met or the cap
    reached, and the bias (mean signed error over the image) stays within 4 standard
    errors plus 10% of the target: stopping on an estimate is biased only slightly."""
    scene = zoneplate(size=32)
    ref = reference(32)
    target = 0.004
    res = render.render_progressive(scene, start_spp=8, max_spp=256, target=target,
                                    error="absolute", replicates=4, seed=5)
    assert res.counts.min() < res.counts.max()
    per_rep = res.counts // 4
    assert np.all(per_rep & (per_rep - 1) == 0)
    assert np.all((res.std_error <= target) | (res.counts == 256))
    err = res.image - ref
    assert abs(err.mean()) < 4 * err.std(ddof=1) / np.sqrt(err.size) + 0.1 * target


@pytest.mark.parametrize("kwargs,match", [
    ({"replicates": 1}, "replicates"),
    ({"start_spp": 12}, "start_spp"),
    ({"max_spp": 4, "start_spp": 8}, "max_spp"),
    ({"target": -1.0}, "target"),
    ({"error": "squared", "target": 0.1}, "error"),
])
def test_progressive_rejects_bad_arguments(kwargs, match):
    with pytest.raises(ValueError, match=match):
        render.render_progressive(zoneplate(), **kwargs)


def test_progressive_refuses_unrandomised_samplers():
    with pytest.raises(ValueError, match="randomised sampler"):
        render.render_progressive(zoneplate(scramble="none"), target=0.01)
