"""Timing helpers shared by the benchmark scripts in this folder, so that every benchmark
times the same way: a warm-up call (compiles kernels, fills caches), then the median wall
time of ``repeats`` calls."""

from __future__ import annotations

import os
import platform
import statistics
import time


def median_time(fn, repeats: int, warmup: bool = True) -> float:
    """Median seconds of ``repeats`` calls of ``fn()``, after one untimed call."""
    if warmup:
        fn()
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def cpu_name() -> str:
    """The CPU's model name (from /proc/cpuinfo where there is one)."""
    try:
        with open("/proc/cpuinfo") as info:
            for line in info:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def cores() -> int:
    return os.cpu_count() or 1
