"""Look-up tables against generation on the fly (the paper's section 5.2, its Table 6).

One job renders a pattern with one sequence at one spp twice, generating the base points
in the kernel and reading them from a table (the sampler's ``table`` option), alternating
the two renders so that machine load affects both alike; it reports both medians, their
ratio and the table's size. GFSR has no table-free kernel form (each word depends on the
words before it), so its row shows the table alone.
"""

from __future__ import annotations

import numpy as np

from .specs import SamplerSpec


def table_job(pattern: str, spec: SamplerSpec, spp: int, *, size: int, repeats: int,
              variant: str) -> list[dict]:
    from ..mitsuba.scenes import load_scene
    from .rendering import timed_render
    from ..mitsuba import samplers
    modes = (True,) if spec.type == "gfsr" else (False, True)
    scenes = {}
    for table in modes:
        # Unrandomised sequences need a block per pixel (512 MiB at 512x512, 256 spp).
        props = {**spec.props_dict, "table": table, "table_max_mb": 2048.0}
        scenes[table] = load_scene(pattern, sampler=spec.type, spp=spp, sampler_props=props,
                                   width=size, height=size)
    times, images = {t: [] for t in modes}, {}
    for table, scene in scenes.items():
        images[table] = timed_render(scene, 5)[0]   # warm-up, and the image
    for r in range(repeats):
        for table, scene in scenes.items():
            times[table].append(timed_render(scene, r)[1])
    sampler = scenes[True].sensors()[0].sampler()
    identical = bool(np.array_equal(np.array(images[True]), np.array(images[False]))) \
        if False in images else None
    median = {t: float(np.median(v)) for t, v in times.items()}
    nbytes = int(sampler.table_bytes())
    del scenes, sampler
    samplers.release_tables()   # tables live as long as a study would keep them otherwise
    return [{"part": "tables", "pattern": pattern, "sampler": spec.label, "type": spec.type,
             "scramble": spec.scramble, "spp": int(spp), "variant": variant,
             "width": size, "height": size, "repeats": repeats,
             "time_generated_s": median.get(False), "time_table_s": median[True],
             "table_over_generated": (median[True] / median[False]) if False in median else None,
             "table_bytes": nbytes,
             "images_identical": identical}]
