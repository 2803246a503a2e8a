"""Exact irradiance from a uniform Lambertian polygon: Lambert's closed form, horizon-clipped.

For a polygon of unit radiance seen from a point x with unit normal n, the irradiance is
its projected solid angle (Lambert 1760; see Arvo 1995, "Applications of irradiance
tensors to the simulation of non-Lambertian phenomena", eq. for the vector irradiance):

    E = 1/2 * sum_i theta_i (n . g_i),

over the edges (v_i, v_i+1) of the polygon as seen from x, with theta_i the angle the edge
subtends and g_i the unit normal of the plane through x and the edge,
g_i = normalize((v_i - x) x (v_i+1 - x)). The sum is a contour integral (Stokes), so it
counts only the part of the polygon above the tangent plane if the polygon is first
clipped to the half-space n . (p - x) >= 0; we clip edge by edge (Sutherland-Hodgman),
and the new edges on the horizon contribute their signed angle about n. The polygon's
orientation only flips the sign; E is returned non-negative, whichever side faces x (a
one-sided emitter facing away contributes 0: that check is the caller's).

numpy float64, vectorised over shading points. This is the reference for scenes such as
"a diffuse plane under a large triangle light".
"""

from __future__ import annotations

import numpy as np


def _edge_term(p, q, n):
    """theta(p, q) n . normalize(p x q), robust: atan2 of |p x q| and p . q."""
    cr = np.cross(p, q)
    length = np.linalg.norm(cr, axis=-1)
    theta = np.arctan2(length, np.einsum("...i,...i->...", p, q))
    with np.errstate(invalid="ignore", divide="ignore"):
        cosine = np.where(length > 0, np.einsum("...i,...i->...", cr, n) / length, 0.0)
    return theta * cosine


def polygon_irradiance(vertices, shading_point, normal):
    """Irradiance at ``shading_point`` (normal ``normal``) from a unit-radiance polygon.

    vertices: (V, 3), V >= 3, a planar simple polygon in either winding. shading_point and
    normal: (..., 3), broadcast together; normal need not be unit. Returns (...) float64,
    >= 0, the projected solid angle of the polygon's part above the tangent plane (pi for
    a polygon that covers the whole upper hemisphere).
    """
    verts = np.asarray(vertices, dtype=np.float64)
    if verts.ndim != 2 or verts.shape[1] != 3 or len(verts) < 3:
        raise ValueError(f"vertices must have shape (V, 3) with V >= 3, got {verts.shape}")
    x = np.asarray(shading_point, dtype=np.float64)
    n = np.asarray(normal, dtype=np.float64)
    for name, a in (("shading_point", x), ("normal", n)):
        if a.ndim == 0 or a.shape[-1] != 3:
            raise ValueError(f"{name} must have shape (..., 3), got {a.shape}")
    batch = np.broadcast_shapes(x.shape[:-1], n.shape[:-1])
    x = np.broadcast_to(x, batch + (3,))
    length = np.linalg.norm(n, axis=-1, keepdims=True)
    if np.any(length == 0):
        raise ValueError("normal must be non-zero")
    n = np.broadcast_to(n / length, batch + (3,))

    rel = verts[(slice(None),) + (None,) * len(batch)] - x        # (V, *batch, 3)
    height = np.einsum("v...i,...i->v...", rel, n)               # (V, *batch)
    above = height > 0
    count = len(verts)
    total = np.zeros(batch)
    pending = np.zeros(batch + (3,))        # last exit point, waiting for its entry
    has_pending = np.zeros(batch, dtype=bool)
    # Two passes over the edges: every exit meets the next entry in polygon order, also
    # across the wrap; horizon edges are added only in the second pass, so once each.
    for k in range(2 * count):
        i, j = k % count, (k + 1) % count
        p, q = rel[i], rel[j]
        hp, hq = height[i], height[j]
        crosses = above[i] != above[j]
        with np.errstate(invalid="ignore", divide="ignore"):
            t = np.where(crosses, hp / (hp - hq), 0.0)
        cut = p + t[..., None] * (q - p)
        if k < count:
            # the edge's part above the horizon: all of it, or from/to the crossing
            start = np.where(above[i][..., None], p, cut)
            end = np.where(above[j][..., None], q, cut)
            keep = above[i] | above[j]
            total += np.where(keep, _edge_term(start, end, n), 0.0)
        exits = above[i] & ~above[j]
        enters = ~above[i] & above[j]
        if k >= count:
            # horizon edge from the pending exit to this entry: signed angle about n
            close = enters & has_pending
            total += np.where(close, _edge_term(pending, cut, n), 0.0)
        pending = np.where(exits[..., None], cut, pending)
        has_pending = (has_pending | exits) & ~(enters & (k >= count))
    return 0.5 * np.abs(total)
