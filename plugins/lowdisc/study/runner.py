"""Running a study: jobs in order, each recorded when finished, with a progress bar.

Jobs are plain records (id, part, description, a function to call). A job whose row file
exists is skipped, so an interrupted study resumes where it stopped; a job's images and
row are written atomically, so nothing half-written is taken as finished. Parts that need
another colour mode (mono for grey patterns, rgb for the coloured light scenes) switch the
Mitsuba variant between jobs, keeping the backend the user chose.

Every job's scenes are freed as soon as it ends (a cyclic collection after each job), so
that no finished scene stays registered with Mitsuba into the next job's trace (see
``lowdisc.tracing``). The objects alive when the run starts (modules, plugins) are frozen
out of the collector's reach for the run, which makes that collection take microseconds
instead of the ~80 ms of a full pass over Mitsuba's and matplotlib's objects.
"""

from __future__ import annotations

import gc
import sys
import time
from dataclasses import dataclass
from typing import Callable

from ..tracing import free_garbage
from .store import ResultStore


@dataclass
class Job:
    id: str
    part: str
    colour: str            # Mitsuba colour mode the job needs: "mono" or "rgb"
    description: str
    run: Callable[[str], list]   # called with the variant name; returns rows


class Progress:
    """A one-line progress bar on stderr (a plain log when stderr is not a terminal)."""

    def __init__(self, total: int, stream=sys.stderr, width: int = 28):
        self.total, self.stream, self.width = total, stream, width
        self.start = time.perf_counter()
        self.tty = hasattr(stream, "isatty") and stream.isatty()

    def show(self, done: int, text: str) -> None:
        frac = done / self.total if self.total else 1.0
        bar = "#" * int(frac * self.width)
        elapsed = time.perf_counter() - self.start
        line = (f"[{bar:<{self.width}}] {done:>4}/{self.total} {elapsed:6.1f}s  {text}")
        if self.tty:
            self.stream.write("\r" + line[:160].ljust(160))
        else:
            self.stream.write(line + "\n")
        self.stream.flush()

    def close(self) -> None:
        if self.tty:
            self.stream.write("\n")
            self.stream.flush()


def run_jobs(jobs: list[Job], store: ResultStore, variant_for: Callable[[str], str],
             progress: bool = True) -> dict:
    """Run every unfinished job; returns counts of run and skipped jobs."""
    bar = Progress(len(jobs)) if progress else None
    ran = skipped = 0
    gc.collect()
    gc.freeze()  # undone below; an exception leaves it frozen, which only keeps memory
    for i, job in enumerate(jobs):
        if store.done(job.id):
            skipped += 1
            if bar:
                bar.show(i + 1, f"done before: {job.description}")
            continue
        if bar:
            bar.show(i, job.description)
        variant = variant_for(job.colour)
        rows = job.run(variant)
        free_garbage()
        for row in rows:
            row.setdefault("job", job.id)
        store.put(job.id, rows)
        ran += 1
        if bar:
            bar.show(i + 1, job.description)
    gc.unfreeze()
    if bar:
        bar.close()
    return {"ran": ran, "skipped": skipped}
