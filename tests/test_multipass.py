"""Mitsuba's multi-pass renders (samples_per_pass, wavefronts over 2^32 samples) with a
lowdisc sampler: right once the sampler knows its film, refused before; and
render_passes splitting a too-large wavefront by itself."""

import numpy as np
import pytest
from conftest import jit_variant, use_variant

mi = pytest.importorskip("mitsuba")

import lowdisc  # noqa: E402
from lowdisc import render, sequences  # noqa: E402


@pytest.fixture(scope="module", autouse=True)
def rgb():
    use_variant(jit_variant("rgb"))


def cornell(sampler: str, spp: int, samples_per_pass: int | None = None, size: int = 16,
            **props):
    scene = mi.cornell_box()
    scene["sensor"]["sampler"] = {"type": sampler, "sample_count": spp, **props}
    scene["sensor"]["film"].update({"width": size, "height": size,
                                    "rfilter": {"type": "box"}})
    integrator = {"type": "path", "max_depth": 3}
    if samples_per_pass:
        integrator["samples_per_pass"] = samples_per_pass
    scene["integrator"] = integrator
    return mi.load_dict(scene)


def chain(err: BaseException) -> str:
    """The messages of an exception and of the ones it was raised from (mi.render wraps
    the sampler's error in Dr.Jit's custom-operation error)."""
    texts = []
    while err is not None:
        texts.append(str(err))
        err = err.__cause__ or err.__context__
    return " | ".join(texts)


def image(scene, seed=5):
    with lowdisc.render_guard():
        return np.array(mi.render(scene, seed=seed), dtype=np.float64)


@pytest.mark.parametrize("kind", sequences.SAMPLER_NAMES)
def test_a_bound_sampler_renders_mitsubas_passes_as_one_pass(kind):
    """Four passes of 4 (samples_per_pass) give each pixel the same 16 samples as one
    pass: with a box filter the images agree up to the order of float sums."""
    one = image(cornell(kind, 16))
    scene = cornell(kind, 16, samples_per_pass=4)
    assert lowdisc.bind_film(scene) == 1
    four = image(scene)
    assert np.isfinite(four).all() and one.max() > 0
    assert np.abs(four - one).max() <= 1e-5 * one.max(), kind
    # and not by accident: a pass of other samples (another seed) differs
    assert np.abs(image(cornell(kind, 16), seed=6) - one).max() > 1e-3 * one.max()


@pytest.mark.parametrize("kind", ["sobol", "lattice"])
def test_an_unbound_sampler_refuses_mitsubas_passes(kind):
    scene = cornell(kind, 16, samples_per_pass=4)
    with pytest.raises(RuntimeError) as err:
        image(scene)
    assert "lowdisc.bind_film(scene)" in chain(err.value)


def test_a_pass_count_that_does_not_divide_spp_is_refused():
    scene = cornell("sobol", 12, samples_per_pass=8)   # Mitsuba itself refuses 12 / 8 ...
    lowdisc.bind_film(scene)
    with pytest.raises(RuntimeError) as err:
        image(scene)
    assert "multiple" in chain(err.value)
    # ... but not its own split of a huge wavefront (spp // k samples per pass, which k
    # need not divide): seeded as Mitsuba would, the sampler refuses
    sampler = scene.sensors()[0].sampler()
    with pytest.raises(RuntimeError, match="does not divide the sample count 12"):
        sampler.seed(0, 16 * 16 * 5)


def test_binding_leaves_other_samplers_alone_and_checks_its_argument():
    assert lowdisc.bind_film(cornell("independent", 4)) == 0
    sampler = cornell("sobol", 4).sensors()[0].sampler()
    with pytest.raises(TypeError, match="bind_film takes a Mitsuba film"):
        sampler.bind_film("film")
    sampler.bind_film(None)                                # unbinding is allowed
    with pytest.raises(TypeError, match="integrator must be a Mitsuba integrator"):
        sampler.bind_film(cornell("sobol", 4).sensors()[0].film(), "path")


# -- the adjoint integrators (ptracer): a pass covers the whole film ----------------

FILMS = {
    # a crop: path's passes cover the crop, ptracer's the whole 16x16 film
    "crop": {"width": 16, "height": 16, "crop_width": 8, "crop_height": 8,
             "crop_offset_x": 4, "crop_offset_y": 4, "rfilter": {"type": "box"}},
    # a sampled border: path's passes cover 16x12 pixels, ptracer's 12x8; 12x8 x 16 spp
    # is also 16x12 x 8: read as path's, it would look like two passes of 8
    "border": {"width": 12, "height": 8, "sample_border": True,
               "rfilter": {"type": "gaussian"}},
}


def ptracer_scene(kind: str, film: str, spp: int = 16, samples_per_pass=None, **props):
    scene = mi.cornell_box()
    scene["sensor"]["film"].update(FILMS[film])
    scene["sensor"]["sampler"] = {"type": kind, "sample_count": spp, **props}
    scene["integrator"] = {"type": "ptracer", "max_depth": 3}
    if samples_per_pass:
        scene["integrator"]["samples_per_pass"] = samples_per_pass
    return mi.load_dict(scene)


@pytest.mark.parametrize("film", sorted(FILMS))
@pytest.mark.parametrize("kind, props", [("sobol", {}), ("lattice", {}),
                                         ("lattice", {"scramble": "none"})])
def test_a_bound_sampler_renders_ptracer_as_an_unbound_one(kind, props, film):
    """ptracer's one pass is film.size() x spp samples: bound (by lowdisc.bind_film, which
    passes the scene's integrator) the sampler must read it as one pass, as unbound, not
    refuse it (crop) or take it for two passes of 8 and sample half of each point set
    (border)."""
    unbound = image(ptracer_scene(kind, film, **props))
    assert np.isfinite(unbound).all() and unbound.max() > 0
    tol = 1e-5 * unbound.max()      # ptracer splats atomically: sums in any order
    scene = ptracer_scene(kind, film, **props)
    assert lowdisc.bind_film(scene) == 1
    assert np.abs(image(scene) - unbound).max() <= tol, (kind, film)
    if film == "crop":
        # bound without the integrator (taken for a sampling one): no path reading fits
        # this wavefront, so the whole film's one pass is taken, not refused
        scene = ptracer_scene(kind, film, **props)
        scene.sensors()[0].sampler().bind_film(scene.sensors()[0].film())
        assert np.abs(image(scene) - unbound).max() <= tol, (kind, film)
    if props.get("scramble") != "none":   # and not by accident: other samples differ
        assert np.abs(image(ptracer_scene(kind, film, **props), seed=6) - unbound).max() \
            > 1e-3 * unbound.max()


def test_bind_with_the_integrator_that_renders():
    """The border film's ptracer pass (96 pixels x 16) is also two path passes (192 x 8):
    the bound integrator decides, so a scene of path rendered by ptracer is bound with
    ptracer, and a path multi-pass render bound with ptracer is refused, naming the fix."""
    tracer = mi.load_dict({"type": "ptracer", "max_depth": 3})
    want = image(ptracer_scene("sobol", "border"))
    scene = cornell_film("sobol", "border", 16)
    assert lowdisc.bind_film(scene, tracer) == 1
    with lowdisc.render_guard():
        got = np.array(mi.render(scene, integrator=tracer, seed=5), dtype=np.float64)
    assert np.abs(got - want).max() <= 1e-5 * want.max()
    # a sampler bound without an integrator is taken for a sampling one, as before the
    # argument existed: path's passes of 8 on this film render as one pass of 16
    one = image(cornell_film("sobol", "border", 16))
    scene = cornell_film("sobol", "border", 16, samples_per_pass=8)
    scene.sensors()[0].sampler().bind_film(scene.sensors()[0].film())
    assert np.abs(image(scene) - one).max() <= 1e-5 * one.max()
    scene = cornell_film("sobol", "border", 16, samples_per_pass=8)
    assert lowdisc.bind_film(scene, tracer) == 1
    with pytest.raises(RuntimeError) as err:
        image(scene)
    assert "bind again with it" in chain(err.value)


def cornell_film(kind: str, film: str, spp: int, samples_per_pass=None):
    """The Cornell box under path on one of FILMS."""
    scene = mi.cornell_box()
    scene["sensor"]["film"].update(FILMS[film])
    scene["sensor"]["sampler"] = {"type": kind, "sample_count": spp}
    scene["integrator"] = {"type": "path", "max_depth": 3}
    if samples_per_pass:
        scene["integrator"]["samples_per_pass"] = samples_per_pass
    return mi.load_dict(scene)


@pytest.mark.parametrize("film", sorted(FILMS))
def test_a_bound_sampler_renders_ptracers_passes_as_one_pass(film):
    """ptracer in four passes of 4 gives every lane group the same 16 samples as one pass:
    the splats add up to the same image up to float rounding; unbound it refuses."""
    one = image(ptracer_scene("sobol", film))
    scene = ptracer_scene("sobol", film, samples_per_pass=4)
    assert lowdisc.bind_film(scene) == 1
    four = image(scene)
    assert np.abs(four - one).max() <= 1e-5 * one.max(), film
    with pytest.raises(RuntimeError) as err:
        image(ptracer_scene("sobol", film, samples_per_pass=4))
    assert "lowdisc.bind_film(scene)" in chain(err.value)


def mitsuba_passes(pixels: int, spp: int, limit: int = 0xFFFFFFFF) -> int:
    """The pass count Mitsuba 3.9.1 chooses (src/render/integrator.cpp), where the
    per-pass count it derives divides spp."""
    per = spp
    if pixels * spp > limit:
        per = spp // -(-(pixels * spp) // limit)
    return spp // per


@pytest.mark.parametrize("pixels, spp", [(1920 * 1080, 4096), (1920 * 1080, 2048),
                                         (3840 * 2160, 1024), (4096 * 4096, 256),
                                         (512 * 512, 16384), (64, 64)])
def test_render_passes_splits_as_mitsuba_does(pixels, spp):
    k = render.plan_passes(pixels, spp, 1)
    assert spp % k == 0 and pixels * (spp // k) <= render.WAVEFRONT_LIMIT
    assert k == 1 or pixels * (spp // k) * 2 > render.WAVEFRONT_LIMIT or spp % (k - 1)
    if spp % mitsuba_passes(pixels, spp) == 0:
        assert k <= mitsuba_passes(pixels, spp)
    assert render.plan_passes(pixels, spp, 2 * k) >= 2 * k       # more when asked


def test_plan_passes_refuses_what_no_pass_count_fits():
    with pytest.raises(ValueError, match="more than one pass"):
        render.plan_passes(100, 4, 1, limit=99)
    with pytest.raises(ValueError, match="spp"):
        render.plan_passes(100, 0, 1)


def test_render_passes_splits_a_too_large_wavefront_by_itself(monkeypatch):
    use_variant(jit_variant("mono"))
    from lowdisc.mitsuba_plugins.scenes import load_scene
    try:
        scene = load_scene("zoneplate", sampler="sobol", spp=16, width=16, height=16)
        one = np.array(mi.render(scene, seed=2), dtype=np.float64)
        calls = []
        real = mi.render

        def counting(*args, **kwargs):
            calls.append(kwargs.get("spp"))
            return real(*args, **kwargs)
        monkeypatch.setattr(mi, "render", counting)
        monkeypatch.setattr(render, "WAVEFRONT_LIMIT", 16 * 16 * 4)   # 4 spp per pass
        split = render.render_passes(scene, 16, 1, seed=2)
        assert calls == [4, 4, 4, 4]
        assert np.abs(split - one).max() < 1e-5
    finally:
        use_variant(jit_variant("rgb"))
