"""What a Dask LocalCluster buys the study on one machine, measured side by side.

Runs one study configuration (the quick study by default; any ``lowdisc study`` options
after ``--``) several ways, each from an empty study folder, in one run on this machine,
and reports wall times and their ratios:

- ``serial-1``: in-process, one Dr.Jit thread (``--jit-threads 1``);
- ``cluster-2x1``: a LocalCluster of 2 worker processes, one Dr.Jit thread each
  (``--workers 2 --jit-threads 1``);
- ``serial-all``: in-process with Dr.Jit's default, every core (the default study);
- ``cluster-2xall``: 2 workers with every core each (``--jit-threads <cores>``): the
  oversubscription that one worker per machine avoids.

A first, untimed run fills Dr.Jit's kernel cache, so that no configuration pays the
compilation for the others (``--no-warm-up`` when it is warm already). With ``--rounds
R`` the configurations run R times in a rotated order; the table gives each configuration's
median time and the median over rounds of its ratio to the same round's ``serial-1``
(paired: both ran under the same load, which on a shared machine drifts between rounds). Every
run's scores (RMSE, discrepancy: ``runner.scores``) are checked equal, bit for bit, to
those of the first run with the same Dr.Jit thread count: where a job ran does not change
what it measured. Across thread counts the largest relative difference is reported
instead. Mitsuba's ``orthogonal`` renders 289 samples per pixel for 256, so a pixel's
samples straddle the LLVM backend's work blocks and the order of the float additions into
it follows the threads (about 1e-7 relative; with several threads it changes from run to
run, which the report names); every other score is bit-stable.

    .venv/bin/python experiments/bench_distributed.py [--rounds R] [--out DIR] [-- study options]
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _bench import cores, cpu_name  # noqa: E402



def configurations() -> dict[str, list[str]]:
    n = str(cores())
    return {"serial-1": ["--jit-threads", "1"],
            "cluster-2x1": ["--workers", "2", "--jit-threads", "1"],
            "serial-all": [],
            "cluster-2xall": ["--workers", "2", "--jit-threads", n]}


def run_study(out: Path, options: list[str]) -> float:
    start = time.perf_counter()
    subprocess.run([sys.executable, "-m", "lowdisc", "study", "--out", str(out), "--quiet",
                    *options], check=True, stdout=subprocess.DEVNULL)
    return time.perf_counter() - start


def scores(out: Path) -> dict:
    from lowdisc.study.runner import scores as row_scores
    return row_scores(json.loads((out / "results.json").read_text()))


def differences(a: dict, b: dict) -> list[str]:
    """Where two runs' scores differ: missing rows, or fields with their two values."""
    out = [f"{key}: only in one run" for key in a.keys() ^ b.keys()]
    for key in a.keys() & b.keys():
        out += [f"{key} {f}: {a[key].get(f)!r} != {b[key].get(f)!r}"
                for f in a[key].keys() | b[key].keys() if a[key].get(f) != b[key].get(f)]
    return out


def threads_of(options: list[str]) -> str:
    return options[options.index("--jit-threads") + 1] if "--jit-threads" in options \
        else str(cores())


def largest_relative_difference(a: dict, b: dict) -> float:
    worst = 0.0
    for key in a.keys() & b.keys():
        for f, v in a[key].items():
            w = b[key].get(f)
            if isinstance(v, float) and isinstance(w, float) and v != w:
                worst = max(worst, abs(v - w) / max(abs(v), abs(w)))
    return worst


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--rounds", type=int, default=1)
    p.add_argument("--out", default="results/bench_distributed")
    p.add_argument("--only", help="comma-separated configurations (default: all)")
    p.add_argument("--no-warm-up", action="store_true",
                   help="skip the untimed first run (Dr.Jit's kernel cache is warm)")
    p.add_argument("study", nargs=argparse.REMAINDER, help="-- then lowdisc study options")
    args = p.parse_args()
    study = [a for a in args.study if a != "--"]
    chosen = configurations()
    if args.only:
        chosen = {k: chosen[k] for k in args.only.split(",")}
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    scratch = Path(tempfile.mkdtemp(prefix="bench-distributed-"))
    try:
        warm = None
        if not args.no_warm_up:
            warm = run_study(scratch / "warm-up", study)
            print(f"warm-up (fills the kernel cache): {warm:.1f} s", flush=True)
        reference: dict[str, dict] = {}       # Dr.Jit threads -> the first run's scores
        differing: dict[str, tuple] = {}
        across = 0.0
        times: dict[str, list[float]] = {k: [] for k in chosen}
        names = list(chosen)
        for r in range(args.rounds):
            for name in names[r % len(names):] + names[:r % len(names)]:
                folder = scratch / f"{name}-{r}"
                t = run_study(folder, study + chosen[name])
                mine = scores(folder)
                threads = threads_of(chosen[name])
                for other, theirs in reference.items():
                    if other != threads:
                        across = max(across, largest_relative_difference(mine, theirs))
                diff = differences(mine, reference.setdefault(threads, mine))
                if diff:    # reported, and the run kept for a look, not fatal
                    kept = out / f"differing-{name}-{r}"
                    shutil.rmtree(kept, ignore_errors=True)
                    shutil.copytree(folder, kept)
                    differing[name] = (len(diff), diff[:3], str(kept))
                    print(f"{name}: {len(diff)} scores differ from the first run with "
                          f"{threads} Dr.Jit threads (kept in {kept}), e.g. "
                          + "; ".join(diff[:3]), flush=True)
                shutil.rmtree(folder)
                times[name].append(t)
                print(f"round {r + 1}: {name}: {t:.1f} s", flush=True)
    finally:
        shutil.rmtree(scratch, ignore_errors=True)
    med = {k: statistics.median(v) for k, v in times.items()}
    base = med.get("serial-1")
    # each round's ratio to that round's serial-1 (side by side, under the same load),
    # and their median: steadier than a ratio of medians on a shared machine
    paired = {k: [t / s for t, s in zip(v, times["serial-1"])] for k, v in times.items()
              if "serial-1" in times}
    lines = [f"# The study on a LocalCluster against in-process",
             "",
             f"Machine: {cpu_name()}, {cores()} cores; study options: "
             f"`{' '.join(study) or '(the quick study)'}`; median of {args.rounds} "
             f"round(s), each configuration from an empty study folder, "
             + (f"after a warm-up run that filled the kernel cache ({warm:.1f} s). "
                if warm is not None else "on a warm kernel cache. ")
             + ("Scores bit-identical between runs of the same Dr.Jit thread count"
                if not differing else
                "Scores differ from the first run of the same thread count in "
                + ", ".join(f"{k} ({v[0]} fields, e.g. {v[1][0]})" for k, v in differing.items()))
             + f"; across thread counts they differ by at most {across:.1e} relative.",
             "",
             "| configuration | options | wall time (s), median | per round | / serial-1 "
             "(median of the rounds' ratios) | per round | / serial-all |",
             "|---|---|---|---|---|---|---|"]
    for name, t in med.items():
        r1 = f"{statistics.median(paired[name]):.2f}" if name in paired else "-"
        each = ", ".join(f"{x:.2f}" for x in paired.get(name, [])) or "-"
        ra = f"{t / med['serial-all']:.2f}" if "serial-all" in med else "-"
        lines.append(f"| {name} | `{' '.join(chosen[name]) or '(default)'}` | {t:.1f} | "
                     + ", ".join(f"{x:.1f}" for x in times[name])
                     + f" | {r1} | {each} | {ra} |")
    text = "\n".join(lines) + "\n"
    (out / "bench_distributed.md").write_text(text)
    (out / "bench_distributed.json").write_text(json.dumps(
        {"times": times, "median": med, "ratio_to_serial_1": paired, "study": study,
         "cores": cores(),
         "cpu": cpu_name(), "warm_up_s": warm, "across_threads_max_rel": across},
        indent=1))
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
