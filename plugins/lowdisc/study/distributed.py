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
- **Shared references first, once each; then the costliest groups.** A reference image
  that several groups read (the Cornell boxes' 4096 spp renders, the patterns' jittered
  256 spp ones: ``runner.Need``) is a task of its own, above every group, and the groups
  that read it are submitted once it is made; otherwise two workers starting two groups of one scene would
  both render it (on the quick study, ~10 s of the ~150 s of work, twice). Groups are
  then handed out longest first by their rough cost (``costliest_first``), so the run
  does not end with one worker finishing a long group while the others idle.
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
- **The C allocator as in a serial run.** A Dask nanny starts its worker with
  ``MALLOC_TRIM_THRESHOLD_=65536`` (to hand freed memory back to the system sooner), which
  also switches off glibc's adaptive mmap threshold: every numpy array over 128 KiB is then
  mapped and unmapped afresh, page faults and all, and the numpy-heavy jobs (discrepancy)
  ran 1.3-1.7x slower than in-process. The LocalCluster is started without that variable;
  a worker that has it anyway (a ``dask worker`` of your own) sets glibc's thresholds back
  to the adaptive scheme's ceilings with ``mallopt`` (``_allocator_as_in_process``).
- **GPUs.** With a ``cuda_ad_*`` variant, ``--workers N`` pins worker i to GPU i
  (``CUDA_VISIBLE_DEVICES``, set before the worker first touches CUDA); on a cluster of
  your own, start one worker per GPU with that variable set.
"""

from __future__ import annotations

import functools
import logging
import os
import socket
import sys
import threading
from pathlib import Path

from .runner import Group, Need, make_need, run_group

ENV_VAR = "LOWDISC_SCHEDULER"
MAX_WORKERS = 256
MAX_JIT_THREADS = 1024

# how often Dask may retry a group whose worker died (its default, spelled out)
ALLOWED_FAILURES = 3

# the Dask setting that puts MALLOC_TRIM_THRESHOLD_ into a nanny's worker (None: not)
NANNY_ENV_TRIM = "distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_"

_worker_lock = threading.Lock()
_worker_ready = {"jit_threads": None, "frozen": False, "allocator": False}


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


# glibc's mallopt parameters, and the ceilings its adaptive scheme grows to on 64-bit
_M_TRIM_THRESHOLD, _M_MMAP_THRESHOLD = -1, -3
_MMAP_CEILING = 32 << 20


def _allocator_as_in_process() -> bool:
    """Undo a nanny's ``MALLOC_TRIM_THRESHOLD_`` in this process: glibc fixes its mmap
    threshold at 128 KiB once that variable is set, so every large numpy temporary costs
    an mmap, page faults and an munmap. Raises the mmap threshold to 32 MiB and the trim
    threshold to twice that, where the adaptive scheme of an unset variable would take
    them after the first large frees. True if it changed anything."""
    if "MALLOC_TRIM_THRESHOLD_" not in os.environ or not sys.platform.startswith("linux"):
        return False
    import ctypes
    try:
        libc = ctypes.CDLL(None)
        mallopt = libc.mallopt
    except (OSError, AttributeError):      # not glibc (musl has no mallopt): leave it
        return False
    return bool(mallopt(_M_MMAP_THRESHOLD, _MMAP_CEILING)
                and mallopt(_M_TRIM_THRESHOLD, 2 * _MMAP_CEILING))


def _prepare_worker(jit_threads: int | None) -> None:
    import gc
    _no_collections_from_the_memory_monitor()
    if not _worker_ready["allocator"]:
        _allocator_as_in_process()
        _worker_ready["allocator"] = True
    if jit_threads is not None and _worker_ready["jit_threads"] != jit_threads:
        import drjit as dr
        dr.set_thread_count(int(jit_threads))
        _worker_ready["jit_threads"] = jit_threads
    if not _worker_ready["frozen"]:
        gc.collect()
        gc.freeze()      # as the serial runner does: each job's collection stays cheap
        _worker_ready["frozen"] = True


def _on_this_worker(work, chosen: dict, jit_threads: int | None, root: str):
    """``work(variant_for)`` on this worker, alone in its process, once it is set up."""
    with _worker_lock:
        if not (Path(root) / "rows").is_dir():
            raise ClusterError(f"the worker on {socket.gethostname()} cannot see the study "
                               f"folder {root}: --out must be a folder that every worker "
                               "sees at the same path")
        _prepare_worker(jit_threads)
        from .. import variants

        def variant_for(colour: str) -> str:
            return variants.set_variant(chosen[colour])   # and registers lowdisc's plugins
        return work(variant_for)


def run_group_task(group: Group, chosen: dict, jit_threads: int | None, root: str) -> dict:
    """A Dask task: run one timing group on this worker; {job id: rows}."""
    return _on_this_worker(functools.partial(run_group, group), chosen, jit_threads, root)


def run_need_task(need: Need, chosen: dict, jit_threads: int | None, root: str) -> str:
    """A Dask task: make one Need (a cached reference) on this worker; its key."""
    _on_this_worker(functools.partial(make_need, need), chosen, jit_threads, root)
    return need.key


def _pin_gpu(index: int) -> str:
    os.environ["CUDA_VISIBLE_DEVICES"] = str(index)
    return socket.gethostname()


# -- the client's side ---------------------------------------------------------------------

def costliest_first(groups: list[Group]) -> list[Group]:
    """The order in which groups are handed out: by falling ``Group.cost`` (ties in their
    given order). Started first, the long groups cannot be what one worker is still busy
    with while the others have nothing left (on the quick study the 256 spp pattern groups
    take ~15 s and the smallest jobs 0.2 s)."""
    return sorted(groups, key=lambda g: -g.cost)


class DaskExecutor:
    """An executor for ``runner.run_jobs``: each timing group as one task on ``client``."""

    def __init__(self, client, chosen: dict, jit_threads: int | None = None):
        self.client, self.chosen, self.jit_threads = client, dict(chosen), jit_threads

    def __call__(self, groups, store, variant_for, started, finished) -> None:
        from distributed import as_completed
        root = str(Path(store.root).resolve())
        args = (self.chosen, self.jit_threads, root)
        ranked = costliest_first(groups)
        top = len(ranked) + 1
        # The shared references first (above every group), each once. A group that reads
        # one is submitted when it is made, not as a Dask dependency: Dask would then send
        # every group of a scene to the worker that made its reference (data locality),
        # piling one scene's groups onto one worker.
        needs = {n.key: n for group in ranked for n in group.needs}
        waiting = {key: [] for key in needs}         # need -> groups still waiting for it
        blocked = {}                                 # group index -> needs it waits for
        for index, group in enumerate(ranked):
            keys = {n.key for n in group.needs}
            if keys:
                blocked[index] = keys
                for key in keys:
                    waiting[key].append(index)
        made = {self.client.submit(run_need_task, need, *args, pure=False, priority=top,
                                   key=f"lowdisc-need-{os.urandom(6).hex()}"): key
                for key, need in needs.items()}
        futures = {}

        def submit(index):
            future = self.client.submit(run_group_task, ranked[index], *args, pure=False,
                                        priority=top - 1 - index,   # the costliest first
                                        key=f"lowdisc-group-{os.urandom(6).hex()}")
            futures[future] = ranked[index]
            return future
        queue = as_completed([*made, *(submit(i) for i in range(len(ranked))
                                       if i not in blocked)])
        try:
            for future in queue:
                if future in made:               # a reference: its groups may go now
                    future.result()              # (its error, if it failed, is raised)
                    for index in waiting[made[future]]:
                        blocked[index].discard(made[future])
                        if not blocked[index]:
                            queue.add(submit(index))
                    continue
                group = futures[future]
                results = future.result()      # a job's exception is raised here, as is
                for job in group.jobs:         # Dask's KilledWorker after its retries
                    started(job)
                    store.put(job.id, results[job.id])
                    finished(job)
        finally:
            for future in [*futures, *made]:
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
            except (OSError, TimeoutError, ValueError) as err:   # ValueError: the address
                raise ClusterError(f"cannot reach the Dask scheduler at {self.scheduler}: "
                                   f"{err}") from None
        else:
            n = int(self.workers)
            if self.jit_threads is None:       # the cores shared out, not oversubscribed
                self.jit_threads = max(1, (os.cpu_count() or 1) // n)
            # memory_limit=0: no memory monitor, whose collections could run mid-trace;
            # no MALLOC_TRIM_THRESHOLD_ in the workers' environment (the module's notes)
            import dask
            with dask.config.set({NANNY_ENV_TRIM: None}):
                self._cluster = LocalCluster(n_workers=n, threads_per_worker=1,
                                             processes=True, memory_limit=0,
                                             dashboard_address=None, **quiet)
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
