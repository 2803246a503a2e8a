"""Tent-transformed (baker's) lattices on the zone plate (issue 13, part 1): RMSE against
the exact pixel averages, the fitted convergence slope and render time of Sobol (Owen),
the shifted lattice and the baker's lattice under each generator criterion, side by side
in one run.

    python experiments/baker_lattice.py [--size 512] [--spp 16,64,256,1024] [--seeds 5]
        [--repeats 5] [--variant llvm_ad_mono] [--out results/baker_lattice]

For each spp, every configuration's scene is loaded and warmed up (seed 1000), then
rendered in max(seeds, repeats) rounds, each round in a seeded random order
(``lowdisc.timing.interleaved``: load on the shared machine falls on all alike); the
images of rounds 0..seeds-1 (render seed = round) are scored against
``lowdisc.references.zoneplate``. Reported per configuration and spp: the mean RMSE over
seeds (and its standard deviation), the median render time and its ratio to Sobol's in
the same round (paired), the slope of log RMSE against log spp and against log time
(least squares over every spp), and the RMSE interpolated (power law in time) at the time
Sobol takes at the largest spp: the error at equal time.

Also, with ``--tent-nets``: the tent map on Owen-scrambled and digitally shifted Sobol
points, measured on the host (numpy) on a sample of pixels, to see whether it helps nets.

Writes baker_lattice.json and .md to --out (tent_on_nets.json and .md with
--skip-renders) and prints the table.
"""

from __future__ import annotations

import argparse
import functools
import json
import sys
from pathlib import Path

import numpy as np

CONFIGS = (
    ("sobol (owen)", "sobol", {"scramble": "owen"}),
    ("lattice (shift)", "lattice", {"scramble": "shift"}),
    ("lattice (baker, korobov2)", "lattice", {"scramble": "baker"}),
    ("lattice (baker, mindist)", "lattice", {"scramble": "baker", "criterion": "mindist"}),
    ("lattice (baker, discrepancy)", "lattice", {"scramble": "baker",
                                                 "criterion": "discrepancy"}),
)


def measure(size: int, spps, seeds: int, repeats: int, configs=CONFIGS) -> list[dict]:
    import gc

    from lowdisc import patterns, sequences, timing
    from lowdisc.metrics import image_error
    from lowdisc.study.scored_renders import render_scene
    from lowdisc.images import as_array

    pattern = patterns.get("zoneplate")
    reference = pattern.reference(size, size)
    rows = []
    for spp in spps:
        print(f"baker_lattice: rendering {spp} spp", file=sys.stderr, flush=True)
        usable = [c for c in configs if _usable(c, spp, sequences)]
        scenes = [pattern.load(t, spp, size, props) for _, t, props in usable]
        rounds = timing.interleaved([functools.partial(render_scene, sc) for sc in scenes],
                                    max(seeds, repeats), warmup_seed=1000,
                                    keep_values=True)
        base = 0  # sobol (owen), the first configuration
        for k, (label, kind, props) in enumerate(usable):
            errors = [image_error.rmse(as_array(img).astype(np.float64), reference)
                      for img in rounds.values[k][:seeds]]
            rows.append({"config": label, "type": kind, "props": props, "spp": int(spp),
                         "rendered": int(scenes[k].sensors()[0].sampler().sample_count()),
                         "rmse": float(np.mean(errors)),
                         "rmse_sd": float(np.std(errors, ddof=1)) if seeds > 1 else None,
                         "time_s": rounds.series[k].median,
                         "time_ratio": rounds.paired_ratio(k, base),
                         "seeds": seeds, "repeats": max(seeds, repeats)})
        del scenes, rounds
        gc.collect()
    return rows


def _usable(config, spp, sequences):
    """Whether the configuration's generator search covers this N (discrepancy: N <= 1024)."""
    _, kind, props = config
    if kind != "lattice":
        return True
    record = sequences.record(kind)
    try:
        params = record.params_for(props["scramble"], {k: v for k, v in props.items()
                                                       if k != "scramble"})
        record.impl.check_count(int(spp), **params)
    except ValueError:
        return False
    return True


def summarise(rows) -> list[dict]:
    """Per configuration: slope vs spp and vs time, and the RMSE at Sobol's largest-spp time."""
    labels = list(dict.fromkeys(r["config"] for r in rows))
    top = max(r["spp"] for r in rows)
    t_equal = next(r["time_s"] for r in rows if r["config"] == labels[0] and r["spp"] == top)
    out = []
    for label in labels:
        rs = sorted((r for r in rows if r["config"] == label), key=lambda r: r["spp"])
        n = np.array([r["spp"] for r in rs], float)
        t = np.array([r["time_s"] for r in rs], float)
        e = np.array([r["rmse"] for r in rs], float)
        entry = {"config": label, "spp": n.astype(int).tolist()}
        if len(rs) > 1:
            entry["slope_spp"] = float(np.polyfit(np.log(n), np.log(e), 1)[0])
            a, b = np.polyfit(np.log(t), np.log(e), 1)
            entry["slope_time"] = float(a)
            entry["rmse_at_equal_time"] = float(np.exp(b + a * np.log(t_equal)))
        out.append(entry)
    return out, t_equal


def markdown(rows, summary, t_equal, size, seeds) -> str:
    spps = sorted({r["spp"] for r in rows})
    lines = [f"Zone plate {size}x{size}, {seeds} seeds; RMSE against the exact pixel averages "
             "(mean over seeds); time: median render, x = paired ratio to sobol (owen).", "",
             "| sampler | " + " | ".join(f"{n} spp: RMSE (time x)" for n in spps) +
             " | slope vs spp | slope vs time | RMSE at equal time |",
             "|---" * (len(spps) + 4) + "|"]
    for s in summary:
        cells = []
        for n in spps:
            r = next((r for r in rows if r["config"] == s["config"] and r["spp"] == n), None)
            cells.append("-" if r is None else f"{r['rmse']:.3g} ({r['time_ratio']:.2f}x)")
        slope = f"{s['slope_spp']:.2f}" if "slope_spp" in s else "-"
        tslope = f"{s['slope_time']:.2f}" if "slope_time" in s else "-"
        eq = f"{s['rmse_at_equal_time']:.3g}" if "rmse_at_equal_time" in s else "-"
        lines.append(f"| {s['config']} | " + " | ".join(cells) + f" | {slope} | {tslope} | {eq} |")
    lines += ["", f"Equal time: each configuration's RMSE interpolated (power law in time) at "
              f"{t_equal:.3f} s, sobol (owen)'s median time at {max(spps)} spp."]
    return "\n".join(lines)


# --- the tent on digital nets (host side) -------------------------------------------------

def tent_on_nets(size: int, spps, seeds: int, pixels: int = 4096) -> list[dict]:
    """RMSE over a sample of ``pixels`` zone-plate pixels of Sobol's per-pixel samples
    (owen, xor) with and without the tent map, and of the lattice's (shift, baker), from
    the families' per-pixel words in numpy: the samples a sampler would draw, without a
    tent option on the sampler."""
    from lowdisc import patterns, sequences
    from lowdisc.sequences import arrays, hashing, lattice

    pattern = patterns.get("zoneplate")
    reference = pattern.reference(size, size)
    rng = np.random.default_rng(7)
    chosen = rng.choice(size * size, pixels, replace=False)
    px, py = chosen % size, chosen // size
    cases = (("sobol owen", "sobol", "owen", False), ("sobol owen + tent", "sobol", "owen", True),
             ("sobol xor", "sobol", "xor", False), ("sobol xor + tent", "sobol", "xor", True),
             ("lattice shift", "lattice", "shift", False),
             ("lattice baker", "lattice", "baker", False))
    out = []
    for label, kind, scramble, tent in cases:
        print(f"baker_lattice: host samples of {label}", file=sys.stderr, flush=True)
        impl = sequences.family(kind)
        params = sequences.record(kind).params_for(scramble, {})
        for spp in spps:
            errors = []
            for seed in range(seeds):
                j = np.tile(np.arange(spp, dtype=np.uint32), pixels)
                pixel = np.repeat(chosen.astype(np.uint32), spp)
                key = hashing.hash_words(np.uint32(seed), np.uint32(12345), pixel)
                w0, w1 = impl.pixel_words(j, 0, spp, scramble, key, pixel=pixel,
                                          pixels=size * size, **params)
                if tent:
                    w0, w1 = lattice.tent_words(w0), lattice.tent_words(w1)
                x = arrays.to_float64(w0).reshape(pixels, spp) + px[:, None]
                y = arrays.to_float64(w1).reshape(pixels, spp) + py[:, None]
                est = np.asarray(pattern.image(x, y, size, size)).mean(axis=1)
                errors.append(np.sqrt(np.mean((est - reference[py, px]) ** 2)))
            out.append({"case": label, "spp": int(spp), "rmse": float(np.mean(errors))})
    return out


def tent_markdown(rows) -> str:
    spps = sorted({r["spp"] for r in rows})
    lines = ["| samples (host, numpy) | " + " | ".join(f"{n} spp" for n in spps) +
             " | slope vs spp |", "|---" * (len(spps) + 2) + "|"]
    for case in dict.fromkeys(r["case"] for r in rows):
        rs = sorted((r for r in rows if r["case"] == case), key=lambda r: r["spp"])
        slope = np.polyfit(np.log([r["spp"] for r in rs]), np.log([r["rmse"] for r in rs]), 1)[0]
        lines.append(f"| {case} | " + " | ".join(f"{r['rmse']:.3g}" for r in rs) +
                     f" | {slope:.2f} |")
    return "\n".join(lines)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--size", type=int, default=512)
    parser.add_argument("--spp", default="16,64,256,1024")
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--variant", default="llvm_ad_mono")
    parser.add_argument("--tent-nets", action="store_true",
                        help="also measure the tent map on Sobol's nets (host side)")
    parser.add_argument("--net-pixels", type=int, default=4096,
                        help="pixels sampled by --tent-nets (default 4096)")
    parser.add_argument("--skip-renders", action="store_true",
                        help="only the --tent-nets measurement (no Mitsuba renders)")
    parser.add_argument("--out", default="results/baker_lattice")
    args = parser.parse_args(argv)
    spps = [int(s) for s in args.spp.split(",")]
    if args.seeds < 1 or args.repeats < 1 or args.net_pixels < 1 or \
            len(set(spps)) != len(spps) or min(spps) < 1:
        parser.error("--seeds, --repeats and --net-pixels must be >= 1, --spp distinct "
                     "positive integers")
    if args.skip_renders and not args.tent_nets:
        parser.error("--skip-renders leaves nothing to do without --tent-nets")

    import lowdisc
    from lowdisc import variants
    variant = variants.set_variant(args.variant, "mono")
    lowdisc.register()
    text, result = f"variant {variant}", {"variant": variant, "size": args.size}
    if not args.skip_renders:
        rows = measure(args.size, spps, args.seeds, args.repeats)
        summary, t_equal = summarise(rows)
        text += "\n\n" + markdown(rows, summary, t_equal, args.size, args.seeds)
        result.update(rows=rows, summary=summary, equal_time_s=t_equal)
    if args.tent_nets:
        nets = tent_on_nets(args.size, spps, args.seeds, args.net_pixels)
        result["tent_on_nets"] = nets
        text += (f"\n\nThe tent map on nets (first pair, {args.net_pixels} random pixels, "
                 f"{args.seeds} seeds):\n\n") + tent_markdown(nets)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    name = "tent_on_nets" if args.skip_renders else "baker_lattice"
    (out / f"{name}.json").write_text(json.dumps(result, indent=1))
    (out / f"{name}.md").write_text(text + "\n")
    print(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
