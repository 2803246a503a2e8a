"""Light shapes: one record per kind of light primitive that ``lowdisc_direct`` samples.

A ``LightShape`` says everything the integrator needs about one kind of primitive: which
Mitsuba shapes it takes and how they split into primitives, how a Mitsuba hit maps to a
primitive, its sampler (solid angle where float32 is trusted, area elsewhere), its solid
angle and that trusted range, the area density of the fallback, the light technique's
density for MIS, and a hit test (whether a ray from a shading point meets a primitive;
the conformance tests check samples and densities against it), and its corners for
projected-solid-angle sampling (``sample_projected``/``pdf_projected``, density
cos(theta) / PSA about the receiver's normal). The integrator loops over
the records of the shapes a scene has wherever a kind matters, and each lane takes its
own primitive's result, for any number of kinds; so another shape (projected-solid-angle
sampling, a disk) is another record (``register_light_shape``), not another branch.

Every primitive is three vectors p0, e1, e2 (a triangle p0, p0 + e1, p0 + e2; a rectangle
p0 + s e1 + t e2, edges perpendicular), stored per primitive in the integrator's float32
tables. The maps are ``spherical_triangle``'s and ``spherical_rectangle``'s, unchanged.
Unlike the rest of this package, ``area_density``, ``pdf`` and ``hit`` take Dr.Jit vectors
only: they are the integrator's kernel code, whose float32 operations (``dr.cross``,
``dr.normalize``) the renders were validated with; ``sample`` and ``solid_angle`` also take
numpy, as their modules do. ``claims`` and ``primitives`` read Mitsuba shapes.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, NamedTuple

import numpy as np

from . import projected_solid_angle as psa
from . import spherical_rectangle as srect
from . import spherical_triangle as stri
from . import vector_math as vm


class Primitives(NamedTuple):
    """One Mitsuba shape's light primitives, host-side float64 arrays of P rows."""
    p0: np.ndarray          # (P, 3)
    e1: np.ndarray          # (P, 3)
    e2: np.ndarray          # (P, 3)
    normal: np.ndarray      # (P, 3) unit face normals, flipped as the shape's
    share: np.ndarray       # (P,) probability of each primitive within its shape
    # (P, 3, 3) the shading normals at p0, p0 + e1, p0 + e2 (Mitsuba's vertex normals,
    # flipped as the shape's), interpolated at a sampled point as Mitsuba interpolates
    # them at a hit: an area emitter lights the side its shading normal faces. None: the
    # face normal everywhere (a mesh without vertex normals)
    vertex_normals: np.ndarray | None = None


@dataclass(frozen=True)
class LightShape:
    """A kind of light primitive; see the module docstring.

    ``sample(p0, e1, e2, x, u, strategy)`` returns (direction, pdf, distance,
    used_solid_angle) as ``spherical_triangle.sample_triangle`` does, applying
    ``trusted`` to ``solid_angle`` itself; ``pdf`` repeats that rule, so a sample's density
    and the density MIS gives its direction are the same.
    """
    name: str
    kind_id: int                        # the integrator's per-primitive tag (UInt32)
    description: str                    # what it takes, for error messages
    claims: Callable                    # (Mitsuba shape) -> bool
    primitives: Callable                # (Mitsuba shape) -> Primitives
    single_primitive: bool              # all of a shape's Mitsuba faces are one primitive
    sample: Callable                    # (p0, e1, e2, x, u, strategy) -> 4-tuple
    solid_angle: Callable               # (p0, e1, e2, x) -> omega
    trusted: Callable                   # (omega, double) -> mask
    area_fraction: float                # area / |e1 x e2|
    inside: Callable                    # (s, t, tolerance) -> mask, p0 + s e1 + t e2
    # the corners of a convex primitive, in order, (p0, e1, e2) -> list of points: what
    # projected-solid-angle sampling needs; None: that mode samples it by solid angle
    corners: Callable = None

    def sample_projected(self, p0, e1, e2, x, normal, u):
        """(direction, pdf, distance, used_psa): density cos(theta) / PSA about the
        receiver's ``normal`` (``sampling.projected_solid_angle``) where ``psa_trusted``,
        else ``sample`` (solid angle, or area) with its own density; the rule depends on
        the geometry only, and ``pdf_projected`` repeats it."""
        fb_dir, fb_pdf, fb_dist, _ = self.sample(p0, e1, e2, x, u)
        if self.corners is None:
            return fb_dir, fb_pdf, fb_dist, vm.false_like(fb_pdf)
        verts = [c - x for c in self.corners(p0, e1, e2)]
        direction, pdf, omega_p = psa.sample_projected_polygon(verts, normal, u)
        used = (pdf > 0) & psa.psa_trusted(omega_p, vm.is_double(omega_p))
        n2 = vm.cross(e1, e2)
        along = vm.dot(n2, direction)
        dist = vm.abs_(vm.select(along != 0, vm.dot(n2, p0 - x)
                                 / vm.select(along != 0, along, 1.0), 0.0))
        return (vm.select(used, direction, fb_dir), vm.select(used, pdf, fb_pdf),
                vm.select(used, dist, fb_dist), used)

    def pdf_projected(self, p0, e1, e2, x, normal, point):
        """Density in solid angle that ``sample_projected`` gives the direction x ->
        point (on the primitive)."""
        import drjit as dr
        fallback = self.pdf(p0, e1, e2, x, point)
        if self.corners is None:
            return fallback
        verts = [c - x for c in self.corners(p0, e1, e2)]
        omega_p = psa.projected_solid_angle(verts, normal)
        used = psa.psa_trusted(omega_p, vm.is_double(omega_p)) & (omega_p > 0)
        density = psa.pdf_direction(omega_p, normal, dr.normalize(point - x))
        return dr.select(used, density, fallback)

    def area_density(self, p0, e1, e2, x, point):
        """Solid-angle density of uniform area sampling for the direction x -> point."""
        import drjit as dr
        n2 = dr.cross(e1, e2)
        area = dr.norm(n2) * self.area_fraction
        d = point - x
        dist2 = dr.squared_norm(d)
        cos_l = dr.abs(dr.dot(dr.normalize(n2), dr.normalize(d)))
        return dr.select(cos_l > 0, dist2 / (area * cos_l), 0.0)

    def pdf(self, p0, e1, e2, x, point):
        """Density in solid angle that ``sample`` gives the direction x -> point (on the
        primitive): 1 / solid angle where trusted, the area density elsewhere."""
        import drjit as dr
        omega = self.solid_angle(p0, e1, e2, x)
        trusted = self.trusted(omega, vm.is_double(omega))
        solid = dr.select(omega > 0, 1.0 / omega, 0.0)
        return dr.select(trusted & (omega > 0), solid, self.area_density(p0, e1, e2, x, point))

    def hit(self, p0, e1, e2, x, direction, tolerance=0.0):
        """(hit, distance): does the ray x + t direction, t > 0, meet the primitive?

        ``tolerance`` widens the primitive by that fraction of its edges (samples on an
        edge, rounded)."""
        import drjit as dr
        n = dr.cross(e1, e2)
        along = dr.dot(n, direction)
        t = dr.select(along != 0, dr.dot(n, p0 - x) / dr.select(along != 0, along, 1.0), 0.0)
        s, r = plane_coordinates(x + direction * t - p0, e1, e2)
        return (t > 0) & self.inside(s, r, tolerance), t


def plane_coordinates(q, e1, e2):
    """(s, r) with q = s e1 + r e2, for q in the plane of e1 and e2 (Dr.Jit vectors): the
    2 x 2 normal equations; (0, 0) where e1 and e2 are parallel (a degenerate primitive,
    which ``hit`` never meets and the light technique never picks)."""
    import drjit as dr
    g11, g12, g22 = dr.dot(e1, e1), dr.dot(e1, e2), dr.dot(e2, e2)
    b1, b2 = dr.dot(q, e1), dr.dot(q, e2)
    det = g11 * g22 - g12 * g12
    inv = dr.select(det != 0, 1.0 / dr.select(det != 0, det, 1.0), 0.0)
    return (g22 * b1 - g12 * b2) * inv, (g11 * b2 - g12 * b1) * inv


def mesh_arrays(shape):
    """A Mitsuba mesh's vertices (V, 3), faces (F, 3) and unit face normals (F, 3),
    flipped where the shape flips its normals (Mitsuba's geometric normal)."""
    v = np.array(shape.vertex_positions_buffer(), dtype=np.float64).reshape(-1, 3)
    f = np.array(shape.faces_buffer(), dtype=np.int64).reshape(-1, 3)
    flip = -1.0 if shape.has_flipped_normals() else 1.0
    face_n = np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]]) * flip
    face_n /= np.maximum(np.linalg.norm(face_n, axis=1, keepdims=True), 1e-300)
    return v, f, face_n


def face_vertex_normals(shape, f):
    """(F, 3, 3) the vertex normals of each face's corners, flipped where the shape flips
    its normals, or None for a mesh without vertex normals. Mitsuba's shading normal at
    a hit is their barycentric interpolation, normalised (the face normal without them),
    and an area emitter lights the side it faces, whatever the winding says: a mirrored
    transform or an exported mesh may wind its faces against its normals."""
    if not shape.has_vertex_normals():
        return None
    n = np.array(shape.vertex_normals_buffer(), dtype=np.float64).reshape(-1, 3)
    return n[f] * (-1.0 if shape.has_flipped_normals() else 1.0)


def _is_mesh_of_type(shape, type_name: str) -> bool:
    import mitsuba as mi
    return shape.is_mesh() and int(shape.shape_type()) == int(getattr(mi.ShapeType, type_name))


# ---------------------------------------------------------------------------------------
# triangles (Arvo 1995): every face of a triangle mesh

def _triangle_primitives(shape) -> Primitives:
    v, f, face_n = mesh_arrays(shape)
    a, b, c = v[f[:, 0]], v[f[:, 1]], v[f[:, 2]]
    area = 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1)
    return Primitives(a, b - a, c - a, face_n, area / area.sum(),
                      face_vertex_normals(shape, f))


def _triangle_sample(p0, e1, e2, x, u, strategy="solid_angle"):
    return stri.sample_triangle(p0, p0 + e1, p0 + e2, x, u, strategy)


def _triangle_solid_angle(p0, e1, e2, x):
    return stri.spherical_triangle_solid_angle(p0 - x, p0 + e1 - x, p0 + e2 - x)


def _in_triangle(s, t, tolerance):
    return (s >= -tolerance) & (t >= -tolerance) & (s + t <= 1.0 + tolerance)


TRIANGLE = LightShape(
    name="triangle", kind_id=0, description="triangle meshes",
    claims=lambda shape: _is_mesh_of_type(shape, "Mesh"),
    primitives=_triangle_primitives, single_primitive=False, sample=_triangle_sample,
    solid_angle=_triangle_solid_angle, trusted=stri.solid_angle_trusted, area_fraction=0.5,
    inside=_in_triangle, corners=lambda p0, e1, e2: [p0, p0 + e1, p0 + e2])


# ---------------------------------------------------------------------------------------
# rectangles (Urena et al. 2013): Mitsuba's rectangle shape, one primitive

def _rectangle_primitives(shape) -> Primitives:
    v, _, face_n = mesh_arrays(shape)
    # Mitsuba 3.9 meshes a rectangle as 4 vertices, 2 triangles: v0 + s ex + t ey.
    corner, ex, ey = v[0], v[1] - v[0], v[2] - v[0]
    if not np.allclose(v[3], corner + ex + ey, atol=1e-6 * np.abs(v).max()) or \
            abs(np.dot(ex, ey)) > 1e-5 * np.linalg.norm(ex) * np.linalg.norm(ey):
        raise ValueError(
            f"lowdisc_direct: emitter shape {shape.id()!r} is a sheared rectangle (its "
            "to_world makes its edges non-perpendicular), which solid-angle and "
            "projected-solid-angle sampling do not take (they sample rectangles with "
            "perpendicular edges); use light_sampling='area', or a triangle mesh of the "
            "same shape")
    # a rectangle's four vertex normals are one (its to_world applied to +z as a normal)
    corners = face_vertex_normals(shape, np.array([[0, 1, 2]]))
    return Primitives(corner[None], ex[None], ey[None], face_n[:1], np.ones(1), corners)


def _in_rectangle(s, t, tolerance):
    return ((s >= -tolerance) & (s <= 1.0 + tolerance)
            & (t >= -tolerance) & (t <= 1.0 + tolerance))


RECTANGLE = LightShape(
    name="rectangle", kind_id=1, description="rectangles",
    claims=lambda shape: _is_mesh_of_type(shape, "Rectangle"),
    primitives=_rectangle_primitives, single_primitive=True, sample=srect.sample_rectangle,
    solid_angle=srect.spherical_rectangle_solid_angle, trusted=srect.solid_angle_trusted,
    area_fraction=1.0, inside=_in_rectangle,
    corners=lambda p0, e1, e2: [p0, p0 + e1, p0 + e1 + e2, p0 + e2])


# ---------------------------------------------------------------------------------------
# the registry

LIGHT_SHAPES: tuple = (TRIANGLE, RECTANGLE)


def register_light_shape(shape: LightShape) -> None:
    """Add ``shape`` to ``LIGHT_SHAPES``, ahead of the others: a Mitsuba shape goes to the
    first record that claims it, so a new record may take over some of an older one's
    shapes. Names and kind ids must be new."""
    global LIGHT_SHAPES
    if not isinstance(shape.kind_id, int) or not 0 <= shape.kind_id < 2 ** 32:
        raise ValueError(f"light shape {shape.name!r}: kind_id must be a UInt32, got "
                         f"{shape.kind_id!r}")
    for other in LIGHT_SHAPES:
        if other.name == shape.name or other.kind_id == shape.kind_id:
            raise ValueError(f"light shape {shape.name!r} (kind {shape.kind_id}) clashes "
                             f"with the registered {other.name!r} (kind {other.kind_id})")
    LIGHT_SHAPES = (shape,) + LIGHT_SHAPES


def claiming(shape):
    """The first registered record that takes Mitsuba shape ``shape``, or None."""
    return next((record for record in LIGHT_SHAPES if record.claims(shape)), None)


def supported() -> str:
    """What the registered records take, in words ("triangle meshes and rectangles")."""
    words = [record.description for record in LIGHT_SHAPES]
    return words[0] if len(words) == 1 else ", ".join(words[:-1]) + " and " + words[-1]
