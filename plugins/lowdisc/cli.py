"""The ``lowdisc`` command.

    lowdisc study [--full] [options]   the study (quick built-in default; --full: paper size)
    lowdisc sequences [options]        discrepancy table of every sequence, and point plots
    lowdisc info [--variant NAME]      the Mitsuba variant that would be used (where none
                                       can, why; exit status 1)

Bad input exits with status 2 and one line, ``lowdisc: error: ...`` naming the option and
what it allows, before anything renders or is written; nothing already written is lost.
An option given must have a value (``--samplers ""`` is an error, not "all"), and a list
names each value once.

How the study's options reach its parts (patterns, curves, lights, adaptive, tables,
scenes):

- ``--size N``: every part's images are N x N: the patterns (patterns, curves, tables),
  the light scenes, the adaptive renders and the path-traced scenes.
- ``--spp LIST``: every part's sample counts: the patterns' tables, the points of the
  curves, the light renders and the tables' renders; the adaptive part's uniform renders,
  with its adaptive renders capped at the largest. Adaptive rendering doubles 4 replicates
  from 2 spp each, so there every value must be 4 x a power of two, at least 8. References
  keep their own counts (patterns: stratified at 256 spp; the Cornell boxes: independent
  at 4096 spp, 16384 with --full; the path-traced scenes: independent renders of 256
  spp, 1024 with --full).
- ``--samplers LIST``: patterns, curves and lights render every sampler named; the adaptive
  part (and its Fig. 12) and tables take those named that they can run
  (``SamplerSpec.runs_in``: adaptive needs a randomised sequence that extends, tables a
  look-up table form). The lights part also times sample generation of its baselines,
  sobol-none and independent.
- ``--scenes LIST``: patterns, curves and tables render the patterns named, lights the
  light scenes named, adaptive those with an exact reference (patterns and planes).
- ``--seeds N``: patterns, curves, lights, adaptive, scenes (tables are timings with
  fixed seeds). The scenes part needs N >= 2 (its bias test needs a spread): with
  --seeds 1 it is an error when --parts names it, else it is left out with a note.
- ``--repeats N``: patterns, curves, lights, tables (adaptive times every render once;
  the scenes part times each seed's render once, in paired rounds).

Where the jobs run (``lowdisc.study.distributed``): in this process by default;
``--workers N`` on a Dask LocalCluster of N processes here; ``--scheduler ADDRESS`` (or
``$LOWDISC_SCHEDULER``) on a running Dask cluster. The unit of work is a timing group (the
jobs whose times are compared: one scene, size, spp and variant, all samplers), run whole
on one worker. ``--jit-threads N`` sets Dr.Jit's threads per rendering process.

A part that these options leave nothing to run (no scene, or no sampler it can use) is an
error when --parts names it; without --parts it is left out, with a note on stderr. An
option, scene or sampler that no part of the run uses (``--parts tables --seeds 3``,
``--parts tables --samplers sobol,stratified``) is an error.

Bounds, checked up front: one render pass has at most 2^30 samples (size x size x spp;
Mitsuba allows 2^32, and samplers may round spp up), --size at most 2048, --seeds at most
977 (clear of the references' seeds), --repeats at most 1000, and point sets whose exact
discrepancy is computed (the patterns part's --spp, sequences' --n, --plot-n) at most
65536 points.
"""

from __future__ import annotations

import argparse
import errno
import sys
from pathlib import Path


class UsageError(Exception):
    """A bad command-line value; reported in one line, exit status 2."""


# -- checking values: one helper per kind ----------------------------------------------

def _text(value: str | None, option: str) -> str | None:
    """A single string option: None when not given, never empty when given."""
    if value is not None and not value.strip():
        raise UsageError(f"{option} needs a value")
    return value


def _entries(text: str, option: str) -> list[str]:
    """The comma-separated entries of a list option; empty lists and entries are errors."""
    entries = [e.strip() for e in _text(text, option).split(",")]
    if not all(entries):
        raise UsageError(f"{option} has an empty entry in {text!r}; separate values by "
                         "single commas")
    return entries


def _unique(values: tuple, option: str) -> tuple:
    for i, v in enumerate(values):
        if v in values[:i]:
            raise UsageError(f"{option} names {v} twice; give each value once")
    return values


def _names(text: str, option: str, choices, what: str) -> tuple[str, ...]:
    """A non-empty list of distinct names, each one of ``choices``."""
    names = tuple(_entries(text, option))
    for name in names:
        if name not in choices:
            raise UsageError(f"{option}: unknown {what} {name!r}; choose from "
                             f"{', '.join(choices)}")
    return _unique(names, option)


def _counts(text: str, option: str, top: int, why: str) -> tuple[int, ...]:
    """A non-empty list of distinct integers in 1..``top``."""
    try:
        values = tuple(int(e) for e in _entries(text, option))
    except ValueError:
        raise UsageError(f"{option} takes integers separated by commas, got {text!r}") from None
    for v in values:
        if not 1 <= v <= top:
            raise UsageError(f"{option} values must be positive and at most {top} ({why}), "
                             f"got {v}")
    return _unique(values, option)


def _bounded(value: int, option: str, low: int, top: int, why: str) -> int:
    """One integer in low..top."""
    if not low <= value <= top:
        raise UsageError(f"{option} must be at least {low} and at most {top} ({why}), "
                         f"got {value}")
    return value


def _out_dir(text: str, option: str = "--out") -> Path:
    """An output directory: given, and not an existing file (writability is checked last:
    ``_check_writable``)."""
    out = Path(_text(text, option))
    try:
        if out.exists() and not out.is_dir():
            raise UsageError(f"{option} {out} is a file, not a directory")
    except OSError as err:        # e.g. a parent folder without search permission
        raise UsageError(f"{option} {out} cannot be used: {err.strerror or err}") from None
    return out


# -- lowdisc sequences ----------------------------------------------------------------

def cmd_sequences(args) -> int:
    from . import sequences
    from .metrics import discrepancy
    from .study.specs import MAX_DISCREPANCY_POINTS
    counts = _counts(args.n, "--n", MAX_DISCREPANCY_POINTS,
                     "2^16: exact discrepancy costs O(N^2)")
    plot_n = _bounded(args.plot_n, "--plot-n", 1, MAX_DISCREPANCY_POINTS,
                      "2^16 points fill a scatter plot")
    seed = _bounded(args.seed, "--seed", 0, 2**32 - 1, "2^32 - 1: seeds are 32-bit words")
    try:
        sequences.backends.check_backend(None)      # $LOWDISC_POINTS_BACKEND, if set
    except ValueError as err:
        raise UsageError(str(err)) from None
    out = _out_dir(args.out)
    _check_writable_dir(out)
    rows = []
    header = f"{'sequence':<11} {'N':>5} {'exact D*':>10} {'L2-star':>10} {'paper est.':>10}"
    print(header)
    print("-" * len(header))
    for name in sequences.NAMES:
        for n in counts:
            pts = sequences.points(name, n, 2, seed=seed)
            row = {"sequence": name, "n": n,
                   "star_discrepancy": discrepancy.star_discrepancy(pts),
                   "l2_star_discrepancy": discrepancy.l2_star_discrepancy(pts),
                   "paper_discrepancy": discrepancy.paper_discrepancy(pts, seed=seed)}
            rows.append(row)
            print(f"{name:<11} {n:>5} {row['star_discrepancy']:>10.5f} "
                  f"{row['l2_star_discrepancy']:>10.5f} {row['paper_discrepancy']:>10.5f}")
    import csv
    with open(out / "sequences.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    plot = _plot_sequences(out / "sequences.png", plot_n, seed)
    print(f"\nwrote {out / 'sequences.csv'} and {plot}")
    return 0


def _plot_sequences(path: Path, n: int, seed: int) -> Path:
    from .images import pyplot
    plt = pyplot()
    from . import sequences
    names = sequences.NAMES
    fig, axes = plt.subplots(2, (len(names) + 1) // 2, figsize=(3.2 * ((len(names) + 1) // 2), 6.6))
    for ax, name in zip(axes.ravel(), names):
        pts = sequences.points(name, n, 2, seed=seed)
        ax.scatter(pts[:, 0], pts[:, 1], s=4, c="k")
        ax.set_title(f"{name} (first {n})", fontsize=9)
        ax.set_xlim(0, 1), ax.set_ylim(0, 1), ax.set_aspect("equal")
        ax.set_xticks([]), ax.set_yticks([])
    for ax in axes.ravel()[len(names):]:
        ax.axis("off")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def _check_writable_dir(out: Path) -> None:
    """Create ``out`` and write a probe file in it, or a one-line error."""
    from .atomic import probe_writable
    try:
        probe_writable(out)
    except OSError as err:
        raise UsageError(f"output directory {out} is not writable: "
                         f"{err.strerror or err}") from None


# -- lowdisc study --------------------------------------------------------------------

def _option_parts() -> dict[str, tuple[str, ...]]:
    """{option: the parts that use it} for the options only some parts use (``Part.options``)."""
    from .study.parts import registry
    return {option: tuple(name for name, part in registry().items() if option in part.options)
            for option in ("--seeds", "--repeats")}


def cmd_study(args) -> int:
    from .study import run_study
    config = _study_config(args)
    out = _out_dir(args.out) if args.out is not None else Path(f"results/study-{config.name}")
    _check_variant(args.variant)
    where = _cluster_options(args)     # checked before the store writes anything
    _check_writable(out)
    summary = run_study(config, out, variant=args.variant, progress=not args.quiet, **where)
    print(f"lowdisc study ({config.name}): {summary['ran']} jobs run, {summary['skipped']} "
          f"kept from before, {summary['rows']} rows; report: {out / 'report.md'}")
    return 0


def _cluster_options(args) -> dict:
    """scheduler, workers, jit_threads for run_study from --scheduler (else
    $LOWDISC_SCHEDULER), --workers and --jit-threads, checked."""
    import os
    from .study.distributed import ENV_VAR, MAX_JIT_THREADS, MAX_WORKERS
    source, scheduler = "--scheduler", _text(args.scheduler, "--scheduler")
    if scheduler is None and os.environ.get(ENV_VAR, "").strip():
        source, scheduler = f"${ENV_VAR}", os.environ[ENV_VAR].strip()
    if scheduler is not None:
        _check_scheduler_address(scheduler, source)
    workers = args.workers
    if workers is not None:
        _bounded(workers, "--workers", 1, MAX_WORKERS, "worker processes of a LocalCluster")
        if scheduler is not None:
            raise UsageError(f"--workers starts a LocalCluster here, {source} names a "
                             "running cluster (with workers of its own): give one of them")
    if args.jit_threads is not None:
        _bounded(args.jit_threads, "--jit-threads", 1, MAX_JIT_THREADS,
                 "Dr.Jit threads per rendering process")
    if scheduler is not None or workers is not None:
        try:
            import distributed  # noqa: F401
        except ImportError:
            raise UsageError(f"{'--workers' if workers else source} needs dask.distributed, "
                             "which is not installed: run `./run setup`") from None
    return {"scheduler": scheduler, "workers": workers, "jit_threads": args.jit_threads}


def _check_scheduler_address(address: str, source: str) -> None:
    """UsageError unless ``address`` is one Dask can parse: a known scheme, and for tcp
    and tls a host (IPv6 in brackets) with an optional port."""
    usage = (f"{source} takes a Dask scheduler address such as tcp://host:8786, got "
             f"{address!r}")
    if "://" not in address:
        raise UsageError(usage)
    try:
        from distributed.comm import registry
        from distributed.comm.addressing import parse_address, parse_host_port
    except ImportError:
        return                             # the caller says dask.distributed is missing
    try:
        scheme, location = parse_address(address, strict=True)
        if scheme not in registry.backends:
            raise ValueError(f"unknown scheme {scheme!r} (Dask knows "
                             f"{', '.join(sorted(registry.backends))})")
        if scheme in ("tcp", "tls"):
            parse_host_port(location, default_port=8786)
    except ValueError as err:
        raise UsageError(f"{usage}: {err}") from None


def _study_config(args):
    """The StudyConfig the study options ask for (see the module docstring), checked."""
    from .study import parts as study_parts
    from .study.specs import BY_LABEL, MAX_REPEATS, MAX_SIZE, MAX_LANES, StudyConfig
    config = StudyConfig.full() if args.full else StudyConfig.quick()
    if args.parts is not None:
        config.parts = _names(args.parts, "--parts", study_parts.names(), "part")
    # Each part sets its own fields of the config from --samplers, --scenes, --spp, --size
    # (Part.configure), every part whether it runs or not, as the parts may share fields.
    given = {}
    if args.samplers is not None:
        given["--samplers"] = _names(args.samplers, "--samplers", tuple(BY_LABEL), "sampler")
    if args.scenes is not None:
        every = (s for part in study_parts.registry() for s in _part_scenes(part))
        given["--scenes"] = _names(args.scenes, "--scenes", tuple(dict.fromkeys(every)), "scene")
    if args.spp is not None:
        given["--spp"] = _counts(args.spp, "--spp", MAX_LANES,
                                 "2^30, the samples of one render pass")
    if args.seeds is not None:
        top = _max_seeds()
        config.seeds = tuple(range(_bounded(
            args.seeds, "--seeds", 1, top,
            f"seeds 0..{top - 1} stay clear of the references' seed {top}")))
        _scene_seeds(config, args)
    if args.size is not None:
        given["--size"] = _bounded(args.size, "--size", 1, MAX_SIZE, "4x the paper's 512")
    for option, value in given.items():
        for part in study_parts.registry().values():
            if part.configure is not None:
                part.configure(config, option, value)
    if args.repeats is not None:
        config.repeats = _bounded(args.repeats, "--repeats", 1, MAX_REPEATS,
                                  "timed renders per configuration; the paper's size has 5")
    notes = _keep_runnable_parts(config, args)
    _check_all_used(config, args)
    for option, parts in _option_parts().items():
        if getattr(args, option[2:]) is not None and not set(parts) & set(config.parts):
            raise UsageError(f"{option} applies to the {', '.join(parts)} parts, not to "
                             f"--parts {','.join(config.parts)}")
    _check_renders(config)
    for note in notes:               # said once the run is sure to go ahead
        print(note, file=sys.stderr)
    return config


def _scene_seeds(config, args) -> None:
    """--seeds for the scenes part (its own field, ``scene_seeds``), which needs two."""
    if "scenes" not in config.parts:
        return
    if args.seeds >= 2:
        config.scene_seeds = args.seeds
        return
    reason = (f"--seeds {args.seeds}: the scenes part needs at least 2 seeds (its bias "
              "test needs a spread)")
    if args.parts is not None:
        raise UsageError(reason + "; give --seeds 2 or more, or leave scenes out of --parts")
    print(f"lowdisc: note: leaving out the scenes part: {reason}", file=sys.stderr)
    config.parts = tuple(p for p in config.parts if p != "scenes")


def _part_scenes(part: str) -> tuple[str, ...]:
    """The scenes part ``part`` can render (``Part.scenes``: adaptive needs an exact
    reference, tables a pattern's own scene file)."""
    from .study.parts import registry
    return registry()[part].scenes()


def _selection(config, part: str) -> tuple[tuple, tuple]:
    """(scenes, samplers) that part ``part`` of ``config`` renders (``Part.selection``)."""
    from .study.parts import registry
    return registry()[part].selection(config)


def _keep_runnable_parts(config, args) -> list[str]:
    """A part left without a scene or sampler (or ``Part.unrunnable``) is an error if
    --parts names it, else it is left out; returns the notes that say so."""
    from .study.parts import registry, runnable
    from .study.specs import BY_LABEL
    reasons = {}
    for part in config.parts:
        scenes, samplers = _selection(config, part)
        unrunnable = registry()[part].unrunnable
        why = unrunnable(config) if unrunnable is not None else None
        if why:
            reasons[part] = why
        elif not scenes:
            reasons[part] = (f"--scenes {args.scenes} names no scene the {part} part "
                             f"renders ({', '.join(_part_scenes(part))})")
        elif not samplers:
            reasons[part] = (f"--samplers {args.samplers} names no sampler the {part} part "
                             f"runs ({', '.join(runnable(BY_LABEL, part))})")
    if args.parts is not None and reasons:
        raise UsageError(next(iter(reasons.values())))
    kept = tuple(p for p in config.parts if p not in reasons)
    if not kept:
        raise UsageError("no part of the study has anything to run: " + "; ".join(reasons.values()))
    config.parts = kept
    return [f"lowdisc: note: leaving out the {part} part: {reason}"
            for part, reason in reasons.items()]


def _check_all_used(config, args) -> None:
    """Every scene and sampler named is rendered by some part of the run."""
    from .study.parts import registry
    scenes, samplers = set(), set()
    for part in config.parts:
        scenes |= set(_selection(config, part)[0])
        samplers |= set(registry()[part].used_samplers(config))
    for option, used in (("--scenes", scenes), ("--samplers", samplers)):
        text = getattr(args, option[2:])
        unused = [name for name in _entries(text, option) if name not in used] if text else []
        if unused:
            raise UsageError(f"{option} names {unused[0]}, which no part of this run "
                             f"({', '.join(config.parts)}) can use; leave it out, or add a "
                             "part that uses it to --parts")


def _max_seeds() -> int:
    """Seeds 0..N-1 of the study's renders must differ from the fixed seeds of its
    reference renders (a reference rendered with a study seed would score itself)."""
    from .study import part_lights as lights, part_patterns as patterns
    return min(patterns.PAPER_REFERENCE_SEED, lights.REFERENCE_SEED)


def _renders(config) -> list[tuple]:
    """(part, size, spp, sampler labels, what) of every render pass the study makes
    (``Part.renders``)."""
    from .study.parts import registry
    return [(name, *render) for name, part in registry().items() if name in config.parts
            for render in part.renders(config)]


def _check_renders(config) -> None:
    """Every render pass fits MAX_LANES and its samplers' limits, and each part's own
    checks pass (``Part.check``: the patterns part's point sets whose exact discrepancy is
    computed are small enough; adaptive's counts fit its rounds)."""
    import math
    from .study.parts import registry
    from .study.specs import MAX_LANES, spec
    for part, size, spp, labels, what in _renders(config):
        lanes = size * size * spp
        if lanes > MAX_LANES:
            fix = "lower --size" if what else "lower --size or --spp"
            raise UsageError(
                f"the {part} part would render {size}x{size} pixels at {spp} spp"
                f"{' for ' + what if what else ''}, {lanes} samples in one pass, more than "
                f"2^30 = {MAX_LANES} (Mitsuba allows 2^32, and samplers may round spp up); "
                f"{fix} (at {spp} spp --size may be at most {math.isqrt(MAX_LANES // spp)})")
    for name, part in registry().items():
        if name in config.parts and part.check is not None:
            try:
                part.check(config)
            except ValueError as err:
                raise UsageError(str(err)) from None
    for part, size, spp, labels, what in _renders(config):
        for label in labels:
            try:
                spec(label).check_render(spp, size * size)
            except ValueError as err:
                raise UsageError(f"the {part} part cannot render {label} at {spp} spp on "
                                 f"{size}x{size} pixels: {err}; lower --spp or --size, or "
                                 f"leave {label} out of --samplers") from None


def _check_writable(out: Path) -> None:
    """A one-line UsageError unless the study can write into ``out``, making nothing: an
    existing folder gets a real write probe, a missing one the right to create it in its
    nearest existing parent (the study makes it once its cluster, if any, is reached, so
    a scheduler that cannot be reached leaves nothing behind)."""
    import os
    from .atomic import probe_writable
    unwritable = f"output directory {out} is not writable"
    try:
        parent = out
        while not parent.exists() and parent != parent.parent:
            parent = parent.parent
        if parent == out:
            # exists: a probe file, written and removed, in the folder and in its rows/
            # if that exists (the study writes both)
            probe_writable(out)
            rows = out / "rows"
            if rows.exists() or rows.is_symlink():
                if not rows.is_dir():
                    raise UsageError(f"{unwritable}: {rows} is not a directory")
                probe_writable(rows)
            return
        if not parent.is_dir():
            raise UsageError(f"{unwritable}: {parent} is not a directory")
        if not os.access(parent, os.W_OK | os.X_OK):
            raise UsageError(f"{unwritable}: no permission to create folders in {parent} "
                             "(or a read-only file system)")
    except OSError as err:
        raise UsageError(f"{unwritable}: {err.strerror or err}") from None


def _check_variant(name: str | None) -> None:
    """The variant asked for (--variant, else $LOWDISC_VARIANT) must exist and run here,
    and be the mono or rgb variant of a JIT backend: the study renders in both."""
    import os
    from . import variants
    source = "--variant"
    if _text(name, source) is None:
        source, name = f"${variants.ENV_VAR}", os.environ.get(variants.ENV_VAR) or None
    if not name:
        return
    try:
        variants.check_variant(name)
    except variants.VariantError as err:
        raise UsageError(f"{source}: {err}") from None
    if name.startswith("scalar"):
        raise UsageError(f"the study needs a JIT variant (llvm_ad_* or cuda_ad_*), not "
                         f"{name}; scalar variants are for single renders and tests")
    if name.rpartition("_")[2] not in ("mono", "rgb"):
        raise UsageError(f"{source} {name}: the study renders in the mono and rgb variants "
                         "of one backend, so it takes one of them (e.g. llvm_ad_mono or "
                         "cuda_ad_rgb), not a spectral or polarized variant")


# -- lowdisc info ---------------------------------------------------------------------

def cmd_info(args) -> int:
    import mitsuba as mi
    from . import variants
    if _text(args.variant, "--variant") is not None and args.variant not in mi.variants():
        raise UsageError(f"--variant: unknown Mitsuba variant {args.variant!r}; this build "
                         f"has: {', '.join(mi.variants())}")
    version = variants.llvm_version()
    print(f"mitsuba {mi.__version__}, libLLVM "
          f"{'.'.join(map(str, version)) if version else 'not loaded'}, "
          f"CUDA {'yes' if variants.cuda_works() else 'no'}")
    available = 0
    for colour in ("mono", "rgb"):
        try:
            print(f"{colour:>4}: {variants.in_colour(args.variant, colour)}")
            available += 1
        except variants.VariantError as err:
            print(f"{colour:>4}: unavailable: {err}")
    return 0 if available else 1     # a script can test whether the study could run


class _Parser(argparse.ArgumentParser):
    """argparse's errors as UsageError: one line, exit status 2, like every other."""

    def error(self, message):
        raise UsageError(message)


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog="lowdisc", description="Low-discrepancy samplers for Mitsuba 3, and "
                "the study of which one to use and what its accuracy costs in time.")
    sub = p.add_subparsers(dest="command", required=True, metavar="{study,sequences,info}")

    s = sub.add_parser("study", help="run the study (quick default, --full for paper size)",
                       description=__doc__[__doc__.index("How the study"):],
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    s.add_argument("--full", action="store_true",
                   help="the paper's size: 512x512 images, several seeds, curves over 4..1024 spp")
    s.add_argument("--out", help="output directory (default results/study-quick or -full)")
    s.add_argument("--variant", help="a *_mono or *_rgb Mitsuba variant, e.g. llvm_ad_mono: "
                   "the study renders in both colour modes of its backend "
                   "(default: $LOWDISC_VARIANT, else cuda, llvm)")
    s.add_argument("--scenes", help="comma-separated scenes; each part renders those it can "
                   "(default: each part's own)")
    s.add_argument("--samplers", help="comma-separated sampler labels: patterns, curves and "
                   "lights render them all, adaptive and tables those they can run "
                   "(default: each part's own)")
    s.add_argument("--spp", help="comma-separated samples per pixel of every part; adaptive "
                   "takes 8, 16, 32, ... (default: each part's own)")
    s.add_argument("--seeds", type=int, help="number of seeds per render, 1..977 (patterns, "
                   "curves, lights, adaptive; scenes: 2..977)")
    s.add_argument("--size", type=int, help="image width and height of every part, 1..2048")
    s.add_argument("--repeats", type=int, help="timed renders per configuration, 1..1000 "
                   "(patterns, curves, lights, tables)")
    s.add_argument("--parts", help="comma-separated parts to run "
                   "(patterns, curves, lights, adaptive, tables, scenes; default: all "
                   "that the options leave something to run)")
    s.add_argument("--scheduler", help="a running Dask scheduler (tcp://host:8786) to send "
                   "the study's timing groups to (default: $LOWDISC_SCHEDULER, else none: "
                   "jobs run in this process); --out must be a folder every worker sees")
    s.add_argument("--workers", type=int, help="run on a Dask LocalCluster of this many worker "
                   "processes here, 1..256, sharing the cores out (default: none, in-process)")
    s.add_argument("--jit-threads", type=int, help="Dr.Jit threads per rendering process, "
                   "1..1024 (default: every core in-process; cores / workers on a "
                   "LocalCluster; the worker's own on --scheduler)")
    s.add_argument("--quiet", action="store_true", help="no progress bar")
    s.set_defaults(fn=cmd_study)

    q = sub.add_parser("sequences", help="discrepancy table and point plots of every sequence")
    q.add_argument("--n", default="16,64,256",
                   help="comma-separated point counts, each 1..65536 (default 16,64,256)")
    q.add_argument("--plot-n", type=int, default=256,
                   help="points per plot, 1..65536 (default 256)")
    q.add_argument("--seed", type=int, default=0,
                   help="seed of random and jittered (and of the paper's estimator's "
                   "boxes), 0..2^32-1 (default 0); the low-discrepancy sequences are "
                   "listed unrandomised, as in the paper")
    q.add_argument("--out", default="results/sequences",
                   help="output directory (default results/sequences)")
    q.set_defaults(fn=cmd_sequences)

    i = sub.add_parser("info", help="show the Mitsuba variant choice")
    i.add_argument("--variant")
    i.set_defaults(fn=cmd_info)
    return p


# The file-system errors ``main`` reports in one line: no space or quota, a read-only
# file system, a permission refused, an I/O error.
WRITE_ERRNOS = frozenset(getattr(errno, name) for name in
                         ("ENOSPC", "EDQUOT", "EROFS", "EACCES", "EPERM", "EIO")
                         if hasattr(errno, name))


def main(argv=None) -> int:
    try:
        args = build_parser().parse_args(argv)
        return args.fn(args)
    except UsageError as err:
        print(f"lowdisc: error: {err}", file=sys.stderr)
        return 2
    except Exception as err:
        from .images import ImageError
        from .study.distributed import ClusterError
        from .study.store import StoreError
        from .variants import VariantError
        if isinstance(err, (StoreError, ImageError, ClusterError)):   # one line says it
            print(f"lowdisc: error: {err}", file=sys.stderr)
            return 1
        if isinstance(err, OSError) and err.errno in WRITE_ERRNOS:
            # a disk that fills, a folder made read-only under a running study (the jobs
            # finished before are kept: rerun once it is mended); other OSErrors (a Dask
            # connection closed, a bug) keep their traceback
            where = f" {err.filename}" if err.filename else ""
            print(f"lowdisc: error: cannot write or read{where}: {err.strerror or err}",
                  file=sys.stderr)
            return 1
        if not isinstance(err, VariantError):
            raise
        print(f"lowdisc: error: {err}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("lowdisc: interrupted; finished jobs are kept, rerun to resume", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
