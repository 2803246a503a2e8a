"""Light sampling geometry: solid-angle sampling of spherical triangles and rectangles.

- ``spherical_triangle``: Arvo (1995) made robust, its inverse, the area-sampling fallback.
- ``spherical_rectangle``: Urena, Fajardo and King (2013) made robust, its inverse, the
  area-sampling fallback.
- ``polygon_irradiance``: Lambert's closed form for the irradiance from a polygon (exact
  references for the plane-under-a-light scenes).
- ``vector_math``: the float and vector operations numpy and Dr.Jit spell differently.
- ``light_shapes``: one record per light shape (triangle, rectangle) built on the two
  samplers, which ``lowdisc_direct`` loops over; its densities are Dr.Jit kernel code.

Every sampling function runs on numpy arrays (float64, vectors on the last axis) and, by
the same code, on Dr.Jit arrays (``Array3f``/``mi.Vector3f``, ``Point2f``) inside Mitsuba
kernels, symbolic loops included. A pdf of 0 marks a lane with nothing to sample.
"""

from .polygon_irradiance import polygon_irradiance
from .spherical_rectangle import (invert_spherical_rectangle, sample_rectangle,
                                  sample_rectangle_area, sample_spherical_rectangle,
                                  spherical_rectangle_solid_angle)
from .spherical_triangle import (invert_spherical_triangle, sample_spherical_triangle,
                                 sample_triangle, sample_triangle_area,
                                 spherical_triangle_solid_angle)

__all__ = ["spherical_triangle_solid_angle", "sample_spherical_triangle",
           "invert_spherical_triangle", "sample_triangle_area", "sample_triangle",
           "spherical_rectangle_solid_angle", "sample_spherical_rectangle",
           "invert_spherical_rectangle", "sample_rectangle_area", "sample_rectangle",
           "polygon_irradiance"]
