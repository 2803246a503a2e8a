"""Exact pixel values of a diffuse plane lit by one polygonal light, seen from straight above.

A Lambertian plane of albedo rho under a uniform polygonal emitter of radiance L, with
nothing else in the scene, reflects B(x) = rho / pi * L * E(x), E the unit-radiance
irradiance of Lambert's closed form (``lowdisc.sampling.polygon_irradiance``). An
orthographic camera looking straight down averages B over each pixel's square footprint;
E is smooth (analytic) wherever the whole light is above the plane, so an n x n
Gauss-Legendre rule per pixel converges fast: the reference is exact to the quadrature's
convergence, which ``pixel_averages`` can check by comparing two node counts.
"""

from __future__ import annotations

import numpy as np

from ..sampling.polygon_irradiance import polygon_irradiance


def pixel_averages(vertices, radiance: float, albedo: float, width: int, height: int,
                   x_range: tuple, y_range: tuple, nodes: int = 6,
                   plane_z: float = 0.0) -> np.ndarray:
    """Pixel averages (height, width) of rho/pi * L * E over the plane z = plane_z.

    Pixel (row j, column i) covers x in x_range split into ``width`` columns (column 0 at
    x_range[0]) and y in y_range split into ``height`` rows (row 0 at y_range[0]): pass the
    ranges in the order the camera maps them (e.g. y_range=(top, bottom)).
    """
    if nodes < 1:
        raise ValueError(f"nodes must be >= 1, got {nodes}")
    g, w = np.polynomial.legendre.leggauss(nodes)
    g, w = 0.5 * (g + 1.0), 0.5 * w                     # on [0, 1]
    xs = x_range[0] + (np.arange(width)[:, None] + g[None, :]) * \
        ((x_range[1] - x_range[0]) / width)                # (W, n)
    ys = y_range[0] + (np.arange(height)[:, None] + g[None, :]) * \
        ((y_range[1] - y_range[0]) / height)               # (H, n)
    verts = np.asarray(vertices, dtype=np.float64)
    out = np.empty((height, width))
    normal = np.array([0.0, 0.0, 1.0])
    for j in range(height):
        px = np.empty((width, nodes, nodes, 3))
        px[..., 0] = xs[:, :, None]
        px[..., 1] = ys[j][None, None, :]
        px[..., 2] = plane_z
        e = polygon_irradiance(verts, px, normal)         # (W, n, n)
        out[j] = np.einsum("wab,a,b->w", e, w, w)
    return albedo / np.pi * radiance * out
