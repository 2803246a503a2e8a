"""Blue-noise error: sobol with ``blue_noise=true`` against sobol without it (issue 12, part 3),
in the 2d layout (``--pair 4d``: the 4d layout, the default since STORE_PROTOCOL 3).

On the path-traced benchmark scenes (``lowdisc.benchmark_scenes``), at each spp: the
relative RMSE of each sampler against the scene's reference (``--ref-renders``
independent renders of ``--ref-spp`` each, their own noise subtracted, as in
``bench_scenes.py``) over ``--seeds`` seeds, and the error image's **low-frequency
ratio** (``lowdisc.metrics.error_spectrum``): the share of the error's power spectrum
below ``--cutoff`` x Nyquist over the share white noise has there (1.0 = white, below 1 =
blue), averaged over the seeds and channels, with the reference's own (white) noise
subtracted from the spectrum. ``independent`` renders too: the time base, and a check of
the measure (its ratio must be near 1). Targets: blue-noise relative RMSE within 5% of the
default's and at least 2x less low-frequency energy at 16 spp on at least four scenes.

    PYTHONPATH=plugins .venv/bin/python experiments/blue_noise.py [--scenes cornell,...]
        [--spp 16,64] [--size 64] [--seeds 8] [--ref-renders 8] [--ref-spp 1024]
        [--cutoff 0.25] [--variant llvm_ad_rgb] [--out results/blue_noise]

Writes blue_noise.json (rows, radial spectra), blue_noise.md (the table; also copied to
results/blue_noise.md) and per scene and spp a PNG of the error images (seed 0, both
samplers on one colour scale, and the seed-averaged 2D spectra and radial profiles) to
--out; references are cached there as .npz (``bench_scenes.cached_reference``).
"""

from __future__ import annotations

import argparse
import gc
import json
import math
import os
import platform
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_scenes import (add_scene_options, checked_scene_options,  # noqa: E402
                          scenes_with_references)

from lowdisc import benchmark_scenes as bs  # noqa: E402
from lowdisc.metrics import error_spectrum  # noqa: E402

# blue noise against the same layout without it, as (without, with) labels: the 2d
# layout, sobol's default when these were measured (sobol-4d-bn against sobol: --pair 4d)
PAIRS = {"2d": ("sobol-2d", "sobol-bn"), "4d": ("sobol", "sobol-4d-bn")}
# --analytic: the project's direct-light and pattern scenes: exact pixel values (the
# planes, the zone plate; mono) or, for the direct-light Cornell boxes (rgb), the mean of
# --ref-renders independent renders of --ref-spp
# (not plane_tiny_triangle: its error is at float32 rounding level, relative RMSE ~2e-7
# with every lowdisc sampler, so its spectrum would be the rounding's, not the sampler's)
ANALYTIC = {"plane_large_triangle": "mono", "zoneplate": "mono", "cornell_box": "rgb",
            "cornell_triangle": "rgb"}
DEFAULT_SCENES = ("cornell", "rough_dielectric", "rough_conductor", "env_textured",
                  "thin_lens", "glossy_small_light")


def plot(path: Path, scene: str, spp: int, errors: dict, noise_var, cutoff: float) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    labels = list(errors)
    fig, ax = plt.subplots(3, len(labels), figsize=(3.2 * len(labels), 9.6))
    lum = {k: v[0].mean(-1) for k, v in errors.items()}
    scale = max(float(np.percentile(np.abs(v), 99)) for v in lum.values()) or 1.0
    spectra = {k: np.fft.fftshift(error_spectrum.power_spectrum(v, noise_var))
               for k, v in errors.items()}
    top = max(float(s.max()) for s in spectra.values())
    for c, k in enumerate(labels):
        ax[0, c].imshow(lum[k], cmap="RdBu_r", vmin=-scale, vmax=scale,
                        interpolation="nearest")
        ax[0, c].set_title(f"{k}: error, seed 0", fontsize=9)
        ax[1, c].imshow(np.log10(np.maximum(spectra[k], top * 1e-4)), cmap="magma",
                        extent=(-0.5, 0.5, -0.5, 0.5), interpolation="nearest")
        circle = plt.Circle((0, 0), cutoff * 0.5, fill=False, color="cyan", lw=0.8)
        ax[1, c].add_patch(circle)
        ax[1, c].set_title(f"{k}: log10 power (mean of seeds)", fontsize=9)
        f, prof = error_spectrum.radial_profile(errors[k], bins=16, noise_var=noise_var)
        ax[2, c].plot(f, prof, "o-")
        ax[2, c].axhline(1.0, color="grey", lw=0.8)
        ax[2, c].axvline(cutoff * 0.5, color="cyan", lw=0.8)
        ax[2, c].set_xlabel("|f| (cycles / pixel)")
        ax[2, c].set_title("radial power / mean (white = 1)", fontsize=9)
        for a in ax[0, c], ax[1, c]:
            a.set_xticks([])
            a.set_yticks([])
    fig.suptitle(f"{scene}, {spp} spp")
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def top_share(err) -> float:
    """Share of the squared error in the largest 1% of the values (pixels x channels x
    seeds): near 1 where a few outliers (fireflies) hold the error energy, which no
    arrangement of samples across pixels can make blue."""
    sq = np.sort(np.square(np.asarray(err)).ravel())
    return float(sq[-max(1, sq.size // 100):].sum() / sq.sum())


def analytic_load(name: str, kind: str, spp: int, size: int, props):
    from lowdisc import patterns
    from lowdisc.mitsuba_plugins.scenes import load_scene
    if name == "zoneplate":
        return patterns.get(name).load(kind, spp, size, sampler_props=props or None)
    return load_scene(name, sampler=kind, spp=spp, sampler_props=props or None,
                      width=size, height=size)


def analytic_reference(name: str, size: int, out: Path, ref_spp: int, renders: int):
    """The reference of ``ANALYTIC`` scene ``name``: exact (no noise) for the planes and
    the zone plate; the cached mean of ``renders`` independent renders otherwise."""
    import mitsuba as mi
    import lowdisc
    from lowdisc import patterns
    from lowdisc.mitsuba_plugins.scenes import plane_light_reference
    if name == "zoneplate" or name.startswith("plane_"):
        if name == "zoneplate":
            exact = patterns.get(name).reference(size, size)
        else:
            scene = analytic_load(name, "independent", 1, size, None)
            exact = plane_light_reference(scene)
            del scene
        exact = np.asarray(exact, dtype=np.float64)[..., None]
        return bs.Reference(exact, np.zeros_like(exact), 0, 0)
    path = out / f"ref-{name}-{size}px-{renders}x{ref_spp}spp-{mi.variant()}.npz"
    if path.is_file():
        z = np.load(path)
        return bs.Reference(z["mean"], z["var_of_mean"], int(z["renders"]), int(z["spp"]))
    scene = analytic_load(name, "independent", ref_spp, size, None)
    imgs = []
    for k in range(renders):
        with lowdisc.render_guard():
            imgs.append(np.array(mi.render(scene, seed=50_000 + k), dtype=np.float64))
    del scene
    ref = bs.reference_from(imgs)
    ref.spp = ref_spp
    np.savez(path, mean=ref.mean, var_of_mean=ref.var_of_mean, renders=ref.renders,
             spp=ref.spp)
    return ref


def seed_mean_t(err, ref) -> float:
    """Bias t of the per-seed image means of ``err`` (seeds, H, W, C) against ``ref``,
    its own uncertainty included: valid whatever the correlation between pixels (the
    benchmark's bias_t assumes independent pixels, which blue-noise pixels are not)."""
    m = err.mean(axis=(1, 2, 3))
    se_r2 = float(np.sum(ref.var_of_mean)) / ref.mean.size ** 2
    return float(m.mean() / math.sqrt(m.var(ddof=1) / len(m) + se_r2))


def analytic_rows(name: str, size: int, spp: int, seeds: int, variant: str, ref, pair):
    """Rows and error stacks of independent and the ``pair`` of labels (without, with
    blue noise) on ``ANALYTIC`` scene ``name`` against ``ref`` (its noise, if any,
    subtracted as for the benchmark)."""
    import mitsuba as mi
    from lowdisc import timing
    rows, errors = [], {}
    for label in ("independent", *pair):
        kind, props = bs.SAMPLERS[label]
        scene = analytic_load(name, kind, spp, size, props)
        times, imgs = [], []
        for s in range(-1, seeds):         # seed -1: the warm-up (compilation), untimed
            # (time_kernel renders inside lowdisc.render_guard)
            img, t = timing.time_kernel(lambda: mi.render(scene, seed=s % 2 ** 32))
            if s >= 0:
                times.append(t)
                imgs.append(np.array(img, dtype=np.float64)[..., :ref.mean.shape[-1]])
        del scene
        err = np.stack(imgs) - ref.mean
        mse = np.mean(err ** 2, axis=(1, 2, 3)) - ref.noise_mse
        t = seed_mean_t(err, ref)
        rows.append({"scene": name, "size": size, "spp": spp, "sampler": label,
                     "seeds": seeds, "variant": variant,
                     "rel_rmse": float(np.sqrt(max(0.0, mse.mean()) / ref.mean_square)),
                     "ref_noise_limited": bool(mse.mean() <= 0),
                     "mse_seeds": mse.tolist(), "bias_t": t, "bias_t_seed_means": t,
                     "time_median_s": float(np.median(times))})
        errors[label] = err
    return rows, errors


def table_lines(rows, cutoff: float, pair) -> list[str]:
    """The results table of ``pair`` (without, with blue noise) from ``rows``."""
    without, blue = pair
    out = [f"| scene | spp | rel RMSE {without} | rel RMSE {blue} | RMSE bn / default | "
           f"low-freq ratio independent | low-freq ratio {without} | low-freq ratio {blue} | "
           f"low-freq bn / default | time bn / default | bias t bn | top-1% energy share "
           f"default / bn | target met? |",
           "|---" * 13 + "|"]
    met = {}
    for r in rows:
        if r["sampler"] != blue:
            continue
        d = next(x for x in rows if x["scene"] == r["scene"] and x["spp"] == r["spp"]
                 and x["sampler"] == without)
        i = next(x for x in rows if x["scene"] == r["scene"] and x["spp"] == r["spp"]
                 and x["sampler"] == "independent")
        if r.get("ref_noise_limited") or d.get("ref_noise_limited"):
            # the reference's own noise is at least the error: nothing left to compare
            out.append(f"| {r['scene']} | {r['spp']} | below the reference's noise: raise "
                       "--ref-renders or --ref-spp |" + " - |" * 10 + " no |")
            if r["spp"] == 16:
                met[r["scene"]] = False
            continue
        q_rmse = r["rel_rmse"] / d["rel_rmse"]
        # relative standard error of the RMSE ratio (delta method on the per-seed MSEs)
        rel = [np.std(x["mse_seeds"], ddof=1) / np.sqrt(len(x["mse_seeds"])) /
               np.mean(x["mse_seeds"]) for x in (r, d)]
        q_se = 0.5 * q_rmse * math.hypot(*rel)
        q_low = r["low_freq_ratio"] / d["low_freq_ratio"]
        ok = abs(q_rmse - 1) <= 0.05 and q_low <= 0.5
        if r["spp"] == 16:
            met[r["scene"]] = ok
        out.append(f"| {r['scene']} | {r['spp']} | {d['rel_rmse']:.4f} | {r['rel_rmse']:.4f} | "
                   f"{q_rmse:.3f} +- {2 * q_se:.3f} | {i['low_freq_ratio']:.2f} | {d['low_freq_ratio']:.2f} | "
                   f"{r['low_freq_ratio']:.2f} | {q_low:.2f} | "
                   f"{r['time_median_s'] / d['time_median_s']:.2f} | "
                   f"{r['bias_t_seed_means']:+.1f} | "
                   f"{d['top1_energy_share']:.2f} / {r['top1_energy_share']:.2f} | "
                   f"{'yes' if ok else 'no'} |")
    out += ["", f"Low-frequency ratio: the share of the error's power at |f| < {cutoff:g} x "
            "Nyquist over white noise's share (1 = white, < 1 = blue; reference noise "
            "subtracted). Target per scene: RMSE bn / default within 1 +- 0.05 and "
            "low-freq bn / default <= 0.5 (the RMSE ratio's +- is 2 standard errors from "
            "the spread of the per-seed MSEs; bias t: the seed mean of the image-mean error "
            "over its standard error from the per-seed image means and the reference's "
            "noise, valid for correlated pixels; top-1% energy share: the share of the squared "
            "error held by the largest 1% of the values). Scenes meeting it at 16 spp: "
            f"{sum(met.values())} of {len(met)} "
            f"({', '.join(k for k, v in met.items() if v) or 'none'}); the issue asks for "
            "at least four."]
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    add_scene_options(ap, scenes=DEFAULT_SCENES, spp="16,64", seeds=8)
    ap.add_argument("--cutoff", type=float, default=0.25)
    ap.add_argument("--pair", choices=sorted(PAIRS), default="2d",
                    help="the layout whose blue noise is measured against it without: 2d "
                         "(sobol-2d, sobol-bn; the default, as in docs/results.md) or 4d "
                         "(sobol, sobol-4d-bn)")
    ap.add_argument("--out", default="results/blue_noise")
    ap.add_argument("--analytic", action="store_true",
                    help="also the direct-light and pattern scenes (ANALYTIC: the plane "
                         "under a large triangle light and the zone plate, exact, in "
                         "mono; the direct-light Cornell boxes, rgb)")
    args = ap.parse_args(argv)
    scenes, spps = checked_scene_options(ap, args)
    pair = PAIRS[args.pair]
    if not 0 < args.cutoff < 1:
        ap.error("--cutoff must be in (0, 1) (a fraction of Nyquist)")

    from lowdisc import variants
    import mitsuba as mi
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    rows, spectra = [], {}
    for scene, variant, ref in scenes_with_references(args, scenes, out):
        for n in spps:
            group = bs.compare(scene, args.size, n, ["independent", *pair],
                               args.seeds, ref, args.max_depth, keep_images=True)
            errors = {}
            for r in group:
                imgs = r.pop("images")
                err = np.stack(imgs) - ref.mean
                # per-seed MSE (reference noise subtracted): the seeds are independent
                # images, so their spread gives the RMSE's standard error
                r["mse_seeds"] = (np.mean(err ** 2, axis=(1, 2, 3)) - ref.noise_mse).tolist()
                r["bias_t_seed_means"] = seed_mean_t(err, ref)
                r["low_freq_ratio"] = error_spectrum.low_frequency_ratio(
                    err, args.cutoff, noise_var=ref.var_of_mean)
                r["low_freq_ratio_raw"] = error_spectrum.low_frequency_ratio(err, args.cutoff)
                r["top1_energy_share"] = top_share(err)
                f, prof = error_spectrum.radial_profile(err, 16, noise_var=ref.var_of_mean)
                spectra[f"{scene}/{n}/{r['sampler']}"] = {"f": f.tolist(),
                                                          "power": prof.tolist()}
                r["variant"] = variant
                r["cutoff"] = args.cutoff
                errors[r["sampler"]] = err
                print(f"  {n:>4} {r['sampler']:<12} rel RMSE {r['rel_rmse']:.4f}  low-freq "
                      f"{r['low_freq_ratio']:.3f} (raw {r['low_freq_ratio_raw']:.3f})  "
                      f"{r['time_median_s']:.3f} s  bias t {r['bias_t']:+.1f}", flush=True)
            plot(out / f"{scene}-{n}spp.png", scene, n, errors, ref.var_of_mean, args.cutoff)
            rows.extend(group)
            del errors
            gc.collect()
            (out / "blue_noise.json").write_text(json.dumps({"rows": rows}, indent=1))
    if args.analytic:
        for name, colour in sorted(ANALYTIC.items(), key=lambda kv: kv[1]):
            variant = variants.set_variant(variants.in_colour(args.variant, colour))
            ref = analytic_reference(name, args.size, out, args.ref_spp, args.ref_renders)
            for n in spps:
                group, errors = analytic_rows(name, args.size, n, args.seeds, variant, ref,
                                              pair)
                for r in group:
                    err = errors[r["sampler"]]
                    r["low_freq_ratio"] = error_spectrum.low_frequency_ratio(
                        err, args.cutoff, noise_var=ref.var_of_mean)
                    r["top1_energy_share"] = top_share(err)
                    r["cutoff"] = args.cutoff
                    f, prof = error_spectrum.radial_profile(err, 16, noise_var=ref.var_of_mean)
                    spectra[f"{name}/{n}/{r['sampler']}"] = {"f": f.tolist(),
                                                             "power": prof.tolist()}
                    print(f"  {name} {n:>4} {r['sampler']:<12} rel RMSE {r['rel_rmse']:.4f}  "
                          f"low-freq {r['low_freq_ratio']:.3f}  bias t {r['bias_t']:+.1f}",
                          flush=True)
                plot(out / f"{name}-{n}spp.png", name, n, errors, ref.var_of_mean,
                     args.cutoff)
                rows.extend(group)
                gc.collect()
    machine = f"{platform.node()} ({platform.machine()}, {os.cpu_count()} CPUs), " \
              f"mitsuba {mi.__version__}"
    (out / "blue_noise.json").write_text(json.dumps(
        {"machine": machine, "args": vars(args), "rows": rows, "spectra": spectra}, indent=1))
    lines = [f"Machine: {machine}. {args.size}x{args.size}, max_depth {args.max_depth}, "
             f"{args.seeds} seeds; reference: {args.ref_renders} independent renders of "
             f"{args.ref_spp} spp.", ""] + table_lines(rows, args.cutoff, pair)
    text = "\n".join(lines) + "\n"
    (out / "blue_noise.md").write_text(text)
    results = Path("results")
    if out.resolve().parent == results.resolve():
        (results / "blue_noise.md").write_text(text)
    print(text)
    print(f"wrote {out / 'blue_noise.md'} and the PNGs in {out}")
    return 0 if all(math.isfinite(r["rel_rmse"]) for r in rows) else 1


if __name__ == "__main__":
    sys.exit(main())
