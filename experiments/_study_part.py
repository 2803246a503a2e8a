"""Shared runner of the per-table experiment scripts: one part of ``lowdisc study``.

Each script in this folder named after a table or figure of the paper runs the study
part that makes it, at the paper's size (``--full``) unless ``--quick`` is given, into its
own output folder (``results/<script name>``), and prints where the report is. Any other
option is passed on to ``lowdisc study`` (``--samplers``, ``--spp``, ``--seeds``,
``--size``, ``--variant``, ...). The data, plots and report are those of the study: rows
already in the output folder are kept and skipped, so an interrupted run resumes.
"""

from __future__ import annotations

import sys
from pathlib import Path


def run_part(part: str, name: str, argv=None) -> int:
    here = Path(__file__).resolve().parent
    sys.path.insert(0, str(here.parent / "plugins"))  # also works without installation
    from lowdisc.cli import main

    args = list(sys.argv[1:] if argv is None else argv)
    if "-h" in args or "--help" in args:
        print(f"{name}.py runs `lowdisc study --full --parts {part}` into "
              f"results/{name}/ (--quick: the quick study's size instead of --full; --out "
              "another folder); its other options are lowdisc study's:\n")
    size = [] if "--quick" in args else ["--full"]
    args = [a for a in args if a != "--quick"]
    if "--parts" in args or any(a.startswith("--parts=") for a in args):
        print(f"{name}: this script runs the part {part!r} only; use `lowdisc study "
              f"--parts ...` for others", file=sys.stderr)
        return 2
    if "--out" not in args and not any(a.startswith("--out=") for a in args):
        args += ["--out", str(here.parent / "results" / name)]
    return main(["study", *size, "--parts", part, *args])
