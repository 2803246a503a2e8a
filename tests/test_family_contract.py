"""Every registered sequence family keeps the claims of its registry record.

The record (``lowdisc.sequences.Family``) is what the samplers, the study and the
benchmarks read; these tests hold it to the family's functions, for every family in the
registry and for a toy family registered at run time (tests/toy_family.py): points in
[0, 1); the numpy and Dr.Jit forms of ``pixel_words`` agree word for word, and a look-up
table of ``base_words`` gives the same words; unrandomised, pair 0 is the family's own
points (a sequence's pixels own consecutive blocks, a point set's pixels share it);
sequences extend (a prefix keeps its words as the pixel grows), point sets depend on n;
families that claim nets give (0, m, 2)-nets per pixel at 2^m samples; ``check_count``
holds the count limit; property parsers name the parameter. The last tests register the
toy family, load it with ``mi.load_dict`` and render with it, touching no source file.
"""

from types import SimpleNamespace

import numpy as np
import pytest
import toy_family
from conftest import jit_types, use_variant

from lowdisc import sequences
from lowdisc.metrics import nets
from lowdisc.sequences import arrays, families, hashing
from lowdisc.study import specs  # (its lists are made at import: before the toy exists)

mi = pytest.importorskip("mitsuba")

PIXELS = 4
PAIRS = 4


def toy_record():
    return sequences.Family("toy", toy_family, count_limit=toy_family.MAX_COUNT,
                            net_at_powers_of_two=True)


@pytest.fixture
def with_toy(monkeypatch):
    """The registry with the toy family added, for this test only."""
    monkeypatch.setattr(families, "_REGISTRY", dict(families._REGISTRY))
    return sequences.register(toy_record())


@pytest.fixture(params=sequences.NAMES + ("toy",))
def family(request, with_toy):
    return sequences.record(request.param)


@pytest.fixture(params=sequences.SAMPLER_NAMES + ("toy",))
def sampler_family(request, with_toy):
    return sequences.record(request.param)


def claiming(claim):
    """Names of the sampler families (the toy's included) whose record satisfies ``claim``."""
    records = [sequences.record(n) for n in sequences.SAMPLER_NAMES] + [toy_record()]
    return [f.name for f in records if claim(f)]


def layout(n, kind=np.asarray):
    """(j, pixel, key) of PIXELS pixels of n samples, lane-major as a wavefront lays them."""
    j = np.tile(np.arange(n, dtype=np.uint32), PIXELS)
    pixel = np.repeat(np.arange(PIXELS, dtype=np.uint32), n)
    key = hashing.hash_words(np.uint32(11), pixel)
    return kind(j), kind(pixel), kind(key)


def words(family, n, scramble, pair, capacity=None, kind=np.asarray, base=None, params=None):
    """Words (2, PIXELS * n) of dimension pair ``pair`` of every sample of the layout."""
    j, pixel, key = layout(n, kind)
    w = family.impl.pixel_words(j, pair, n, scramble, key, capacity=capacity, pixel=pixel,
                                pixels=PIXELS, base=base, **(params or {}))
    return np.stack([np.asarray(w[0]), np.asarray(w[1])])


# --- the record ---------------------------------------------------------------------------

def test_record_reports_the_modules_own_constants(family):
    impl = family.impl
    assert sequences.family(family.name) is impl
    assert family.name in sequences.NAMES
    assert isinstance(impl, sequences.Points)
    assert family.scrambles == tuple(impl.SCRAMBLES) and "none" in family.scrambles
    assert (family.name in sequences.SAMPLER_NAMES) == family.sampler
    if family.sampler:
        assert isinstance(impl, sequences.PixelForm)
        assert family.default_scramble in family.scrambles
        assert family.extensible in (True, False)
        if family.own_table is None:
            assert isinstance(impl, sequences.BaseTable)


def test_records_refuse_broken_claims():
    public = {k: getattr(toy_family, k) for k in dir(toy_family) if not k.startswith("_")}
    with pytest.raises(ValueError, match="DEFAULT_SCRAMBLE"):
        sequences.Family("bad", SimpleNamespace(**{**public, "DEFAULT_SCRAMBLE": "owen"}),
                         count_limit=4)
    with pytest.raises(ValueError, match="count_limit"):
        sequences.Family("bad", toy_family)
    with pytest.raises(TypeError, match="PixelForm"):
        sequences.Family("bad", sequences.family("random"), count_limit=4)
    with pytest.raises(ValueError, match="already registered"):
        sequences.register(sequences.record("sobol"))


@pytest.mark.parametrize("n", [1, 16, 48])
def test_points_lie_in_the_unit_square(family, n):
    for scramble in family.scrambles:
        for dim in (1, 2):
            pts = sequences.points(family.name, n, dim, scramble=scramble, seed=5)
            assert pts.shape == (n, dim) and pts.dtype == np.float64
            assert np.all((pts >= 0) & (pts < 1)), (scramble, dim)
            np.testing.assert_array_equal(
                sequences.points(family.name, n, dim, scramble=scramble, seed=5), pts)


# --- the per-pixel form -------------------------------------------------------------------

@pytest.mark.parametrize("n", [1, 3, 16])
def test_numpy_and_drjit_words_agree(sampler_family, n):
    """The same code gives the same words in numpy and in a kernel, with the pair a
    constant (outside loops) or a JIT word (inside symbolic loops); all are words in
    [0, 1) as kernel floats."""
    UInt32 = jit_types().UInt32
    for scramble in sampler_family.scrambles:
        for pair in range(PAIRS):
            host = words(sampler_family, n, scramble, pair)
            assert host.dtype == np.uint32 and host.shape == (2, PIXELS * n)
            assert np.all(arrays.to_float32(host) < 1)
            np.testing.assert_array_equal(
                words(sampler_family, n, scramble, pair, kind=UInt32), host)
            lanes = UInt32(np.full(PIXELS * n, pair, dtype=np.uint32))
            np.testing.assert_array_equal(
                words(sampler_family, n, scramble, lanes, kind=UInt32), host,
                err_msg=f"{scramble} pair {pair} as a JIT word")


@pytest.mark.parametrize("name", claiming(lambda f: f.own_table is None))
@pytest.mark.parametrize("n", [3, 16])
def test_a_table_of_base_words_gives_the_same_words(name, n, with_toy):
    """What the sampler's ``table`` option relies on: ``base`` reading a look-up table of
    ``base_words`` of ``base_table_length`` points changes no word."""
    sampler_family = sequences.record(name)
    impl = sampler_family.impl
    for scramble in sampler_family.scrambles:
        try:
            length = impl.base_table_length(n, scramble, None, PIXELS)
        except ValueError:
            continue   # no table for this scramble (the sampler refuses table=true)
        # the parameters a sampler passes: completed for the scramble (lattice's baker
        # searches another generator than its other scrambles)
        params = sampler_family.params_for(scramble, {})
        table = impl.base_words(np.arange(length, dtype=np.uint32), n, **params)

        def lookup(i, table=table):
            return tuple(t[np.asarray(i, dtype=np.int64)] for t in table)

        for pair in range(PAIRS):
            np.testing.assert_array_equal(
                words(sampler_family, n, scramble, pair, base=lookup, params=params),
                words(sampler_family, n, scramble, pair), err_msg=f"{scramble} pair {pair}")


def test_unrandomised_position_is_the_familys_points(sampler_family):
    """Scramble none, pair 0: a sequence gives pixel p its points p n .. p n + n - 1, a
    point set gives every pixel its n points (the paper's set-up)."""
    n = 16
    got = arrays.to_float64(words(sampler_family, n, "none", 0)).T.reshape(PIXELS, n, 2)
    if sampler_family.extensible:
        ref = sequences.points(sampler_family.name, PIXELS * n, 2).reshape(PIXELS, n, 2)
    else:
        ref = np.broadcast_to(sequences.points(sampler_family.name, n, 2), got.shape)
    np.testing.assert_array_equal(got, ref)


def test_sequences_extend_and_point_sets_do_not(sampler_family):
    """A sequence's pixel read with a fixed capacity keeps its first samples as it grows
    (what sample_offset and max_sample_count rely on); a point set is another set for
    another n."""
    for scramble in sampler_family.scrambles:
        for pair in range(PAIRS):
            if sampler_family.extensible:
                small = words(sampler_family, 16, scramble, pair, capacity=64)
                large = words(sampler_family, 64, scramble, pair, capacity=64)
                np.testing.assert_array_equal(
                    small.reshape(2, PIXELS, 16), large.reshape(2, PIXELS, 64)[:, :, :16],
                    err_msg=f"{scramble} pair {pair}")
            else:
                small = words(sampler_family, 16, scramble, pair)
                large = words(sampler_family, 32, scramble, pair)
                assert not np.array_equal(small.reshape(2, PIXELS, 16),
                                          large.reshape(2, PIXELS, 32)[:, :, :16])


@pytest.mark.parametrize("name", claiming(lambda f: f.net_at_powers_of_two))
@pytest.mark.parametrize("m", [1, 3, 5])
def test_claimed_nets_hold_in_every_pixel_and_pair(name, m, with_toy):
    sampler_family = sequences.record(name)
    params = dict(sampler_family.pair_net_params)
    for scramble in sampler_family.scrambles:
        for pair in range(PAIRS):
            # the pixel position (pair 0) with the defaults, every pair with the params
            # the claim names
            pts = arrays.to_float64(words(sampler_family, 2 ** m, scramble, pair,
                                          params=params if pair else None)).T
            for p, pixel in enumerate(pts.reshape(PIXELS, 2 ** m, 2)):
                assert nets.is_net(pixel, m), (scramble, pair, p, nets.net_defects(pixel, m))


def test_check_count_holds_the_count_limit(sampler_family):
    impl, limit = sampler_family.impl, sampler_family.count_limit
    # lattice would search the best generator of 2^24 points for minutes: name one
    params = {"generator": 1} if sampler_family.name == "lattice" else {}
    assert impl.check_count(limit, **params) == limit
    assert impl.check_count(16) == 16
    for bad in (limit + 1, 0, 4.0, True, "4"):
        with pytest.raises(ValueError):
            impl.check_count(bad, **params)


def test_property_parsers_name_the_parameter(sampler_family):
    for prop in sampler_family.properties:
        label = f"{sampler_family.name} sampler: {prop.name}"
        with pytest.raises(ValueError) as err:
            prop.parse(object(), label)
        assert str(err.value).startswith(label), str(err.value)


@pytest.mark.parametrize("name", claiming(lambda f: f.own_table is not None))
def test_own_tables_state_their_size(name):
    sampler_family = sequences.record(name)
    own = sampler_family.own_table
    for scramble in sampler_family.scrambles:
        size = own.words(16, scramble, None, PIXELS)
        assert isinstance(size, int) and size > 0, (scramble, size)
    assert own.why and own.fix
    own.release()


# --- as Mitsuba samplers ------------------------------------------------------------------

def load(name, **props):
    import lowdisc
    lowdisc.register()    # a family registered since the variant was set
    return mi.load_dict({"type": name, **props})


def test_every_sampler_family_loads_with_its_claims(sampler_family, monkeypatch):
    use_variant("llvm_ad_rgb")
    name, limit = sampler_family.name, sampler_family.count_limit
    s = load(name)
    assert s.family is sampler_family and s.scramble == sampler_family.default_scramble
    assert str(s).startswith(f"{name}[")
    for scramble in sampler_family.scrambles:
        assert load(name, scramble=scramble).scramble == scramble
    if limit < 2 ** 32:   # (beyond, Mitsuba's own 32-bit check of sample_count answers)
        with pytest.raises(Exception, match=rf"{name} sampler: sample_count must be an "
                                            rf"integer in 1\.\.{limit}"):
            load(name, sample_count=limit + 1)
    warnings = []
    real_log = mi.Log
    monkeypatch.setattr(mi, "Log", lambda level, msg: warnings.append(msg)
                        if level == mi.LogLevel.Warn else real_log(level, msg))
    s.set_sample_count(3)
    assert any("not a power of two" in w for w in warnings) == \
        sampler_family.net_at_powers_of_two, warnings


def toy_scene(sampler, spp=16, **props):
    d = mi.cornell_box()
    d["integrator"] = {"type": "path", "max_depth": 4}
    d["sensor"]["film"]["width"] = d["sensor"]["film"]["height"] = 24
    d["sensor"]["sampler"] = {"type": sampler, "sample_count": spp, **props}
    return mi.load_dict(d)


def test_a_family_registered_at_run_time_renders(with_toy):
    """The toy family, registered by this test, is a Mitsuba sampler: it loads by name,
    renders the Cornell box near the image of Mitsuba's independent sampler, and gives
    the same samples when it reads its base words from a table."""
    use_variant("llvm_ad_rgb")
    assert load("toy").family is with_toy
    image = np.array(mi.render(toy_scene("toy"), seed=1))
    assert np.all(np.isfinite(image) & (image >= 0))
    reference = np.array(mi.render(toy_scene("independent", spp=64), seed=1))
    assert abs(image.mean() / reference.mean() - 1) < 0.05
    # the sampler's own samples, not images: the film adds samples atomically, in no
    # fixed order, so images differ in their last bits from render to render
    plain, table = (toy_scene("toy", table=t).sensors()[0].sampler() for t in (False, True))
    for s in (plain, table):
        s.seed(3, 16 * 8)
    for _ in range(3):
        np.testing.assert_array_equal(np.array(plain.next_2d()), np.array(table.next_2d()))
    assert table.table_bytes() > 0


def test_a_family_registered_at_run_time_works_in_scalar_variants(with_toy):
    use_variant("scalar_rgb")
    s = load("toy", sample_count=4)
    s.seed(0)
    pts = []
    for _ in range(4):
        pts.append(tuple(s.next_2d()))
        s.advance()
    assert nets.is_net(np.array(pts), 2)


def test_the_lists_derive_from_the_registry(with_toy):
    """The study's and the plugins' lists are the registry's: the study recommends every
    sampler family registered when it was imported, and a family registered since has
    its default scramble there and is a plugin type."""
    from lowdisc.mitsuba_plugins import samplers
    builtin = tuple(n for n in sequences.SAMPLER_NAMES if n != "toy")
    assert tuple(s.type for s in specs.RECOMMENDED) == builtin
    assert specs.SamplerSpec("toy", "toy").scramble == toy_family.DEFAULT_SCRAMBLE
    assert samplers.SAMPLER_TYPES == sequences.SAMPLER_NAMES and "toy" in sequences.NAMES
