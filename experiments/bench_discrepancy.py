"""Time the discrepancy measures of lowdisc.metrics on Sobol' points (not a test).

Prints, for N = 256, 1024 and 4096 unscrambled 2D Sobol' points, the median wall time of
5 runs of the exact star discrepancy (O(N^2) sweep), Warnock's L2-star discrepancy
(O(N^2)) and the paper's estimator (65536 random boxes, Doi-Yamaguchi-Chiba 1997 Table 3),
with each value, and the machine it ran on.

    python experiments/bench_discrepancy.py
"""

from __future__ import annotations

import platform

import numpy as np
from _bench import cores, cpu_name, median_time

from lowdisc.metrics import l2_star_discrepancy, paper_discrepancy, star_discrepancy
from lowdisc.sequences import sobol

SIZES = (256, 1024, 4096)
REPEATS = 5
MEASURES = (("star_discrepancy", star_discrepancy),
            ("l2_star_discrepancy", l2_star_discrepancy),
            ("paper_discrepancy", paper_discrepancy))


def median_seconds(function, points) -> tuple[float, float]:
    """(median wall time over REPEATS calls, the value returned)."""
    value = function(points)   # also the warm-up
    return median_time(lambda: function(points), REPEATS, warmup=False), value


def machine() -> str:
    return (f"{cpu_name()}, {cores()} logical cores; {platform.system()} {platform.release()}; "
            f"Python {platform.python_version()}, numpy {np.__version__}")


def main() -> None:
    print(f"machine: {machine()}")
    print(f"median of {REPEATS} runs, 2D Sobol' points (unscrambled)\n")
    print(f"{'measure':<22}{'N':>6}{'seconds':>12}{'value':>14}")
    for name, function in MEASURES:
        for n in SIZES:
            seconds, value = median_seconds(function, sobol.points(n, 2))
            print(f"{name:<22}{n:>6}{seconds:>12.4f}{value:>14.6g}")
    # The paper's Table 3 row for good lattice points, with the paper's own generators
    # (its figures use (16, 7) and (64, 13)); the study's row uses our default generator.
    from lowdisc.sequences import lattice
    print("\nthe paper's estimator (65536 boxes, mean of 64 seeds) for the paper's generators")
    for n, g, published in ((16, 7, 0.0424), (64, 13, 0.01125)):
        pts = lattice.points(n, 2, generator=g)
        value = np.mean([paper_discrepancy(pts, draws=65536, seed=i) for i in range(64)])
        print(f"lattice N={n:<4} g={g:<4} ours {value:.4g}   paper {published}   "
              f"(our default generator for N={n}: g={lattice.best_generator(n, 'mindist')})")


if __name__ == "__main__":
    import argparse
    # no options: the measurement is fixed (the docstring says what it runs); --help works
    argparse.ArgumentParser(description=__doc__,
                            formatter_class=argparse.RawDescriptionHelpFormatter).parse_args()
    main()
