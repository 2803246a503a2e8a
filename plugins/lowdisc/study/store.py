"""Results of a study on disk: one JSON file per finished job, written atomically.

A study is a list of jobs with stable ids. A job counts as finished exactly when its row
file ``rows/<id>.json`` exists: rows are written to a temporary file in the same directory
and renamed into place (``os.replace`` is atomic on POSIX), so an interrupted study never
leaves a half-written row that a resumed run would take as finished. Images a job writes
are written the same way, before the row. ``collect`` gathers the rows into
``results.json`` and ``results.csv`` for plotting and the report.
"""

from __future__ import annotations

import csv
import hashlib
import json
from pathlib import Path

from ..atomic import write_bytes as atomic_write_bytes, write_text as atomic_write_text


def job_id(**fields) -> str:
    """Stable id of a job from its defining fields (order-independent)."""
    text = json.dumps(fields, sort_keys=True, default=str)
    digest = hashlib.sha1(text.encode()).hexdigest()[:12]
    head = "-".join(str(fields[k]) for k in sorted(fields) if k in ("kind", "scene", "sampler"))
    return f"{head}-{digest}" if head else digest


class ResultStore:
    """The rows of one study directory."""

    def __init__(self, root: Path):
        self.root = Path(root)
        self.rows_dir = self.root / "rows"

    def check_writable(self) -> None:
        """Raise OSError with a one-line reason unless the directory can be written."""
        try:
            self.rows_dir.mkdir(parents=True, exist_ok=True)
            probe = self.rows_dir / ".write-test"
            atomic_write_text(probe, "ok")
            probe.unlink()
        except OSError as err:
            raise OSError(f"output directory {self.root} is not writable: "
                          f"{err.strerror or err}") from None

    def row_path(self, jid: str) -> Path:
        return self.rows_dir / f"{jid}.json"

    def done(self, jid: str) -> bool:
        return self.row_path(jid).is_file()

    def put(self, jid: str, rows: list[dict]) -> None:
        """Record a finished job (a job may produce several rows, e.g. one per seed)."""
        atomic_write_text(self.row_path(jid), json.dumps(rows, indent=1, default=float))

    def get(self, jid: str) -> list[dict]:
        return json.loads(self.row_path(jid).read_text())

    def all_rows(self, jobs=None) -> list[dict]:
        """Rows of every finished job, or of the finished ones among ``jobs`` (ids)."""
        rows = []
        if jobs is None:
            paths = sorted(self.rows_dir.glob("*.json"))
        else:
            paths = [self.row_path(j) for j in jobs if self.done(j)]
        for path in paths:
            rows.extend(json.loads(path.read_text()))
        return rows

    def collect(self, jobs=None) -> list[dict]:
        """Write results.json and results.csv from the finished rows (of ``jobs`` if
        given: a directory may also hold rows of other configurations); return them."""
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
