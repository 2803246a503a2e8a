"""Shared pytest set-up: Mitsuba variants for the tests that need one, the JIT backend
they run on, and the ``--benchmark`` switch (benchmarks are skipped by default; they are
not tests).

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


def jit_variant(colour: str) -> str:
    """The JIT variant of the tests' backend in ``colour`` (mono, rgb, spectral)."""
    return f"{JIT_BACKEND}_ad_{colour}"


def jit_types():
    """Dr.Jit's array types of the tests' backend (``drjit.llvm`` or ``drjit.cuda``)."""
    return importlib.import_module(f"drjit.{JIT_BACKEND}")


def pytest_addoption(parser):
    parser.addoption("--benchmark", action="store_true", default=False,
                     help="run the timing benchmarks marked @pytest.mark.benchmark")


def pytest_collection_modifyitems(config, items):
    if config.getoption("--benchmark"):
        return
    skip = pytest.mark.skip(reason="benchmark: run with --benchmark")
    for item in items:
        if "benchmark" in item.keywords:
            item.add_marker(skip)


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
