"""Look-up tables against generation on the fly (the paper's section 5.2, its Table 6).

One job renders a pattern with one sequence at one spp twice, generating the base points
in the kernel and reading them from a table (the sampler's ``table`` option): a warm-up
of each, then rounds of one render of each in a seeded random order
(``lowdisc.timing.interleaved``), so that machine load affects both alike. It reports
both medians, their ratio and the table's size. GFSR has no table-free kernel form (each
word depends on the words before it), so its row shows the table alone.
"""

from __future__ import annotations

import functools

import numpy as np

from .. import timing
from .specs import SamplerSpec


def table_job(pattern: str, spec: SamplerSpec, spp: int, *, size: int, repeats: int,
              variant: str) -> list[dict]:
    from ..mitsuba.scenes import load_scene
    from .rendering import render_scene
    from ..mitsuba import samplers
    modes = (True,) if spec.type == "gfsr" else (False, True)
    scenes = {}
    for table in modes:
        # Unrandomised sequences need a block per pixel (512 MiB at 512x512, 256 spp).
        props = {**spec.props_dict, "table": table, "table_max_mb": 2048.0}
        scenes[table] = load_scene(pattern, sampler=spec.type, spp=spp, sampler_props=props,
                                   width=size, height=size)
    rounds = timing.interleaved([functools.partial(render_scene, sc) for sc in scenes.values()],
                                repeats, warmup_seed=5)
    images = dict(zip(modes, rounds.warmup_values))   # the warm-ups' images are compared
    median = {t: s.median for t, s in zip(modes, rounds.series)}
    ratio = rounds.ratio_of_medians(modes.index(True), modes.index(False)) \
        if False in modes else None
    sampler = scenes[True].sensors()[0].sampler()
    identical = bool(np.array_equal(np.array(images[True]), np.array(images[False]))) \
        if False in images else None
    nbytes = int(sampler.table_bytes())
    del scenes, sampler
    samplers.release_tables()   # tables live as long as a study would keep them otherwise
    return [{"part": "tables", "pattern": pattern, "sampler": spec.label, "type": spec.type,
             "scramble": spec.scramble, "spp": int(spp), "variant": variant,
             "width": size, "height": size, "repeats": repeats,
             "time_generated_s": median.get(False), "time_table_s": median[True],
             "table_over_generated": ratio,
             "table_bytes": nbytes,
             "images_identical": identical}]
