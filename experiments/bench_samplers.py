"""Render time of every sampler, side by side in one run (issue 3's benchmark).

Scenes: Mitsuba's Cornell box (``mi.cornell_box()``, 256x256, path tracer) and the zone
plate (512x512, one bounce, mono). For each scene, spp and sampler: one warm-up render
(traces the Python plugin and compiles the kernel, or loads it from Dr.Jit's cache), then
``--repeats`` timed renders with different seeds, in rounds over the samplers, each in a
seeded random order, so that machine load falls on all alike (``lowdisc.timing``, the
study's timer: to the end of the kernel). Reported: the median wall time; its ratio to
``independent`` at the same spp, as the median over rounds of the ratio of the two times
in the same round (paired, so that a slow phase of a shared machine, which lasts longer
than a round, cancels; the ratio of the medians is in the JSON too); the warm-up time;
and how many kernels were compiled afresh during the timed renders (0 means a seed change
reuses the kernel).

    python experiments/bench_samplers.py [--repeats 7] [--spp 64,256] [--variant llvm_ad_rgb]
        [--samplers independent,sobol,halton-none,...] [--out results/bench_samplers]

Writes bench_samplers.json and .md (the table) to --out; prints the table.
"""

from __future__ import annotations

import argparse
import json
import platform
from pathlib import Path

from lowdisc import sequences

LOWDISC = sequences.SAMPLER_NAMES   # every registered sampler family
BUILTIN = ("independent", "stratified", "multijitter", "ldsampler")


def interleaved_timings(scenes, repeats):
    """Warm every scene up (seed 1000), then time them in ``repeats`` rounds, each round in
    a new seeded random order (``lowdisc.timing.interleaved``: load on a shared machine
    then falls on every configuration alike, and no configuration always follows the same
    one), counting the kernels compiled afresh in each timed render. Returns the
    ``Rounds`` and, per scene, the fresh kernels of its timed renders."""
    import functools
    import drjit as dr
    from lowdisc import timing
    from lowdisc.study.scored_renders import render_scene

    def counting(run):
        # The timed render's value is replaced by the count of kernels it compiled
        # afresh: the bench keeps that, not the image. (The history is read outside the
        # timer.)
        dr.kernel_history()  # clear
        _, seconds = timing.time_kernel(run)
        history = dr.kernel_history([dr.KernelType.JIT])
        return sum(1 for h in history if not h["cache_hit"]), seconds

    with dr.scoped_set_flag(dr.JitFlag.KernelHistory, True):
        rounds = timing.interleaved([functools.partial(render_scene, sc) for sc in scenes],
                                    repeats, warmup_seed=1000, timer=counting,
                                    keep_values=True)
    return rounds, [sum(v) for v in rounds.values]


def cornell(sampler: dict, spp: int):
    import mitsuba as mi
    d = mi.cornell_box()
    d["sensor"]["sampler"] = {**sampler, "sample_count": spp}
    return mi.load_dict(d)


def zoneplate(sampler: dict, spp: int):
    from lowdisc.mitsuba_plugins.scenes import load_scene
    props = {k: v for k, v in sampler.items() if k != "type"}
    return load_scene("zoneplate", sampler=sampler["type"], spp=spp, sampler_props=props,
                      width=512, height=512)


def config_label(config: dict) -> str:
    return config["type"] + (f"-{config['scramble']}" if "scramble" in config else "") \
        + (f"-{config['layout']}" if "layout" in config else "")


# Selectable with --samplers only: Halton with exact per-digit Owen scrambling, its default
# before "affine"; Sobol in its 2d layout (the default is 4d, issue 12's time target) and
# sobol-4d, the default named explicitly (the same sampler as sobol).
EXTRA = ({"type": "halton", "scramble": "owen"}, {"type": "sobol", "layout": "2d"},
         {"type": "sobol", "layout": "4d"})


SCENES = {"cornell_box": ("rgb", cornell), "zoneplate": ("mono", zoneplate)}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--spp", default="64,256")
    ap.add_argument("--variant", default=None, help="backend, e.g. llvm_ad_rgb (colour is "
                    "chosen per scene)")
    ap.add_argument("--scenes", default="cornell_box,zoneplate")
    ap.add_argument("--samplers", default=None, help="comma-separated subset of the labels "
                    "(e.g. independent,halton,halton-none; also halton-owen and sobol-2d, "
                    "not run by default); independent is always included")
    ap.add_argument("--out", default="results/bench_samplers")
    args = ap.parse_args(argv)

    from lowdisc import variants
    import mitsuba as mi
    spps = [int(s) for s in args.spp.split(",")]
    configs = [{"type": t} for t in BUILTIN] + [{"type": t} for t in LOWDISC] + \
        [{"type": t, "scramble": "none"} for t in LOWDISC]
    if args.samplers:
        known = {config_label(c): c for c in configs + list(EXTRA)}
        wanted = ["independent"] + [s for s in args.samplers.split(",") if s != "independent"]
        unknown = [s for s in wanted if s not in known]
        if unknown:
            ap.error(f"--samplers: unknown {', '.join(unknown)}; choose from "
                     f"{', '.join(known)}")
        configs = [known[s] for s in wanted]
    rows = []
    for scene_name in args.scenes.split(","):
        colour, make = SCENES[scene_name]
        variant = variants.set_variant(variants.in_colour(args.variant, colour))
        for spp in spps:
            labels = [config_label(c) for c in configs]
            scenes = [make(c, spp) for c in configs]
            rounds, fresh_kernels = interleaved_timings(scenes, args.repeats)
            base = labels.index("independent")
            for k, (label, scene, fresh) in enumerate(zip(labels, scenes, fresh_kernels)):
                median, warm = rounds.series[k].median, rounds.series[k].warmup_s
                ratio = rounds.paired_ratio(k, base)
                rendered = scene.sensors()[0].sampler().sample_count()
                rows.append({"scene": scene_name, "variant": variant, "spp": spp,
                             "spp_rendered": rendered, "sampler": label,
                             "median_s": median, "warmup_s": warm,
                             "ratio_to_independent": ratio,
                             "ratio_of_medians": rounds.ratio_of_medians(k, base),
                             "fresh_kernels_in_timed_renders": fresh,
                             "repeats": args.repeats})
                print(f"{scene_name:<12} {spp:>4} {label:<16} {rendered:>4} spp  "
                      f"{median:7.3f} s  x{ratio:.3f}  warm-up {warm:6.2f} s  "
                      f"fresh kernels {fresh}", flush=True)
            del scenes, rounds
    machine = f"{platform.node()} ({platform.processor() or platform.machine()}, " \
              f"{__import__('os').cpu_count()} CPUs), mitsuba {mi.__version__}"
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "bench_samplers.json").write_text(json.dumps({"machine": machine, "rows": rows},
                                                        indent=1))
    lines = [f"Machine: {machine}; median of {args.repeats} renders after a warm-up; x "
             "independent: median over rounds of the time over independent's in that round.",
             "",
             "| scene | variant | spp | sampler | rendered spp | median s | x independent "
             "| warm-up s | fresh kernels |", "|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['scene']} | {r['variant']} | {r['spp']} | {r['sampler']} | "
                     f"{r['spp_rendered']} | {r['median_s']:.3f} | "
                     f"{r['ratio_to_independent']:.3f} | {r['warmup_s']:.2f} | "
                     f"{r['fresh_kernels_in_timed_renders']} |")
    (out / "bench_samplers.md").write_text("\n".join(lines) + "\n")
    print(f"wrote {out / 'bench_samplers.md'}")


if __name__ == "__main__":
    main()
