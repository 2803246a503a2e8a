"""Running a study: jobs in timing groups, each job recorded when finished.

Jobs are plain records (id, part, description, a function to call). A job the store holds
as finished, with everything it wrote intact (``ResultStore.check``), is skipped, so an
interrupted study resumes where it stopped; a job kept from before but broken (its row
file or one of its images damaged or gone) is redone, with one line on stderr saying why.
Parts that need another colour mode (mono for grey patterns, rgb for the coloured light
scenes) switch the Mitsuba variant between jobs, keeping the backend the user chose.

**Timing groups.** The study compares times between samplers, and a time means something
only beside times measured on the same machine, under the same load, by the same process.
So the jobs whose times are compared with each other (one scene, size, spp and variant,
every sampler: a part sets ``Job.timing_group``) form one group, the unit of work of every
executor: a group runs whole, in one process, its jobs in a seeded shuffled order
(``group_order``: no sampler always runs first, on a cold cache, or after the same
neighbour), and each of its rows records the group, the group's run (``timing_run``, a
fresh token per run of the group) and where it ran (``lowdisc.timing.machine``: host,
CPU or GPU, Dr.Jit threads). A group of which only some jobs are finished (a run
interrupted inside it), or whose rows come from several runs (a run with other samplers
into the same folder redid some of its jobs), is redone whole on resume, so that the
times of a group always come from one run. A job without a group is compared with no
other and forms its own.

The executors: ``run_serial`` runs the groups one after another in this process (the
default); ``lowdisc.study.distributed`` sends each group to a Dask worker. Either way
rows reach the store only here, in the process that owns the study directory.

Every job's scenes are freed as soon as it ends (a cyclic collection after each job), so
that no finished scene stays registered with Mitsuba into the next job's trace (see
``lowdisc.tracing``). The objects alive when the run starts (modules, plugins) are frozen
out of the collector's reach for the run, which makes that collection take microseconds
instead of the ~80 ms of a full pass over Mitsuba's and matplotlib's objects.
"""

from __future__ import annotations

import gc
import hashlib
import re
import sys
import time
import uuid
from dataclasses import dataclass, field
from typing import Callable

from ..tracing import free_garbage
from . import store as result_store
from .store import ResultStore


# A render's fixed cost (scene load, trace, launches) in samples: ~0.15 s at the ~13 M
# samples/s of one core (the quick study's jobs, measured on a 2-core AMD EPYC).
RENDER_OVERHEAD = 2e6


def render_cost(renders: int, samples: int) -> float:
    """A job's rough cost in samples: ``renders`` renders of ``samples`` samples each."""
    return float(renders) * (RENDER_OVERHEAD + float(samples))


@dataclass(frozen=True)
class Need:
    """Work that several jobs share and that none of them times: a reference image cached
    in the study directory. ``make(variant)`` leaves it there (at once, if it is there
    already); the jobs that need it read it, and make it themselves if it is missing, so
    the serial runner never calls ``make``. An executor with several workers runs each
    need once, first, as its own task: otherwise two workers starting two groups of one
    scene would both render its reference."""
    key: str                     # one per cached file (its name, less the variant)
    colour: str                  # the colour mode it is made in, as a job's
    make: Callable[[str], object] = field(compare=False, hash=False)
    cost: float = 1.0            # as Job.cost (render_cost)


@dataclass
class Job:
    id: str
    part: str
    colour: str            # Mitsuba colour mode the job needs: "mono" or "rgb"
    description: str
    run: Callable[[str], list]   # called with the variant name; returns rows
    timing_group: str | None = None   # jobs whose times are compared (None: with no other)
    needs: tuple = ()      # Needs the job reads (made first where groups run in parallel)
    # A rough cost (``render_cost``): only its order matters, so that an executor with
    # several workers starts the longest groups first and no worker is left with a long
    # group at the end while the others idle.
    cost: float = 1.0


@dataclass
class Group:
    """Jobs whose times are compared with each other: they run together, in one process."""
    key: str                  # the jobs' timing_group, or the id of a job alone
    jobs: list = field(default_factory=list)

    @property
    def cost(self) -> float:
        return float(sum(job.cost for job in self.jobs))

    @property
    def needs(self) -> tuple:
        """The Needs of its jobs, each once, in the order first named."""
        return tuple(dict.fromkeys(n for job in self.jobs for n in job.needs))


# Row fields that depend on when and where a job ran (times, ratios of times, the machine),
# not on what it measured: two runs of one study agree on every other field, bit for bit.
TIMED_FIELDS = re.compile(r"time|warmup|compile|_over_generated$|^timing_run$|^host$|"
                          r"^device$|^jit_threads$")


def scores(rows: list[dict]) -> dict:
    """{(job, k): the k-th row of the job without its ``TIMED_FIELDS``}: what two runs of a
    study (serial or distributed, any machine) must agree on."""
    out, seen = {}, {}
    for row in rows:
        k = seen[row["job"]] = seen.get(row["job"], -1) + 1
        out[(row["job"], k)] = {f: v for f, v in row.items() if not TIMED_FIELDS.search(f)}
    return out


# The order of the jobs inside a group; fixed, so that a rerun visits them alike.
GROUP_ORDER_SEED = 1997


def timing_groups(jobs: list[Job]) -> list[Group]:
    """The jobs' timing groups, in the order of their first jobs."""
    groups: dict[str, Group] = {}
    for job in jobs:
        key = job.timing_group or job.id
        groups.setdefault(key, Group(key)).jobs.append(job)
    return list(groups.values())


def group_order(group: Group, seed: int = GROUP_ORDER_SEED) -> list[Job]:
    """The group's jobs in a seeded shuffled order (a hash of seed, group and job id)."""
    def rank(job):
        return hashlib.sha1(f"{seed}:{group.key}:{job.id}".encode()).digest()
    return sorted(group.jobs, key=rank)


def _annotate(rows, job: Job, group: Group, run_token: str, where: dict) -> None:
    if not isinstance(rows, list):
        return                       # the store refuses it, naming the job
    for row in rows:
        if isinstance(row, dict):
            row.setdefault("job", job.id)
            row["protocol"] = result_store.STORE_PROTOCOL   # which code's results
            row["timing_group"] = group.key
            row["timing_run"] = run_token
            row.update(where)


def run_group(group: Group, variant_for: Callable[[str], str],
              on_job: Callable | None = None, before_job: Callable | None = None
              ) -> dict[str, list]:
    """Run one timing group in this process; {job id: rows}. ``before_job(job)`` is called
    as each job starts, ``on_job(job, rows)`` as it finishes (the serial executor stores
    it there and then)."""
    from .. import timing
    token = uuid.uuid4().hex[:12]
    results = {}
    for job in group_order(group):
        if before_job is not None:
            before_job(job)
        variant = variant_for(job.colour)
        rows = job.run(variant)
        free_garbage()
        _annotate(rows, job, group, token, timing.machine())
        results[job.id] = rows
        if on_job is not None:
            on_job(job, rows)
    return results


def make_need(need: Need, variant_for: Callable[[str], str]) -> None:
    """Make one Need in this process (in its colour mode's variant), then free its scene."""
    need.make(variant_for(need.colour))
    free_garbage()


def run_serial(groups: list[Group], store: ResultStore, variant_for, started, finished):
    """The default executor: every group in this process, one after another."""
    for group in groups:
        def store_job(job, rows):
            store.put(job.id, rows)
            finished(job)
        run_group(group, variant_for, on_job=store_job, before_job=started)


class Progress:
    """A one-line progress bar on stderr; when stderr is not a terminal, a plain log of
    one line per count reached (a job's start, which the bar shows, is left out there)."""

    def __init__(self, total: int, stream=sys.stderr, width: int = 28):
        self.total, self.stream, self.width = total, stream, width
        self.start = time.perf_counter()
        self.tty = hasattr(stream, "isatty") and stream.isatty()
        self.logged = -1

    def show(self, done: int, text: str) -> None:
        if not self.tty:
            if done <= self.logged:
                return
            self.logged = done
        frac = done / self.total if self.total else 1.0
        bar = "#" * int(frac * self.width)
        elapsed = time.perf_counter() - self.start
        line = (f"[{bar:<{self.width}}] {done:>4}/{self.total} {elapsed:6.1f}s  {text}")
        if self.tty:
            self.stream.write("\r" + line[:160].ljust(160))
        else:
            self.stream.write(line + "\n")
        self.stream.flush()

    def note(self, text: str) -> None:
        """A line of its own (on a terminal it replaces the bar, which the next show
        redraws)."""
        if self.tty:
            self.stream.write("\r" + " " * 160 + "\r")
        self.stream.write(text + "\n")
        self.stream.flush()

    def close(self) -> None:
        if self.tty:
            self.stream.write("\n")
            self.stream.flush()


def run_jobs(jobs: list[Job], store: ResultStore, variant_for: Callable[[str], str],
             progress: bool = True, executor: Callable | None = None) -> dict:
    """Run every unfinished timing group (``executor``: ``run_serial`` by default, or
    ``distributed.DaskExecutor(...)``); returns counts of jobs run and skipped."""
    bar = Progress(len(jobs)) if progress else None

    def note(message):
        if bar:
            bar.note(message)
        else:
            print(message, file=sys.stderr)
    todo, skipped = [], 0
    for group in timing_groups(jobs):
        found = {job.id: store.inspect(job.id) for job in group.jobs}
        problems = {jid: problem for jid, (_, problem) in found.items()}
        missing = [job for job in group.jobs if problems[job.id] is not None]
        if not missing:
            # the runs (timing_run tokens) the group's kept rows come from
            runs = {row["timing_run"] for rows, _ in found.values() for row in rows}
            if len(runs) == 1:
                skipped += len(group.jobs)
                continue
            # every job kept, but from several runs of the group (its jobs redone by a
            # study with other samplers into this folder since): its times would be
            # compared across runs
            note(f"lowdisc: redoing timing group {group.key!r} whole: its rows come from "
                 f"{len(runs)} runs of the group (a run with other options into this "
                 "folder redid some of its jobs), and its times are compared only within "
                 "one run")
            todo.append(group)
            continue
        kept = len(group.jobs) - len(missing)
        whole = (f"timing group {group.key!r} whole: its times are compared only within "
                 "one run of the group")
        broken = [job for job in missing if store.row_path(job.id).exists()]
        for k, job in enumerate(broken):           # kept from before, but broken
            note(f"lowdisc: redoing {job.id}: {problems[job.id]}"
                 + (f"; and with it its {whole}" if kept and k == 0 else ""))
        if kept and not broken:                    # a run stopped inside the group
            note(f"lowdisc: redoing {whole} ({kept} of its {len(group.jobs)} jobs were "
                 "finished)")
        todo.append(group)
    done = [skipped]
    if bar and skipped:
        bar.show(skipped, f"{skipped} jobs done before")

    def started(job):
        if bar:
            bar.show(done[0], job.description)

    def finished(job):
        done[0] += 1
        if bar:
            bar.show(done[0], job.description)
    gc.collect()
    gc.freeze()  # undone below; an exception leaves it frozen, which only keeps memory
    (executor or run_serial)(todo, store, variant_for, started, finished)
    gc.unfreeze()
    if bar:
        bar.close()
    return {"ran": done[0] - skipped, "skipped": skipped, "groups": len(todo)}
