"""The family contract: what a sequence family provides and what it claims, as typed records.

A family is a module of pure functions (the math: ``sobol``, ``gfsr``, ...) plus one
``Family`` record registered here, which says what the rest of lowdisc needs to know
about it: whether it backs a Mitsuba sampler, up to how many samples a pixel may take,
whether a pixel of 2^m samples is a (0, m, 2)-net, which extra plugin properties it takes
and how they are parsed, whether its kernels read a table of their own. The module itself
states the rest (``PixelForm``: its scrambles, default scramble, sequence or point set, and
the functions). Every list of names, scrambles and capabilities in lowdisc is read from
this registry: ``sequences.NAMES``, the Mitsuba sampler plugins with their properties and
warnings, the study's sampler lists, the benchmarks. So a new family is one module and one
``register(Family(...))`` (here for the built-in ones, or from any code at run time before
``lowdisc.register()``); tests/test_family_contract.py checks every registered family's
record against its functions.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable, Protocol, runtime_checkable

import numpy as np

from .. import validation
from . import gfsr, halton, hammersley, hashing, jittered, lattice, pseudorandom, sobol


@runtime_checkable
class Points(Protocol):
    """What every family module provides: the classic point set, for analysis and tests."""

    SCRAMBLES: tuple        # accepted randomisations; "none" is the plain construction

    def points(self, n: int, dim: int = 2, scramble: str = "none", seed: int = 0,
               **options) -> np.ndarray:
        """The first ``n`` points in ``dim`` dimensions, float64 in [0, 1), shape (n, dim);
        ``seed`` keys the randomisation ``scramble``."""


@runtime_checkable
class PixelForm(Points, Protocol):
    """What a family that backs a Mitsuba sampler provides: the per-pixel form.

    ``j``, ``pair``, ``key`` and ``pixel`` below are numpy uint32 arrays or Dr.Jit UInt32
    arrays (``pair`` and ``pixel`` may also be Python ints), and results are of the same
    kind, computed by the same code: the numpy form serves analysis and tests, the Dr.Jit
    form traces into the renderer's kernel.
    """

    DEFAULT_SCRAMBLE: str   # the best choice for rendering (one of SCRAMBLES)
    EXTENSIBLE: bool        # True: a sequence (a pixel extends); False: a point set fixed by n

    def check_count(self, n: int, **params) -> int:
        """The per-pixel sample count the family uses for ``n`` (normally ``n``), after
        validating it and the parameters that depend on it; ValueError names the
        parameter and the allowed values."""

    def pixel_words(self, j, pair, n: int, scramble: str, key, *, capacity=None, pixel=0,
                    pixels: int = 1, base=None, **params):
        """``(w0, w1)``: the two 32-bit words (binary fractions) of dimension pair ``pair``
        of sample ``j`` of a pixel of ``n`` samples whose seed word is ``key``.

        ``capacity`` >= n bounds the sample indices of sequences that a pixel may extend
        into (progressive rendering; point sets have j < n). Pair 0 is the position in
        the pixel; later pairs must be decorrelated from it and from each other (each
        module documents how). ``pixels`` (a host int) is the number of pixels in the
        wavefront, for families whose unrandomised form reads a table of the whole image
        (gfsr); ``base``, if given, replaces the computation of the unscrambled base point
        words by a function of the index (a look-up table of ``base_words``, see
        ``base_table_length``). ``arrays.to_float32`` turns words into kernel floats.

        With ``scramble == "none"`` the result is deterministic and follows the paper: a
        *sequence* gives pixel number ``pixel`` the next consecutive block of one global
        sequence (the paper's Table 3 discrepancies are reproduced only this way: each
        pixel took the next N points), while a *point set* gives every pixel the same N
        points.
        """


@runtime_checkable
class BaseTable(Protocol):
    """What a family provides whose kernels may read their unscrambled words from a
    look-up table (the sampler's ``table`` option) instead of computing them: every
    sampler family but those with an ``OwnTable``."""

    def base_words(self, i, n: int, **params):
        """Unscrambled words ``(w0, w1)`` of point ``i`` of the family's 2D base set."""

    def base_table_length(self, n: int, scramble: str, capacity=None, pixels: int = 1,
                          **params) -> int:
        """Points a look-up table of ``base_words`` needs for ``pixel_words`` to read its
        unscrambled words from it; ValueError where a table cannot serve ``scramble``."""


@dataclass(frozen=True)
class Property:
    """An extra sampler plugin property of a family (lattice's ``generator``).

    ``parse(value, label)`` turns the value Mitsuba holds (what the dict or XML gave: an
    XML ``<float>`` is a float, ``<string>`` a str) into the value passed to the family's
    functions as keyword ``name``, or raises ValueError starting with ``label`` (e.g.
    "lattice sampler: generator"). Ranges that depend on other parameters (a generator
    coprime with N) are the family's ``check_count``'s.
    """
    name: str
    parse: Callable[[Any, str], Any]


@dataclass(frozen=True)
class OwnTable:
    """A family whose kernels always read a table of their own, built by the family
    (gfsr: a word depends on the words before it), instead of generating on the fly."""
    why: str                                   # why a sampler cannot turn the table off
    words: Callable[[int, str, int, int], int]  # 32-bit words for (n, scramble, capacity, pixels)
    fix: str                                   # what to do when the table is too large
    release: Callable[[], None]                # forget the cached tables (and device copies)


@dataclass(frozen=True)
class Family:
    """The registry record of one sequence family.

    ``impl`` is the module (or any object) with the family's functions: ``Points``, and
    when ``sampler`` is true ``PixelForm`` and (unless ``own_table``) ``BaseTable``, whose
    constants the record reports as ``scrambles``, ``default_scramble`` and
    ``extensible``. The other fields are what only the record states, for samplers:

    - ``count_limit``: the largest per-pixel set size (sample_count, max_sample_count) the
      family's ``check_count`` accepts;
    - ``net_at_powers_of_two``: a pixel's 2^m samples form a (0, m, 2)-net in the pixel
      position and, with the parameters ``pair_net_params``, in every dimension pair (a
      sampler warns about other counts). sobol's default layout, "4d", trades the later
      pairs' (0, m, 2) for (3, m, 4)-nets in blocks of two pairs, so its
      ``pair_net_params`` name the "2d" layout;
    - ``properties``: its extra plugin properties;
    - ``own_table``: set when its kernels always read a table of their own;
    - ``table_max_mb``: the default bound on the look-up table a sampler may build;
    - ``host_part``: what of ``points`` stays on the host under the Dr.Jit backend, and
      why (gfsr: its recurrence), or None when all of it runs in the kernel.

    ``kernel_points`` (derived) says whether ``sequences.points(..., backend="drjit")``
    evaluates the family as a kernel: true when ``impl`` provides ``point_columns``
    (``sequences.backends``); a family without it is computed by its numpy ``points``
    under every backend.
    """
    name: str
    impl: Any
    sampler: bool = True
    count_limit: int | None = None
    net_at_powers_of_two: bool = False
    pair_net_params: tuple[tuple[str, Any], ...] = ()
    properties: tuple[Property, ...] = ()
    own_table: OwnTable | None = None
    table_max_mb: float = 256.0
    host_part: str | None = None

    @property
    def kernel_points(self) -> bool:
        return callable(getattr(self.impl, "point_columns", None))

    @property
    def scrambles(self) -> tuple[str, ...]:
        return tuple(self.impl.SCRAMBLES)

    @property
    def default_scramble(self) -> str:
        return self.impl.DEFAULT_SCRAMBLE

    @property
    def extensible(self) -> bool:
        return bool(self.impl.EXTENSIBLE)

    def params_for(self, scramble: str, params: dict) -> dict:
        """The family's parameters completed for ``scramble`` (the module's optional
        ``resolve_params(scramble, params)``; lattice adds the criterion its ``"baker"``
        scramble searches by), so that ``check_count``, ``base_words`` and
        ``pixel_words`` all see the same parameters. Without that function: ``params``."""
        resolve = getattr(self.impl, "resolve_params", None)
        return dict(params) if resolve is None else resolve(scramble, dict(params))

    def __post_init__(self):
        # the claims that can be checked without computing anything; the rest is
        # tests/test_family_contract.py's
        where = f"family {self.name!r}"
        if not (isinstance(self.name, str) and self.name.isidentifier()
                and self.name == self.name.lower()):
            raise ValueError(f"{where}: a family name must be a lower-case identifier")
        if not isinstance(self.impl, Points):
            raise TypeError(f"{where}: impl must provide SCRAMBLES and points()")
        if "none" not in self.scrambles:
            raise ValueError(f"{where}: SCRAMBLES must include 'none', the plain construction")
        if not self.sampler:
            return
        for form in (PixelForm,) + ((BaseTable,) if self.own_table is None else ()):
            if not isinstance(self.impl, form):
                raise TypeError(f"{where}: a sampler family's impl must provide the "
                                f"constants and functions of {form.__name__} "
                                "(lowdisc.sequences.families)")
        if self.default_scramble not in self.scrambles:
            raise ValueError(f"{where}: DEFAULT_SCRAMBLE {self.default_scramble!r} is not one "
                             f"of SCRAMBLES {self.scrambles}")
        validation.check_int(self.count_limit, f"{where}: count_limit", 1)
        names = [p.name for p in self.properties]
        if len(set(names)) != len(names):
            raise ValueError(f"{where}: property names repeat: {names}")


_REGISTRY: dict[str, Family] = {}


def register(family: Family) -> Family:
    """Add ``family`` to the registry (its name must be new). Mitsuba sees a new sampler
    family after the next ``lowdisc.register()``."""
    if not isinstance(family, Family):
        raise TypeError(f"register() takes a Family record, got {family!r}")
    if family.name in _REGISTRY:
        raise ValueError(f"a family named {family.name!r} is already registered")
    _REGISTRY[family.name] = family
    return family


def get(name: str) -> Family:
    """The record of family ``name``."""
    if name not in _REGISTRY:
        raise ValueError(f"unknown sequence {name!r}; choose one of {', '.join(_REGISTRY)}")
    return _REGISTRY[name]


def names(sampler: bool = False) -> tuple[str, ...]:
    """Names of the registered families in registration order (``sampler``: only those
    that back a Mitsuba sampler)."""
    return tuple(n for n, f in _REGISTRY.items() if f.sampler or not sampler)


# --- parsers of the built-in families' plugin properties --------------------------------

def _parse_trinomial(value, label):
    form = "two integers 'p,q' (e.g. '98,27')"
    if isinstance(value, str):
        pair = gfsr.trinomial_from_text(value)
        if pair is None:
            raise ValueError(f"{label} must be {form}, got {value!r}")
        return pair
    try:
        parts = tuple(value)
    except TypeError:
        parts = ()
    if len(parts) != 2:
        raise ValueError(f"{label} must be {form}, got {value!r}")
    return tuple(validation.check_int(v, f"{label} entry", 1) for v in parts)


def _parse_delay(value, label):
    # the upper bound (the period 2^p - 1 of the trinomial) is gfsr.check_count's
    return validation.check_int(value, label, 1,
                             what=" below the trinomial's period 2^p - 1 (default 100 p + 1)")


def _parse_generator(value, label):
    # coprimality with N (the sample count, or max_sample_count) is lattice.check_count's
    return validation.check_int(value, label, 1, what=" coprime with the lattice size N")


def _parse_criterion(value, label):
    if not isinstance(value, str) or value not in lattice.CRITERIA:
        raise ValueError(f"{label} must be one of "
                         f"{', '.join(map(repr, lattice.CRITERIA))}; got {value!r}")
    return value


def _parse_layout(value, label):
    return sobol.check_layout(value, label)


def _parse_blue_noise(value, label):
    return sobol.check_blue_noise(value, label)


# --- the built-in families, in the order lists show them ---------------------------------

register(Family("sobol", sobol, count_limit=hashing.MAX_COUNT, net_at_powers_of_two=True,
                pair_net_params=(("layout", "2d"),),
                properties=(Property("layout", _parse_layout),
                            Property("blue_noise", _parse_blue_noise))))
register(Family(
    "gfsr", gfsr, count_limit=gfsr.MAX_CAPACITY,
    properties=(Property("trinomial", _parse_trinomial), Property("delay", _parse_delay)),
    own_table=OwnTable(
        why="a GFSR word depends on the words before it, so kernels read the sequence "
            "from a table (random access by jump-ahead exists on the host only)",
        words=gfsr.kernel_table_words,
        fix="use scramble 'xor' or 'owen' (a per-pixel table) or fewer pixels or samples",
        release=gfsr.release_tables),
    host_part="the recurrence: a GFSR word depends on the words before it, so points() "
              "makes the word stream on the host (numpy doubling XORs) and the kernel "
              "scrambles and converts it",
    # the unrandomised form reads one stream for the whole image (512 MiB at 512x512,
    # 256 spp), so its default bound is its stream limit
    table_max_mb=1024.0))
register(Family("lattice", lattice, count_limit=lattice.MAX_POINTS,
                properties=(Property("generator", _parse_generator),
                            Property("criterion", _parse_criterion))))
register(Family("hammersley", hammersley, count_limit=hammersley.MAX_COUNT,
                net_at_powers_of_two=True))
register(Family("halton", halton, count_limit=hashing.MAX_COUNT))
# the baselines have no per-pixel form: Mitsuba's independent and stratified play them
register(Family("random", pseudorandom, sampler=False))
register(Family("jittered", jittered, sampler=False))
