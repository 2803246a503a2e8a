"""Good lattice points: the rank-1 lattice p_k = (k/N, {k g / N}), k = 0..N-1.

A generator g with gcd(g, N) = 1 makes every coordinate a permutation of {0, 1/N, ...,
(N-1)/N}, so the set is an N-rooks pattern (Niederreiter 1992, ch. 5; the paper's section
3 uses (N, g) = (16, 7) and (64, 13)). More dimensions use Korobov's form
(k/N, {k g/N}, {k g^2/N}, ...). The set is a finite point set: changing N moves every
point, so it cannot be extended.

Words: coordinate value m/N (m = k g^d mod N) is stored as the smallest 24-bit binary
fraction not below m/N, i.e. ceil(m 2^24 / N) << 8. For N <= 2^24 = ``MAX_POINTS`` that
lies in [m/N, (m+1)/N), so the float32 (24-bit) and float64 forms put every point in its
own row and column exactly; a plain floor(m 2^32 / N) would put some points a hair below
m/N, in the neighbouring stratum, whenever N is not a power of two. For powers of two the
words are exactly m/N. Intermediates need 48 bits: numpy uint64, or Dr.Jit UInt64 of the
same backend.

Randomisation: Cranley-Patterson rotation (``"shift"``), p -> {p + u} with u uniform; in
32-bit fixed point that is a wrapping addition of one hashed word per coordinate.
``"baker"`` (Hickernell 2002) follows the shift by the tent (baker's) map
phi(x) = 1 - |2x - 1| in every coordinate. phi keeps the uniform law, so estimates stay
unbiased, and since cos(pi h phi(x)) = cos(2 pi h x), f o phi is periodic with Fourier
coefficients equal to the cosine coefficients of f: for a smooth non-periodic f they decay
like prod h_j^-2 instead of h_j^-1, and the shifted lattice's RMS error falls as
O(N^(-2 + e)) instead of O(N^-1) (Dick, Nuyens and Pillichshammer 2014, "Lattice rules
for nonperiodic smooth integrands"). On a word w (x = w / 2^32) the tent is
``tent_words``: 2w for w < 2^31, 2(2^32 - 1 - w) + 1 above, i.e. (w << 1) XOR (all ones
if the top bit is set). It is a bijection of the 2^32 words (evens from the lower half,
odds from the upper), so a uniform word stays exactly uniform, every value is below 1,
and it is within 2^-32 of phi(w / 2^32) (the midpoint of the image of the word's cell).
The
per-pixel form (``pixel_words``) gives every dimension pair the 2D lattice; pairs after
the first read it in a keyed pseudo-random order (``shuffle_index`` = ``hashing.permute_index``),
so they are stratified like the pixel position but not correlated with it.

Generators: ``best_generator(N, criterion)`` maximises the minimal toroidal distance
(``"mindist"``: the shortest nonzero vector of the lattice, by Lagrange-Gauss reduction),
minimises the exact star discrepancy (``"discrepancy"``), or minimises the Korobov-space
figure of merit of smoothness alpha = 2 (``"korobov2"``, the default under ``"baker"``),
ties to the smallest g.

Why ``korobov2`` is P_4 (Bernoulli B_4), not the B_2 sum: lowdisc scores a randomised rule
by its RMS error over shifts. With g = f o phi and L the dual lattice {h : h . p = 0 mod 1},
the mean square error of the shifted rule is sum over nonzero h in L of |g^(h)|^2 (the
Fourier coefficients of the periodic g, i.e. the cosine coefficients of f). A smooth
non-periodic f has cosine coefficients of order prod max(1, |h_j|)^-2, so the error is
that of the weighted Korobov space with r(h) = prod max(1, |h_j|)^(2 alpha), alpha = 2:
P_4 = sum over L minus {0} of prod max(1, |h_j|)^-4 = -1 + (1/N) sum_k prod_j
(1 + omega(x_kj)), omega(x) = sum over h != 0 of e^(2 pi i h x) / h^4 = -(2 pi^4 / 3) B_4(x).
(The B_2 form, alpha = 1, is the worst case of the deterministic tent-transformed rule in
the cosine space of Dick, Nuyens and Pillichshammer, whose coefficients decay only like
h^-1 in the square: a bound for rougher functions than a pixel's smooth integrand, and not
the RMS error the study measures.) It is evaluated exactly: with u(m) = m (N - m), B_4(m/N)
= u(m)^2 / N^4 - 1/30, so the only term that depends on g is the integer
S(g) = sum_k u(k)^2 u(k g mod N)^2, compared in exact integer arithmetic (float64 would
lose P_4, about N^-4, to cancellation against terms of order 1). In 2D the product weights
(gamma_1, gamma_2) scale every g-dependent term alike (1D projections of a rank-1 lattice
are the same for all g), so the choice does not depend on them: they are 1.
The search is O(N) per candidate g, O(N^2) per N, so it is bounded by
``KOROBOV_MAX_POINTS``.
"""

from __future__ import annotations

import math
import warnings
from functools import lru_cache

import numpy as np

from .. import validation
from . import arrays, hashing

MAX_POINTS = 1 << 24
# The discrepancy criterion evaluates the exact D* (an (N+1)^2 count table) of every
# candidate generator: O(N^3) in all, a few seconds at this bound (then cached).
DISCREPANCY_MAX_POINTS = 1024
# The korobov2 criterion evaluates an O(N) integer sum for each of the phi(N)/2 candidates:
# about a second at N = 4096 and a few at this bound on one core (then cached).
KOROBOV_MAX_POINTS = 1 << 14
CRITERIA = ("mindist", "discrepancy", "korobov2")
SCRAMBLES = ("none", "shift", "baker")
# the criterion a scramble searches by when neither a generator nor a criterion is given
DEFAULT_CRITERION = {"none": "mindist", "shift": "mindist", "baker": "korobov2"}
FRACTION_BITS = 24

_SHIFT_TAG = 0x1A77
_PAD_TAG = 0x1A7D


# --- validation -------------------------------------------------------------------------



def _check_n(n) -> int:
    if not validation.is_int(n) or not 1 <= n <= MAX_POINTS:
        raise ValueError(f"n (the lattice size N) must be an integer in 1..{MAX_POINTS} "
                         f"(2^24), got {n!r}")
    return int(n)


def _check_generator(generator, n: int) -> int:
    top = max(1, n - 1)
    if not validation.is_int(generator) or not 1 <= generator <= top:
        raise ValueError(f"generator must be an integer in 1..{top} for N = {n}, "
                         f"got {generator!r}")
    g = int(generator)
    if math.gcd(g, n) != 1:
        raise ValueError(f"generator must be coprime with N = {n} (gcd(g, N) = 1); "
                         f"gcd({g}, {n}) = {math.gcd(g, n)}")
    return g


def _check_criterion(criterion, n: int) -> str:
    if criterion is None:
        criterion = "mindist"
    if not isinstance(criterion, str) or criterion not in CRITERIA:
        raise ValueError(f"criterion must be one of {', '.join(map(repr, CRITERIA))}, "
                         f"got {criterion!r}")
    if criterion == "discrepancy" and n > DISCREPANCY_MAX_POINTS:
        raise ValueError(f"criterion 'discrepancy' needs N <= {DISCREPANCY_MAX_POINTS} "
                         f"(it is O(N^3)); got N = {n}: use criterion 'mindist' or an "
                         f"explicit generator")
    if criterion == "korobov2" and n > KOROBOV_MAX_POINTS:
        raise ValueError(f"criterion 'korobov2' needs N <= {KOROBOV_MAX_POINTS} (its "
                         f"search is O(N^2)); got N = {n}: use criterion 'mindist' or an "
                         f"explicit generator")
    return criterion


def criterion_for(scramble: str, criterion=None) -> str:
    """The criterion a generator search uses: ``criterion`` if given, else the scramble's
    default (``DEFAULT_CRITERION``: ``"korobov2"`` under ``"baker"``, else ``"mindist"``)."""
    _check_scramble(scramble)
    return DEFAULT_CRITERION[scramble] if criterion is None else criterion


def resolve_params(scramble: str, params: dict) -> dict:
    """The sampler's parameters completed for ``scramble``: the default criterion of the
    scramble when neither ``generator`` nor ``criterion`` is given, so that every function
    of the per-pixel form (``check_count``, ``base_words``, ``pixel_words``) searches the
    same generator (``Family.params_for`` calls it)."""
    params = dict(params)
    if "generator" not in params and "criterion" not in params and \
            criterion_for(scramble) != _check_criterion(None, 1):
        params["criterion"] = criterion_for(scramble)
    return params


def _check_scramble(scramble) -> str:
    if scramble not in SCRAMBLES:
        raise ValueError(f"scramble must be one of {', '.join(map(repr, SCRAMBLES))}, "
                         f"got {scramble!r}")
    return scramble


def coprime_generators(n: int) -> list[int]:
    """Every admissible generator of an N-point lattice: 1 <= g < N, gcd(g, N) = 1."""
    n = _check_n(n)
    if n == 1:
        return [1]
    g = np.arange(1, n, dtype=np.int64)
    return g[np.gcd(g, n) == 1].tolist()


# --- generator criteria (host side, exact integer arithmetic) ---------------------------

def _shortest_squared(n: int, gs: np.ndarray) -> np.ndarray:
    """N^2 times the squared length of the shortest nonzero vector of each lattice.

    The lattice {(a, b) in Z^2 : b = a g (mod N)} (the point set scaled by N, repeated
    periodically) has basis (1, g), (0, N); Lagrange-Gauss reduction, vectorised over the
    generators, ends with its shortest vector in ``u``. Every difference of two distinct
    points on the torus is such a vector, and for N >= 2 the shortest one is below N (the
    cell has area N), so it is the minimal toroidal distance.
    """
    gs = np.asarray(gs, dtype=np.int64)
    ux, uy = np.ones_like(gs), gs.copy()
    vx, vy = np.zeros_like(gs), np.full_like(gs, n)
    active = np.ones(gs.shape, dtype=bool)
    while np.any(active):
        uu = ux * ux + uy * uy
        vv = vx * vx + vy * vy
        swap = active & (vv < uu)
        ux, vx = np.where(swap, vx, ux), np.where(swap, ux, vx)
        uy, vy = np.where(swap, vy, uy), np.where(swap, uy, vy)
        uu = np.where(swap, vv, uu)
        dot = ux * vx + uy * vy
        mu = (2 * dot + uu) // (2 * uu)  # nearest integer to dot / uu
        active &= mu != 0
        mu = np.where(active, mu, 0)
        vx, vy = vx - mu * ux, vy - mu * uy
    return ux * ux + uy * uy


def min_toroidal_distance(n: int, generator: int) -> float:
    """Minimal distance between two points of the lattice on the unit torus (inf if N = 1)."""
    n = _check_n(n)
    g = _check_generator(generator, n)
    if n == 1:
        return math.inf
    return math.sqrt(int(_shortest_squared(n, np.array([g]))[0])) / n


def _scaled_star_discrepancy(n: int, g: int) -> int:
    """N^2 D* of the exact lattice, an integer.

    D* is a maximum over anchored boxes whose corners are point coordinates or 1: for a
    corner (i/N, j/N), closed boxes give count/N - ij/N^2 and open boxes ij/N^2 - count/N.
    ``table[i, j]`` is N times the number of points with x < i/N and y < j/N.
    """
    k = np.arange(n)
    cells = np.zeros((n + 1, n + 1), dtype=np.int32)
    cells[k + 1, (k * g) % n + 1] = n
    table = cells.cumsum(axis=0, dtype=np.int32).cumsum(axis=1, dtype=np.int32)
    area = _area_table(n)
    closed = table[1:, 1:] - area[:-1, :-1]   # box [0, i/N] x [0, j/N], i, j < N
    opened = area[1:, 1:] - table[1:, 1:]     # box [0, i/N) x [0, j/N), i, j >= 1
    return int(max(closed.max(), opened.max()))


@lru_cache(maxsize=4)
def _area_table(n: int) -> np.ndarray:
    i = np.arange(n + 1, dtype=np.int32)
    return np.outer(i, i)


def lattice_star_discrepancy(n: int, generator: int) -> float:
    """Exact star discrepancy D* of the (unrotated, exact-rational) 2D lattice."""
    n = _check_n(n)
    g = _check_generator(generator, n)
    if n > DISCREPANCY_MAX_POINTS:
        raise ValueError(f"n must be <= {DISCREPANCY_MAX_POINTS} for the exact lattice D*, "
                         f"got {n}")
    return _scaled_star_discrepancy(n, g) / n ** 2


# --- the korobov2 criterion: P_4 of the lattice, exactly (see the module doc) ----------

_LIMB = 20
_LIMB_MASK = (1 << _LIMB) - 1
_KOROBOV_CELLS = 1 << 22  # (generator, point) products summed at once: bounds memory


def _korobov_sums(n: int, gs: np.ndarray) -> list[int]:
    """S(g) = sum_k u(k)^2 u(k g mod N)^2, u(m) = m (N - m), exactly, for each g.

    u(k) u(m) < N^4 / 16 <= 2^52 for N <= 2^14 fits int64, but its square does not: it is
    split into three 20-bit limbs p = p2 2^40 + p1 2^20 + p0, and the five sums of limb
    products (each below 3 N 2^40 < 2^63) are recombined as Python integers.
    """
    k = np.arange(n, dtype=np.int64)
    u = k * (n - k)
    out = []
    rows = max(1, _KOROBOV_CELLS // max(n, 1))
    for s in range(0, len(gs), rows):
        g = np.asarray(gs[s:s + rows], dtype=np.int64)
        p = u[None, :] * u[(g[:, None] * k[None, :]) % n]
        p0, p1, p2 = p & _LIMB_MASK, (p >> _LIMB) & _LIMB_MASK, p >> (2 * _LIMB)
        sums = [(p0 * p0).sum(1), 2 * (p0 * p1).sum(1), (p1 * p1 + 2 * p0 * p2).sum(1),
                2 * (p1 * p2).sum(1), (p2 * p2).sum(1)]
        out += [sum(int(c[i]) << (_LIMB * d) for d, c in enumerate(sums))
                for i in range(len(g))]
    return out


def korobov2_figure_of_merit(n: int, generator: int) -> float:
    """P_4 of the 2D lattice (k/N, {k g/N}): sum over the nonzero dual vectors h of
    prod_j max(1, |h_j|)^-4 (unit weights), the mean square error of its shifted rule
    (after the tent: of the baker's rule) over the unit ball of the Korobov space of
    smoothness alpha = 2. Exact up to the final rounding to float64.

    With c = pi^4 / 45 (omega(0) = 2 zeta(4)), omega(m/N) = c (1 - 30 u(m)^2 / N^4), and the
    1D sums (1/N) sum_k omega(k/N) = 2 zeta(4) / N^4 = c / N^4 give
    P_4 = 2 c / N^4 + c^2 (N^9 - 60 U N^4 + 900 S) / N^9 with U = sum_m u(m)^2.
    """
    n = _check_n(n)
    g = _check_generator(generator, n)
    if n > KOROBOV_MAX_POINTS:
        raise ValueError(f"n must be <= {KOROBOV_MAX_POINTS} for the korobov2 figure of "
                         f"merit, got {n}")
    from fractions import Fraction
    c = math.pi ** 4 / 45
    big_u = sum((m * (n - m)) ** 2 for m in range(n))
    big_s = _korobov_sums(n, np.array([g]))[0]
    bracket = Fraction(n ** 9 - 60 * big_u * n ** 4 + 900 * big_s, n ** 9)
    return 2 * c / n ** 4 + c * c * float(bracket)


_CHUNK = 1 << 18  # generators reduced at once: bounds the memory of the reduction


@lru_cache(maxsize=256)
def _best_generator(n: int, criterion: str) -> int:
    gs = np.array(coprime_generators(n), dtype=np.int64)
    if criterion == "mindist":
        # g and N - g are mirror images with equal distances, so the smallest best g is
        # at most N/2 and the other half need not be reduced.
        gs = gs[2 * gs <= max(n, 2)]
        score = np.concatenate([-_shortest_squared(n, gs[s:s + _CHUNK])
                                for s in range(0, len(gs), _CHUNK)])
    elif criterion == "korobov2":
        # u(N - m) = u(m): g and N - g score alike, as for mindist; S is an exact integer,
        # min() takes the first best: the smallest g
        gs = gs[2 * gs <= max(n, 2)]
        sums = _korobov_sums(n, gs)
        return int(gs[sums.index(min(sums))])
    else:
        score = np.array([_scaled_star_discrepancy(n, int(g)) for g in gs])
    return int(gs[int(np.argmin(score))])  # argmin takes the first best: the smallest g


def best_generator(n: int, criterion: str = "mindist") -> int:
    """The generator of an N-point 2D lattice that is best by ``criterion`` (cached).

    ``"mindist"``: largest minimal toroidal distance between points (any N up to
    ``MAX_POINTS``). ``"discrepancy"``: smallest exact star discrepancy D* (N up to
    ``DISCREPANCY_MAX_POINTS``). ``"korobov2"``: smallest P_4
    (``korobov2_figure_of_merit``, N up to ``KOROBOV_MAX_POINTS``), the criterion of
    tent-transformed (``"baker"``) lattices. Ties go to the smallest g. All are 2D
    criteria; the Korobov coordinates g^2, g^3, ... of ``points(dim > 2)`` are not
    optimised.
    """
    n = _check_n(n)
    return _best_generator(n, _check_criterion(criterion, n))


def resolve_generator(n: int, generator=None, criterion=None) -> int:
    """``generator`` validated for N, or the best one by ``criterion`` (None: ``"mindist"``)
    when it is None."""
    n = _check_n(n)
    if generator is None:
        return best_generator(n, _check_criterion(criterion, n))
    _check_criterion(criterion, n)
    return _check_generator(generator, n)


# --- words ------------------------------------------------------------------------------

def coordinate_words(k, multiplier: int, n: int):
    """Words of the lattice coordinate {k a / N} (a = ``multiplier``) for indices k < N.

    Each word is ceil(m 2^24 / N) << 8 with m = k a mod N (see the module doc); k is a
    numpy uint32 array or a Dr.Jit UInt32 array, and the result is of the same kind.
    """
    a = int(multiplier) % n
    if n == 1:
        return k & 0
    if n & (n - 1) == 0:
        # N divides 2^32: the wrapping 32-bit product keeps k a mod N in its low bits,
        # and m/N is exactly m << (32 - log2 N).
        m = k if a == 1 else (k * a) & (n - 1)
        return m << (33 - n.bit_length())
    if arrays.is_jit(k):
        import drjit as dr
        wide = dr.uint64_array_t(type(k))(k)
        m = wide if a == 1 else (wide * a) % n
        return type(k)((((m << FRACTION_BITS) + (n - 1)) // n) << (32 - FRACTION_BITS))
    wide = arrays.u32(k).astype(np.uint64)
    m = wide if a == 1 else (wide * np.uint64(a)) % np.uint64(n)
    w = (((m << np.uint64(FRACTION_BITS)) + np.uint64(n - 1)) // np.uint64(n)) \
        << np.uint64(32 - FRACTION_BITS)
    return w.astype(np.uint32)


def korobov_multipliers(n: int, generator: int, dim: int) -> list[int]:
    """(1, g, g^2, ..., g^(dim-1)) mod N: the multipliers of Korobov's form."""
    return [pow(int(generator), d, n) for d in range(dim)]


def _multipliers(n: int, dim, generator, criterion) -> list[int]:
    """The validated Korobov multipliers of ``words`` and ``point_columns``."""
    n = _check_n(n)
    dim = validation.check_int(dim, "dim", 1)
    g = resolve_generator(n, generator, criterion)
    a = korobov_multipliers(n, g, int(dim))
    if dim > 2 and len(set(a)) < len(a):
        # g^d = g^e (mod N) makes coordinates d and e identical: a true Korobov lattice,
        # but a useless one, so say so instead of returning it silently. (In 2D only
        # g = 1 repeats, the diagonal, which a caller asks for by name.)
        e = next(e for e in range(len(a)) if a[e] in a[:e])
        warnings.warn(f"lattice: with N = {n} and g = {g}, Korobov coordinate {e} repeats "
                      f"coordinate {a.index(a[e])} (g^{e} = g^{a.index(a[e])} mod N); "
                      f"use dim <= {e} or another generator", stacklevel=4)
    return a


def words(n: int, dim: int = 2, generator=None, criterion=None) -> np.ndarray:
    """Unrotated words of the N-point lattice, numpy uint32, shape (N, dim)."""
    a = _multipliers(n, dim, generator, criterion)
    k = np.arange(n, dtype=np.uint32)
    return np.stack([coordinate_words(k, ad, n) for ad in a], axis=1)


def rotation_word(seed, dim: int):
    """The Cranley-Patterson shift (a word) of coordinate ``dim`` under ``seed``."""
    return hashing.hash_words(seed, dim, _SHIFT_TAG)


def point_columns(n: int, dim: int = 2, scramble: str = "none", seed: int = 0, *,
                  generator=None, criterion=None):
    """``(n, columns)``: the arguments of ``points`` validated, and ``columns(k, seed)``,
    the ``dim`` word columns of lattice points k (numpy or Dr.Jit word arrays; seed an int
    or a word of the same kind): the code ``points`` runs on numpy and the Dr.Jit backend
    (``sequences.backends``) as a kernel (48-bit intermediates in Dr.Jit UInt64).
    ``criterion`` None is the scramble's default (``criterion_for``)."""
    _check_scramble(scramble)
    a = _multipliers(n, dim, generator, criterion_for(scramble, criterion))

    def columns(k, seed):
        cols = [coordinate_words(k, ad, n) for ad in a]
        if scramble in ("shift", "baker"):
            cols = [w + rotation_word(seed, d) for d, w in enumerate(cols)]
        if scramble == "baker":
            cols = [tent_words(w) for w in cols]
        return cols
    return int(n), columns


def tent_words(w):
    """The tent (baker's) map x -> 1 - |2x - 1| on words x = w / 2^32: 2w below 2^31,
    2 (2^32 - 1 - w) + 1 from 2^31 on, i.e. (w << 1) XOR (all ones where the top bit is
    set). A bijection of the 32-bit words (so uniform words stay uniform), within 2^-32 of
    the real map; numpy uint32 or Dr.Jit UInt32 in, the same kind out."""
    if not arrays.is_jit(w):
        w = arrays.u32(w)
        return (w << np.uint32(1)) ^ ((w >> np.uint32(31)) * np.uint32(0xFFFFFFFF))
    return (w << 1) ^ ((w >> 31) * 0xFFFFFFFF)


def points(n: int, dim: int = 2, scramble: str = "none", seed: int = 0, *,
           generator=None, criterion=None) -> np.ndarray:
    """The N-point lattice in ``dim`` dimensions (Korobov form), float64 in [0, 1).

    ``scramble``: ``"none"`` (the lattice itself, row k is point k), ``"shift"`` (a
    Cranley-Patterson rotation keyed by ``seed``, one word per coordinate) or ``"baker"``
    (the same rotation, then the tent map ``tent_words`` per coordinate). ``generator``
    is g (1 <= g < N, coprime with N); None picks ``best_generator(N, criterion)``, with
    criterion None the scramble's default (``DEFAULT_CRITERION``).
    """
    n, columns = point_columns(n, dim, scramble, seed, generator=generator,
                               criterion=criterion)
    k = np.arange(n, dtype=np.uint32)
    return arrays.to_float64(np.stack(columns(k, seed), axis=1))


# The padding permutation of point sets lives in hashing (permute_index): a nested shuffle
# would keep the leading bits of j, i.e. of x = j/N, so x of a padded pair would copy x of
# pair 0.
shuffle_index = hashing.permute_index


# --- the per-pixel form used by the Mitsuba sampler (contract in sequences/__init__.py) ---

DEFAULT_SCRAMBLE = "shift"
EXTENSIBLE = False
# options whose bounds depend on the set's size N (a generator is 1..N - 1):
# lowdisc.sequences.engine checks them at each draw, not when it is made
SIZED_OPTIONS = ("generator",)


def check_count(n: int, generator=None, criterion=None, **params) -> int:
    """Any N in 1..``MAX_POINTS`` works; an explicit generator must be coprime with it,
    and a criterion must search N (``"korobov2"``: N <= ``KOROBOV_MAX_POINTS``). Criterion
    None is ``"mindist"``: the sampler passes ``resolve_params``' criterion, which knows
    the scramble."""
    resolve_generator(n, generator, criterion)
    return int(n)


def base_words(i, n: int, generator=None, criterion=None, **params):
    """Words of lattice point i of the n-point lattice (unrotated; criterion None:
    ``"mindist"``, as in ``check_count``)."""
    g = resolve_generator(n, generator, criterion)
    return coordinate_words(i, 1, n), coordinate_words(i, g, n)


def base_table_length(n: int, scramble: str, capacity: int | None = None, pixels: int = 1,
                      **params) -> int:
    """Points a look-up table of ``base_words`` needs: the whole lattice."""
    return int(n)


def pixel_words(j, pair, n: int, scramble: str, key, *, capacity: int | None = None,
                generator=None, criterion=None, base=None, **params):
    """Words of dimension pair ``pair`` of sample ``j`` (< N) of the pixel keyed ``key``.

    Pair 0 is lattice point j. Later pairs are padding: lattice point pi(j), with pi the
    pseudo-random permutation ``shuffle_index`` keyed by (key, pair), so each pair is the
    same well-stratified set in an order unrelated to the other pairs'. With ``"shift"``
    every pair is then Cranley-Patterson rotated by words keyed by (key, pair, axis); with
    ``"baker"`` rotated so and then tent-mapped (``tent_words``); with ``"none"`` pair 0 is
    the plain lattice and later pairs use fixed, pixel-independent permutations.
    Criterion None is the scramble's default (``DEFAULT_CRITERION``).
    ``capacity`` is accepted for the contract; a lattice is a point set, so j < N always.
    ``base`` (optional) replaces the computation of the unrotated point words by a
    function of the index (e.g. a look-up table of ``base_words``); same result.
    """
    _check_scramble(scramble)
    n = _check_n(n)
    if capacity is not None and capacity < n:
        raise ValueError(f"capacity must be None or >= n = {n}, got {capacity!r}")
    g = resolve_generator(n, generator, criterion_for(scramble, criterion))
    like = j if arrays.is_jit(j) else None
    fixed_pair = isinstance(pair, (int, np.integer))
    if like is None:
        j = arrays.u32(j)
        key = np.broadcast_to(arrays.u32(key), j.shape)
        if not fixed_pair:
            pair = arrays.u32(pair)
    pair_word = hashing.word(int(pair), like) if fixed_pair else pair
    if scramble == "none":
        pk = hashing.hash_words(pair_word, _PAD_TAG)
    else:
        pk = hashing.hash_combine(key, pair_word)
    if fixed_pair and pair == 0:
        index = j
    else:
        seed = hashing.hash_combine(pk, hashing.word(_PAD_TAG, like))
        if like is None:
            seed = np.broadcast_to(seed, j.shape)
        shuffled = shuffle_index(j, n, seed)
        index = shuffled if fixed_pair else arrays.select(pair == 0, j, shuffled)
    if base is not None:
        w0, w1 = base(index)
    else:
        w0 = coordinate_words(index, 1, n)
        w1 = coordinate_words(index, g, n)
    if scramble in ("shift", "baker"):
        w0 = w0 + hashing.hash_combine(pk, hashing.word(0, like))
        w1 = w1 + hashing.hash_combine(pk, hashing.word(1, like))
    if scramble == "baker":
        w0, w1 = tent_words(w0), tent_words(w1)
    return w0, w1
