"""Keeping Mitsuba's registry of instances still while a kernel is traced and launched.

Dr.Jit 1.3-1.5 (LLVM backend) names the callable of a virtual-function call after the
hash of its body only, although it keys multi-target and single-target calls apart
(``llvm_eval.cpp``). One kernel that makes the same call once with several targets and
once with one defines the function twice, and LLVM aborts the whole process with
``invalid redefinition of function 'func_<hash>'``. Mitsuba's calls on emitters, BSDFs
and shapes target every *registered* instance of the variant, so the target count
changes inside a trace exactly when an instance is destroyed there: a scene that the
program no longer uses, kept alive only by a reference cycle, is freed when Python's
cyclic collector happens to run in the middle of the trace (in a sampler's or
integrator's Python code, which Mitsuba calls between the C++ parts of the trace).
Whether that happens depends on allocation history, so it looks random.

Two rules remove it, and lowdisc follows both in its own code:

- ``render_guard()`` holds the cyclic collector off while a render is traced and its
  kernel launched (``render_passes``, ``render_progressive``, the study's renders, the
  ``lowdisc_direct`` integrator's ``sample``). Reference counting still frees acyclic
  garbage; cycles wait until the guard ends.
- ``free_garbage()`` after a scene is done with, so that no stale scene stays registered
  into the next render (where it would also add call targets and so change, and
  recompile, the next kernel).

In your own scripts: render inside ``with lowdisc.render_guard(): mi.render(...)``, or
``del`` the scenes you are done with and call ``gc.collect()`` before the next render.
"""

from __future__ import annotations

import contextlib
import gc
import threading

_lock = threading.Lock()
_depth = 0
_was_enabled = False


@contextlib.contextmanager
def render_guard():
    """Hold Python's cyclic garbage collector off inside the block (re-entrant).

    The collector's previous state is restored when the outermost guard ends; an explicit
    ``gc.collect()`` still runs (nothing inside Mitsuba's render calls one)."""
    global _depth, _was_enabled
    with _lock:
        if _depth == 0:
            _was_enabled = gc.isenabled()
            gc.disable()
        _depth += 1
    try:
        yield
    finally:
        with _lock:
            _depth -= 1
            if _depth == 0 and _was_enabled:
                gc.enable()


def guarded() -> bool:
    """Whether a ``render_guard`` is active."""
    return _depth > 0


def free_garbage() -> int:
    """Collect unreachable cycles now (outside a guard), so that scenes dropped by the
    program leave Mitsuba's registry before the next trace; returns the objects freed."""
    if guarded():
        raise RuntimeError("free_garbage() inside render_guard(): it would free instances "
                           "in the middle of a trace")
    return gc.collect()
