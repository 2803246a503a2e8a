"""The 2D part of the study: the paper's two patterns rendered under every sampler.

One job renders one (pattern, sampler, spp) at one image size: a warm-up render (it traces
the Python plugins and compiles the kernel, or loads it from Dr.Jit's cache), then one timed
render per seed, and more timed renders with throw-away seeds until ``repeats`` timings
exist. Each seed's image is written as EXR and scored against the exact pixel averages
(each pattern's ``reference`` in ``lowdisc.patterns``) and against the paper's protocol, a jittered (``stratified``)
render at 256 spp. Point-set jobs compute the discrepancy of each sampler's per-pixel
points (Table 3).

The part's record (``PART``, see ``parts``) gives its jobs and its report section: the
tables of render time, error and discrepancy beside the paper's numbers, the paper's
conclusions judged, and image previews.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from .. import images, patterns
from . import paper
from .parts import Part, bind
from .reporting import fmt, group, order
from .runner import Job, Need, render_cost
from .specs import SamplerSpec, spec

PAPER_REFERENCE_SPP = 256
PAPER_REFERENCE_SEED = 977


def exact_reference(pattern: str, size: int) -> np.ndarray:
    return patterns.get(pattern).reference(size, size)


def load_pattern_scene(pattern: str, spec: SamplerSpec, spp: int, size: int):
    return patterns.get(pattern).load(spec.type, spp, size, spec.props_dict)


def paper_reference(pattern: str, size: int, out_dir: Path) -> np.ndarray:
    """The paper's reference: jittered sampling at 256 spp (cached as EXR in out_dir)."""
    import mitsuba as mi
    path = (Path(out_dir) / "references" /
            f"{pattern}-{size}-{mi.variant()}-stratified{PAPER_REFERENCE_SPP}.exr")
    from .specs import spec
    from .scored_renders import cached_reference, timed_render

    def render():
        scene = load_pattern_scene(pattern, spec("stratified"), PAPER_REFERENCE_SPP, size)
        return timed_render(scene, PAPER_REFERENCE_SEED)[0]
    return cached_reference(path, render)


def make_paper_reference(pattern: str, size: int, out_dir: Path, *, variant: str) -> None:
    paper_reference(pattern, size, out_dir)


def paper_reference_need(pattern: str, size: int, out_dir: Path) -> Need:
    return Need(f"paper reference {pattern} {size}px", "mono",
                bind(make_paper_reference, pattern, size, out_dir),
                cost=render_cost(1, size * size * PAPER_REFERENCE_SPP))


def render_job(pattern: str, spec: SamplerSpec, spp: int, *, seeds, repeats: int, size: int,
               variant: str, out_dir: Path) -> list[dict]:
    """Render and score one (pattern, sampler, spp); one row per seed."""
    from .scored_renders import render_and_score
    out_dir = Path(out_dir)
    references = {"rmse_exact": exact_reference(pattern, size),
                  "rmse_paper_reference": paper_reference(pattern, size, out_dir)}
    rows = render_and_score(
        lambda: load_pattern_scene(pattern, spec, spp, size), references, seeds=seeds,
        repeats=repeats, out_dir=out_dir,
        name=f"{pattern}-{size}-{variant}-{spec.label}-{spp}spp")
    for row in rows:
        row.update({"part": "patterns", "pattern": pattern, "sampler": spec.label,
                    "type": spec.type, "scramble": spec.scramble, "group": spec.group,
                    "paper_name": spec.paper_name, "spp": int(spp), "variant": variant,
                    "width": size, "height": size})
    return rows


def pixel_point_sets(spec: SamplerSpec, spp: int, pixels: int, seed: int = 0) -> np.ndarray:
    """The first-pair samples of ``pixels`` pixels, shape (pixels, spp_rendered, 2), read
    from the sampler exactly as the render loop lays out its wavefront."""
    import mitsuba as mi
    from ..mitsuba_plugins import register
    register()
    sampler = mi.load_dict(spec.sampler_dict(spp))
    n = sampler.sample_count()
    sampler.set_samples_per_wavefront(n)
    sampler.seed(seed, pixels * n)
    p = sampler.next_2d()
    return np.stack([np.array(p.x), np.array(p.y)], axis=-1).reshape(pixels, n, 2)


DISCREPANCY_DRAWS = 65536     # random boxes of the paper's discrepancy estimator


def pointset_job(spec: SamplerSpec, spp: int, *, pixels: int, variant: str) -> list[dict]:
    """Discrepancy of the per-pixel point sets: exact D*, L2-star, the paper's estimator."""
    from ..metrics import discrepancy
    sets = pixel_point_sets(spec, spp, pixels).astype(np.float64)
    star = [discrepancy.star_discrepancy(s) for s in sets]
    l2 = [discrepancy.l2_star_discrepancy(s) for s in sets]
    paper = [discrepancy.paper_discrepancy(s, draws=DISCREPANCY_DRAWS, seed=i)
             for i, s in enumerate(sets)]
    return [{
        "part": "pointsets", "sampler": spec.label, "type": spec.type,
        "scramble": spec.scramble, "group": spec.group, "paper_name": spec.paper_name,
        "spp": int(spp), "spp_rendered": int(sets.shape[1]), "pixels": int(pixels),
        "variant": variant, "star_discrepancy": float(np.mean(star)),
        "star_discrepancy_sd": float(np.std(star)), "l2_star_discrepancy": float(np.mean(l2)),
        "paper_discrepancy": float(np.mean(paper)),
        "paper_discrepancy_sd": float(np.std(paper)),
    }]


# -- the part: its jobs ---------------------------------------------------------------

def render_jobs(config, job_id, out_dir) -> list[Job]:
    """The pattern renders of a run, one job per (pattern, sampler, spp) that the patterns
    part (samplers x spp) or the curves part (its samplers x its spp) asks for: the two
    parts share them."""
    wanted = set()
    if "patterns" in config.parts:
        wanted |= {(s, n) for s in config.samplers for n in config.spp}
    if "curves" in config.parts:
        wanted |= {(s, n) for s in config.curve_samplers if s in config.samplers
                   for n in config.curve_spp}
    rank = {s: i for i, s in enumerate(config.samplers)}
    jobs = []
    for pattern in config.patterns:
        for label, n in sorted(wanted, key=lambda t: (t[1], rank.get(t[0], 99))):
            jid = job_id(colour="mono", kind="render", scene=pattern, sampler=label, spp=n,
                         size=config.size, seeds=list(config.seeds), repeats=config.repeats)
            jobs.append(Job(jid, "patterns", "mono", f"{pattern} {label} {n} spp",
                            bind(render_job, pattern, spec(label), n, seeds=config.seeds,
                                 repeats=config.repeats, size=config.size, out_dir=out_dir),
                            timing_group=f"render {pattern} {config.size}px {n}spp",
                            needs=(paper_reference_need(pattern, config.size, out_dir),),
                            cost=render_cost(len(config.seeds) * config.repeats,
                                             config.size ** 2 * n)))
    return jobs


def jobs(config, job_id, out_dir) -> list[Job]:
    out = render_jobs(config, job_id, out_dir)
    for label in config.samplers:
        for n in config.spp:
            jid = job_id(colour="mono", kind="pointset", sampler=label, spp=n,
                         pixels=config.discrepancy_pixels)
            out.append(Job(jid, "pointsets", "mono", f"discrepancy {label} {n}",
                           bind(pointset_job, spec(label), n, pixels=config.discrepancy_pixels),
                           # about twice a render's cost per point scored (measured)
                           cost=render_cost(1, 2 * config.discrepancy_pixels
                                            * (DISCREPANCY_DRAWS + n * n))))
    return out


def pattern_renders(config, spps, samplers) -> list[tuple]:
    """Render passes of the pattern renders at ``spps``, and of their paper references."""
    return [(config.size, PAPER_REFERENCE_SPP, ("stratified",), "its paper references")] + \
        [(config.size, n, samplers, "") for n in spps]


def _check(config) -> None:
    from .specs import MAX_DISCREPANCY_POINTS
    for n in config.spp:
        if n > MAX_DISCREPANCY_POINTS:
            raise ValueError(
                f"--spp {n}: the patterns part computes the exact discrepancy of each "
                f"pixel's points, O(spp^2), so its spp must be at most "
                f"{MAX_DISCREPANCY_POINTS} (2^16)")


# -- the part: its report section -----------------------------------------------------

def pattern_summary(rows):
    """{(pattern, sampler, spp): dict(time, rmse mean/sd, paper-ref rmse, rendered spp)}."""
    out = {}
    for (pattern, sampler, spp), rs in group([r for r in rows if r["part"] == "patterns"],
                                              "pattern", "sampler", "spp").items():
        e = np.array([r["rmse_exact"] for r in rs])
        p = np.array([r["rmse_paper_reference"] for r in rs])
        out[(pattern, sampler, spp)] = {
            "time": rs[0]["time_median_s"], "rmse": float(e.mean()),
            "rmse_sd": float(e.std(ddof=1)) if len(e) > 1 else float("nan"),
            "rmse_paper": float(p.mean()), "rendered": rs[0]["spp_rendered"],
            "seeds": len(rs), "scramble": rs[0]["scramble"], "group": rs[0]["group"],
            "paper_name": rs[0]["paper_name"], "compile": rs[0]["compile_s"],
            "nan": sum(r["nan_pixels"] for r in rs), "variant": rs[0]["variant"],
        }
    return out


def _pattern_tables(doc, config, rows, out_dir):
    summary = pattern_summary(rows)
    if not summary:
        return summary
    spps = [n for n in config.spp]
    patterns = sorted({k[0] for k in summary}, key=lambda p: config.patterns.index(p)
                      if p in config.patterns else 9)
    variant = next(iter(summary.values()))["variant"]
    doc.heading("The 2D study: the paper's Tables 1-5 again")
    doc.para(f"Both patterns at {config.size}x{config.size} pixels, rendered in Mitsuba "
             f"(`{variant}`, emission only, box filter), {len(config.seeds)} seed(s) per "
             f"configuration; times are the median of "
             f"{max(len(config.seeds), config.repeats)} warm renders. "
             "Rows `*-none` are the paper's unrandomised sequences; `independent` stands for "
             "rand(), `stratified` for jittered sampling; rows without a suffix are our "
             "randomised defaults (`lattice-baker`: the lattice under its `baker` scramble, "
             "shift then tent map). `rendered` is the count the sampler actually used "
             "(Mitsuba's `orthogonal` and `ldsampler` round it).")
    for pattern in patterns:
        labels = order({k[1] for k in summary if k[0] == pattern}, config)
        header = ["sampler"] + [f"{n} spp: time s (x indep.)" for n in spps]
        table = []
        for s in labels:
            cells = [s]
            for n in spps:
                v = summary.get((pattern, s, n))
                base = summary.get((pattern, "independent", n))
                if v is None:
                    cells.append("-")
                    continue
                ratio = f" (x{v['time'] / base['time']:.2f})" if base else ""
                rendered = f" [{v['rendered']}]" if v["rendered"] != n else ""
                cells.append(f"{v['time']:.3f}{ratio}{rendered}")
            table.append(cells)
        doc.table(header, table, f"Render time, {pattern} (Tables 1-2). [n]: rendered count.")
        header = ["sampler"] + [f"{n} spp: RMSE exact" for n in spps] + \
                 [f"{n} spp: vs jittered-256" for n in spps]
        table = []
        for s in labels:
            cells = [s]
            for n in spps:
                v = summary.get((pattern, s, n))
                if v is None:
                    cells.append("-")
                else:
                    sd = f" ± {v['rmse_sd']:.2g}" if np.isfinite(v["rmse_sd"]) else ""
                    cells.append(f"{v['rmse']:.4g}{sd}")
            for n in spps:
                v = summary.get((pattern, s, n))
                cells.append("-" if v is None else f"{v['rmse_paper']:.4g}")
            table.append(cells)
        doc.table(header, table, f"RMS error, {pattern} (Tables 4-5): against the exact "
                  "pixel averages (mean ± sd over seeds), and against the paper's "
                  "reference, a stratified render at 256 spp.")
    return summary


def _pointset_table(doc, config, rows):
    ps = {(r["sampler"], r["spp"]): r for r in rows if r["part"] == "pointsets"}
    if not ps:
        return ps
    labels = order({k[0] for k in ps}, config)
    spps = sorted({k[1] for k in ps})
    header = ["sampler"] + [f"{n}: {m}" for n in spps for m in ("D*", "L2*", "paper est.")]
    table = []
    for s in labels:
        cells = [s]
        for n in spps:
            r = ps.get((s, n))
            cells += ["-"] * 3 if r is None else [
                fmt(r["star_discrepancy"]), fmt(r["l2_star_discrepancy"]),
                fmt(r["paper_discrepancy"])]
        table.append(cells)
    pixels = next(iter(ps.values()))["pixels"]
    doc.table(header, table, f"Discrepancy of the per-pixel point sets (Table 3), mean over "
              f"{pixels} pixels: exact star discrepancy, L2-star, and the paper's estimator "
              "(mean |n/N - ab| over 65536 random anchored boxes).")
    return ps


def _paper_comparison(doc, config, summary, ps):
    if not summary:
        return
    doc.heading("Beside the paper's numbers", 3)
    doc.para("Units differ (1997 CPU seconds, an unstated pixel scale), so we compare ratios "
             "to rand() at the same spp and orderings. Ratios below 1 beat rand().")
    for pattern in config.patterns:     # those the paper has numbers for
        if pattern not in paper.TIME or not any(k[0] == pattern for k in summary):
            continue
        header = ["method"] + [f"{n}: {what}" for n in paper.SPP
                               for what in ("time paper", "time ours", "RMS paper", "RMS ours")]
        table = []
        for m in paper.METHODS:
            label = paper.SAMPLER_OF[m]
            cells = [f"{m} ({label})"]
            for i, n in enumerate(paper.SPP):
                ours, base = summary.get((pattern, label, n)), summary.get((pattern, "independent", n))
                pt = paper.TIME[pattern][m][i] / paper.TIME[pattern]["rand()"][i]
                pr = paper.RMS[pattern][m][i] / paper.RMS[pattern]["rand()"][i]
                ot = ours["time"] / base["time"] if ours and base else None
                orr = ours["rmse_paper"] / base["rmse_paper"] if ours and base else None
                cells += [f"{pt:.2f}", fmt(ot, 3), f"{pr:.2f}", fmt(orr, 3)]
            table.append(cells)
        doc.table(header, table, f"{pattern}: time and RMS error (against jittered-256, the "
                  "paper's protocol) as ratios to rand().")
    if ps:
        header = ["method"] + [f"{n}: {w}" for n in paper.SPP for w in ("paper", "ours")]
        table = []
        for m in paper.METHODS:
            label = paper.SAMPLER_OF[m]
            cells = [f"{m} ({label})"]
            for i, n in enumerate(paper.SPP):
                r = ps.get((label, n))
                cells += [fmt(paper.DISCREPANCY[m][i]), fmt(r["paper_discrepancy"]) if r else "-"]
            table.append(cells)
        doc.table(header, table, "Table 3: the paper's discrepancy estimator, theirs and ours "
                  "(same estimator, same units).")


def _paper_time_spread(pattern: str, spp: int):
    """Slowest over fastest of the paper's six methods in its Tables 1-2 (None if absent)."""
    times = paper.TIME.get(pattern)
    if not times or spp not in paper.SPP:
        return None
    col = [times[m][paper.SPP.index(spp)] for m in paper.METHODS]
    return max(col) / min(col)


def conclusions_2d(summary, ps, spp):
    """One sentence per conclusion of the paper's section 4: does it hold here?"""
    out = []
    if not summary:
        return out
    missing = [m for m in paper.METHODS
               if not any(k[1] == paper.SAMPLER_OF[m] for k in summary)]
    if missing:
        return [f"The paper's conclusions are judged only when all six of its methods are "
                f"run; missing here: {', '.join(missing)}."]
    patterns = sorted({k[0] for k in summary})
    paper_labels = [paper.SAMPLER_OF[m] for m in paper.METHODS]
    names = {v: k for k, v in paper.SAMPLER_OF.items()}

    def ranked(key, pattern, n):
        vals = [(summary[(pattern, s, n)][key], s) for s in paper_labels
                if (pattern, s, n) in summary]
        return [s for _, s in sorted(vals)]

    for pattern in patterns:
        order = ranked("time", pattern, spp)
        if order:
            fastest = order[0]
            t = {s: summary[(pattern, s, spp)]["time"] for s in order}
            spread = max(t.values()) / min(t.values())
            paper_spread = _paper_time_spread(pattern, spp)
            verdict = ("holds" if fastest == "sobol-none"
                       else f"does not hold: the fastest is {names[fastest]} (`{fastest}`)")
            text = (f"**Fastest ({pattern}, {spp} spp).** The paper found Sobol fastest; here "
                    f"that {verdict}, and the slowest of the paper's six takes {spread:.2f}x "
                    "the fastest's time")
            if paper_spread:
                change = ("smaller than" if spread < paper_spread else "not smaller than")
                text += (f", {change} the paper's {paper_spread:.1f}x"
                         + (": in a JIT renderer sample generation is fused into the kernel"
                            if spread < paper_spread else ""))
            out.append(text + ".")
        order = ranked("rmse", pattern, spp)
        if order:
            best = ", ".join(f"{names[s]}" for s in order[:2])
            holds = set(order[:2]) == {"sobol-none", "gfsr-none"}
            out.append(f"**Lowest error ({pattern}, {spp} spp, exact reference).** The paper "
                       f"found Sobol and GFSR best; here the two best of the six are {best}: "
                       f"the claim {'holds' if holds else 'does not hold'}.")
    for pattern in patterns:
        n = min((k[2] for k in summary if k[0] == pattern and k[2] >= 16), default=None)
        if n is None:
            continue
        lo = {s: summary.get((pattern, s, n)) for s in paper_labels}
        regular = [s for s in ("lattice-none", "hammersley-none") if lo.get(s)]
        if regular and lo.get("stratified"):
            worse = [s for s in regular if lo[s]["rmse"] > lo["stratified"]["rmse"]]
            out.append(f"**Regular sets ({pattern}, {n} spp).** The paper found good lattice "
                       "points and Hammersley's small discrepancy did not pay off at image "
                       f"synthesis counts. Here, unrandomised, {len(worse)} of {len(regular)} "
                       "have a larger error than jittered sampling"
                       + (f" ({', '.join(names[s] for s in worse)})" if worse else "")
                       + ": the claim " + ("holds" if len(worse) == len(regular) else
                                           "holds in part" if worse else "does not hold")
                       + ".")
    if ps:
        vals = [(ps[(s, spp)]["paper_discrepancy"], s) for s in paper_labels
                if (s, spp) in ps]
        if len(vals) >= 2:
            order = [s for _, s in sorted(vals)]
            holds = set(order[:2]) == {"sobol-none", "gfsr-none"}
            out.append(f"**Lowest discrepancy.** By the paper's estimator the two lowest are "
                       f"{names[order[0]]} and {names[order[1]]}: the paper's Sobol-and-GFSR "
                       f"finding {'holds' if holds else 'does not hold'}.")
    return out


def _image_grid(doc, config, rows, out_dir):
    pr = [r for r in rows if r["part"] == "patterns" and r.get("image")]
    if not pr:
        return
    n = min(config.spp)
    seed = min(config.seeds)
    chosen = [r for r in pr if r["spp"] == n and r["seed"] == seed]
    if not chosen:
        return
    doc.heading("Images", 3)
    for pattern in sorted({r["pattern"] for r in chosen}):
        exact = exact_reference(pattern, config.size)
        entries = []
        rank = {x: i for i, x in enumerate(config.samplers)}
        for r in sorted((r for r in chosen if r["pattern"] == pattern),
                        key=lambda r: rank.get(r["sampler"], 999)):
            try:
                img = images.read_exr(Path(out_dir) / r["image"])
            except images.ImageError as err:
                # the runner redoes such jobs, so this takes a file lost since: skip it
                print(f"lowdisc: report: no preview, {r['image']} {err.problem}",
                      file=sys.stderr)
                entries.append(f"`{r['sampler']}`: no preview ({r['image']} {err.problem})")
                continue
            stem = Path(r["image"]).stem
            images.write_png(Path(out_dir) / "previews" / f"{stem}.png", img)
            images.write_error_png(Path(out_dir) / "previews" / f"{stem}-error.png", img, exact,
                                   scale=0.5)
            entries.append(f"`{r['sampler']}`: [image](previews/{stem}.png), "
                           f"[error map](previews/{stem}-error.png)")
        images.write_png(Path(out_dir) / "previews" / f"{pattern}-exact.png", exact)
        doc.figure(f"previews/{pattern}-exact.png", f"{pattern}: the exact reference")
        doc.bullets(entries)
    doc.para(f"Previews at {n} spp (seed {seed}); error maps show image minus exact "
             "reference on a blue-white-red scale of ±0.5. Every render is kept as EXR "
             "under images/.")


def report(doc, config, rows, out_dir) -> list[str]:
    summary = _pattern_tables(doc, config, rows, out_dir)
    ps = _pointset_table(doc, config, rows)
    _paper_comparison(doc, config, summary, ps)
    findings = conclusions_2d(summary, ps, max(config.spp))
    _image_grid(doc, config, rows, out_dir)
    return findings


def pattern_configure(samplers: str, spp: str):
    """A ``Part.configure`` for a part that renders the patterns: --scenes and --size set
    the fields such parts share (``config.patterns``, ``config.size``), --samplers and
    --spp the part's own fields named ``samplers`` and ``spp``."""
    own = {"--samplers": samplers, "--spp": spp}

    def configure(config, option: str, value) -> None:
        if option == "--scenes":
            config.patterns = tuple(s for s in value if s in patterns.names())
        elif option == "--size":
            config.size = value
        else:
            setattr(config, own[option], value)
    return configure


PART = Part("patterns", jobs, report, scenes=patterns.names,
            selection=lambda config: (config.patterns, config.samplers),
            renders=lambda config: pattern_renders(config, config.spp, config.samplers),
            options=("--seeds", "--repeats"), configure=pattern_configure("samplers", "spp"),
            check=_check)
