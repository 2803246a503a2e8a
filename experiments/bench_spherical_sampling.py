"""Throughput of solid-angle sampling: samples per second of the numpy (float64) and
Dr.Jit (float32, llvm backend) forms of the spherical triangle and rectangle samplers.

N = 2^20 samples of one light seen from N shading points spread over a plane (so no lane
shares its geometry), median of 5 timed runs after one warm-up run (which, for Dr.Jit,
compiles the kernel; later runs reuse it). Dr.Jit timings include the kernel launch and
wait for its end (``dr.eval`` + ``dr.sync_thread``), not the transfer of the inputs.
Prints the machine and a table, and writes results/bench_spherical_sampling.json.
Not a test: timings are measurements, not assertions.
"""

from __future__ import annotations

import argparse
import json
import platform
from pathlib import Path

import numpy as np
from _bench import cores, cpu_name, median_time

from lowdisc import timing
from lowdisc.sampling import spherical_rectangle as sr
from lowdisc.sampling import spherical_triangle as st

TRIANGLE = np.array([[-0.5, -0.4, 1.0], [0.8, -0.2, 1.3], [0.1, 0.9, 0.8]])
RECTANGLE = (np.array([-0.6, -0.5, 1.0]), np.array([1.5, 0.0, 0.0]), np.array([0.0, 1.2, 0.0]))


def machine() -> dict:
    info = {"platform": platform.platform(), "cpu": cpu_name(), "cpu_count": cores(),
            "python": platform.python_version(), "numpy": np.__version__}
    import drjit as dr
    info["drjit"] = dr.__version__
    info["llvm"] = ".".join(map(str, dr.detail.llvm_version()))
    return info




def cases(n, seed=0):
    rng = np.random.default_rng(seed)
    points = np.column_stack([rng.uniform(-1, 1, (n, 2)), np.zeros(n)])
    u = rng.random((n, 2))
    return points, u


def numpy_runs(points, u):
    tri = [v - points for v in TRIANGLE]
    corner, ex, ey = RECTANGLE
    return {
        "spherical triangle": lambda: st.sample_spherical_triangle(*tri, u),
        "triangle, with fallback": lambda: st.sample_triangle(*TRIANGLE, points, u),
        "triangle, by area": lambda: st.sample_triangle(*TRIANGLE, points, u, strategy="area"),
        "spherical rectangle": lambda: sr.sample_spherical_rectangle(corner, ex, ey, points, u),
        "rectangle, with fallback": lambda: sr.sample_rectangle(corner, ex, ey, points, u),
        "rectangle, by area": lambda: sr.sample_rectangle(corner, ex, ey, points, u,
                                                           strategy="area"),
    }


def drjit_runs(points, u):
    import drjit as dr
    from drjit.llvm import Array2f, Array3f, Float

    def vec(a):
        a = np.ascontiguousarray(np.broadcast_to(a, points.shape), dtype=np.float32)
        return Array3f(Float(a[:, 0]), Float(a[:, 1]), Float(a[:, 2]))

    x = vec(points)
    uu = Array2f(Float(u[:, 0].astype(np.float32)), Float(u[:, 1].astype(np.float32)))
    p0, p1, p2 = (vec(v) for v in TRIANGLE)
    rel = [vec(v - points) for v in TRIANGLE]
    corner, ex, ey = (vec(v) for v in RECTANGLE)
    dr.eval(x, uu, p0, p1, p2, rel, corner, ex, ey)   # the inputs' transfer is not timed
    # Each returns its outputs unevaluated: timing.time_kernel times them to the end of
    # their kernel.
    return {
        "spherical triangle": lambda: st.sample_spherical_triangle(*rel, uu),
        "triangle, with fallback": lambda: st.sample_triangle(p0, p1, p2, x, uu),
        "triangle, by area": lambda: st.sample_triangle(p0, p1, p2, x, uu, strategy="area"),
        "spherical rectangle": lambda: sr.sample_spherical_rectangle(corner, ex, ey, x, uu),
        "rectangle, with fallback": lambda: sr.sample_rectangle(corner, ex, ey, x, uu),
        "rectangle, by area": lambda: sr.sample_rectangle(corner, ex, ey, x, uu,
                                                          strategy="area"),
    }


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--log2n", type=int, default=20)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--out", default="results/bench_spherical_sampling.json")
    args = parser.parse_args(argv)
    n = 1 << args.log2n
    points, u = cases(n)
    info = machine()
    print("machine: " + ", ".join(f"{k}={v}" for k, v in info.items()))
    print(f"N = 2^{args.log2n} = {n}, median of {args.repeats}")
    rows = []
    for backend, runs, timer in (("numpy float64", numpy_runs(points, u), timing.time_host),
                                 ("drjit llvm float32", drjit_runs(points, u),
                                  timing.time_kernel)):
        for name, fn in runs.items():
            seconds = median_time(fn, args.repeats, timer=timer)
            rows.append({"backend": backend, "case": name, "seconds": seconds,
                         "samples_per_second": n / seconds})
            print(f"{backend:20s} {name:26s} {seconds * 1e3:9.1f} ms  {n / seconds / 1e6:8.2f} M/s")
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps({"machine": info, "n": n, "repeats": args.repeats,
                               "results": rows}, indent=2))
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
