"""Bad plugin parameters: every sampler, integrator and texture parameter is checked when
the plugin loads, with an error that names the plugin, the parameter and what it accepts.
Nothing is truncated (3.7 -> 3) or converted ("3" -> 3, 3.0 -> 3: the package's one
integer rule, ``validation.check_int``), nothing fails later with an unrelated TypeError,
and values that would hang or exhaust memory are refused up front with their bound.

Mitsuba wraps a plugin's exception in a RuntimeError that quotes it ("failed to
instantiate sampler plugin of type "lattice": ... ValueError: ..."), so the tests read the
whole message. sample_count and seed are also read by Mitsuba's own Sampler base class,
whose errors name the parameter and the type or range it expects.
"""

import math
from decimal import Decimal, localcontext

import numpy as np
import pytest
from conftest import exception_messages, jit_types, use_variant

mi = pytest.importorskip("mitsuba")

from lowdisc import patterns, references  # noqa: E402
from lowdisc.mitsuba_plugins import samplers  # noqa: E402
from lowdisc.sequences import gfsr  # noqa: E402


@pytest.fixture(autouse=True)
def rgb():
    use_variant("llvm_ad_rgb")


def load_error(props) -> str:
    """The full message of the error that loading ``props`` raises."""
    with pytest.raises(Exception) as err:
        mi.load_dict(props)
    return " | ".join(exception_messages(err.value))


def assert_names(message: str, *words: str) -> None:
    for word in words:
        assert word in message, f"{word!r} missing from: {message}"
    # the failures the checks replace: an int() of a string or NaN, a str/int comparison
    for raw in ("invalid literal", "cannot convert float NaN", "not supported between"):
        assert raw not in message, message


# --- silent truncation ---------------------------------------------------------------

@pytest.mark.parametrize("props,plugin,name", [
    ({"type": "lattice", "sample_count": 16, "generator": 3.7}, "lattice sampler", "generator"),
    ({"type": "lattice", "sample_count": 16, "generator": 3.0}, "lattice sampler", "generator"),
    ({"type": "gfsr", "delay": 1.5}, "gfsr sampler", "delay"),
    ({"type": "gfsr", "delay": 9801.0}, "gfsr sampler", "delay"),
    ({"type": "lowdisc_direct", "emitter_samples": 1.5}, "lowdisc_direct", "emitter_samples"),
    ({"type": "lowdisc_direct", "bsdf_samples": 0.9}, "lowdisc_direct", "bsdf_samples"),
    ({"type": "lowdisc_direct", "bsdf_samples": 1.0}, "lowdisc_direct", "bsdf_samples"),
])
def test_floats_are_refused_not_truncated(props, plugin, name):
    message = load_error(props)
    assert_names(message, plugin, f"{name} must be an integer", f"got {props[name]!r}")


def test_integers_still_load():
    assert "generator=3" in str(mi.load_dict({"type": "lattice", "sample_count": 16,
                                               "generator": 3}))
    assert "delay=9801" in str(mi.load_dict({"type": "gfsr", "delay": 9801}))
    direct = mi.load_dict({"type": "lowdisc_direct", "emitter_samples": 2, "bsdf_samples": 0})
    assert "emitter_samples=2, bsdf_samples=0" in str(direct)


@pytest.mark.parametrize("plugin,element,name,value", [
    ("sampler", "lattice", "generator", "3.7"),
    ("sampler", "gfsr", "delay", "1.5"),
    ("integrator", "lowdisc_direct", "emitter_samples", "1.5"),
    ("integrator", "lowdisc_direct", "bsdf_samples", "0.9"),
])
def test_xml_floats_are_refused_and_xml_integers_load(plugin, element, name, value):
    extra = '<integer name="sample_count" value="16"/>' if element == "lattice" else ""
    xml = (f'<{plugin} version="3.0.0" type="{element}">{extra}'
           f'<float name="{name}" value="{value}"/></{plugin}>')
    with pytest.raises(Exception) as err:
        mi.load_string(xml)
    assert_names(" | ".join(exception_messages(err.value)), f"{name} must be an integer")
    good = xml.replace("<float", "<integer").replace(f'value="{value}"', 'value="3"')
    assert f"{name}=3" in str(mi.load_string(good))


# --- every numeric parameter names itself ---------------------------------------------

NUMERIC = [
    *[({"type": kind}, kind, name) for kind in samplers.SAMPLER_TYPES
      for name in ("sample_count", "seed", "max_sample_count", "table_max_mb")],
    ({"type": "lattice", "sample_count": 16}, "lattice", "generator"),
    ({"type": "gfsr"}, "gfsr", "delay"),
    ({"type": "lowdisc_direct"}, "lowdisc_direct", "emitter_samples"),
    ({"type": "lowdisc_direct"}, "lowdisc_direct", "bsdf_samples"),
    ({"type": "zoneplate", "width": 8, "height": 8}, "zoneplate", "width"),
    ({"type": "zoneplate", "width": 8, "height": 8}, "zoneplate", "height"),
    ({"type": "zoneplate", "width": 8, "height": 8}, "zoneplate", "k"),
    ({"type": "diagonal_grid", "width": 8, "height": 8}, "diagonal_grid", "width"),
    ({"type": "diagonal_grid", "width": 8, "height": 8}, "diagonal_grid", "spacing"),
    ({"type": "diagonal_grid", "width": 8, "height": 8}, "diagonal_grid", "line_width"),
]


@pytest.mark.parametrize("value", ["abc", float("nan")], ids=["string", "nan"])
@pytest.mark.parametrize("base,plugin,name", NUMERIC,
                         ids=[f"{p}-{n}" for _, p, n in NUMERIC])
def test_bad_numbers_name_the_plugin_and_the_parameter(base, plugin, name, value):
    message = load_error({**base, name: value})
    assert_names(message, plugin, name)


@pytest.mark.parametrize("props,plugin,name", [
    ({"type": "lattice", "sample_count": 16, "generator": "abc"}, "lattice sampler", "generator"),
    ({"type": "gfsr", "delay": "abc"}, "gfsr sampler", "delay"),
    ({"type": "lowdisc_direct", "bsdf_samples": "abc"}, "lowdisc_direct", "bsdf_samples"),
    ({"type": "sobol", "max_sample_count": float("nan")}, "sobol sampler", "max_sample_count"),
])
def test_own_parameters_say_what_they_accept(props, plugin, name):
    # the parameters lowdisc reads itself: plugin, parameter and the accepted range
    assert_names(load_error(props), f"{plugin}: {name} must be an integer")


# --- table_max_mb ------------------------------------------------------------------------

@pytest.mark.parametrize("value", ["x", float("nan"), float("inf"), -1.0, 0.0, True])
def test_table_max_mb_must_be_a_finite_positive_number(value):
    message = load_error({"type": "sobol", "table": True, "table_max_mb": value})
    assert_names(message, "sobol sampler: table_max_mb must be a finite number > 0",
                 f"got {value!r}")
    assert "TypeError" not in message


def test_table_max_mb_accepts_integers_and_floats():
    for value in (5, 0.5):
        mi.load_dict({"type": "sobol", "table": True, "table_max_mb": value})


def wavefront_sample(sampler, spp=256):
    sampler.set_samples_per_wavefront(spp)
    sampler.seed(0, spp)
    return sampler.next_2d()


def test_table_bound_holds_for_a_cached_table():
    from lowdisc.mitsuba_plugins import samplers
    samplers.release_tables()
    config = {"type": "sobol", "sample_count": 256, "table": True}
    big = mi.load_dict(config)
    wavefront_sample(big)                     # builds and caches the 2 KiB table
    assert big.table_bytes() == 256 * 8
    small = mi.load_dict({**config, "table_max_mb": 1e-4})
    with pytest.raises(ValueError, match="table_max_mb = 0.0001"):
        wavefront_sample(small)               # the cached table is too big for it too
    wavefront_sample(big)                     # its own bound still allows it


# --- max_sample_count ----------------------------------------------------------------

@pytest.mark.parametrize("kind,top", [("sobol", "4294967296 (2^32)"),
                                      ("halton", "4294967296 (2^32)"),
                                      ("hammersley", "4294967296 (2^32)"),
                                      ("lattice", "16777216 (2^24)"),
                                      ("gfsr", "262144 (2^18)")])
def test_max_sample_count_out_of_range_names_itself(kind, top):
    message = load_error({"type": kind, "max_sample_count": 2 ** 40})
    assert_names(message, f"{kind} sampler: max_sample_count must be an integer in 0..{top}")


def test_lattice_generator_errors_name_the_sampler():
    message = load_error({"type": "lattice", "sample_count": 16, "generator": 6})
    assert_names(message, "lattice sampler: generator must be coprime with N = 16")
    # with max_sample_count the lattice has that many points
    message = load_error({"type": "lattice", "sample_count": 16, "max_sample_count": 30,
                          "generator": 3})
    assert_names(message, "lattice sampler: generator must be coprime with N = 30")


def test_set_sample_count_refusals_name_the_sampler_and_the_bound():
    """set_sample_count (mi.render(spp=...) calls it) refuses as loading does: with the
    sampler's name, and up front rather than inside the render's trace."""
    lat = mi.load_dict({"type": "lattice", "sample_count": 16, "generator": 3})
    with pytest.raises(ValueError) as err:
        lat.set_sample_count(9)
    assert_names(str(err.value), "lattice sampler: generator must be coprime with N = 9")
    with pytest.raises(ValueError) as err:            # Mitsuba's count is a uint32_t
        mi.load_dict({"type": "sobol"}).set_sample_count(2 ** 32)
    assert_names(str(err.value), "sobol sampler: sample_count must be an integer in "
                 "1..4294967295")
    # loading states the same bound (it had said 2^32, which Mitsuba itself refuses)
    assert_names(load_error({"type": "sobol", "sample_count": 0}),
                 "sobol sampler: sample_count must be an integer in 1..4294967295 (Mitsuba")
    capped = mi.load_dict({"type": "sobol", "sample_count": 16, "max_sample_count": 32})
    with pytest.raises(ValueError) as err:
        capped.set_sample_count(64)
    assert_names(str(err.value), "sobol sampler: sample_count 64", "max_sample_count = 32")
    capped.set_sample_count(32)                       # up to the cap is fine
    assert capped.sample_count() == 32


def test_fork_and_clone_keep_a_count_lowered_below_the_loaded_one():
    """render_passes lowers max_sample_count below the count a scene loaded with; Mitsuba
    forks (scalar path) and clones (its Python AD integrators) the sampler then."""
    s = mi.load_dict({"type": "sobol", "sample_count": 64})
    s.set_max_sample_count(16)
    s.set_sample_count(8)
    s.sample_offset = 8
    for other in (s.fork(), s.clone()):
        assert other.sample_count() == 8 and other.sample_offset == 8


def test_a_table_the_family_cannot_build_names_the_sampler():
    message = load_error({"type": "halton", "table": True})
    assert_names(message, "halton sampler: a halton look-up table supports scramble "
                 "'none' only")


# --- gfsr delay ----------------------------------------------------------------------

def test_delay_beyond_the_period_is_refused_with_the_bound():
    message = load_error({"type": "gfsr", "trinomial": "31,3", "delay": 2 ** 40})
    assert_names(message, "gfsr sampler: delay must be an integer in 1..2^31 - 2")
    with pytest.raises(ValueError, match=r"delay must be an integer in 1\.\.2\^98 - 2"):
        gfsr.words(4, delay=(1 << 98) + 5)
    # the largest meaningful delay works (and costs a jump-ahead, not 2^98 bytes)
    assert len(gfsr.words(4, delay=(1 << 98) - 2)) == 4


def test_huge_delay_is_exact_and_cheap():
    # delay = 2^40 used to need p + 31 d bytes (31 TiB). Column j of word i is bit
    # b_{i + d j} of the m-sequence, which is the top bit of word i + d j under any delay:
    # check against random access (jump-ahead) at the default delay.
    d = 1 << 40
    p, q = gfsr.DEFAULT_TRINOMIAL
    got = gfsr.words(p + 3, delay=d)
    for i in (0, 1, 57, p - 1, p + 2):
        expected = 0
        for j in range(gfsr.BITS):
            expected = (expected << 1) | (gfsr.word_at(i + d * j) >> 31)
        assert int(got[i]) == expected, i
    s = mi.load_dict({"type": "gfsr", "sample_count": 4, "delay": d})
    assert np.all(np.isfinite(np.array(wavefront_sample(s, 4))))


def test_jump_ahead_columns_equal_the_generated_ones(monkeypatch):
    for trinomial, delay in [((98, 27), None), ((31, 3), 12345), ((7, 1), 66)]:
        direct = gfsr.words(300, trinomial=trinomial, delay=delay).copy()
        gfsr._initial_words.cache_clear()
        gfsr._initial_ints.cache_clear()
        monkeypatch.setattr(gfsr, "_DIRECT_COLUMN_BITS", 0)
        try:
            jumped = gfsr.words(300, trinomial=trinomial, delay=delay)
        finally:
            monkeypatch.undo()
            gfsr._initial_words.cache_clear()
            gfsr._initial_ints.cache_clear()
        np.testing.assert_array_equal(jumped, direct)


# --- lowdisc_direct sample counts ---------------------------------------------------------

def test_huge_technique_sample_counts_are_refused_up_front():
    # 2^40 loaded and then traced its loop until 17 GB were used
    for name in ("emitter_samples", "bsdf_samples"):
        message = load_error({"type": "lowdisc_direct", name: 2 ** 40})
        from lowdisc.mitsuba_plugins.integrators import MAX_TECHNIQUE_SAMPLES
        assert_names(message, f"lowdisc_direct: {name} must be an integer in "
                              f"0..{MAX_TECHNIQUE_SAMPLES}", "sample_count")
        load_error({"type": "lowdisc_direct", name: MAX_TECHNIQUE_SAMPLES + 1})
        load_error({"type": "lowdisc_direct", name: -1})
        mi.load_dict({"type": "lowdisc_direct", name: MAX_TECHNIQUE_SAMPLES})


# --- other wrong types -------------------------------------------------------------------

@pytest.mark.parametrize("props,words", [
    ({"type": "lowdisc_direct", "hide_emitters": "abc"},
     ("lowdisc_direct: hide_emitters must be a boolean",)),
    ({"type": "lowdisc_direct", "hide_emitters": 1},
     ("lowdisc_direct: hide_emitters must be a boolean",)),
    ({"type": "lowdisc_direct", "light_sampling": 3},
     ("lowdisc_direct: light_sampling must be one of",)),
    ({"type": "lattice", "criterion": 5}, ("lattice sampler: criterion must be one of", "got 5")),
    ({"type": "gfsr", "trinomial": "98.5,27"}, ("gfsr sampler: trinomial must be",)),
    # digits int() refuses, or reads from another script, are not taken either
    ({"type": "gfsr", "trinomial": "98,\u00b2"}, ("gfsr sampler: trinomial must be",)),
    ({"type": "gfsr", "trinomial": "\u0669\u0668,27"}, ("gfsr sampler: trinomial must be",)),
    ({"type": "gfsr", "trinomial": "0,0"}, ("gfsr sampler: trinomial (p, q) needs",)),
    ({"type": "sobol", "scramble": 5}, ("sobol sampler: scramble must be one of",)),
    ({"type": "sobol", "table": 1}, ("sobol sampler: table must be a boolean",)),
    ({"type": "sobol", "seed": 2 ** 32}, ("seed", "4294967295")),
    ({"type": "zoneplate", "width": 8.0, "height": 8}, ("width must be an integer", "zoneplate")),
    ({"type": "zoneplate", "width": "8", "height": 8}, ("width must be an integer", "zoneplate")),
    ({"type": "zoneplate", "width": 8, "height": True}, ("height must be an integer",)),
    ({"type": "diagonal_grid", "width": 8, "height": 8, "spacing": True},
     ("spacing must be a finite number", "diagonal_grid texture")),
    ({"type": "zoneplate", "width": 8}, ("height is required", "zoneplate texture")),
])
def test_wrong_types_are_refused(props, words):
    assert_names(load_error(props), *words)


def test_unknown_properties_still_raise():
    for props in ({"type": "sobol", "scrambel": "owen"},
                  {"type": "lowdisc_direct", "emitter_sample": 1},
                  {"type": "zoneplate", "width": 8, "height": 8, "kk": 1.0}):
        message = load_error(props)
        assert list(props)[-1] in message


@pytest.mark.parametrize("which", ["sampler_props", "integrator_props"])
def test_none_property_in_lowdisc_loader_is_refused_by_name(which):
    """A None property: Mitsuba's parser node raises a TypeError naming no property (and
    mi.load_dict crashes the process); lowdisc's scene loader names the property."""
    from lowdisc.mitsuba_plugins.scenes import load_scene
    name = "blue_noise" if which == "sampler_props" else "mis"
    with pytest.raises(ValueError) as info:
        load_scene("plane_large_triangle", sampler="sobol", spp=4, width=8, height=8,
                   **{which: {name: None}})
    message = str(info.value)
    assert f"'{name}'" in message and "None" in message, message


# --- zone plate precision ------------------------------------------------------------------

def exact_zoneplate(x, y, width, height, k):
    """f at the float32 points (x, y), the phase reduced in 80-digit decimal arithmetic."""
    two_pi = Decimal("6.283185307179586476925286766559005768394338798750211641949889185")
    out = []
    with localcontext() as ctx:
        ctx.prec = 80
        rate = Decimal(k) / two_pi
        for xi, yi in zip(x.tolist(), y.tolist()):
            dx, dy = Decimal(xi) - Decimal(width) / 2, Decimal(yi) - Decimal(height) / 2
            turns = float((rate * (dx * dx + dy * dy)) % 1)
            out.append(0.5 + 0.5 * math.cos(2.0 * math.pi * turns))
    return np.array(out)


def film_points(width, height, n=2000, seed=1):
    rng = np.random.default_rng(seed)
    x = (rng.random(n) * width).astype(np.float32)
    y = (rng.random(n) * height).astype(np.float32)
    x[:4], y[:4] = [0, width, 0, width], [0, 0, height, height]   # the corners: worst
    return x, y


def test_zoneplate_k_beyond_float32_is_refused_with_its_bound():
    message = load_error({"type": "zoneplate", "width": 512, "height": 512, "k": 1e30})
    limit = patterns.zoneplate_max_k(512, 512, "float32")
    assert_names(message, "k must be at most", f"{limit:.4g}", "zoneplate texture",
                 "float32 arithmetic")
    load_error({"type": "zoneplate", "width": 512, "height": 512, "k": 1.01 * limit})
    mi.load_dict({"type": "zoneplate", "width": 512, "height": 512, "k": 0.99 * limit})


def test_zoneplate_k_bound_in_a_scalar_variant():
    use_variant("scalar_rgb")
    message = load_error({"type": "zoneplate", "width": 512, "height": 512, "k": 1e30})
    limit = patterns.zoneplate_max_k(512, 512, "float64", "float32")
    assert 1.0 < limit < 1e3       # film coordinates, not float64 arithmetic, bound it
    assert_names(message, "k must be at most", f"{limit:.4g}", "float64 arithmetic")
    mi.load_dict({"type": "zoneplate", "width": 512, "height": 512, "k": 0.99 * limit})


@pytest.mark.parametrize("width,height", [(512, 512), (513, 511), (7, 3), (8191, 8191),
                                          (100001, 3)])
def test_zoneplate_error_at_the_bound_is_within_the_stated_error(width, height):
    # At the float32 bound the kernel's error stays below ZONEPLATE_MAX_ERROR (the bound is
    # a worst case: measured 0.2-0.6 of it); the float64 form likewise at its own bound.
    Float = jit_types().Float
    x, y = film_points(width, height)
    for arithmetic in ("float32", "float64"):
        k = patterns.zoneplate_max_k(width, height, arithmetic)
        exact = exact_zoneplate(x, y, width, height, k)
        if arithmetic == "float32":
            got = np.array(patterns.zoneplate(Float(x), Float(y), width, height, k))
        else:
            got = patterns.zoneplate(x.astype(np.float64), y.astype(np.float64),
                                     width, height, k)
        assert np.abs(got - exact).max() < patterns.ZONEPLATE_MAX_ERROR, arithmetic


def test_zoneplate_beyond_the_bound_is_wrong():
    # what the bound prevents: at k = 1e7 the float32 kernel errs by ~1 (at 1e30 it gave
    # 1.0 everywhere)
    Float = jit_types().Float
    x, y = film_points(512, 512, 500)
    exact = exact_zoneplate(x, y, 512, 512, 1e7)
    got = np.array(patterns.zoneplate(Float(x), Float(y), 512, 512, 1e7))
    assert np.abs(got - exact).max() > 0.5


def test_zoneplate_float32_odd_sizes_above_4096():
    # a^2 of a half-integer offset |a| > 2048 is not a float32: its rounding is now
    # carried exactly (fma), like the rate's (it erred by 1e-4 at 8191 x 8191, default k)
    Float = jit_types().Float
    x, y = film_points(8191, 8191)
    k = patterns.zoneplate_k(8191)
    exact = exact_zoneplate(x, y, 8191, 8191, k)
    got = np.array(patterns.zoneplate(Float(x), Float(y), 8191, 8191))
    assert np.abs(got - exact).max() < 1e-6


# --- diagonal grid reference -----------------------------------------------------------------

def test_fine_diagonal_grid_reference_is_exact_and_returns():
    # 1000 bands per pixel per family: the old route visited ~10^9 (pixel, crossing) pairs
    width = height = 16
    spacing, line_width = 0.001, 0.0005
    reference = references.diagonal_grid(width, height, spacing, line_width)
    assert reference.shape == (height, width)
    # A pixel spans 1000 whole periods along u and v, so each covers exactly the period
    # average 2p - p^2, p = sqrt(2) w / s (up to the rounding of s = 0.001).
    p = math.sqrt(2.0) * line_width / spacing
    assert np.abs(reference - (2 * p - p * p)).max() < 1e-12
    # and a high-count Monte Carlo estimate of the numpy pattern agrees, per pixel
    rng = np.random.default_rng(17)
    n = 1 << 16
    j, i = np.meshgrid(np.arange(height), np.arange(width), indexing="ij")
    means, variances = [], []
    for row, col in zip(j.ravel(), i.ravel()):
        f = patterns.diagonal_grid(col + rng.random(n), row + rng.random(n), spacing,
                                   line_width)
        means.append(f.mean())
        variances.append(f.var(ddof=1))
    sigma = np.sqrt(np.maximum(variances, reference.ravel() * (1 - reference.ravel())) / n)
    assert np.all(np.abs(np.array(means) - reference.ravel()) <= 5 * sigma)


@pytest.mark.parametrize("spacing,line_width", [(0.05, 0.03), (0.3, 0.2), (16.0, 11.0),
                                                (1000.0, 700.0), (3.0, 2.1)])
def test_grid_reference_matches_polygon_clipping_at_extreme_spacings(spacing, line_width):
    from test_references import oracle_coverage
    reference = references.diagonal_grid(12, 10, spacing, line_width)
    rng = np.random.default_rng(5)
    for row, col in [(0, 0), (9, 11), *zip(rng.integers(0, 10, 6), rng.integers(0, 12, 6))]:
        assert abs(reference[row, col] - oracle_coverage(row, col, spacing, line_width)) \
            < 1e-12, (row, col)


@pytest.mark.parametrize("kind", samplers.SAMPLER_TYPES)
def test_setters_name_their_own_parameter_beyond_the_limit(kind):
    """set_max_sample_count() and set_sample_count() called on a loaded sampler name the
    parameter they set, and the family's bound, like the load-time checks."""
    s = mi.load_dict({"type": kind, "sample_count": 4})
    with pytest.raises(ValueError, match=r"max_sample_count must be an integer in 0\.\."):
        s.set_max_sample_count(2 ** 40)
    with pytest.raises(ValueError, match=r"sample_count must be an integer in 1\.\."):
        s.set_sample_count(2 ** 40)
