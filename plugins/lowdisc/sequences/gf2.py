"""Polynomials over GF(2) as Python ints (bit k = coefficient of x^k): the arithmetic that
proves a GFSR trinomial primitive and jumps its sequence ahead.

A trinomial c(x) = x^p + x^(p-q) + 1 is primitive when it is irreducible (Rabin's test)
and x has order 2^p - 1 modulo it, which needs the prime factors of the Mersenne number
2^p - 1: trial division, Pollard's rho within a work limit, a Miller-Rabin test, and a
stored factorisation where rho is too slow. ``mersenne_factors`` returns None when it
cannot factor in time, and the caller says so.
"""

from __future__ import annotations

import math
from functools import lru_cache

# Prime factors of 2^p - 1 that Pollard's rho finds too slowly to redo on every run;
# ``mersenne_factors`` checks that they multiply to 2^p - 1 and pass the primality test.
_STORED_FACTORS = {
    250: (3, 11, 31, 251, 601, 1801, 4051, 229668251, 269089806001,
          4710883168879506001, 5519485418336288303251),
}


_SPREAD = [int("0".join(f"{b:08b}"), 2).to_bytes(2, "little")
           for b in range(256)]


def square(a: int) -> int:
    """a(x)^2: over GF(2) squaring spreads the coefficients to the even powers."""
    data = a.to_bytes((a.bit_length() + 7) // 8, "little")
    return int.from_bytes(b"".join([_SPREAD[b] for b in data]), "little")


def reduce(a: int, p: int, q: int) -> int:
    """a mod c(x), c = x^p + x^(p-q) + 1: x^p = x^(p-q) + 1 folds the high part down."""
    mask = (1 << p) - 1
    while a >> p:
        h = a >> p
        a = (a & mask) ^ h ^ (h << (p - q))
    return a


def power_of_x(e: int, p: int, q: int) -> int:
    """x^e mod c(x), left-to-right square-and-multiply."""
    r = 1
    for bit in bin(e)[2:]:
        r = reduce(square(r), p, q)
        if bit == "1":
            r = reduce(r << 1, p, q)
    return r


def poly_gcd(a: int, b: int) -> int:
    while b:
        while a and a.bit_length() >= b.bit_length():
            a ^= b << (a.bit_length() - b.bit_length())
        a, b = b, a
    return a


# --- primality and factoring of 2^p - 1, for the order test ---

SMALL_PRIMES = tuple(n for n in range(2, 2000) if all(n % f for f in range(2, math.isqrt(n) + 1)))
_MR_BASES = SMALL_PRIMES[:24]


def _is_prime(n: int) -> bool:
    """Miller-Rabin with the first 24 prime bases: exact for n < 3.3e24 (the bases up to 41
    suffice there, Sorenson and Webster 2015); beyond, no composite is known to pass."""
    if n < 2:
        return False
    for f in SMALL_PRIMES[:50]:
        if n % f == 0:
            return n == f
    d, r = n - 1, 0
    while d % 2 == 0:
        d //= 2
        r += 1
    for a in _MR_BASES:
        x = pow(a, d, n)
        if x in (1, n - 1):
            continue
        for _ in range(r - 1):
            x = x * x % n
            if x == n - 1:
                break
        else:
            return False
    return True


def _rho(n: int, budget: int) -> int | None:
    """A nontrivial factor of the odd composite n by Pollard-Brent rho, or None."""
    for c in range(1, 8):
        y, r, q, g, steps = 2, 1, 1, 1, 0
        x = ys = y
        while g == 1:
            x = y
            for _ in range(r):
                y = (y * y + c) % n
            k = 0
            while k < r and g == 1:
                ys = y
                for _ in range(min(128, r - k)):
                    y = (y * y + c) % n
                    q = q * abs(x - y) % n
                g = math.gcd(q, n)
                k += 128
            steps += r
            r *= 2
            if steps > budget:
                return None
        if g == n:  # the batch overshot: step back one at a time
            g = 1
            while g == 1:
                ys = (ys * ys + c) % n
                g = math.gcd(abs(x - ys), n)
        if g != n:
            return g
    return None


def _mobius(n: int) -> int:
    result, f = 1, 2
    while f * f <= n:
        if n % f == 0:
            n //= f
            if n % f == 0:
                return 0
            result = -result
        f += 1
    return -result if n > 1 else result


def _cyclotomic_at_2(d: int) -> int:
    num = den = 1
    for e in range(1, d + 1):
        if d % e == 0:
            m = _mobius(d // e)
            if m == 1:
                num *= (1 << e) - 1
            elif m == -1:
                den *= (1 << e) - 1
    return num // den


@lru_cache(maxsize=None)
def mersenne_factors(p: int) -> tuple[int, ...] | None:
    """The distinct primes dividing 2^p - 1, or None when they are not found quickly.

    2^p - 1 is the product of the cyclotomic values Phi_d(2) over d | p, which splits it
    into far smaller numbers before trial division and rho.
    """
    stored = _STORED_FACTORS.get(p)
    if stored is not None:
        product = 1
        for f in stored:
            product *= f
        if product != (1 << p) - 1 or not all(_is_prime(f) for f in stored):
            raise AssertionError(f"stored factors of 2^{p} - 1 are wrong")
        return tuple(sorted(set(stored)))
    found = set()
    for d in range(1, p + 1):
        if p % d:
            continue
        todo = [_cyclotomic_at_2(d)]
        while todo:
            n = todo.pop()
            for f in SMALL_PRIMES:
                while n % f == 0:
                    found.add(f)
                    n //= f
            if n == 1:
                continue
            if _is_prime(n):
                found.add(n)
                continue
            f = _rho(n, budget=1 << 17)
            if f is None:
                return None
            todo += [f, n // f]
    return tuple(sorted(found))
