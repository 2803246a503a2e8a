"""The path-traced benchmark scenes (lowdisc.benchmark_scenes): every scene loads and
renders finite, non-negative images with every sampler type of the benchmark in llvm; the
scores do what their definitions say on synthetic images (noise correction, bias t)."""

import numpy as np
import pytest
from conftest import use_variant

from lowdisc import benchmark_scenes as bs

mi = pytest.importorskip("mitsuba")


def test_sky_map_is_hdr_and_finite():
    sky = bs.sky_image()
    assert sky.shape == (64, 128, 3) and np.all(np.isfinite(sky)) and np.all(sky >= 0)
    assert sky.max() > 100 * np.median(sky)      # a sun far brighter than the sky
    assert bs.sky_map().is_file()


@pytest.mark.parametrize("scene", [n for n, s in bs.SCENES.items() if s.colour == "rgb"])
def test_scene_renders_finite_nonnegative_with_every_sampler(scene):
    use_variant("llvm_ad_rgb")
    for label in bs.SAMPLERS:
        sc = bs.load(scene, label, 4, 16)
        img = np.array(mi.render(sc, seed=1))
        del sc
        assert img.shape == (16, 16, 3), (scene, label)
        assert np.all(np.isfinite(img)) and np.all(img >= 0), (scene, label)
        assert img.mean() > 0, (scene, label)


def test_spectral_cornell_renders():
    """Finite with every sampler; not checked for non-negative RGB: a few wavelength
    samples per pixel convert to slightly negative sRGB values, with independent too."""
    use_variant("llvm_ad_spectral")
    for label in ("independent", "sobol", "sobol-2d", "sobol-bn", "sobol-4d-bn"):
        img = np.array(mi.render(bs.load("cornell_spectral", label, 4, 16), seed=0))
        assert np.all(np.isfinite(img)) and img.mean() > 0, label


def test_unknown_scene_and_sampler_are_refused():
    with pytest.raises(ValueError, match="unknown benchmark scene 'nope'"):
        bs.scene_params("nope")
    with pytest.raises(ValueError, match="unknown sampler 'nope'"):
        bs.load("cornell", "nope", 4, 16)


def test_noise_correction_recovers_the_true_error():
    """Images = truth + bias + noise, reference = mean of K noisy renders: the corrected
    relative RMSE estimates |bias| / rms(truth), the raw one is larger."""
    rng = np.random.default_rng(3)
    truth = rng.uniform(0.5, 1.5, (32, 32, 3))
    k, sigma, bias = 8, 0.2, 0.05
    ref = bs.reference_from([truth + rng.normal(0, sigma, truth.shape) for _ in range(k)])
    imgs = [truth + bias + rng.normal(0, 0.01, truth.shape) for _ in range(6)]
    s = bs.scores(imgs, ref)
    want = np.sqrt(bias ** 2 + 0.01 ** 2) / np.sqrt(np.mean(ref.mean ** 2))
    assert abs(s["rel_rmse"] - want) < 0.1 * want
    assert s["rel_rmse_raw"] > 1.5 * s["rel_rmse"]


def test_bias_t_flags_a_bias_and_not_noise():
    rng = np.random.default_rng(5)
    truth = rng.uniform(0.5, 1.5, (32, 32, 3))
    ref = bs.reference_from([truth + rng.normal(0, 0.1, truth.shape) for _ in range(8)])
    fair = [truth + rng.normal(0, 0.3, truth.shape) for _ in range(6)]
    biased = [truth * 0.99 + rng.normal(0, 0.3, truth.shape) for _ in range(6)]
    assert abs(bs.scores(fair, ref)["bias_t"]) < 4
    assert bs.scores(biased, ref)["bias_t"] < -4
