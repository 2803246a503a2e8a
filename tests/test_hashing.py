"""The hashes and the randomisations built from them (lowdisc.sequences.hashing)."""

import numpy as np
import pytest
from conftest import jit_types

from lowdisc.sequences import hashing

RNG = np.random.default_rng(2024)


def words(n):
    return RNG.integers(0, 2 ** 32, n, dtype=np.uint64).astype(np.uint32)


def test_mix32_is_a_bijection_on_a_large_sample():
    x = np.arange(1 << 20, dtype=np.uint32) * np.uint32(2654435761)
    assert len(np.unique(hashing.mix32(x))) == len(np.unique(x))


def test_prefix_permutation_bit_k_depends_only_on_bits_up_to_k():
    """Flipping input bit i never changes output bits below i, always flips bit i (a
    bijection on each bit given the lower ones), over random inputs and seeds."""
    x, seed = words(4096), hashing.mix32(words(4096))
    base = hashing.prefix_permutation(x, seed)
    for i in range(32):
        diff = base ^ hashing.prefix_permutation(x ^ np.uint32(1 << i), seed)
        assert np.all(diff & np.uint32((1 << i) - 1) == 0)
        assert np.all((diff >> np.uint32(i)) & 1 == 1)


def test_prefix_permutation_avalanches_upward_over_seeds():
    """Over random seeds, flipping bit i flips each higher bit with probability 1/2, within
    6 standard errors (binomial, n = 16384): the property the constants were chosen for."""
    n = 16384
    x, seed = words(n), hashing.mix32(words(n))
    base = hashing.prefix_permutation(x, seed)
    bound = 6 * 0.5 / np.sqrt(n)
    for i in range(0, 31, 3):
        diff = base ^ hashing.prefix_permutation(x ^ np.uint32(1 << i), seed)
        for k in range(i + 1, 32):
            p = ((diff >> np.uint32(k)) & 1).mean()
            assert abs(p - 0.5) < bound, (i, k, p)


def test_nested_scramble_keeps_shared_leading_digits():
    """Owen's structure: two words sharing their top t bits still share exactly those
    after the scramble (with the same seed), and the next bit still differs."""
    x = words(2000)
    for t in (0, 1, 5, 17, 31):
        y = x ^ np.uint32(1 << (31 - t))           # differ first at bit position t
        s = hashing.mix32(words(2000))
        a, b = hashing.nested_uniform_scramble(x, s), hashing.nested_uniform_scramble(y, s)
        d = a ^ b
        if t:
            assert np.all(d >> np.uint32(32 - t) == 0)
        assert np.all((d >> np.uint32(31 - t)) & 1 == 1)


def test_shuffle_low_bits_is_a_nested_bijection():
    for bits in (1, 4, 8, 12):
        j = np.arange(1 << bits, dtype=np.uint32)
        for key in (0, 7, 0xDEADBEEF):
            p = hashing.shuffle_low_bits(j, np.uint32(key), bits)
            assert np.array_equal(np.sort(p), j)
            for m in range(1, bits):
                blocks = (p >> m).reshape(-1, 1 << m)
                assert np.all(blocks == blocks[:, :1])


@pytest.mark.parametrize("n", [1, 2, 3, 7, 16, 100, 257, 4096])
def test_permute_index_is_a_bijection_of_0_to_n(n):
    j = np.arange(n, dtype=np.uint32)
    for key in (0, 1, 0xFFFFFFFF, 12345):
        p = hashing.permute_index(j, n, np.full(n, key, dtype=np.uint32))
        assert np.array_equal(np.sort(p), j)
        # an int key works too, and gives the same permutation
        assert np.array_equal(hashing.permute_index(j, n, key), p)


def test_permute_index_numpy_equals_drjit():
    pytest.importorskip("drjit")
    UInt32 = jit_types().UInt32
    for n in (64, 100):
        j = np.arange(n, dtype=np.uint32)
        key = words(n)
        assert np.array_equal(hashing.permute_index(j, n, key),
                              np.array(hashing.permute_index(UInt32(j), n, UInt32(key))))


def test_permute_index_rejects_out_of_range():
    with pytest.raises(ValueError, match="j must be in"):
        hashing.permute_index(np.array([5], dtype=np.uint32), 5, 0)
    with pytest.raises(ValueError, match="n must be"):
        hashing.permute_index(np.array([0], dtype=np.uint32), 0, 0)


def test_hash_words_mixes_every_argument():
    a = hashing.hash_words(1, 2, 3)
    assert a != hashing.hash_words(1, 2, 4)
    assert a != hashing.hash_words(2, 2, 3)
    assert a != hashing.hash_words(1, 3, 3)
    # arrays and ints agree
    assert hashing.hash_words(np.array([1], dtype=np.uint32), 2, 3) == a
