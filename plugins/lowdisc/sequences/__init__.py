"""Low-discrepancy sequences and point sets, as pure functions of integers.

One module per family (the paper's section 3, plus Halton and the two baselines):

=============  ===============================================  =======================
name           construction                                     module
=============  ===============================================  =======================
``sobol``      Sobol' with Joe-Kuo direction numbers            ``sobol``
``gfsr``       Lewis-Payne GFSR, the paper's initialisation     ``gfsr``
``lattice``    good lattice points (n/N, {n g / N}), Korobov    ``lattice``
``hammersley`` (n/N, Phi_2(n), Phi_3(n), ...)                   ``hammersley``
``halton``     (Phi_2(n), Phi_3(n), Phi_5(n), ...)              ``halton``
``random``     counter-based hash, reproducible by seed         ``pseudorandom``
``jittered``   one uniform point per stratum                    ``jittered``
=============  ===============================================  =======================

The radical inverses Phi_b that Hammersley and Halton share live in ``radical_inverse``.

Two forms of every family, computed by the same code:

- ``points(name, n, dim, scramble, seed)``: the classic n x dim point set (numpy, float64 in
  [0, 1)), for analysis and tests.
- the per-pixel form that the Mitsuba samplers use. Each family module that backs a
  sampler defines ``SCRAMBLES`` (accepted values), ``DEFAULT_SCRAMBLE`` (the best choice
  for rendering), ``EXTENSIBLE`` (True for sequences, False for point sets that depend on
  n), ``check_count(n, **params) -> n`` (validates a per-pixel sample count, raising
  ValueError that names the parameter and the allowed values), and
  ``pixel_words(j, pair, n, scramble, key, *, capacity=None, pixel=0, pixels=1,
  base=None, **params) -> (w0, w1)``: the two 32-bit words (binary fractions) of dimension pair ``pair`` of
  sample ``j`` of a pixel whose seed word is ``key``, in a pixel of ``n`` samples
  (``capacity`` >= n bounds the sample indices of sequences that a pixel may extend into,
  e.g. in progressive rendering; point sets have j < n). Pair 0 is the position in the
  pixel; later pairs must be decorrelated from it and from each other (each module
  documents how). ``j``, ``pair``, ``key`` and ``pixel`` are numpy uint32 arrays or Dr.Jit
  UInt32 arrays (``pair`` and ``pixel`` may also be Python ints); the result is of the
  same kind. ``arrays.to_float32`` turns words into kernel floats in [0, 1). ``pixels``
  (a host int) is the number of pixels in the wavefront, for families whose unrandomised
  form reads a table of the whole image (gfsr); ``base``, if given, replaces the
  computation of the unscrambled base point words by a function of the index (a look-up
  table of the family's ``base_words``, see ``base_table_length``).

  With ``scramble == "none"`` the result is deterministic and follows the paper: a
  *sequence* (sobol, gfsr, halton) gives pixel number ``pixel`` the next consecutive
  block of one global sequence (the paper's Table 3 discrepancies are reproduced only this
  way: each pixel took the next N points), while a *point set* (lattice, hammersley) gives
  every pixel the same N points.
"""

from __future__ import annotations

import importlib

import numpy as np

NAMES = ("sobol", "gfsr", "lattice", "hammersley", "halton", "random", "jittered")
_MODULE = {"sobol": "sobol", "gfsr": "gfsr", "lattice": "lattice",
           "hammersley": "hammersley", "halton": "halton",
           "random": "pseudorandom", "jittered": "jittered"}


def family(name: str):
    """The module that implements sequence ``name``."""
    if name not in _MODULE:
        raise ValueError(f"unknown sequence {name!r}; choose one of {', '.join(NAMES)}")
    return importlib.import_module(f"{__name__}.{_MODULE[name]}")


def points(name: str, n: int, dim: int = 2, scramble: str = "none", seed: int = 0,
           **options) -> np.ndarray:
    """The first ``n`` points of sequence ``name`` in ``dim`` dimensions.

    Returns float64, shape (n, dim), every value in [0, 1). ``scramble`` is the family's
    randomisation (``"none"`` is the plain construction; see each module for the others);
    ``seed`` keys the randomisation. Extra ``options`` go to the family (e.g.
    ``generator=`` for ``lattice``, ``trinomial=`` for ``gfsr``).
    """
    from .hashing import check_int
    n, dim = check_int(n, "n", 0), check_int(dim, "dim", 1)
    return family(name).points(n, dim, scramble, seed, **options)
