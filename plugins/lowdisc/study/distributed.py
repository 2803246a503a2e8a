"""The study on a Dask cluster: one task per timing group, rows stored by the client.

``lowdisc study --scheduler tcp://host:8786`` (or ``$LOWDISC_SCHEDULER``) sends the study's
timing groups (``runner.timing_groups``) to a running ``dask.distributed`` cluster;
``--workers N`` starts a ``LocalCluster`` of N worker processes on this machine instead.
Without either the study runs in-process (``runner.run_serial``), as it always did.

How it is laid out, and why:

- **One task per timing group.** The times of a group are compared with each other, so
  the whole group runs on one worker, in one process, in the runner's seeded order; the
  errors (RMSE) of different groups may come from any worker. Each row records the
  worker's host, CPU or GPU and Dr.Jit thread count (``lowdisc.timing.machine``).
- **One group at a time per worker process.** Dr.Jit's LLVM backend already spreads one
  kernel over every core, and Mitsuba's variant and plugin registry are per process, not
  per thread; so a worker runs one group at a time (a process-wide lock, whatever the
  worker's thread count), and the right deployment is one worker process per machine (or
  per GPU) with one thread: ``dask worker tcp://host:8786 --nworkers 1 --nthreads 1
  --memory-limit 0`` (no memory monitor: its collections could run in the middle of a
  trace; a lowdisc task also turns pausing and spilling off in its worker).
  Several render processes on one machine oversubscribe its cores unless each is given
  its share with ``--jit-threads`` (``experiments/bench_distributed.py`` measures both).
- **Each worker sets up its own Mitsuba.** Python plugins exist per process (a worker does
  not inherit the client's ``lowdisc.register()``; Mitsuba issue #1685 is that mistake
  under Ray): the task sets the variant of each job's colour mode and registers lowdisc's
  plugins itself, and sets Dr.Jit's thread count if asked.
- **The store stays the single truth.** Workers write a job's images into the study
  directory (``--out``, which every worker must see at the same path: a shared folder;
  a worker that cannot see it fails the task with a message naming its host), atomically,
  as in a serial run; they return the rows; the client alone writes the row files, which
  are what make a job finished. A worker killed mid-group loses only that group's
  unfinished work: Dask reruns the task on another worker, and a killed client leaves a
  study that the next run resumes (partly finished groups are redone whole).
- **GPUs.** With a ``cuda_ad_*`` variant, ``--workers N`` pins worker i to GPU i
  (``CUDA_VISIBLE_DEVICES``, set before the worker first touches CUDA); on a cluster of
  your own, start one worker per GPU with that variable set.
"""

from __future__ import annotations

import logging
import os
import socket
import sys
import threading
from pathlib import Path

from .runner import Group, run_group

ENV_VAR = "LOWDISC_SCHEDULER"
MAX_WORKERS = 256
MAX_JIT_THREADS = 1024

# how often Dask may retry a group whose worker died (its default, spelled out)
ALLOWED_FAILURES = 3

_worker_lock = threading.Lock()
_worker_ready = {"jit_threads": None, "frozen": False}


class ClusterError(RuntimeError):
    """The cluster cannot be used; ``str()`` is one line saying why."""


def _ensure_dask():
    try:
        import distributed  # noqa: F401
    except ImportError as err:
        raise ClusterError(f"the distributed study needs dask.distributed ({err}); "
                           "`./run setup` installs it") from None
    return distributed


# -- the worker's side ---------------------------------------------------------------------

def _no_collections_from_the_memory_monitor() -> None:
    """A Dask worker's memory monitor calls ``gc.collect()`` from its event loop when the
    process nears its memory limit (to pause or spill), which ``render_guard`` cannot hold
    off, and a collection in the middle of a trace can abort Dr.Jit (``lowdisc.tracing``).
    The study's results are small rows, nothing to spill: turn pausing and spilling off
    in this worker (``--memory-limit 0`` does it for the whole cluster)."""
    try:
        from distributed import get_worker
        manager = get_worker().memory_manager
    except (ImportError, ValueError, AttributeError):   # not in a worker, or another API
        return
    for name in ("memory_target_fraction", "memory_spill_fraction", "memory_pause_fraction"):
        if hasattr(manager, name):
            setattr(manager, name, False)


def _prepare_worker(jit_threads: int | None) -> None:
    import gc
    _no_collections_from_the_memory_monitor()
    if jit_threads is not None and _worker_ready["jit_threads"] != jit_threads:
        import drjit as dr
        dr.set_thread_count(int(jit_threads))
        _worker_ready["jit_threads"] = jit_threads
    if not _worker_ready["frozen"]:
        gc.collect()
        gc.freeze()      # as the serial runner does: each job's collection stays cheap
        _worker_ready["frozen"] = True


def run_group_task(group: Group, chosen: dict, jit_threads: int | None, root: str) -> dict:
    """A Dask task: run one timing group on this worker; {job id: rows}."""
    with _worker_lock:
        if not (Path(root) / "rows").is_dir():
            raise ClusterError(f"the worker on {socket.gethostname()} cannot see the study "
                               f"folder {root}: --out must be a folder that every worker "
                               "sees at the same path")
        _prepare_worker(jit_threads)
        from .. import variants

        def variant_for(colour: str) -> str:
            return variants.set_variant(chosen[colour])   # and registers lowdisc's plugins
        return run_group(group, variant_for)


def _pin_gpu(index: int) -> str:
    os.environ["CUDA_VISIBLE_DEVICES"] = str(index)
    return socket.gethostname()


# -- the client's side ---------------------------------------------------------------------

class DaskExecutor:
    """An executor for ``runner.run_jobs``: each timing group as one task on ``client``."""

    def __init__(self, client, chosen: dict, jit_threads: int | None = None):
        self.client, self.chosen, self.jit_threads = client, dict(chosen), jit_threads

    def __call__(self, groups, store, variant_for, started, finished) -> None:
        from distributed import as_completed
        futures = {}
        for group in groups:
            future = self.client.submit(run_group_task, group, self.chosen, self.jit_threads,
                                        str(Path(store.root).resolve()), pure=False,
                                        key=f"lowdisc-group-{os.urandom(6).hex()}")
            futures[future] = group
        try:
            for future in as_completed(futures):
                group = futures[future]
                results = future.result()      # a job's exception is raised here, as is
                for job in group.jobs:         # Dask's KilledWorker after its retries
                    started(job)
                    store.put(job.id, results[job.id])
                    finished(job)
        finally:
            for future in futures:
                future.cancel()


class Cluster:
    """A Dask client for the study: connected to ``scheduler``, or to a LocalCluster of
    ``workers`` processes started here (closed on exit)."""

    def __init__(self, scheduler: str | None = None, workers: int | None = None,
                 jit_threads: int | None = None, variant: str | None = None):
        _ensure_dask()
        self.scheduler, self.workers, self.variant = scheduler, workers, variant
        self.jit_threads = jit_threads
        self._cluster = self.client = None

    def __enter__(self):
        from distributed import Client, LocalCluster
        quiet = {"silence_logs": logging.ERROR}
        if self.scheduler:
            try:
                self.client = Client(self.scheduler, timeout="20s")
            except (OSError, TimeoutError) as err:
                raise ClusterError(f"cannot reach the Dask scheduler at {self.scheduler}: "
                                   f"{err}") from None
        else:
            n = int(self.workers)
            if self.jit_threads is None:       # the cores shared out, not oversubscribed
                self.jit_threads = max(1, (os.cpu_count() or 1) // n)
            # memory_limit=0: no memory monitor, whose collections could run mid-trace
            self._cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                                         memory_limit=0, dashboard_address=None, **quiet)
            self.client = Client(self._cluster)
            if (self.variant or "").startswith("cuda"):
                names = sorted(self.client.scheduler_info()["workers"].items(),
                               key=lambda kv: str(kv[1].get("name")))
                for index, (address, _) in enumerate(names):
                    self.client.run(_pin_gpu, index, workers=[address])
        return self

    def __exit__(self, *exc):
        if self.client is not None:
            self.client.close()
        if self._cluster is not None:
            self._cluster.close()
        return False

    def worker_count(self) -> int:
        return len(self.client.scheduler_info()["workers"])

    def executor(self, chosen: dict) -> DaskExecutor:
        if self.worker_count() == 0:
            print("lowdisc: the Dask cluster has no workers yet; the study waits for one",
                  file=sys.stderr)
        return DaskExecutor(self.client, chosen, self.jit_threads)
