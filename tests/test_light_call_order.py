"""The order in which ``lowdisc_direct`` draws its samples: the camera's pixel pair, then
the light sample's 2D pair, whatever the light sampling. In sobol's default 4d layout
pairs 0 and 1 form block 0, so the light sample is stratified jointly with the pixel
position (docs/design.md, "Sobol's layout"); solid angle and projected solid angle drew
the primitive choice first until 2026-12-22, which gave block 0's second slot to a 1D
choice (measured: 0.83-0.88x the error on the Cornell boxes since, docs/results.md). The
pinhole mono scene here is that case; a thin lens or a wavelength would take pair 1.

Recorded in llvm, where each call draws one dimension (pair) for the whole wavefront, by
wrapping the sampler class's next_1d and next_2d."""

import pytest
from conftest import use_variant

mi = pytest.importorskip("mitsuba")


@pytest.mark.parametrize("light_sampling, calls", [
    ("area", "2" "2" "12"),                     # pixel; light; BSDF lobe, direction
    ("solid_angle", "2" "21" "12"),             # pixel; light direction, choice; BSDF
    ("projected_solid_angle", "2" "21" "12")])
def test_the_light_pair_follows_the_pixel_pair(monkeypatch, light_sampling, calls):
    use_variant("llvm_ad_mono")
    from lowdisc.mitsuba_plugins.scenes import load_scene
    scene = load_scene("plane_large_triangle", sampler="sobol", spp=4, width=4, height=4,
                       integrator_props={"light_sampling": light_sampling})
    cls = type(scene.sensors()[0].sampler())
    log = []
    for name, code in (("next_1d", "1"), ("next_2d", "2")):
        original = getattr(cls, name)

        def logged(self, *args, _original=original, _code=code, **kwargs):
            log.append(_code)
            return _original(self, *args, **kwargs)
        monkeypatch.setattr(cls, name, logged)
    image = mi.render(scene, seed=0)
    assert "".join(log) == calls, ("".join(log), light_sampling)
    assert float(mi.TensorXf(image).numpy().mean()) > 0
