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
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .. import atomic, images
from .specs import SamplerSpec

FIG12_ROUNDS = 4
FIG12_ROUND_SIZE = 16


def _round_points(spec: SamplerSpec, rounds: int, size: int, pixel: int = 0):
    """(rounds, size, 2): pair-0 samples of one pixel read in consecutive rounds."""
    import mitsuba as mi
    from ..mitsuba import register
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
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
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
    from ..mitsuba.scenes import load_scene, plane_light_reference
    from .patterns import exact_reference, load_pattern_scene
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
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    path.parent.mkdir(parents=True, exist_ok=True)
    fig, ax = plt.subplots(figsize=(4.2, 3.6))
    im = ax.imshow(counts, cmap="magma", norm=matplotlib.colors.LogNorm(vmin=max(1, counts.min()),
                                                                       vmax=counts.max()))
    fig.colorbar(im, ax=ax)
    ax.set_title(title, fontsize=8)
    ax.set_xticks([]), ax.set_yticks([])
    fig.tight_layout()
    images.save_figure(fig, path, dpi=100)
    plt.close(fig)
