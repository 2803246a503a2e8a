"""Render the light scenes with fixed seeds and save or compare the images, to show that a
change to ``lowdisc_direct`` leaves its results bit-identical.

    python light_render_digest.py save  before.npz   # on the code before the change
    python light_render_digest.py check before.npz   # after: max |diff| per render

The renders are the study's four light scenes (scenes/plane_*.xml, cornell_*.xml, loaded
as ``lowdisc.study.part_lights`` loads them: the Cornell boxes with the light hidden) under
both light-sampling strategies and two samplers, plus a Cornell box lit by a rectangle and
a triangle at once (the only scene where a lane selects between two shapes' maps), and
runs with several light and BSDF samples per camera sample. Exit status 1 if any image
differs at all.
"""

import sys

import numpy as np

from lowdisc import variants

SEED = 7
SIZE = 32
SPP = 16
SCENES = {"plane_large_triangle": "mono", "plane_tiny_triangle": "mono",
          "cornell_triangle": "rgb", "cornell_box": "rgb"}


def mixed_cornell(strategy, **integrator):
    """mi.cornell_box() with its rectangle light and a triangle-mesh light (as in
    tests/test_integrator.py), filtered by a box."""
    import mitsuba as mi
    from lowdisc.mitsuba_plugins.scenes import scene_path
    obj = scene_path("cornell_triangle").parent / "meshes" / "cornell_triangle_light.obj"
    d = mi.cornell_box()
    d["integrator"] = {"type": "lowdisc_direct", "light_sampling": strategy, **integrator}
    # a box filter, as the XML scenes have: mi.cornell_box()'s Gaussian splats a sample
    # into neighbouring pixels, whose atomic sums then depend on thread timing (renders of
    # the same code differed by 1e-7)
    d["sensor"]["film"].update(width=SIZE, height=SIZE, rfilter={"type": "box"})
    d["sensor"]["sampler"] = {"type": "sobol", "sample_count": SPP}
    d["triangle-light"] = {
        "type": "obj", "filename": str(obj),
        "to_world": mi.ScalarTransform4f().translate([0.35, -0.3, 0.1]).scale(0.6),
        "emitter": {"type": "area", "radiance": {"type": "rgb", "value": [4, 6, 9]}}}
    return mi.load_dict(d)


def renders():
    """(name, image) for every configuration, one variant at a time."""
    import mitsuba as mi
    import lowdisc
    from lowdisc.mitsuba_plugins.scenes import load_scene
    for colour in ("mono", "rgb"):
        variants.set_variant(f"llvm_ad_{colour}")
        lowdisc.register()
        for scene, need in SCENES.items():
            if need != colour:
                continue
            extra = {"hide_emitters": "true"} if scene.startswith("cornell") else {}
            for strategy in ("solid_angle", "area"):
                for sampler in ("independent", "sobol"):
                    sc = load_scene(scene, sampler=sampler, spp=SPP, width=SIZE, height=SIZE,
                                    light_sampling=strategy, **extra)
                    with lowdisc.render_guard():
                        img = np.array(mi.render(sc, seed=SEED))
                    yield f"{scene}/{strategy}/{sampler}", img
                    del sc
                    lowdisc.free_garbage()
        if colour == "rgb":
            for strategy in ("solid_angle", "area"):
                for counts in ({}, {"emitter_samples": 3, "bsdf_samples": 2},
                               {"emitter_samples": 2, "bsdf_samples": 0}):
                    sc = mixed_cornell(strategy, **counts)
                    with lowdisc.render_guard():
                        img = np.array(mi.render(sc, seed=SEED))
                    label = ",".join(f"{k}={v}" for k, v in counts.items()) or "default"
                    yield f"mixed_cornell/{strategy}/{label}", img
                    del sc
                    lowdisc.free_garbage()


def main(argv):
    mode, path = argv[1], argv[2]
    if mode == "save":
        images = dict(renders())
        np.savez(path, **images)
        print(f"saved {len(images)} renders to {path}")
        return 0
    if mode != "check":
        raise SystemExit(__doc__)
    before = dict(np.load(path))
    worst = 0.0
    seen = set()
    for name, img in renders():
        seen.add(name)
        ref = before[name]
        same = np.array_equal(ref, img)
        diff = float(np.max(np.abs(ref.astype(np.float64) - img))) if ref.shape == img.shape \
            else float("inf")
        worst = max(worst, diff)
        print(f"{name:50s} {'identical' if same else 'DIFFERS'}  max|diff| {diff:.3g}  "
              f"mean {img.mean():.6g}")
    missing = set(before) - seen
    if missing:
        print("not rendered:", sorted(missing))
    print(f"{len(seen)} renders, max |diff| {worst:.3g}")
    return 0 if worst == 0 and not missing else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv))
