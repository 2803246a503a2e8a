"""The 3D part of the study: light sampling driven by each sampler (paper, section 5.1).

Jobs render the light scenes (``scenes/plane_large_triangle.xml``,
``plane_tiny_triangle.xml``, ``cornell_triangle.xml``, ``cornell_box.xml``) with the
``lowdisc_direct`` integrator under each sampler and each light-sampling strategy (area,
solid angle), scored against exact references for the planes (Lambert's formula) and a
high-count render for the Cornell boxes. Two measurements need no scene: the paper's
Figs. 7-11 (the directions each sampler gives over one spherical triangle) and the time
that sample generation plus Arvo's map takes per sampler.
"""

from __future__ import annotations

import functools
from pathlib import Path

import numpy as np

from .. import images
from .specs import SamplerSpec

LIGHT_SCENES = {            # scene -> colour mode it needs, reference kind
    "plane_large_triangle": ("mono", "exact"),
    "plane_tiny_triangle": ("mono", "exact"),
    "cornell_triangle": ("rgb", "render"),
    "cornell_box": ("rgb", "render"),
}
STRATEGIES = ("area", "solid_angle")
REFERENCE_SPP = 4096
REFERENCE_SEED = 4242

# The spherical triangle of Figs. 7-11 (vertices relative to the shading point): one of
# moderate size (about 0.5 sr), seen obliquely, as in the paper's figures.
FIGURE_TRIANGLE = np.array([[0.2, -0.3, 1.0], [1.0, 0.1, 0.9], [0.1, 0.8, 1.1]])


def load_light_scene(scene: str, spec: SamplerSpec, spp: int, size: int, strategy: str):
    from ..mitsuba.scenes import load_scene
    extra = {"hide_emitters": "true"} if scene.startswith("cornell") else {}
    return load_scene(scene, sampler=spec.type, spp=spp, sampler_props=spec.props_dict,
                      width=size, height=size, light_sampling=strategy, **extra)


@functools.lru_cache(maxsize=8)
def _exact_reference(scene: str, size: int) -> np.ndarray:
    """Lambert's formula per pixel, computed once per (scene, size) and process."""
    from ..mitsuba.scenes import plane_light_reference
    from .specs import spec
    ref = plane_light_reference(load_light_scene(scene, spec("independent"), 1, size, "area"))
    ref.setflags(write=False)
    return ref


def reference(scene: str, size: int, out_dir: Path,
              spp: int = REFERENCE_SPP) -> tuple[np.ndarray, str]:
    """(reference image, description): exact for the planes, else a cached render."""
    from .specs import spec
    kind = LIGHT_SCENES[scene][1]
    if kind == "exact":
        return _exact_reference(scene, size), "exact (Lambert's formula)"
    import mitsuba as mi
    # keyed by the variant too: a reference rendered in another variant (double, spectral)
    # is another image
    path = (Path(out_dir) / "references" /
            f"{scene}-{size}-{mi.variant()}-hidden-independent{spp}.exr")
    from .rendering import cached_reference, timed_render

    def render():
        loaded = load_light_scene(scene, spec("independent"), spp, size, "area")
        return timed_render(loaded, REFERENCE_SEED)[0]
    return (cached_reference(path, render),
            f"independent, {spp} spp, area sampling (light itself hidden)")


def render_job(scene: str, spec: SamplerSpec, spp: int, strategy: str, *, seeds,
               repeats: int, size: int, variant: str, out_dir: Path,
               reference_spp: int = REFERENCE_SPP) -> list[dict]:
    from .rendering import render_and_score
    ref, ref_kind = reference(scene, size, out_dir, reference_spp)
    rows = render_and_score(lambda: load_light_scene(scene, spec, spp, size, strategy),
                            {"rmse": ref}, seeds=seeds, repeats=repeats, out_dir=out_dir,
                            name=f"{scene}-{size}-{variant}-{strategy}-{spec.label}-{spp}spp")
    for row in rows:
        row.update({"part": "lights", "scene": scene, "light_sampling": strategy,
                    "sampler": spec.label, "type": spec.type, "scramble": spec.scramble,
                    "group": spec.group, "spp": int(spp), "variant": variant,
                    "width": size, "height": size, "reference": ref_kind,
                    "reference_rms": float(np.sqrt(np.mean(ref ** 2)))})
    return rows


def figure_points(name: str, n: int, scramble: str = "none", seed: int = 0) -> np.ndarray:
    """Directions (n, 3) of Arvo's map fed with the first n points of sequence ``name``."""
    from .. import sequences
    from ..sampling import sample_spherical_triangle
    u = sequences.points(name, n, 2, scramble=scramble, seed=seed)
    a, b, c = FIGURE_TRIANGLE
    directions, _ = sample_spherical_triangle(a, b, c, u)
    return directions


def figures_job(*, counts=(256, 1024), variant: str, out_dir: Path) -> list[dict]:
    """The paper's Figs. 7-11: one figure per sequence, same view, for each count."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from .. import sequences
    from ..sampling import invert_spherical_triangle
    from ..metrics import discrepancy
    rows = []
    a, b, c = FIGURE_TRIANGLE
    # A view along the triangle's centroid direction: project onto the tangent plane.
    centre = (a / np.linalg.norm(a) + b / np.linalg.norm(b) + c / np.linalg.norm(c))
    centre /= np.linalg.norm(centre)
    e1 = np.cross(centre, [0.0, 0.0, 1.0] if abs(centre[2]) < 0.9 else [1.0, 0.0, 0.0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(centre, e1)
    t = np.linspace(0, 1, 200)[:, None]
    edges = []
    for p, q in ((a, b), (b, c), (c, a)):
        arc = p / np.linalg.norm(p) * (1 - t) + q / np.linalg.norm(q) * t
        edges.append(arc / np.linalg.norm(arc, axis=1, keepdims=True))
    for name in sequences.NAMES:
        fig, axes = plt.subplots(1, len(counts), figsize=(4.2 * len(counts), 4.2))
        for ax, n in zip(np.atleast_1d(axes), counts):
            d = figure_points(name, n)
            ax.scatter(d @ e1, d @ e2, s=2 if n > 300 else 5, c="k")
            for arc in edges:
                ax.plot(arc @ e1, arc @ e2, "r-", lw=0.8)
            ax.set_aspect("equal")
            ax.set_xticks([]), ax.set_yticks([])
            ax.set_title(f"{name}, N = {n}", fontsize=10)
            u = np.clip(invert_spherical_triangle(a, b, c, d), 0.0, np.nextafter(1.0, 0.0))
            rows.append({"part": "sphere_points", "sampler": name, "n": int(n),
                         "variant": variant,
                         "star_discrepancy_u": discrepancy.star_discrepancy(u),
                         "coincident_pairs": int(n - len(np.unique(np.round(d, 12), axis=0))),
                         "figure": f"plots/sphere-{name}.png"})
        fig.suptitle("Arvo's map of the first N points (the paper's Figs. 7-11)", fontsize=10)
        fig.tight_layout()
        path = Path(out_dir) / "plots" / f"sphere-{name}.png"
        images.save_figure(fig, path, dpi=100)
        plt.close(fig)
    return rows


def generation_timing_job(spec: SamplerSpec, *, lanes: int, spp: int, repeats: int,
                          variant: str) -> list[dict]:
    """Seconds to generate ``lanes`` samples with the sampler and map them through Arvo's
    map in a Dr.Jit kernel (no rendering): the cost the paper's section 5.1 compares."""
    import mitsuba as mi
    from .. import timing
    from ..mitsuba import register
    from ..sampling import sample_spherical_triangle
    register()
    sampler = mi.load_dict(spec.sampler_dict(spp))
    n = sampler.sample_count()
    a, b, c = (mi.Vector3f(*(float(x) for x in v)) for v in FIGURE_TRIANGLE)

    def trace():
        # Traced untimed (trace_timed=False), so that the time is the one kernel that
        # generates the samples, maps them and writes the directions and pdfs. What this
        # returns must stay unevaluated: a reduction such as dr.sum would run its kernel
        # here, untimed.
        sampler.set_samples_per_wavefront(n)
        sampler.seed(0, lanes - lanes % n)
        return sample_spherical_triangle(a, b, c, sampler.next_2d())

    series = timing.repeat(trace, repeats,
                           timer=functools.partial(timing.time_kernel, trace_timed=False))
    return [{"part": "generation", "sampler": spec.label, "type": spec.type,
             "scramble": spec.scramble, "group": spec.group, "lanes": int(lanes),
             "spp": int(spp), "spp_rendered": int(n), "variant": variant,
             "time_median_s": series.median, "time_repeats": series.repeats}]
