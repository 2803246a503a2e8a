"""The real-scene benchmark: its scenes, their references and the scores (issue 12).

Path-traced scenes in ``scenes/`` (procedural assets only: Mitsuba's shapes, its
``checkerboard`` texture, and a sky map that ``sky_map`` writes at run time), each with
``$sampler``, ``$spp``, ``$width``, ``$height``, ``$max_depth``. ``SCENES`` names them with
the colour mode they render in (``cornell_spectral`` is the Cornell box again, rendered in
a spectral variant: Mitsuba then draws a wavelength sample after the pixel position).

Scores, for S seed images X_s of one sampler against a reference R that is the mean of K
independent renders (``reference``):

- **relative RMSE**, noise-corrected: E|X - R|^2 = E|X - I|^2 + E|R - I|^2 (X and R are
  independent; I the true image), and E|R - I|^2 is estimated without bias by the per-pixel
  variance of the K reference renders divided by K (``Reference.noise_mse``). So
  MSE = mean_s |X_s - R|^2 - noise_mse, over the reference's mean square, square-rooted
  (clamped at 0; the raw value is reported beside it).
- **bias t-statistic**: D = mean over pixels and channels of (mean_s X_s - R); its
  variance is estimated from the per-pixel spread over the seeds, assuming pixels are
  independent (every sampler here randomises each pixel by its own hash or seed), plus the
  reference's own: t = D / sqrt(se_X^2 + se_R^2). |t| > 3 flags a bias.
"""

from __future__ import annotations

import math
import os
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from . import images


@dataclass(frozen=True)
class BenchScene:
    name: str
    file: str          # scene file in scenes/
    colour: str        # "rgb" or "spectral": the variant's colour mode
    about: str


SCENES = {s.name: s for s in (
    BenchScene("cornell", "cornell_path", "rgb", "Cornell box, diffuse, depth 8"),
    BenchScene("rough_dielectric", "rough_dielectric", "rgb",
               "rough glass sphere and slab (GGX 0.15, Beckmann 0.3)"),
    BenchScene("rough_conductor", "rough_conductor", "rgb",
               "rough gold, copper and aluminium (alpha 0.1-0.3)"),
    BenchScene("env_textured", "env_textured", "rgb",
               "checkerboard floor, diffuse and rough-plastic spheres under a procedural HDR sky"),
    BenchScene("thin_lens", "thin_lens", "rgb", "depth of field (thin lens, aperture 0.08)"),
    BenchScene("glossy_small_light", "glossy_small_light", "rgb",
               "Veach-style glossy plates under four small sphere lights"),
    BenchScene("cornell_spectral", "cornell_path", "spectral",
               "the Cornell box in a spectral variant (a wavelength sample per path)"),
)}

# The samplers compared: lowdisc's (sobol in its default layout, 4d, in the 2d and 8d
# layouts, and with blue-noise error in 2d and 4d, sobol-bn and sobol-4d-bn: ``load``
# binds their film) and Mitsuba's built-ins, as (label, type, extra properties). sobol-bn
# is the 2d layout's blue noise, as measured when 2d was the default.
LOWDISC = (("sobol", "sobol", {}), ("sobol-2d", "sobol", {"layout": "2d"}),
           ("sobol-4d", "sobol", {"layout": "4d"}), ("sobol-8d", "sobol", {"layout": "8d"}),
           ("sobol-bn", "sobol", {"layout": "2d", "blue_noise": True}),
           ("sobol-4d-bn", "sobol", {"layout": "4d", "blue_noise": True}),
           ("halton", "halton", {}),
           ("lattice", "lattice", {}), ("hammersley", "hammersley", {}))
MITSUBA = (("independent", "independent", {}), ("stratified", "stratified", {}),
           ("multijitter", "multijitter", {}), ("ldsampler", "ldsampler", {}),
           ("orthogonal", "orthogonal", {}))
SAMPLERS = {label: (kind, props) for label, kind, props in LOWDISC + MITSUBA}
MITSUBA_LABELS = tuple(label for label, _, _ in MITSUBA)


def sampler_meaning(kind: str, props: dict) -> dict:
    """``props`` with the defaults of a lowdisc family's extra properties filled in (as
    its ``pixel_words`` defines them: sobol's ``layout`` is "4d" unless given), so that
    what a label meant when a row was written can be compared with what it means now."""
    import inspect
    from . import sequences
    if kind not in sequences.SAMPLER_NAMES:
        return dict(props)
    family = sequences.record(kind)
    signature = inspect.signature(family.impl.pixel_words).parameters
    full = {p.name: signature[p.name].default for p in family.properties
            if p.name in signature and signature[p.name].default is not inspect.Parameter.empty}
    return {**full, **props}

SKY_VERSION = 1


def assets_dir() -> Path:
    """Where generated assets are written (``$LOWDISC_ASSETS``, else a temp folder)."""
    base = os.environ.get("LOWDISC_ASSETS")
    path = Path(base) if base else Path(tempfile.gettempdir()) / f"lowdisc-assets-{os.getuid()}"
    path.mkdir(parents=True, exist_ok=True)
    return path


def sky_image(width: int = 128, height: int = 64) -> np.ndarray:
    """A procedural HDR sky in lat-long layout (float32, (height, width, 3)): a gradient
    from a warm horizon to a blue zenith, a dark ground, and a small sun (radius about 3
    degrees, about 300 times brighter than the sky) at elevation 35 degrees, azimuth 60."""
    v = (np.arange(height) + 0.5) / height            # 0 at the zenith, 1 at the nadir
    u = (np.arange(width) + 0.5) / width
    theta = v[:, None] * np.pi
    phi = u[None, :] * 2 * np.pi
    up = np.cos(theta)
    sky = np.where(up[..., None] > 0,
                   np.array([0.9, 0.85, 0.75]) * (1 - up[..., None]) ** 2 +
                   np.array([0.25, 0.45, 1.0]) * (1 - (1 - up[..., None]) ** 2),
                   np.array([0.08, 0.07, 0.06]))
    sky = np.broadcast_to(sky, (height, width, 3)).copy()
    d = np.stack([np.sin(theta) * np.cos(phi), np.cos(theta) * np.ones_like(phi),
                  np.sin(theta) * np.sin(phi)], -1)
    el, az = np.radians(35.0), np.radians(60.0)
    sun = np.array([np.cos(el) * np.cos(az), np.sin(el), np.cos(el) * np.sin(az)])
    cosang = d @ sun
    sky[cosang > np.cos(np.radians(3.0))] = (300.0, 280.0, 240.0)
    return sky.astype(np.float32)


def sky_map() -> Path:
    """Path of the procedural sky EXR (written once per SKY_VERSION, atomically)."""
    path = assets_dir() / f"sky-v{SKY_VERSION}.exr"
    if not path.is_file():
        images.write_exr(path, sky_image())
    return path


def scene_params(name: str) -> dict:
    """The XML parameters of benchmark scene ``name`` beyond sampler, spp and size."""
    if name not in SCENES:
        raise ValueError(f"unknown benchmark scene {name!r}; choose from {', '.join(SCENES)}")
    return {"envmap": str(sky_map())} if SCENES[name].file == "env_textured" else {}


def load(name: str, sampler: str, spp: int, size: int, max_depth: int = 8):
    """Benchmark scene ``name`` with sampler ``sampler`` (a label of SAMPLERS) at ``spp``,
    ``size`` x ``size``, in the active variant (which must have the scene's colour mode)."""
    from .mitsuba_plugins.scenes import load_scene
    if sampler not in SAMPLERS:
        raise ValueError(f"unknown sampler {sampler!r}; choose from {', '.join(SAMPLERS)}")
    kind, props = SAMPLERS[sampler]
    return load_scene(SCENES[name].file, sampler=kind, spp=spp, sampler_props=props or None,
                      width=size, height=size, max_depth=max_depth, **scene_params(name))


@dataclass
class Reference:
    mean: np.ndarray          # (H, W, C) float64: the mean of the renders
    var_of_mean: np.ndarray   # per-value variance of that mean (sample variance / K)
    renders: int              # K
    spp: int

    @property
    def noise_mse(self) -> float:
        """Estimate of E|R - I|^2 per value (the reference's own noise)."""
        return float(np.mean(self.var_of_mean))

    @property
    def mean_square(self) -> float:
        return float(np.mean(np.square(self.mean)))


def reference_from(renders) -> Reference:
    a = np.stack([np.asarray(r, dtype=np.float64) for r in renders])
    k = a.shape[0]
    if k < 2:
        raise ValueError("a reference needs at least 2 renders to estimate its noise")
    return Reference(a.mean(0), a.var(0, ddof=1) / k, k, 0)


def reference(name: str, size: int, spp: int, renders: int, max_depth: int = 8,
              seed0: int = 50_000) -> Reference:
    """The mean of ``renders`` independent-sampler renders of ``spp`` each."""
    from .study.scored_renders import render_scene
    from .tracing import render_guard
    scene = load(name, "independent", spp, size, max_depth)
    out = []
    for k in range(renders):
        with render_guard():
            out.append(np.array(render_scene(scene, seed0 + k), dtype=np.float64))
    del scene
    ref = reference_from(out)
    ref.spp = spp
    return ref


def scores(imgs, ref: Reference) -> dict:
    """Scores of seed images ``imgs`` (a list of (H, W, C)) against ``ref`` (module doc)."""
    a = np.stack([np.nan_to_num(np.asarray(i, dtype=np.float64), nan=0.0, posinf=0.0)
                  for i in imgs])
    s = a.shape[0]
    mse_raw = float(np.mean(np.square(a - ref.mean)))
    mse = max(0.0, mse_raw - ref.noise_mse)
    scale = ref.mean_square
    diff = float(np.mean(a.mean(0) - ref.mean))
    values = a[0].size
    se_x2 = float(np.sum(a.var(0, ddof=1) / s)) / values ** 2 if s > 1 else math.nan
    se_r2 = float(np.sum(ref.var_of_mean)) / values ** 2
    ref_level = float(np.mean(ref.mean))
    return {"rel_rmse": math.sqrt(mse / scale), "rel_rmse_raw": math.sqrt(mse_raw / scale),
            # the reference's own noise is at least the measured error: the subtraction
            # leaves nothing to measure (rel_rmse 0); tables say so instead of a number
            "ref_noise_limited": bool(mse_raw <= ref.noise_mse),
            "ref_noise_share": ref.noise_mse / mse_raw if mse_raw else math.nan,
            "bias_rel": diff / ref_level, "bias_t": diff / math.sqrt(se_x2 + se_r2),
            "nan_values": int(sum(np.count_nonzero(~np.isfinite(np.asarray(i))) for i in imgs))}


def compare(name: str, size: int, spp: int, samplers, seeds: int, ref: Reference,
            max_depth: int = 8, keep_images: bool = False) -> list[dict]:
    """One timing group: every sampler of ``samplers`` (labels; ``independent`` among
    them, the time base) on scene ``name`` at ``spp``. Each is warmed up, then rendered in
    ``seeds`` rounds (seeds 0 .. seeds-1), each round in a new seeded random order
    (``lowdisc.timing.interleaved``); the images of the rounds are scored against ``ref``
    and the time ratio to independent is the median over rounds of the ratio within a
    round (paired). Returns one row per sampler (with ``keep_images``, each row's
    ``images`` holds its seed images, (H, W, C) float64, seed order)."""
    import functools
    from . import timing
    from .study.scored_renders import render_scene
    from .study.store import STORE_PROTOCOL
    samplers = list(samplers)
    if "independent" not in samplers:
        raise ValueError("compare() needs 'independent' among the samplers: it is the time base")
    if seeds < 2:
        raise ValueError(f"seeds must be at least 2 (the bias test needs a spread), got {seeds}")
    scenes = [load(name, s, spp, size, max_depth) for s in samplers]
    rendered = [int(sc.sensors()[0].sampler().sample_count()) for sc in scenes]
    rounds = timing.interleaved([functools.partial(render_scene, sc) for sc in scenes],
                                seeds, warmup_seed=1000, keep_values=True)
    del scenes
    base = samplers.index("independent")
    rows = []
    for k, label in enumerate(samplers):
        imgs = [np.array(v, dtype=np.float64) for v in rounds.values[k]]
        ratio = float(rounds.paired_ratio(k, base))
        sc = scores(imgs, ref)
        kind, props = SAMPLERS[label]
        rows.append({"scene": name, "size": int(size), "spp": int(spp), "sampler": label,
                     # what the label meant (defaults, such as sobol's layout, change
                     # with the store protocol): --from-json checks it
                     "sampler_type": kind, "sampler_props": sampler_meaning(kind, props),
                     "store_protocol": STORE_PROTOCOL,
                     "spp_rendered": rendered[k], "seeds": int(seeds),
                     "max_depth": int(max_depth),
                     "time_median_s": float(rounds.series[k].median),
                     "time_ratio": ratio, **sc,
                     "eq_time_rel_rmse": sc["rel_rmse"] * math.sqrt(ratio),
                     "ref_renders": ref.renders, "ref_spp": ref.spp})
        if keep_images:
            rows[-1]["images"] = imgs
    return rows


def table(rows, scene) -> tuple[list, list]:
    """(header, rows) of the table of ``scene``: per sampler and spp, relative RMSE / time
    over independent's / relative RMSE at equal time / bias t, and the spp rendered where
    a sampler rounded it."""
    mine = [r for r in rows if r["scene"] == scene]
    spps = sorted({r["spp"] for r in mine})
    header = ["sampler"] + [f"{n} spp: rel RMSE / x time / eq-time / bias t" for n in spps]
    out = []
    for label in dict.fromkeys(r["sampler"] for r in mine):
        cells = [label]
        for n in spps:
            r = next((r for r in mine if r["spp"] == n and r["sampler"] == label), None)
            if r is not None and r.get("ref_noise_limited"):
                cells.append(f"below the reference's noise / {r['time_ratio']:.2f} / - / "
                             f"{r['bias_t']:+.1f}")
                continue
            cells.append("-" if r is None else
                         f"{r['rel_rmse']:.4f} / {r['time_ratio']:.2f} / "
                         f"{r['eq_time_rel_rmse']:.4f} / {r['bias_t']:+.1f}"
                         + (f" ({r['spp_rendered']})" if r["spp_rendered"] != n else ""))
        out.append(cells)
    return header, out


def verdict(rows, default: str = "sobol") -> tuple[list, list]:
    """(header, rows): the issue's targets per scene and spp, i.e. the default sampler's
    equal-time error over the best of Mitsuba's, and its bias t-statistic."""
    header = ["scene", "spp", "default eq-time / best Mitsuba eq-time (which)", "<= 0.8?",
              "default bias t", "unbiased (abs t < 3)?"]
    out = []
    for scene in dict.fromkeys(r["scene"] for r in rows):
        for n in sorted({r["spp"] for r in rows if r["scene"] == scene}):
            here = [r for r in rows if r["scene"] == scene and r["spp"] == n]
            d = next((r for r in here if r["sampler"] == default), None)
            m = [r for r in here if r["sampler"] in MITSUBA_LABELS]
            if d is None or not m:
                continue
            best = min(m, key=lambda r: r["eq_time_rel_rmse"])
            if any(r.get("ref_noise_limited") for r in (d, best)):
                # an error below the reference's noise cannot be compared: say so
                out.append([scene, n, "- (an error below the reference's noise: more "
                            "reference renders or spp)", "-", f"{d['bias_t']:+.1f}",
                            "yes" if abs(d["bias_t"]) < 3 else "no"])
                continue
            q = d["eq_time_rel_rmse"] / best["eq_time_rel_rmse"]
            out.append([scene, n, f"{q:.2f} ({best['sampler']})", "yes" if q <= 0.8 else "no",
                        f"{d['bias_t']:+.1f}", "yes" if abs(d["bias_t"]) < 3 else "no"])
    return header, out
