"""The curves part of the study: error against render time (and against spp) per sampler.

It renders the patterns at the curve sample counts (``config.curve_spp``) with the curve
samplers; those renders are the patterns part's jobs (``patterns.render_jobs``), shared
when both parts run. Its report section plots RMSE against time, fits convergence slopes
and compares the samplers at equal time budgets.
"""

from __future__ import annotations

import numpy as np

from .. import patterns
from .parts import Part
from .part_patterns import pattern_configure, pattern_renders, pattern_summary, render_jobs
from .reporting import fmt, label_axes, pyplot, save_plot


def _samplers(config) -> tuple:
    return tuple(s for s in config.curve_samplers if s in config.samplers)


def _error_at_time(curve: np.ndarray, budget: float) -> float:
    """Error a sampler reaches within ``budget`` seconds: the best error of its
    configurations that fit, interpolated log-log between them (a curve's points sorted
    by time, as render time is not always monotonic in spp at small counts)."""
    c = curve[np.argsort(curve[:, 1])]
    best = np.minimum.accumulate(c[:, 2])
    return float(np.exp(np.interp(np.log(budget), np.log(c[:, 1]), np.log(best))))


def report(doc, config, rows, out_dir) -> list[str]:
    """The error-against-time plot, the fitted slopes and the equal-time tables (no
    findings of its own)."""
    summary = pattern_summary(rows)
    labels = [s for s in config.curve_samplers]
    patterns = sorted({k[0] for k in summary})
    if not patterns:
        return []
    plt = pyplot()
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
        label_axes(ax, pattern, "render time (s)", "RMSE against the exact reference", 7)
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
                    rows_b.append([f"{b:.3g}"] + [fmt(errs[s], 3) for s in curves] + [win])
                budgets_tables.append((pattern, list(curves), rows_b))
    doc.figure(save_plot(fig, out_dir, "error_vs_time.png", 110), "RMSE against render time, log-log, one curve per "
               f"sampler over spp {min(config.curve_spp)}..{max(config.curve_spp)}.")
    doc.table(["pattern", "sampler", "slope vs spp", "slope vs time", "spp range"],
              slopes_rows, "Fitted convergence slopes (log RMSE against log spp and log "
              "time); -0.5 is Monte Carlo's rate, -1 and below is what good QMC reaches on "
              "smooth pixels, -0.75 what jittering gets at edges.")
    for pattern, names, rows_b in budgets_tables:
        doc.table(["time budget s"] + names + ["best"], rows_b,
                  f"Equal time, {pattern}: the error each sampler reaches in the same time "
                  "(log-log interpolation of its curve).")
    return []


def _nothing_to_fit(config) -> str | None:
    """The curves fit lines through several counts: one count leaves nothing to fit."""
    if len(set(config.curve_spp)) < 2:
        return (f"the curves part needs at least two sample counts (e.g. --spp 4,16,64): "
                f"its slopes and equal-time budgets fit each sampler's curve through them; "
                f"got --spp {','.join(map(str, config.curve_spp))}")
    return None


PART = Part("curves", render_jobs, report, scenes=patterns.names,
            selection=lambda config: (config.patterns, _samplers(config)),
            renders=lambda config: pattern_renders(config, config.curve_spp, _samplers(config)),
            options=("--seeds", "--repeats"),
            configure=pattern_configure("curve_samplers", "curve_spp"),
            unrunnable=_nothing_to_fit)
