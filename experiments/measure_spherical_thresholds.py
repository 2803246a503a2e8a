"""Measure where solid-angle sampling of triangles and rectangles is accurate, per precision.

For families of configurations that sweep the solid angle from about 1e-14 sr to nearly
2 pi, we run the float32 Dr.Jit form (llvm backend) and the float64 numpy form, and compare
each against a reference one precision up (float64 for float32; numpy long double for
float64), on the same input floats. Per configuration:

- ``omega_rel``: relative error of the solid angle, i.e. of the pdf 1 / Omega;
- ``outside_rel``: how far the worst sampled direction lies outside the shape (angle to
  the nearest edge plane, radians), over the shape's angular size sqrt(Omega);
- ``inverse_p999`` / ``inverse_max``: the 99.9th percentile / maximum over u of
  |reference inverse(sampled direction) - u|: how far the samples sit from where the exact
  map puts them, in u (for triangles over u1 >= 0.01: at u1 -> 0 Arvo's map sends every
  u0 to one vertex, so u0 is undefined there);
- ``finite``: no NaN or Inf in directions, pdfs or inverses.

A configuration is *accurate* when omega_rel <= 1e-4, outside_rel <= 1e-3 and
inverse_p999 <= 1e-3. The trusted range [MIN, MAX] is the widest range of Omega over which
every configuration of the "distant" family (small solid angles) and of the axis-aligned
"hovering" family (the shading point just above the shape's interior: Omega -> 2 pi) is
accurate, rounded inwards to 1, 2 or 5 times a power of ten (of Omega for MIN, of
2 pi - Omega for MAX). Two further families are reported, not used for the range: the
shading point just above an edge (Omega -> pi) and "edge-on" shapes in a random rotation,
whose float inputs fix the shading point's height above the plane only to a float's
resolution, so that any method (area sampling included, reported alongside) inherits an
error of about eps * distance / height.

Writes results/spherical_thresholds/{shape}_{precision}.csv, summary.json and
thresholds.png; prints the recommended module constants. Not a test: it takes a few
minutes on two cores.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
from pathlib import Path

import numpy as np

from lowdisc.sampling import spherical_rectangle as sr
from lowdisc.sampling import vector_math as vm
from lowdisc.sampling import spherical_triangle as st

OMEGA_REL_TOL = 1e-4
OUTSIDE_REL_TOL = 1e-3
INVERSE_TOL = 1e-3
SAMPLES = 4096
TWO_PI = 2.0 * math.pi
# decades swept: distances 1 .. 10^a, heights 10^-b .. 1
RANGES = {"f32": (7, 7), "f64": (15, 15)}


def _rotation(rng):
    q = rng.normal(size=4)
    q /= np.linalg.norm(q)
    w, x, y, z = q
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def _samples(seed=5):
    rng = np.random.default_rng(seed)
    one = float(np.nextafter(np.float32(1), np.float32(0)))
    edge = [[0, 0], [0, one], [one, 0], [one, one], [0, .5], [one, .5], [.5, 0], [.5, one]]
    return np.concatenate([rng.random((SAMPLES, 2)), edge]).astype(np.float32)


# ---------------------------------------------------------------------------------------
# configurations: each a dict of float64 arrays and labels; each precision rounds them to
# its own floats, and its reference computes on exactly those floats

TRIANGLE_SHAPES = {
    "equilateral": [[0, 0, 0], [1, 0, 0], [0.5, 0.8660254, 0]],
    "right": [[0, 0, 0], [1, 0, 0], [0, 1, 0]],
    "obtuse": [[0, 0, 0], [1, 0, 0], [0.8, 0.2, 0]],
    "thin": [[0, 0, 0], [1, 0, 0], [0.5, 0.05, 0]],
}


def triangle_configs(distances, heights):
    rng = np.random.default_rng(11)
    out = []
    for name, tri in TRIANGLE_SHAPES.items():
        tri = np.array(tri, float)
        centre = tri.mean(0)
        for dist in distances:
            rot = _rotation(rng)
            verts = (tri - centre + [0, 0, -dist]) @ rot.T
            out.append(dict(family="distant", shape=name, param=dist,
                            verts=verts, point=np.zeros(3)))
        for h in heights:
            for where, foot in (("interior", centre), ("edge", (tri[0] + tri[1]) / 2)):
                family = "hovering" if where == "interior" else "above_edge"
                verts = tri - foot - [0, 0, h]
                out.append(dict(family=family, shape=name, param=h,
                                verts=verts, point=np.zeros(3)))
            rot = _rotation(rng)
            outside = tri - (tri[2] + [0.5, 0.5, 0]) - [0, 0, h]
            out.append(dict(family="edge_on", shape=name, param=h,
                            verts=outside @ rot.T, point=np.zeros(3)))
    return out


RECT_SHAPES = {"square": (1.0, 1.0), "oblong": (1.0, 0.25), "thin": (1.0, 0.02)}


def rectangle_configs(distances, heights):
    rng = np.random.default_rng(12)
    out = []
    for name, (lx, ly) in RECT_SHAPES.items():
        ex0, ey0 = np.array([lx, 0, 0]), np.array([0, ly, 0])
        centre = (ex0 + ey0) / 2
        for dist in distances:
            rot = _rotation(rng)
            corner = (-centre + [0, 0, -dist]) @ rot.T
            out.append(dict(family="distant", shape=name, param=dist,
                            corner=corner, ex=ex0 @ rot.T, ey=ey0 @ rot.T))
        for h in heights:
            for family, foot in (("hovering", centre * [0.8, 1.1, 0]),
                                 ("above_edge", [0.3 * lx, 0, 0])):
                out.append(dict(family=family, shape=name, param=h,
                                corner=-np.asarray(foot, float) - [0, 0, h], ex=ex0, ey=ey0))
            rot = _rotation(rng)
            corner = (np.array([lx + 0.5, -0.2, 0]) * -1 - [0, 0, h]) @ rot.T
            out.append(dict(family="edge_on", shape=name, param=h,
                            corner=corner, ex=ex0 @ rot.T, ey=ey0 @ rot.T))
    for c in out:
        for k in ("corner", "ex", "ey"):
            c[k] = np.asarray(c[k], np.float64)
        c["point"] = np.zeros(3)
    return out


# ---------------------------------------------------------------------------------------
# evaluation

def _jit_vec(a):
    from drjit.llvm import Array3f, Float
    a = np.ascontiguousarray(a, dtype=np.float32)
    return Array3f(Float(a[:, 0]), Float(a[:, 1]), Float(a[:, 2]))


def _jit_pair(u):
    from drjit.llvm import Array2f, Float
    return Array2f(Float(np.ascontiguousarray(u[:, 0])), Float(np.ascontiguousarray(u[:, 1])))


def _np(v):
    """float64 numpy data with the vector on the last axis, from either backend."""
    a = np.asarray(v, dtype=np.float64)
    return a.T if vm.is_jit(v) and a.ndim == 2 else a


def _outside_angle(corners, edges, w):
    """Angle (rad) by which each direction lies outside a convex polygon's edge planes.

    The plane through the shading point and edge i has normal c_i x e_i, with e_i the
    edge vector taken from the inputs, not c_i+1 - c_i: no cancellation for far shapes.
    """
    normals = [np.cross(c, e) for c, e in zip(corners, edges)]
    side = np.sign(np.einsum("ij,ij->i", normals[0], corners[2]))[:, None]
    worst = np.zeros(len(w), dtype=w.dtype)
    for n in normals:
        n = side * n / np.linalg.norm(n, axis=1, keepdims=True)
        worst = np.maximum(worst, -np.einsum("ij,ij->i", n, w))
    return np.maximum(worst, 0.0)


def _outside_angle_triangle(verts, point, w):
    corners = [verts[:, i] - point for i in range(3)]
    edges = [verts[:, 1] - verts[:, 0], verts[:, 2] - verts[:, 1], verts[:, 0] - verts[:, 2]]
    return _outside_angle(corners, edges, w)


def _outside_angle_rectangle(corner, ex, ey, point, w):
    c00 = corner - point
    return _outside_angle([c00, c00 + ex, c00 + ex + ey, c00 + ey], [ex, ey, -ex, -ey], w)


def _evaluate(shape, configs, precision, u):
    """Per-configuration metrics for one shape kind and one precision."""
    n_u = len(u)
    uu = np.tile(u, (len(configs), 1))
    ref_type = np.float64 if precision == "f32" else np.longdouble
    own = np.float32 if precision == "f32" else np.float64
    configs = [{k: (v.astype(own) if isinstance(v, np.ndarray) else v) for k, v in c.items()}
               for c in configs]
    if shape == "triangle":
        verts = np.repeat(np.stack([c["verts"] for c in configs]), n_u, axis=0)
        point = np.repeat(np.stack([c["point"] for c in configs]), n_u, axis=0)
        world = [verts[:, 0], verts[:, 1], verts[:, 2], point]
        rel = [verts[:, i] - point for i in range(3)]        # exact: point is the origin
        convert = _jit_vec if precision == "f32" else (lambda v: v.astype(np.float64))
        pair = _jit_pair(uu) if precision == "f32" else uu.astype(np.float64)
        args = [convert(v) for v in rel]
        w, pdf = st.sample_spherical_triangle(*args, pair)
        omega = st.spherical_triangle_solid_angle(*args)
        inv_own = st.invert_spherical_triangle(*args, w)
        area_pdf = st.sample_triangle_area(*[convert(v) for v in world], pair)[1]
        w, pdf, omega, inv_own, area_pdf = map(_np, (w, pdf, omega, inv_own, area_pdf))
        ref = [v.astype(ref_type) for v in rel]
        omega_ref = np.asarray(st.spherical_triangle_solid_angle(*ref), np.float64)
        inv_ref = np.asarray(st.invert_spherical_triangle(*ref, w.astype(ref_type)), np.float64)
        area_ref = st.sample_triangle_area(*[v.astype(ref_type) for v in world],
                                           uu.astype(ref_type))[1]
        outside = _outside_angle_triangle(verts.astype(ref_type), point.astype(ref_type),
                                          w.astype(ref_type)).astype(np.float64)
        mask_u = uu[:, 1] >= 0.01
    else:
        world = [np.repeat(np.stack([c[k] for c in configs]), n_u, axis=0)
                 for k in ("corner", "ex", "ey", "point")]
        convert = _jit_vec if precision == "f32" else (lambda v: v.astype(np.float64))
        pair = _jit_pair(uu) if precision == "f32" else uu.astype(np.float64)
        args = [convert(v) for v in world]
        w, pdf = sr.sample_spherical_rectangle(*args, pair)
        omega = sr.spherical_rectangle_solid_angle(*args)
        inv_own = sr.invert_spherical_rectangle(*args, w)
        area_pdf = sr.sample_rectangle_area(*args, pair)[1]
        w, pdf, omega, inv_own, area_pdf = map(_np, (w, pdf, omega, inv_own, area_pdf))
        ref = [v.astype(ref_type) for v in world]
        omega_ref = np.asarray(sr.spherical_rectangle_solid_angle(*ref), np.float64)
        inv_ref = np.asarray(sr.invert_spherical_rectangle(*ref, w.astype(ref_type)), np.float64)
        area_ref = sr.sample_rectangle_area(*ref, uu.astype(ref_type))[1]
        outside = _outside_angle_rectangle(*[v.astype(ref_type) for v in world],
                                           w.astype(ref_type)).astype(np.float64)
        mask_u = np.ones(len(uu), bool)
    area_ref = np.asarray(area_ref, np.float64)
    with np.errstate(divide="ignore", invalid="ignore"):
        area_rel = np.where(area_ref > 0, np.abs(area_pdf / area_ref - 1.0), 0.0)
    err_inv = np.abs(inv_ref - uu).max(axis=1)
    finite = np.isfinite(w).all(axis=1) & np.isfinite(pdf) & np.isfinite(inv_own).all(axis=1)
    rows = []
    for i, cfg in enumerate(configs):
        sl = slice(i * n_u, (i + 1) * n_u)
        om_ref, om = float(omega_ref[sl][0]), float(omega[sl][0])
        e = err_inv[sl][mask_u[sl]]
        size = math.sqrt(om_ref) if om_ref > 0 else float("nan")
        row = dict(family=cfg["family"], shape=cfg["shape"], param=float(cfg["param"]),
                   omega=om_ref, gap=TWO_PI - om_ref,
                   omega_rel=abs(om / om_ref - 1.0) if om_ref > 0 else float("inf"),
                   outside_rel=float(outside[sl].max()) / size,
                   inverse_p999=float(np.quantile(e, 0.999)), inverse_max=float(e.max()),
                   area_pdf_rel=float(area_rel[sl].max()), finite=bool(finite[sl].all()))
        row["accurate"] = (row["finite"] and row["omega_rel"] <= OMEGA_REL_TOL
                           and row["outside_rel"] <= OUTSIDE_REL_TOL
                           and row["inverse_p999"] <= INVERSE_TOL)
        rows.append(row)
    return rows


def _round_up_nice(x):
    """Smallest 1, 2 or 5 times a power of ten that is >= x."""
    if not x > 0:
        return 0.0
    e = math.floor(math.log10(x))
    for m in (1, 2, 5, 10):
        if m * 10.0 ** e >= x * (1 - 1e-12):
            return m * 10.0 ** e
    return 10.0 ** (e + 1)


def trusted_range(rows):
    """(MIN, gap) with MAX = 2 pi - gap, from the distant and hovering families.

    MIN: above the largest inaccurate distant solid angle; gap: above the largest 2 pi - Omega
    of an inaccurate hovering configuration; both rounded up to 1, 2 or 5 times 10^k. Where
    no configuration fails, the bound is the most extreme one measured.
    """
    bad_low = [r["omega"] for r in rows if r["family"] == "distant" and not r["accurate"]]
    bad_gap = [r["gap"] for r in rows if r["family"] == "hovering" and not r["accurate"]]
    above = 1.0 + 1e-9     # strictly above the worst failure
    # with no failure at all, trust only as far as measured
    low = [r["omega"] for r in rows if r["family"] == "distant"]
    gaps = [r["gap"] for r in rows if r["family"] == "hovering"]
    return (_round_up_nice(max(bad_low) * above) if bad_low else _round_up_nice(min(low)),
            _round_up_nice(max(bad_gap) * above) if bad_gap else _round_up_nice(min(gaps)))


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--out", default="results/spherical_thresholds")
    parser.add_argument("--no-plot", action="store_true")
    args = parser.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    u = _samples()
    summary = {}
    all_rows = {}
    for shape, make in (("triangle", triangle_configs), ("rectangle", rectangle_configs)):
        for precision in ("f32", "f64"):
            # float64 fails only far beyond where float32 does: sweep further
            low, high = RANGES[precision]
            configs = make(np.logspace(0, low, 4 * low + 1), np.logspace(-high, 0, 4 * high + 1))
            rows = _evaluate(shape, configs, precision, u)
            all_rows[(shape, precision)] = rows
            with open(out / f"{shape}_{precision}.csv", "w", newline="") as f:
                writer = csv.DictWriter(f, fieldnames=list(rows[0]))
                writer.writeheader()
                writer.writerows(rows)
            lo, gap = trusted_range(rows)
            edge = [r for r in rows if r["family"] == "above_edge"]
            summary[f"{shape}_{precision}"] = dict(
                MIN_SOLID_ANGLE=lo, MAX_SOLID_ANGLE_GAP=gap,
                MAX_SOLID_ANGLE=TWO_PI - gap,
                all_finite=all(r["finite"] for r in rows),
                worst_edge_omega_rel=max(r["omega_rel"] for r in edge),
                worst_edge_inverse_p999=max(r["inverse_p999"] for r in edge))
            print(f"{shape:9s} {precision}: MIN_SOLID_ANGLE = {lo:.0e}, "
                  f"MAX_SOLID_ANGLE = 2 pi - {gap:.0e}; all finite: "
                  f"{summary[f'{shape}_{precision}']['all_finite']}")
    (out / "summary.json").write_text(json.dumps(summary, indent=2))
    if not args.no_plot:
        plot(all_rows, out / "thresholds.png")
    print(f"wrote {out}")


def plot(all_rows, path):
    from lowdisc.images import pyplot
    plt = pyplot()
    fig, axes = plt.subplots(2, 2, figsize=(11, 8), constrained_layout=True)
    for col, shape in enumerate(("triangle", "rectangle")):
        for prec, marker in (("f32", "o"), ("f64", "x")):
            rows = all_rows[(shape, prec)]
            for fam, colour in (("distant", "C0"), ("hovering", "C1"), ("above_edge", "C2"),
                                ("edge_on", "C3")):
                sel = [r for r in rows if r["family"] == fam]
                x = [r["omega"] if fam in ("distant", "edge_on") else r["gap"] for r in sel]
                axes[0, col].loglog(x, [max(r["inverse_p999"], 1e-20) for r in sel], marker,
                                    color=colour, ms=3, label=f"{fam} {prec}")
                axes[1, col].loglog(x, [max(r["omega_rel"], 1e-20) for r in sel], marker,
                                    color=colour, ms=3, label=f"{fam} {prec}")
        axes[0, col].axhline(INVERSE_TOL, color="k", lw=0.5)
        axes[1, col].axhline(OMEGA_REL_TOL, color="k", lw=0.5)
        axes[0, col].set_title(f"{shape}: u error of samples (p99.9)")
        axes[1, col].set_title(f"{shape}: relative error of Omega")
        for ax in axes[:, col]:
            ax.set_xlabel("Omega (distant, edge-on) or 2 pi - Omega (hovering, above edge)")
    axes[0, 0].legend(fontsize=6)
    fig.savefig(path, dpi=120)
    plt.close(fig)


if __name__ == "__main__":
    main()
