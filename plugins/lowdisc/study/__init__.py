"""The study: the paper's experiments rebuilt inside Mitsuba 3, run by ``lowdisc study``.

``build_jobs`` turns a ``StudyConfig`` into jobs, ``run_study`` runs them (resuming a
previous run in the same directory), collects ``results.json`` / ``results.csv`` and
writes the report. Each part lives in its own module, which defines its jobs and its
report section in a ``parts.Part`` record: ``patterns`` (the 2D study, Tables 1-5),
``curves`` (error against time), ``lights`` (spherical-triangle light sampling),
``progressive`` (the adaptive part: progressive and adaptive sampling) and ``tables``
(look-up tables); ``parts.registry()`` lists them.
"""

from __future__ import annotations

import contextlib
import sys
from pathlib import Path

from . import parts
from .specs import StudyConfig
from .store import ResultStore, job_id as store_job_id
from .runner import Job, run_jobs


def build_jobs(config: StudyConfig, out_dir: Path, chosen: dict | None = None) -> list[Job]:
    """The study's jobs: each part's of ``config.parts``, in the registry's order (a job
    two parts share, as patterns and curves share renders, once). ``chosen`` maps colour
    modes to the variant names that enter the job ids (rendering in another variant is
    another job)."""
    chosen = chosen or {}

    def job_id(**fields):
        colour = fields.pop("colour")
        return store_job_id(variant=chosen.get(colour, colour), **fields)
    jobs: dict[str, Job] = {}
    for name, part in parts.registry().items():
        if name in config.parts:
            for job in part.jobs(config, job_id, out_dir):
                if job.id not in jobs and job.timing_group:   # one variant's times
                    job.timing_group += f" {chosen.get(job.colour, job.colour)}"
                jobs.setdefault(job.id, job)
    return list(jobs.values())


def run_study(config: StudyConfig, out_dir: Path, variant: str | None = None,
              progress: bool = True, scheduler: str | None = None,
              workers: int | None = None, jit_threads: int | None = None) -> dict:
    """Run (or resume) the study in ``out_dir``; returns counts of jobs run and kept.

    The variants are resolved first (mono for grey patterns, rgb for coloured scenes, on
    the backend asked for) and enter the job ids, so a rerun with another variant, size or
    seed list renders anew instead of mixing with old rows; the results and the report
    cover exactly the jobs of this configuration.

    Jobs run in this process by default; ``scheduler`` (a Dask scheduler's address) or
    ``workers`` (a LocalCluster of that many processes) send each timing group to a Dask
    worker instead (``lowdisc.study.distributed``). ``jit_threads``: Dr.Jit's thread count
    in every process that renders (default: Dr.Jit's own, every core; a LocalCluster's
    workers share the cores out). One run at a time per folder: a second run into
    ``out_dir`` waits for the first (``ResultStore.lock``), then keeps what it finished.
    """
    out_dir = Path(out_dir)
    from .. import variants
    chosen = {colour: variants.in_colour(variant, colour) for colour in ("mono", "rgb")}
    scalar = [v for v in chosen.values() if v.startswith("scalar")]
    if scalar:
        raise variants.VariantError(
            f"the study needs a JIT variant (llvm_ad_* or cuda_ad_*), not {scalar[0]}: it "
            "reads samplers' wavefronts and renders progressively; scalar variants are for "
            "single renders and tests")
    if scheduler is not None and workers is not None:
        raise ValueError("give scheduler (a running cluster, with workers of its own) or "
                         "workers (a LocalCluster started here), not both")
    with contextlib.ExitStack() as stack:
        cluster = None
        if scheduler is not None:
            # a running cluster is reached before the output folder is made: one that
            # cannot be reached had left an empty rows/ behind
            from .distributed import Cluster
            cluster = stack.enter_context(Cluster(scheduler, None, jit_threads, chosen["rgb"]))
        store = ResultStore(out_dir)
        store.check_writable()
        stack.enter_context(store.lock(note=lambda message: print(message, file=sys.stderr)))
        if workers is not None:
            # a LocalCluster's processes start once the folder is this run's (a second
            # run into it waits for the lock without holding workers)
            from .distributed import Cluster
            cluster = stack.enter_context(Cluster(None, workers, jit_threads, chosen["rgb"]))
        executor = cluster.executor(chosen) if cluster is not None else None
        return _run_locked(config, out_dir, store, chosen, progress, executor, jit_threads)


def _run_locked(config, out_dir, store, chosen, progress, executor, jit_threads) -> dict:
    """``run_study`` once it holds the study directory's lock (and its cluster, if any:
    ``executor``)."""
    from .. import variants
    removed = [str(p.relative_to(out_dir)) for p in store.remove_stale_temporaries()]
    if removed:
        shown = ", ".join(removed[:3]) + (f" and {len(removed) - 3} more" if removed[3:] else "")
        print(f"lowdisc: removed {len(removed)} temporary file(s) left by an interrupted run: "
              f"{shown}", file=sys.stderr)

    def variant_for(colour: str) -> str:
        return variants.set_variant(chosen[colour])

    jobs = build_jobs(config, out_dir, chosen)
    if executor is None:
        import drjit as dr
        before = dr.thread_count()
        if jit_threads is not None:
            dr.set_thread_count(int(jit_threads))
        try:
            counts = run_jobs(jobs, store, variant_for, progress=progress)
        finally:
            dr.set_thread_count(before)
    else:
        counts = run_jobs(jobs, store, variant_for, progress=progress, executor=executor)
    rows = store.collect(jobs=[job.id for job in jobs])
    from . import report
    report.write_report(config, rows, out_dir)
    return {**counts, "rows": len(rows), "out_dir": str(out_dir)}
