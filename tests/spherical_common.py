"""Helpers shared by the spherical-triangle and spherical-rectangle tests: float32 and
float64 inputs for the numpy and Dr.Jit forms, tolerances, and u grids with the edges."""

import numpy as np
from conftest import jit_types

_jit = jit_types()
Array2f, Array3f, Float, UInt32 = _jit.Array2f, _jit.Array3f, _jit.Float, _jit.UInt32

ONE_F32 = float(np.nextafter(np.float32(1), np.float32(0)))   # largest float32 below 1
ONE_F64 = float(np.nextafter(1.0, 0.0))
# Directions may lie outside the shape by rounding only: float64 by 1e-13 rad, float32 by
# 3e-7 rad (5 ulps of a unit vector; experiments/measure_spherical_thresholds.py saw at
# most 2.1e-7 rad (triangles) and 1.0e-7 rad (rectangles) in float32 in the trusted range).
EDGE_TOL = {"f64": 1e-13, "f32": 3e-7}
# pdf = 1/Omega: relative to the float64 solid angle of the same input floats.
PDF_RTOL = {"f64": 1e-12, "f32": 2e-6}
PRECISIONS = ("f64", "f32")


def jit3(a):
    a = np.asarray(a, np.float32).reshape(-1, 3)
    return Array3f(Float(a[:, 0]), Float(a[:, 1]), Float(a[:, 2]))


def jit2(u):
    u = np.asarray(u, np.float32).reshape(-1, 2)
    return Array2f(Float(u[:, 0]), Float(u[:, 1]))


def host(v):
    """numpy float64 with the vector on the last axis, from numpy or Dr.Jit results."""
    a = np.asarray(v, dtype=np.float64)
    return a.T if type(v).__module__.startswith("drjit") and a.ndim == 2 else a


def as_inputs(precision, *arrays):
    """float32-rounded inputs; numpy float64 copies of them or Dr.Jit arrays."""
    arrays = [np.asarray(a, np.float32) for a in arrays]
    if precision == "f64":
        return [a.astype(np.float64) for a in arrays]
    return [jit3(a) if a.shape[-1] == 3 else jit2(a) for a in arrays]


def exact(*arrays):
    """The float32-rounded inputs in float64: the geometry every check refers to."""
    return [np.asarray(a, np.float32).astype(np.float64) for a in arrays]


def u_grid_with_edges(n, seed):
    """n random u in [0,1)^2 (float32) after the corners, edges and near-edges of the square."""
    rng = np.random.default_rng(seed)
    edges = [[0, 0], [0, ONE_F32], [ONE_F32, 0], [ONE_F32, ONE_F32], [0, 0.5], [ONE_F32, 0.5],
             [0.5, 0], [0.5, ONE_F32], [1e-7, 0.5], [0.5, 1e-7]]
    return np.concatenate([edges, rng.random((n, 2))]).astype(np.float32)
