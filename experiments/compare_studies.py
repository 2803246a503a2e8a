"""Compare two study output folders: are their results the same, timings aside?

A refactoring of the study must not change what it computes. Run the same small study on
the code before and after (``lowdisc study ... --out A`` from a checkout of the old commit,
``--out B`` from the new one) and then

    python experiments/compare_studies.py A B

It checks that both have the same row files (``rows/*.json``: one per job id), that every
row of ``results.json`` matches its counterpart field for field except timing fields
(``_TIMING_WORDS``: times and their ratios, which vary run to run) and that every EXR under
``images/`` and ``references/`` is the same bit for bit. Exits 0 when identical, 1 with a
list of differences otherwise.
"""

from __future__ import annotations

import hashlib
import json
import sys
from pathlib import Path


# Fields that are measured times, or ratios of them, and so differ between any two runs.
_TIMING_WORDS = ("time", "compile", "warmup", "table_over_generated")


def _timing(key: str) -> bool:
    return any(word in key for word in _TIMING_WORDS)


def _row_key(row: dict) -> str:
    # a job writes one or more rows; its id and the row's seed (or index) identify it
    return json.dumps({k: v for k, v in sorted(row.items()) if not _timing(k)}, sort_keys=True)


def _files(root: Path, pattern: str) -> dict[str, str]:
    return {str(p.relative_to(root)): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(root.glob(pattern))}


def compare(a: Path, b: Path) -> list[str]:
    problems = []
    rows_a, rows_b = _files(a, "rows/*.json"), _files(b, "rows/*.json")
    for name in sorted(set(rows_a) ^ set(rows_b)):
        problems.append(f"row file only in {a if name in rows_a else b}: {name}")
    res_a = json.loads((a / "results.json").read_text())
    res_b = json.loads((b / "results.json").read_text())
    res_a = res_a["rows"] if isinstance(res_a, dict) else res_a
    res_b = res_b["rows"] if isinstance(res_b, dict) else res_b
    keys_a = sorted(_row_key(r) for r in res_a)
    keys_b = sorted(_row_key(r) for r in res_b)
    if len(res_a) != len(res_b):
        problems.append(f"results.json: {len(res_a)} rows against {len(res_b)}")
    for k in sorted(set(keys_a) - set(keys_b))[:10]:
        problems.append(f"row in {a} without an equal one in {b}: {k[:300]}")
    for k in sorted(set(keys_b) - set(keys_a))[:10]:
        problems.append(f"row in {b} without an equal one in {a}: {k[:300]}")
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
