"""How many Newton steps the float32 PSA sampler needs: the residual
|F(phi) - u0 PSA| / PSA of ``_Polygon.solve_phi`` in the Dr.Jit (float32) kernel types over
200k random triangles and rectangles (one per lane, about 1 away, normal +z, PSA > 1e-3),
per iteration count and per number of trapezoid nodes of the initial guess (0: the linear
guess u0 (hi - lo)). Prints the median, 99th and 99.9th percentiles and the worst lane.

    PYTHONPATH=plugins .venv/bin/python experiments/psa_solver_residuals.py [--nodes 0,8]
"""

import argparse

import numpy as np


def lights(rng, corners, lanes):
    if corners == 3:
        return rng.normal(size=(3, lanes, 3))
    c, e1, e2 = rng.normal(size=(3, lanes, 3))
    e2 = e2 - e1 * (np.sum(e1 * e2, -1) / np.sum(e1 * e1, -1))[:, None]
    return np.array([c, c + e1, c + e1 + e2, c + e2])


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--nodes", default="0,8")
    ap.add_argument("--iterations", default="6,8,10,12,16")
    ap.add_argument("--lanes", type=int, default=200_000)
    args = ap.parse_args()
    import mitsuba as mi
    mi.set_variant("llvm_ad_rgb")
    from lowdisc.sampling import projected_solid_angle as psa
    rng = np.random.default_rng(1)
    saved = psa.GUESS_NODES
    for corners in (3, 4):
        v = lights(rng, corners, args.lanes).astype(np.float32)
        verts = [mi.Vector3f(v[k, :, 0], v[k, :, 1], v[k, :, 2]) for k in range(corners)]
        poly, _ = psa._prepare(verts, mi.Vector3f(0, 0, 1))
        total = np.array(poly.psa)
        u0 = mi.Float(rng.random(args.lanes).astype(np.float32))
        keep = total > 1e-3
        for nodes in map(int, args.nodes.split(",")):
            psa.GUESS_NODES = nodes
            for it in map(int, args.iterations.split(",")):
                phi = poly.solve_phi(u0, it, 1.2e-7)
                res = (np.abs(np.array(poly.cdf(phi)) - np.array(u0) * total)
                       / np.maximum(total, 1e-30))[keep]
                print(f"{'triangle' if corners == 3 else 'rectangle'} nodes {nodes:2d} "
                      f"steps {it:2d}: p50 {np.percentile(res, 50):.1e}  "
                      f"p99 {np.percentile(res, 99):.1e}  p99.9 {np.percentile(res, 99.9):.1e}"
                      f"  max {res.max():.1e}")
    psa.GUESS_NODES = saved


if __name__ == "__main__":
    main()
