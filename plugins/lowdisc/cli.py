"""The ``lowdisc`` command.

    lowdisc study [--full] [options]   the study (quick built-in default; --full: paper size)
    lowdisc sequences [options]        discrepancy table of every sequence, and point plots
    lowdisc info                       the Mitsuba variant that would be used, and why

Bad input exits with status 2 and a one-line reason; nothing already written is lost.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path


class UsageError(Exception):
    """A bad command-line value; reported in one line, exit status 2."""


def _int_list(text: str, name: str) -> tuple[int, ...]:
    try:
        values = tuple(int(v) for v in text.replace(",", " ").split())
    except ValueError:
        raise UsageError(f"--{name} takes integers separated by commas, got {text!r}") from None
    if not values:
        raise UsageError(f"--{name} needs at least one value")
    return values


def _str_list(text: str) -> tuple[str, ...]:
    return tuple(v for v in text.replace(",", " ").split() if v)


# -- lowdisc sequences ----------------------------------------------------------------

def cmd_sequences(args) -> int:
    from . import sequences
    from .metrics import discrepancy
    counts = _int_list(args.n, "n")
    if min(counts) < 1:
        raise UsageError("--n values must be positive")
    out = Path(args.out)
    _check_writable(out)
    rows = []
    header = f"{'sequence':<11} {'N':>5} {'exact D*':>10} {'L2-star':>10} {'paper est.':>10}"
    print(header)
    print("-" * len(header))
    for name in sequences.NAMES:
        for n in counts:
            pts = sequences.points(name, n, 2, seed=args.seed)
            row = {"sequence": name, "n": n,
                   "star_discrepancy": discrepancy.star_discrepancy(pts),
                   "l2_star_discrepancy": discrepancy.l2_star_discrepancy(pts),
                   "paper_discrepancy": discrepancy.paper_discrepancy(pts, seed=args.seed)}
            rows.append(row)
            print(f"{name:<11} {n:>5} {row['star_discrepancy']:>10.5f} "
                  f"{row['l2_star_discrepancy']:>10.5f} {row['paper_discrepancy']:>10.5f}")
    import csv
    with open(out / "sequences.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    plot = _plot_sequences(out / "sequences.png", args.plot_n, args.seed)
    print(f"\nwrote {out / 'sequences.csv'} and {plot}")
    return 0


def _plot_sequences(path: Path, n: int, seed: int) -> Path:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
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


# -- lowdisc study --------------------------------------------------------------------

def cmd_study(args) -> int:
    from .study import run_study
    from .study.specs import BY_LABEL, StudyConfig
    from .mitsuba.scenes import scene_path
    config = StudyConfig.full() if args.full else StudyConfig.quick()
    if args.samplers:
        labels = _str_list(args.samplers)
        unknown = [s for s in labels if s not in BY_LABEL]
        if unknown:
            raise UsageError(f"unknown sampler {unknown[0]!r}; choose from "
                             f"{', '.join(BY_LABEL)}")
        config.samplers = labels
        # every part keeps only the samplers asked for
        for attr in ("curve_samplers", "light_samplers", "fig12_samplers",
                     "adaptive_samplers", "table_samplers"):
            setattr(config, attr, tuple(s for s in getattr(config, attr) if s in labels))
    if args.scenes:
        scenes = _str_list(args.scenes)
        for s in scenes:
            try:
                scene_path(s)
            except FileNotFoundError as err:
                raise UsageError(str(err)) from None
        from .study.lights import LIGHT_SCENES
        known = ("zoneplate", "diagonal_grid") + tuple(LIGHT_SCENES)
        other = [s for s in scenes if s not in known]
        if other:
            raise UsageError(f"scene {other[0]!r} is not part of the study; its scenes are "
                             f"{', '.join(known)}")
        config.patterns = tuple(s for s in scenes if s in ("zoneplate", "diagonal_grid"))
        config.light_scenes = tuple(s for s in scenes if s in LIGHT_SCENES)
        config.adaptive_scenes = tuple(s for s in config.adaptive_scenes if s in scenes)
    if args.spp:
        spp = _int_list(args.spp, "spp")
        if min(spp) <= 0:
            raise UsageError(f"--spp values must be positive, got {min(spp)}")
        config.spp = spp
    if args.seeds is not None:
        if args.seeds < 1:
            raise UsageError(f"--seeds must be at least 1, got {args.seeds}")
        config.seeds = tuple(range(args.seeds))
    if args.size is not None:
        if args.size < 1:
            raise UsageError(f"--size must be positive, got {args.size}")
        config.size = args.size
    if args.repeats is not None:
        if args.repeats < 1:
            raise UsageError(f"--repeats must be at least 1, got {args.repeats}")
        config.repeats = args.repeats
    if args.parts:
        parts = _str_list(args.parts)
        known = StudyConfig.quick().parts
        bad = [p for p in parts if p not in known]
        if bad:
            raise UsageError(f"unknown part {bad[0]!r}; choose from {', '.join(known)}")
        config.parts = parts
    out = Path(args.out or f"results/study-{config.name}")
    _check_variant(args.variant)
    _check_writable(out)
    summary = run_study(config, out, variant=args.variant, progress=not args.quiet)
    print(f"lowdisc study ({config.name}): {summary['ran']} jobs run, {summary['skipped']} "
          f"kept from before, {summary['rows']} rows; report: {out / 'report.md'}")
    return 0


def _check_writable(out: Path) -> None:
    from .study.store import ResultStore
    try:
        ResultStore(out).check_writable()
    except OSError as err:
        raise UsageError(str(err)) from None


def _check_variant(name: str | None) -> None:
    """The variant asked for (--variant, else $LOWDISC_VARIANT) must exist and run here,
    and the study needs a JIT one."""
    import os
    from . import variants
    name = name or os.environ.get(variants.ENV_VAR) or None
    if not name:
        return
    try:
        variants.check_variant(name)
    except variants.VariantError as err:
        raise UsageError(str(err)) from None
    if name.startswith("scalar"):
        raise UsageError(f"the study needs a JIT variant (llvm_ad_* or cuda_ad_*), not "
                         f"{name}; scalar variants are for single renders and tests")


# -- lowdisc info ---------------------------------------------------------------------

def cmd_info(args) -> int:
    import mitsuba as mi
    from . import variants
    version = variants.llvm_version()
    print(f"mitsuba {mi.__version__}, libLLVM "
          f"{'.'.join(map(str, version)) if version else 'not loaded'}, "
          f"CUDA {'yes' if variants.cuda_works() else 'no'}")
    for colour in ("mono", "rgb"):
        try:
            print(f"{colour:>4}: {variants.in_colour(args.variant, colour)}")
        except variants.VariantError as err:
            print(f"{colour:>4}: unavailable: {err}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="lowdisc", description=__doc__.split("\n\n")[0])
    sub = p.add_subparsers(dest="command", required=True)

    s = sub.add_parser("study", help="run the study (quick default, --full for paper size)")
    s.add_argument("--full", action="store_true",
                   help="the paper's size: 512x512, several seeds, spp 4..1024 curves")
    s.add_argument("--out", help="output directory (default results/study-quick or -full)")
    s.add_argument("--variant", help="Mitsuba variant backend, e.g. llvm_ad_mono "
                   "(default: $LOWDISC_VARIANT, else cuda, llvm, scalar)")
    s.add_argument("--scenes", help="comma-separated scenes (default: all)")
    s.add_argument("--samplers", help="comma-separated sampler labels (default: all)")
    s.add_argument("--spp", help="comma-separated samples per pixel for the tables")
    s.add_argument("--seeds", type=int, help="number of seeds per render")
    s.add_argument("--size", type=int, help="image width and height in pixels")
    s.add_argument("--repeats", type=int, help="timed renders per configuration")
    s.add_argument("--parts", help="comma-separated parts to run "
                   "(patterns, curves, lights, adaptive, tables)")
    s.add_argument("--quiet", action="store_true", help="no progress bar")
    s.set_defaults(fn=cmd_study)

    q = sub.add_parser("sequences", help="discrepancy table and point plots of every sequence")
    q.add_argument("--n", default="16,64,256", help="point counts (default 16,64,256)")
    q.add_argument("--plot-n", type=int, default=256, help="points per plot (default 256)")
    q.add_argument("--seed", type=int, default=0, help="seed of random and jittered")
    q.add_argument("--out", default="results/sequences", help="output directory")
    q.set_defaults(fn=cmd_sequences)

    i = sub.add_parser("info", help="show the Mitsuba variant choice")
    i.add_argument("--variant")
    i.set_defaults(fn=cmd_info)
    return p


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.fn(args)
    except UsageError as err:
        print(f"lowdisc: error: {err}", file=sys.stderr)
        return 2
    except Exception as err:
        from .images import ImageError
        from .study.store import StoreError
        from .variants import VariantError
        if isinstance(err, (StoreError, ImageError)):   # a damaged file, named in one line
            print(f"lowdisc: error: {err}", file=sys.stderr)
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
