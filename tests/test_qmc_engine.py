"""Every family as a scipy.stats.qmc.QMCEngine (lowdisc.sequences.engine): sequences
continue across calls and skip with fast_forward, point sets are drawn whole and anew,
SciPy's own tools take the engine, and bad input is refused by name."""

import numpy as np
import pytest
from scipy.stats import qmc

import toy_family
from lowdisc import sequences
from lowdisc.sequences import families

SEQUENCES = ("sobol", "halton", "gfsr", "random")
POINT_SETS = ("lattice", "hammersley", "jittered")


def test_every_family_is_one_of_the_two_kinds():
    assert set(SEQUENCES) | set(POINT_SETS) == set(sequences.NAMES)
    for name in sequences.NAMES:
        assert sequences.engine(name, 2, seed=0).extensible == (name in SEQUENCES)


@pytest.fixture
def with_toy(monkeypatch):
    """The toy family of tests/toy_family.py registered for this test only: a sequence
    whose points() cannot start anywhere (the engine slices a longer prefix)."""
    monkeypatch.setattr(families, "_REGISTRY", dict(families._REGISTRY))
    sequences.register(sequences.Family("toy", toy_family, count_limit=toy_family.MAX_COUNT,
                                        net_at_powers_of_two=True))


@pytest.mark.parametrize("name", SEQUENCES + ("toy",))
def test_a_sequence_continues_across_calls(name, with_toy):
    for scramble in sequences.record(name).scrambles:
        ref = sequences.points(name, 16, 3, scramble, 7)
        e = sequences.engine(name, 3, scramble=scramble, seed=7)
        got = np.vstack([e.random(k) for k in (1, 4, 0, 11)])
        np.testing.assert_array_equal(got, ref, err_msg=f"{name} {scramble}")
        assert e.num_generated == 16
        np.testing.assert_array_equal(e.reset().random(16), ref)
        skipped = sequences.engine(name, 3, scramble=scramble, seed=7).fast_forward(5)
        np.testing.assert_array_equal(skipped.random(11), ref[5:])


def test_the_kernel_backend_continues_the_same_sequence():
    pytest.importorskip("drjit")
    e = sequences.engine("sobol", 2, seed=3, backend="drjit")
    got = np.vstack([e.random(5), e.random(7)])
    np.testing.assert_array_equal(got, sequences.points("sobol", 12, 2, "owen", 3,
                                                        backend="numpy"))


def test_the_default_scramble_is_the_samplers():
    for name in sequences.NAMES:
        record = sequences.record(name)
        want = record.default_scramble if record.sampler else "none"
        assert sequences.engine(name, 2, seed=0).scramble == want


def per_coordinate_counts(x, cells):
    return [np.bincount((x[:, d] * cells).astype(int), minlength=cells) for d in range(2)]


@pytest.mark.parametrize("name", POINT_SETS)
def test_a_point_set_is_drawn_whole_and_anew(name):
    e = sequences.engine(name, 2, seed=3)
    first = e.random(64)
    np.testing.assert_array_equal(first, sequences.points(name, 64, 2, e.scramble, 3))
    second = e.random(64)
    assert second.shape == (64, 2) and not np.array_equal(first, second)
    # the second is a set of the family still: every one of these (N-rooks lattice and
    # net, 8 x 8 jittered grid) has 8 points in each eighth of each coordinate
    for counts in per_coordinate_counts(second, 8):
        np.testing.assert_array_equal(counts, 8)
    np.testing.assert_array_equal(e.reset().random(64), first)
    with pytest.raises(ValueError, match=f"fast_forward: {name} is a point set"):
        e.fast_forward(3)


@pytest.mark.parametrize("name", ["lattice", "hammersley"])
def test_an_unrandomised_point_set_refuses_to_repeat_itself(name):
    e = sequences.engine(name, 2, scramble="none")
    assert e.random(0).shape == (0, 2)                 # no draw
    np.testing.assert_array_equal(e.random(32), sequences.points(name, 32, 2, "none"))
    # another size is another set
    np.testing.assert_array_equal(e.random(64), sequences.points(name, 64, 2, "none"))
    with pytest.raises(ValueError, match="a second draw of that size would repeat the first"):
        e.random(32)
    np.testing.assert_array_equal(e.reset().random(32), sequences.points(name, 32, 2, "none"))


def test_jittered_draws_anew_without_a_scramble():
    e = sequences.engine("jittered", 2, seed=1)
    e.random(0)
    first, second = e.random(16), e.random(16)
    assert not np.array_equal(first, second)


def test_random_base2_keeps_a_sequence_at_powers_of_two():
    e = sequences.engine("sobol", 2, seed=1)
    np.testing.assert_array_equal(e.random_base2(3), sequences.points("sobol", 8, 2, "owen", 1))
    e.random_base2(3)                                  # 16 in all
    e.random(1)
    with pytest.raises(ValueError, match="make 21, not a power of 2"):
        e.random_base2(2)
    assert sequences.engine("lattice", 2, seed=1).random_base2(4).shape == (16, 2)
    halton = sequences.engine("halton", 2, seed=1)      # no nets to keep: any total
    halton.random(3)
    assert halton.random_base2(2).shape == (4, 2)
    with pytest.raises(ValueError, match="m must be"):
        e.random_base2(40)


def test_scipy_takes_the_engine():
    e = sequences.engine("sobol", 2, seed=2)
    assert isinstance(e, qmc.QMCEngine)
    normal = qmc.MultivariateNormalQMC(mean=[1.0, -1.0], engine=e).random(4096)
    np.testing.assert_allclose(normal.mean(axis=0), [1.0, -1.0], atol=0.01)
    np.testing.assert_allclose(np.cov(normal.T), np.eye(2), atol=0.02)
    # integers() through a (0, 4, 2)-net: every value 4 times in each coordinate
    ints = sequences.engine("sobol", 2, seed=5).integers(l_bounds=[0, 0], u_bounds=[4, 4],
                                                         n=16)
    for d in range(2):
        np.testing.assert_array_equal(np.bincount(ints[:, d], minlength=4), 4)
    sobol = qmc.discrepancy(sequences.engine("sobol", 2, seed=1).random(256))
    rand = qmc.discrepancy(sequences.engine("random", 2, seed=1).random(256))
    assert sobol < rand / 4


def test_an_engine_pickles_and_copies_where_it_stands():
    import copy
    import pickle
    ref = sequences.points("sobol", 12, 2, "owen", 4)
    e = sequences.engine("sobol", 2, seed=4)
    e.random(5)
    for twin in (pickle.loads(pickle.dumps(e)), copy.deepcopy(e)):
        np.testing.assert_array_equal(twin.random(7), ref[5:])
    lat = sequences.engine("lattice", 2, seed=4)
    first = lat.random(16)
    again = pickle.loads(pickle.dumps(lat.reset()))
    np.testing.assert_array_equal(again.random(16), first)


def test_an_engine_of_an_unregistered_family_says_so_when_restored(with_toy, monkeypatch):
    import pickle
    blob = pickle.dumps(sequences.engine("toy", 2, seed=1))
    monkeypatch.setattr(families, "_REGISTRY", {k: v for k, v in families._REGISTRY.items()
                                                if k != "toy"})
    with pytest.raises(ValueError, match="register the family in this process first"):
        pickle.loads(blob)


def test_seeds():
    a = sequences.engine("sobol", 2, seed=5).random(4)
    np.testing.assert_array_equal(sequences.engine("sobol", 2, seed=5 + 2**32).random(4), a)
    one = sequences.engine("sobol", 2, seed=np.random.default_rng(9))
    two = sequences.engine("sobol", 2, seed=np.random.default_rng(9))
    assert one.seed == two.seed
    np.testing.assert_array_equal(one.random(8), two.random(8))
    fresh = sequences.engine("sobol", 2)
    assert 0 <= fresh.seed < 2**32 and f"seed={fresh.seed}" in repr(fresh)
    np.testing.assert_array_equal(fresh.random(8),
                                  sequences.points("sobol", 8, 2, "owen", fresh.seed))
    for bad in (1.5, True, "3"):
        with pytest.raises(ValueError, match="seed must be an integer"):
            sequences.engine("sobol", 2, seed=bad)


@pytest.mark.parametrize("kwargs,needle", [
    ({"name": "sobolx"}, "sobolx"),
    ({"d": 0}, "d must be a positive integer"),
    ({"d": 2.0}, "d must be a positive integer"),
    ({"scramble": "shift"}, "scramble must be one of"),
    ({"start": 3}, "use fast_forward"),
    ({"backend": "gpu"}, "backend"),
    ({"d": 100000}, "dim must be"),
    ({"order": "bogus"}, "order must be"),
    ({"shuffle": "yes"}, "shuffle must be"),
    ({"bits": 30}, "takes no option 'bits'; its options: shuffle, order"),
    ({"optimization": "random-cd"}, "optimization is not offered"),
    ({"seed": 1, "rng": 1}, "not both"),
    ({"name": "gfsr", "trinomial": "bogus"}, "trinomial"),
    ({"name": "gfsr", "trinomial": "250,\u00b2"}, "trinomial must be a pair"),
    ({"name": "lattice", "criterion": "bogus"}, "criterion must be one of"),
    ({"name": "lattice", "generator": 5, "criterion": "bogus"}, "criterion must be one of"),
])
def test_bad_input_names_the_parameter(kwargs, needle):
    kwargs = {"name": "sobol", "d": 2, "seed": 0, **kwargs}
    with pytest.raises((ValueError, KeyError), match=needle):
        sequences.engine(kwargs.pop("name"), kwargs.pop("d"), **kwargs)


def test_bad_counts_name_the_parameter():
    e = sequences.engine("sobol", 2, seed=0)
    for call in (lambda: e.fast_forward(-1), lambda: e.random(-1), lambda: e.random(2.5)):
        with pytest.raises(ValueError, match="n must be"):
            call()
    with pytest.raises(ValueError, match="workers must be"):
        e.random(4, workers=0)


@pytest.mark.parametrize("name", ["sobol", "halton", "random"])
def test_a_sequence_refuses_to_run_past_its_end(name):
    e = sequences.engine(name, 2, seed=0)
    with pytest.raises(ValueError, match=rf"fast_forward\(8589934592\): {name} has no point"):
        e.fast_forward(2**33)
    assert e.num_generated == 0
    e.fast_forward(2**32 - 1)                          # the last point is there
    assert e.random(1).shape == (1, 2)
    with pytest.raises(ValueError, match=rf"{name}: points 4294967296\.\.4294967296 are past"):
        e.random(1)


def test_scipy_style_arguments():
    assert sequences.engine("sobol", 2, scramble=True, seed=0).scramble == "owen"
    assert sequences.engine("sobol", 2, scramble=False, seed=0).scramble == "none"
    a = sequences.engine("sobol", 2, rng=np.random.default_rng(4))
    b = sequences.engine("sobol", 2, seed=np.random.default_rng(4))
    assert a.seed == b.seed
    # a lattice generator is checked against each draw's size
    e = sequences.engine("lattice", 2, seed=0, generator=5)
    assert e.random(16).shape == (16, 2)
    with pytest.raises(ValueError, match="generator"):
        e.random(4)


def test_family_options_take_the_samplers_forms_and_the_probe_is_quiet(recwarn):
    # gfsr's trinomial as the sampler property writes it ("p,q") or as a pair
    pair = sequences.points("gfsr", 8, 2, "xor", 1, trinomial=(250, 103))
    np.testing.assert_array_equal(sequences.points("gfsr", 8, 2, "xor", 1,
                                                   trinomial="250,103"), pair)
    np.testing.assert_array_equal(
        sequences.engine("gfsr", 2, seed=1, trinomial="250,103").random(8), pair)
    for bad in ("250", "250,x", (True, 27)):
        with pytest.raises(ValueError, match="trinomial must be a pair of integers"):
            sequences.points("gfsr", 4, 2, trinomial=bad)
    # the engine's one-point check of a lattice in 3D says nothing (a 1-point lattice
    # repeats its coordinates, which a real draw does not)
    recwarn.clear()
    sequences.engine("lattice", 3, seed=1).random(16)
    assert not [w for w in recwarn if "lattice" in str(w.message)]
