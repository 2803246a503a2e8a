"""Rendering one study configuration: warm-up, timed renders over seeds, scores, images.

Shared by every rendering part of the study. A configuration is rendered once to warm up
(this traces the Python plugins and compiles the kernel, or loads it from Dr.Jit's
cache), then once per seed, timed, and again with throw-away seeds until ``repeats``
timings exist; the time reported is their median. The timing itself is
``lowdisc.timing``'s (to the end of the kernel, inside ``render_guard``), as for every
other timing the study reports. Each seed's image is written as EXR and scored (RMSE)
against every reference given. References that take a render are cached as EXR in the
study directory (``cached_reference``).
"""

from __future__ import annotations

import functools
import sys
from pathlib import Path

import numpy as np

from .. import images, timing
from ..metrics import image_error


def render_scene(scene, seed: int):
    """``mi.render(scene, seed=seed)``: the call the study times (use it through
    ``lowdisc.timing``, which evaluates it inside ``render_guard``)."""
    import mitsuba as mi
    return mi.render(scene, seed=int(seed))


def timed_render(scene, seed: int):
    """(image, seconds) of one ``mi.render``, timed to the end of the kernel."""
    return timing.time_kernel(functools.partial(render_scene, scene, seed))


def cached_reference(path: Path, render) -> np.ndarray:
    """The reference image cached at ``path`` (float64); ``render()`` makes it (an image
    to write there) when the file is missing, or unreadable, e.g. cut short by a killed
    run: it is rebuilt, saying so in one line, rather than crashing every job that needs
    it."""
    path = Path(path)
    if path.exists():
        try:
            return images.read_exr(path).astype(np.float64)
        except images.ImageError as err:
            print(f"lowdisc: recomputing a reference: {err}", file=sys.stderr)
    images.write_exr(path, render())
    return images.read_exr(path).astype(np.float64)


def render_and_score(load, references: dict, *, seeds, repeats: int, out_dir: Path | None,
                     name: str) -> list[dict]:
    """Rows (one per seed) with time_s, time_median_s, warmup_s, compile_s, spp_rendered,
    seed, nan_pixels, image (relative EXR path) and one RMSE per reference name. ``name``
    (the EXR's file name, before the seed) must tell apart every configuration that may
    share the directory, variant included: a job that overwrote another's image would
    leave that job's rows pointing at pixels they were not computed from."""
    scene = load()
    rendered = scene.sensors()[0].sampler().sample_count()
    series = timing.Series()
    series.warm_up(functools.partial(render_scene, scene, 10_000 + int(seeds[0])))
    rows = []
    for seed in seeds:
        image, elapsed = series.time(functools.partial(render_scene, scene, seed))
        a = images.as_array(image).astype(np.float64)
        rel = None
        if out_dir is not None:
            rel = f"images/{name}-seed{seed}.exr"
            images.write_exr(Path(out_dir) / rel, a)
        row = {"spp_rendered": int(rendered), "seed": int(seed), "time_s": elapsed,
               "nan_pixels": int(np.count_nonzero(~np.isfinite(a))), "image": rel}
        for key, ref in references.items():
            row[key] = image_error.rmse(np.nan_to_num(a, nan=0.0, posinf=0.0, neginf=0.0), ref)
        rows.append(row)
    series.top_up(lambda r: render_scene(scene, 20_000 + r), repeats)
    for row in rows:
        row.update(series.fields())
    return rows
