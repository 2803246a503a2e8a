"""Look-up tables against generation on the fly (the paper's section 5.2, its Table 6).

One job renders a pattern with one sequence at one spp twice, generating the base points
in the kernel and reading them from a table (the sampler's ``table`` option): a warm-up
of each, then rounds of one render of each in a seeded random order
(``lowdisc.timing.interleaved``), so that machine load affects both alike. It reports
both medians, their ratio and the table's size. GFSR has no table-free kernel form (each
word depends on the words before it), so its row shows the table alone.

The part's record (``PART``, see ``parts``) gives these jobs and the report section. A
table job loads the scene named after its pattern, so this part renders the patterns with
a scene file of their own (``Pattern.scene``).
"""

from __future__ import annotations

import functools

import numpy as np

from .. import timing
from . import paper
from .parts import Part, bind, runnable
from .runner import Job, render_cost
from .specs import SamplerSpec, spec


def table_job(pattern: str, spec: SamplerSpec, spp: int, *, size: int, repeats: int,
              variant: str) -> list[dict]:
    from ..mitsuba_plugins.scenes import load_scene
    from .scored_renders import render_scene
    from ..mitsuba_plugins import samplers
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


# -- the part ---------------------------------------------------------------------------

def _scenes() -> tuple:
    from .. import patterns
    return tuple(name for name in patterns.names() if patterns.get(name).scene == name)


def jobs(config, job_id, out_dir) -> list[Job]:
    out = []
    for pattern in config.patterns:
        if pattern not in _scenes():
            continue
        for n in config.table_spp:
            for label in config.table_samplers:
                jid = job_id(colour="mono", kind="table", scene=pattern, sampler=label, spp=n,
                             size=config.size, repeats=config.repeats)
                out.append(Job(jid, "tables", "mono", f"table {pattern} {label} {n} spp",
                               bind(table_job, pattern, spec(label), n, size=config.size,
                                    repeats=config.repeats),
                               timing_group=f"table {pattern} {config.size}px {n}spp",
                               cost=render_cost(config.repeats + 1, config.size ** 2 * n)))
    return out


def report(doc, config, rows, out_dir):
    tr = [r for r in rows if r["part"] == "tables"]
    if not tr:
        return []
    doc.heading("Look-up tables (Table 6)")
    patterns = list(dict.fromkeys(r["pattern"] for r in tr))
    spps = sorted({r["spp"] for r in tr})
    for pattern in patterns:
        table = []
        for s in dict.fromkeys(r["sampler"] for r in tr):
            cells = [s]
            for n in spps:
                r = next((r for r in tr if r["pattern"] == pattern and r["sampler"] == s
                          and r["spp"] == n), None)
                if r is None:
                    cells.append("-")
                elif r["time_generated_s"] is None:
                    cells.append(f"table only: {r['time_table_s']:.3f} s "
                                 f"({r['table_bytes'] / 1024:.0f} KiB)")
                else:
                    cells.append(f"{r['time_generated_s']:.3f} / {r['time_table_s']:.3f} s "
                                 f"(x{r['table_over_generated']:.2f}, "
                                 f"{r['table_bytes'] / 1024:.0f} KiB)")
            table.append(cells)
        doc.table(["sampler"] + [f"{n} spp: generated / table" for n in spps], table,
                  f"{pattern}, {tr[0]['width']}x{tr[0]['height']}: median render time "
                  "generating the base points in the kernel against reading them from a "
                  "table (ratio, table size), renders alternated in one run.")
    ratios = [r["table_over_generated"] for r in tr if r["table_over_generated"]]
    same = all(r["images_identical"] for r in tr if r["images_identical"] is not None)
    if not ratios:
        return []
    med = float(np.median(ratios))
    verdict = ("tables pay off in this JIT renderer" if med < 0.95 else
               "tables cost time here" if med > 1.05 else
               "a table neither pays off nor costs: generation is a few integer operations "
               "fused into the kernel, about what a gather costs")
    return [f"**Look-up tables (section 5.2):** reading the base points from a table takes "
            f"{min(ratios):.2f}x to {max(ratios):.2f}x the time of generating them in the "
            f"kernel (median {med:.2f}x over configurations): {verdict}. The images are "
            f"{'bit-identical' if same else 'NOT identical'}. The paper's 1997 table sped "
            f"GFSR up {_paper_table_speedup()}; ours has no table-free kernel form to compare "
            "(each GFSR word depends on the words before it)."]


def _paper_table_speedup() -> str:
    """The paper's Table 6 against its Tables 1-2 for GFSR, as words."""
    parts = []
    for pattern, with_table in paper.TABLE6_GFSR.items():
        generated = paper.TIME[pattern]["GFSR"]
        lo, hi = min(g / t for g, t in zip(generated, with_table)), \
            max(g / t for g, t in zip(generated, with_table))
        parts.append(f"{lo:.1f}-{hi:.1f}x on the {pattern.replace('_', ' ')}")
    return "(" + ", ".join(parts) + ")"


def _configure(config, option: str, value) -> None:
    # its scenes are the patterns part's (config.patterns), those with a scene file
    if option == "--samplers":
        config.table_samplers = runnable(value, "tables")
    elif option == "--spp":
        config.table_spp = value
    elif option == "--size":
        config.size = value


PART = Part("tables", jobs, report, scenes=_scenes,
            selection=lambda config: (tuple(p for p in config.patterns if p in _scenes()),
                                      config.table_samplers),
            renders=lambda config: [(config.size, n, config.table_samplers, "")
                                    for n in config.table_spp],
            options=("--repeats",), configure=_configure)
