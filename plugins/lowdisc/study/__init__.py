"""The study: the paper's experiments rebuilt inside Mitsuba 3, run by ``lowdisc study``.

``build_jobs`` turns a ``StudyConfig`` into jobs, ``run_study`` runs them (resuming a
previous run in the same directory), collects ``results.json`` / ``results.csv`` and
writes the report. Each part lives in its own module: ``patterns`` (the 2D study, Tables
1-5 and error against time), ``lights`` (spherical-triangle light sampling),
``adaptive`` and ``tables`` (progressive sampling and look-up tables).
"""

from __future__ import annotations

import sys
from pathlib import Path

from .specs import StudyConfig, spec
from .store import ResultStore, job_id as store_job_id
from .runner import Job, run_jobs


def build_jobs(config: StudyConfig, out_dir: Path, chosen: dict | None = None) -> list[Job]:
    """The study's jobs; ``chosen`` maps colour modes to the variant names that enter the
    job ids (rendering in another variant is another job)."""
    from . import patterns
    chosen = chosen or {}
    jobs: list[Job] = []

    def job_id(**fields):
        colour = fields.pop("colour")
        return store_job_id(variant=chosen.get(colour, colour), **fields)
    if "patterns" in config.parts or "curves" in config.parts:
        wanted = set()
        if "patterns" in config.parts:
            wanted |= {(s, n) for s in config.samplers for n in config.spp}
        if "curves" in config.parts:
            wanted |= {(s, n) for s in config.curve_samplers if s in config.samplers
                       for n in config.curve_spp}
        order = {s: i for i, s in enumerate(config.samplers)}
        for pattern in config.patterns:
            for label, n in sorted(wanted, key=lambda t: (t[1], order.get(t[0], 99))):
                sp = spec(label)
                jid = job_id(colour="mono", kind="render", scene=pattern, sampler=label, spp=n,
                             size=config.size, seeds=list(config.seeds), repeats=config.repeats)
                jobs.append(Job(jid, "patterns", "mono", f"{pattern} {label} {n} spp",
                                _bind(patterns.render_job, pattern, sp, n, seeds=config.seeds,
                                      repeats=config.repeats, size=config.size,
                                      out_dir=out_dir)))
    if "patterns" in config.parts:
        for label in config.samplers:
            for n in config.spp:
                sp = spec(label)
                jid = job_id(colour="mono", kind="pointset", sampler=label, spp=n,
                             pixels=config.discrepancy_pixels)
                jobs.append(Job(jid, "pointsets", "mono", f"discrepancy {label} {n}",
                                _bind(patterns.pointset_job, sp, n,
                                      pixels=config.discrepancy_pixels)))
    if "lights" in config.parts:
        from . import lights
        for scene in config.light_scenes:
            colour = lights.LIGHT_SCENES[scene][0]
            for n in config.light_spp:
                for label in config.light_samplers:
                    for strategy in lights.STRATEGIES:
                        jid = job_id(colour=colour, kind="light", scene=scene, sampler=label,
                                     spp=n, reference_spp=config.light_reference_spp,
                                     strategy=strategy, size=config.light_size,
                                     seeds=list(config.seeds), repeats=config.repeats)
                        jobs.append(Job(jid, "lights", colour,
                                        f"{scene} {strategy} {label} {n} spp",
                                        _bind(lights.render_job, scene, spec(label), n, strategy,
                                              seeds=config.seeds, repeats=config.repeats,
                                              size=config.light_size, out_dir=out_dir,
                                              reference_spp=config.light_reference_spp)))
        jobs.append(Job(job_id(colour="rgb", kind="sphere_points", counts=[256, 1024]),
                        "lights", "rgb",
                        "spherical-triangle point figures",
                        _bind(lights.figures_job, out_dir=out_dir)))
        for label in dict.fromkeys(config.light_samplers + ("sobol-none", "independent")):
            jid = job_id(colour="rgb", kind="generation", sampler=label,
                         lanes=config.generation_lanes, spp=256,
                         repeats=max(3, config.repeats), timed="kernel: generation + map")
            jobs.append(Job(jid, "lights", "rgb", f"generation + Arvo map {label}",
                            _bind(lights.generation_timing_job, spec(label),
                                  lanes=config.generation_lanes, spp=256,
                                  repeats=max(3, config.repeats))))
    if "adaptive" in config.parts:
        from . import progressive
        jobs.append(Job(job_id(colour="rgb", kind="fig12", samplers=list(config.fig12_samplers)),
                        "adaptive",
                        "rgb", "Fig. 12 progressive strata",
                        _bind(progressive.fig12_job, config.fig12_samplers, out_dir=out_dir)))
        for scene in config.adaptive_scenes:
            colour = "mono"
            for label in config.adaptive_samplers:
                jid = job_id(colour=colour, kind="adaptive", scene=scene, sampler=label,
                             size=config.adaptive_size, uniform=list(config.adaptive_uniform_spp),
                             targets=list(config.adaptive_targets),
                             max_spp=config.adaptive_max_spp, seeds=list(config.seeds),
                             replicates=config.adaptive_replicates)
                jobs.append(Job(jid, "adaptive", colour, f"adaptive {scene} {label}",
                                _bind(progressive.adaptive_job, scene, spec(label),
                                      size=config.adaptive_size,
                                      uniform_spp=config.adaptive_uniform_spp,
                                      targets=config.adaptive_targets,
                                      max_spp=config.adaptive_max_spp,
                                      replicates=config.adaptive_replicates,
                                      seeds=config.seeds, out_dir=out_dir)))
    if "tables" in config.parts:
        from . import tables
        for pattern in config.patterns:
            for n in config.table_spp:
                for label in config.table_samplers:
                    jid = job_id(colour="mono", kind="table", scene=pattern, sampler=label, spp=n,
                                 size=config.size, repeats=config.repeats)
                    jobs.append(Job(jid, "tables", "mono", f"table {pattern} {label} {n} spp",
                                    _bind(tables.table_job, pattern, spec(label), n,
                                          size=config.size, repeats=config.repeats)))
    return jobs


def _bind(fn, *args, **kwargs):
    def run(variant: str):
        return fn(*args, variant=variant, **kwargs)
    return run


def run_study(config: StudyConfig, out_dir: Path, variant: str | None = None,
              progress: bool = True) -> dict:
    """Run (or resume) the study in ``out_dir``; returns counts of jobs run and kept.

    The variants are resolved first (mono for grey patterns, rgb for coloured scenes, on
    the backend asked for) and enter the job ids, so a rerun with another variant, size or
    seed list renders anew instead of mixing with old rows; the results and the report
    cover exactly the jobs of this configuration.
    """
    from .. import variants
    out_dir = Path(out_dir)
    store = ResultStore(out_dir)
    store.check_writable()
    removed = [str(p.relative_to(out_dir)) for p in store.remove_stale_temporaries()]
    if removed:
        shown = ", ".join(removed[:3]) + (f" and {len(removed) - 3} more" if removed[3:] else "")
        print(f"lowdisc: removed {len(removed)} temporary file(s) left by an interrupted run: "
              f"{shown}", file=sys.stderr)
    chosen = {colour: variants.in_colour(variant, colour) for colour in ("mono", "rgb")}
    scalar = [v for v in chosen.values() if v.startswith("scalar")]
    if scalar:
        raise variants.VariantError(
            f"the study needs a JIT variant (llvm_ad_* or cuda_ad_*), not {scalar[0]}: it "
            "reads samplers' wavefronts and renders progressively; scalar variants are for "
            "single renders and tests")

    def variant_for(colour: str) -> str:
        return variants.set_variant(chosen[colour])

    jobs = build_jobs(config, out_dir, chosen)
    counts = run_jobs(jobs, store, variant_for, progress=progress)
    rows = store.collect(jobs=[job.id for job in jobs])
    from . import report
    report.write_report(config, rows, out_dir)
    return {**counts, "rows": len(rows), "out_dir": str(out_dir)}
