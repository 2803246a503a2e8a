"""The study report: each part's section (tables, plots, findings in words), from results
rows only.

Everything here reads the rows that the jobs wrote (``results.json``), so a report can be
rebuilt, or re-plotted, without rendering again (``write_report``). Each part of the study
writes its own section (its module's ``report``, in the ``parts`` registry; shared helpers
in ``reporting``); parts without rows leave theirs out, and their findings are gathered in
one list at the top.
"""

from __future__ import annotations

import datetime
import os
import platform
from pathlib import Path

from . import parts
from .document import Document
from .store import atomic_write_text


def write_report(config, rows, out_dir) -> Path:
    out_dir = Path(out_dir)
    doc = Document(f"lowdisc study ({config.name})")
    doc.para(f"Generated {datetime.datetime.now().strftime('%Y-%m-%d %H:%M')} on "
             f"{platform.node()} ({platform.machine()}, {os.cpu_count()} CPUs). "
             f"Data: `results.json`, `results.csv` ({len(rows)} rows).")
    findings = []
    for name, part in parts.registry().items():
        if name in config.parts:
            findings += part.report(doc, config, rows, out_dir)
    if findings:
        doc.blocks.insert(1, ("h", 2, "Findings"))
        doc.blocks.insert(2, ("ul", findings))
    atomic_write_text(out_dir / "report.md", doc.markdown())
    atomic_write_text(out_dir / "report.html", doc.html())
    return out_dir / "report.md"
