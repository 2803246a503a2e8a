"""Shared pytest set-up: Mitsuba variants for the tests that need one, the JIT backend
they run on, and helpers several test files use. (Timings are benchmarks, not tests: they
live in experiments/.)

The Dr.Jit and Mitsuba tests run on the llvm backend (``llvm_ad_*`` variants, Dr.Jit's
``drjit.llvm`` types). ``LOWDISC_TEST_BACKEND=cuda`` runs the same tests on the cuda
backend (``cuda_ad_*``, ``drjit.cuda``) on a machine with a GPU; asking for it without a
working GPU is an error, not a silent fallback.
"""

import importlib
import os

import pytest

BACKENDS = ("llvm", "cuda")
JIT_BACKEND = os.environ.get("LOWDISC_TEST_BACKEND", "llvm")
if JIT_BACKEND not in BACKENDS:
    raise pytest.UsageError(f"LOWDISC_TEST_BACKEND must be one of {', '.join(BACKENDS)}, "
                            f"got {JIT_BACKEND!r}")


def pytest_configure(config):
    if JIT_BACKEND == "cuda":
        from lowdisc import variants
        if not variants.cuda_works():
            raise pytest.UsageError("LOWDISC_TEST_BACKEND=cuda, but Dr.Jit finds no working "
                                    "CUDA device here; unset it to test on llvm")


def load_script(name: str):
    """The module of ``experiments/<name>.py`` (scripts are not a package), for the tests
    of their pure parts."""
    import importlib.util
    from pathlib import Path
    path = Path(__file__).resolve().parents[1] / "experiments" / f"{name}.py"
    spec = importlib.util.spec_from_file_location(f"{name}_script", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def jit_variant(colour: str) -> str:
    """The JIT variant of the tests' backend in ``colour`` (mono, rgb, spectral)."""
    return f"{JIT_BACKEND}_ad_{colour}"


@pytest.fixture(scope="module")
def variant():
    """The tests' JIT variant in mono (llvm_ad_mono, or cuda_ad_mono with
    LOWDISC_TEST_BACKEND=cuda), for the study's tests; skips, saying why, where it cannot
    run. A test module may define its own ``variant`` instead."""
    from lowdisc import variants
    try:
        return variants.in_colour(jit_variant("mono"), "mono")
    except variants.VariantError as err:
        pytest.skip(str(err))


def assert_groups_independent(points, group: int) -> None:
    """Coordinates of different groups (columns a // group != b // group of ``points``,
    rows of points in [0, 1)) are independent at the halves: P(x_a < 1/2, x_b < 1/2) is
    1/4 within 6 standard errors (a group copied from another would give 1/2)."""
    import numpy as np
    low = np.asarray(points) < 0.5
    bound = 6 * np.sqrt(0.25 * 0.75 / len(low))
    for a in range(low.shape[1]):
        for b in range(a + 1, low.shape[1]):
            if a // group != b // group:
                assert abs(np.mean(low[:, a] & low[:, b]) - 0.25) < bound, (a, b)


def jit_types():
    """Dr.Jit's array types of the tests' backend (``drjit.llvm`` or ``drjit.cuda``)."""
    return importlib.import_module(f"drjit.{JIT_BACKEND}")


def use_variant(name: str) -> None:
    """Activate Mitsuba variant ``name`` with lowdisc's plugins, or skip the test saying why
    (no libLLVM >= 19, no GPU, variant not built). An ``llvm_ad_*`` name means the JIT
    variant of the tests' backend."""
    pytest.importorskip("mitsuba")
    from lowdisc import variants
    if name.startswith("llvm_ad_"):
        name = jit_variant(name[len("llvm_ad_"):])
    try:
        variants.set_variant(name)
    except variants.VariantError as err:
        pytest.skip(str(err))


def exception_messages(exc: BaseException) -> list[str]:
    """Messages of ``exc`` and of every exception chained to it: mi.render wraps a
    plugin's error in its own ("... (see above)"), keeping the original as the cause."""
    out = []
    while exc is not None:
        out.append(str(exc))
        exc = exc.__cause__ or exc.__context__
    return out


def zoneplate_variance(width, height, k=None):
    """Exact per-pixel variance of the zone plate f = (1 + cos phi)/2, from the exact pixel
    means: E f^2 = -1/4 + E f + E f_{2k} / 4 (cos^2 = (1 + cos 2 phi)/2)."""
    import numpy as np
    from lowdisc import patterns, references
    k = patterns.zoneplate_k(width, k)
    mean = references.zoneplate(width, height, k)
    second = -0.25 + mean + 0.25 * references.zoneplate(width, height, 2.0 * k)
    return np.maximum(second - mean * mean, 0.0)


def pytest_collection_finish(session):
    """Freeze what collection left alive (modules, Mitsuba, parametrisations) out of the
    cyclic collector's reach, so that the collection after every test below is cheap."""
    import gc
    gc.collect()
    gc.freeze()


@pytest.fixture(autouse=True)
def free_scenes_after_each_test():
    """Free each test's scenes (garbage in reference cycles included) before the next test
    traces a kernel: a stale scene registered with Mitsuba adds call targets, and freed by
    the collector in the middle of a later trace it aborts Dr.Jit (see lowdisc.tracing)."""
    yield
    import lowdisc
    lowdisc.free_garbage()
