"""Exact pixel averages of the analytic test patterns of ``lowdisc.patterns``.

Each function returns a float64 array indexed [row, column]: entry (j, i) is the average of
the pattern over the pixel square [i, i+1] x [j, j+1] (x = column, y = row downward). They
replace the paper's jittered 256-sample reference (Doi, Yamaguchi and Chiba 1997, section
4) by closed forms: Fresnel integrals for the zone plate (``zoneplate``), exact area
coverage for the diagonal grid (``diagonal_grid``). numpy and scipy only: no Mitsuba.
"""

from .diagonal_grid import diagonal_grid
from .zoneplate import zoneplate

__all__ = ["zoneplate", "diagonal_grid"]
