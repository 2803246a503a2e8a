"""Running a study: jobs in order, each recorded when finished, with a progress bar.

Jobs are plain records (id, part, description, a function to call). A job the store holds
as finished, with everything it wrote intact (``ResultStore.check``), is skipped, so an
interrupted study resumes where it stopped; a job kept from before but broken (its row
file or one of its images damaged or gone) is redone, with one line on stderr saying why.
Parts that need another colour mode (mono for grey patterns, rgb for the coloured light
scenes) switch the Mitsuba variant between jobs, keeping the backend the user chose.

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
from . import store as result_store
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
             progress: bool = True) -> dict:
    """Run every unfinished job; returns counts of run and skipped jobs."""
    bar = Progress(len(jobs)) if progress else None
    ran = skipped = 0
    gc.collect()
    gc.freeze()  # undone below; an exception leaves it frozen, which only keeps memory
    for i, job in enumerate(jobs):
        problem = store.check(job.id)
        if problem is None:
            skipped += 1
            if bar:
                bar.show(i + 1, f"done before: {job.description}")
            continue
        if store.row_path(job.id).exists():     # kept from before, but broken
            message = f"lowdisc: redoing {job.id}: {problem}"
            if bar:
                bar.note(message)
            else:
                print(message, file=sys.stderr)
        if bar:
            bar.show(i, job.description)
        variant = variant_for(job.colour)
        rows = job.run(variant)
        free_garbage()
        for row in rows:
            row.setdefault("job", job.id)
            row["protocol"] = result_store.STORE_PROTOCOL   # which code's results
        store.put(job.id, rows)
        ran += 1
        if bar:
            bar.show(i + 1, job.description)
    gc.unfreeze()
    if bar:
        bar.close()
    return {"ran": ran, "skipped": skipped}
