"""Results of a study on disk: one JSON file per finished job, written atomically.

A study is a list of jobs with stable ids. A job's rows go to ``rows/<id>.json``, written
to a temporary file in the same directory and renamed into place (``lowdisc.atomic``), so
an interrupted study never leaves a half-written row; images a job writes are written the
same way, before the row. The store is the single truth about what is finished, and a
rerun verifies what it keeps instead of trusting that a file exists: a job is finished
when its row file holds a non-empty JSON list of rows and every file the rows name
(``FILE_KEYS``: the EXRs, figures and arrays the job wrote) reads back completely
(``check``). Anything else (a row replaced or cut short, an image deleted or truncated)
makes the runner redo the job and say why in one line. Job ids hash the job's
configuration and ``STORE_PROTOCOL``, the version of the code's results: rows of an older
protocol are never taken as this one's. ``collect`` gathers the rows into
``results.json`` and ``results.csv`` for plotting and the report.

A run that is killed can leave the temporary file of the write it was doing
(``.<name>.<8 characters>.part``, ``atomic.TEMP_NAME``). A run removes such files at its
start, but only those untouched for ``STALE_TEMP_S`` seconds (a temporary file lives for
the seconds one write takes, so age tells a live write from a dead one).

One study runs into a folder at a time (``lock``: an advisory lock on ``LOCK_NAME``, which
the kernel releases when its process ends, however it ends): a second run started into
the same folder waits for the first, then keeps what it finished. Two runs at once had
both done every job and left timing groups whose rows came from both runs. On a file
system without locks the run says so and goes on unlocked.
"""

from __future__ import annotations

import contextlib
import csv
import hashlib
import json
import os
import time
from pathlib import Path

from .. import atomic, images
# re-exported: the study's modules (and older callers) write through these names
from ..atomic import write_bytes as atomic_write_bytes  # noqa: F401
from ..atomic import write_text as atomic_write_text

# Row keys that name files the row's job wrote, relative to the study directory (a value
# is one path, a list of paths, or None). A kept job is verified by reading them back, so
# a job that writes a file must name it under one of these keys.
FILE_KEYS = ("image", "figure", "count_map", "files")


# What a job's rows mean. It enters every job id (and is recorded in every row), so rows
# written under another protocol are neither reused nor collected. Bump it with any change
# to rendering, timing or scoring that changes results (another warm-up or timer, a new
# error measure, a fixed sampler or reference), so that a rerun in an old study directory
# renders anew instead of passing old rows off as new. (1: ids without a protocol; 3: the
# sobol sampler's default layout became "4d"; 4: lowdisc_direct draws a solid-angle or
# projected-solid-angle light sample's direction before its primitive choice.)
STORE_PROTOCOL = 4

# Age (seconds since last written) past which a temporary file is taken as left by a killed
# run; far longer than any one write takes.
STALE_TEMP_S = 600


# The study directory's lock file (``ResultStore.lock``).
LOCK_NAME = ".lowdisc-study.lock"

# Keys every row of a finished job has (the runner adds them): ``get`` checks them.
ROW_KEYS = ("job", "protocol", "timing_group", "timing_run")


class StoreError(ValueError):
    """A row file that cannot be used; ``str()`` is one line naming it."""


def files_of(rows: list[dict]) -> list[str]:
    """The files (relative paths, each once, in order) that ``rows`` name."""
    found: dict[str, None] = {}
    for row in rows:
        for key in FILE_KEYS:
            value = row.get(key)
            for rel in value if isinstance(value, list) else [value]:
                if rel:
                    found[str(rel)] = None
    return list(found)


def job_id(**fields) -> str:
    """Stable id of a job from its defining fields (order-independent) and the store
    protocol."""
    text = json.dumps({**fields, "protocol": STORE_PROTOCOL}, sort_keys=True, default=str)
    digest = hashlib.sha1(text.encode()).hexdigest()[:12]
    head = "-".join(str(fields[k]) for k in sorted(fields) if k in ("kind", "scene", "sampler"))
    return f"{head}-{digest}" if head else digest


def _holder(fd: int, wait_s: float = 1.0) -> str:
    """The process number on the first line of a held lock file. A holder writes it just
    after taking the lock (a new lock file is empty until then), so an empty file is read
    again for up to ``wait_s`` seconds; then "unknown"."""
    deadline = time.monotonic() + wait_s
    while True:
        first = os.pread(fd, 64, 0).decode(errors="replace").split("\n")[0].strip()
        if first or time.monotonic() >= deadline:
            return first or "unknown"
        time.sleep(0.02)


class ResultStore:
    """The rows of one study directory."""

    def __init__(self, root: Path):
        self.root = Path(root)
        self.rows_dir = self.root / "rows"

    def check_writable(self) -> None:
        """Raise OSError with a one-line reason unless the directory can be written."""
        try:
            atomic.probe_writable(self.rows_dir)
        except OSError as err:
            raise OSError(f"output directory {self.root} is not writable: "
                          f"{err.strerror or err}") from None

    def remove_stale_temporaries(self, older_than_s: float | None = None) -> list[Path]:
        """Remove temporary files of atomic writes that killed runs left in the study
        directory and its folders (one level down: rows/, images/, references/, ...),
        untouched for ``older_than_s`` seconds (default ``STALE_TEMP_S``); return them."""
        age = STALE_TEMP_S if older_than_s is None else older_than_s
        limit = time.time() - age
        removed = []
        for path in sorted([*self.root.glob(".*.part"), *self.root.glob("*/.*.part")]):
            if not atomic.TEMP_NAME.match(path.name):
                continue
            try:
                if path.is_file() and path.stat().st_mtime < limit:
                    path.unlink()
                    removed.append(path)
            except FileNotFoundError:   # a study running beside this one removed it first
                continue
        return removed

    @contextlib.contextmanager
    def lock(self, note=None):
        """Hold the study directory's lock while the block runs. If another run holds
        it, ``note(message)`` says so (naming its process) and the call waits for it;
        where the file system cannot lock, ``note`` says that and the block runs
        unlocked. ``check_writable`` first: the folder must exist."""
        import fcntl
        say = note or (lambda message: None)
        path = self.root / LOCK_NAME
        try:
            fd, writable = os.open(path, os.O_RDWR | os.O_CREAT, 0o666), True
        except PermissionError:
            # another user's lock file in a shared folder: flock works on a read-only
            # descriptor too (only the holder's process number is not written)
            fd, writable = os.open(path, os.O_RDONLY), False
        try:
            try:
                try:
                    fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
                except BlockingIOError:
                    say(f"lowdisc: waiting for the study running into {self.root} "
                        f"(process {_holder(fd)}) to finish; then the jobs it finished are "
                        "kept")
                    fcntl.flock(fd, fcntl.LOCK_EX)
            except OSError as err:            # e.g. ENOLCK: a file system without locks
                say(f"lowdisc: note: cannot lock {path} ({err.strerror or err}); do not run "
                    "two studies into this folder at once")
                yield self
                return
            if writable:
                # the number first, then the cut: a waiter reading the file meanwhile
                # finds this process's number on its first line, never an empty file
                mine = f"{os.getpid()}\n".encode()
                os.pwrite(fd, mine, 0)
                os.ftruncate(fd, len(mine))
            yield self
        finally:
            os.close(fd)                      # releases the lock

    def row_path(self, jid: str) -> Path:
        return self.rows_dir / f"{jid}.json"

    def put(self, jid: str, rows: list[dict]) -> None:
        """Record a finished job (a job may produce several rows, e.g. one per seed)."""
        if not (isinstance(rows, list) and rows and all(isinstance(r, dict) for r in rows)):
            # a row file without rows would read as broken, and the job be redone forever
            raise ValueError(f"job {jid} returned {rows!r}, not a non-empty list of rows")
        atomic_write_text(self.row_path(jid), json.dumps(rows, indent=1, default=float))

    def get(self, jid: str) -> list[dict]:
        """The rows of job ``jid``; StoreError (one line naming the file) unless its row
        file exists and holds a non-empty JSON list of rows."""
        path = self.row_path(jid)
        rel = path.relative_to(self.root)
        try:
            rows = json.loads(path.read_text())
        except FileNotFoundError:
            raise StoreError(f"{rel} is missing") from None
        except json.JSONDecodeError as err:
            raise StoreError(f"{rel} is not valid JSON ({err.msg}: line {err.lineno} "
                             f"column {err.colno})") from None
        except (OSError, UnicodeDecodeError) as err:
            raise StoreError(f"{rel} cannot be read ({err})") from None
        if not isinstance(rows, list):
            raise StoreError(f"{rel} holds a JSON {type(rows).__name__}, not a list of rows")
        if not rows:
            raise StoreError(f"{rel} holds no rows")
        if not all(isinstance(row, dict) for row in rows):
            raise StoreError(f"{rel} holds an entry that is not a row")
        # rows say whose they are (the runner writes ROW_KEYS into each):
        # a file copied over another, or edited down, is not this job's
        for row in rows:
            missing = [key for key in ROW_KEYS if key not in row]
            if missing:
                raise StoreError(f"{rel} holds a row without {missing[0]!r}")
            if row["job"] != jid:
                raise StoreError(f"{rel} holds rows of job {row['job']!r}, not of {jid}")
            if row["protocol"] != STORE_PROTOCOL:
                raise StoreError(f"{rel} holds rows of store protocol {row['protocol']!r}, "
                                 f"not {STORE_PROTOCOL}")
        return rows

    def check(self, jid: str) -> str | None:
        """None if job ``jid`` finished and everything it wrote is intact: its row file
        holds rows and every file they name reads back (EXRs and PNGs are decoded).
        Otherwise why not, one line naming the file ("rows/<id>.json is missing" for a
        job never run)."""
        return self.inspect(jid)[1]

    def inspect(self, jid: str) -> tuple[list[dict] | None, str | None]:
        """``(rows, None)`` for a finished job ``jid`` whose files are intact, else
        ``(None, why not)`` (``check``): one reading of its row file for both."""
        try:
            rows = self.get(jid)
        except StoreError as err:
            return None, str(err)
        for rel in files_of(rows):
            try:
                images.check_readable(self.root / rel)
            except images.ImageError as err:
                return None, f"{rel} {err.problem}"
        return rows, None

    def done(self, jid: str) -> bool:
        """Whether job ``jid`` finished with everything it wrote intact (see ``check``)."""
        return self.check(jid) is None

    def all_rows(self, jobs) -> list[dict]:
        """Rows of the finished jobs among ``jobs`` (ids). Their files are not read again:
        the runner has just verified them."""
        rows = []
        for jid in jobs:
            if self.row_path(jid).is_file():
                rows.extend(self.get(jid))
        return rows

    def collect(self, jobs) -> list[dict]:
        """Write results.json and results.csv from the finished rows of ``jobs`` (ids: a
        directory may also hold rows of other configurations); return them."""
        rows = self.all_rows(jobs)
        atomic_write_text(self.root / "results.json", json.dumps(rows, indent=1, default=float))
        fields: list[str] = []
        for row in rows:
            for key in row:
                if key not in fields:
                    fields.append(key)
        from io import StringIO
        buf = StringIO()
        writer = csv.DictWriter(buf, fieldnames=fields, extrasaction="ignore")
        writer.writeheader()
        for row in rows:
            writer.writerow({k: (json.dumps(v) if isinstance(v, (list, dict)) else v)
                             for k, v in row.items()})
        atomic_write_text(self.root / "results.csv", buf.getvalue())
        return rows
