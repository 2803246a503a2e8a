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


if __name__ == "__main__":
    main()
