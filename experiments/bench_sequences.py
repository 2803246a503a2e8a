"""Points per second of every sequence family, against SciPy, in one run (issue 2's benchmark).

numpy form: ``lowdisc.sequences.points(name, N, 2, scramble)`` (float64 points). Dr.Jit form:
the per-pixel kernel form ``pixel_words`` on N lanes in pixels of 256 samples, both
coordinates converted to float32, evaluated on the LLVM backend (what a Mitsuba kernel
computes per sample). SciPy: ``qmc.Sobol`` and ``qmc.Halton`` ``random(N)``, unscrambled
and scrambled. Median of ``--repeats`` after one warm-up call; N = 2^20 and 2^24.

    python experiments/bench_sequences.py [--repeats 5] [--sizes 20,24] [--out results/bench_sequences]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import warnings
from pathlib import Path

import numpy as np
from _bench import median_time

NUMPY_CASES = [("sobol", "none"), ("sobol", "owen"), ("gfsr", "none"), ("gfsr", "xor"),
               ("lattice", "none"), ("hammersley", "none"), ("halton", "none"),
               ("halton", "owen"), ("halton", "affine"), ("random", "none"), ("jittered", "none")]
JIT_CASES = [("sobol", "none"), ("sobol", "owen"), ("gfsr", "xor"), ("lattice", "shift"),
             ("hammersley", "owen"), ("halton", "owen"), ("halton", "affine")]
SPP = 256




def scipy_cases(n):
    from scipy.stats import qmc
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return {
            ("scipy Sobol", "none"): lambda: qmc.Sobol(2, scramble=False).random(n),
            ("scipy Sobol", "scrambled"): lambda: qmc.Sobol(2, seed=1).random(n),
            ("scipy Halton", "none"): lambda: qmc.Halton(2, scramble=False).random(n),
            ("scipy Halton", "scrambled"): lambda: qmc.Halton(2, seed=1).random(n),
        }


def jit_case(name, scramble, n):
    import drjit as dr
    from drjit.llvm import UInt32
    from lowdisc import sequences
    from lowdisc.sequences import arrays, hashing
    family = sequences.family(name)
    lane = dr.arange(UInt32, n)
    j, pixel = lane & (SPP - 1), lane >> 8

    def run():
        key = hashing.hash_words(UInt32(7), pixel)
        w0, w1 = family.pixel_words(j, 0, SPP, scramble, key, pixel=pixel, pixels=n // SPP)
        return arrays.to_float32(w0), arrays.to_float32(w1)   # timed to their kernel's end
    return run


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--sizes", default="20,24", help="log2 of N")
    ap.add_argument("--out", default="results/bench_sequences")
    args = ap.parse_args(argv)
    from lowdisc import sequences, timing
    from lowdisc.sequences import lattice
    rows = []
    for log_n in (int(s) for s in args.sizes.split(",")):
        n = 1 << log_n
        lattice.best_generator(n)          # the generator search is cached, not timed
        results = {}
        for (name, scramble), fn in scipy_cases(n).items():
            results[(name, scramble, "scipy")] = median_time(fn, args.repeats)
        for name, scramble in NUMPY_CASES:
            results[(name, scramble, "numpy")] = median_time(
                lambda: sequences.points(name, n, 2, scramble=scramble, seed=1), args.repeats)
        for name, scramble in JIT_CASES:
            results[(name, scramble, "drjit-llvm")] = median_time(
                jit_case(name, scramble, n), args.repeats, timer=timing.time_kernel)
        ref = {"none": results[("scipy Sobol", "none", "scipy")],
               "scrambled": results[("scipy Sobol", "scrambled", "scipy")]}
        href = {"none": results[("scipy Halton", "none", "scipy")],
                "scrambled": results[("scipy Halton", "scrambled", "scipy")]}
        ours_sobol = results[("sobol", "none", "numpy")]
        for (name, scramble, form), t in results.items():
            kind = "none" if scramble == "none" else "scrambled"
            against = href if "halton" in name.lower() else ref
            rows.append({"n": n, "sequence": name, "scramble": scramble, "form": form,
                         "seconds": t, "points_per_s": n / t,
                         "speed_vs_scipy": against[kind] / t,
                         "time_vs_our_sobol": t / ours_sobol})
            r = rows[-1]
            print(f"2^{log_n} {name:<13} {scramble:<9} {form:<10} {t * 1e3:9.2f} ms "
                  f"{r['points_per_s'] / 1e6:8.1f} Mpts/s  x{r['speed_vs_scipy']:.2f} vs "
                  f"scipy {'Halton' if 'halton' in name.lower() else 'Sobol'}", flush=True)
    machine = (f"{platform.node()} ({platform.processor() or platform.machine()}, "
               f"{os.cpu_count()} CPUs), numpy {np.__version__}")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "bench_sequences.json").write_text(json.dumps({"machine": machine, "rows": rows},
                                                         indent=1))
    lines = [f"Machine: {machine}; median of {args.repeats} after a warm-up; 2D points.", "",
             "| N | sequence | scramble | form | ms | Mpoints/s | speed vs SciPy | time vs our Sobol |",
             "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| 2^{int(np.log2(r['n']))} | {r['sequence']} | {r['scramble']} | "
                     f"{r['form']} | {r['seconds'] * 1e3:.2f} | {r['points_per_s'] / 1e6:.1f} | "
                     f"{r['speed_vs_scipy']:.2f} | {r['time_vs_our_sobol']:.2f} |")
    (out / "bench_sequences.md").write_text("\n".join(lines) + "\n")
    print(f"wrote {out / 'bench_sequences.md'}")


if __name__ == "__main__":
    main()
