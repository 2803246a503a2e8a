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
