"""Compare two study output folders: are their results the same, timings aside?

A refactoring of the study must not change what it computes. Run the same small study on
the code before and after (``lowdisc study ... --out A`` from a checkout of the old commit,
``--out B`` from the new one) and then

    .venv/bin/python experiments/compare_studies.py A B

It checks that both have the same row files (``rows/*.json``: one per job id), that every
row of ``results.json`` matches its counterpart (the same job's row of the same rank) field
for field except the fields that depend on when and where a job ran (the study's
``runner.TIMED_FIELDS``: times and their ratios, the run token, the machine), naming the
fields that differ, and that every EXR under ``images/`` and ``references/`` is the same
bit for bit. Exits 0 when identical, 1 with a list of differences otherwise.
"""

from __future__ import annotations

import hashlib
import json
import sys
from pathlib import Path


# at most this many rows are listed per kind of difference
_SHOWN = 10


def _files(root: Path, pattern: str) -> dict[str, str]:
    return {str(p.relative_to(root)): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(root.glob(pattern))}


def compare(a: Path, b: Path) -> list[str]:
    problems = []
    rows_a, rows_b = _files(a, "rows/*.json"), _files(b, "rows/*.json")
    for name in sorted(set(rows_a) ^ set(rows_b)):
        problems.append(f"row file only in {a if name in rows_a else b}: {name}")
    from lowdisc.study.runner import scores
    res_a = json.loads((a / "results.json").read_text())
    res_b = json.loads((b / "results.json").read_text())
    res_a = res_a["rows"] if isinstance(res_a, dict) else res_a
    res_b = res_b["rows"] if isinstance(res_b, dict) else res_b
    if len(res_a) != len(res_b):
        problems.append(f"results.json: {len(res_a)} rows against {len(res_b)}")
    sa, sb = scores(res_a), scores(res_b)
    for here, there, where in ((sa, sb, a), (sb, sa, b)):
        only = sorted(set(here) - set(there))
        problems += [f"row {k} of job {job} is only in {where}" for job, k in only[:_SHOWN]]
        if len(only) > _SHOWN:
            problems.append(f"... and {len(only) - _SHOWN} more rows only in {where}")
    absent = "<absent>"

    def text(value):
        return json.dumps(value, sort_keys=True)

    def differing(ra, rb):     # compared as JSON text: a NaN equals a NaN; 1 and 1.0 differ
        return sorted(f for f in set(ra) | set(rb)
                      if text(ra.get(f, absent)) != text(rb.get(f, absent)))
    unequal = [k for k in sorted(set(sa) & set(sb)) if differing(sa[k], sb[k])]
    for key in unequal[:_SHOWN]:
        ra, rb = sa[key], sb[key]
        fields = differing(ra, rb)
        shown = "; ".join(f"{f}: {ra.get(f, absent)!r} against {rb.get(f, absent)!r}"
                          for f in fields[:4])
        problems.append(f"row {key[1]} of job {key[0]} differs in {len(fields)} field(s): "
                        f"{shown[:400]}")
    if len(unequal) > _SHOWN:
        problems.append(f"... and {len(unequal) - _SHOWN} more rows that differ")
    for sub in ("images", "references"):
        ea, eb = _files(a, f"{sub}/**/*.exr"), _files(b, f"{sub}/**/*.exr")
        for name in sorted(set(ea) | set(eb)):
            if ea.get(name) != eb.get(name):
                problems.append(f"{name}: " + ("missing in one" if name not in ea or name not in eb
                                                else "differs"))
    return problems


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if len(argv) != 2:
        print(__doc__.split("\n\n")[1].strip(), file=sys.stderr)
        return 2
    a, b = map(Path, argv)
    problems = compare(a, b)
    n_rows = len(list(a.glob("rows/*.json")))
    n_exr = len(list(a.glob("images/**/*.exr"))) + len(list(a.glob("references/**/*.exr")))
    for p in problems:
        print(p)
    print(f"{'identical' if not problems else f'{len(problems)} difference(s)'}: "
          f"{n_rows} row files, {n_exr} EXRs compared")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
