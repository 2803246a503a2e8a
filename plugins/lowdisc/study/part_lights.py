"""The 3D part of the study: light sampling driven by each sampler (paper, section 5.1).

Jobs render the light scenes (``scenes/plane_large_triangle.xml``,
``plane_tiny_triangle.xml``, ``cornell_triangle.xml``, ``cornell_box.xml``) with the
``lowdisc_direct`` integrator under each sampler and each light-sampling strategy (area,
solid angle, projected solid angle), scored against exact references for the planes (Lambert's formula) and a
high-count render for the Cornell boxes. Two measurements need no scene: the paper's
Figs. 7-11 (the directions each sampler gives over one spherical triangle) and the time
that sample generation plus Arvo's map takes per sampler.

The part's record (``PART``, see ``parts``) gives these jobs and the report section:
error against time per scene and strategy, the generation timings and the figures.
"""

from __future__ import annotations

import functools
from pathlib import Path

import numpy as np

from .. import images
from .parts import Part, bind
from .reporting import group, label_axes, pyplot, save_plot
from .runner import Job, Need, render_cost
from .specs import SamplerSpec, spec

LIGHT_SCENES = {            # scene -> colour mode it needs, reference kind
    "plane_large_triangle": ("mono", "exact"),
    "plane_tiny_triangle": ("mono", "exact"),
    "cornell_triangle": ("rgb", "render"),
    "cornell_box": ("rgb", "render"),
}
STRATEGIES = ("area", "solid_angle", "projected_solid_angle")
REFERENCE_SPP = 4096
REFERENCE_SEED = 4242

# The spherical triangle of Figs. 7-11 (vertices relative to the shading point): one of
# moderate size (about 0.5 sr), seen obliquely, as in the paper's figures.
FIGURE_TRIANGLE = np.array([[0.2, -0.3, 1.0], [1.0, 0.1, 0.9], [0.1, 0.8, 1.1]])


def load_light_scene(scene: str, spec: SamplerSpec, spp: int, size: int, strategy: str,
                     mis: str | None = None):
    """``mis``: the integrator's MIS heuristic (None: its default for ``strategy``)."""
    from ..mitsuba_plugins.scenes import load_scene
    extra = {"hide_emitters": "true"} if scene.startswith("cornell") else {}
    return load_scene(scene, sampler=spec.type, spp=spp, sampler_props=spec.props_dict,
                      integrator_props={"mis": mis} if mis else None,
                      width=size, height=size, light_sampling=strategy, **extra)


@functools.lru_cache(maxsize=8)
def _exact_reference(scene: str, size: int) -> np.ndarray:
    """Lambert's formula per pixel, computed once per (scene, size) and process."""
    from ..mitsuba_plugins.scenes import plane_light_reference
    from .specs import spec
    ref = plane_light_reference(load_light_scene(scene, spec("independent"), 1, size, "area"))
    ref.setflags(write=False)
    return ref


def reference(scene: str, size: int, out_dir: Path,
              spp: int = REFERENCE_SPP) -> tuple[np.ndarray, str]:
    """(reference image, description): exact for the planes, else a cached render."""
    from .specs import spec
    kind = LIGHT_SCENES[scene][1]
    if kind == "exact":
        return _exact_reference(scene, size), "exact (Lambert's formula)"
    import mitsuba as mi
    # keyed by the variant too: a reference rendered in another variant (double, spectral)
    # is another image
    path = (Path(out_dir) / "references" /
            f"{scene}-{size}-{mi.variant()}-hidden-independent{spp}.exr")
    from .scored_renders import cached_reference, timed_render

    def render():
        loaded = load_light_scene(scene, spec("independent"), spp, size, "area")
        return timed_render(loaded, REFERENCE_SEED)[0]
    return (cached_reference(path, render),
            f"independent, {spp} spp, area sampling (light itself hidden)")


def make_reference(scene: str, size: int, out_dir: Path, spp: int, *, variant: str) -> None:
    reference(scene, size, out_dir, spp)


def reference_needs(scene: str, size: int, out_dir: Path, spp: int) -> tuple:
    """The reference render a scene's jobs share (none for a plane: its own is exact)."""
    colour, kind = LIGHT_SCENES[scene][:2]
    if kind == "exact":
        return ()
    return (Need(f"light reference {scene} {size}px {spp}spp", colour,
                 bind(make_reference, scene, size, out_dir, spp),
                 cost=render_cost(1, size * size * spp)),)


def render_job(scene: str, spec: SamplerSpec, spp: int, strategy: str, *, seeds,
               repeats: int, size: int, variant: str, out_dir: Path,
               reference_spp: int = REFERENCE_SPP, mis: str | None = None) -> list[dict]:
    from .scored_renders import render_and_score
    ref, ref_kind = reference(scene, size, out_dir, reference_spp)
    heuristic = f"-mis{mis}" if mis else ""
    rows = render_and_score(lambda: load_light_scene(scene, spec, spp, size, strategy, mis),
                            {"rmse": ref}, seeds=seeds, repeats=repeats, out_dir=out_dir,
                            name=f"{scene}-{size}-{variant}-{strategy}{heuristic}-"
                                 f"{spec.label}-{spp}spp")
    for row in rows:
        row.update({"part": "lights", "scene": scene, "light_sampling": strategy,
                    "sampler": spec.label, "type": spec.type, "scramble": spec.scramble,
                    "group": spec.group, "spp": int(spp), "variant": variant,
                    "width": size, "height": size, "reference": ref_kind,
                    "reference_rms": float(np.sqrt(np.mean(ref ** 2)))})
    return rows


def figure_points(name: str, n: int, scramble: str = "none", seed: int = 0) -> np.ndarray:
    """Directions (n, 3) of Arvo's map fed with the first n points of sequence ``name``."""
    from .. import sequences
    from ..sampling import sample_spherical_triangle
    u = sequences.points(name, n, 2, scramble=scramble, seed=seed)
    a, b, c = FIGURE_TRIANGLE
    directions, _ = sample_spherical_triangle(a, b, c, u)
    return directions


def figures_job(*, counts=(256, 1024), variant: str, out_dir: Path) -> list[dict]:
    """The paper's Figs. 7-11: one figure per sequence, same view, for each count."""
    from ..images import pyplot
    plt = pyplot()
    from .. import sequences
    from ..sampling import invert_spherical_triangle
    from ..metrics import discrepancy
    rows = []
    a, b, c = FIGURE_TRIANGLE
    # A view along the triangle's centroid direction: project onto the tangent plane.
    centre = (a / np.linalg.norm(a) + b / np.linalg.norm(b) + c / np.linalg.norm(c))
    centre /= np.linalg.norm(centre)
    e1 = np.cross(centre, [0.0, 0.0, 1.0] if abs(centre[2]) < 0.9 else [1.0, 0.0, 0.0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(centre, e1)
    t = np.linspace(0, 1, 200)[:, None]
    edges = []
    for p, q in ((a, b), (b, c), (c, a)):
        arc = p / np.linalg.norm(p) * (1 - t) + q / np.linalg.norm(q) * t
        edges.append(arc / np.linalg.norm(arc, axis=1, keepdims=True))
    for name in sequences.NAMES:
        fig, axes = plt.subplots(1, len(counts), figsize=(4.2 * len(counts), 4.2))
        for ax, n in zip(np.atleast_1d(axes), counts):
            d = figure_points(name, n)
            ax.scatter(d @ e1, d @ e2, s=2 if n > 300 else 5, c="k")
            for arc in edges:
                ax.plot(arc @ e1, arc @ e2, "r-", lw=0.8)
            ax.set_aspect("equal")
            ax.set_xticks([]), ax.set_yticks([])
            ax.set_title(f"{name}, N = {n}", fontsize=10)
            u = np.clip(invert_spherical_triangle(a, b, c, d), 0.0, np.nextafter(1.0, 0.0))
            rows.append({"part": "sphere_points", "sampler": name, "n": int(n),
                         "variant": variant,
                         "star_discrepancy_u": discrepancy.star_discrepancy(u),
                         "coincident_pairs": int(n - len(np.unique(np.round(d, 12), axis=0))),
                         "figure": f"plots/sphere-{name}.png"})
        fig.suptitle("Arvo's map of the first N points (the paper's Figs. 7-11)", fontsize=10)
        fig.tight_layout()
        path = Path(out_dir) / "plots" / f"sphere-{name}.png"
        images.save_figure(fig, path, dpi=100)
        plt.close(fig)
    return rows


def generation_timing_job(spec: SamplerSpec, *, lanes: int, spp: int, repeats: int,
                          variant: str) -> list[dict]:
    """Seconds to generate ``lanes`` samples with the sampler and map them through Arvo's
    map in a Dr.Jit kernel (no rendering): the cost the paper's section 5.1 compares."""
    import mitsuba as mi
    from .. import timing
    from ..mitsuba_plugins import register
    from ..sampling import sample_spherical_triangle
    register()
    sampler = mi.load_dict(spec.sampler_dict(spp))
    n = sampler.sample_count()
    a, b, c = (mi.Vector3f(*(float(x) for x in v)) for v in FIGURE_TRIANGLE)

    def trace():
        # Traced untimed (trace_timed=False), so that the time is the one kernel that
        # generates the samples, maps them and writes the directions and pdfs. What this
        # returns must stay unevaluated: a reduction such as dr.sum would run its kernel
        # here, untimed.
        sampler.set_samples_per_wavefront(n)
        sampler.seed(0, lanes - lanes % n)
        return sample_spherical_triangle(a, b, c, sampler.next_2d())

    series = timing.repeat(trace, repeats,
                           timer=functools.partial(timing.time_kernel, trace_timed=False))
    return [{"part": "generation", "sampler": spec.label, "type": spec.type,
             "scramble": spec.scramble, "group": spec.group, "lanes": int(lanes),
             "spp": int(spp), "spp_rendered": int(n), "variant": variant,
             "time_median_s": series.median, "time_repeats": series.repeats}]


# -- the part ---------------------------------------------------------------------------

def strategies(config, scene: str) -> tuple:
    """The light-sampling strategies rendered on ``scene``: all, except projected solid
    angle outside ``config.light_psa_scenes`` (None: everywhere)."""
    psa_scenes = getattr(config, "light_psa_scenes", None)
    if psa_scenes is None or scene in psa_scenes:
        return STRATEGIES
    return tuple(s for s in STRATEGIES if s != "projected_solid_angle")


def jobs(config, job_id, out_dir) -> list[Job]:
    out = []
    for scene in config.light_scenes:
        colour = LIGHT_SCENES[scene][0]
        for n in config.light_spp:
            for label in config.light_samplers:
                for strategy in strategies(config, scene):
                    jid = job_id(colour=colour, kind="light", scene=scene, sampler=label,
                                 spp=n, reference_spp=config.light_reference_spp,
                                 strategy=strategy, size=config.light_size,
                                 seeds=list(config.seeds), repeats=config.repeats)
                    out.append(Job(jid, "lights", colour, f"{scene} {strategy} {label} {n} spp",
                                   bind(render_job, scene, spec(label), n, strategy,
                                        seeds=config.seeds, repeats=config.repeats,
                                        size=config.light_size, out_dir=out_dir,
                                        reference_spp=config.light_reference_spp),
                                   timing_group=f"light {scene} {config.light_size}px {n}spp",
                                   needs=reference_needs(scene, config.light_size, out_dir,
                                                         config.light_reference_spp),
                                   cost=render_cost(len(config.seeds) * config.repeats,
                                                    config.light_size ** 2 * n)))
    out.append(Job(job_id(colour="rgb", kind="sphere_points", counts=[256, 1024]),
                   "lights", "rgb", "spherical-triangle point figures",
                   bind(figures_job, out_dir=out_dir), cost=render_cost(2, 256 + 1024)))
    for label in dict.fromkeys(config.light_samplers + ("sobol-none", "independent")):
        jid = job_id(colour="rgb", kind="generation", sampler=label,
                     lanes=config.generation_lanes, spp=256,
                     repeats=max(3, config.repeats), timed="kernel: generation + map")
        out.append(Job(jid, "lights", "rgb", f"generation + Arvo map {label}",
                       bind(generation_timing_job, spec(label), lanes=config.generation_lanes,
                            spp=256, repeats=max(3, config.repeats)),
                       timing_group=f"generation {config.generation_lanes} lanes 256spp",
                       # the timed kernels and the untimed first one
                       cost=render_cost(max(3, config.repeats) + 1, config.generation_lanes)))
    return out


def _renders(config) -> list[tuple]:
    out = [(config.light_size, n, config.light_samplers, "") for n in config.light_spp]
    if any(LIGHT_SCENES[s][1] == "render" for s in config.light_scenes):
        out.append((config.light_size, config.light_reference_spp, ("independent",),
                    "its Cornell-box references"))
    return out


def report(doc, config, rows, out_dir):
    findings = []
    lr = [r for r in rows if r["part"] == "lights"]
    gen = [r for r in rows if r["part"] == "generation"]
    sph = [r for r in rows if r["part"] == "sphere_points"]
    if not (lr or gen or sph):
        return findings
    doc.heading("3D sampling: spherical-triangle and -rectangle light sampling")
    if lr:
        plt = pyplot()
        doc.para(f"Direct illumination (`lowdisc_direct`, MIS with BSDF sampling) at "
                 f"{config.light_size}x{config.light_size}, each light sampled by area "
                 "(Mitsuba's own), by solid angle (Arvo for triangles, Urena et al. for "
                 "rectangles) or by projected solid angle (density cos / PSA, exact), "
                 "driven by the scene's sampler. RMSE against the reference "
                 "named per scene, relative to the reference's RMS pixel value; time is "
                 "the median render time.")
        summary = {}
        for (scene, strat, s, n), rs in group(lr, "scene", "light_sampling", "sampler",
                                               "spp").items():
            summary[(scene, strat, s, n)] = {
                "rmse": float(np.mean([r["rmse"] for r in rs])) / rs[0]["reference_rms"],
                "time": rs[0]["time_median_s"], "nan": sum(r["nan_pixels"] for r in rs),
                "reference": rs[0]["reference"]}
        scenes = [s for s in config.light_scenes if any(k[0] == s for k in summary)]
        spps = sorted({k[3] for k in summary})
        fig, axes = plt.subplots(1, len(scenes), figsize=(5.2 * len(scenes), 4.4), squeeze=False)
        for ax, scene in zip(axes[0], scenes):
            labels = [s for s in config.light_samplers if any(k[0] == scene and k[2] == s
                                                             for k in summary)]
            table = []
            for s in labels:
                for strat in strategies(config, scene):
                    cells = [s, strat]
                    pts = []
                    for n in spps:
                        v = summary.get((scene, strat, s, n))
                        cells.append("-" if v is None else f"{v['rmse']:.3g} ({v['time']:.3f} s)")
                        if v:
                            pts.append((v["time"], v["rmse"]))
                    table.append(cells)
                    if len(pts) >= 2:
                        pts = np.array(sorted(pts))
                        ax.loglog(pts[:, 0], pts[:, 1], {"solid_angle": "o-", "area": "x--"}
                                  .get(strat, "s:"),
                                  ms=3, label=f"{s} {strat}")
            ref_kind = next(v["reference"] for k, v in summary.items() if k[0] == scene)
            nans = sum(v["nan"] for k, v in summary.items() if k[0] == scene)
            doc.table(["sampler", "light sampling"] + [f"{n} spp" for n in spps], table,
                      f"{scene}: relative RMSE (median time); reference: {ref_kind}; "
                      f"NaN pixels over all renders: {nans}.")
            label_axes(ax, scene, "render time (s)", "relative RMSE", 6, title_size=9)
            n = max(spps)
            for s in labels:
                a = summary.get((scene, "area", s, n))
                b = summary.get((scene, "solid_angle", s, n))
                if a and b and s == labels[0]:
                    ratio = a["rmse"] / b["rmse"]
                    how = (f"{ratio:.2f}x lower error than" if ratio >= 1 else
                           f"{1 / ratio:.2f}x higher error than")
                    findings.append(
                        f"**{scene}, {n} spp, `{s}`:** solid-angle sampling gives {how} "
                        f"area sampling at {b['time'] / a['time']:.2f}x the time.")
        doc.figure(save_plot(fig, out_dir, "lights_error_vs_time.png", 100),
                   "Relative RMSE against time per light scene; solid lines solid-angle "
                   "sampling, dashed area sampling, dotted projected-solid-angle sampling.")
    if gen:
        base = next((r["time_median_s"] for r in gen if r["sampler"] == "independent"), None)
        table = []
        for r in sorted(gen, key=lambda r: r["time_median_s"]):
            ratio = r["time_median_s"] / base if base else float("nan")
            table.append([r["sampler"], r["spp_rendered"], f"{r['time_median_s'] * 1e3:.2f}",
                          f"{ratio:.2f}"])
        lanes = gen[0]["lanes"]
        doc.table(["sampler", "samples per pixel", "ms", "x independent"], table,
                  f"Sample generation plus Arvo's map for {lanes} samples in one kernel "
                  f"(`{gen[0]['variant']}`), median of {gen[0]['time_repeats']}.")
        sob = next((r for r in gen if r["sampler"] == "sobol-none"), None)
        if sob and base:
            faster = (base / sob["time_median_s"] - 1) * 100
            findings.append(
                f"**The paper's \"Sobol about 47% faster than rand()\" (section 5.1):** "
                f"generating {lanes} samples and mapping them takes unrandomised Sobol "
                f"{sob['time_median_s'] * 1e3:.2f} ms against {base * 1e3:.2f} ms for "
                f"Mitsuba's independent sampler, {'%.0f%% faster' % faster if faster > 0 else '%.0f%% slower' % -faster}. "
                "In a JIT renderer both are a few integer operations fused into the "
                "kernel; the 1997 gap came from calling rand() per number.")
    if sph:
        doc.heading("The paper's Figs. 7-11: directions on one spherical triangle", 3)
        for name in dict.fromkeys(r["sampler"] for r in sph):
            rs = [r for r in sph if r["sampler"] == name]
            cap = ", ".join(f"N={r['n']}: D* of the inverse-mapped points "
                            f"{r['star_discrepancy_u']:.4f}, coincident directions "
                            f"{r['coincident_pairs']}" for r in rs)
            doc.figure(rs[0]["figure"], f"{name}: {cap}")
        ld = [r for r in sph if r["sampler"] not in ("random", "jittered")]
        coincide = sum(r["coincident_pairs"] for r in ld)
        counts = sorted({r["n"] for r in ld})
        findings.append(f"**Do samples coincide (section 5.1)?** Over every low-discrepancy "
                        f"sequence at N = {', '.join(map(str, counts))}: {coincide} coincident "
                        "directions" + (" (Arvo's map is a bijection, so distinct points stay "
                                        "distinct): the paper's claim holds." if coincide == 0
                                        else ": the paper's claim does not hold."))
    return findings


def _configure(config, option: str, value) -> None:
    if option == "--samplers":
        config.light_samplers = value
    elif option == "--scenes":
        config.light_scenes = tuple(s for s in value if s in LIGHT_SCENES)
    elif option == "--spp":
        config.light_spp = value
    elif option == "--size":
        config.light_size = value


PART = Part("lights", jobs, report, scenes=lambda: tuple(LIGHT_SCENES),
            selection=lambda config: (config.light_scenes, config.light_samplers),
            renders=_renders, options=("--seeds", "--repeats"), configure=_configure)
