"""Low-discrepancy sequences and point sets, as pure functions of integers.

One module per family (the paper's section 3, plus Halton and the two baselines):

=============  ===============================================  =======================
name           construction                                     module
=============  ===============================================  =======================
``sobol``      Sobol' with Joe-Kuo direction numbers            ``sobol``
``gfsr``       Lewis-Payne GFSR, the paper's initialisation     ``gfsr``
``lattice``    good lattice points (n/N, {n g / N}), Korobov    ``lattice``
``hammersley`` (n/N, Phi_2(n), Phi_3(n), ...)                   ``hammersley``
``halton``     (Phi_2(n), Phi_3(n), Phi_5(n), ...)              ``halton``
``random``     counter-based hash, reproducible by seed         ``pseudorandom``
``jittered``   one uniform point per stratum                    ``jittered``
=============  ===============================================  =======================

The radical inverses Phi_b that Hammersley and Halton share live in ``radical_inverse``.

Two forms of every family, computed by the same code:

- ``points(name, n, dim, scramble, seed)``: the classic n x dim point set (numpy, float64 in
  [0, 1)), for analysis and tests; ``engine(name, d, ...)`` serves the same points as a
  ``scipy.stats.qmc.QMCEngine`` (``qmc_engine``).
- the per-pixel form that the Mitsuba samplers use (``pixel_words`` and its helpers), for
  the families that back a sampler. The contract each module fulfils is
  ``families.PixelForm`` (and ``BaseTable``); what a family claims beyond its functions
  (count limit, nets at powers of two, plugin properties, tables) is its ``Family`` record.

The registry (``families``) is the one list of families: ``NAMES``, ``SAMPLER_NAMES``, the
Mitsuba plugins and the study's lists all read it. ``NAMES`` and ``SAMPLER_NAMES`` include
a family registered at run time (``register(Family(...))``) as soon as it is registered,
the plugins from the next ``lowdisc.register()``, lists made at import (the study's) if it
was registered before they were imported.
"""

from __future__ import annotations

import numpy as np

from . import backends, families
from .families import (BaseTable, Family, OwnTable, PixelForm, Points, Property,  # noqa: F401
                       register)


def __getattr__(attr: str):
    # NAMES and SAMPLER_NAMES are read from the registry on every access, so that they
    # include the families registered since import
    if attr == "NAMES":
        return families.names()
    if attr == "SAMPLER_NAMES":
        return families.names(sampler=True)
    if attr in ("engine", "Engine"):     # imports scipy.stats only when asked for
        from . import qmc_engine
        return getattr(qmc_engine, attr)
    raise AttributeError(f"module {__name__!r} has no attribute {attr!r}")


def __dir__():
    return sorted(set(globals()) | {"NAMES", "SAMPLER_NAMES", "engine", "Engine"})


def record(name: str) -> Family:
    """The registry record of sequence family ``name``."""
    return families.get(name)


def family(name: str):
    """The module that implements sequence ``name`` (its record's ``impl``)."""
    return families.get(name).impl


def points(name: str, n: int, dim: int = 2, scramble: str = "none", seed: int = 0,
           backend: str | None = None, **options) -> np.ndarray:
    """The first ``n`` points of sequence ``name`` in ``dim`` dimensions.

    Returns float64, shape (n, dim), every value in [0, 1) (n = 0: an empty (0, dim)
    array, whatever the size-dependent options, e.g. a lattice ``generator``). ``scramble`` is the family's randomisation (``"none"`` is the plain
    construction; see each module for the others); ``seed`` (an integer, used modulo
    2^32) keys the randomisation. Extra ``options`` go to the family (e.g.
    ``generator=`` for ``lattice``, ``trinomial=`` for ``gfsr``).

    ``backend``: ``"auto"`` (a Dr.Jit kernel where Dr.Jit works and n is at least
    ``backends.AUTO_MIN_POINTS``, else numpy), ``"numpy"`` or ``"drjit"``; None reads
    ``$LOWDISC_POINTS_BACKEND`` (default ``"auto"``). Every
    backend gives the same array bit for bit (``backends`` says how). A family whose
    record has ``host_points`` computes that part on the host whatever the backend (the
    record says why: gfsr's recurrence).
    """
    from ..validation import check_int, is_int
    backends.check_backend(backend)
    n, dim = check_int(n, "n", 0), check_int(dim, "dim", 1)
    # one check for every family and backend (a float seed failed deep in numpy on some,
    # and was truncated by the kernel form)
    if not is_int(seed):
        raise ValueError(f"seed must be an integer (used modulo 2^32), got {seed!r}")
    kind = backends.resolve(backend, n)
    rec = families.get(name)
    if n == 0:
        # an empty (0, dim) array, as scipy.stats.qmc's random(0), from every family
        # (some refuse a set of 0 points), its arguments checked as for one point
        check_on_one_point(rec, dim, scramble, seed, options)
        return np.empty((0, dim), dtype=np.float64)
    if kind == "numpy" or not rec.kernel_points:
        return rec.impl.points(n, dim, scramble, seed, **options)
    count, columns = rec.impl.point_columns(n, dim, scramble, seed, **options)
    return backends.kernel_points(columns, count, dim, seed, kind)


def check_on_one_point(rec: Family, dim: int, scramble: str, seed: int,
                       options: dict) -> None:
    """Check ``dim``, ``scramble``, ``seed`` and the family's ``options`` by computing one
    point (the family's own errors, without its warnings about a 1-point set). Options
    whose bounds depend on the set's size (the module's ``SIZED_OPTIONS``: a lattice
    generator, 1..N - 1) have no bound at one point and are left out if they fail there;
    what ``points(n=0)`` and ``engine`` check before any real set is made."""
    import warnings
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            rec.impl.points(1, dim, scramble, seed, **options)
        except ValueError:
            sized = getattr(rec.impl, "SIZED_OPTIONS", ())
            rest = {k: v for k, v in options.items() if k not in sized}
            if rest == options:
                raise
            rec.impl.points(1, dim, scramble, seed, **rest)


def backend(requested: str | None = None, n: int | None = None) -> str:
    """Where ``points(..., backend=requested)`` of ``n`` points (None: a large request)
    runs now: "numpy", "llvm" or "cuda"."""
    return backends.resolve(requested, n)
