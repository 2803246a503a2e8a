"""Samplers on path-traced scenes: error, time, error at equal time, bias (issue 12).

Scenes: ``lowdisc.benchmark_scenes.SCENES`` (Cornell box at depth 8, rough dielectric,
rough conductor, a textured floor under a procedural HDR sky, thin-lens depth of field,
Veach-style glossy plates under small lights, and the Cornell box in a spectral variant).
For each scene, spp and sampler: relative RMSE against a reference made of
``--ref-renders`` independent renders of ``--ref-spp`` each, with the reference's own
noise (the spread of those renders) subtracted from the measured MSE; the render time,
with its ratio to independent's as the median over rounds of the paired ratio (all
samplers of one scene and spp render in rounds in seeded random order,
``lowdisc.timing.interleaved``: one round per seed); the error at equal time
``rel_rmse * sqrt(time ratio)``; and the bias t-statistic of the seed-mean image against
the reference (module doc of ``lowdisc.benchmark_scenes``).

    python experiments/bench_scenes.py [--scenes cornell,...] [--spp 16,64,256]
        [--size 64] [--seeds 4] [--ref-renders 8] [--ref-spp 1024]
        [--samplers sobol,sobol-2d,...] [--variant llvm_ad_rgb] [--out results/bench_scenes]

Writes bench_scenes.json (rows) and bench_scenes.md (tables and the targets' verdict) to
--out; references are cached there as .npz. Prints the tables.
"""

from __future__ import annotations

import argparse
import gc
import json
import math
import platform
from pathlib import Path

import numpy as np

from lowdisc import benchmark_scenes as bs


def cached_reference(out: Path, name, size, spp, renders, max_depth):
    path = out / f"ref-{name}-{size}px-{renders}x{spp}spp-d{max_depth}.npz"
    if path.is_file():
        z = np.load(path)
        ref = bs.Reference(z["mean"], z["var_of_mean"], int(z["renders"]), int(z["spp"]))
        return ref
    ref = bs.reference(name, size, spp, renders, max_depth)
    tmp = path.with_suffix(".tmp.npz")
    np.savez(tmp, mean=ref.mean, var_of_mean=ref.var_of_mean, renders=ref.renders,
             spp=ref.spp)
    tmp.replace(path)
    return ref


def markdown(header, rows) -> list[str]:
    return ["| " + " | ".join(header) + " |", "|---" * len(header) + "|"] + \
        ["| " + " | ".join(map(str, r)) + " |" for r in rows]


def report_lines(rows, where: str) -> list[str]:
    lines = [f"{where}. Cells: relative RMSE (reference noise subtracted) / time over "
             "independent's (paired median over rounds) / relative RMSE at equal time / bias "
             "t-statistic; (n): the spp a sampler rounded to.", ""]
    for scene in dict.fromkeys(r["scene"] for r in rows):
        r0 = next(r for r in rows if r["scene"] == scene)
        lines += [f"### {scene}: {bs.SCENES[scene].about}", "",
                  f"{r0['size']}x{r0['size']}, max_depth {r0['max_depth']}, {r0['seeds']} "
                  f"seeds, {r0.get('variant', '')}; reference: {r0['ref_renders']} independent "
                  f"renders of {r0['ref_spp']} spp.", ""] + \
            markdown(*bs.table(rows, scene)) + [""]
    return lines + ["### Targets (default sampler: sobol)", ""] + markdown(*bs.verdict(rows))


def add_scene_options(ap, scenes, spp: str, seeds: int) -> None:
    """The options every benchmark over ``lowdisc.benchmark_scenes`` takes (this script,
    blue_noise.py): scenes, counts, image size, seeds, the reference's renders and spp,
    path depth and variant; ``checked_scene_options`` reads them back."""
    ap.add_argument("--scenes", default=",".join(scenes))
    ap.add_argument("--spp", default=spp)
    ap.add_argument("--size", type=int, default=64)
    ap.add_argument("--seeds", type=int, default=seeds)
    ap.add_argument("--ref-renders", type=int, default=8)
    ap.add_argument("--ref-spp", type=int, default=1024)
    ap.add_argument("--max-depth", type=int, default=8)
    ap.add_argument("--variant", default=None, help="backend, e.g. llvm_ad_rgb (the colour "
                    "is each scene's)")


def checked_scene_options(ap, args):
    """(scenes, spps) from ``add_scene_options``' options; a bad value ends the script
    through ``ap.error`` with a line naming the option."""
    scenes = [s for s in args.scenes.split(",") if s]
    for s in scenes:
        if s not in bs.SCENES:
            ap.error(f"--scenes: unknown {s!r}; choose from {', '.join(bs.SCENES)}")
    try:
        spps = [int(s) for s in args.spp.split(",")]
    except ValueError:
        ap.error(f"--spp: {args.spp!r} is not a comma-separated list of integers")
    if not scenes or any(n < 1 for n in spps):
        ap.error("--scenes and --spp need at least one value; counts are at least 1")
    if args.seeds < 2 or args.ref_renders < 2:
        ap.error("--seeds and --ref-renders must be at least 2 (their spread is measured)")
    return scenes, spps


def scenes_with_references(args, scenes, out: Path):
    """(scene, variant, reference) for each of ``scenes``, grouped by colour mode so that
    the variant (``--variant`` in the scene's colour) changes once per mode; references
    cached in ``out``."""
    from lowdisc import variants
    for scene in sorted(scenes, key=lambda s: bs.SCENES[s].colour != "rgb"):
        variant = variants.set_variant(variants.in_colour(args.variant, bs.SCENES[scene].colour))
        ref = cached_reference(out, scene, args.size, args.ref_spp, args.ref_renders,
                               args.max_depth)
        print(f"{scene} ({variant}): reference {ref.renders} x {ref.spp} spp", flush=True)
        yield scene, variant, ref


def relabelled(ap, rows, rename: str | None) -> list[dict]:
    """``rows`` with their sampler labels renamed by ``rename`` ("old=new,..."; all at
    once, so sobol=sobol-2d,sobol-4d=sobol swaps); then every label is checked against
    what it means now (``bs.SAMPLERS``): a row that records other properties, or none
    (rows written before they were recorded, under an older store protocol), is said on
    stderr, since a default such as sobol's layout may have changed since."""
    import sys
    from lowdisc.study.store import STORE_PROTOCOL
    mapping = {}
    for item in (rename.split(",") if rename else []):
        old, sep, new = item.partition("=")
        if not sep or not old or not new:
            ap.error(f"--rename: expected OLD=NEW pairs separated by commas, got {item!r}")
        if old in mapping:
            ap.error(f"--rename: {old!r} renamed twice")
        if new not in bs.SAMPLERS:
            ap.error(f"--rename: unknown sampler {new!r}; choose from {', '.join(bs.SAMPLERS)}")
        mapping[old] = new
    unused = sorted(set(mapping) - {r["sampler"] for r in rows})
    if unused:
        ap.error(f"--rename: no row is labelled {', '.join(map(repr, unused))}")
    out = [{**r, "sampler": mapping.get(r["sampler"], r["sampler"])} for r in rows]
    unrecorded = sorted({r["sampler"] for r in out if "sampler_props" not in r})
    if unrecorded:
        print(f"note: the rows of {', '.join(unrecorded)} do not record their sampler's "
              "properties (rows written before 2026-12-22 do not): their labels are taken "
              f"as they mean now (store protocol {STORE_PROTOCOL}); relabel with --rename "
              "if a default changed since (sobol's layout became 4d in protocol 3)",
              file=sys.stderr)
    changed, gone, protocols = {}, set(), set()
    for r in out:
        if "sampler_props" not in r:
            continue
        protocols.add(r.get("store_protocol"))
        now = bs.SAMPLERS.get(r["sampler"])
        if now is None:
            gone.add(r["sampler"])
            continue
        then = bs.sampler_meaning(r["sampler_type"], r["sampler_props"])
        if (r["sampler_type"], then) != (now[0], bs.sampler_meaning(*now)):
            changed[r["sampler"]] = (r["sampler_type"], r["sampler_props"])
    for label, (kind, props) in sorted(changed.items()):
        now = bs.SAMPLERS[label]
        print(f"note: rows labelled {label!r} were rendered with {kind} {props}, which the "
              f"label does not name now ({now[0]} {bs.sampler_meaning(*now)})",
              file=sys.stderr)
    if gone:
        print(f"note: no sampler is labelled {', '.join(sorted(gone))} now; their rows are "
              "reported under the label they recorded", file=sys.stderr)
    older = sorted(p for p in protocols if p != STORE_PROTOCOL)
    if older:
        print(f"note: rows written under store protocol {', '.join(map(str, older))} (now "
              f"{STORE_PROTOCOL}): a rerun of the code today may render them differently",
              file=sys.stderr)
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    add_scene_options(ap, scenes=bs.SCENES, spp="16,64,256", seeds=4)
    # sobol-4d is left out by default: it is sobol's default layout, the same images
    ap.add_argument("--samplers", default=",".join(s for s in bs.SAMPLERS if s != "sobol-4d"))
    ap.add_argument("--out", default="results/bench_scenes")
    ap.add_argument("--from-json", nargs="+", default=None, metavar="JSON",
                    help="write the tables from the rows of these bench_scenes.json files "
                         "(e.g. a run cut short) instead of rendering")
    ap.add_argument("--rename", default=None, metavar="OLD=NEW,...",
                    help="with --from-json: relabel samplers of the rows (e.g. rows written "
                         "when sobol's default layout was 2d: sobol=sobol-2d,sobol-4d=sobol)")
    args = ap.parse_args(argv)
    if args.rename and not args.from_json:
        ap.error("--rename relabels the rows of --from-json; give --from-json too")
    if args.from_json:
        rows = [r for p in args.from_json for r in json.loads(Path(p).read_text())["rows"]]
        rows = relabelled(ap, rows, args.rename)
        lines = report_lines(rows, "rows of " + ", ".join(args.from_json))
        out = Path(args.out)
        out.mkdir(parents=True, exist_ok=True)
        (out / "bench_scenes.md").write_text("\n".join(lines) + "\n")
        print("\n".join(lines))
        return
    scenes, spps = checked_scene_options(ap, args)
    samplers = ["independent"] + [s for s in args.samplers.split(",") if s != "independent"]
    for s in samplers:
        if s not in bs.SAMPLERS:
            ap.error(f"--samplers: unknown {s!r}; choose from {', '.join(bs.SAMPLERS)}")

    import mitsuba as mi
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    rows = []
    for scene, variant, ref in scenes_with_references(args, scenes, out):
        for n in spps:
            group = bs.compare(scene, args.size, n, samplers, args.seeds, ref, args.max_depth)
            for r in group:
                r["variant"] = variant
                print(f"  {n:>4} {r['sampler']:<12} {r['spp_rendered']:>4} spp  rel RMSE "
                      f"{r['rel_rmse']:.4f} (raw {r['rel_rmse_raw']:.4f})  x{r['time_ratio']:.3f}"
                      f"  eq-time {r['eq_time_rel_rmse']:.4f}  bias {100 * r['bias_rel']:+.2f}%"
                      f" t={r['bias_t']:+.1f}", flush=True)
            rows.extend(group)
            gc.collect()
            # partial results survive a cut-short run
            (out / "bench_scenes.json").write_text(json.dumps({"rows": rows}, indent=1))
    machine = f"{platform.node()} ({platform.machine()}, " \
              f"{__import__('os').cpu_count()} CPUs), mitsuba {mi.__version__}"
    (out / "bench_scenes.json").write_text(json.dumps({"machine": machine, "args": vars(args),
                                                       "rows": rows}, indent=1))
    lines = report_lines(rows, f"Machine: {machine}")
    (out / "bench_scenes.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    print(f"wrote {out / 'bench_scenes.md'}")


if __name__ == "__main__":
    main()
