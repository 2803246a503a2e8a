"""``sequences.points`` on its two backends: the Dr.Jit kernel form gives the numpy form's
array bit for bit, for every registered family, scramble, size and dimension; ``auto``
picks the kernel where Dr.Jit works and numpy where it does not; bad choices fail with a
message naming the parameter and the allowed values. (Speed is experiments/bench_points.py's.)
"""

import subprocess
import sys
import warnings

import numpy as np
import pytest

from lowdisc import sequences, tracing
from lowdisc.sequences import backends

CASES = [(name, scramble) for name in sequences.NAMES
         for scramble in sequences.record(name).scrambles]
SIZES = (1, 5, 64, 1000)
DIMS = (1, 2, 3)


def _points(name, n, dim, scramble, seed, backend, **options):
    with warnings.catch_warnings():
        # jittered's thin grids (prime n), lattice's repeated Korobov coordinates
        warnings.simplefilter("ignore")
        return sequences.points(name, n, dim, scramble=scramble, seed=seed, backend=backend,
                                **options)


def _same(a, b):
    return a.dtype == b.dtype == np.float64 and a.shape == b.shape and np.array_equal(a, b)


@pytest.fixture
def kernels():
    """Count the kernel evaluations of points(); skip where Dr.Jit cannot run kernels."""
    if backends.jit_kind() is None:
        pytest.skip("no working Dr.Jit JIT backend here")
    calls = []
    real = backends.kernel_points

    def spy(*args, **kwargs):
        calls.append(args[1:3])
        return real(*args, **kwargs)
    backends.kernel_points = spy
    yield calls
    backends.kernel_points = real


@pytest.mark.parametrize("name,scramble", CASES)
def test_kernel_equals_numpy(name, scramble, kernels):
    for n in SIZES:
        for dim in DIMS:
            seed = 11 * n + dim
            want = _points(name, n, dim, scramble, seed, "numpy")
            got = _points(name, n, dim, scramble, seed, "drjit")
            assert _same(got, want), (name, scramble, n, dim)
            assert np.all((got >= 0) & (got < 1))
    # every family in the registry runs as a kernel (gfsr with its stream from the host)
    assert len(kernels) == len(SIZES) * len(DIMS)


@pytest.mark.parametrize("name,options", [
    ("sobol", {"shuffle": True}), ("sobol", {"order": "gray", "start": 1000}),
    ("sobol", {"start": 3}), ("halton", {"start": 12345}),
    ("gfsr", {"start": 77, "trinomial": (250, 103)}), ("lattice", {"generator": 7}),
    ("lattice", {"criterion": "discrepancy"})])
def test_kernel_equals_numpy_with_options(name, options, kernels):
    scramble = sequences.record(name).scrambles[-1]
    for n, dim in ((1, 2), (1000, 3)):
        if name == "lattice" and n == 1:
            continue   # N = 1 has no generator to choose
        want = _points(name, n, dim, scramble, 5, "numpy", **options)
        assert _same(_points(name, n, dim, scramble, 5, "drjit", **options), want)
    assert kernels


def test_large_and_chunked(kernels, monkeypatch):
    # one kernel for 2^20 + 3 points, then many chunks of a few points (the last short)
    n = (1 << 20) + 3
    want = _points("sobol", n, 2, "owen", 9, "numpy")
    assert _same(_points("sobol", n, 2, "owen", 9, "drjit"), want)
    monkeypatch.setattr(backends, "KERNEL_VALUES", 64)
    for name, scramble in (("sobol", "owen"), ("halton", "affine"), ("gfsr", "xor"),
                           ("jittered", "none"), ("lattice", "shift")):
        want = _points(name, 1000, 3, scramble, 4, "numpy")
        assert _same(_points(name, 1000, 3, scramble, 4, "drjit"), want), name


def test_different_seeds_differ_on_the_kernel(kernels):
    # the seed reaches the kernel as an argument: it must still change the points
    a = _points("sobol", 256, 2, "owen", 1, "drjit")
    b = _points("sobol", 256, 2, "owen", 2, "drjit")
    assert not np.array_equal(a, b)
    assert _same(b, _points("sobol", 256, 2, "owen", 2, "numpy"))


def test_auto_picks_the_kernel_and_env_overrides(kernels, monkeypatch):
    monkeypatch.delenv(backends.ENV_VAR, raising=False)
    big = backends.AUTO_MIN_POINTS               # exactly the threshold
    sequences.points("halton", big, 2, scramble="owen")
    sequences.points("halton", big, 2, scramble="owen", backend="auto")
    assert len(kernels) == 2
    assert sequences.backend() == backends.jit_kind() in ("llvm", "cuda")
    # below the threshold auto stays on numpy (a first trace and compile would cost more)
    sequences.points("halton", big - 1, 2, scramble="owen")
    assert len(kernels) == 2 and sequences.backend(n=big - 1) == "numpy"
    # ... whatever the dimension: few points in many dimensions are numpy's (a kernel
    # traces a column per dimension: 64 x 1024 Sobol points took 36 s as one)
    sequences.points("sobol", 64, 1024)
    assert len(kernels) == 2
    monkeypatch.setenv(backends.ENV_VAR, "numpy")
    sequences.points("halton", big, 2, scramble="owen")
    assert len(kernels) == 2
    assert sequences.backend() == "numpy"
    sequences.points("halton", 10, 2, scramble="owen", backend="drjit")   # explicit wins
    assert len(kernels) == 3


def test_numpy_fallback_without_drjit(monkeypatch):
    want = sequences.points("sobol", 100, 2, scramble="owen", seed=3, backend="numpy")
    big = backends.AUTO_MIN_POINTS
    kernel = (sequences.points("sobol", big, 2, scramble="owen", seed=3, backend="drjit")
              if backends.jit_kind() else None)
    backends._probe.cache_clear()
    monkeypatch.setitem(sys.modules, "drjit", None)   # import drjit now fails
    try:
        assert backends.jit_kind() is None
        assert sequences.backend("auto") == "numpy"
        called = []
        monkeypatch.setattr(backends, "kernel_points", lambda *a, **k: called.append(a))
        got = sequences.points("sobol", big, 2, scramble="owen", seed=3)
        assert not called
        assert _same(got, sequences.points("sobol", big, 2, scramble="owen", seed=3,
                                           backend="numpy"))
        assert kernel is None or _same(got, kernel)   # what the kernel gave before
        assert _same(sequences.points("sobol", 100, 2, scramble="owen", seed=3), want)
        with pytest.raises(RuntimeError, match="backend 'drjit'"):
            sequences.points("sobol", 100, 2, scramble="owen", seed=3, backend="drjit")
    finally:
        monkeypatch.undo()
        backends._probe.cache_clear()


@pytest.mark.parametrize("bad", ["gpu", "", "NUMPY", 1, True])
def test_bad_backend_is_refused(bad):
    with pytest.raises(ValueError, match=r"backend must be one of 'auto', 'numpy', 'drjit'"):
        sequences.points("sobol", 4, 2, backend=bad)


@pytest.mark.parametrize("name", sequences.NAMES)
@pytest.mark.parametrize("seed", [1.5, 2.0, None, "a", True])
def test_a_seed_that_is_not_an_integer_is_refused_on_every_backend(name, seed):
    """sobol, gfsr and lattice failed deep in numpy (TypeError on >>) on the host form
    and truncated 1.5 to 1 in the kernel form; every family now refuses by name."""
    for backend in ("numpy", "drjit", "auto"):
        with pytest.raises(ValueError, match="seed must be an integer"):
            sequences.points(name, 8, 2, seed=seed, backend=backend)


@pytest.mark.parametrize("name", sequences.NAMES)
def test_zero_points_are_an_empty_array_for_every_family(name):
    """As scipy.stats.qmc's random(0): shape (0, dim) (sobol, lattice and jittered
    refused 0 with a bound of 1..., the others returned it); options still checked."""
    got = sequences.points(name, 0, 3)
    assert got.shape == (0, 3) and got.dtype == np.float64
    with pytest.raises(ValueError, match="scramble"):
        sequences.points(name, 0, 2, scramble="bogus")
    with pytest.raises(ValueError, match="seed"):
        sequences.points(name, 0, 2, seed=0.5)


def test_zero_points_take_options_that_depend_on_the_count():
    # a generator is bounded by N: there is no N to hold it to (it was refused as "1..1")
    assert sequences.points("lattice", 0, 2, generator=3).shape == (0, 2)
    with pytest.raises(TypeError):                # an unknown option is still unknown
        sequences.points("lattice", 0, 2, bogus=3)
    # and an option beside it that does not depend on the count is still checked
    with pytest.raises(ValueError, match="criterion must be one of"):
        sequences.points("lattice", 0, 2, generator=3, criterion="bogus")


def test_bad_environment_is_refused(monkeypatch):
    monkeypatch.setenv(backends.ENV_VAR, "fast")
    with pytest.raises(ValueError, match=r"\$LOWDISC_POINTS_BACKEND must be one of"):
        sequences.points("sobol", 4, 2)


def test_registry_says_what_runs_where():
    for name in sequences.NAMES:
        rec = sequences.record(name)
        assert rec.kernel_points, name
        assert (rec.host_part is not None) == (name == "gfsr"), name


def test_kernels_are_traced_inside_the_render_guard(kernels, monkeypatch):
    seen = []
    real = sequences.family("halton").point_columns

    def watched(*args, **kwargs):
        n, columns = real(*args, **kwargs)

        def cols(index, seed):
            seen.append(tracing.guarded())
            return columns(index, seed)
        return n, cols
    monkeypatch.setattr(sequences.family("halton"), "point_columns", watched)
    _points("halton", 50, 2, "affine", 1, "drjit")
    assert seen == [True] and not tracing.guarded()


def test_import_needs_neither_drjit_nor_a_variant():
    code = ("import sys, lowdisc.sequences as s; s.points('sobol', 8, 2, backend='numpy'); "
            "print('drjit' in sys.modules, 'mitsuba' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    assert out.stdout.split() == ["False", "False"]


def test_beside_a_mitsuba_render(kernels):
    # the kernel form uses drjit.llvm types directly: it must leave the variant alone and
    # leave a render in the same process unchanged
    from conftest import use_variant
    use_variant("llvm_ad_rgb")
    import gc

    import mitsuba as mi
    variant = mi.variant()

    def render():
        spec = mi.cornell_box()
        spec["sensor"]["film"]["width"] = spec["sensor"]["film"]["height"] = 16
        scene = mi.load_dict(spec)
        with tracing.render_guard():
            image = np.array(mi.render(scene, spp=4, seed=1))
        del scene
        gc.collect()
        return image
    before = render()
    got = _points("sobol", 4096, 2, "owen", 1, "drjit")
    assert mi.variant() == variant
    assert _same(got, _points("sobol", 4096, 2, "owen", 1, "numpy"))
    after = render()
    # the same image (up to the order of the film's parallel float additions)
    assert after.shape == before.shape and np.all(np.isfinite(after))
    np.testing.assert_allclose(after, before, rtol=1e-5, atol=1e-7)
