"""Tests of lowdisc.metrics.nets: (t, m, d)-nets, N-rooks sets and stratification.

Positive cases come from theory (Sobol' in base 2 is a (0, 2)-sequence in its first two
dimensions, so every aligned block of 2^m points is a (0, m, 2)-net, and scrambling that
permutes digits nestedly keeps it; good lattice points with gcd(g, N) = 1 are N-rooks);
negative cases are sets built by hand to break a property, each in a stated way.
"""

import math

import numpy as np
import pytest

from lowdisc.metrics import is_n_rooks, is_net, is_stratified, net_defects
from lowdisc.sequences import sobol


def radical_inverse_fraction(i: np.ndarray, base: int, m: int) -> np.ndarray:
    """Phi_base(i) for i < base^m, as one correctly rounded division r / base^m."""
    r = np.zeros_like(i)
    q = i.copy()
    for _ in range(m):
        r = r * base + q % base
        q //= base
    return r / base ** m


def glp(n: int, g: int) -> np.ndarray:
    """Good lattice points (k/N, {k g / N}), k = 0..N-1 (the paper's section 3)."""
    k = np.arange(n)
    return np.stack([k / n, (k * g % n) / n], axis=1)


# --- nets ---------------------------------------------------------------------------------

@pytest.mark.parametrize("m", range(0, 13))
def test_sobol_prefixes_are_nets(m):
    assert net_defects(sobol.points(1 << m, 2), m) == []


@pytest.mark.parametrize("scramble", ["owen", "xor"])
@pytest.mark.parametrize("m", [1, 4, 7, 10, 12])
def test_scrambled_sobol_prefixes_are_nets(scramble, m):
    for seed in range(4):
        assert is_net(sobol.points(1 << m, 2, scramble=scramble, seed=seed), m)


@pytest.mark.parametrize("m,block", [(3, 5), (6, 1), (8, 3)])
def test_aligned_sobol_blocks_are_nets(m, block):
    # A (0, 2)-sequence: every block [k 2^m, (k+1) 2^m) is a net, not only the first.
    assert is_net(sobol.points(1 << m, 2, start=block << m), m)


@pytest.mark.parametrize("m", range(1, 11))
def test_sobol_in_three_dimensions_is_a_1_m_3_net(m):
    # Sobol's t-value is the sum of (degree - 1) of its polynomials: x, x + 1, x^2 + x + 1
    # for the first three dimensions, so t = 0 + 0 + 1 = 1.
    assert is_net(sobol.points(1 << m, 3), m, t=1)


@pytest.mark.parametrize("base,m", [(2, 6), (3, 1), (3, 4), (5, 3), (7, 2)])
def test_hammersley_is_a_net_in_its_base(base, m):
    n = base ** m
    i = np.arange(n)
    points = np.stack([i / n, radical_inverse_fraction(i, base, m)], axis=1)
    assert is_net(points, m, base=base)


def test_every_net_is_a_net_with_larger_t():
    points = sobol.points(256, 2)
    assert all(is_net(points, 8, t=t) for t in range(9))


def test_a_t1_net_that_is_not_a_t0_net():
    # Each half of each axis holds 2 of the 4 points, but the quadrant [0,1/2)^2 holds 2
    # and the quarter columns / rows [0,1/4) hold 2: shapes (2,0), (1,1), (0,2) all fail.
    points = np.array([(0.1, 0.1), (0.2, 0.2), (0.6, 0.6), (0.7, 0.7)])
    assert is_net(points, 2, t=1)
    assert net_defects(points, 2, t=0) == [(0, 2), (1, 1), (2, 0)]


def test_random_points_are_not_nets():
    rng = np.random.default_rng(2)
    for m in (3, 6, 10):
        assert not is_net(rng.random((1 << m, 2)), m)


def test_moving_one_point_breaks_the_net_only_when_it_leaves_its_cell():
    m = 8
    points = sobol.points(1 << m, 2, scramble="owen", seed=9)
    # Within the 2^-m x 2^-m square at its corner the point stays in every elementary
    # interval it was in: still a net.
    inside = points.copy()
    inside[17] = np.floor(inside[17] * 2 ** m) / 2 ** m + 0.5 * 2.0 ** -m
    assert is_net(inside, m)
    # Swapping one coordinate between two points keeps every row / column count but
    # breaks the intervals of mixed shape.
    swapped = points.copy()
    swapped[[3, 200], 1] = swapped[[200, 3], 1]
    defects = net_defects(swapped, m)
    assert (0, m) not in defects and (m, 0) not in defects and defects
    # Moving one point out of the cell it had in some shapes: in a net, each shape in
    # which its cell changes now has one interval with 2 points and one with none, and
    # every other shape is untouched. The expected list comes from the moved point alone.
    rng = np.random.default_rng(10)
    for _ in range(20):
        moved = points.copy()
        k = int(rng.integers(0, len(points)))
        moved[k] = rng.random(2)
        old, new = points[k], moved[k]
        expected = [(q, m - q) for q in range(m + 1)
                    if math.floor(old[0] * 2 ** q) != math.floor(new[0] * 2 ** q)
                    or math.floor(old[1] * 2 ** (m - q)) != math.floor(new[1] * 2 ** (m - q))]
        assert net_defects(moved, m) == expected
        assert is_net(moved, m) == (not expected)


def naive_defects(points, m, t, base, d):
    """Shapes with a bad count, by testing every elementary interval with comparisons.

    Interval bounds are the doubles nearest i / base^q, the convention of the module
    (exact for base 2), so points computed as such ratios sit in the intended interval.
    """
    from itertools import product
    shapes = [s for s in product(range(m - t + 1), repeat=d) if sum(s) == m - t]
    bad = []
    for shape in sorted(shapes):
        ok = True
        for corner in product(*(range(base ** q) for q in shape)):
            inside = np.ones(len(points), dtype=bool)
            for axis, (q, i) in enumerate(zip(shape, corner)):
                lo, hi = i / base ** q, (i + 1) / base ** q
                inside &= (points[:, axis] >= lo) & (points[:, axis] < hi)
            if np.count_nonzero(inside) != base ** t:
                ok = False
                break
        if not ok:
            bad.append(shape)
    return bad


@pytest.mark.parametrize("base,m,t,d", [(2, 4, 0, 2), (2, 5, 1, 2), (2, 4, 1, 3), (3, 3, 0, 2),
                                        (3, 2, 1, 3), (5, 2, 0, 2)])
def test_net_defects_match_naive_interval_counting(base, m, t, d):
    # Start from a net (Hammersley in 2D, Sobol' in base 2 and 3D) or, where we have none,
    # random points; redraw up to 3 points, on the grid i / base^m (boundary cases) or
    # anywhere, so that passing and failing shapes both occur.
    rng = np.random.default_rng(base * 100 + m * 10 + t + d)
    n = base ** m
    i = np.arange(n)
    if d == 2:
        start = np.stack([i / n, radical_inverse_fraction(i, base, m)], axis=1)
    elif base == 2:
        start = sobol.points(n, d)
    else:
        start = rng.random((n, d))
    for trial in range(12):
        p = start.copy()
        redraw = rng.integers(0, n, int(rng.integers(0, 4)))
        if trial % 2:
            p[redraw] = rng.integers(0, n, (len(redraw), d)) / n
        else:
            p[redraw] = rng.random((len(redraw), d))
        assert net_defects(p, m, t, base) == naive_defects(p, m, t, base, d)


def test_net_arguments_are_checked():
    points = sobol.points(16, 2)
    with pytest.raises(ValueError, match="base\\^m"):
        is_net(points, 3)
    with pytest.raises(ValueError, match="t must be"):
        is_net(points, 4, t=5)
    with pytest.raises(ValueError, match="base"):
        is_net(points, 4, base=1)
    with pytest.raises(ValueError, match="m must"):
        is_net(points, 4.5)
    with pytest.raises(ValueError, match="points"):
        is_net(np.ones((16, 2)), 4)


# --- N-rooks ------------------------------------------------------------------------------

@pytest.mark.parametrize("n", [16, 49, 64, 97, 100, 1000])
def test_glp_with_coprime_generator_is_n_rooks(n):
    # N = 49: 1/49 * 49 rounds below 1 in floating point; cells are bounded by the
    # doubles nearest i/N, so the point computed as 1/49 still lies in cell 1.
    generators = [g for g in range(1, n) if math.gcd(g, n) == 1][:40]
    for g in generators:
        assert is_n_rooks(glp(n, g))


def test_paper_lattices_are_n_rooks():
    assert is_n_rooks(glp(16, 7))
    assert is_n_rooks(glp(64, 13))


def test_glp_with_common_factor_is_not_n_rooks():
    # gcd(g, N) = q > 1: k g mod N takes only N/q values, so some columns are empty.
    for n, g in [(16, 2), (16, 4), (64, 6), (100, 5), (100, 15)]:
        assert not is_n_rooks(glp(n, g))


def test_sobol_is_n_rooks_and_random_is_not():
    for m in (1, 5, 12):
        assert is_n_rooks(sobol.points(1 << m, 2, scramble="owen", seed=m))
    assert not is_n_rooks(np.random.default_rng(3).random((64, 2)))


def test_latin_hypercube_in_three_dimensions():
    rng = np.random.default_rng(4)
    n = 50
    lhs = np.stack([(rng.permutation(n) + rng.random(n)) / n for _ in range(3)], axis=1)
    assert is_n_rooks(lhs)
    lhs[0, 2] = lhs[1, 2]  # two points share a slab of the third axis
    assert not is_n_rooks(lhs)


# --- strata -------------------------------------------------------------------------------

def test_jittered_points_are_stratified():
    rng = np.random.default_rng(5)
    for nx, ny, per in [(4, 8, 1), (3, 5, 2), (1, 1, 7), (7, 7, 3)]:
        i, j = np.meshgrid(np.arange(nx), np.arange(ny), indexing="ij")
        cells = np.repeat(np.stack([i.ravel(), j.ravel()], 1), per, axis=0)
        points = (cells + rng.random(cells.shape)) / (nx, ny)
        assert is_stratified(points, nx, ny)
        # Move one point into its neighbour's stratum: two strata now hold the wrong count.
        points[0, 0] = (points[0, 0] + 1 / nx) % 1 if nx > 1 else points[0, 0]
        assert is_stratified(points, nx, ny) == (nx == 1)


def test_sobol_is_stratified_on_every_dyadic_grid():
    m = 10
    points = sobol.points(1 << m, 2, scramble="owen", seed=1)
    for k in range(m + 1):
        assert is_stratified(points, 1 << k, 1 << (m - k))


def test_random_points_are_not_stratified():
    assert not is_stratified(np.random.default_rng(6).random((32, 2)), 4, 8)


def test_stratified_arguments_are_checked():
    with pytest.raises(ValueError, match="multiple of nx \\* ny"):
        is_stratified(sobol.points(10, 2), 2, 2)
    with pytest.raises(ValueError, match="nx"):
        is_stratified(sobol.points(4, 2), 0, 2)
    with pytest.raises(ValueError, match="shape"):
        is_stratified(sobol.points(4, 3), 2, 2)
