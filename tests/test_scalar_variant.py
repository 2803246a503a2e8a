"""Scalar variants: Mitsuba seeds every pixel and advances after every sample; the lowdisc
samplers must give statistically the same images there as in the JIT variants, and refuse
multi-pass rendering there too."""

import numpy as np
import pytest
from conftest import exception_messages, jit_variant, use_variant

mi = pytest.importorskip("mitsuba")

SIZE, SPP = 12, 16


def render(variant, sampler, seed, **integrator):
    use_variant(variant)
    from lowdisc.mitsuba_plugins.scenes import load_scene
    scene = load_scene("zoneplate", sampler=sampler, spp=SPP, width=SIZE, height=SIZE)
    if integrator:
        return mi.render(scene, integrator=mi.load_dict(integrator), seed=seed)
    return np.array(mi.render(scene, seed=seed), dtype=np.float64)[..., 0]


@pytest.mark.parametrize("sampler", ["sobol", "lattice", "halton"])
def test_scalar_and_llvm_images_agree_statistically(sampler):
    """Over 4 seeds each: both variants are unbiased (image-mean error within 4 standard
    errors of 0), and their RMSE against the exact reference agree within a factor 1.6."""
    from lowdisc import references
    # the reference at the same small size (the pattern scales with the image)
    ref = references.zoneplate(SIZE, SIZE)
    rmse = {}
    for variant in ("scalar_rgb", jit_variant("rgb")):
        errs = [render(variant, sampler, s) - ref for s in range(4)]
        means = np.array([e.mean() for e in errs])
        assert abs(means.mean()) < 4 * means.std(ddof=1) / 2 + 1e-4, (variant, means)
        rmse[variant] = np.sqrt(np.mean([np.mean(e ** 2) for e in errs]))
    ratio = rmse["scalar_rgb"] / rmse[jit_variant("rgb")]
    assert 1 / 1.6 < ratio < 1.6, rmse


def test_scalar_multipass_is_refused():
    with pytest.raises(Exception) as info:
        render("scalar_rgb", "lattice", 0, type="path", max_depth=1, samples_per_pass=4)
    chain = exception_messages(info.value)
    assert any("several passes" in c for c in chain), chain


# -- driven as Mitsuba's scalar ptracer drives it: one seed, then many samples ----------

def first_pairs(kind: str, groups: int, spp: int = 16, pair: int = 0, **props):
    """Pair 0 (or 1) of ``groups * spp`` samples after one seed, as the scalar ptracer
    draws them (seed once per range, advance() after every sample), one array per
    group."""
    use_variant("scalar_rgb")
    import lowdisc
    lowdisc.register()
    s = mi.load_dict({"type": kind, "sample_count": spp, **props})
    s.seed(7)
    out = []
    for _ in range(groups * spp):
        p = [s.next_2d(), s.next_2d()][pair]
        out.append((p.x, p.y))
        s.advance()
    return np.array(out).reshape(groups, spp, 2)


@pytest.mark.parametrize("kind", ["sobol", "hammersley", "lattice", "halton", "gfsr"])
def test_samples_past_the_count_are_fresh_point_sets(kind):
    """Past sample_count the sampler goes on with the same point set under a fresh
    randomisation (it repeated its samples, sobol and halton, or failed, the point
    sets): every group of spp samples is as stratified as a pixel's, none repeats."""
    from lowdisc.metrics import nets
    for pair in (0, 1):
        flat = first_pairs(kind, 4, pair=pair).reshape(-1, 2)
        assert ((flat >= 0) & (flat < 1)).all()
        assert len({tuple(p) for p in flat}) == len(flat), (kind, pair)   # no repeats
    for g in first_pairs(kind, 4):
        if kind in ("sobol", "hammersley"):
            assert nets.is_net(g, 4), kind                          # (0, 4, 2)-nets
        elif kind == "lattice":
            assert nets.is_n_rooks(g), kind


def test_scramble_none_refuses_samples_past_its_count():
    with pytest.raises(RuntimeError, match="scramble='none' has no second randomisation"):
        first_pairs("lattice", 2, scramble="none")
    assert first_pairs("lattice", 1, scramble="none").shape == (1, 16, 2)


def test_a_refused_seed_leaves_the_sampler_usable():
    use_variant("scalar_rgb")
    import lowdisc
    lowdisc.register()
    s = mi.load_dict({"type": "sobol", "sample_count": 4})
    s.seed(0)
    s.next_2d()
    s.advance()
    with pytest.raises(RuntimeError, match="after 1 of the pixel's 4 samples") as err:
        s.seed(1)
    # in a scalar variant binding the film changes nothing: the message says what does
    assert "render_passes" in str(err.value) and "bind_film does not help" in str(err.value)
    with pytest.raises(RuntimeError, match="seed\\(\\) must be called"):
        s.next_2d()                       # nothing of the abandoned pixel goes on
    s.seed(2)                             # ... and the next seed starts afresh
    fresh = mi.load_dict({"type": "sobol", "sample_count": 4})
    fresh.seed(2)
    assert tuple(s.next_2d()) == tuple(fresh.next_2d())


@pytest.mark.parametrize("kind", ["lattice", "hammersley"])
def test_scalar_ptracer_renders(kind):
    """Mitsuba's scalar ptracer advances far past sample_count after one seed: the
    point sets failed there with an index error naming neither sampler nor cause."""
    use_variant("scalar_rgb")
    import lowdisc
    lowdisc.register()
    scene = mi.cornell_box()
    scene["sensor"]["film"].update({"width": 8, "height": 8})
    scene["sensor"]["sampler"] = {"type": kind, "sample_count": 4}
    scene["integrator"] = {"type": "ptracer", "max_depth": 2}
    img = np.array(mi.render(mi.load_dict(scene)), dtype=np.float64)
    assert np.isfinite(img).all() and img.mean() > 0
