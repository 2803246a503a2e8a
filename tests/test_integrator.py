"""lowdisc_direct: solid-angle light sampling inside Mitsuba, against exact references and
against Mitsuba's own direct integrator."""

import numpy as np
import pytest
from conftest import exception_messages, jit_variant, use_variant

mi = pytest.importorskip("mitsuba")


def load(scene, colour, **params):
    use_variant(jit_variant(colour))
    from lowdisc.mitsuba_plugins.scenes import load_scene
    return load_scene(scene, **params)


@pytest.mark.parametrize("scene", ["plane_large_triangle", "plane_tiny_triangle"])
@pytest.mark.parametrize("strategy", ["solid_angle", "area"])
def test_plane_renders_converge_to_lamberts_formula(scene, strategy):
    """Mean over 16 seeds of 64 spp renders against the exact pixel values. Per pixel the
    error over its standard error (from the spread over seeds: Student t with 15 degrees
    of freedom) stays below 7 (a false alarm over 256 pixels is below 0.2%); the image
    mean error is within 4 standard errors; no NaN. The floor of 1e-6 relative covers the
    float32 rounding of the tiny light's nearly constant image."""
    from lowdisc.mitsuba_plugins.scenes import plane_light_reference
    sc = load(scene, "mono", sampler="independent", spp=64, width=16, height=16,
              light_sampling=strategy)
    ref = plane_light_reference(sc)
    imgs = np.array([np.array(mi.render(sc, seed=s))[..., 0] for s in range(16)],
                    dtype=np.float64)
    assert np.isfinite(imgs).all()
    err = imgs.mean(axis=0) - ref
    se = np.maximum(imgs.std(axis=0, ddof=1) / 4.0, 1e-6 * ref)
    assert np.all(np.abs(err) < 7 * se)
    assert abs(err.mean()) < 4 * np.sqrt(np.mean(se ** 2) / err.size) + 1e-6 * ref.mean()


def test_solid_angle_sampling_beats_area_sampling_under_a_large_light():
    from lowdisc.mitsuba_plugins.scenes import plane_light_reference
    err = {}
    for strategy in ("area", "solid_angle"):
        sc = load("plane_large_triangle", "mono", sampler="independent", spp=64, width=24,
                  height=24, light_sampling=strategy)
        ref = plane_light_reference(sc)
        err[strategy] = np.sqrt(np.mean([(np.array(mi.render(sc, seed=s))[..., 0] - ref) ** 2
                                         for s in range(3)]))
    assert err["solid_angle"] < 0.7 * err["area"], err


def assert_same_mean_as_direct(make_scene, strategies=("solid_angle", "area"), mis=None):
    """Image means under each of ``strategies`` (solid-angle and area sampling) and
    Mitsuba's `direct` agree within 4 combined standard errors over seeds.
    ``make_scene(light_sampling)``; ``mis``: the heuristic (default: the integrator's)."""
    means = {}
    for name in strategies + ("direct",):
        sc = make_scene("area" if name == "direct" else name)
        extra = {"integrator": mi.load_dict({"type": "direct"})} if name == "direct" else {}
        if mis is not None and name != "direct":
            extra = {"integrator": mi.load_dict({"type": "lowdisc_direct", "mis": mis,
                                                 "light_sampling": name})}
        means[name] = np.array([np.mean(np.array(mi.render(sc, seed=s, **extra)))
                                for s in range(6)])
    base = means["direct"]
    for name in strategies:
        m = means[name]
        se = np.sqrt(base.var(ddof=1) / len(base) + m.var(ddof=1) / len(m))
        assert abs(m.mean() - base.mean()) < 4 * se + 1e-5, (name, m.mean(), base.mean(), se)


@pytest.mark.parametrize("scene", ["cornell_triangle", "cornell_box"])
def test_same_expected_image_as_mitsubas_direct_integrator(scene):
    assert_same_mean_as_direct(lambda strategy: load(
        scene, "rgb", sampler="independent", spp=64, width=24, height=24,
        light_sampling=strategy))


def mixed_lights_scene(strategy):
    """The Cornell box (a rectangle light) with a triangle light added."""
    use_variant(jit_variant("rgb"))
    import lowdisc
    from lowdisc.mitsuba_plugins.scenes import scene_path
    lowdisc.register()
    obj = scene_path("cornell_triangle").parent / "meshes" / "cornell_triangle_light.obj"

    def make(strategy):
        d = mi.cornell_box()
        d["integrator"] = {"type": "lowdisc_direct", "light_sampling": strategy}
        d["sensor"]["film"].update(width=24, height=24)
        d["sensor"]["sampler"] = {"type": "independent", "sample_count": 64}
        d["triangle-light"] = {
            "type": "obj", "filename": str(obj),
            "to_world": mi.ScalarTransform4f().translate([0.35, -0.3, 0.1]).scale(0.6),
            "emitter": {"type": "area", "radiance": {"type": "rgb", "value": [4, 6, 9]}}}
        return mi.load_dict(d)
    return make(strategy)


def test_mixed_triangle_and_rectangle_lights_match_mitsubas_direct():
    # a kernel traces only the maps of the kinds a scene has; with both, each lane must
    # take its own primitive's
    make = mixed_lights_scene
    from lowdisc.mitsuba_plugins.integrators import extract_light_primitives
    kinds = set(extract_light_primitives(make("area"))["kind"].tolist())
    assert kinds == {0, 1}
    assert_same_mean_as_direct(make)


def test_unsupported_emitter_is_a_clear_error():
    load("cornell_box", "rgb")
    scene = mi.load_dict({"type": "scene", "integrator": {"type": "lowdisc_direct"},
                          "sensor": {"type": "perspective",
                                     "film": {"type": "hdrfilm", "width": 4, "height": 4}},
                          "env": {"type": "constant"}, "s": {"type": "sphere"}})
    with pytest.raises(Exception) as info:
        mi.render(scene)
    chain = exception_messages(info.value)
    assert any("light_sampling='area'" in c for c in chain), chain


def test_bad_light_sampling_value():
    load("cornell_box", "rgb")
    with pytest.raises(Exception, match="light_sampling must be one of"):
        mi.load_dict({"type": "lowdisc_direct", "light_sampling": "both"})


def test_area_mode_weights_delta_lights_fully():
    """A point light can only be reached by light sampling: its MIS weight must be 1, so
    area mode matches Mitsuba's direct integrator on a point-lit plane (image means over
    4 seeds within 4 combined standard errors)."""
    load("cornell_box", "rgb")
    scene_dict = {"type": "scene",
                  "sensor": {"type": "perspective", "fov": 60,
                             "to_world": mi.ScalarTransform4f().look_at(
                                 origin=[0, 0, 3], target=[0, 0, 0], up=[0, 1, 0]),
                             "film": {"type": "hdrfilm", "width": 16, "height": 16},
                             "sampler": {"type": "independent", "sample_count": 64}},
                  "plane": {"type": "rectangle", "bsdf": {"type": "diffuse"}},
                  "light": {"type": "point", "position": [0.3, 0.2, 1.0],
                            "intensity": {"type": "spectrum", "value": 5.0}}}
    scene = mi.load_dict(scene_dict)
    ours = mi.load_dict({"type": "lowdisc_direct", "light_sampling": "area"})
    theirs = mi.load_dict({"type": "direct"})
    a = np.array([np.mean(np.array(mi.render(scene, integrator=ours, seed=s))) for s in range(4)])
    b = np.array([np.mean(np.array(mi.render(scene, integrator=theirs, seed=s))) for s in range(4)])
    se = np.sqrt(a.var(ddof=1) / 4 + b.var(ddof=1) / 4)
    assert abs(a.mean() - b.mean()) < 4 * se + 1e-3 * b.mean(), (a.mean(), b.mean())


def test_seed_change_reuses_the_kernel_in_light_scenes():
    """Renders that differ only in seed compile nothing new, also through lowdisc_direct
    (its light arrays are kept while the scene does not change) and unrandomised Sobol."""
    import drjit as dr
    for strategy, props in (("solid_angle", {}), ("solid_angle", {"scramble": "none"}),
                            ("area", {})):
        from lowdisc.mitsuba_plugins.scenes import load_scene
        load("plane_large_triangle", "mono")
        sc = load_scene("plane_large_triangle", sampler="sobol", spp=4, width=8, height=8,
                        light_sampling=strategy, sampler_props=props)
        mi.render(sc, seed=100)
        with dr.scoped_set_flag(dr.JitFlag.KernelHistory, True):
            dr.kernel_history()
            for s in range(3):
                dr.eval(mi.render(sc, seed=s))
            fresh = [k for k in dr.kernel_history([dr.KernelType.JIT]) if not k["cache_hit"]]
        assert not fresh, (strategy, props, len(fresh))


def test_solid_angle_sampling_is_refused_in_scalar_variants():
    """Scalar variants call sample() per sample, where the light table would be rebuilt
    every time: refused at load with the fix wherever light samples are drawn; area
    sampling, BSDF-only and emission-only load (test_integrator_scenes.py renders
    them)."""
    use_variant("scalar_rgb")
    with pytest.raises(Exception) as info:
        mi.load_dict({"type": "lowdisc_direct"})
    assert any("needs a JIT variant" in m and "light_sampling='area'" in m
               for m in exception_messages(info.value))
    mi.load_dict({"type": "lowdisc_direct", "light_sampling": "area"})
    mi.load_dict({"type": "lowdisc_direct", "emitter_samples": 0, "bsdf_samples": 0})
    mi.load_dict({"type": "lowdisc_direct", "emitter_samples": 0})


def test_projected_solid_angle_renders_converge_to_lamberts_formula():
    """light_sampling='projected_solid_angle' under the large triangle: mean over 32 seeds
    of 16 spp renders within the confidence bound of the exact pixel values (per pixel 7
    standard errors, the image mean 4), no NaN; and with light samples only
    (bsdf_samples=0) every pixel's error is far below solid-angle sampling's, the
    zero-variance property of PSA sampling for a diffuse receiver."""
    from lowdisc.mitsuba_plugins.scenes import plane_light_reference
    sc = load("plane_large_triangle", "mono", sampler="independent", spp=16, width=16,
              height=16, light_sampling="projected_solid_angle")
    ref = plane_light_reference(sc)
    seeds = 32     # not 8: see test_every_mis_heuristic_converges_to_lamberts_formula
    imgs = np.array([np.array(mi.render(sc, seed=s))[..., 0] for s in range(seeds)],
                    dtype=np.float64)
    assert np.isfinite(imgs).all()
    err = imgs.mean(axis=0) - ref
    se = np.maximum(imgs.std(axis=0, ddof=1) / np.sqrt(seeds), 1e-6 * ref)
    assert np.all(np.abs(err) < 7 * se)
    assert abs(err.mean()) < 4 * np.sqrt(np.mean(se ** 2) / err.size) + 1e-6 * ref.mean()
    # Sobol pixel positions, so that what is left is the light estimate's own error
    sc = load("plane_large_triangle", "mono", sampler="sobol", spp=16, width=16,
              height=16, light_sampling="projected_solid_angle")
    rmse = {}
    for strategy in ("solid_angle", "projected_solid_angle"):
        integrator = mi.load_dict({"type": "lowdisc_direct", "light_sampling": strategy,
                                   "bsdf_samples": 0})
        img = np.array(mi.render(sc, seed=1, integrator=integrator))[..., 0]
        rmse[strategy] = np.sqrt(np.mean((img - ref) ** 2))
    assert rmse["projected_solid_angle"] < 0.1 * rmse["solid_angle"], rmse


@pytest.mark.parametrize("scene", ["cornell_triangle", "cornell_box", "mixed"])
def test_projected_solid_angle_matches_mitsubas_direct(scene):
    """PSA sampling (receivers facing lights at every angle, walls whose horizon the
    lights cross, a triangle and a rectangle light in one scene) has the expected image
    of Mitsuba's direct."""
    if scene == "mixed":
        make = mixed_lights_scene
    else:
        def make(strategy):
            return load(scene, "rgb", sampler="independent", spp=64, width=24, height=24,
                        light_sampling=strategy)
    assert_same_mean_as_direct(make, ("projected_solid_angle",))


def test_bad_light_sampling_value_lists_the_allowed_values():
    use_variant(jit_variant("rgb"))
    from lowdisc.mitsuba_plugins import register
    register()
    with pytest.raises(Exception) as info:
        mi.load_dict({"type": "lowdisc_direct", "light_sampling": "psa"})
    text = " ".join(exception_messages(info.value))
    for allowed in ("'solid_angle'", "'projected_solid_angle'", "'area'"):
        assert allowed in text, text


MIS = ("power", "balance", "max")


@pytest.mark.parametrize("mis", MIS)
@pytest.mark.parametrize("strategy", ["solid_angle", "projected_solid_angle"])
def test_every_mis_heuristic_converges_to_lamberts_formula(strategy, mis):
    """Each heuristic's weights sum to 1: under the large triangle the mean over 32 seeds
    of 16 spp renders is within the confidence bound of the exact pixel values (per pixel 7
    standard errors, the image mean 4), no NaN. (32 seeds, not 8: a standard error
    estimated from 8 values has Student's t tails with 7 degrees of freedom, under which
    one of 256 pixels passes 7 of them about 5% of the time without any bias; seen when
    the light's sample order changed.)"""
    from lowdisc.mitsuba_plugins.scenes import plane_light_reference
    sc = load("plane_large_triangle", "mono", sampler="independent", spp=16, width=16,
              height=16, light_sampling=strategy)
    ref = plane_light_reference(sc)
    integrator = mi.load_dict({"type": "lowdisc_direct", "light_sampling": strategy,
                               "mis": mis})
    seeds = 32
    imgs = np.array([np.array(mi.render(sc, seed=s, integrator=integrator))[..., 0]
                     for s in range(seeds)], dtype=np.float64)
    assert np.isfinite(imgs).all()
    err = imgs.mean(axis=0) - ref
    se = np.maximum(imgs.std(axis=0, ddof=1) / np.sqrt(seeds), 1e-6 * ref)
    assert np.all(np.abs(err) < 7 * se), (strategy, mis, np.max(np.abs(err) / se))
    assert abs(err.mean()) < 4 * np.sqrt(np.mean(se ** 2) / err.size) + 1e-6 * ref.mean()


@pytest.mark.parametrize("mis", MIS)
@pytest.mark.parametrize("scene", ["cornell_triangle", "cornell_box"])
def test_every_mis_heuristic_matches_mitsubas_direct(scene, mis):
    """Every heuristic, with solid-angle, projected-solid-angle and area sampling, has the
    expected image of Mitsuba's direct (receivers of every orientation, walls whose horizon
    the light crosses, BSDF-only directions)."""
    assert_same_mean_as_direct(
        lambda strategy: load(scene, "rgb", sampler="independent", spp=64, width=24,
                              height=24, light_sampling=strategy),
        ("solid_angle", "projected_solid_angle", "area"), mis=mis)


def test_max_heuristic_keeps_psa_zero_variance():
    """PSA sampling with the maximum heuristic under the large triangle (an unoccluded
    diffuse receiver): every light sample is the exact irradiance and BSDF samples get
    weight 0, so a pixel's value across seeds varies only by its Sobol pixel positions
    (below 2% relative in every pixel at 16 spp); with the power heuristic the BSDF
    samples' hit-or-miss noise stays in, and the same bound fails."""
    sc = load("plane_large_triangle", "mono", sampler="sobol", spp=16, width=16,
              height=16, light_sampling="projected_solid_angle")
    spread = {}
    for mis in ("max", "power"):
        integrator = mi.load_dict({"type": "lowdisc_direct",
                                   "light_sampling": "projected_solid_angle", "mis": mis})
        imgs = np.array([np.array(mi.render(sc, seed=s, integrator=integrator))[..., 0]
                         for s in range(1, 5)], dtype=np.float64)
        assert np.isfinite(imgs).all()
        spread[mis] = float(np.max(imgs.std(axis=0, ddof=1) / imgs.mean(axis=0)))
    assert spread["max"] < 0.02 < spread["power"], spread


def test_mis_defaults_and_bad_values():
    """max is the default with projected_solid_angle, power otherwise; a bad value is one
    error naming the parameter and the allowed values."""
    use_variant(jit_variant("rgb"))
    from lowdisc.mitsuba_plugins import register
    register()
    for strategy, expected in (("projected_solid_angle", "max"), ("solid_angle", "power"),
                               ("area", "power")):
        text = str(mi.load_dict({"type": "lowdisc_direct", "light_sampling": strategy}))
        assert f"mis={expected!r}" in text, text
    for bad in ("Max", "cutoff", 1):
        with pytest.raises(Exception) as info:
            mi.load_dict({"type": "lowdisc_direct", "mis": bad})
        text = " ".join(exception_messages(info.value))
        assert "mis must be one of" in text, text
        for allowed in MIS:
            assert repr(allowed) in text, text


def test_textured_emitter_error_names_every_shape_strategy():
    """Both shape strategies need uniform radiance; the error names both, and the fix."""
    use_variant(jit_variant("rgb"))
    from lowdisc.mitsuba_plugins import register
    register()
    for strategy in ("solid_angle", "projected_solid_angle"):
        scene = mi.load_dict({
            "type": "scene",
            "integrator": {"type": "lowdisc_direct", "light_sampling": strategy},
            "sensor": {"type": "perspective",
                       "film": {"type": "hdrfilm", "width": 4, "height": 4}},
            "light": {"type": "rectangle", "emitter": {
                "type": "area", "radiance": {"type": "checkerboard"}}}})
        with pytest.raises(Exception) as info:
            mi.render(scene)
        text = " ".join(exception_messages(info.value))
        assert "'solid_angle' and 'projected_solid_angle' need a uniform" in text, text
        assert "light_sampling='area'" in text, text
