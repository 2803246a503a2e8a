"""Every family as a ``scipy.stats.qmc.QMCEngine``, for code written against SciPy's API.

``engine("sobol", d=4, seed=1)`` is a ``QMCEngine``: ``random(n)``, ``integers``,
``reset``, ``fast_forward``, ``random_base2`` behave as SciPy's own engines do, and the
engine can be handed to SciPy wherever an engine is taken (``qmc.MultivariateNormalQMC``,
``qmc.MultinomialQMC``). The points are
``lowdisc.sequences.points``' (the same arrays, from the same backend choice).

Two kinds of family, as their modules say (``EXTENSIBLE``):

- sequences (``sobol``, ``halton``, ``gfsr``, ``random``): successive ``random(n)`` calls
  continue the sequence, so ``random(3)`` then ``random(5)`` is ``points(..., 8)``;
  ``fast_forward(n)`` skips n points without computing them.
- point sets fixed by their size (``lattice``, ``hammersley``, ``jittered``): each
  ``random(n)`` is a whole n-point set, as SciPy's ``LatinHypercube`` draws a whole Latin
  hypercube per call. The first draw is ``points(name, n, d, scramble, seed)``; each later
  draw is randomised anew (its key hashes the seed with the draw's number). A set that no
  key changes (the plain lattice or Hammersley set, ``scramble="none"``) refuses a second
  draw, which would repeat the first; ``fast_forward`` is refused (a set has no order to
  skip in).

Decisions where SciPy's engines and lowdisc's ``points`` differ:

- ``scramble`` defaults to the family's own default (the one its sampler uses: Owen for
  ``sobol`` and ``hammersley``, ``affine`` for ``halton``, ``xor`` for ``gfsr``, ``shift``
  for ``lattice``), as SciPy's engines are scrambled by default; ``points`` defaults to
  ``"none"``, the plain construction.
- ``seed``: an integer (used modulo 2^32), a ``numpy.random.Generator`` (one 32-bit key is
  drawn from it), or None (a fresh key from the operating system's entropy, as SciPy's
  unseeded engines). The key used is ``engine.seed``, so any draw can be reproduced.
- ``workers`` is accepted for SciPy's signature; large requests already run as a Dr.Jit
  kernel (``points``' ``backend``).
"""

from __future__ import annotations

import inspect

import numpy as np
from scipy.stats import qmc

from .. import validation
from . import arrays, families, hashing


def engine(name: str, d: int = 2, *, scramble: str | None = None, seed=None,
           backend: str | None = None, **options) -> "Engine":
    """Sequence family ``name`` in ``d`` dimensions as a ``scipy.stats.qmc.QMCEngine``
    (module notes); ``options`` go to the family as in ``points``."""
    return Engine(name, d, scramble=scramble, seed=seed, backend=backend, **options)


def _key(seed) -> int:
    if seed is None:
        return int(np.random.default_rng().integers(1 << 32))
    if isinstance(seed, np.random.Generator):
        return int(seed.integers(1 << 32))
    if not validation.is_int(seed):
        raise ValueError("seed must be an integer (used modulo 2^32), a "
                         f"numpy.random.Generator or None, got {seed!r}")
    return int(seed) & arrays.U32_MASK


class Engine(qmc.QMCEngine):
    """A lowdisc family as a SciPy QMC engine (``engine`` and the module notes)."""

    def __init__(self, name: str, d: int = 2, *, scramble: str | None = None, seed=None,
                 backend: str | None = None, **options):
        from . import backends, points
        record = families.get(name)
        if not validation.is_int(d) or int(d) < 1:
            raise ValueError(f"d must be a positive integer (the dimension), got {d!r}")
        if "start" in options:
            raise ValueError("start is the engine's own position (num_generated): "
                             "use fast_forward(n)")
        backends.check_backend(backend)
        self.name = record.name
        self.scramble = record.impl.DEFAULT_SCRAMBLE if scramble is None and hasattr(
            record.impl, "DEFAULT_SCRAMBLE") else ("none" if scramble is None else scramble)
        self.seed, self.backend, self.options = _key(seed), backend, dict(options)
        # a sequence: its module says so and its points() can start anywhere
        self.extensible = bool(getattr(record.impl, "EXTENSIBLE", False))
        self._starts = self.extensible and "start" in inspect.signature(
            record.impl.points).parameters
        # the family checks d, scramble and its options (n = 0 checks them as one point)
        points(self.name, 0, int(d), self.scramble, self.seed, backend="numpy", **options)
        super().__init__(d=int(d))
        self._draws = 0

    def __repr__(self) -> str:
        extra = "".join(f", {k}={v!r}" for k, v in self.options.items())
        return (f"lowdisc.sequences.engine({self.name!r}, d={self.d}, "
                f"scramble={self.scramble!r}, seed={self.seed}{extra})")

    def _points(self, n: int, seed: int, **start) -> np.ndarray:
        from . import points
        return points(self.name, n, self.d, self.scramble, seed, backend=self.backend,
                      **self.options, **start)

    def _random(self, n=1, *, workers=1) -> np.ndarray:
        n = validation.check_int(n, "n", 0)
        if self.extensible:
            done = self.num_generated
            if self._starts:
                return self._points(n, self.seed, **({"start": done} if done else {}))
            return self._points(done + n, self.seed)[done:]
        key = self.seed
        if self._draws:
            key = int(hashing.hash_words(self.seed, self._draws)[0])
            if self.scramble == "none" and np.array_equal(self._points(n, key),
                                                          self._points(n, self.seed)):
                others = [s for s in families.get(self.name).scrambles if s != "none"]
                raise ValueError(
                    f"the {self.name} set with scramble='none' is one set for each n: a "
                    "second draw would repeat the first; give a scramble "
                    f"({', '.join(others)}) or call reset()")
        self._draws += 1
        return self._points(n, key)

    def reset(self) -> "Engine":
        super().reset()
        self._draws = 0
        return self

    def fast_forward(self, n) -> "Engine":
        """Skip ``n`` points of a sequence (without computing them); refused for point
        sets, which have no order to skip in."""
        n = validation.check_int(n, "n", 0)
        if not self.extensible:
            raise ValueError(f"fast_forward: {self.name} is a point set fixed by its size, "
                             "not a sequence; each random(n) is a whole set")
        self.num_generated += n
        return self

    def random_base2(self, m) -> np.ndarray:
        """``random(2**m)``; for a sequence, refused unless the points drawn so far plus
        these make a power of two (what keeps a digital sequence's net property; SciPy's
        ``Sobol.random_base2`` checks the same)."""
        m = validation.check_int(m, "m", 0, 32)
        n = 1 << m
        total = self.num_generated + n if self.extensible else n
        if total & (total - 1):
            raise ValueError(f"random_base2({m}): {self.num_generated} points drawn before "
                             f"and 2^{m} now make {total}, not a power of 2")
        return self.random(n)
