"""Sobol's ``layout="4d"`` and ``"8d"``: Owen-scrambled 4D (8D) Sobol blocks of two (four)
dimension pairs.

The sampler contract and the sampler tests of test_sampler_contract.py and
test_samplers.py run ``sobol`` in its default layout, 4d; here they are run again with
every ``sobol`` sampler they load given ``layout="2d"``, then ``"8d"`` (their ``load``
wrapped), in scalar and llvm, so that the options keep the contract too; then the
properties of the
4d layout itself: each block of a pixel's 2^m samples is a 4D net with the t claimed, its
pair projections nets with the t claimed, blocks are decorrelated, a depth-8 path tracer
gives independent's mean, and a bad value is refused naming the parameter and the values.
The 8d layout's blocks are measured alike (their t, the 4d block they begin with).
"""

import itertools

import numpy as np
import pytest
from conftest import assert_groups_independent, use_variant

import test_sampler_contract as tc
import test_samplers as ts
from lowdisc.metrics import nets
from lowdisc.sequences import hashing, sobol

mi = pytest.importorskip("mitsuba")
dr = pytest.importorskip("drjit")

SCRAMBLES = sobol.SCRAMBLES


@pytest.fixture(params=["2d", "8d"])
def two_d(monkeypatch, request):
    """Every sobol sampler the wrapped test modules load gets layout="2d", then "8d" (the
    default is 4d, which those modules test unwrapped)."""
    for module in (tc, ts):
        original = module.load

        def load(kind, _original=original, **props):
            if kind == "sobol":
                props = {"layout": request.param, **props}
            return _original(kind, **props)
        monkeypatch.setattr(module, "load", load)


# -- the existing contract, again with layout="2d" and "8d" ----------------------------------------

@pytest.mark.parametrize("variant", tc.VARIANTS)
@pytest.mark.parametrize("scramble", SCRAMBLES)
def test_contract_one_pixel(two_d, variant, scramble):
    tc.test_one_pixel_driven_from_python_is_the_documented_set(variant, "sobol", scramble)


@pytest.mark.parametrize("variant", tc.VARIANTS)
@pytest.mark.parametrize("n", [1, 2, 3])
def test_contract_smallest_counts(two_d, variant, n):
    tc.test_smallest_counts(variant, "sobol", n)


@pytest.mark.parametrize("variant", tc.VARIANTS)
def test_contract_seed_clone_fork_and_seeds(two_d, variant):
    tc.test_seed_from_python_restarts_the_pixel(variant, "sobol")
    tc.test_clone_is_a_deep_copy_and_fork_is_fresh(variant, "sobol")
    tc.test_sampler_seed_and_render_seed_are_independent(variant, "sobol")


@pytest.mark.parametrize("scramble", SCRAMBLES)
def test_samplers_llvm(two_d, scramble):
    use_variant("llvm_ad_rgb")
    ts.test_samples_in_unit_interval("sobol", scramble)
    ts.test_pairs_are_decorrelated("sobol", scramble)
    ts.test_same_seed_same_samples_other_seed_other("sobol", scramble)
    ts.test_samples_inside_a_symbolic_loop_equal_those_outside("sobol", scramble)


@pytest.mark.parametrize("m", [2, 4, 6, 8])
def test_rendered_pairs_are_the_claimed_nets(m):
    """Through the plugin (llvm, a wavefront of 5 pixels): slot 0 of every block (pairs
    0, 2, 4: Sobol dimensions 0, 1) is a (0, m, 2)-net, slot 1 (dimensions 2, 3) a
    (2, m, 2)-net, and each block a (3, m, 4)-net."""
    use_variant("llvm_ad_rgb")
    s = mi.load_dict({"type": "sobol", "sample_count": 2 ** m, "layout": "4d"})
    pts = ts.pixel_pairs(s, pixels=5, pairs=6)
    for p in range(5):
        for k in range(6):
            assert nets.is_net(pts[p, :, k], m, t=0 if k % 2 == 0 else min(2, m)), (p, k)
        for b in range(3):
            block = pts[p, :, 2 * b: 2 * b + 2].reshape(-1, 4)
            assert nets.is_net(block, m, t=min(3, m)), (p, b)


# -- the layout's own properties -----------------------------------------------------------

def block_points(m, block, scramble="owen", key=0x1234):
    """(2^m, 4) coordinates of block ``block`` of one pixel's 2^m samples (numpy form)."""
    j = np.arange(2 ** m, dtype=np.uint32)
    k = hashing.word(key)
    a = sobol.pixel_words(j, 2 * block, 2 ** m, scramble, k, layout="4d")
    b = sobol.pixel_words(j, 2 * block + 1, 2 ** m, scramble, k, layout="4d")
    return np.stack([a[0], a[1], b[0], b[1]], axis=1) * 2.0 ** -32


# t claimed: the 4D block is a (3, m, 4)-net (Sobol's t for dimensions 0..3: the degrees
# of x, x + 1, x^2 + x + 1, x^3 + x + 1 less one, summed), the pixel pair (0, 1) a
# (0, m, 2)-net, every other pair projection a (2, m, 2)-net (measured for m <= 10 with
# nets.is_net: t is 1 or 2 there, 0 for some m).
@pytest.mark.parametrize("m", range(1, 11))
@pytest.mark.parametrize("block", [0, 1, 3])
@pytest.mark.parametrize("key", [1, 0xBEEF])
def test_block_is_a_4d_net_with_the_claimed_t(m, block, key):
    x = block_points(m, block, key=key)
    assert nets.is_net(x, m, t=min(3, m))
    assert nets.is_net(x[:, [0, 1]], m, t=0)
    for pair in itertools.combinations(range(4), 2):
        assert nets.is_net(x[:, list(pair)], m, t=min(2, m)), pair


def test_a_2d_layout_pair_one_is_a_0m2_net_where_4d_is_not():
    """What the 4d layout gives up: its second pair (Sobol dimensions 2, 3) is not a
    (0, m, 2)-net for every m, while every pair of the 2d layout is."""
    m = 6
    j = np.arange(2 ** m, dtype=np.uint32)
    k = hashing.word(7)
    two = np.stack(sobol.pixel_words(j, 1, 2 ** m, "owen", k, layout="2d"), 1) * 2.0 ** -32
    assert nets.is_net(two, m, t=0)
    worst = max(min(t for t in range(mm + 1) if nets.is_net(block_points(mm, 0)[:, 2:], mm, t))
                for mm in range(2, 11))
    assert worst > 0


def test_blocks_are_decorrelated():
    """P(x_a < 1/2 and x_b < 1/2) = 1/4 for coordinates of different blocks, over many
    pixel keys (a block copied from another would give 1/2)."""
    m, keys = 4, 400
    pts = np.stack([np.concatenate([block_points(m, b, key=k) for b in range(3)], 1)
                    for k in range(keys)]).reshape(-1, 12)
    assert_groups_independent(pts, 4)


def test_default_layout_is_4d_bit_for_bit():
    use_variant("llvm_ad_rgb")
    a = ts.pixel_pairs(mi.load_dict({"type": "sobol", "sample_count": 16}), 8, 3)
    b = ts.pixel_pairs(mi.load_dict({"type": "sobol", "sample_count": 16, "layout": "2d"}), 8, 3)
    c = ts.pixel_pairs(mi.load_dict({"type": "sobol", "sample_count": 16, "layout": "4d"}), 8, 3)
    assert np.array_equal(a, c)
    assert np.array_equal(a[:, :, 0], b[:, :, 0])      # the same pixel positions
    assert not np.array_equal(a[:, :, 1:], b[:, :, 1:])


# t of the 8D block of Sobol dimensions 0..7 and of its pair projections, measured for
# m <= 10 with nets.is_net (a property of the generator matrices, so of every key and
# block): Sobol's bound for 8 dimensions is 15; the pixel pair (0, 1) is a (0, m, 2)-net.
T_8D = 5
T_8D_PAIRS = {(0, 1): 0, (0, 2): 1, (0, 3): 2, (0, 4): 2, (0, 5): 3, (0, 6): 1, (0, 7): 4,
              (1, 2): 1, (1, 3): 2, (1, 4): 2, (1, 5): 3, (1, 6): 3, (1, 7): 4, (2, 3): 2,
              (2, 4): 3, (2, 5): 2, (2, 6): 2, (2, 7): 2, (3, 4): 3, (3, 5): 3, (3, 6): 3,
              (3, 7): 3, (4, 5): 3, (4, 6): 2, (4, 7): 3, (5, 6): 3, (5, 7): 2, (6, 7): 3}


def block_points_8d(m, block, scramble="owen", key=0x1234):
    """(2^m, 8) coordinates of block ``block`` of one pixel's 2^m samples, layout 8d."""
    j = np.arange(2 ** m, dtype=np.uint32)
    k = hashing.word(key)
    cols = []
    for slot in range(4):
        cols += sobol.pixel_words(j, 4 * block + slot, 2 ** m, scramble, k, layout="8d")
    return np.stack(cols, axis=1) * 2.0 ** -32


@pytest.mark.parametrize("m", range(1, 11))
@pytest.mark.parametrize("block", [0, 2])
@pytest.mark.parametrize("scramble", ["owen", "xor"])
def test_8d_block_is_a_net_with_the_claimed_t(m, block, scramble):
    x = block_points_8d(m, block, scramble, key=0xBEEF + block)
    assert nets.is_net(x, m, t=min(T_8D, m))
    for pair, t in T_8D_PAIRS.items():
        assert nets.is_net(x[:, list(pair)], m, t=min(t, m)), pair
    # the claim is tight somewhere: the block is not a net of t one lower for every m
    if m == 10:
        assert not nets.is_net(x, m, t=T_8D - 1)


def test_8d_block_begins_with_the_4d_block():
    """The first two pairs of block 0 in 8d are the 4d layout's block 0, bit for bit
    (so the pixel positions are 2d's and 4d's); later pairs differ."""
    m = 6
    x8 = block_points_8d(m, 0)
    x4 = block_points(m, 0)
    assert np.array_equal(x8[:, :4], x4)
    assert not np.array_equal(x8[:, 4:], block_points(m, 1))


def test_8d_blocks_are_decorrelated():
    m, keys = 4, 300
    pts = np.stack([np.concatenate([block_points_8d(m, b, key=k) for b in range(2)], 1)
                    for k in range(keys)]).reshape(-1, 16)
    assert_groups_independent(pts, 8)


def test_rendered_8d_pairs_are_the_claimed_nets():
    """Through the plugin (llvm, 5 pixels, 64 samples): every block of four pairs is the
    claimed 8D net and its slots the claimed 2D nets (the contract tests above check
    the samples inside a symbolic loop against these)."""
    use_variant("llvm_ad_rgb")
    m = 6
    s = mi.load_dict({"type": "sobol", "sample_count": 2 ** m, "layout": "8d"})
    pts = ts.pixel_pairs(s, pixels=5, pairs=8)
    for p in range(5):
        for b in range(2):
            block = pts[p, :, 4 * b: 4 * b + 4].reshape(-1, 8)
            assert nets.is_net(block, m, t=T_8D), (p, b)
            for slot in range(4):
                assert nets.is_net(block[:, 2 * slot: 2 * slot + 2], m,
                                   t=T_8D_PAIRS[(2 * slot, 2 * slot + 1)]), (p, b, slot)


@pytest.mark.parametrize("value", ["3d", "4D", "", 4])
def test_bad_layout_is_refused_naming_the_parameter_and_values(value):
    use_variant("llvm_ad_rgb")
    with pytest.raises(Exception) as err:
        mi.load_dict({"type": "sobol", "layout": value})
    text = str(err.value)
    assert "layout" in text and "'2d'" in text and "'4d'" in text and "'8d'" in text, text
    with pytest.raises(ValueError, match="layout must be one of '2d', '4d', '8d'; got"):
        sobol.check_layout(value)


@pytest.mark.parametrize("layout", sobol.LAYOUTS)
def test_path_tracer_depth8_unbiased(layout):
    """Mean brightness of a depth-8 Cornell box under sobol (either layout) equals
    independent's within a 4-sigma bound from the spread over seeds."""
    use_variant("llvm_ad_rgb")
    means = {}
    for name, props in (("independent", {}), ("sobol", {"layout": layout})):
        d = mi.cornell_box()
        d["integrator"] = {"type": "path", "max_depth": 8}
        d["sensor"]["film"]["width"] = d["sensor"]["film"]["height"] = 32
        d["sensor"]["sampler"] = {"type": name, "sample_count": 16, **props}
        scene = mi.load_dict(d)
        means[name] = np.array([np.mean(np.array(mi.render(scene, seed=s))) for s in range(8)])
        del scene
    a, b = means["independent"], means["sobol"]
    se = np.sqrt(a.var(ddof=1) / len(a) + b.var(ddof=1) / len(b))
    assert abs(a.mean() - b.mean()) < 4 * se + 1e-4 * a.mean(), (a.mean(), b.mean(), se)


@pytest.mark.parametrize("layout", sobol.LAYOUTS)
def test_table_gives_the_same_samples(layout):
    """In 4d the look-up table serves dimensions 0, 1 of every block and 2, 3 are
    computed; in 2d it serves every pair's base points: either way the samples are
    bit-identical to those generated on the fly. (Rendered images may differ in the last
    bit, in both layouts: the two kernels are compiled differently.)"""
    use_variant("llvm_ad_rgb")
    pts = [ts.pixel_pairs(mi.load_dict({"type": "sobol", "sample_count": 64, "layout": layout,
                                        "table": table}), 8, 6) for table in (False, True)]
    assert np.array_equal(pts[0], pts[1])
