"""How lowdisc times things: one call to the end of its kernel, a warm-up, the median of
repeats, and paired rounds over several configurations.

Every timing the study reports (``time_s``, ``time_median_s``, ``warmup_s``,
``compile_s``, the look-up table ratio, the generation cost) and every benchmark in
``experiments/`` is measured here, so that they all mean the same thing:

- ``time_kernel(run)``: seconds from the call of ``run()`` to the end of the kernel that
  evaluates its value (``dr.eval`` + ``dr.sync_thread``; Dr.Jit launches kernels
  asynchronously, so without the wait a timer would stop at the launch). Work queued
  before the call is waited for first, so that it is not charged to the call. Host
  transfers of the result (reading an image back) are not timed. The call runs inside
  ``render_guard()`` (see ``lowdisc.tracing``: a render traced while the cyclic collector
  frees a scene can abort the process). ``trace_timed=False`` traces ``run()`` first,
  untimed, and times the kernel alone.
- ``time_host(run)``: wall seconds of a host call (numpy, Python samplers).
- ``Series``: the timings of one configuration. The first call of a configuration traces
  its Python code and compiles its kernel (or loads it from Dr.Jit's cache), so it is
  timed apart as the warm-up and left out of the median; ``compile_s`` is what it took
  beyond a timed call.
- ``interleaved``: several configurations timed in rounds, each configuration once per
  round, in a seeded random order that changes every round. Machine load on a shared
  machine lasts longer than a round, so it falls on every configuration alike, and no
  configuration always follows the same one (whose caches it would inherit). The ratio
  of two configurations is taken within each round and its median reported
  (``Rounds.paired_ratio``), which cancels slow phases that a ratio of medians keeps.

Each timer is a function ``timer(run) -> (value, seconds)``; the helpers take one, so
that a benchmark can count kernels around each call and tests can use a fake clock.
"""

from __future__ import annotations

import functools
import os
import random
import statistics
import time
from dataclasses import dataclass, field

from .tracing import render_guard

ORDER_SEED = 1997   # the rounds' order; fixed, so that a rerun visits them alike


def time_host(run, *, clock=time.perf_counter):
    """(value of ``run()``, seconds it took)."""
    start = clock()
    value = run()
    return value, clock() - start


def time_kernel(run, *, trace_timed: bool = True, clock=time.perf_counter):
    """(value of ``run()``, seconds to the end of the kernel that evaluates it).

    ``trace_timed=False`` calls ``run()`` (Python work that traces the kernel) before the
    clock starts, so that only the kernel is timed; its value must not be evaluated yet."""
    import drjit as dr
    with render_guard():
        if not trace_timed:
            traced = run()

            def run():
                return traced

        dr.sync_thread()   # queued work (a scene's upload, the trace) is not this call's

        def to_the_end():
            value = run()
            dr.eval(value)
            dr.sync_thread()
            return value
        return time_host(to_the_end, clock=clock)


@dataclass
class Series:
    """The timings of one configuration: a warm-up (``warmup_s``), then timed calls."""
    timer: object = time_kernel
    warmup_s: float | None = None
    times: list = field(default_factory=list)

    def warm_up(self, run):
        """Call ``run()`` once as the warm-up (timed apart, not in the median); its value."""
        value, self.warmup_s = self.timer(run)
        return value

    def time(self, run):
        """(value, seconds) of one timed call of ``run()``."""
        value, seconds = self.timer(run)
        self.times.append(seconds)
        return value, seconds

    def top_up(self, run_number, repeats: int) -> None:
        """Time ``run_number(i)`` for i = 0, 1, ... until ``repeats`` timings exist (calls
        whose values are not needed, e.g. renders with throw-away seeds)."""
        for i in range(max(0, repeats - len(self.times))):
            self.time(lambda: run_number(i))

    @property
    def repeats(self) -> int:
        return len(self.times)

    @property
    def median(self) -> float:
        return float(statistics.median(self.times))

    @property
    def compile_s(self) -> float | None:
        """What the warm-up took beyond a timed call: tracing and compiling (0 when the
        kernel came from Dr.Jit's cache and nothing was traced afresh); None without one."""
        return None if self.warmup_s is None else max(0.0, self.warmup_s - self.median)

    def fields(self) -> dict:
        """The study's row fields for this series."""
        return {"time_median_s": self.median, "time_repeats": self.repeats,
                "warmup_s": self.warmup_s, "compile_s": self.compile_s}


def repeat(run, repeats: int, *, warmup: bool = True, timer=time_kernel) -> Series:
    """One warm-up call of ``run()`` (unless ``warmup`` is false), then ``repeats`` timed."""
    series = Series(timer)
    if warmup:
        series.warm_up(run)
    for _ in range(repeats):
        series.time(run)
    return series


@dataclass
class Rounds:
    """What ``interleaved`` measured: per configuration its ``Series`` (times in round
    order), the order of each round, the warm-ups' values and (if kept) every timed
    call's value per configuration."""
    series: list
    orders: list
    warmup_values: list
    values: list | None = None

    def ratios(self, k: int, base: int) -> list:
        """Configuration ``k``'s time over ``base``'s, round by round."""
        return [t / b for t, b in zip(self.series[k].times, self.series[base].times)]

    def paired_ratio(self, k: int, base: int) -> float:
        """The median over rounds of ``k``'s time over ``base``'s in the same round."""
        return float(statistics.median(self.ratios(k, base)))

    def ratio_of_medians(self, k: int, base: int) -> float:
        return self.series[k].median / self.series[base].median


def interleaved(calls, rounds: int, *, warmup_seed: int | None, order_seed: int = ORDER_SEED,
                timer=time_kernel, keep_values: bool = False) -> Rounds:
    """Time ``calls`` (one callable per configuration, taking a seed) in ``rounds`` rounds.

    Each configuration is first warmed up with ``call(warmup_seed)`` (none if it is None),
    in the given order; round r then calls every configuration once, ``call(r)``, in an
    order that a ``random.Random(order_seed)`` reshuffles each round. Values of timed
    calls (images) are dropped unless ``keep_values``; the warm-ups' are kept."""
    series = [Series(timer) for _ in calls]
    warmup_values = [None] * len(calls)
    if warmup_seed is not None:
        for k, call in enumerate(calls):
            warmup_values[k] = series[k].warm_up(lambda: call(warmup_seed))
    values = [[] for _ in calls] if keep_values else None
    order, orders = list(range(len(calls))), []
    shuffle = random.Random(order_seed).shuffle
    for r in range(rounds):
        shuffle(order)
        orders.append(list(order))
        for k in order:
            value, _ = series[k].time(lambda: calls[k](r))
            if keep_values:
                values[k].append(value)
    return Rounds(series, orders, warmup_values, values)


# -- where a time was measured ------------------------------------------------------------

def machine() -> dict:
    """Where this process measures times: ``host`` (its name), ``device`` (the CPU model,
    or the GPU's name in a CUDA variant), ``jit_threads`` (Dr.Jit's worker threads, which
    render an LLVM kernel). Every study row records them, so that a report over rows from
    several machines can tell which times may be compared."""
    import socket
    info = {"host": socket.gethostname(), "device": cpu_model(),
            "jit_threads": os.cpu_count()}
    try:
        import drjit as dr
        import mitsuba as mi
        info["jit_threads"] = int(dr.thread_count())
        if mi.variant() and mi.variant().startswith("cuda"):
            info["device"] = _gpu_name() or "CUDA GPU"
    except Exception:       # no Dr.Jit or no variant yet: the CPU is what there is
        pass
    return info


@functools.lru_cache(maxsize=None)
def cpu_model() -> str:
    """The CPU's model name (from /proc/cpuinfo where there is one), else what platform
    knows (read once per process)."""
    import platform
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


@functools.lru_cache(maxsize=None)
def _gpu_name() -> str | None:
    import subprocess
    try:
        out = subprocess.run(["nvidia-smi", "--query-gpu=name", "--format=csv,noheader"],
                             capture_output=True, text=True, timeout=10)
    except (OSError, subprocess.SubprocessError):
        return None
    visible = os.environ.get("CUDA_VISIBLE_DEVICES", "0").split(",")[0]
    names = out.stdout.strip().splitlines()
    try:
        return names[int(visible)] if names else None
    except (ValueError, IndexError):
        return names[0] if names else None
