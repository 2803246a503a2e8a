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
