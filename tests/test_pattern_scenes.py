"""The pattern scenes (scenes/zoneplate.xml, scenes/diagonal_grid.xml) and textures
(lowdisc.mitsuba_plugins.textures) in Mitsuba's llvm_ad_mono variant: renders converge to the exact
references, in the right orientation and without a half-pixel offset; the float32 kernel
form of the patterns matches float64; the textures map uv to film points and check their
parameters.

Convergence bound. With Mitsuba's ``independent`` sampler a pixel value is the mean of n
iid samples of f, so S = sum over pixels of (render - reference)^2 has expectation
E = sum(sigma_p^2) / n, with sigma_p^2 the exact per-pixel variance (from the references).
Its variance is sum(mu4_p / n^3 + (2n - 3) sigma_p^4 / n^3) <= sum(sigma_p^2 / n^3 +
2 sigma_p^4 / n^2), using mu4 <= sigma^2 for values in [0, 1]. S sums ~2500 independent
pixel terms, so by the central limit theorem S > E + 6 sd has probability ~1e-9. Jittered
sampling (``stratified``, one sample per stratum) never has more variance than
independent sampling of the same function, so the same bound holds for it.
"""

import math
from pathlib import Path

import numpy as np
import pytest
from conftest import JIT_BACKEND, jit_types, jit_variant, use_variant, zoneplate_variance

from lowdisc import patterns, references

SCENES = Path(__file__).resolve().parents[1] / "scenes"
VARIANT = jit_variant("mono")
WIDTH, HEIGHT, SPP = 64, 40, 1024     # non-square: a swapped axis cannot fit
GRID = dict(spacing=12.5, line_width=1.5)   # divides neither side: flips cannot fit


@pytest.fixture
def mi():
    mitsuba = pytest.importorskip("mitsuba")
    use_variant(VARIANT)   # skips only for a known reason (no libLLVM >= 19, no GPU, ...)
    return mitsuba


_RENDERS = {}


def render(mi, scene: str, sampler: str, **params) -> np.ndarray:
    key = (scene, sampler, tuple(sorted(params.items())))
    if key not in _RENDERS:
        loaded = mi.load_file(str(SCENES / f"{scene}.xml"), sampler=sampler, spp=SPP,
                              width=WIDTH, height=HEIGHT, **params)
        image = np.array(mi.render(loaded), dtype=np.float64)
        assert image.shape == (HEIGHT, WIDTH, 1)
        _RENDERS[key] = image[..., 0]
    return _RENDERS[key]




def reference_and_variance(scene):
    if scene == "zoneplate":
        return references.zoneplate(WIDTH, HEIGHT), zoneplate_variance(WIDTH, HEIGHT)
    p = references.diagonal_grid(WIDTH, HEIGHT, **GRID)
    return p, p * (1.0 - p)


def rmse_bound(variance, n):
    """RMSE that an unbiased n-sample independent render exceeds with probability ~1e-9."""
    expected = np.sum(variance) / n
    sd = math.sqrt(np.sum(variance / n ** 3 + 2.0 * variance ** 2 / n ** 2))
    return math.sqrt((expected + 6.0 * sd) / variance.size)


def rmse(a, b):
    return float(np.sqrt(np.mean((a - b) ** 2)))


def scene_params(scene):
    return GRID if scene == "diagonal_grid" else {}


def half_pixel_shifts(fine):
    """From a reference at twice the resolution: the pixel averages over squares shifted by
    half a pixel to the right, and down (interior pixels only: shape (H, W-1), (H-1, W))."""
    right = 0.25 * (fine[0::2, 1:-1:2] + fine[1::2, 1:-1:2] + fine[0::2, 2::2] + fine[1::2, 2::2])
    down = 0.25 * (fine[1:-1:2, 0::2] + fine[1:-1:2, 1::2] + fine[2::2, 0::2] + fine[2::2, 1::2])
    return right, down


@pytest.mark.parametrize("sampler", ["independent", "stratified"])
@pytest.mark.parametrize("scene", ["zoneplate", "diagonal_grid"])
def test_render_converges_to_reference(mi, scene, sampler):
    image = render(mi, scene, sampler, **scene_params(scene))
    reference, variance = reference_and_variance(scene)
    assert np.all(np.isfinite(image))
    assert np.all((image >= 0.0) & (image <= 1.0 + 1e-6))
    assert rmse(image, reference) <= rmse_bound(variance, SPP)


def test_grid_render_orientation_and_pixel_alignment(mi):
    image = render(mi, "diagonal_grid", "independent", **GRID)
    reference, variance = reference_and_variance("diagonal_grid")
    bound = rmse_bound(variance, SPP)
    assert rmse(image, reference) <= bound
    fine = references.diagonal_grid(2 * WIDTH, 2 * HEIGHT, 2 * GRID["spacing"],
                                     2 * GRID["line_width"])
    right, down = half_pixel_shifts(fine)
    wrong = {"rows flipped": (image, reference[::-1]),
             "columns flipped": (image, reference[:, ::-1]),
             "both flipped": (image, reference[::-1, ::-1]),
             "half a pixel right": (image[:, :-1], right),
             "half a pixel down": (image[:-1], down)}
    for name, (a, b) in wrong.items():
        assert rmse(a, b) > 5.0 * bound, name


def test_zoneplate_render_scale_and_pixel_alignment(mi):
    # The zone plate is symmetric under both flips, so flips are no error for it; what can
    # go wrong is the scale (width and height confused, k from the wrong side) and a
    # half-pixel offset.
    image = render(mi, "zoneplate", "independent")
    reference, variance = reference_and_variance("zoneplate")
    bound = rmse_bound(variance, SPP)
    assert rmse(image, reference) <= bound
    k = patterns.zoneplate_k(WIDTH)
    right, down = half_pixel_shifts(references.zoneplate(2 * WIDTH, 2 * HEIGHT, k / 4.0))
    wrong = {"k = pi / height": (image, references.zoneplate(WIDTH, HEIGHT, math.pi / HEIGHT)),
             "half a pixel right": (image[:, :-1], right),
             "half a pixel down": (image[:-1], down)}
    for name, (a, b) in wrong.items():
        assert rmse(a, b) > 5.0 * bound, name


def test_scene_defaults_and_overrides(mi):
    scene = mi.load_file(str(SCENES / "diagonal_grid.xml"))
    sensor = scene.sensors()[0]
    assert list(sensor.film().size()) == [512, 512]
    assert sensor.sampler().sample_count() == 64
    assert str(sensor.sampler()).startswith("IndependentSampler")
    # Emission only: the camera sample is all the sampler is asked for.
    assert "emitter_samples=0, bsdf_samples=0" in str(scene.integrator())
    scene = mi.load_file(str(SCENES / "zoneplate.xml"), sampler="stratified", spp=16,
                         width=128, height=96)
    sensor = scene.sensors()[0]
    assert list(sensor.film().size()) == [128, 96]
    assert sensor.sampler().sample_count() == 16
    assert str(sensor.sampler()).startswith("StratifiedSampler")


# --- the textures themselves ---

def surface_points(mi, n, seed):
    import drjit as dr
    rng = np.random.default_rng(seed)
    u = rng.random(n).astype(np.float32)
    v = rng.random(n).astype(np.float32)
    si = dr.zeros(mi.SurfaceInteraction3f, n)
    si.uv = mi.Point2f(u, v)
    # The film point each texture must see, formed as the texture forms it (float32).
    x = (u * np.float32(WIDTH)).astype(np.float64)
    y = ((np.float32(1) - v) * np.float32(HEIGHT)).astype(np.float64)
    return si, x, y


@pytest.mark.parametrize("scene", ["zoneplate", "diagonal_grid"])
def test_texture_evaluates_pattern_at_film_point(mi, scene):
    params = scene_params(scene)
    texture = mi.load_dict({"type": scene, "width": WIDTH, "height": HEIGHT, **params})
    si, x, y = surface_points(mi, 4096, seed=2)
    got = np.array(texture.eval_1(si))
    if scene == "zoneplate":
        expected = patterns.zoneplate(x, y, WIDTH, HEIGHT)
        # 5e-7: the float32 kernel's error bound (test_zoneplate_float32_kernel_error).
        assert np.abs(got - expected).max() < 5e-7
    else:
        expected = patterns.diagonal_grid(x, y, **params)
        # 0/1 values agree except within float32 rounding of a band edge.
        far = distance_to_band_edge(x, y, **params) > 1e-4
        assert np.array_equal(got[far], expected[far]) and far.mean() > 0.99
    assert np.array_equal(np.array(texture.eval(si)).ravel(), got)
    reference, _ = reference_and_variance(scene)
    assert abs(float(np.array(texture.mean()).ravel()[0]) - reference.mean()) < 1e-6
    assert texture.max() == 1.0 and texture.is_spatially_varying()


@pytest.mark.parametrize("params,name", [
    ({"type": "zoneplate", "width": 0, "height": 8}, "width"),
    ({"type": "zoneplate", "width": 8}, "height"),
    ({"type": "zoneplate", "width": 8, "height": 8.5}, "height"),
    ({"type": "zoneplate", "width": 8, "height": 8, "k": -1.0}, "k"),
    ({"type": "diagonal_grid", "width": 8, "height": 8, "spacing": -2.0}, "spacing"),
    ({"type": "diagonal_grid", "width": 8, "height": 8, "line_width": 12.0}, "line_width"),
])
def test_texture_rejects_bad_parameters(mi, params, name):
    # Mitsuba reports a plugin's exception as a RuntimeError that quotes it.
    with pytest.raises(RuntimeError, match=rf"ValueError: {name} (must|is required)"):
        mi.load_dict(params)


# --- the float32 kernel form of the patterns ---

def llvm_float():
    from lowdisc import variants
    if JIT_BACKEND == "llvm" and variants.llvm_version() is None:
        pytest.skip("Dr.Jit's llvm backend has no libLLVM here")
    return jit_types().Float


@pytest.mark.parametrize("width,height", [(512, 512), (4096, 4096), (513, 511)])
def test_zoneplate_float32_kernel_error(width, height):
    # The careful phase reduction (patterns module doc) keeps the float32 error below 5e-7
    # at the default k; forming k r^2 directly in float32 would err by up to 5e-4 here.
    Float = llvm_float()
    rng = np.random.default_rng(width + height)
    x = (rng.random(1 << 18) * width).astype(np.float32)
    y = (rng.random(1 << 18) * height).astype(np.float32)
    exact = patterns.zoneplate(x.astype(np.float64), y.astype(np.float64), width, height)
    kernel = np.array(patterns.zoneplate(Float(x), Float(y), width, height))
    assert np.abs(kernel - exact).max() < 5e-7


@pytest.mark.parametrize("spacing,line_width", [(16.0, 0.5), (5.3, 1.7), (12.5, 1.5)])
def test_grid_float32_kernel_differs_only_at_band_edges(spacing, line_width):
    Float = llvm_float()
    rng = np.random.default_rng(17)
    x = (rng.random(1 << 18) * 512).astype(np.float32).astype(np.float64)
    y = (rng.random(1 << 18) * 512).astype(np.float32).astype(np.float64)
    exact = patterns.diagonal_grid(x, y, spacing, line_width)
    kernel = np.array(patterns.diagonal_grid(Float(x), Float(y), spacing, line_width))
    assert set(np.unique(kernel)) <= {0.0, 1.0}
    differ = kernel != exact
    # Where they differ, the point must lie within float32 rounding (~1e-4 px at u ~ 1000)
    # of a band edge.
    assert np.all(distance_to_band_edge(x[differ], y[differ], spacing, line_width) < 1e-4)


def distance_to_band_edge(x, y, spacing, line_width):
    """Distance, along u = x + y or v = x - y, to the nearest band edge of the grid."""
    half = line_width / math.sqrt(2.0)
    du = np.abs(x + y - spacing * np.rint((x + y) / spacing))
    dv = np.abs(x - y - spacing * np.rint((x - y) / spacing))
    return np.minimum(np.abs(du - half), np.abs(dv - half))
