"""Projected-solid-angle against solid-angle light sampling, side by side (issue 13).

Renders, in one run, with lowdisc_direct and the Owen-scrambled Sobol sampler (each
strategy with its default MIS heuristic: power for solid angle, max for PSA; PSA also
with the power heuristic):
the plane under the large triangle (exact reference, Lambert's formula) at 16, 64 and
256 spp, and the study's Cornell boxes (cornell_box: a rectangle light,
cornell_triangle: a triangle light; references as the study makes them: independent,
area sampling, REFERENCE_SPP, light hidden) at 64 and 256 spp, each with
light_sampling = solid_angle and projected_solid_angle, over several seeds; time is the
median of the timed renders (lowdisc.timing, through the study's render_and_score).
Also, on the plane, the light technique alone (bsdf_samples=0), where PSA sampling is
the zero-variance estimator of a diffuse receiver.

Writes results/psa_lights/rows.json and table.md: relative RMSE (RMSE / RMS of the
reference), time ratio PSA / SA, and the equal-time error ratio
(RMSE_psa * sqrt(time ratio)) / RMSE_sa; and the same from the seed noise (per-pixel
standard deviation across the seeds, RMS over pixels, relative to the reference's RMS):
an unbiased estimator's own error, which the Cornell boxes' rendered references (their
own noise is about what both strategies reach at 256 spp) cannot show.

    PYTHONPATH=plugins .venv/bin/python experiments/psa_lights.py [--size 64] [--seeds 4]
"""

from __future__ import annotations

import argparse
import gc
import json
import time
from pathlib import Path

import numpy as np

STRATEGIES = ("solid_angle", "projected_solid_angle")
CONFIGS = (("solid_angle", None), ("projected_solid_angle", None),
           ("projected_solid_angle", "power"))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--size", type=int, default=64)
    ap.add_argument("--seeds", type=int, default=4)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--out", default="results/psa_lights")
    args = ap.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    from lowdisc import variants
    from lowdisc.mitsuba_plugins import register
    from lowdisc.study import part_lights
    from lowdisc.study.specs import spec
    from lowdisc.images import read_exr
    from lowdisc.mitsuba_plugins.integrators import DEFAULT_MIS
    rows = []
    plan = [("plane_large_triangle", "mono", (16, 64, 256)),
            ("cornell_box", "rgb", (64, 256)), ("cornell_triangle", "rgb", (64, 256))]
    for scene, colour, spps in plan:
        variant = variants.set_variant(f"llvm_ad_{colour}")
        register()
        for spp in spps:
            # solid angle with its default heuristic (power), PSA with its default (max)
            # and with power (the heuristic it had before), side by side
            for strategy, mis in CONFIGS:
                rs = part_lights.render_job(scene, spec("sobol"), spp, strategy,
                                            seeds=tuple(range(1, args.seeds + 1)),
                                            repeats=args.repeats, size=args.size,
                                            variant=str(variant), out_dir=out, mis=mis)
                images = [read_exr(out / r["image"]) for r in rs]
                rows.append(summarise(rs, scene, spp, strategy, "MIS (1 light + 1 BSDF)",
                                      mis or DEFAULT_MIS[strategy], images))
                print(rows[-1], flush=True)
                gc.collect()
    # the light technique alone on the plane
    variants.set_variant("llvm_ad_mono")
    register()
    rows += light_only_rows(args)
    (out / "rows.json").write_text(json.dumps(rows, indent=1))
    (out / "table.md").write_text(table(rows))
    print(table(rows))


def seed_noise(images, ref_rms):
    """The estimator's own error, free of the reference's noise: the RMS over pixels of
    the standard deviation across seeds (an unbiased estimator's RMSE), relative to the
    reference's RMS pixel value."""
    stack = np.array(images, dtype=np.float64)
    return float(np.sqrt(np.mean(stack.var(axis=0, ddof=1))) / ref_rms)


def summarise(rs, scene, spp, strategy, estimator, mis, images):
    ref_rms = rs[0]["reference_rms"]
    return {"scene": scene, "spp": spp, "light_sampling": strategy, "estimator": estimator,
            "mis": mis, "rel_noise": seed_noise(images, ref_rms),
            "rel_rmse": float(np.mean([r["rmse"] for r in rs])) / ref_rms,
            "time_s": rs[0]["time_median_s"], "nan": int(sum(r["nan_pixels"] for r in rs)),
            "seeds": len(rs)}


def light_only_rows(args):
    import mitsuba as mi
    from lowdisc import timing
    from lowdisc.mitsuba_plugins.scenes import load_scene, plane_light_reference
    rows = []
    for spp in (16, 64, 256):
        for strategy in STRATEGIES:
            sc = load_scene("plane_large_triangle", sampler="sobol", spp=spp,
                            width=args.size, height=args.size, light_sampling=strategy)
            ref = plane_light_reference(sc)
            integ = mi.load_dict({"type": "lowdisc_direct", "light_sampling": strategy,
                                  "bsdf_samples": 0})
            run = lambda seed: mi.render(sc, seed=seed, integrator=integ)   # noqa: E731
            timing.time_kernel(lambda: run(0))                               # warm-up
            errs, times, nans, imgs = [], [], 0, []
            for seed in range(1, args.seeds + 1):
                img, t = timing.time_kernel(lambda: run(seed))
                img = np.array(img, dtype=np.float64)[..., 0]
                imgs.append(img)
                nans += int(np.isnan(img).sum())
                errs.append(np.sqrt(np.mean((img - ref) ** 2)))
                times.append(t)
            for k in range(max(0, args.repeats - args.seeds)):
                times.append(timing.time_kernel(lambda: run(1000 + k))[1])
            rows.append({"scene": "plane_large_triangle", "spp": spp,
                         "light_sampling": strategy, "estimator": "light samples only",
                         "mis": "-",
                         "rel_rmse": float(np.mean(errs) / np.sqrt(np.mean(ref ** 2))),
                         "rel_noise": seed_noise(imgs, np.sqrt(np.mean(ref ** 2))),
                         "time_s": float(np.median(times)), "nan": nans,
                         "seeds": args.seeds})
            print(rows[-1], flush=True)
            del sc, integ
            gc.collect()
    return rows


def table(rows):
    lines = ["| scene | estimator | MIS SA / PSA | spp | rel. RMSE SA | rel. RMSE PSA | "
             "time SA (s) | time PSA (s) | time ratio | equal-time error ratio PSA/SA | "
             "rel. seed noise SA | rel. seed noise PSA | equal-time noise ratio PSA/SA | NaN |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    sa_rows = {(r["scene"], r["estimator"], r["spp"]): r for r in rows
               if r["light_sampling"] == "solid_angle"}
    for p in rows:
        sa = sa_rows.get((p["scene"], p["estimator"], p["spp"]))
        if p["light_sampling"] != "projected_solid_angle" or sa is None:
            continue
        ratio = p["time_s"] / sa["time_s"]
        eq = p["rel_rmse"] * np.sqrt(ratio) / sa["rel_rmse"]
        eq_noise = p["rel_noise"] * np.sqrt(ratio) / sa["rel_noise"]
        lines.append(f"| {p['scene']} | {p['estimator']} | {sa['mis']} / {p['mis']} | "
                     f"{p['spp']} | {sa['rel_rmse']:.3g} | {p['rel_rmse']:.3g} | "
                     f"{sa['time_s']:.3f} | {p['time_s']:.3f} | {ratio:.2f} | {eq:.3g} | "
                     f"{sa['rel_noise']:.3g} | {p['rel_noise']:.3g} | {eq_noise:.3g} | "
                     f"{sa['nan'] + p['nan']} |")
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    t0 = time.perf_counter()
    main()
    print(f"total {time.perf_counter() - t0:.0f} s")
