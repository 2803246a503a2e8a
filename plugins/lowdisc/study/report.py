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


def _where_timed(rows) -> str:
    """The report's word on its times: compared only within a timing group, and where the
    groups ran."""
    groups = {r.get("timing_group") for r in rows if r.get("timing_group")}
    machines = sorted({(r.get("host"), r.get("device"), r.get("jit_threads")) for r in rows
                       if r.get("host")}, key=str)
    where = "; ".join(f"{h} ({d}, {t} Dr.Jit threads)" for h, d, t in machines) or "unrecorded"
    text = (f"Times are compared only within a timing group (the jobs of one scene, size, "
            f"spp and variant, every sampler: run whole, in one process, in a seeded "
            f"shuffled order; {len(groups)} groups here). Errors do not depend on where a "
            f"job ran. Measured on: {where}.")
    if len(machines) > 1:
        text += (" The groups ran on more than one machine or thread count: times of "
                 "different groups (a curve's points at different spp, say) are not "
                 "comparable with each other here.")
    return text


def write_report(config, rows, out_dir) -> Path:
    out_dir = Path(out_dir)
    doc = Document(f"lowdisc study ({config.name})")
    doc.para(f"Generated {datetime.datetime.now().strftime('%Y-%m-%d %H:%M')} on "
             f"{platform.node()} ({platform.machine()}, {os.cpu_count()} CPUs). "
             f"Data: `results.json`, `results.csv` ({len(rows)} rows).")
    doc.para(_where_timed(rows))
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
