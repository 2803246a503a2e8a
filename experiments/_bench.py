"""Helpers shared by the benchmark scripts in this folder: the machine they ran on, and
``median_time``, which times the way every lowdisc timing does (``lowdisc.timing``): a
warm-up call (compiles kernels, fills caches), then the median wall time of ``repeats``
calls."""

from __future__ import annotations

import os

from lowdisc import timing


def median_time(fn, repeats: int, warmup: bool = True, timer=timing.time_host) -> float:
    """Median seconds of ``repeats`` calls of ``fn()``, after a warm-up call (left out of
    the median) unless ``warmup`` is false. ``timer``
    is ``lowdisc.timing.time_kernel`` for Dr.Jit work: ``fn()`` then returns the arrays
    to evaluate, and each call is timed to the end of their kernel."""
    return timing.repeat(fn, repeats, warmup=warmup, timer=timer).median


def cpu_name() -> str:
    """The CPU's model name (``lowdisc.timing.cpu_model``)."""
    return timing.cpu_model()


def cores() -> int:
    return os.cpu_count() or 1
