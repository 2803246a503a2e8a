"""``sequences.points`` on its backends, side by side in one run: the Dr.Jit kernel against
numpy for every family and scramble, and Sobol-Owen against SciPy's scrambled Sobol.

Each case: the first Dr.Jit call (trace, compile, run; timed on its own) from an empty
kernel cache (a fresh ``$HOME`` for this process, unless ``--warm-cache``), then the median
of ``--repeats`` warm calls of each form (after one warm-up; the kernel is compiled once,
the seed is a kernel argument). Every timed call returns the finished numpy float64
(n, dim) array. The drjit and numpy results are checked equal bit for bit. N = 2^22 in 2D
(``--log-n``), except the cases of ``SMALLER_N``, whose numpy form would take tens of
seconds per call there. (Issue 2's ``bench_sequences.py`` times the per-pixel kernels;
this one the analysis API that serves points from them.)

    python experiments/bench_points.py [--repeats 5] [--log-n 22] [--out results/bench_points]
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
import warnings
from pathlib import Path

# numpy's per-digit hashing of Halton's exact Owen scramble and digit permutation: ~20x
# slower than the other cases, so measured at 2^20 to keep the run short
SMALLER_N = {("halton", "owen"): 20, ("halton", "permute"): 20}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--log-n", type=int, default=22)
    ap.add_argument("--warm-cache", action="store_true",
                    help="keep Dr.Jit's on-disk kernel cache (first calls then load, not compile)")
    ap.add_argument("--out", default="results/bench_points")
    args = ap.parse_args(argv)
    out = Path(args.out).resolve()
    if not args.warm_cache:
        # Dr.Jit keeps compiled kernels in ~/.drjit: a fresh HOME before drjit is imported
        # makes every first call a real compilation
        os.environ["HOME"] = tempfile.mkdtemp(prefix="bench_points_home_")
    import numpy as np
    from scipy.stats import qmc
    sys.path.insert(0, str(Path(__file__).parent))
    from _bench import cores, cpu_name, median_time

    from lowdisc import sequences
    from lowdisc.sequences import lattice
    kind = sequences.backend("drjit")
    rows = []

    def record(name, scramble, n, form, first, warm):
        rows.append({"sequence": name, "scramble": scramble, "n": n, "form": form,
                     "first_s": first, "warm_s": warm, "points_per_s": n / warm})

    def points(name, n, scramble, backend):
        return lambda: sequences.points(name, n, 2, scramble=scramble, seed=7, backend=backend)

    n = 1 << args.log_n
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        t0 = time.perf_counter()
        qmc.Sobol(d=2, scramble=True, seed=1).random(n)
        first = time.perf_counter() - t0
        warm = median_time(lambda: qmc.Sobol(d=2, scramble=True, seed=1).random(n), args.repeats)
    record("scipy Sobol", "scrambled (LMS + shift)", n, "scipy", first, warm)
    for name in sequences.NAMES:
        for scramble in sequences.record(name).scrambles:
            m = 1 << min(SMALLER_N.get((name, scramble), args.log_n), args.log_n)
            if name == "lattice":
                lattice.best_generator(m)   # the generator search is cached, not timed
            t0 = time.perf_counter()
            got = points(name, m, scramble, "drjit")()
            first = time.perf_counter() - t0
            warm = median_time(points(name, m, scramble, "drjit"), args.repeats)
            want = points(name, m, scramble, "numpy")()
            if not np.array_equal(got, want):
                raise SystemExit(f"{name} {scramble}: the drjit and numpy points differ")
            del got
            record(name, scramble, m, f"drjit-{kind}", first, warm)
            t0 = time.perf_counter()
            points(name, m, scramble, "numpy")()
            first = time.perf_counter() - t0
            warm = median_time(points(name, m, scramble, "numpy"), args.repeats, warmup=False)
            record(name, scramble, m, "numpy", first, warm)
            jit, host = rows[-2], rows[-1]
            print(f"{name:<10} {scramble:<8} 2^{m.bit_length() - 1}: drjit first "
                  f"{jit['first_s'] * 1e3:7.1f} ms, warm {jit['warm_s'] * 1e3:7.1f} ms "
                  f"({jit['points_per_s'] / 1e6:6.1f} Mpts/s); numpy {host['warm_s'] * 1e3:8.1f} ms "
                  f"({host['points_per_s'] / 1e6:6.1f} Mpts/s); x{host['warm_s'] / jit['warm_s']:.1f}",
                  flush=True)
    scipy_row = rows[0]
    by = {(r["sequence"], r["scramble"], r["form"]): r for r in rows}
    sobol_jit = by[("sobol", "owen", f"drjit-{kind}")]
    sobol_np = by[("sobol", "owen", "numpy")]
    print(f"sobol owen 2^{args.log_n}: drjit {sobol_jit['warm_s'] * 1e3:.1f} ms, numpy "
          f"{sobol_np['warm_s'] * 1e3:.1f} ms, scipy {scipy_row['warm_s'] * 1e3:.1f} ms: "
          f"drjit is x{scipy_row['warm_s'] / sobol_jit['warm_s']:.2f} scipy's speed")

    machine = f"{cpu_name()}, {cores()} CPUs, Dr.Jit backend {kind}, numpy {np.__version__}"
    out.mkdir(parents=True, exist_ok=True)
    (out / "bench_points.json").write_text(json.dumps(
        {"machine": machine, "repeats": args.repeats, "cold_cache": not args.warm_cache,
         "rows": rows}, indent=1))
    lines = [f"Machine: {machine}; 2D points, float64; warm: median of {args.repeats} after a "
             f"warm-up; first: the first call ({'empty' if not args.warm_cache else 'warm'} "
             "kernel cache).", "",
             "| sequence | scramble | N | form | first call ms | warm ms | Mpoints/s | "
             "numpy time / this |", "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        base = by.get((r["sequence"], r["scramble"], "numpy"), scipy_row)
        lines.append(f"| {r['sequence']} | {r['scramble']} | 2^{r['n'].bit_length() - 1} | "
                     f"{r['form']} | {r['first_s'] * 1e3:.1f} | {r['warm_s'] * 1e3:.1f} | "
                     f"{r['points_per_s'] / 1e6:.1f} | {base['warm_s'] / r['warm_s']:.2f} |")
    lines.append("")
    lines.append(f"Sobol-Owen 2^{args.log_n}, drjit against SciPy's scrambled Sobol: "
                 f"x{scipy_row['warm_s'] / sobol_jit['warm_s']:.2f} the speed (warm).")
    (out / "bench_points.md").write_text("\n".join(lines) + "\n")
    print(f"wrote {out / 'bench_points.md'}")


if __name__ == "__main__":
    main()
