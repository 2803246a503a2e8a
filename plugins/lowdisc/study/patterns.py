"""The 2D part of the study: the paper's two patterns rendered under every sampler.

One job renders one (pattern, sampler, spp) at one image size: a warm-up render (it traces
the Python plugins and compiles the kernel, or loads it from Dr.Jit's cache), then one timed
render per seed, and more timed renders with throw-away seeds until ``repeats`` timings
exist. Each seed's image is written as EXR and scored against the exact pixel averages
(each pattern's ``reference`` in ``lowdisc.patterns``) and against the paper's protocol, a jittered (``stratified``)
render at 256 spp.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .. import patterns
from .specs import SamplerSpec

PAPER_REFERENCE_SPP = 256
PAPER_REFERENCE_SEED = 977


def exact_reference(pattern: str, size: int) -> np.ndarray:
    return patterns.get(pattern).reference(size, size)


def load_pattern_scene(pattern: str, spec: SamplerSpec, spp: int, size: int):
    return patterns.get(pattern).load(spec.type, spp, size, spec.props_dict)


def paper_reference(pattern: str, size: int, out_dir: Path) -> np.ndarray:
    """The paper's reference: jittered sampling at 256 spp (cached as EXR in out_dir)."""
    import mitsuba as mi
    path = (Path(out_dir) / "references" /
            f"{pattern}-{size}-{mi.variant()}-stratified{PAPER_REFERENCE_SPP}.exr")
    from .specs import spec
    from .rendering import cached_reference, timed_render

    def render():
        scene = load_pattern_scene(pattern, spec("stratified"), PAPER_REFERENCE_SPP, size)
        return timed_render(scene, PAPER_REFERENCE_SEED)[0]
    return cached_reference(path, render)


def render_job(pattern: str, spec: SamplerSpec, spp: int, *, seeds, repeats: int, size: int,
               variant: str, out_dir: Path) -> list[dict]:
    """Render and score one (pattern, sampler, spp); one row per seed."""
    from .rendering import render_and_score
    out_dir = Path(out_dir)
    references = {"rmse_exact": exact_reference(pattern, size),
                  "rmse_paper_reference": paper_reference(pattern, size, out_dir)}
    rows = render_and_score(
        lambda: load_pattern_scene(pattern, spec, spp, size), references, seeds=seeds,
        repeats=repeats, out_dir=out_dir,
        name=f"{pattern}-{size}-{variant}-{spec.label}-{spp}spp")
    for row in rows:
        row.update({"part": "patterns", "pattern": pattern, "sampler": spec.label,
                    "type": spec.type, "scramble": spec.scramble, "group": spec.group,
                    "paper_name": spec.paper_name, "spp": int(spp), "variant": variant,
                    "width": size, "height": size})
    return rows


def pixel_point_sets(spec: SamplerSpec, spp: int, pixels: int, seed: int = 0) -> np.ndarray:
    """The first-pair samples of ``pixels`` pixels, shape (pixels, spp_rendered, 2), read
    from the sampler exactly as the render loop lays out its wavefront."""
    import mitsuba as mi
    from ..mitsuba import register
    register()
    sampler = mi.load_dict(spec.sampler_dict(spp))
    n = sampler.sample_count()
    sampler.set_samples_per_wavefront(n)
    sampler.seed(seed, pixels * n)
    p = sampler.next_2d()
    return np.stack([np.array(p.x), np.array(p.y)], axis=-1).reshape(pixels, n, 2)


def pointset_job(spec: SamplerSpec, spp: int, *, pixels: int, variant: str) -> list[dict]:
    """Discrepancy of the per-pixel point sets: exact D*, L2-star, the paper's estimator."""
    from ..metrics import discrepancy
    sets = pixel_point_sets(spec, spp, pixels).astype(np.float64)
    star = [discrepancy.star_discrepancy(s) for s in sets]
    l2 = [discrepancy.l2_star_discrepancy(s) for s in sets]
    paper = [discrepancy.paper_discrepancy(s, draws=65536, seed=i) for i, s in enumerate(sets)]
    return [{
        "part": "pointsets", "sampler": spec.label, "type": spec.type,
        "scramble": spec.scramble, "group": spec.group, "paper_name": spec.paper_name,
        "spp": int(spp), "spp_rendered": int(sets.shape[1]), "pixels": int(pixels),
        "variant": variant, "star_discrepancy": float(np.mean(star)),
        "star_discrepancy_sd": float(np.std(star)), "l2_star_discrepancy": float(np.mean(l2)),
        "paper_discrepancy": float(np.mean(paper)),
        "paper_discrepancy_sd": float(np.std(paper)),
    }]
