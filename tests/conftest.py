"""Shared pytest set-up: Mitsuba variants for the tests that need one, and the
``--benchmark`` switch (benchmarks are skipped by default; they are not tests)."""

import pytest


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
    (no libLLVM >= 19, no GPU, variant not built)."""
    pytest.importorskip("mitsuba")
    from lowdisc import variants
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
