"""Where ``points(...)`` runs: numpy on the host, or the same integer code as a Dr.Jit kernel.

Every family writes its point words once, as integer arithmetic on word arrays
(``arrays``): a family's ``point_columns(n, dim, scramble, seed, **options)`` validates its
arguments on the host and returns ``columns(index, seed)``, the ``dim`` word columns of the
points ``index`` (a numpy uint32 array or a Dr.Jit UInt32 array; ``seed`` an int or a
word of the same kind). The numpy form calls it with numpy indices (or takes a faster
numpy route to the same words, e.g. Sobol's doubling); the kernel form calls it here with
a ``dr.arange`` of the backend's UInt32 and evaluates the result as one fused kernel.

Both forms give the same words, and the kernel turns them into float64 by ``w * 2^-32``
exactly as ``arrays.to_float64`` does (uint32 -> float64 is exact, the scaling by a power
of two too), so the two results are bit-identical (tests/test_points_backends.py).

Backend choice (``backend=`` of ``sequences.points``, else ``$LOWDISC_POINTS_BACKEND``,
else ``"auto"``):

- ``"numpy"``: always the host form.
- ``"drjit"``: the kernel form, on CUDA when Mitsuba's active variant is a cuda one, else
  on LLVM (CUDA if LLVM is missing); an error when neither works.
- ``"auto"``: ``"drjit"`` when ``drjit`` imports, one of its JIT backends works (LLVM at
  the version lowdisc requires, ``variants.MIN_LLVM``, or CUDA) and the request has at
  least ``AUTO_MIN_POINTS`` points (n, whatever dim), else ``"numpy"``. The first call of
  a kernel traces and compiles one column per dimension (25-60 ms each on the 2-core VM;
  lattice, Hammersley and jittered compile per n), which numpy's whole computation of a
  column undercuts up to about 2^20 points (measured over sobol, halton, lattice and
  gfsr at 2-32 dimensions, first calls); a threshold on n x dim sent 64 x 1024 Sobol
  points to a 36 s kernel that numpy computes in 0.05 s. Repeated calls of the same
  shape reuse the compiled kernel (``backend="drjit"`` then pays at any size); the
  results are the same either way.

Nothing here imports drjit before a kernel is asked for, and nothing sets a Mitsuba
variant: the kernels use ``drjit.llvm`` (or ``drjit.cuda``) types directly, so they run
beside any variant, and inside ``tracing.render_guard`` so that Python's collector frees
no Mitsuba scene while they are traced (the abort that guard exists for).

Large n: a kernel computes at most ``KERNEL_VALUES`` values (points x dim); larger
requests run in chunks of whole points, each chunk's first index passed as a kernel
argument (one compiled kernel serves every chunk and every seed). The family's own count
limit (2^32 for Sobol, Halton, ...) is the only limit on n; memory is the caller's
(n x dim float64 on the host, one chunk's worth on the device).
"""

from __future__ import annotations

import os
from functools import lru_cache

import numpy as np

BACKENDS = ("auto", "numpy", "drjit")
ENV_VAR = "LOWDISC_POINTS_BACKEND"
KERNEL_VALUES = 1 << 25   # values per kernel: 256 MiB of float64 on the device
AUTO_MIN_POINTS = 1 << 20  # below, "auto" stays on numpy (first call: trace + compile)


def check_backend(backend) -> str:
    """``backend`` validated (None: ``$LOWDISC_POINTS_BACKEND``, else ``"auto"``)."""
    source = "backend"
    if backend is None:
        backend = os.environ.get(ENV_VAR) or "auto"
        source = f"${ENV_VAR}"
    if backend not in BACKENDS:
        raise ValueError(f"{source} must be one of {', '.join(map(repr, BACKENDS))}, "
                         f"got {backend!r}")
    return backend


def _mitsuba_variant() -> str | None:
    # only a variant already active matters; never import mitsuba for this
    import sys
    mi = sys.modules.get("mitsuba")
    try:
        return mi.variant() if mi is not None else None
    except Exception:
        return None


@lru_cache(maxsize=None)
def _probe(kind: str) -> bool:
    """Whether Dr.Jit's ``kind`` ("llvm" or "cuda") backend loads and runs a kernel."""
    try:
        import drjit as dr
    except Exception:
        return False
    try:
        if kind == "llvm":
            from .. import variants
            version = variants.llvm_version()
            # older libLLVMs abort Mitsuba's kernels (variants.py); do not rely on them here
            if version is None or version < variants.MIN_LLVM:
                return False
        elif not dr.has_backend(dr.JitBackend.CUDA):
            return False
        import importlib
        types = importlib.import_module(f"drjit.{kind}")
        x = dr.arange(types.UInt32, 4) * 3 + 1
        return x.numpy().tolist() == [1, 4, 7, 10]
    except Exception:
        return False


def jit_kind() -> str | None:
    """The JIT backend the kernel form would use now ("llvm", "cuda"), or None."""
    variant = _mitsuba_variant() or ""
    order = ("cuda", "llvm") if variant.startswith("cuda") else ("llvm", "cuda")
    return next((kind for kind in order if _probe(kind)), None)


def resolve(backend=None, n: int | None = None) -> str:
    """The backend ``points`` uses for ``backend`` and a request of ``n`` points (None:
    a large one): "numpy", "llvm" or "cuda"."""
    backend = check_backend(backend)
    if backend == "numpy":
        return "numpy"
    if backend == "auto" and n is not None and n < AUTO_MIN_POINTS:
        return "numpy"
    kind = jit_kind()
    if kind is None:
        if backend == "drjit":
            raise RuntimeError("backend 'drjit': no working Dr.Jit JIT backend here (drjit "
                               "missing, no libLLVM >= 19 and no CUDA device); use "
                               "backend 'numpy' or 'auto'")
        return "numpy"
    return kind


def kernel_points(columns, n: int, dim: int, seed, kind: str = "llvm") -> np.ndarray:
    """Evaluate ``columns(index, seed)`` as Dr.Jit kernels: float64 (n, dim) in [0, 1)."""
    import importlib

    import drjit as dr

    from ..tracing import render_guard
    types = importlib.import_module(f"drjit.{kind}")
    UInt32, Float64 = types.UInt32, types.Float64
    out = np.empty((n, dim), dtype=np.float64)
    if n == 0:
        return out
    chunk = max(1, KERNEL_VALUES // dim)
    with render_guard():
        # kernel arguments, not literals: one compiled kernel for every seed and chunk
        seed_word = dr.opaque(UInt32, int(seed) & 0xFFFFFFFF)
        for start in range(0, n, chunk):
            m = min(chunk, n - start)
            lane = dr.arange(UInt32, m)
            index = lane + dr.opaque(UInt32, start) if start else lane
            cols = columns(index, seed_word)
            if dim == 1:
                flat = Float64(cols[0]) * (2.0 ** -32)
            else:
                flat = dr.empty(Float64, m * dim)
                base = lane * dim
                for d, col in enumerate(cols):
                    dr.scatter(flat, Float64(col) * (2.0 ** -32), base + d)
            dr.eval(flat)
            values = flat.numpy()
            if m == n:
                # the host view of the kernel's output (it keeps the array alive): no copy
                return values.reshape(n, dim)
            out[start:start + m] = values.reshape(m, dim)
    return out
