"""Progressive and adaptive sampling (the paper's section 5.1 proposal, its Fig. 12).

- ``fig12_job``: a pixel's samples read in rounds of 16 from a sampler that extends
  (``sample_offset``), drawn coloured by round over the 4 x 4 strata, with how evenly each
  round leaves the strata filled. Sequences (Sobol, GFSR, Halton) extend; point sets
  (lattice, Hammersley) are read in their fixed table order, as the paper proposes.
- ``adaptive_job``: error against time of adaptive rendering (per-pixel target on the
  standard error of replicate means, ``lowdisc.render.render_progressive``; absolute, as
  the goal is a low RMSE over the image)
  against uniform progressive rendering, on a pattern and on an area-light scene with an
  exact reference; the bias of stopping early, and a per-pixel sample-count map.

These are the study's ``adaptive`` part: its record (``PART``, see ``parts``) gives the
jobs and the report section (strata per round, error against time, time to a target
error, count maps).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .. import atomic, images
from .parts import Part, bind, runnable
from .reporting import group, label_axes, pyplot, save_plot
from .runner import Job, render_cost
from .specs import SamplerSpec, spec

FIG12_ROUNDS = 4
FIG12_ROUND_SIZE = 16


def _round_points(spec: SamplerSpec, rounds: int, size: int, pixel: int = 0):
    """(rounds, size, 2): pair-0 samples of one pixel read in consecutive rounds."""
    import mitsuba as mi
    from ..mitsuba_plugins import register
    register()
    sampler = mi.load_dict(spec.sampler_dict(size))
    sampler.set_max_sample_count(rounds * size)
    out = np.empty((rounds, size, 2))
    for r in range(rounds):
        sampler.set_sample_offset(r * size)
        sampler.set_samples_per_wavefront(size)
        sampler.seed(0, size * (pixel + 1))
        p = sampler.next_2d()
        xy = np.stack([np.array(p.x), np.array(p.y)], axis=-1)
        out[r] = xy[pixel * size:(pixel + 1) * size]
    return out


def fig12_job(labels, *, variant: str, out_dir: Path) -> list[dict]:
    from ..images import pyplot
    plt = pyplot()
    from .specs import spec
    rows = []
    fig, axes = plt.subplots(1, len(labels), figsize=(3.0 * len(labels), 3.3))
    colours = plt.cm.viridis(np.linspace(0, 0.9, FIG12_ROUNDS))
    for ax, label in zip(np.atleast_1d(axes), labels):
        pts = _round_points(spec(label), FIG12_ROUNDS, FIG12_ROUND_SIZE)
        counts = np.zeros((4, 4), dtype=int)
        distinct = len(np.unique(pts.reshape(-1, 2), axis=0))
        for r in range(FIG12_ROUNDS):
            cells = np.minimum((pts[r] * 4).astype(int), 3)
            np.add.at(counts, (cells[:, 1], cells[:, 0]), 1)
            ax.scatter(pts[r, :, 0], pts[r, :, 1], s=9, color=colours[r], label=f"round {r + 1}")
            rows.append({"part": "fig12", "sampler": label, "round": r + 1,
                         "points": FIG12_ROUND_SIZE * (r + 1), "variant": variant,
                         "max_stratum_deviation": int(np.abs(counts - (r + 1)).max()),
                         "empty_strata": int((counts == 0).sum()),
                         "distinct_points": int(distinct),
                         "figure": "plots/fig12_progressive.png"})
        for t in np.linspace(0, 1, 5):
            ax.axhline(t, color="0.7", lw=0.6)
            ax.axvline(t, color="0.7", lw=0.6)
        ax.set_xlim(0, 1), ax.set_ylim(0, 1), ax.set_aspect("equal")
        ax.set_xticks([]), ax.set_yticks([])
        ax.set_title(label, fontsize=9)
    np.atleast_1d(axes)[0].legend(fontsize=6, loc="upper left", bbox_to_anchor=(0, -0.02),
                                  ncol=2)
    fig.suptitle(f"Fig. 12 again: one pixel's samples in rounds of {FIG12_ROUND_SIZE} over "
                 "4 x 4 strata", fontsize=9)
    fig.tight_layout()
    path = Path(out_dir) / "plots" / "fig12_progressive.png"
    images.save_figure(fig, path, dpi=110)
    plt.close(fig)
    return rows


def _load(scene: str, spec: SamplerSpec, size: int):
    from .. import patterns
    from ..mitsuba_plugins.scenes import load_scene, plane_light_reference
    from .part_patterns import exact_reference, load_pattern_scene
    if scene in patterns.names():
        return load_pattern_scene(scene, spec, 4, size), exact_reference(scene, size)
    loaded = load_scene(scene, sampler=spec.type, spp=4, sampler_props=spec.props_dict,
                        width=size, height=size)
    return loaded, plane_light_reference(loaded)


def adaptive_job(scene: str, spec: SamplerSpec, *, size: int, uniform_spp, targets,
                 max_spp: int, replicates: int, seeds, variant: str,
                 out_dir: Path) -> list[dict]:
    from ..metrics import image_error
    from ..render import render_progressive
    loaded, ref = _load(scene, spec, size)
    rows = []
    runs = [("uniform", None, n) for n in uniform_spp] + \
           [("adaptive", t, max_spp) for t in targets]
    # Warm-up: each sequence length is its own kernel (the index shuffles depend on it),
    # so compile every configuration before timing any.
    for _, target, cap in runs:
        render_progressive(loaded, start_spp=replicates * 2, max_spp=cap, target=target,
                           error="absolute", replicates=replicates, seed=99)
    for seed in seeds:
        for mode, target, cap in runs:
            res = render_progressive(loaded, start_spp=replicates * 2, max_spp=cap,
                                     target=target, error="absolute",
                                     replicates=replicates, seed=int(seed))
            err = res.image - ref
            row = {"part": "adaptive", "scene": scene, "sampler": spec.label, "mode": mode,
                   "target": target, "max_spp": int(cap), "seed": int(seed),
                   "variant": variant, "width": size, "height": size,
                   "time_s": res.time_s, "mean_spp": float(res.counts.mean()),
                   "rmse": image_error.rmse(res.image, ref),
                   "mean_error": float(err.mean()),
                   "mean_error_se": float(err.std(ddof=1) / np.sqrt(err.size)),
                   "rounds": len(res.rounds), "replicates": replicates}
            if mode == "adaptive" and seed == seeds[0] and target == min(targets):
                name = f"{scene}-{size}-{variant}-{spec.label}-target{target}"
                with atomic.replacing(Path(out_dir) / "plots" / f"counts-{name}.npy") as tmp:
                    with open(tmp, "wb") as f:  # a file object: np.save would add ".npy"
                        np.save(f, res.counts)
                _count_map(Path(out_dir) / "plots" / f"counts-{name}.png", res.counts,
                           f"{scene}, {spec.label}: samples per pixel (target {target})")
                images.write_exr(Path(out_dir) / "images" / f"adaptive-{name}.exr", res.image)
                row["count_map"] = f"plots/counts-{name}.png"
                # named so that a rerun verifies them (store.FILE_KEYS)
                row["files"] = [f"plots/counts-{name}.npy", f"images/adaptive-{name}.exr"]
            rows.append(row)
    return rows


def _count_map(path: Path, counts: np.ndarray, title: str):
    from ..images import pyplot
    plt = pyplot()
    from matplotlib.colors import LogNorm
    path.parent.mkdir(parents=True, exist_ok=True)
    fig, ax = plt.subplots(figsize=(4.2, 3.6))
    im = ax.imshow(counts, cmap="magma", norm=LogNorm(vmin=max(1, counts.min()),
                                                      vmax=counts.max()))
    fig.colorbar(im, ax=ax)
    ax.set_title(title, fontsize=8)
    ax.set_xticks([]), ax.set_yticks([])
    fig.tight_layout()
    images.save_figure(fig, path, dpi=100)
    plt.close(fig)


# -- the part ---------------------------------------------------------------------------

def jobs(config, job_id, out_dir) -> list[Job]:
    out = [Job(job_id(colour="rgb", kind="fig12", samplers=list(config.fig12_samplers)),
               "adaptive", "rgb", "Fig. 12 progressive strata",
               bind(fig12_job, config.fig12_samplers, out_dir=out_dir),
               # a figure of a few points per sampler: a render's fixed cost each
               cost=render_cost(len(config.fig12_samplers), FIG12_ROUNDS * FIG12_ROUND_SIZE))]
    for scene in config.adaptive_scenes:
        for label in config.adaptive_samplers:
            jid = job_id(colour="mono", kind="adaptive", scene=scene, sampler=label,
                         size=config.adaptive_size, uniform=list(config.adaptive_uniform_spp),
                         targets=list(config.adaptive_targets),
                         max_spp=config.adaptive_max_spp, seeds=list(config.seeds),
                         replicates=config.adaptive_replicates)
            out.append(Job(jid, "adaptive", "mono", f"adaptive {scene} {label}",
                           bind(adaptive_job, scene, spec(label), size=config.adaptive_size,
                                uniform_spp=config.adaptive_uniform_spp,
                                targets=config.adaptive_targets,
                                max_spp=config.adaptive_max_spp,
                                replicates=config.adaptive_replicates,
                                seeds=config.seeds, out_dir=out_dir),
                           timing_group=f"adaptive {scene} {config.adaptive_size}px",
                           cost=render_cost(len(config.seeds) * (len(config.adaptive_uniform_spp)
                                                                 + config.adaptive_replicates),
                                            config.adaptive_size ** 2
                                            * config.adaptive_max_spp)))
    return out


def _scenes() -> tuple:
    """Scenes with an exact reference: the patterns and the planes under one light."""
    from .. import patterns
    from .part_lights import LIGHT_SCENES
    return patterns.names() + tuple(s for s, (_, reference) in LIGHT_SCENES.items()
                                    if reference == "exact")


def _renders(config) -> list[tuple]:
    top = max(config.adaptive_uniform_spp + (config.adaptive_max_spp,))
    return [(config.adaptive_size, top, config.adaptive_samplers, "")]


def _check(config) -> None:
    r = config.adaptive_replicates
    for n in config.adaptive_uniform_spp + (config.adaptive_max_spp,):
        per = n // r
        if n % r or per < 2 or per & (per - 1):
            raise ValueError(
                f"--spp {n}: the adaptive part renders {r} replicates whose sample "
                f"counts double from 2, so its spp must be {r} x a power of two, at least "
                f"{2 * r} ({2 * r}, {4 * r}, {8 * r}, ...); leave adaptive out of --parts "
                "for other counts")


def _time_to_error(points, target: float):
    """Time at which a (time, error) curve first reaches ``target`` (log-log
    interpolation between its configurations), or None if it never does."""
    pts = sorted(points)
    t = np.array([p[0] for p in pts])
    e = np.minimum.accumulate(np.array([p[1] for p in pts]))
    hit = np.nonzero(e <= target)[0]
    if not hit.size:
        return None
    k = hit[0]
    if k == 0:
        return float(t[0])
    # between k-1 (above target) and k (at or below): interpolate log e against log t
    f = (np.log(e[k - 1]) - np.log(target)) / (np.log(e[k - 1]) - np.log(e[k]))
    return float(np.exp(np.log(t[k - 1]) + f * (np.log(t[k]) - np.log(t[k - 1]))))


def report(doc, config, rows, out_dir):
    findings = []
    f12 = [r for r in rows if r["part"] == "fig12"]
    ad = [r for r in rows if r["part"] == "adaptive"]
    if not (f12 or ad):
        return findings
    doc.heading("Progressive and adaptive sampling (Fig. 12)")
    if f12:
        doc.figure("plots/fig12_progressive.png",
                   "One pixel's samples in rounds of 16, coloured by round, over 4x4 strata.")
        labels = list(dict.fromkeys(r["sampler"] for r in f12))
        rounds = sorted({r["round"] for r in f12})
        table = []
        for s in labels:
            cells = [s]
            for k in rounds:
                r = next(r for r in f12 if r["sampler"] == s and r["round"] == k)
                cells.append(f"{r['max_stratum_deviation']} / {r['empty_strata']}")
            cells.append(next(r["distinct_points"] for r in f12 if r["sampler"] == s))
            table.append(cells)
        doc.table(["sampler"] + [f"after round {k}" for k in rounds] + ["distinct points"],
                  table, "Strata after each round: largest deviation of a stratum's count "
                  "from the ideal (one per stratum per round) / empty strata. 0 / 0 "
                  "means every round filled every stratum exactly once.")
        perfect = [s for s in labels if all(r["max_stratum_deviation"] == 0 for r in f12
                                             if r["sampler"] == s)]
        point_sets = [s for s in labels if s.split("-")[0] in ("lattice", "hammersley")]
        poor = [s for s in point_sets if s not in perfect]
        repeats = [s for s in labels if any(r["distinct_points"] < r["points"]
                                            for r in f12 if r["sampler"] == s
                                            and r["round"] == max(rounds))]
        text = (f"**Extending keeps the strata (Fig. 12):** rounds of 16 fill every 4x4 "
                f"stratum exactly once per round for {', '.join(perfect) or 'no sampler'}")
        if poor:
            text += (f"; the point sets read in table order ({', '.join(poor)}) do not: "
                     "their early rounds crowd part of the pixel, which is why the paper "
                     "found them unsuited to adaptive sampling")
        text += (". No sampler repeated a point." if not repeats else
                 f". Repeated points: {', '.join(repeats)}.")
        findings.append(text)
    if ad:
        plt = pyplot()
        scenes = list(dict.fromkeys(r["scene"] for r in ad))
        fig, axes = plt.subplots(1, len(scenes), figsize=(5.5 * len(scenes), 4.3), squeeze=False)
        for ax, scene in zip(axes[0], scenes):
            table = []
            curves = {}
            for s in dict.fromkeys(r["sampler"] for r in ad if r["scene"] == scene):
                for mode in ("uniform", "adaptive"):
                    g = group([r for r in ad if r["scene"] == scene and r["sampler"] == s
                                and r["mode"] == mode], "target", "max_spp")
                    pts = []
                    for (target, cap), rs in sorted(g.items(),
                                                    key=lambda kv: (kv[0][0] or 0, kv[0][1])):
                        t = float(np.median([r["time_s"] for r in rs]))
                        e = float(np.mean([r["rmse"] for r in rs]))
                        b = float(np.mean([r["mean_error"] for r in rs]))
                        bse = float(np.mean([r["mean_error_se"] for r in rs]))
                        spp = float(np.mean([r["mean_spp"] for r in rs]))
                        pts.append((t, e))
                        table.append([s, mode, "-" if target is None else target, cap,
                                      f"{spp:.1f}", f"{t:.3f}", f"{e:.4g}",
                                      f"{b:+.2g} ± {bse:.1g}"])
                    if pts:
                        curves[(s, mode)] = list(pts)
                        pts = np.array(sorted(pts))
                        ax.loglog(pts[:, 0], pts[:, 1], "o-" if mode == "adaptive" else "x--",
                                  ms=3, label=f"{s} {mode}")
            doc.table(["sampler", "mode", "target SE", "max spp", "mean spp", "time s",
                       "RMSE", "mean error ± se"], table,
                      f"{scene}: adaptive (stop a pixel when the standard error of "
                      f"its {ad[0]['replicates']} replicate means is below the target) "
                      "against uniform progressive rendering; mean error is the bias "
                      "estimate over all pixels.")
            label_axes(ax, scene, "time (s)", "RMSE vs exact", 7, title_size=9)
            # Time to reach a target error over the image, adaptive against uniform.
            errs = [e for c in curves.values() for _, e in c]
            if errs:
                targets = np.geomspace(max(errs) / 1.5, min(errs) * 1.2, 3)
                trows = []
                for target in targets:
                    cells = [f"{target:.3g}"]
                    for key in curves:
                        t = _time_to_error(curves[key], target)
                        cells.append("not reached" if t is None else f"{t:.3f}")
                    trows.append(cells)
                doc.table(["target RMSE"] + [f"{k[0]} {k[1]} s" for k in curves], trows,
                          f"{scene}: time to reach a target RMSE over the image.")
            maps = [r for r in ad if r["scene"] == scene and r.get("count_map")]
            for r in maps:
                doc.figure(r["count_map"], f"{scene}, {r['sampler']}: samples per pixel, "
                           f"adaptive, target {r['target']}")
        doc.figure(save_plot(fig, out_dir, "adaptive_error_vs_time.png", 100), "Error against time, adaptive (solid) "
                   "and uniform progressive (dashed).")
        adaptive = [r for r in ad if r["mode"] == "adaptive"]
        if adaptive:
            worst = max(adaptive, key=lambda r: abs(r["mean_error"]))
            z = abs(worst["mean_error"]) / max(worst["mean_error_se"], 1e-30)
            findings.append(
                f"**Adaptive sampling's bias:** the largest image-mean signed error of an "
                f"adaptive run is {worst['mean_error']:+.2g} ({z:.1f} standard errors; "
                f"{worst['scene']}, {worst['sampler']}, target {worst['target']}). Stopping "
                "on an estimated error is biased in principle; this is the size measured.")
    return findings


def _configure(config, option: str, value) -> None:
    if option == "--samplers":
        config.fig12_samplers = runnable(value, "fig12")
        config.adaptive_samplers = runnable(value, "adaptive")
    elif option == "--scenes":
        config.adaptive_scenes = tuple(s for s in value if s in _scenes())
    elif option == "--spp":
        config.adaptive_uniform_spp, config.adaptive_max_spp = value, max(value)
    elif option == "--size":
        config.adaptive_size = value


PART = Part("adaptive", jobs, report, scenes=_scenes,
            selection=lambda config: (config.adaptive_scenes, config.adaptive_samplers),
            renders=_renders, options=("--seeds",), configure=_configure, check=_check,
            # Fig. 12 reads its own samplers (those of --samplers that extend)
            samplers_used=lambda config: config.adaptive_samplers + config.fig12_samplers)
