"""Mitsuba 3 ``Sampler`` plugins for every sampler family registered in
``lowdisc.sequences`` (``sobol``, ``gfsr``, ``lattice``, ``hammersley``, ``halton``, and
any registered since: ``SAMPLER_TYPES``).

The sequence math lives in ``lowdisc.sequences``; this module only adapts a family's
per-pixel form (``pixel_words(j, pair, n, scramble, key)``) to Mitsuba's calling
convention, and takes everything family-specific (plugin properties, count limit, the
power-of-two warning, tables) from the family's registry record, so one sampler class
serves every family. Samples are pure functions of (pixel key, sample index j, dimension pair): no
per-lane state is stored, so in JIT variants the sampler traces into the renderer's fused
kernel at the cost of a few integer operations.

How Mitsuba calls a sampler (measured on 3.9.1; Mitsuba's src/render/integrator.cpp):

- JIT variants (``llvm_ad_*``, ``cuda_ad_*``): ``seed(seed, wavefront_size)`` once per
  pass, with ``wavefront_size = pixels * spp_per_pass`` and lane i rendering pixel
  ``i // spp_per_pass``. A Python sampler cannot read ``spp_per_pass``; we assume the
  render is one pass (spp_per_pass = sample_count, Mitsuba's default), so lane i is sample
  ``i % spp`` of pixel ``i // spp``. When Mitsuba renders several passes (integrator
  ``samples_per_pass`` below spp, or more than 2^32 samples in one wavefront) it calls
  ``advance()`` between them; we then raise an error instead of rendering a silently wrong
  image. ``lowdisc.render.render_passes`` renders in passes correctly, by moving the
  sampler's ``sample_offset`` forward instead.
- Scalar variants: the sampler is forked per thread and ``seed(s)`` per pixel with a seed
  unique to the pixel; ``advance()`` after every sample moves to the next index j. A
  pixel re-seeded after only part of its samples (multi-pass scalar rendering) raises
  (once: the next seed starts afresh). The scalar particle tracer (``ptracer``) seeds a
  clone once per range of many samples and advances through them all: past each
  ``sample_count`` samples the sampler goes on with the same point set under a fresh
  randomisation (keyed by the group's number), so each group is as stratified as a
  pixel's samples; ``scramble="none"`` has none and refuses the next sample.
- Adjoint integrators (``ptracer``) in JIT variants: one pass is ``film.size()`` x spp
  lanes with no pixel of their own (the lanes' paths start on lights); lanes are grouped
  by spp all the same, and ``bind_film`` tells the sampler to count the whole film's
  pixels, not the crop's and border's, when it derives the per-pass count.

Every call to ``next_1d``/``next_2d`` consumes one dimension *pair*; ``next_1d`` returns
the first coordinate of its pair. Pair 0 is therefore the position in the pixel (Mitsuba's
first call). The pixel key is a hash of (render seed, the sampler's ``seed`` property,
pixel): the same seeds give a bit-identical image, and any other pair of seeds an
independent randomisation (the two seeds are hashed apart, not added: sampler seed 1 with
render seed 0 is not sampler seed 0 with render seed 1). The seeds and the dimension
counter are opaque JIT variables: renders that differ only in seeds reuse the compiled
kernel.
"""

from __future__ import annotations

import contextlib

import math
import numbers

import drjit as dr
import mitsuba as mi
import numpy as np

from .. import sequences
from ..sequences import arrays, hashing, zorder
from .. import validation


def __getattr__(attr: str):
    # read from the registry on every access: it includes families registered at run time
    if attr == "SAMPLER_TYPES":
        return sequences.SAMPLER_NAMES
    raise AttributeError(f"module {__name__!r} has no attribute {attr!r}")


def count_limit(name: str) -> int:
    """The largest max_sample_count sampler ``name`` accepts (its family's limit;
    sample_count stops at Mitsuba's 32-bit bound below it: ``_count_bound``)."""
    return sequences.record(name).count_limit


# Mitsuba's samplers keep their sample count in a uint32_t
MITSUBA_MAX_COUNT = 0xFFFFFFFF


def film_pass_size(film, adjoint: bool = False, border: bool = True) -> tuple[int, int]:
    """(width, height) of the pixels one of Mitsuba's passes covers on ``film``: the whole
    film (``film.size()``) for an adjoint integrator (ptracer); else its crop, plus the
    filter's border on each side where the film samples it (``border``)."""
    if adjoint:
        w, h = (int(v) for v in film.size())
        return w, h
    w, h = (int(v) for v in film.crop_size())
    if border and film.sample_border():
        b = int(film.rfilter().border_size())
        w, h = w + 2 * b, h + 2 * b
    return w, h


def _power_text(n: int) -> str:
    return f" (2^{n.bit_length() - 1})" if n & (n - 1) == 0 else ""


def _count_bound(family) -> tuple[int, str]:
    """The largest sample_count a sampler of ``family`` takes, and the words saying why:
    the family's limit, or Mitsuba's 32-bit count below it."""
    limit = family.count_limit
    if limit > MITSUBA_MAX_COUNT:
        return MITSUBA_MAX_COUNT, " (Mitsuba keeps the sample count in 32 bits)"
    return limit, _power_text(limit)


def _parse_table_max_mb(name: str, value) -> float:
    if isinstance(value, bool) or not isinstance(value, numbers.Real) or \
            not math.isfinite(value) or not value > 0:
        raise ValueError(f"{name} sampler: table_max_mb must be a finite number > 0 (MiB, "
                         f"the largest look-up table it may build), got {value!r}")
    return float(value)


BLUE_NOISE_UNBOUND = (
    "lowdisc {name} sampler: blue_noise=true orders the pixels along a Morton (Z) curve, "
    "so it needs the image's width and height, and no film is bound to this sampler: a "
    "Python sampler cannot see its sensor, and the wavefront size (pixels x spp) does not "
    "give the width. Call lowdisc.bind_film(scene) once after loading the scene "
    "(lowdisc.mitsuba_plugins.scenes.load_scene and the benchmark loaders do it for "
    "you), or set blue_noise to false.")

BLUE_NOISE_NOT_A_PASS = (
    "lowdisc {name} sampler: blue_noise=true: this wavefront of {size} lanes is not a pass "
    "over the bound film ({width}x{height} pixels, {spp} samples each), so its lanes "
    "cannot be given pixel coordinates; bind the sampler to the film it renders "
    "(lowdisc.bind_film(scene)).")


TABLE_UNUSED_IN_SCALAR = (
    "{label}: table=true has no effect in {variant}: scalar variants generate every "
    "sample (the same samples a table would give), since Mitsuba seeds each pixel there "
    "with an unbounded number that no table can cover; use a JIT variant (llvm_ad_*, "
    "cuda_ad_*) to read samples from a look-up table.")

BLUE_NOISE_SHORT_OF_CAPACITY = (
    "{label}: blue_noise with max_sample_count {top} above sample_count {spp}: a pixel's "
    "{spp} samples take part of its block of {block} sequence indices, so neighbouring "
    "pixels' samples do not form nets together and the error stays nearly white until "
    "the image reaches max_sample_count (each pixel is still a net; estimates stay "
    "unbiased). For blue noise at {spp} spp leave max_sample_count unset.")

BLUE_NOISE_UNRANDOMISED_TILES = (
    "lowdisc {name} sampler: blue_noise with scramble='none' needs the image in one Morton "
    "tile, and {width}x{height} pixels at {spp} samples need {tiles} tiles of {side}x{side} "
    "(2 x Morton levels + {bits} index bits <= 32): unrandomised, every tile would repeat "
    "the first one's samples. Use a scramble (owen, the default), or fewer pixels or "
    "samples.")


BOUND_MULTIPASS_MESSAGE = (
    "lowdisc {name} sampler: Mitsuba is rendering this image in several passes, but the "
    "wavefront read as one whole pass over the bound film, as {kind} integrator lays it "
    "out (bind_film). If another integrator renders than the one bound (mi.render(scene, "
    "integrator=...)), bind again with it: sampler.bind_film(film, integrator); or use "
    "lowdisc.render.render_passes(scene, spp=..., passes=...).")

SCALAR_MULTIPASS_MESSAGE = (
    "lowdisc {name} sampler: seed() came after {done} of the pixel's {spp} samples. "
    "Mitsuba does this when it renders in several passes (the integrator's "
    "samples_per_pass below the sample count): in a scalar variant each pass would "
    "restart the pixel's point set, so the sampler refuses rather than render a wrong "
    "image (bind_film does not help here). Render in one pass, or use "
    "lowdisc.render.render_passes(scene, spp=..., passes=...). A script that drives the "
    "sampler itself should draw all {spp}, with advance() after each, before seeding "
    "again, or seed a fork(); the sampler stays usable, and the next seed() starts "
    "afresh.")

SCALAR_SPENT_MESSAGE = (
    "{label}: all {spp} samples of this seed are drawn, and scramble='none' has no "
    "second randomisation to go on with (Mitsuba's scalar ptracer seeds once per range "
    "of many samples). Use a scramble (the randomised samplers go on with a freshly "
    "randomised point set for every further {spp} samples), a JIT variant, or seed() "
    "again.")


def blue_noise_key(seed, base_seed, tile):
    """The key of tile ``tile`` (row-major tile number, 0 when the image is one tile) under
    the render seed ``seed`` and the sampler's ``seed`` property ``base_seed``: the same
    for every pixel of the tile (``sequences.zorder``). Four words, so it never equals a
    pixel key of the default layout (three)."""
    return hashing.hash_words(seed, base_seed, tile, 0xB1E)


MULTIPASS_MESSAGE = (
    "lowdisc {name} sampler: Mitsuba is rendering this image in several passes "
    "(the integrator's samples_per_pass is below the sample count, or the wavefront "
    "would exceed 2^32 samples). A Python sampler cannot see the per-pass sample count "
    "unless it knows the film, so it cannot assign its samples to pixels correctly; it "
    "refuses rather than render a wrong image. Call lowdisc.bind_film(scene) once after "
    "loading the scene (the sampler then reads the per-pass count off the film's pixel "
    "count), or use lowdisc.render.render_passes(scene, spp=..., passes=...), which "
    "moves the sampler's sample_offset forward between passes.")


def _read_properties(family: sequences.Family, props) -> dict:
    """Validated construction parameters of a sampler of ``family`` from Mitsuba Properties.

    Every error names the plugin, the parameter and what it accepts. Values are read
    untyped (Properties holds what the dict or XML gave: an XML ``<float>`` is a float) and
    checked here, so a float, string or NaN never reaches an int() or a comparison.
    Integers follow the package's one rule (validation.check_int: 3.7, 3.0, True and "3" are
    refused, never truncated or converted)."""
    name = family.name

    def get(key, default):
        return props[key] if key in props else default

    limit, what = _count_bound(family)
    count = validation.check_int(get("sample_count", 4), f"{name} sampler: sample_count", 1,
                                 limit, what=what)
    scramble = get("scramble", family.default_scramble)
    if not isinstance(scramble, str) or scramble not in family.scrambles:
        raise ValueError(f"{name} sampler: scramble must be one of "
                         f"{', '.join(map(repr, family.scrambles))}; got {scramble!r}")
    # the seed is hashed as one 32-bit word: larger values would wrap
    seed = validation.check_int(get("seed", 0), f"{name} sampler: seed", 0, 2 ** 32 - 1,
                             what=" (a 32-bit word)")
    params = {p.name: p.parse(props[p.name], f"{name} sampler: {p.name}")
              for p in family.properties if p.name in props}
    # defaults that depend on the scramble (lattice "baker": its generator criterion),
    # resolved once, so the count check, the table and the kernel use the same ones
    params = family.params_for(scramble, params)
    table = get("table", family.own_table is not None)
    if not isinstance(table, bool):
        raise ValueError(f"{name} sampler: table must be a boolean, got {table!r}")
    if family.own_table is not None and not table:
        raise ValueError(f"{name} sampler: table must be true: {family.own_table.why}")
    table_max_mb = _parse_table_max_mb(name, get("table_max_mb", family.table_max_mb))
    if params.get("blue_noise") and table:
        raise ValueError(f"{name} sampler: blue_noise and table cannot both be true: a "
                         "look-up table holds one pixel's indices, and the blue-noise "
                         "layout reads indices across the whole image")
    max_count = validation.check_int(get("max_sample_count", 0), f"{name} sampler: "
                                 "max_sample_count", 0, family.count_limit,
                                 what=f"{_power_text(family.count_limit)} (0: the sample count)")
    if max_count and max_count < count:
        raise ValueError(f"{name} sampler: max_sample_count ({max_count}) must be at least "
                         f"sample_count ({count})")
    # the parameters that depend on the set size (a generator coprime with N, a delay
    # below the trinomial's period): the family's own check, named after the plugin
    for size in (count, max_count) if max_count else (count,):
        try:
            family.impl.check_count(int(size), **params)
        except ValueError as err:
            raise ValueError(f"{name} sampler: {err}") from None
    if table and family.own_table is None:
        try:                                                                  # validates
            family.impl.base_table_length(int(count), scramble, None, 1, **params)
        except ValueError as err:
            raise ValueError(f"{name} sampler: {err}") from None
    return {"sample_count": int(count), "scramble": scramble, "base_seed": int(seed),
            "params": params, "max_sample_count": int(max_count), "table": bool(table),
            "table_max_mb": float(table_max_mb)}


class LowdiscSampler:
    """The sampler of every lowdisc family; ``family`` (a ``sequences.Family``) says which.

    Mitsuba's ``Sampler`` is another class in every variant, and nanobind lets a Python
    class derive from one bound class only (no mixins), so this class is not itself a
    Sampler: ``sampler_class`` puts its methods on the active variant's ``mi.Sampler``
    (once per variant), then derives one class per family that only sets ``family``. For
    the same reason the methods never call ``super()``: they reach the C++ base as
    ``self._mitsuba_base``, that variant's ``mi.Sampler``.
    """

    family: sequences.Family   # set on each family's class
    _mitsuba_base = None       # the variant's mi.Sampler
    _jit = False               # whether that variant is a JIT one

    def __init__(self, props=None, config=None):
        props = mi.Properties() if props is None else props
        self._mitsuba_base.__init__(self, props)
        self._in_base = False
        self.config = dict(config) if config is not None else \
            _read_properties(self.family, props)
        self.sample_offset = 0
        self._pixel_key = None
        self._index = None
        self._dim = None
        self._pixel = None
        self._pixels = 1
        self._static_dim = None
        self._film = None          # bind_film: the film whose pixels the wavefront covers
        self._film_adjoint = False  # bind_film: whether an adjoint integrator renders it
        self._per_pass = None      # samples per pixel in each of Mitsuba's passes
        self._advances = 0         # scalar: advance() calls since the last seed()
        self._seed_word = 0        # scalar: the last seed
        self._spent = False        # scalar, scramble="none": the seed's samples are drawn
        self._zorder = None        # blue_noise: per lane, the pixel's Morton code in its tile
        self._zlevels = 0          # blue_noise: the Morton levels of a tile
        self._zorder_error = None  # blue_noise: why the last seed could not lay pixels out
        if self.blue_noise and not self._jit:
            raise ValueError(
                f"{self._label()}: blue_noise needs a JIT variant (llvm_ad_*, cuda_ad_*): "
                f"in {mi.variant()} Mitsuba renders block by block and seeds every pixel "
                "separately, so the sampler never sees the image's pixel layout")
        if self.config["table"] and self.family.own_table is None and not self._jit:
            mi.Log(mi.LogLevel.Warn, TABLE_UNUSED_IN_SCALAR.format(
                label=self._label(), variant=mi.variant()))
        self.set_sample_count(self.config["sample_count"])
        top = self.config["max_sample_count"]
        if self.blue_noise and top > self.sample_count():
            mi.Log(mi.LogLevel.Warn, BLUE_NOISE_SHORT_OF_CAPACITY.format(
                label=self._label(), spp=self.sample_count(), top=top,
                block=1 << hashing.index_bits(top)))

    # -- configuration ---------------------------------------------------------
    @property
    def scramble(self) -> str:
        return self.config["scramble"]

    @property
    def blue_noise(self) -> bool:
        """Whether pixels share one sequence along a Morton curve (the ``blue_noise``
        option of families that have it, sobol; ``sequences.zorder``)."""
        return bool(self.config["params"].get("blue_noise", False))

    def needs_film(self) -> bool:
        """Whether this sampler cannot render without a bound film (``bind_film``):
        true with ``blue_noise``, which needs the image's width and height."""
        return self.blue_noise

    def _label(self) -> str:
        return f"{self.family.name} sampler"

    def sequence_length(self) -> int:
        """The largest sample index + 1 a pixel may use: ``max_sample_count`` when set,
        else sample_offset + sample_count. It fixes the index shuffles (the families call
        it their ``capacity``)."""
        need = self.sample_offset + self.sample_count()
        if self.config["max_sample_count"]:
            if need > self.config["max_sample_count"]:
                raise ValueError(
                    f"{self._label()}: sample_offset + sample_count = {need} exceeds "
                    f"max_sample_count = {self.config['max_sample_count']}")
            return self.config["max_sample_count"]
        return need

    # Python code that calls seed() or set_sample_count() reaches these overrides
    # directly, and their base call goes through Mitsuba's binding, which dispatches to
    # the Python override once more (Mitsuba's C++ calls them once). _base_call marks
    # that inner call, which then only updates the C++ base.
    def _base_call(self, method, *args):
        self._in_base = True
        try:
            getattr(self._mitsuba_base, method)(self, *args)
        finally:
            self._in_base = False

    def set_sample_count(self, spp):
        if self._in_base:
            return self._mitsuba_base.set_sample_count(self, spp)
        family = self.family
        limit, what = _count_bound(family)
        spp = validation.check_int(spp, f"{self._label()}: sample_count", 1, limit,
                                   what=what)
        count = self._checked_count(spp)
        top = self.config["max_sample_count"]
        if top and self.sample_offset + count > top:
            raise ValueError(
                f"{self._label()}: sample_count {count} (from sample_offset "
                f"{self.sample_offset}) exceeds max_sample_count = {top}: at most "
                f"{top - self.sample_offset}, or raise max_sample_count first")
        if count != spp:
            mi.Log(mi.LogLevel.Warn, f"{self._label()}: sample count {spp} is not "
                   f"supported, rounding to {count}")
        elif family.net_at_powers_of_two and count & (count - 1):
            mi.Log(mi.LogLevel.Warn, f"{self._label()}: {count} samples per pixel is not a "
                   "power of two, so a pixel's samples do not form a (0, m, 2)-net" +
                   (" and, with blue_noise, neighbouring pixels' samples no longer form "
                    "nets together (the error is less blue; estimates stay unbiased)"
                    if self.blue_noise else ""))
        self._base_call("set_sample_count", count)

    def set_max_sample_count(self, count: int) -> None:
        """Fix the largest number of samples a pixel will use (0: the sample count).

        Sequences fix their index shuffles by it, so every prefix read in later passes
        continues the same randomised sequence; a point set becomes a set of ``count``
        points read in table order (the paper's proposal for adaptive sampling).
        """
        limit = self.family.count_limit
        count = validation.check_int(count, f"{self._label()}: max_sample_count", 0, limit,
                                  what=_power_text(limit))
        if count:
            self._checked_count(int(count))
        self.config["max_sample_count"] = int(count)

    def _checked_count(self, count: int) -> int:
        """The family's count for ``count`` samples (``check_count``), its refusal
        prefixed with the sampler's label (a count can be refused by a parameter, e.g.
        a lattice generator that is not coprime with it)."""
        try:
            return self.family.impl.check_count(count, **self.config["params"])
        except ValueError as err:
            raise ValueError(f"{self._label()}: {err}") from None

    def set_sample_offset(self, offset: int) -> None:
        """Start every pixel at sample index ``offset`` (passes, progressive rendering)."""
        offset = validation.check_int(offset, f"{self._label()}: sample_offset", 0)
        if offset and not self.family.extensible and not self.config["max_sample_count"]:
            extensible = [n for n in sequences.SAMPLER_NAMES
                          if sequences.record(n).extensible]
            raise ValueError(f"{self._label()}: a {self.family.name} point set is fixed by "
                             "its sample count and cannot be extended by sample_offset "
                             "unless max_sample_count fixes the set (then it is read in "
                             f"table order); the sequences ({', '.join(extensible)}) "
                             "extend freely")
        self.sample_offset = int(offset)

    def point_count(self) -> int:
        """Points of the per-pixel point set (point sets) or sample count (sequences)."""
        if not self.family.extensible and self.config["max_sample_count"]:
            return self.config["max_sample_count"]
        return self.sample_count()

    def bind_film(self, film, integrator=None) -> None:
        """Tell the sampler which film its sensor renders (``lowdisc.bind_film(scene)``
        does it for every sensor of a scene, with the scene's integrator). Mitsuba's
        ``seed(seed, wavefront_size)`` gives ``pixels * spp_per_pass``; knowing the
        film's pixels (read at every seed, so a resized film is seen), the sampler
        derives Mitsuba's per-pass count and renders multi-pass images
        (``samples_per_pass``, or wavefronts over 2^32 samples, which Mitsuba splits by
        itself) correctly instead of refusing them. ``None`` unbinds.

        What "pixels" means depends on the integrator: a sampling integrator (``path``,
        ``direct``, ...) covers the film's crop plus the filter's border where the film
        samples it; an adjoint one (``ptracer``) covers the whole film
        (``film.size()``), whatever the crop. ``integrator`` (the one that will render;
        ``lowdisc.bind_film(scene)`` passes the scene's) says which; without it the
        sampler takes a sampling integrator, as before the argument existed. Its
        readings come first (one pass, then passes); where neither fits, one pass of
        the other kind is taken (a ptracer pass over a cropped film, say). A wavefront
        can fit both kinds (a 12x8 film with a sampled border of 2 at 16 spp: one
        ptracer pass of 96 pixels, or two path passes of 192 pixels x 8): then the bound
        kind decides, so bind again before rendering with another integrator
        (``mi.render(scene, integrator=...)``), or a pass may sample only part of each
        point set."""
        if film is not None and not hasattr(film, "crop_size"):
            raise TypeError(f"{self._label()}: bind_film takes a Mitsuba film (or None), "
                            f"got {type(film).__name__}")
        if integrator is not None and not isinstance(integrator, mi.Integrator):
            raise TypeError(f"{self._label()}: bind_film's integrator must be a Mitsuba "
                            f"integrator (or None), got {type(integrator).__name__}")
        self._film = film
        self._film_adjoint = isinstance(integrator, mi.AdjointIntegrator)

    def _film_size(self, border: bool = True) -> tuple[int, int] | None:
        """(width, height) of the pixels a pass of a sampling integrator covers on the
        bound film: its crop, plus the filter's border on each side where the film
        samples it (``border``), as Mitsuba lays out its wavefront; None when no film is
        bound."""
        return None if self._film is None else film_pass_size(self._film, border=border)

    def _pass_sizes(self) -> list[tuple[int, int]]:
        """The (width, height) a pass may cover on the bound film: the bound kind of
        integrator's first (sampling: crop + border; adjoint: the whole film,
        ``film.size()``), then the other kind's; empty when no film is bound."""
        if self._film is None:
            return []
        sampling = self._film_size()
        adjoint = film_pass_size(self._film, adjoint=True)
        order = [adjoint, sampling] if self._film_adjoint else \
            [sampling, adjoint]
        return list(dict.fromkeys(order))

    def _lay_out_zorder(self, pixel, seed, pixels: int, size: int | None = None,
                        spp: int = 0) -> None:
        """blue_noise: the Morton code of every lane's pixel within its tile
        (``_zorder``), the tile's key (``_pixel_key``) and the tile's levels, from the
        bound film; where that is impossible (no film, a wavefront that is not a pass over
        it) the reason, which the first sample drawn raises (seed itself is also called
        outside renders, e.g. by mi.render with one lane after an image is done).
        ``size`` (lanes) and ``spp`` (per pixel) are checked to be one pass over the film
        where given (Mitsuba's layout); ``seed_lanes`` gives the pixels explicitly."""
        self._zorder = None
        sizes = self._pass_sizes()
        if not sizes:
            self._zorder_error = BLUE_NOISE_UNBOUND.format(name=self.family.name)
            return
        # Mitsuba's passes cover crop + border (ptracer: the whole film); lowdisc.render's
        # progressive loop (seed_lanes) numbers the crop's pixels alone
        for w, h in dict.fromkeys(sizes + [self._film_size(border=False)]):
            if pixels == w * h and (size is None or size == pixels * spp):
                break
        else:
            w, h = sizes[0]
            self._zorder_error = BLUE_NOISE_NOT_A_PASS.format(
                name=self.family.name, size=size if size is not None else f"{pixels} pixels'",
                width=w, height=h, spp=spp or "?")
            return
        bits = hashing.index_bits(self.sequence_length())
        levels = zorder.tile_levels(w, h, bits)
        if self.scramble == "none" and levels < zorder.levels(w, h):
            side = 1 << levels
            self._zorder_error = BLUE_NOISE_UNRANDOMISED_TILES.format(
                name=self.family.name, width=w, height=h, spp=self.sequence_length(),
                tiles=-(-w // side) * -(-h // side), side=side, bits=bits)
            return
        if w & (w - 1) == 0:
            x, y = pixel & (w - 1), pixel >> int(math.log2(w))
        else:
            y = pixel // w
            x = pixel - y * w
        mask = (1 << levels) - 1
        self._zorder = zorder.encode(x & mask, y & mask)
        self._zlevels = levels
        tiles_x = -(-w >> levels)
        tile = (y >> levels) * tiles_x + (x >> levels)
        self._pixel_key = blue_noise_key(seed, dr.opaque(mi.UInt32, self.config["base_seed"]),
                                         tile)
        self._zorder_error = None

    def _samples_per_pass(self, size: int, spp: int) -> int:
        """Samples of each pixel in this wavefront: ``spp`` (one pass) unless the bound
        film says Mitsuba renders fewer per pass (``bind_film``: the bound kind of
        integrator's readings, one pass then passes, before one pass of the other)."""
        counts = [w * h for w, h in self._pass_sizes()]
        if not counts:
            return spp
        order = [(counts[0], True), (counts[0], False)] + [(p, True) for p in counts[1:]]
        for pixels, one_pass in order:
            if one_pass and size == pixels * spp:
                return spp
            if not one_pass and size % pixels == 0 and size // pixels < spp \
                    and spp % (size // pixels) == 0:
                return size // pixels
        # not a pass over the film (mi.render re-seeds a 1-lane wavefront when done)
        dividing = [p for p in counts if size % p == 0]
        if not dividing:
            return spp
        per = size // dividing[0]
        raise RuntimeError(
            f"{self._label()}: a wavefront of {size} samples over the film's "
            f"{dividing[0]} pixels is {per} samples per pixel in this pass, which does not "
            f"divide the sample count {spp} (Mitsuba's samples_per_pass, or its split of "
            "a wavefront over 2^32 samples): the passes would not cover each pixel's point "
            "set; choose a sample count that the per-pass count divides")

    @contextlib.contextmanager
    def restored_counts(self):
        """Restore sample_count, max_sample_count and sample_offset when the block ends
        (render_passes and render_progressive change them for their rounds)."""
        saved = (self.sample_count(), self.config["max_sample_count"], self.sample_offset)
        try:
            yield self
        finally:
            self.set_max_sample_count(saved[1])
            self.sample_offset = saved[2]
            self.set_sample_count(saved[0])

    def seed_lanes(self, seed, pixel, index, pixels: int) -> None:
        """Seed a wavefront laid out by the caller: lane i is sample ``index[i]`` of pixel
        ``pixel[i]`` (of ``pixels`` in the image), keyed by ``seed`` (a UInt32 per lane or
        one value). lowdisc.render's progressive loop uses it to render only the pixels
        it chooses."""
        if not self._jit:
            raise RuntimeError(f"{self._label()}: seed_lanes needs a JIT variant")
        self._base_call("seed", 0, dr.width(pixel))
        self._pixel = mi.UInt32(pixel)
        self._pixels = int(pixels)
        self._pixel_key = hashing.hash_words(
            mi.UInt32(seed), dr.opaque(mi.UInt32, self.config["base_seed"]), self._pixel)
        self._index = mi.UInt32(index)
        self._dim = dr.opaque(mi.UInt32, 0)
        self._static_dim = 0
        if self.blue_noise:
            self._lay_out_zorder(self._pixel, mi.UInt32(seed), self._pixels)

    # -- Mitsuba's interface ---------------------------------------------------
    def seed(self, seed, wavefront_size=0xFFFFFFFF):
        if self._in_base:
            return self._mitsuba_base.seed(self, seed, wavefront_size)
        self._base_call("seed", seed, wavefront_size)
        base = self.config["base_seed"]
        if self._jit:
            size = self.wavefront_size()
            # lane i is sample i % per of pixel i // per; per is the sample count unless
            # Mitsuba renders in passes and the bound film tells (bind_film)
            spp = self._samples_per_pass(size, self.sample_count())
            self._per_pass = spp
            lane = dr.arange(mi.UInt32, size)
            if spp & (spp - 1) == 0:
                pixel = lane >> int(math.log2(spp))
            else:
                pixel = lane // spp
            s = mi.UInt32(seed)
            dr.make_opaque(s)
            self._pixel = pixel
            self._pixels = max(1, -(-size // spp))
            # render seed and sampler seed are hashed apart, never added (seed 1 of
            # render 0 is not seed 0 of render 1); both opaque, so no recompilation
            self._pixel_key = hashing.hash_words(s, dr.opaque(mi.UInt32, base), pixel)
            offset = dr.opaque(mi.UInt32, self.sample_offset)
            self._index = lane - pixel * spp + offset
            self._dim = dr.opaque(mi.UInt32, 0)
            self._static_dim = 0
            if self.blue_noise:
                self._lay_out_zorder(pixel, s, self._pixels, size, spp)
        else:
            _warn_scalar_cost(self.family.name)
            # A pixel re-seeded after only some of its samples means Mitsuba is
            # rendering in passes: each pass would restart the pixel's sequence (a
            # point set would sample only a strip of the pixel). Refuse, as in JIT.
            done = self._advances
            # the refused seed still restarts the count, so the sampler stays usable:
            # the next seed() starts afresh
            self._advances = 0
            if 0 < done < self.sample_count():
                self._pixel_key = None   # no sample of the abandoned pixel goes on
                raise RuntimeError(SCALAR_MULTIPASS_MESSAGE.format(
                    name=self.family.name, done=done, spp=self.sample_count()))
            # Scalar variants seed each pixel with a number unique to it: it serves as
            # the pixel's number (the block of the global sequence in unrandomised mode).
            self._seed_word = int(seed)
            self._pixel = hashing.word(int(seed))
            self._pixels = 1
            self._pixel_key = hashing.hash_words(int(seed), base)
            self._index = hashing.word(self.sample_offset)
            self._dim = 0
            self._spent = False

    def advance(self):
        if self._jit:
            # Mitsuba calls it between its passes (JIT variants call it nowhere else):
            # the next pass renders each pixel's next per-pass block of samples
            per = self._per_pass
            if per is None or per >= self.sample_count():
                if self._film is not None:
                    raise RuntimeError(BOUND_MULTIPASS_MESSAGE.format(
                        name=self.family.name,
                        kind="an adjoint" if self._film_adjoint else "a sampling"))
                raise RuntimeError(MULTIPASS_MESSAGE.format(name=self.family.name))
            self._index = self._index + dr.opaque(mi.UInt32, per)
            self._dim = dr.opaque(mi.UInt32, 0)
            self._static_dim = 0
            return
        # (the C++ base only moves counters that lowdisc does not use: not called, so
        # that advance() from Python moves on one sample, not two)
        self._index = self._index + 1
        self._dim = 0
        self._advances += 1
        spp = self.sample_count()
        if self._advances % spp == 0 and self._pixel_key is not None:
            # All of the seed's samples are drawn (path calls this after a pixel's last
            # sample). Mitsuba's scalar particle tracer (ptracer) seeds once per range
            # of many samples and advances through all of them: each further group of
            # spp samples is the same point set under a fresh randomisation, keyed by
            # the group's number, so every group is as well stratified as a pixel's
            # samples, and none repeats another. scramble="none" has no second
            # randomisation: the next sample drawn refuses (_pair).
            self._pixel_key = hashing.hash_words(self._seed_word, self.config["base_seed"],
                                                 self._advances // spp)
            self._index = hashing.word(self.sample_offset)
            self._spent = self.scramble == "none"

    # -- look-up tables (the paper's section 5.2) -------------------------------
    def _base(self):
        """None, or a function reading the family's base words from a table."""
        family = self.family
        if family.own_table is not None:
            # the family's pixel_words always reads its own table; bound it all the same
            self._check_table_bytes(self.table_bytes())
            return None
        if not self.config["table"] or not self._jit:
            # Scalar variants generate: a table gives the same samples by definition,
            # and their per-pixel numbering (Mitsuba's seeds) has no bounded range.
            return None
        n, cap = self.point_count(), self.sequence_length()
        key = (n, cap, self._pixels if self.scramble == "none" else 1)
        cache_key = (family.name, self.scramble, key, tuple(self.config["params"].items()))
        cached = _TABLES.get(cache_key)
        if cached is None:
            length = family.impl.base_table_length(n, self.scramble, cap, key[2],
                                                   **self.config["params"])
            self._check_table_bytes(8 * length)
            w0, w1 = family.impl.base_words(np.arange(length, dtype=np.uint32), n,
                                            **self.config["params"])
            cached = (np.ascontiguousarray(w0, dtype=np.uint32),
                      np.ascontiguousarray(w1, dtype=np.uint32), {})
            _TABLES[cache_key] = cached
        t0, t1, device = cached
        # on every use: a cached table was checked against its builder's bound only
        self._check_table_bytes(t0.nbytes + t1.nbytes)
        self._table_bytes = t0.nbytes + t1.nbytes
        return lambda i: (arrays.gather(t0, i, device), arrays.gather(t1, i, device))

    def _check_table_bytes(self, nbytes: int) -> None:
        limit = self.config["table_max_mb"] * 2 ** 20
        if nbytes > limit:
            own = self.family.own_table
            fix = own.fix if own is not None else "set table to false to generate on the fly"
            raise ValueError(
                f"{self._label()}: its look-up table would take {nbytes / 2**20:.1f} MiB, "
                f"more than table_max_mb = {self.config['table_max_mb']:g}; raise "
                f"table_max_mb, or {fix}")

    def table_bytes(self) -> int:
        """Bytes of the look-up table the last samples were read from (0: none)."""
        own = self.family.own_table
        if own is not None:
            return 4 * own.words(self.point_count(), self.scramble, self.sequence_length(),
                                 self._pixels)
        return getattr(self, "_table_bytes", 0)

    def _pair(self):
        if self._pixel_key is None:
            raise RuntimeError(f"{self._label()}: seed() must be called before sampling")
        if not self._jit and self._spent:
            raise RuntimeError(SCALAR_SPENT_MESSAGE.format(label=self._label(),
                                                           spp=self.sample_count()))
        zorder_args = {}
        if self.blue_noise:
            if self._zorder is None:
                raise RuntimeError(self._zorder_error or
                                   BLUE_NOISE_UNBOUND.format(name=self.family.name))
            zorder_args = {"zorder_levels": self._zlevels}
        pair = self._dim
        self._dim = pair + 1
        if self._jit:
            # Outside symbolic loops and calls the pair is known when tracing: pass it as
            # a Python int, so the family compiles just that pair's code (pair 0 skips its
            # index shuffle). Inside one, a traced body runs for every iteration, so the
            # pair must be the JIT counter; from then on it is.
            if self._static_dim is not None and not dr.flag(dr.JitFlag.SymbolicScope):
                pair = self._static_dim
                self._static_dim += 1
            else:
                self._static_dim = None
        return self.family.impl.pixel_words(
            self._index, pair if self._jit else int(pair), self.point_count(), self.scramble,
            self._pixel_key, capacity=self.sequence_length(),
            pixel=self._pixel if self._zorder is None else self._zorder,
            pixels=self._pixels, base=self._base(), **self.config["params"], **zorder_args)

    def next_1d(self, active=True):
        w0, _ = self._pair()
        x = arrays.to_float32(w0)
        return x if self._jit else float(x[0])

    def next_2d(self, active=True):
        w0, w1 = self._pair()
        x, y = arrays.to_float32(w0), arrays.to_float32(w1)
        return mi.Point2f(x, y) if self._jit else mi.Point2f(float(x[0]), float(y[0]))

    def schedule_state(self):
        dr.schedule(self._pixel_key, self._index, self._dim, self._pixel)
        if self._zorder is not None:
            dr.schedule(self._zorder)

    def fork(self):
        # constructed with today's count: max_sample_count may have been set below the
        # count the sampler was loaded with (render_passes does), which the constructor
        # would refuse
        other = type(self)(config={**self.config, "sample_count": self.sample_count()})
        other.sample_offset = self.sample_offset
        other._film, other._film_adjoint = self._film, self._film_adjoint
        return other

    def clone(self):
        other = self.fork()
        if self._pixel_key is not None:
            if self.wavefront_size():
                other._base_call("seed", 0, self.wavefront_size())  # the base's size
            for attr in ("_pixel_key", "_index", "_pixel"):
                value = getattr(self, attr)
                setattr(other, attr, type(value)(value) if self._jit else value.copy())
            other._dim = type(self._dim)(self._dim) if self._jit else self._dim
            other._static_dim = self._static_dim
            other._pixels = self._pixels
            other._per_pass = self._per_pass
            other._zorder = None if self._zorder is None else type(self._zorder)(self._zorder)
            other._zlevels = self._zlevels
            other._zorder_error = self._zorder_error
            other._advances, other._seed_word = self._advances, self._seed_word
            other._spent = self._spent
        return other

    def to_string(self):
        extras = "".join(f", {k}={v}" for k, v in self.config["params"].items())
        return (f"{self.family.name}[sample_count={self.sample_count()}, "
                f"scramble={self.scramble!r}, seed={self.config['base_seed']}{extras}]")

    def __repr__(self):
        return self.to_string()


def _variant_base() -> type:
    """LowdiscSampler's methods on the active variant's mi.Sampler (one class per variant)."""
    variant = mi.variant()
    base = _BASES.get(variant)
    if base is None:
        namespace = {k: v for k, v in vars(LowdiscSampler).items()
                     if k not in ("__dict__", "__weakref__")}
        namespace.update(_mitsuba_base=mi.Sampler, _jit=dr.is_jit_v(mi.Float))
        base = _BASES[variant] = type("LowdiscSampler", (mi.Sampler,), namespace)
    return base


def sampler_class(name: str) -> type:
    """The Sampler class of family ``name`` for the active Mitsuba variant (a new class
    each call; ``register`` keeps the ones Mitsuba instantiates)."""
    if name not in sequences.SAMPLER_NAMES:
        raise ValueError(f"unknown lowdisc sampler {name!r}; choose one of "
                         f"{', '.join(sequences.SAMPLER_NAMES)}")
    family = sequences.record(name)
    return type(f"{name.capitalize()}Sampler", (_variant_base(),), {
        "family": family,
        "__doc__": f"lowdisc ``{name}`` sampler (see lowdisc.mitsuba_plugins.samplers)."})


SCALAR_COST_MESSAGE = (
    "lowdisc {name} sampler in {variant}: scalar variants call Python for every sample, "
    "about 0.5-1 ms per next_1d/next_2d on a 2-core machine against 0.3 us for "
    "independent (experiments/bench_scalar_sampler.py), so an image of P pixels at N spp "
    "drawing D dimensions takes about P x N x D ms (16x16 at 16 spp, 8 dimensions: about "
    "half a minute). For anything larger render in an llvm_ad_* variant (it needs libLLVM "
    ">= 19: apt-get install -y libllvm19) or cuda_ad_*, where the sampler is compiled into "
    "the kernel at no extra cost.")
_scalar_warned = False


def _warn_scalar_cost(name: str) -> None:
    """Say once per process, before the first scalar render, what a Python sampler costs."""
    global _scalar_warned
    if _scalar_warned:
        return
    _scalar_warned = True
    mi.Log(mi.LogLevel.Warn, SCALAR_COST_MESSAGE.format(name=name, variant=mi.variant()))


_BASES: dict[str, type] = {}
# variant -> family name -> the class registered with Mitsuba
_REGISTERED: dict[str, dict[str, type]] = {}
# Host look-up tables (and their device copies) shared by every sampler of a configuration.
_TABLES: dict = {}


def release_tables() -> None:
    """Forget the look-up tables built so far (host and device copies); samplers that
    still need one rebuild it on their next render."""
    _TABLES.clear()
    for name in sequences.SAMPLER_NAMES:
        own = sequences.record(name).own_table
        if own is not None:
            own.release()


def register() -> None:
    """Register a sampler plugin for every sampler family in ``lowdisc.sequences`` with
    Mitsuba, for the active variant. Idempotent; a family registered (or re-registered
    under its name) since the last call is added."""
    classes = _REGISTERED.setdefault(mi.variant(), {})
    for name in sequences.SAMPLER_NAMES:
        if getattr(classes.get(name), "family", None) is not sequences.record(name):
            cls = classes[name] = sampler_class(name)
            mi.register_sampler(name, lambda props, cls=cls: cls(props))
