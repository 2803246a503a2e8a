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
  draw of the same size, which would repeat the first; ``fast_forward`` is refused (a set
  has no order to skip in).

Decisions where SciPy's engines and lowdisc's ``points`` differ:

- ``scramble`` defaults to the family's own default (the one its sampler uses: Owen for
  ``sobol`` and ``hammersley``, ``affine`` for ``halton``, ``xor`` for ``gfsr``, ``shift``
  for ``lattice``), as SciPy's engines are scrambled by default; ``points`` defaults to
  ``"none"``, the plain construction. SciPy's ``scramble=True`` / ``False`` mean that
  default / ``"none"``.
- ``seed`` (or ``rng``, SciPy's newer name): an integer (used modulo 2^32), a
  ``numpy.random.Generator`` (one 32-bit key is drawn from it), or None (a fresh key from
  the operating system's entropy, as SciPy's unseeded engines). The key used is
  ``engine.seed``, so any draw can be reproduced.
- Options are checked when the engine is made (a point set's size-dependent ones, as a
  lattice ``generator``, at each draw); ``optimization`` is not offered.
- A sequence refuses to run past its end (``fast_forward`` checks the last point it
  skips); ``random_base2`` keeps ``sobol``'s total a power of two, as SciPy's
  ``Sobol.random_base2`` (the other families have no nets to keep).
- ``workers`` is checked and otherwise unused; large requests already run as a Dr.Jit
  kernel (``points``' ``backend``).
"""

from __future__ import annotations

import inspect

import numpy as np
from scipy.stats import qmc

from .. import validation
from . import arrays, families, hashing


def engine(name: str, d: int = 2, *, scramble=None, seed=None, rng=None,
           backend: str | None = None, **options) -> "Engine":
    """Sequence family ``name`` in ``d`` dimensions as a ``scipy.stats.qmc.QMCEngine``
    (module notes); ``options`` go to the family as in ``points``."""
    return Engine(name, d, scramble=scramble, seed=seed, rng=rng, backend=backend,
                  **options)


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

    def __init__(self, name: str, d: int = 2, *, scramble=None, seed=None, rng=None,
                 backend: str | None = None, **options):
        from . import backends
        record = families.get(name)
        if not validation.is_int(d) or int(d) < 1:
            raise ValueError(f"d must be a positive integer (the dimension), got {d!r}")
        if rng is not None:
            if seed is not None:
                raise ValueError("give seed or rng (SciPy's newer name for it), not both")
            seed = rng
        if "optimization" in options:
            raise ValueError("optimization is not offered: the engine serves the family's "
                             "points as constructed (apply scipy.stats.qmc's optimizers to "
                             "the array if wanted)")
        if "start" in options:
            raise ValueError("start is the engine's own position (num_generated): "
                             "use fast_forward(n)")
        taken = inspect.signature(record.impl.points).parameters
        if not any(p.kind is p.VAR_KEYWORD for p in taken.values()):
            known = [k for k, p in taken.items() if p.kind is p.KEYWORD_ONLY and k != "start"]
            unknown = sorted(set(options) - set(known))
            if unknown:
                raise ValueError(f"engine({record.name!r}) takes no option {unknown[0]!r}; "
                                 f"its options: {', '.join(known) or 'none'}")
        backends.check_backend(backend)
        self.name = record.name
        default = getattr(record.impl, "DEFAULT_SCRAMBLE", "none")
        # SciPy's scramble=True / False: the family's default / the plain construction
        if scramble is None or scramble is True:
            scramble = default
        elif scramble is False:
            scramble = "none"
        self.scramble = scramble
        self.seed, self.backend, self.options = _key(seed), backend, dict(options)
        # a sequence: its module says so; its points() may start anywhere, or be sliced
        self.extensible = bool(getattr(record.impl, "EXTENSIBLE", False))
        self._starts = self.extensible and "start" in taken
        # the family checks d, scramble and its options on one point; a point set's
        # size-dependent options (SIZED_OPTIONS) wait for its draws
        from . import check_on_one_point
        check_on_one_point(record, int(d), scramble, self.seed, options)
        super().__init__(d=int(d))
        self._draws, self._sizes, self._keyed = 0, set(), None

    def __setstate__(self, state):
        # an unpickled engine needs its family registered in this process
        self.__dict__.update(state)
        try:
            families.get(self.name)
        except (KeyError, ValueError) as err:
            raise ValueError(f"cannot restore an engine of family {self.name!r}: {err} "
                             "(register the family in this process first)") from None

    @property
    def record(self):
        """The family's registry record (looked up, not kept: the engine pickles)."""
        return families.get(self.name)

    def __repr__(self) -> str:
        extra = "".join(f", {k}={v!r}" for k, v in self.options.items())
        if self.backend is not None:
            extra += f", backend={self.backend!r}"
        return (f"lowdisc.sequences.engine({self.name!r}, d={self.d}, "
                f"scramble={self.scramble!r}, seed={self.seed}{extra})")

    def _points(self, n: int, seed: int, **start) -> np.ndarray:
        from . import points
        return points(self.name, n, self.d, self.scramble, seed, backend=self.backend,
                      **self.options, **start)

    def _random(self, n=1, *, workers=1) -> np.ndarray:
        n = validation.check_int(n, "n", 0)
        if not (validation.is_int(workers) and (workers == -1 or workers >= 1)):
            raise ValueError(f"workers must be a positive integer or -1, got {workers!r}")
        if self.extensible:
            return self._continue(n)
        if n == 0:                       # no draw: nothing to randomise anew
            return np.empty((0, self.d))
        key = self.seed
        if self._draws:
            key = int(hashing.hash_words(self.seed, self._draws)[0])
        if n in self._sizes and self.scramble == "none":
            if self._keyed is None:      # does the key change this family's plain set?
                self._keyed = not np.array_equal(self._points(n, key),
                                                  self._points(n, self.seed))
            if not self._keyed:
                others = [s for s in self.record.scrambles if s != "none"]
                raise ValueError(
                    f"the {self.name} set of {n} points with scramble='none' is one set: "
                    "a second draw of that size would repeat the first; give a scramble "
                    f"({', '.join(others)}) or call reset()")
        points = self._points(n, key)
        self._draws += 1
        self._sizes.add(n)
        return points

    def _continue(self, n: int) -> np.ndarray:
        done = self.num_generated
        try:
            if not self._starts:
                return self._points(done + n, self.seed)[done:]
            return self._points(n, self.seed, **({"start": done} if done else {}))
        except ValueError as err:
            if not done:
                raise
            raise ValueError(f"{self.name}: points {done}..{done + n - 1} are past the "
                             f"sequence's end ({err})") from None

    def reset(self) -> "Engine":
        super().reset()
        self._draws, self._sizes = 0, set()
        return self

    def fast_forward(self, n) -> "Engine":
        """Skip ``n`` points of a sequence without computing them (one point, the last
        skipped, checks that the sequence reaches that far, where the family's points()
        can start anywhere; otherwise the next draw finds out); refused for point sets,
        which have no order to skip in."""
        n = validation.check_int(n, "n", 0)
        if not self.extensible:
            raise ValueError(f"fast_forward: {self.name} is a point set fixed by its size, "
                             "not a sequence; each random(n) is a whole set")
        last = self.num_generated + n - 1
        if n and self._starts:
            try:
                self._points(1, self.seed, start=last)
            except ValueError as err:
                raise ValueError(f"fast_forward({n}): {self.name} has no point {last} "
                                 f"({err})") from None
        self.num_generated += n
        return self

    def random_base2(self, m) -> np.ndarray:
        """``random(2**m)``. For a sequence whose points are nets at powers of two
        (``sobol``), refused unless the points drawn so far plus these make a power of
        two, as SciPy's ``Sobol.random_base2``: what keeps every draw's union a net."""
        m = validation.check_int(m, "m", 0, 32)
        n = 1 << m
        total = self.num_generated + n
        if self.extensible and self.record.net_at_powers_of_two and total & (total - 1):
            raise ValueError(f"random_base2({m}): {self.num_generated} points drawn before "
                             f"and 2^{m} now make {total}, not a power of 2")
        return self.random(n)
