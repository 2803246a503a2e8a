"""Where float32 projected-solid-angle sampling can be trusted: the measurement behind
``sampling.projected_solid_angle.MIN_PSA_F32`` / ``MAX_PSA_F32``.

For random triangles and rectangles (aspect up to ~20, random orientation, shading point
above, below or beside, receiver normal random) binned by their projected solid angle,
the float32 (Dr.Jit) sampler is compared with the float64 (numpy) one on the same input
floats and the same u: direction error relative to the light's angular size
(sqrt(solid angle)), 99.9th percentile per bin, and the share of non-finite samples.
Criterion (as for the spherical samplers): the 99.9th percentile below 1e-3.

    PYTHONPATH=plugins .venv/bin/python experiments/measure_psa_thresholds.py
"""

import numpy as np


def main(per_bin=12, samples=2000):
    import mitsuba as mi
    mi.set_variant("llvm_ad_rgb")
    from lowdisc.sampling import projected_solid_angle as psa
    from lowdisc.sampling.spherical_triangle import spherical_triangle_solid_angle
    rng = np.random.default_rng(0)
    edges = 10.0 ** np.arange(-12, 1)      # psa bins
    found = {k: [] for k in range(len(edges))}
    tries = 0
    while min(len(v) for v in found.values()) < per_bin and tries < 20000:
        tries += 1
        scale = 10.0 ** rng.uniform(-6.5, 1.5)
        corners = 3 + rng.integers(2)
        c = rng.normal(size=3)
        c /= np.linalg.norm(c)
        e1 = rng.normal(size=3) * scale
        e2 = rng.normal(size=3) * scale * rng.uniform(0.05, 1)
        e2 -= e1 * (e1 @ e2) / (e1 @ e1)
        v = np.array([c, c + e1, c + e2] if corners == 3 else [c, c + e1, c + e1 + e2, c + e2])
        v = v.astype(np.float32).astype(np.float64)
        n = rng.normal(size=3)
        n = (n / np.linalg.norm(n)).astype(np.float32).astype(np.float64)
        total = float(psa.projected_solid_angle(list(v), n))
        if total <= 0:
            continue
        k = int(np.clip(np.searchsorted(edges, total) - 1, 0, len(edges) - 1))
        if len(found[k]) >= per_bin:
            continue
        u = rng.random((samples, 2)).astype(np.float32).astype(np.float64)
        d64, _, _ = psa.sample_projected_polygon(list(v), n, u)
        d32, _, _ = psa.sample_projected_polygon([mi.Vector3f(*map(float, p)) for p in v],
                                                 mi.Vector3f(*map(float, n)),
                                                 mi.Point2f(u[:, 0], u[:, 1]))
        d32 = np.array(d32).T
        omega = float(spherical_triangle_solid_angle(v[0], v[1], v[2]))
        if corners == 4:
            omega += float(spherical_triangle_solid_angle(v[0], v[2], v[3]))
        err = np.linalg.norm(d32 - d64, axis=1) / np.sqrt(omega)
        found[k].append((np.percentile(err, 99.9), np.mean(~np.isfinite(d32).all(axis=1))))
    print("psa bin        lights  p99.9 dir err / angular size (worst light)  non-finite")
    for k, vals in found.items():
        if vals:
            a = np.array(vals)
            print(f"[{edges[k]:.0e}, ..)  {len(vals):4d}   {a[:, 0].max():.2e}   {a[:, 1].max():.1e}")
    near_hemisphere(mi, psa, rng, samples)


def near_hemisphere(mi, psa, rng, samples, per_bin=6):
    """The upper end: squares of half-size s at height 1 above the receiver (s up to
    1e4, slightly tilted, off-centre), binned by 1 - PSA / pi; the error is relative to
    the direction itself (the light fills the hemisphere)."""
    print("1 - psa/pi bin  lights  p99.9 dir err  non-finite")
    for k in range(1, 9):
        errs, bad = [], []
        for _ in range(per_bin):
            # 1 - psa / pi ~ 1 / s^2 for a large square at height 1
            s = 10.0 ** (k / 2.0) * rng.uniform(1.0, 1.5)
            tilt = rng.normal(size=3) * 1e-3
            c = np.array([rng.uniform(-0.5, 0.5), rng.uniform(-0.5, 0.5), 1.0])
            e1, e2 = np.array([2 * s, 0, tilt[0]]), np.array([0, 2 * s, tilt[1]])
            p0 = c - 0.5 * (e1 + e2)
            v = np.array([p0, p0 + e1, p0 + e1 + e2, p0 + e2]).astype(np.float32)
            v = v.astype(np.float64)
            n = np.array([0.0, 0.0, 1.0])
            u = rng.random((samples, 2)).astype(np.float32).astype(np.float64)
            d64, _, total = psa.sample_projected_polygon(list(v), n, u)
            d32, _, _ = psa.sample_projected_polygon(
                [mi.Vector3f(*map(float, p)) for p in v], mi.Vector3f(0, 0, 1),
                mi.Point2f(u[:, 0], u[:, 1]))
            d32 = np.array(d32).T
            errs.append(np.percentile(np.linalg.norm(d32 - d64, axis=1), 99.9))
            bad.append(np.mean(~np.isfinite(d32).all(axis=1)))
            gap = 1.0 - float(total[0]) / np.pi
        print(f"~{gap:.1e}        {per_bin:4d}   {max(errs):.2e}   {max(bad):.1e}")


if __name__ == "__main__":
    import argparse
    # no options: the measurement is fixed (the docstring says what it runs); --help works
    argparse.ArgumentParser(description=__doc__,
                            formatter_class=argparse.RawDescriptionHelpFormatter).parse_args()
    main()
