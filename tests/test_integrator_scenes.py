"""``lowdisc_direct`` on scenes a Mitsuba user renders beyond the study's: scalar variants,
spectral radiances, lights whose winding disagrees with their normals, scenes without
emitters or with emitters only BSDF samples reach, and the sheared rectangle's message.
Each estimate is compared with Mitsuba's own ``direct`` integrator: image means over
seeds within 4 combined standard errors."""

import numpy as np
import pytest
from conftest import exception_messages, jit_variant, use_variant

mi = pytest.importorskip("mitsuba")


def small_scene(integrator, light=None, extra=None, spp=16, size=12):
    """A diffuse floor (2 x 2, at z = 0) seen from above at an angle, with ``light``;
    part of the image sees no surface at all."""
    import lowdisc
    lowdisc.register()
    d = {"type": "scene", "integrator": integrator,
         "sensor": {"type": "perspective", "fov": 60,
                    "to_world": mi.ScalarTransform4f().look_at(
                        origin=[0, -2.5, 1.2], target=[0, 0, 0.3], up=[0, 0, 1]),
                    "film": {"type": "hdrfilm", "width": size, "height": size,
                             "rfilter": {"type": "box"}},
                    "sampler": {"type": "independent", "sample_count": spp}},
         "floor": {"type": "rectangle", "to_world": mi.ScalarTransform4f().scale(2),
                   "bsdf": {"type": "diffuse"}}}
    if light is not None:
        d["light"] = light
    d.update(extra or {})
    return mi.load_dict(d)


def image_means(scene, seeds):
    return np.array([np.mean(np.array(mi.render(scene, seed=s), dtype=np.float64))
                     for s in range(seeds)])


def assert_matches_direct(light, props, seeds=8, extra=None, direct=None, **scene_args):
    """lowdisc_direct with ``props`` has Mitsuba direct's image mean (``direct``: its
    properties, or another integrator's), no NaN; returns both means."""
    ours = image_means(small_scene({"type": "lowdisc_direct", **props}, light, extra,
                                   **scene_args), seeds)
    theirs = image_means(small_scene({"type": "direct", **(direct or {})}, light, extra,
                                     **scene_args), seeds)
    assert np.isfinite(ours).all()
    se = np.sqrt(ours.var(ddof=1) / seeds + theirs.var(ddof=1) / seeds)
    assert abs(ours.mean() - theirs.mean()) <= 4 * se + 1e-6 * abs(theirs.mean()), \
        (props, ours.mean(), theirs.mean(), se)
    return ours.mean(), theirs.mean()


def rect_light(to_world=None, radiance=3.0):
    """A 1 x 1 rectangle 1 up, facing down at the floor unless ``to_world`` says else."""
    t = to_world or (mi.ScalarTransform4f().translate([0, 0, 1]).scale(0.5)
                     @ mi.ScalarTransform4f().rotate([1, 0, 0], 180))
    return {"type": "rectangle", "to_world": t,
            "emitter": {"type": "area", "radiance": radiance}}


SHAPE_MODES = ("solid_angle", "projected_solid_angle")


@pytest.mark.parametrize("variant", ["scalar_rgb", "scalar_spectral"])
def test_scalar_variants_render_with_area_sampling(variant):
    """Scalar variants render light_sampling='area' (the fix the solid-angle refusal
    names) and BSDF-only or emission-only renders of any mode: camera rays that miss
    and hits without an emitter included (Mitsuba gives None for their emitter)."""
    use_variant(variant)
    up = mi.ScalarTransform4f().translate([0, 0, 1]).scale(0.5)    # seen by the camera
    for props, direct, light in (
            ({"light_sampling": "area"}, {}, rect_light()),
            ({"emitter_samples": 0}, {"emitter_samples": 0}, rect_light()),
            # (direct refuses 0 and 0: path at depth 1 is the emission seen directly)
            ({"emitter_samples": 0, "bsdf_samples": 0},
             {"type": "path", "max_depth": 1}, rect_light(up))):
        ours, theirs = assert_matches_direct(light, props, seeds=4, direct=direct,
                                             spp=4, size=8)
        assert theirs > 0


@pytest.mark.parametrize("radiance", [3.0, {"type": "rgb", "value": [1, 2, 3]},
                                      {"type": "d65"},
                                      {"type": "blackbody", "temperature": 4000},
                                      {"type": "regular", "wavelength_min": 400,
                                       "wavelength_max": 700, "values": "1, 3"},
                                      {"type": "uniform", "value": 2.0}],
                         ids=["float", "rgb", "d65", "blackbody", "regular", "uniform"])
def test_spectral_variants_take_every_uniform_radiance(radiance):
    """In a spectral variant a float or rgb radiance is a scaled D65 spectrum, and d65,
    regular and blackbody spectra have parameters of their own: all are uniform over
    the light, so both shape modes take them and match Mitsuba's direct."""
    use_variant(jit_variant("spectral"))
    for mode in SHAPE_MODES:
        assert_matches_direct(rect_light(radiance=radiance), {"light_sampling": mode})


@pytest.mark.parametrize("colour", ["rgb", "spectral"])
@pytest.mark.parametrize("radiance", [{"type": "checkerboard"},
                                      {"type": "mesh_attribute", "name": "vertex_color"}],
                         ids=["checkerboard", "mesh_attribute"])
def test_textured_radiance_is_still_refused(colour, radiance):
    """A radiance that varies over the light is refused by name in every variant (a
    mesh_attribute texture is not flagged SpatiallyVarying by Mitsuba 3.9.1)."""
    use_variant(jit_variant(colour))
    light = {"type": "rectangle", "emitter": {"type": "area", "radiance": radiance}}
    with pytest.raises(Exception) as info:
        mi.render(small_scene({"type": "lowdisc_direct"}, light))
    text = " ".join(exception_messages(info.value))
    assert "need a uniform" in text and "light_sampling='area'" in text, text


def ply_light(tmp_path, winding_up: bool, normals_up: bool, **props):
    """A 1 x 1 square at z = 1 written as a PLY file whose faces wind towards +z or -z
    and whose vertex normals point up or down (an exported mesh may disagree)."""
    use_variant(jit_variant("rgb"))
    mesh = mi.Mesh("square", 4, 2, has_vertex_normals=True)
    params = mi.traverse(mesh)
    params["vertex_positions"] = mi.Float(np.array(
        [[-.5, -.5, 1], [.5, -.5, 1], [.5, .5, 1], [-.5, .5, 1]], dtype=np.float32).ravel())
    faces = [[0, 1, 2], [0, 2, 3]] if winding_up else [[0, 2, 1], [0, 3, 2]]
    params["faces"] = mi.UInt32(np.array(faces, dtype=np.uint32).ravel())
    params["vertex_normals"] = mi.Float(
        np.tile([0, 0, 1 if normals_up else -1], 4).astype(np.float32))
    params.update()
    path = tmp_path / f"square-{int(winding_up)}{int(normals_up)}.ply"
    mesh.write_ply(str(path))
    return {"type": "ply", "filename": str(path), **props,
            "emitter": {"type": "area", "radiance": 3.0}}


@pytest.mark.parametrize("mode", SHAPE_MODES)
def test_lights_shine_where_their_shading_normal_faces(tmp_path, mode):
    """Mitsuba's area emitter lights the side its shading normal faces: the vertex
    normals where a mesh has them, whatever the winding (then flip_normals, or the face
    normal with face_normals=true). A mirrored rectangle's winding faces away from its
    normal too. Solid-angle and PSA light samples follow Mitsuba in each case: the
    floor below is lit exactly when the light faces down (they had lit it from the
    winding's side)."""
    cases = [
        (ply_light(tmp_path, winding_up=False, normals_up=True), False),
        (ply_light(tmp_path, winding_up=True, normals_up=False), True),
        (ply_light(tmp_path, winding_up=False, normals_up=True, flip_normals=True), True),
        (ply_light(tmp_path, winding_up=False, normals_up=True, face_normals=True), True),
        (rect_light(mi.ScalarTransform4f().translate([0, 0, 1]).scale([-0.5, 0.5, 1])),
         False),
    ]
    unlit = None
    for light, lights_floor in cases:
        ours, _ = assert_matches_direct(light, {"light_sampling": mode})
        if not lights_floor:
            unlit = ours if unlit is None else unlit
            assert abs(ours - unlit) < 1e-3 * unlit     # only the light itself is seen
        else:
            assert ours > 1.5 * unlit, (light, ours, unlit)


@pytest.mark.parametrize("mode", SHAPE_MODES + ("area",))
def test_scene_without_emitters_renders_black(mode):
    """As Mitsuba's direct: a scene without emitters is black, not an error."""
    use_variant(jit_variant("rgb"))
    img = np.array(mi.render(small_scene({"type": "lowdisc_direct", "light_sampling": mode})))
    assert np.isfinite(img).all() and not img.any()


@pytest.mark.parametrize("mode", SHAPE_MODES)
def test_bsdf_samples_alone_take_any_emitter(mode):
    """emitter_samples=0 draws no light sample, so the shape modes need no light records
    and render what BSDF samples reach, an environment included, as direct does."""
    use_variant(jit_variant("rgb"))
    env = {"env": {"type": "constant", "radiance": 0.5}}
    ours, theirs = assert_matches_direct(rect_light(), {"light_sampling": mode,
                                                        "emitter_samples": 0},
                                         extra=env, direct={"emitter_samples": 0})
    assert theirs > 0
    with pytest.raises(Exception) as info:     # with light samples: refused, by name
        mi.render(small_scene({"type": "lowdisc_direct", "light_sampling": mode},
                              rect_light(), env))
    assert any("light_sampling='area'" in m for m in exception_messages(info.value))


def test_sheared_rectangle_error_names_the_shape_and_the_fix():
    use_variant(jit_variant("rgb"))
    shear = mi.ScalarTransform4f([[1, 0.5, 0, 0], [0, 1, 0, 0], [0, 0, 1, 1], [0, 0, 0, 1]])
    light = {"type": "rectangle", "id": "slanted", "to_world": shear,
             "emitter": {"type": "area", "radiance": 1.0}}
    for mode in SHAPE_MODES:
        with pytest.raises(Exception) as info:
            mi.render(small_scene({"type": "lowdisc_direct", "light_sampling": mode}, light))
        text = " ".join(exception_messages(info.value))
        assert "'slanted'" in text and "sheared" in text and "light_sampling='area'" in text, \
            text


@pytest.mark.parametrize("mode", SHAPE_MODES)
def test_vertex_normals_that_turn_across_a_light_are_interpolated(tmp_path, mode):
    """A square light whose vertex normals face down along one edge and up along the
    other: Mitsuba's shading normal turns across it, so only part of it lights the
    floor. Light samples alone (the interpolated normal at each sampled point) match
    Mitsuba's BSDF samples alone (its own shading normal at each hit); with the face
    normal alone they would light the floor from the whole square or from none of it."""
    use_variant(jit_variant("rgb"))
    mesh = mi.Mesh("turning", 4, 2, has_vertex_normals=True)
    params = mi.traverse(mesh)
    params["vertex_positions"] = mi.Float(np.array(
        [[-.5, -.5, 1], [.5, -.5, 1], [.5, .5, 1], [-.5, .5, 1]], dtype=np.float32).ravel())
    params["faces"] = mi.UInt32(np.array([[0, 2, 1], [0, 3, 2]], dtype=np.uint32).ravel())
    # down at y = -0.5, tilted up at y = +0.5: the sign changes part-way across
    down, up = [0, 0, -1], [0, 0.6, 0.8]
    params["vertex_normals"] = mi.Float(np.array([down, down, up, up],
                                                 dtype=np.float32).ravel())
    params.update()
    path = tmp_path / "turning.ply"
    mesh.write_ply(str(path))
    light = {"type": "ply", "filename": str(path), "face_normals": False,
             "emitter": {"type": "area", "radiance": 3.0}}
    ours, theirs = assert_matches_direct(
        light, {"light_sampling": mode, "bsdf_samples": 0}, seeds=12,
        direct={"emitter_samples": 0, "bsdf_samples": 4})
    whole = image_means(small_scene({"type": "direct"}, rect_light()), 4).mean()
    unlit = image_means(small_scene({"type": "direct"}, rect_light(
        mi.ScalarTransform4f().translate([0, 0, 1]).scale(0.5))), 4).mean()
    assert unlit * 1.05 < theirs < whole * 0.95, (unlit, theirs, whole)
