"""A toy sequence family, written the way a new family is: one module of pure functions.

tests/test_family_contract.py registers it at run time (``sequences.register(Family("toy",
toy_family, ...))``), runs the conformance checks of every family on it and renders with
it as a Mitsuba sampler, without touching any lowdisc source file.

The family: the Sobol' (0, 2)-sequence (dimensions 0 and 1) under one random digital shift
per pixel and dimension pair. Pair 0 reads it in natural order; later pairs read it
through a nested shuffle of the index (``hashing.padding_index``), which keeps every
aligned block of 2^m indices, so a pixel's first 2^m samples are a (0, m, 2)-net in every
pair. Unrandomised, pixel p owns the aligned block [p 2^bits, (p + 1) 2^bits) of one global
sequence, as ``sobol`` does. Counts are capped at 2^16 so that the count limit is a toy's
own.
"""

from lowdisc.sequences import hashing, sobol

SCRAMBLES = ("none", "xor")
DEFAULT_SCRAMBLE = "xor"
EXTENSIBLE = True
MAX_COUNT = 1 << 16

_TAG_NONE = 0x70E


def points(n, dim=2, scramble="none", seed=0):
    """The first ``n`` Sobol' points (the classic form: one shift per dimension)."""
    return sobol.points(n, dim, scramble, seed)


def check_count(n, **params):
    return hashing.check_count(n, limit=MAX_COUNT)


def _bits(n, capacity):
    return hashing.index_bits(hashing.check_capacity(check_count(n), capacity, MAX_COUNT))


def base_words(i, n=1, **params):
    return sobol.words(i, 0), sobol.words(i, 1)


def base_table_length(n, scramble, capacity=None, pixels=1, **params):
    span = 1 << _bits(n, capacity)
    return span * pixels if scramble == "none" else span


def pixel_words(j, pair, n, scramble, key, *, capacity=None, pixel=0, pixels=1, base=None,
                **params):
    if scramble not in SCRAMBLES:
        raise ValueError(f"scramble must be one of {', '.join(SCRAMBLES)}, not {scramble!r}")
    bits = _bits(n, capacity)
    pair_word = hashing.word(pair, like=j)
    if scramble == "none":
        pk = hashing.hash_words(pair_word, _TAG_NONE)
    else:
        pk = hashing.hash_combine(hashing.word(key, like=j), pair_word)
    i = hashing.padding_index(j, pair, pk, bits)
    if scramble == "none":
        i = (hashing.word(pixel, like=j) << bits) | i
    w0, w1 = base(i) if base is not None else base_words(i)
    if scramble == "none":
        return w0, w1
    return w0 ^ hashing.hash_words(pk, 2), w1 ^ hashing.hash_words(pk, 3)
