"""Exact pixel averages of the circular zone plate f = (1 + cos(k r^2)) / 2.

cos(k (dx^2 + dy^2)) = Re(exp(i k dx^2) exp(i k dy^2)) and a pixel is a product of two unit
intervals, so the pixel average separates: 1/2 + Re(F(column) F(row)) / 2, where
F = int_{d1}^{d2} exp(i k t^2) dt over the pixel's edges d = e - c relative to the centre:
a difference of Fresnel integrals. A whole image needs W + H + 2 edge terms and one outer
product.

Formulation. The plain route, scipy.special.fresnel at tau = sqrt(2k/pi) d, subtracts two
values near (1 + i)/2 and, worse, forms the phase pi tau^2 / 2 inside from a rounded tau:
at the corners of a 4096 px image that phase (~3200 rad) is off by ~1e-12 rad and the
pixel integral by ~6e-13. Here the phase is taken out: for x >= 0

    int_x^inf exp(i t^2) dt = exp(i x^2) G(x),  G(x) = (sqrt(pi)/2) e^{i pi/4} w(e^{i pi/4} x),

with w the Faddeeva function (scipy.special.wofz; erfc(z) = exp(-z^2) w(iz)). G varies
slowly (|G| ~ 1/(2x)) and w carries no large phase; the phase k d^2 is reduced modulo 2 pi
in exact decimal arithmetic (d^2 is an exact quarter-integer). Then, with
P(d) = int_0^d = sign(d) (G(0) - exp(i k d^2) G(sqrt(k)|d|)) / sqrt(k), a pixel is
P(d2) - P(d1), and on one side of the centre the G(0) terms cancel algebraically. Near the
centre, where the phase turns by less than 2 pi per pixel, the two edge terms are O(1)
values that would cancel, so there the pixel is integrated by 16-node Gauss-Legendre
quadrature of exp(i k d1^2) exp(i k t (2 d1 + t)) instead (exact first factor, small second
phase). Against 50-digit mpmath the 1D integrals are within 1e-15 absolute for W from 1 to
8192 and k up to pi (measured), so pixel averages are within ~1e-15.
"""

from __future__ import annotations

import math
from decimal import Decimal, localcontext

import numpy as np
from scipy.special import wofz

from ..patterns import check_size, zoneplate_k

# 2 pi to 64 digits: the phase reduction below needs k / (2 pi) to ~40 digits.
_TWO_PI = Decimal("6.283185307179586476925286766559005768394338798750211641949889185")
_EIGHTH_TURN = complex(math.sqrt(0.5), math.sqrt(0.5))       # e^{i pi / 4}
_G0 = 0.5 * math.sqrt(math.pi) * _EIGHTH_TURN                 # G(0) = int_0^inf e^{it^2} dt


def _tail(x: np.ndarray) -> np.ndarray:
    """G(x) = exp(-i x^2) int_x^inf exp(i t^2) dt for x >= 0."""
    return 0.5 * math.sqrt(math.pi) * _EIGHTH_TURN * wofz(_EIGHTH_TURN * x)


def _edge_phases(twice_d: np.ndarray, k: float) -> np.ndarray:
    """exp(i k d^2) for d = twice_d / 2 (integers twice_d), phase reduced exactly."""
    with localcontext() as ctx:
        ctx.prec = 60
        rate = Decimal(k) / (4 * _TWO_PI)                     # turns per unit of (2d)^2
        turns = [float((rate * (int(m) * int(m))) % 1) for m in twice_d]
    return np.exp(2j * math.pi * np.asarray(turns))


def _gauss_legendre(nodes: int) -> tuple[np.ndarray, np.ndarray]:
    t, w = np.polynomial.legendre.leggauss(nodes)
    return 0.5 * (t + 1.0), 0.5 * w


# Below this phase slope (rad per px) a pixel is integrated by Gauss-Legendre quadrature;
# with 16 nodes its error on exp(i phi) over a unit interval, |phi'| <= 2 pi, is < 1e-18.
_SLOW = 2.0 * math.pi
_NODES, _WEIGHTS = _gauss_legendre(16)


def axis_integrals(n: int, k: float) -> np.ndarray:
    """int_{e}^{e+1} exp(i k (x - n/2)^2) dx for e = 0 .. n-1 (complex, length n)."""
    twice_d = 2 * np.arange(n + 1, dtype=np.int64) - n       # edges, doubled: exact
    d = 0.5 * twice_d.astype(np.float64)
    phase = _edge_phases(twice_d, k)
    lo, hi = slice(0, n), slice(1, n + 1)
    out = np.empty(n, dtype=np.complex128)

    # Where the phase turns slowly (near the centre), the edge terms below are O(1) values
    # that cancel: integrate exp(i k (d1 + t)^2) = exp(i k d1^2) exp(i k t (2 d1 + t))
    # directly instead, the first factor exact, the second a small phase.
    slope = 2.0 * k * np.maximum(np.abs(d[lo]), np.abs(d[hi]))
    slow = slope <= _SLOW
    d1 = d[lo][slow][:, None]
    inner = np.exp(1j * k * _NODES * (2.0 * d1 + _NODES)) @ _WEIGHTS
    out[slow] = phase[lo][slow] * inner

    # Elsewhere: P(d2) - P(d1) with P(d) = sign(d) (G(0) - exp(i k d^2) G(sqrt(k)|d|)) / sqrt(k);
    # on one side of the centre the G(0) terms cancel algebraically, leaving two edge
    # terms of size ~ 1 / (2 k |d|) each.
    fast = ~slow
    sign = np.where(d >= 0, 1.0, -1.0)
    edge = phase * _tail(math.sqrt(k) * np.abs(d))
    s1, s2, e1, e2 = sign[lo][fast], sign[hi][fast], edge[lo][fast], edge[hi][fast]
    out[fast] = ((s2 - s1) * _G0 - s2 * e2 + s1 * e1) / math.sqrt(k)
    return out


def zoneplate(width: int, height: int, k: float | None = None) -> np.ndarray:
    """Exact pixel averages of the zone plate of ``lowdisc.patterns.zoneplate``.

    float64 array of shape (height, width), values in [0, 1]; ``k`` defaults to pi / width.
    """
    width, height = check_size("width", width), check_size("height", height)
    k = zoneplate_k(width, k)
    columns = axis_integrals(width, k)
    rows = axis_integrals(height, k)
    average_cos = (rows[:, None] * columns[None, :]).real
    # |Re(F_x F_y)| <= 1 holds exactly; rounding may step past it by an ulp.
    return np.clip(0.5 + 0.5 * average_cos, 0.0, 1.0)
