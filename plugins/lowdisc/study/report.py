"""The study report: tables, plots and findings in words, from results rows only.

Everything here reads the rows that the jobs wrote (``results.json``), so a report can be
rebuilt, or re-plotted, without rendering again (``write_report``). Each part of the study
contributes a section; parts without rows are left out.
"""

from __future__ import annotations

import datetime
import platform
import sys
from collections import defaultdict
from pathlib import Path

import numpy as np

from .. import images
from . import paper
from .document import Document
from .store import atomic_write_text


def _fmt(x, digits=4):
    if x is None or (isinstance(x, float) and not np.isfinite(x)):
        return "-"
    if isinstance(x, (int, np.integer)):
        return str(x)
    return f"{x:.{digits}g}"


def _group(rows, *keys):
    out = defaultdict(list)
    for r in rows:
        out[tuple(r.get(k) for k in keys)].append(r)
    return out


def _order(labels, config):
    rank = {s: i for i, s in enumerate(config.samplers)}
    return sorted(labels, key=lambda s: rank.get(s, 999))


# -- the 2D part ----------------------------------------------------------------------

def pattern_summary(rows):
    """{(pattern, sampler, spp): dict(time, rmse mean/sd, paper-ref rmse, rendered spp)}."""
    out = {}
    for (pattern, sampler, spp), rs in _group([r for r in rows if r["part"] == "patterns"],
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
             "randomised defaults. `rendered` is the count the sampler actually used "
             "(Mitsuba's `orthogonal` and `ldsampler` round it).")
    for pattern in patterns:
        labels = _order({k[1] for k in summary if k[0] == pattern}, config)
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
    labels = _order({k[0] for k in ps}, config)
    spps = sorted({k[1] for k in ps})
    header = ["sampler"] + [f"{n}: {m}" for n in spps for m in ("D*", "L2*", "paper est.")]
    table = []
    for s in labels:
        cells = [s]
        for n in spps:
            r = ps.get((s, n))
            cells += ["-"] * 3 if r is None else [
                _fmt(r["star_discrepancy"]), _fmt(r["l2_star_discrepancy"]),
                _fmt(r["paper_discrepancy"])]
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
                cells += [f"{pt:.2f}", _fmt(ot, 3), f"{pr:.2f}", _fmt(orr, 3)]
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
                cells += [_fmt(paper.DISCREPANCY[m][i]), _fmt(r["paper_discrepancy"]) if r else "-"]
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


def _error_at_time(curve: np.ndarray, budget: float) -> float:
    """Error a sampler reaches within ``budget`` seconds: the best error of its
    configurations that fit, interpolated log-log between them (a curve's points sorted
    by time, as render time is not always monotonic in spp at small counts)."""
    c = curve[np.argsort(curve[:, 1])]
    best = np.minimum.accumulate(c[:, 2])
    return float(np.exp(np.interp(np.log(budget), np.log(c[:, 1]), np.log(best))))


def _curves(doc, config, rows, out_dir):
    summary = pattern_summary(rows)
    labels = [s for s in config.curve_samplers]
    patterns = sorted({k[0] for k in summary})
    if not patterns:
        return
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    doc.heading("Accuracy against time")
    fig, axes = plt.subplots(1, len(patterns), figsize=(6.5 * len(patterns), 5), squeeze=False)
    slopes_rows, budgets_tables = [], []
    for ax, pattern in zip(axes[0], patterns):
        curves = {}
        for s in labels:
            # the count actually rendered (Mitsuba's built-ins round it), one point each
            byn = {}
            for (p, ss, n), v in summary.items():
                if p == pattern and ss == s:
                    byn.setdefault(v["rendered"], (v["rendered"], v["time"], v["rmse"]))
            pts = sorted(byn.values())
            if len(pts) >= 2:
                curves[s] = np.array(pts, dtype=float)
        for s, c in curves.items():
            ax.loglog(c[:, 1], c[:, 2], "o-", label=s, ms=3)
            slope = np.polyfit(np.log(c[:, 0]), np.log(c[:, 2]), 1)[0]
            tslope = np.polyfit(np.log(c[:, 1]), np.log(c[:, 2]), 1)[0]
            slopes_rows.append([pattern, s, f"{slope:.2f}", f"{tslope:.2f}",
                                f"{int(c[0, 0])}..{int(c[-1, 0])}"])
        ax.set_xlabel("render time (s)")
        ax.set_ylabel("RMSE against the exact reference")
        ax.set_title(pattern)
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7)
        # Equal time: interpolate each curve in log-log at a few budgets.
        if curves:
            lo = max(c[:, 1].min() for c in curves.values())
            hi = min(c[:, 1].max() for c in curves.values())
            if hi > lo:
                budgets = np.geomspace(lo, hi, 3)
                rows_b = []
                for b in budgets:
                    errs = {s: _error_at_time(c, b) for s, c in curves.items()}
                    win = min(errs, key=errs.get)
                    rows_b.append([f"{b:.3g}"] + [_fmt(errs[s], 3) for s in curves] + [win])
                budgets_tables.append((pattern, list(curves), rows_b))
    fig.tight_layout()
    path = Path(out_dir) / "plots" / "error_vs_time.png"
    images.save_figure(fig, path, dpi=110)
    plt.close(fig)
    doc.figure("plots/error_vs_time.png", "RMSE against render time, log-log, one curve per "
               f"sampler over spp {min(config.curve_spp)}..{max(config.curve_spp)}.")
    doc.table(["pattern", "sampler", "slope vs spp", "slope vs time", "spp range"],
              slopes_rows, "Fitted convergence slopes (log RMSE against log spp and log "
              "time); -0.5 is Monte Carlo's rate, -1 and below is what good QMC reaches on "
              "smooth pixels, -0.75 what jittering gets at edges.")
    for pattern, names, rows_b in budgets_tables:
        doc.table(["time budget s"] + names + ["best"], rows_b,
                  f"Equal time, {pattern}: the error each sampler reaches in the same time "
                  "(log-log interpolation of its curve).")


def _image_grid(doc, config, rows, out_dir):
    from . import patterns as pattern_part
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
        exact = pattern_part.exact_reference(pattern, config.size)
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


# -- the 3D part ----------------------------------------------------------------------

def _lights(doc, config, rows, out_dir):
    findings = []
    lr = [r for r in rows if r["part"] == "lights"]
    gen = [r for r in rows if r["part"] == "generation"]
    sph = [r for r in rows if r["part"] == "sphere_points"]
    if not (lr or gen or sph):
        return findings
    doc.heading("3D sampling: spherical-triangle and -rectangle light sampling")
    if lr:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        doc.para(f"Direct illumination (`lowdisc_direct`, MIS with BSDF sampling) at "
                 f"{config.light_size}x{config.light_size}, each light sampled by area "
                 "(Mitsuba's own) or by solid angle (Arvo for triangles, Urena et al. for "
                 "rectangles), driven by the scene's sampler. RMSE against the reference "
                 "named per scene, relative to the reference's RMS pixel value; time is "
                 "the median render time.")
        summary = {}
        for (scene, strat, s, n), rs in _group(lr, "scene", "light_sampling", "sampler",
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
                for strat in ("area", "solid_angle"):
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
                        ax.loglog(pts[:, 0], pts[:, 1], "o-" if strat == "solid_angle" else "x--",
                                  ms=3, label=f"{s} {strat}")
            ref_kind = next(v["reference"] for k, v in summary.items() if k[0] == scene)
            nans = sum(v["nan"] for k, v in summary.items() if k[0] == scene)
            doc.table(["sampler", "light sampling"] + [f"{n} spp" for n in spps], table,
                      f"{scene}: relative RMSE (median time); reference: {ref_kind}; "
                      f"NaN pixels over all renders: {nans}.")
            ax.set_title(scene, fontsize=9)
            ax.set_xlabel("render time (s)")
            ax.set_ylabel("relative RMSE")
            ax.grid(True, which="both", alpha=0.3)
            ax.legend(fontsize=6)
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
        fig.tight_layout()
        path = Path(out_dir) / "plots" / "lights_error_vs_time.png"
        images.save_figure(fig, path, dpi=100)
        plt.close(fig)
        doc.figure("plots/lights_error_vs_time.png",
                   "Relative RMSE against time per light scene; solid lines solid-angle "
                   "sampling, dashed area sampling.")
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


# -- progressive, adaptive, tables ------------------------------------------------------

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


def _adaptive(doc, config, rows, out_dir):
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
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        scenes = list(dict.fromkeys(r["scene"] for r in ad))
        fig, axes = plt.subplots(1, len(scenes), figsize=(5.5 * len(scenes), 4.3), squeeze=False)
        for ax, scene in zip(axes[0], scenes):
            table = []
            curves = {}
            for s in dict.fromkeys(r["sampler"] for r in ad if r["scene"] == scene):
                for mode in ("uniform", "adaptive"):
                    g = _group([r for r in ad if r["scene"] == scene and r["sampler"] == s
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
            ax.set_title(scene, fontsize=9)
            ax.set_xlabel("time (s)")
            ax.set_ylabel("RMSE vs exact")
            ax.grid(True, which="both", alpha=0.3)
            ax.legend(fontsize=7)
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
        fig.tight_layout()
        images.save_figure(fig, Path(out_dir) / "plots" / "adaptive_error_vs_time.png",
                           dpi=100)
        plt.close(fig)
        doc.figure("plots/adaptive_error_vs_time.png", "Error against time, adaptive (solid) "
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


def _tables(doc, config, rows, out_dir):
    tr = [r for r in rows if r["part"] == "tables"]
    if not tr:
        return []
    doc.heading("Look-up tables (Table 6)")
    patterns = list(dict.fromkeys(r["pattern"] for r in tr))
    spps = sorted({r["spp"] for r in tr})
    for pattern in patterns:
        table = []
        for s in dict.fromkeys(r["sampler"] for r in tr):
            cells = [s]
            for n in spps:
                r = next((r for r in tr if r["pattern"] == pattern and r["sampler"] == s
                          and r["spp"] == n), None)
                if r is None:
                    cells.append("-")
                elif r["time_generated_s"] is None:
                    cells.append(f"table only: {r['time_table_s']:.3f} s "
                                 f"({r['table_bytes'] / 1024:.0f} KiB)")
                else:
                    cells.append(f"{r['time_generated_s']:.3f} / {r['time_table_s']:.3f} s "
                                 f"(x{r['table_over_generated']:.2f}, "
                                 f"{r['table_bytes'] / 1024:.0f} KiB)")
            table.append(cells)
        doc.table(["sampler"] + [f"{n} spp: generated / table" for n in spps], table,
                  f"{pattern}, {tr[0]['width']}x{tr[0]['height']}: median render time "
                  "generating the base points in the kernel against reading them from a "
                  "table (ratio, table size), renders alternated in one run.")
    ratios = [r["table_over_generated"] for r in tr if r["table_over_generated"]]
    same = all(r["images_identical"] for r in tr if r["images_identical"] is not None)
    if not ratios:
        return []
    med = float(np.median(ratios))
    verdict = ("tables pay off in this JIT renderer" if med < 0.95 else
               "tables cost time here" if med > 1.05 else
               "a table neither pays off nor costs: generation is a few integer operations "
               "fused into the kernel, about what a gather costs")
    return [f"**Look-up tables (section 5.2):** reading the base points from a table takes "
            f"{min(ratios):.2f}x to {max(ratios):.2f}x the time of generating them in the "
            f"kernel (median {med:.2f}x over configurations): {verdict}. The images are "
            f"{'bit-identical' if same else 'NOT identical'}. The paper's 1997 table sped "
            f"GFSR up {_paper_table_speedup()}; ours has no table-free kernel form to compare "
            "(each GFSR word depends on the words before it)."]


def _paper_table_speedup() -> str:
    """The paper's Table 6 against its Tables 1-2 for GFSR, as words."""
    parts = []
    for pattern, with_table in paper.TABLE6_GFSR.items():
        generated = paper.TIME[pattern]["GFSR"]
        lo, hi = min(g / t for g, t in zip(generated, with_table)), \
            max(g / t for g, t in zip(generated, with_table))
        parts.append(f"{lo:.1f}-{hi:.1f}x on the {pattern.replace('_', ' ')}")
    return "(" + ", ".join(parts) + ")"


# -- the report -----------------------------------------------------------------------

def write_report(config, rows, out_dir) -> Path:
    out_dir = Path(out_dir)
    doc = Document(f"lowdisc study ({config.name})")
    doc.para(f"Generated {datetime.datetime.now().strftime('%Y-%m-%d %H:%M')} on "
             f"{platform.node()} ({platform.machine()}, {__import__('os').cpu_count()} CPUs). "
             f"Data: `results.json`, `results.csv` ({len(rows)} rows).")
    findings = []
    summary, ps = {}, {}
    if "patterns" in config.parts:
        summary = _pattern_tables(doc, config, rows, out_dir)
        ps = _pointset_table(doc, config, rows)
        _paper_comparison(doc, config, summary, ps)
        findings += conclusions_2d(summary, ps, max(config.spp))
        _image_grid(doc, config, rows, out_dir)
    if "curves" in config.parts:
        _curves(doc, config, rows, out_dir)
    if "lights" in config.parts:
        findings += _lights(doc, config, rows, out_dir)
    if "adaptive" in config.parts:
        findings += _adaptive(doc, config, rows, out_dir)
    if "tables" in config.parts:
        findings += _tables(doc, config, rows, out_dir)
    if findings:
        doc.blocks.insert(1, ("h", 2, "Findings"))
        doc.blocks.insert(2, ("ul", findings))
    atomic_write_text(out_dir / "report.md", doc.markdown())
    atomic_write_text(out_dir / "report.html", doc.html())
    return out_dir / "report.md"
