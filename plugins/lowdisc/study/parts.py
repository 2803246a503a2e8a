"""The study's parts, one record each, and their registry.

A part (patterns, curves, lights, adaptive, tables) lives in one module that defines its
``PART``: the jobs it adds to a run, the section it writes in the report, and what the
command line needs to know about it (the scenes it can render, the scenes and samplers a
configuration gives it, the render passes it makes, the options it uses). ``build_jobs``,
``write_report``, ``--parts`` and the command line's checks iterate over ``registry()``;
a new part is one module with a ``PART`` and one line in ``_MODULES``.
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass
from typing import Callable

# The parts in report and run order, by the module that defines each one's PART.
_MODULES = ("part_patterns", "part_curves", "part_lights", "part_adaptive", "part_lookup_tables",
            "part_scenes")


@dataclass(frozen=True)
class Part:
    """One part of the study.

    ``jobs(config, job_id, out_dir)``: its jobs (``runner.Job``); ``job_id(colour=...,
    **fields)`` makes a job id in the variant of that colour mode. Parts may share jobs
    (patterns and curves render the same pattern images): ``build_jobs`` keeps the first
    of each id. ``report(doc, config, rows, out_dir)``: adds its section to ``doc`` from
    the rows and returns its findings (sentences for the report's Findings list).
    ``scenes()``: the scenes it can render; ``selection(config)``: (scenes, samplers) that
    ``config`` gives it; ``renders(config)``: its render passes as (size, spp, sampler
    labels, what: "" or the reference it renders) for the command line's bounds checks;
    ``options``: the command-line options among ``--seeds`` and ``--repeats`` that it
    uses (every part uses --size, --spp, --scenes, --samplers).
    ``configure(config, option, value)``: sets the part's fields of ``config`` for the
    command line's ``--samplers``, ``--scenes`` (each a tuple of every name given; a part
    keeps those it can use), ``--spp`` (a tuple) or ``--size`` (an int); fields two parts
    share (the patterns, the size) get the same value from both. ``check(config)``:
    raises ValueError, in one line, for a configuration the part cannot run (beyond the
    bounds on its render passes); ``samplers_used(config)``: the samplers it renders,
    where more than its selection's (default: the selection's). ``unrunnable(config)``:
    why ``config`` leaves the part nothing to run (one line), or None; the command line
    treats it as it treats a part without scenes or samplers (an error if --parts names
    the part, else the part is left out with a note).
    """
    name: str
    jobs: Callable
    report: Callable
    scenes: Callable
    selection: Callable
    renders: Callable
    options: tuple = ()
    configure: Callable | None = None
    check: Callable | None = None
    samplers_used: Callable | None = None
    unrunnable: Callable | None = None

    def used_samplers(self, config) -> tuple:
        if self.samplers_used is not None:
            return self.samplers_used(config)
        return self.selection(config)[1]


_REGISTRY: dict[str, Part] = {}


def registry() -> dict[str, Part]:
    """{name: Part} in run and report order (the modules import this one, so the registry
    is built on first use)."""
    if not _REGISTRY:
        for module in _MODULES:
            part = importlib.import_module(f"{__package__}.{module}").PART
            _REGISTRY[part.name] = part
    return _REGISTRY


def names() -> tuple[str, ...]:
    return tuple(registry())


def runnable(labels, part: str) -> tuple[str, ...]:
    """The sampler ``labels`` that part ``part`` can use (``SamplerSpec.runs_in``)."""
    from .specs import spec
    return tuple(label for label in labels if spec(label).runs_in(part))


def bind(fn, *args, **kwargs):
    """A job's function: ``fn(*args, variant=..., **kwargs)`` once the runner picks the
    variant."""
    def run(variant: str):
        return fn(*args, variant=variant, **kwargs)
    return run
