"""Mitsuba 3 ``Sampler`` plugins for every lowdisc sequence: ``sobol``, ``gfsr``,
``lattice``, ``hammersley``, ``halton``.

The sequence math lives in ``lowdisc.sequences``; this module only adapts a family's
per-pixel form (``pixel_words(j, pair, n, scramble, key)``) to Mitsuba's calling
convention. Samples are pure functions of (pixel key, sample index j, dimension pair): no
per-lane state is stored, so in JIT variants the sampler traces into the renderer's fused
kernel at the cost of a few integer operations.

How Mitsuba calls a sampler (measured on 3.9.1, see ../shared/DESIGN.md):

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
  pixel re-seeded after only part of its samples (multi-pass scalar rendering) raises.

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

import math
import numbers

from .. import sequences
from ..sequences import arrays, hashing

SAMPLER_TYPES = ("sobol", "gfsr", "lattice", "hammersley", "halton")

# Family-specific properties: name -> parser of the XML/dict value into the Python value
# passed to the family's functions. Each parser names the plugin, the parameter and what it
# accepts; integers follow the package's one rule (hashing.check_int: 3.7, 3.0, True and
# "3" are refused, never truncated or converted). Ranges that depend on other parameters
# (a lattice generator coprime with N, a gfsr delay below the trinomial's period) are
# checked by the family's check_count, whose message _read_properties prefixes with the
# plugin's name.

_TRINOMIAL_FORM = "two integers 'p,q' (e.g. '98,27')"


def _parse_trinomial(value):
    if isinstance(value, str):
        parts = value.replace(",", " ").split()
        if len(parts) != 2 or not all(p.strip().isdigit() for p in parts):
            raise ValueError(f"gfsr sampler: trinomial must be {_TRINOMIAL_FORM}, "
                             f"got {value!r}")
        return (int(parts[0]), int(parts[1]))
    try:
        parts = tuple(value)
    except TypeError:
        parts = ()
    if len(parts) != 2:
        raise ValueError(f"gfsr sampler: trinomial must be {_TRINOMIAL_FORM}, got {value!r}")
    return tuple(hashing.check_int(v, "gfsr sampler: trinomial entry", 1) for v in parts)


def _parse_delay(value):
    # the upper bound (the period 2^p - 1 of the trinomial) is gfsr.check_count's
    return hashing.check_int(value, "gfsr sampler: delay", 1,
                             what=" below the trinomial's period 2^p - 1 (default 100 p + 1)")


def _parse_generator(value):
    # coprimality with N (the sample count, or max_sample_count) is lattice.check_count's
    return hashing.check_int(value, "lattice sampler: generator", 1,
                             what=" coprime with the lattice size N")


def _parse_criterion(value):
    choices = sequences.family("lattice").CRITERIA
    if not isinstance(value, str) or value not in choices:
        raise ValueError(f"lattice sampler: criterion must be one of "
                         f"{', '.join(map(repr, choices))}; got {value!r}")
    return value


_FAMILY_PROPERTIES = {
    "lattice": {"generator": _parse_generator, "criterion": _parse_criterion},
    "gfsr": {"trinomial": _parse_trinomial, "delay": _parse_delay},
}

# The largest per-pixel set size (sample_count, max_sample_count) each family's
# check_count accepts, by module constant (a test checks them against check_count).
_COUNT_LIMITS = {"sobol": ("hashing", "MAX_COUNT"), "halton": ("hashing", "MAX_COUNT"),
                 "hammersley": ("hammersley", "MAX_COUNT"),
                 "lattice": ("lattice", "MAX_POINTS"), "gfsr": ("gfsr", "MAX_CAPACITY")}


def count_limit(name: str) -> int:
    """The largest sample_count / max_sample_count sampler ``name`` accepts."""
    module, attr = _COUNT_LIMITS[name]
    return int(getattr(hashing if module == "hashing" else sequences.family(module), attr))


def _power_text(n: int) -> str:
    return f" (2^{n.bit_length() - 1})" if n & (n - 1) == 0 else ""


def _parse_table_max_mb(name: str, value) -> float:
    if isinstance(value, bool) or not isinstance(value, numbers.Real) or \
            not math.isfinite(value) or not value > 0:
        raise ValueError(f"{name} sampler: table_max_mb must be a finite number > 0 (MiB, "
                         f"the largest look-up table it may build), got {value!r}")
    return float(value)


MULTIPASS_MESSAGE = (
    "lowdisc {name} sampler: Mitsuba is rendering this image in several passes "
    "(the integrator's samples_per_pass is below the sample count, or the wavefront "
    "would exceed 2^32 samples). A Python sampler cannot see the per-pass sample count, "
    "so it cannot assign its samples to pixels correctly; it refuses rather than render "
    "a wrong image. Render in one pass (remove samples_per_pass), or use "
    "lowdisc.render.render_passes(scene, spp=..., passes=...), which moves the "
    "sampler's sample_offset forward between passes.")


def _read_properties(name: str, props) -> dict:
    """Validated construction parameters of sampler ``name`` from Mitsuba Properties.

    Every error names the plugin, the parameter and what it accepts. Values are read
    untyped (Properties holds what the dict or XML gave: an XML ``<float>`` is a float) and
    checked here, so a float, string or NaN never reaches an int() or a comparison."""
    family = sequences.family(name)

    def get(key, default):
        return props[key] if key in props else default

    limit = count_limit(name)
    count = hashing.check_int(get("sample_count", 4), f"{name} sampler: sample_count", 1,
                              limit, what=_power_text(limit))
    scramble = get("scramble", family.DEFAULT_SCRAMBLE)
    if not isinstance(scramble, str) or scramble not in family.SCRAMBLES:
        raise ValueError(f"{name} sampler: scramble must be one of "
                         f"{', '.join(map(repr, family.SCRAMBLES))}; got {scramble!r}")
    # the seed is hashed as one 32-bit word: larger values would wrap
    seed = hashing.check_int(get("seed", 0), f"{name} sampler: seed", 0, 2 ** 32 - 1,
                             what=" (a 32-bit word)")
    params = {}
    for key, parse in _FAMILY_PROPERTIES.get(name, {}).items():
        if key in props:
            params[key] = parse(props[key])
    table = get("table", name == "gfsr")
    if not isinstance(table, bool):
        raise ValueError(f"{name} sampler: table must be a boolean, got {table!r}")
    if name == "gfsr" and not table:
        raise ValueError("gfsr sampler: table must be true: a GFSR word depends on the "
                         "words before it, so kernels read the sequence from a table "
                         "(random access by jump-ahead exists on the host only)")
    # gfsr's unrandomised form reads one stream for the whole image (512 MiB at 512x512,
    # 256 spp), so its default bound is its stream limit.
    table_max_mb = _parse_table_max_mb(
        name, get("table_max_mb", 1024.0 if name == "gfsr" else 256.0))
    capacity = hashing.check_int(get("max_sample_count", 0), f"{name} sampler: "
                                 "max_sample_count", 0, limit,
                                 what=f"{_power_text(limit)} (0: the sample count)")
    if capacity and capacity < count:
        raise ValueError(f"{name} sampler: max_sample_count ({capacity}) must be at least "
                         f"sample_count ({count})")
    # the parameters that depend on the set size (a generator coprime with N, a delay
    # below the trinomial's period): the family's own check, named after the plugin
    for size in (count, capacity) if capacity else (count,):
        try:
            family.check_count(int(size), **params)
        except ValueError as err:
            raise ValueError(f"{name} sampler: {err}") from None
    if table and name != "gfsr":
        family.base_table_length(int(count), scramble, None, 1, **params)  # validates
    return {"sample_count": int(count), "scramble": scramble, "base_seed": int(seed),
            "params": params, "capacity": int(capacity), "table": bool(table),
            "table_max_mb": float(table_max_mb)}


def make_sampler_class(name: str):
    """The Sampler subclass of family ``name`` for the active Mitsuba variant."""
    import drjit as dr
    import mitsuba as mi

    if name not in SAMPLER_TYPES:
        raise ValueError(f"unknown lowdisc sampler {name!r}; choose one of "
                         f"{', '.join(SAMPLER_TYPES)}")
    family = sequences.family(name)
    jit = dr.is_jit_v(mi.Float)

    class LowdiscSampler(mi.Sampler):
        __doc__ = f"lowdisc ``{name}`` sampler (see lowdisc.mitsuba.samplers)."
        family_name = name

        def __init__(self, props=None, config=None):
            props = mi.Properties() if props is None else props
            super().__init__(props)
            self._in_base = False
            self.config = dict(config) if config is not None else _read_properties(name, props)
            self.sample_offset = 0
            self._pixel_key = None
            self._index = None
            self._dim = None
            self._pixel = None
            self._pixels = 1
            self._static_dim = None
            self.set_sample_count(self.config["sample_count"])

        # -- configuration ---------------------------------------------------------
        @property
        def scramble(self) -> str:
            return self.config["scramble"]

        def capacity(self) -> int:
            """The largest sample index + 1 a pixel may use (fixes the index shuffles)."""
            need = self.sample_offset + self.sample_count()
            if self.config["capacity"]:
                if need > self.config["capacity"]:
                    raise ValueError(
                        f"{name} sampler: sample_offset + sample_count = {need} exceeds "
                        f"max_sample_count = {self.config['capacity']}")
                return self.config["capacity"]
            return need

        # Python code that calls seed() or set_sample_count() reaches these overrides
        # directly, and their super() call goes through Mitsuba's binding, which
        # dispatches to the Python override once more (Mitsuba's C++ calls them once).
        # _base_call marks that inner call, which then only updates the C++ base.
        def _base_call(self, method, *args):
            self._in_base = True
            try:
                getattr(super(), method)(*args)
            finally:
                self._in_base = False

        def set_sample_count(self, spp):
            if self._in_base:
                return super().set_sample_count(spp)
            limit = count_limit(name)
            spp = hashing.check_int(spp, f"{name} sampler: sample_count", 1, limit,
                                    what=_power_text(limit))
            count = family.check_count(spp, **self.config["params"])
            if count != spp:
                mi.Log(mi.LogLevel.Warn, f"{name} sampler: sample count {spp} is not "
                       f"supported, rounding to {count}")
            elif name in ("sobol", "hammersley") and count & (count - 1):
                mi.Log(mi.LogLevel.Warn, f"{name} sampler: {count} samples per pixel is not "
                       "a power of two, so a pixel's samples do not form a (0, m, 2)-net")
            self._base_call("set_sample_count", count)

        def set_max_sample_count(self, count: int) -> None:
            """Fix the largest number of samples a pixel will use (0: the sample count).

            Sequences fix their index shuffles by it, so every prefix read in later passes
            continues the same randomised sequence; a point set becomes a set of ``count``
            points read in table order (the paper's proposal for adaptive sampling).
            """
            limit = count_limit(name)
            count = hashing.check_int(count, f"{name} sampler: max_sample_count", 0, limit,
                                      what=_power_text(limit))
            if count:
                family.check_count(int(count), **self.config["params"])
            self.config["capacity"] = int(count)

        def set_sample_offset(self, offset: int) -> None:
            """Start every pixel at sample index ``offset`` (passes, progressive rendering)."""
            offset = hashing.check_int(offset, f"{name} sampler: sample_offset", 0)
            if offset and not family.EXTENSIBLE and not self.config["capacity"]:
                raise ValueError(f"{name} sampler: a {name} point set is fixed by its sample "
                                 "count and cannot be extended by sample_offset unless "
                                 "max_sample_count fixes the set (then it is read in table "
                                 "order); sobol, gfsr and halton extend freely")
            self.sample_offset = int(offset)

        def set_size(self) -> int:
            """Points of the per-pixel point set (point sets) or sample count (sequences)."""
            if not family.EXTENSIBLE and self.config["capacity"]:
                return self.config["capacity"]
            return self.sample_count()

        def seed_lanes(self, seed, pixel, index, pixels: int) -> None:
            """Seed a wavefront laid out by the caller: lane i is sample ``index[i]`` of
            pixel ``pixel[i]`` (of ``pixels`` in the image), keyed by ``seed`` (a UInt32 per
            lane or one value). lowdisc.render's progressive loop uses it to render only
            the pixels it chooses."""
            if not jit:
                raise RuntimeError(f"{name} sampler: seed_lanes needs a JIT variant")
            self._base_call("seed", 0, dr.width(pixel))
            self._pixel = mi.UInt32(pixel)
            self._pixels = int(pixels)
            self._pixel_key = hashing.hash_words(
                mi.UInt32(seed), dr.opaque(mi.UInt32, self.config["base_seed"]), self._pixel)
            self._index = mi.UInt32(index)
            self._dim = dr.opaque(mi.UInt32, 0)
            self._static_dim = 0

        # -- Mitsuba's interface ---------------------------------------------------
        def seed(self, seed, wavefront_size=0xFFFFFFFF):
            if self._in_base:
                return super().seed(seed, wavefront_size)
            self._base_call("seed", seed, wavefront_size)
            base = self.config["base_seed"]
            if jit:
                size = self.wavefront_size()
                spp = self.sample_count()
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
            else:
                _warn_scalar_cost(name)
                # A pixel re-seeded after only some of its samples means Mitsuba is
                # rendering in passes: each pass would restart the pixel's sequence (a
                # point set would sample only a strip of the pixel). Refuse, as in JIT.
                done = getattr(self, "_advances", 0)
                if 0 < done < self.sample_count():
                    raise RuntimeError(MULTIPASS_MESSAGE.format(name=name))
                self._advances = 0
                # Scalar variants seed each pixel with a number unique to it: it serves as
                # the pixel's number (the block of the global sequence in unrandomised mode).
                self._pixel = hashing.word(int(seed))
                self._pixels = 1
                self._pixel_key = hashing.hash_words(int(seed), base)
                self._index = hashing.word(self.sample_offset)
                self._dim = 0

        def advance(self):
            if jit:
                raise RuntimeError(MULTIPASS_MESSAGE.format(name=name))
            # (the C++ base only moves counters that lowdisc does not use: not called, so
            # that advance() from Python moves on one sample, not two)
            self._index = self._index + 1
            self._dim = 0
            self._advances = getattr(self, "_advances", 0) + 1

        # -- look-up tables (the paper's section 5.2) -------------------------------
        def _base(self):
            """None, or a function reading the family's base words from a table."""
            if name == "gfsr":
                # gfsr's pixel_words always reads its own table; bound it all the same
                self._check_table_bytes(self.table_bytes())
                return None
            if not self.config["table"] or not jit:
                # Scalar variants generate: a table gives the same samples by definition,
                # and their per-pixel numbering (Mitsuba's seeds) has no bounded range.
                return None
            n, cap = self.set_size(), self.capacity()
            key = (n, cap, self._pixels if self.scramble == "none" else 1)
            cached = _TABLES.get((name, self.scramble, key, tuple(self.config["params"].items())))
            if cached is None:
                length = family.base_table_length(n, self.scramble, cap, key[2],
                                                  **self.config["params"])
                self._check_table_bytes(8 * length)
                import numpy as np
                w0, w1 = family.base_words(np.arange(length, dtype=np.uint32), n,
                                           **self.config["params"])
                cached = (np.ascontiguousarray(w0, dtype=np.uint32),
                          np.ascontiguousarray(w1, dtype=np.uint32), {})
                _TABLES[(name, self.scramble, key, tuple(self.config["params"].items()))] = cached
            t0, t1, device = cached
            # on every use: a cached table was checked against its builder's bound only
            self._check_table_bytes(t0.nbytes + t1.nbytes)
            self._table_bytes = t0.nbytes + t1.nbytes
            return lambda i: (arrays.gather(t0, i, device), arrays.gather(t1, i, device))

        def _check_table_bytes(self, nbytes: int) -> None:
            limit = self.config["table_max_mb"] * 2 ** 20
            if nbytes > limit:
                fix = ("use scramble 'xor' or 'owen' (a per-pixel table) or fewer pixels or "
                       "samples" if name == "gfsr" else "set table to false to generate on "
                       "the fly")
                raise ValueError(
                    f"{name} sampler: its look-up table would take {nbytes / 2**20:.1f} MiB, "
                    f"more than table_max_mb = {self.config['table_max_mb']:g}; raise "
                    f"table_max_mb, or {fix}")

        def table_bytes(self) -> int:
            """Bytes of the look-up table the last samples were read from (0: none)."""
            if name == "gfsr":
                return 4 * family.kernel_table_words(self.set_size(), self.scramble,
                                                     self.capacity(), self._pixels)
            return getattr(self, "_table_bytes", 0)

        def _pair(self):
            if self._pixel_key is None:
                raise RuntimeError(f"{name} sampler: seed() must be called before sampling")
            pair = self._dim
            self._dim = pair + 1
            if jit:
                # Outside symbolic loops and calls the pair is known when tracing: pass it
                # as a Python int, so the family compiles just that pair's code (pair 0
                # skips its index shuffle). Inside one, a traced body runs for every
                # iteration, so the pair must be the JIT counter; from then on it is.
                if self._static_dim is not None and not dr.flag(dr.JitFlag.SymbolicScope):
                    pair = self._static_dim
                    self._static_dim += 1
                else:
                    self._static_dim = None
            words = family.pixel_words(self._index, pair if jit else int(pair),
                                       self.set_size(), self.scramble, self._pixel_key,
                                       capacity=self.capacity(), pixel=self._pixel,
                                       pixels=self._pixels, base=self._base(),
                                       **self.config["params"])
            return words

        def next_1d(self, active=True):
            w0, _ = self._pair()
            x = arrays.to_float32(w0)
            return x if jit else float(x[0])

        def next_2d(self, active=True):
            w0, w1 = self._pair()
            x, y = arrays.to_float32(w0), arrays.to_float32(w1)
            return mi.Point2f(x, y) if jit else mi.Point2f(float(x[0]), float(y[0]))

        def schedule_state(self):
            dr.schedule(self._pixel_key, self._index, self._dim, self._pixel)

        def fork(self):
            other = LowdiscSampler(config=self.config)
            other.set_sample_count(self.sample_count())
            other.sample_offset = self.sample_offset
            return other

        def clone(self):
            other = self.fork()
            if self._pixel_key is not None:
                if self.wavefront_size():
                    other._base_call("seed", 0, self.wavefront_size())  # the base's size
                state = ("_pixel_key", "_index", "_pixel")
                for attr in state:
                    value = getattr(self, attr)
                    setattr(other, attr, type(value)(value) if jit else value.copy())
                other._dim = type(self._dim)(self._dim) if jit else self._dim
                other._static_dim = self._static_dim
                other._pixels = self._pixels
            return other

        def to_string(self):
            extras = "".join(f", {k}={v}" for k, v in self.config["params"].items())
            return (f"{name}[sample_count={self.sample_count()}, scramble={self.scramble!r}, "
                    f"seed={self.config['base_seed']}{extras}]")

        def __repr__(self):
            return self.to_string()

    LowdiscSampler.__name__ = LowdiscSampler.__qualname__ = f"{name.capitalize()}Sampler"
    return LowdiscSampler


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
    import mitsuba as mi
    mi.Log(mi.LogLevel.Warn, SCALAR_COST_MESSAGE.format(name=name, variant=mi.variant()))


_REGISTERED: dict[str, dict[str, type]] = {}
# Host look-up tables (and their device copies) shared by every sampler of a configuration.
_TABLES: dict = {}


def release_tables() -> None:
    """Forget the look-up tables built so far (host and device copies); samplers that
    still need one rebuild it on their next render."""
    _TABLES.clear()
    from ..sequences import gfsr
    gfsr.release_tables()


def register() -> None:
    """Register the lowdisc samplers with Mitsuba for the active variant (idempotent)."""
    import mitsuba as mi
    variant = mi.variant()
    if variant in _REGISTERED:
        return
    classes = {}
    for name in SAMPLER_TYPES:
        cls = make_sampler_class(name)
        classes[name] = cls
        mi.register_sampler(name, lambda props, cls=cls: cls(props))
    _REGISTERED[variant] = classes
