"""Sobol's ``blue_noise`` option: pixels along a Morton curve share one scrambled sequence.

The Z-order map itself (a bijection, nested, with uniformly random digit permutations),
what the pixels' samples are (each pixel an aligned net, each 2x2 quad a larger net, the
pairs decorrelated), that estimates stay unbiased, that the error image is blue where the
default's is white (on a smooth integrand in numpy, and rendered), and how the option is
given and refused (XML, dict, bad values, an unbound film, scalar variants, tables).
"""

import itertools
import math

import numpy as np
import pytest
from conftest import assert_groups_independent, exception_messages, jit_variant, use_variant

from lowdisc.metrics import error_spectrum, nets
from lowdisc.sequences import hashing, sobol, zorder

mi = pytest.importorskip("mitsuba")
dr = pytest.importorskip("drjit")


# -- the Z-order map -----------------------------------------------------------------------

@pytest.mark.parametrize("k", [0, 1, 3, 6, 8])
def test_morton_code_is_a_bijection_of_the_padded_grid(k):
    side = 1 << k
    x, y = np.meshgrid(np.arange(side, dtype=np.uint32), np.arange(side, dtype=np.uint32))
    code = zorder.encode(x.ravel(), y.ravel())
    assert np.array_equal(np.sort(code), np.arange(side * side))
    dx, dy = zorder.decode(code)
    assert np.array_equal(dx, x.ravel()) and np.array_equal(dy, y.ravel())
    # digit l of the code is the quadrant at level l: (x bit l, y bit l)
    for level in range(k):
        d = (code >> (2 * level)) & 3
        assert np.array_equal(d & 1, (x.ravel() >> level) & 1)
        assert np.array_equal(d >> 1, (y.ravel() >> level) & 1)


@pytest.mark.parametrize("width, height, levels", [(1, 1, 0), (2, 1, 1), (64, 64, 6),
                                                   (65, 3, 7), (1920, 1080, 11)])
def test_levels_pad_to_the_power_of_two_square(width, height, levels):
    assert zorder.levels(width, height) == levels
    assert zorder.tile_levels(width, height, 4) == levels
    # 2 levels + index bits never exceed a word: tiles shrink as counts grow
    assert zorder.tile_levels(width, height, 22) == min(levels, 5)
    assert zorder.tile_levels(width, height, 32) == 0


@pytest.mark.parametrize("levels", [1, 2, 5])
@pytest.mark.parametrize("key", [0, 7, 0xDEADBEEF])
def test_digit_permutation_is_a_nested_bijection(levels, key):
    """pi is a bijection of [0, 4^levels), and the digits of pi(z) at and above level l
    depend only on those of z: every aligned block of 4^l codes (a 2^l x 2^l square of
    pixels) maps onto an aligned block."""
    code = np.arange(4 ** levels, dtype=np.uint32)
    p = zorder.permute_digits(code, levels, hashing.word(key))
    assert np.array_equal(np.sort(p), code)
    for level in range(levels + 1):
        blocks = (code >> (2 * level)).reshape(-1, 4 ** level)
        images = (p >> (2 * level)).reshape(-1, 4 ** level)
        assert (images == images[:, :1]).all(), level       # a block stays one block
        assert len(np.unique(images[:, 0])) == len(blocks)


def test_digit_permutations_are_uniform_over_all_24():
    """Over keys, the permutation of the top digit is uniform over S4 (chi-square, 23
    degrees of freedom, p > 1e-4); an XOR of the digit alone (base-2 scrambling) reaches
    only 4 of the 24."""
    keys = 4800
    code = np.arange(4, dtype=np.uint32)
    counts = {}
    for key in range(keys):
        perm = tuple(zorder.permute_digits(code, 1, hashing.word(key * 2654435761 + 1)))
        counts[perm] = counts.get(perm, 0) + 1
    assert len(counts) == 24 and set(counts) == set(itertools.permutations(range(4)))
    expected = keys / 24
    chi2 = sum((c - expected) ** 2 / expected for c in counts.values())
    assert chi2 < 60.0, chi2                # chi-square(23) exceeds 58.6 with p = 1e-4


def test_sample_index_refuses_more_than_a_word():
    j = np.arange(4, dtype=np.uint32)
    with pytest.raises(ValueError, match="2 levels"):
        zorder.sample_index(j, j, 15, 4, hashing.word(1))


# -- the samples, from numpy ---------------------------------------------------------------

def zpoints(levels, m, pair, key=0x51, scramble="owen", layout="2d"):
    """(4^levels, 2^m, 2) points of pair ``pair`` of every pixel of a 2^levels square
    tile, pixels in Morton order (numpy form)."""
    n = 2 ** m
    code = np.repeat(np.arange(4 ** levels, dtype=np.uint32), n)
    j = np.tile(np.arange(n, dtype=np.uint32), 4 ** levels)
    w0, w1 = sobol.pixel_words(j, pair, n, scramble, hashing.word(key), pixel=code,
                               blue_noise=True, zorder_levels=levels, layout=layout)
    return (np.stack([w0, w1], 1) * 2.0 ** -32).reshape(4 ** levels, n, 2)


@pytest.mark.parametrize("m", [2, 4, 6])
@pytest.mark.parametrize("scramble", sobol.SCRAMBLES)
def test_pixels_are_nets_and_quads_larger_nets(m, scramble):
    """Every pixel's 2^m samples are a (0, m, 2)-net in every pair, and the 4 pixels of
    each 2x2 quad together a (0, m + 2, 2)-net, 16 of a 4x4 square a (0, m + 4, 2)-net:
    the structure that makes neighbours' errors cancel."""
    levels = 3
    for pair in range(4):
        pts = zpoints(levels, m, pair, scramble=scramble)
        for p in range(4 ** levels):
            assert nets.is_net(pts[p], m), (pair, p)
        for size in (4, 16):
            for q in range(4 ** levels // size):
                block = pts[q * size:(q + 1) * size].reshape(-1, 2)
                assert nets.is_net(block, m + int(math.log2(size))), (pair, q, size)


@pytest.mark.parametrize("m", [2, 4])
def test_4d_blocks_are_nets_with_blue_noise(m):
    """layout="4d" with blue noise: each pixel's block of two pairs is a (3, m, 4)-net,
    as without blue noise, and the block's first pair keeps the blue-noise structure (a
    pixel a (0, m, 2)-net, a 2x2 quad of pixels a (0, m + 2, 2)-net, the 4x4 square a
    (0, m + 4, 2)-net)."""
    a, b = zpoints(2, m, 2, layout="4d"), zpoints(2, m, 3, layout="4d")
    for p in range(16):
        assert nets.is_net(np.concatenate([a[p], b[p]], 1), m, t=min(3, m))
        assert nets.is_net(a[p], m)
    for q in range(4):
        assert nets.is_net(a[4 * q:4 * q + 4].reshape(-1, 2), m + 2), q
    assert nets.is_net(a.reshape(-1, 2), m + 4)      # the 4x4 square of all 16 pixels


@pytest.mark.parametrize("m", [2, 4])
def test_8d_blocks_are_nets_with_blue_noise(m):
    """layout="8d" with blue noise: each pixel's block of four pairs is the net it is
    without blue noise (test_sobol_layout.py: t <= 5 for m <= 10), and the block's first
    pair keeps the blue-noise structure across a 2x2 quad and the 4x4 square."""
    pts = [zpoints(2, m, 4 + s, layout="8d") for s in range(4)]      # block 1
    for p in range(16):
        assert nets.is_net(np.concatenate([x[p] for x in pts], 1), m, t=min(5, m))
        assert nets.is_net(pts[0][p], m)
    for q in range(4):
        assert nets.is_net(pts[0][4 * q:4 * q + 4].reshape(-1, 2), m + 2), q
    assert nets.is_net(pts[0].reshape(-1, 2), m + 4)


def test_pairs_are_decorrelated_and_pixels_differ():
    """P(x_a < 1/2, x_b < 1/2) = 1/4 for coordinates of different pairs of one pixel, over
    keys and pixels (a pair copied from another would give 1/2); and no two pixels have
    the same points (blocks are distinct)."""
    m, keys = 2, 60
    pts = np.stack([np.concatenate([zpoints(2, m, k, key=key) for k in range(3)], -1)
                    for key in range(keys)]).reshape(-1, 6)
    assert_groups_independent(pts, 2)
    one = zpoints(3, 4, 0)
    assert len({tuple(p.ravel()) for p in one}) == len(one)


def smooth_integrand(pts, pixel_xy):
    """A smooth integrand per pixel: the same shape in every pixel, slowly modulated
    across the image, and its exact pixel average."""
    u, v = pts[..., 0], pts[..., 1]
    x = pixel_xy[0][:, None]
    amp = 1 + 0.3 * np.sin(x / 5.0)
    f = amp * (u * u + u * v + np.sin(3 * v))
    exact = amp[:, 0] * (1 / 3 + 1 / 4 + (1 - np.cos(3)) / 3)
    return f.mean(1), exact


def test_blue_noise_moves_the_error_to_high_frequencies():
    """On a smooth integrand over a 32x32 image at 16 spp, the default's per-pixel
    randomisation gives white error (low-frequency ratio near 1) and blue noise at most
    half of its low-frequency energy, at the same MSE within 15% (16 seeds)."""
    levels, m, seeds = 5, 4, 16
    n = 2 ** m
    code = np.arange(4 ** levels, dtype=np.uint32)
    x, y = zorder.decode(code)
    pixel = (y.astype(np.int64) << levels) + x            # scanline index of each code
    lanes_code = np.repeat(code, n)
    j = np.tile(np.arange(n, dtype=np.uint32), 4 ** levels)
    err = {"default": [], "blue": []}
    for s in range(seeds):
        per_pixel = hashing.hash_words(s, 9, np.repeat(pixel.astype(np.uint32), n))
        w = sobol.pixel_words(j, 0, n, "owen", per_pixel)
        b = sobol.pixel_words(j, 0, n, "owen", hashing.word(hashing.hash_words(s, 9)[0]),
                              pixel=lanes_code, blue_noise=True, zorder_levels=levels)
        for name, words in (("default", w), ("blue", b)):
            pts = (np.stack(words, 1) * 2.0 ** -32).reshape(4 ** levels, n, 2)
            est, exact = smooth_integrand(pts, (x, y))
            img = np.zeros((32, 32))
            img[y, x] = est - exact
            err[name].append(img)
    d, b = np.stack(err["default"]), np.stack(err["blue"])
    low_d, low_b = (error_spectrum.low_frequency_ratio(e[..., None]) for e in (d, b))
    assert 0.7 < low_d < 1.3, low_d
    assert low_b < 0.5 * low_d, (low_b, low_d)
    assert abs(np.mean(b ** 2) / np.mean(d ** 2) - 1) < 0.15


def test_estimates_are_unbiased_over_keys():
    """The mean of a pixel estimate over random keys equals the exact pixel average
    within 4 standard errors, in every pixel of a tile."""
    levels, m, keys = 2, 2, 400
    code = np.arange(16, dtype=np.uint32)
    x, y = zorder.decode(code)
    est = []
    for key in range(keys):
        pts = zpoints(levels, m, 1, key=key * 7919 + 3)
        e, exact = smooth_integrand(pts, (x, y))
        est.append(e)
    est = np.array(est)
    se = est.std(0, ddof=1) / np.sqrt(keys)
    assert (np.abs(est.mean(0) - exact) < 4 * se + 1e-12).all()


# -- the error-spectrum measure ------------------------------------------------------------

def test_low_frequency_ratio_is_one_for_white_and_tells_blue_from_red():
    rng = np.random.default_rng(3)
    white = rng.standard_normal((8, 64, 64, 1))         # (seeds, H, W, channels)
    assert abs(error_spectrum.low_frequency_ratio(white) - 1) < 0.1
    red = white + np.roll(white, 1, 1) + np.roll(white, 1, 2) + np.roll(white, (1, 1), (1, 2))
    blue = white - np.roll(white, 1, 1)
    assert error_spectrum.low_frequency_ratio(red) > 1.5
    assert error_spectrum.low_frequency_ratio(blue) < 0.5
    # a known white noise added (a reference's) is subtracted
    assert abs(error_spectrum.low_frequency_ratio(blue + 0.5 * white[::-1], noise_var=0.25)
               - error_spectrum.low_frequency_ratio(blue)) < 0.1
    with pytest.raises(ValueError, match="cutoff"):
        error_spectrum.low_frequency_ratio(white, cutoff=1.5)
    # an image with no frequency below the cutoff (8x8 at 0.25: the lowest is 1/8 cycles
    # per pixel, the cutoff 1/8) is refused, not a 0/0 NaN; 9x9 has one
    with pytest.raises(ValueError, match=r"0.25 x Nyquist .* 8x8 .* at least 9 pixels"):
        error_spectrum.low_frequency_ratio(white[:, :8, :8])
    assert np.isfinite(error_spectrum.low_frequency_ratio(white[:, :9, :9]))


# -- through the plugin (llvm) ----------------------------------------------------------------

@pytest.fixture
def rgb():
    use_variant("llvm_ad_rgb")


def film(width, height):
    return mi.load_dict({"type": "hdrfilm", "width": width, "height": height,
                         "rfilter": {"type": "box"}})


def wavefront(sampler, width, height, pairs, seed=0):
    """Samples (height, width, spp, pairs, 2) of a wavefront laid out as Mitsuba does."""
    spp = sampler.sample_count()
    sampler.set_samples_per_wavefront(spp)
    sampler.seed(seed, width * height * spp)
    out = np.empty((width * height, spp, pairs, 2))
    for k in range(pairs):
        p = sampler.next_2d()
        out[:, :, k, 0] = np.array(p.x).reshape(-1, spp)
        out[:, :, k, 1] = np.array(p.y).reshape(-1, spp)
    return out.reshape(height, width, spp, pairs, 2)


@pytest.mark.parametrize("m", [4, 6])
@pytest.mark.parametrize("width, height", [(8, 8), (6, 5)])
def test_plugin_pixels_are_nets_and_quads_share_a_block(rgb, m, width, height):
    """In a wavefront over a bound film (square, and one that pads to a power of two):
    every pixel's samples are a (0, m, 2)-net in every pair; the samples are, bit for bit,
    the numpy form's for the pixel's Morton code and the tile's key, whose words make each
    full 2x2 quad a (0, m + 2, 2)-net. (The quads are checked on the words: a float is the
    24-bit fraction at or above its word, so with probability 2^-24 N per coordinate a
    point just below a stratum boundary k/N reads as k/N; the finer the net, the likelier.)
    The default layout, one randomisation per pixel, gives quads that are not nets."""
    from lowdisc.mitsuba_plugins.samplers import blue_noise_key
    from lowdisc.sequences import arrays
    n = 2 ** m
    s = mi.load_dict({"type": "sobol", "sample_count": n, "blue_noise": True, "seed": 3,
                      "layout": "2d"})      # every pair a (0, m, 2)-net (4d: test above)
    s.bind_film(film(width, height))
    pts = wavefront(s, width, height, 3, seed=4)
    for yy, xx, k in itertools.product(range(height), range(width), range(3)):
        assert nets.is_net(pts[yy, xx, :, k], m), (yy, xx, k)
    levels = zorder.levels(width, height)
    pixel = np.arange(width * height, dtype=np.uint32)
    code = np.repeat(zorder.encode(pixel % width, pixel // width), n)
    j = np.tile(np.arange(n, dtype=np.uint32), width * height)
    key = blue_noise_key(4, 3, 0)
    for k in range(3):
        w = sobol.pixel_words(j, k, n, "owen", key, pixel=code, blue_noise=True,
                              zorder_levels=levels, layout="2d")
        as_float = np.stack([arrays.to_float32(c) for c in w], 1).reshape(height, width, n, 2)
        assert np.array_equal(as_float, pts[:, :, :, k]), k
        words = (np.stack(w, 1) * 2.0 ** -32).reshape(height, width, n, 2)
        for qy, qx in itertools.product(range(height // 2), range(width // 2)):
            quad = words[2 * qy:2 * qy + 2, 2 * qx:2 * qx + 2].reshape(-1, 2)
            assert nets.is_net(quad, m + 2), (k, qy, qx)
    d = mi.load_dict({"type": "sobol", "sample_count": n})
    dp = wavefront(d, width, height, 1)
    assert not all(nets.is_net(dp[2 * qy:2 * qy + 2, 2 * qx:2 * qx + 2, :, 0].reshape(-1, 2),
                               m + 2)
                   for qy, qx in itertools.product(range(height // 2), range(width // 2)))


def test_plugin_seeds_give_same_and_other_samples(rgb):
    s = mi.load_dict({"type": "sobol", "sample_count": 16, "blue_noise": True})
    s.bind_film(film(4, 4))
    a, b, c = (wavefront(s, 4, 4, 2, seed) for seed in (1, 1, 2))
    assert np.array_equal(a, b) and not np.array_equal(a, c)
    t = mi.load_dict({"type": "sobol", "sample_count": 16, "blue_noise": True, "seed": 5})
    t.bind_film(film(4, 4))
    assert not np.array_equal(wavefront(t, 4, 4, 2, 1), a)
    assert ((a >= 0) & (a < 1)).all()


def test_unbound_film_is_refused_naming_the_option_and_the_fix(rgb):
    s = mi.load_dict({"type": "sobol", "sample_count": 4, "blue_noise": True})
    s.set_samples_per_wavefront(4)
    s.seed(0, 16 * 4)                          # seeding alone (mi.render re-seeds 1 lane)
    with pytest.raises(RuntimeError) as err:
        s.next_2d()
    assert "blue_noise" in str(err.value) and "lowdisc.bind_film" in str(err.value)
    # in a render, the same error comes out of mi.render
    scene = mi.load_dict(cornell_dict(4, {"blue_noise": True}))
    with pytest.raises(Exception) as err:
        mi.render(scene)
    chain = " | ".join(exception_messages(err.value))
    assert "blue_noise" in chain and "lowdisc.bind_film" in chain, chain


def test_a_wavefront_that_is_not_a_pass_over_the_film_is_refused(rgb):
    s = mi.load_dict({"type": "sobol", "sample_count": 4, "blue_noise": True})
    s.bind_film(film(4, 4))
    s.set_samples_per_wavefront(4)
    s.seed(0, 5 * 4)
    with pytest.raises(RuntimeError, match="not a pass over the bound film"):
        s.next_1d()


def quads_that_are_nets(sampler, width, height, m):
    """How many of the image's full 2x2 quads are (0, m + 2, 2)-nets in pair 0 (from the
    samples as floats: see the test above for why the words are safer; at m <= 4 the
    floats' rounding does not reach a stratum boundary here)."""
    pts = wavefront(sampler, width, height, 1, seed=2)
    return sum(nets.is_net(pts[2 * qy:2 * qy + 2, 2 * qx:2 * qx + 2, :, 0].reshape(-1, 2),
                           m + 2)
               for qy, qx in itertools.product(range(height // 2), range(width // 2)))


def test_a_count_short_of_max_sample_count_is_said_not_silent(rgb, monkeypatch):
    """A pixel's 2^m samples fill its block of indices only when sample_count is the
    block's size: with max_sample_count above it, the quads are no longer nets (the error
    is nearly white), so the sampler says so when it loads; at the full count they are."""
    warnings = []
    real_log = mi.Log
    monkeypatch.setattr(mi, "Log", lambda level, msg: warnings.append(msg)
                        if level == mi.LogLevel.Warn else real_log(level, msg))
    full = mi.load_dict({"type": "sobol", "sample_count": 4, "blue_noise": True})
    full.bind_film(film(8, 8))
    assert quads_that_are_nets(full, 8, 8, 2) == 16 and warnings == []
    short = mi.load_dict({"type": "sobol", "sample_count": 4, "max_sample_count": 16,
                          "blue_noise": True})
    short.bind_film(film(8, 8))
    assert quads_that_are_nets(short, 8, 8, 2) < 16
    assert len(warnings) == 1 and "max_sample_count 16 above sample_count 4" in warnings[0] \
        and "blue_noise" in warnings[0], warnings
    # a count that is not a power of two says it too
    warnings.clear()
    full.set_sample_count(12)
    assert len(warnings) == 1 and "not a power of two" in warnings[0] and \
        "blue_noise" in warnings[0], warnings


def test_unrandomised_blue_noise_refuses_an_image_of_several_tiles(rgb):
    """scramble='none' has no key to tell tiles apart, so an image beyond one Morton tile
    (here 64x64 with indices of 2^21: tiles of 32x32) would repeat its first tile; it is
    refused with the sizes, while one tile renders."""
    s = mi.load_dict({"type": "sobol", "sample_count": 4, "max_sample_count": 2 ** 21,
                      "blue_noise": True, "scramble": "none"})
    s.bind_film(film(64, 64))
    s.set_samples_per_wavefront(4)
    s.seed(0, 64 * 64 * 4)
    with pytest.raises(RuntimeError, match=r"scramble='none' needs the image in one Morton "
                                           r"tile.*64x64 pixels.*4 tiles of 32x32"):
        s.next_2d()
    s.bind_film(film(32, 32))
    s.seed(0, 32 * 32 * 4)
    p = s.next_2d()
    assert dr.width(p) == 32 * 32 * 4


@pytest.mark.parametrize("value", ["true", 1, 0, 0.5, "yes", ""])
def test_bad_values_are_refused_naming_the_parameter(rgb, value):
    with pytest.raises(Exception) as err:
        mi.load_dict({"type": "sobol", "blue_noise": value})
    assert "blue_noise must be a boolean" in " | ".join(exception_messages(err.value))


def test_table_and_scalar_variants_are_refused_with_the_reason(rgb):
    with pytest.raises(Exception) as err:
        mi.load_dict({"type": "sobol", "blue_noise": True, "table": True})
    assert "blue_noise and table" in " | ".join(exception_messages(err.value))
    use_variant("scalar_rgb")
    try:
        with pytest.raises(Exception) as err:
            mi.load_dict({"type": "sobol", "blue_noise": True})
        assert "blue_noise needs a JIT variant" in " | ".join(exception_messages(err.value))
        mi.load_dict({"type": "sobol", "blue_noise": False})      # false is fine there
    finally:
        use_variant("llvm_ad_rgb")


def cornell_dict(spp, props, size=16, **integrator):
    d = mi.cornell_box()
    d["integrator"] = {"type": "path", "max_depth": 8, **integrator}
    d["sensor"]["film"].update({"width": size, "height": size, "rfilter": {"type": "box"}})
    d["sensor"]["sampler"] = {"type": "sobol", "sample_count": spp, **props}
    return d


XML = """<scene version="3.0.0">
    <integrator type="path"><integer name="max_depth" value="3"/></integrator>
    <sensor type="perspective">
        <float name="fov" value="40"/>
        <transform name="to_world"><lookat origin="0, 0, 4" target="0, 0, 0" up="0, 1, 0"/></transform>
        <sampler type="sobol">
            <integer name="sample_count" value="16"/>
            <boolean name="blue_noise" value="$bn"/>
        </sampler>
        <film type="hdrfilm">
            <integer name="width" value="16"/><integer name="height" value="12"/>
            <rfilter type="box"/>
        </film>
    </sensor>
    <shape type="sphere"><bsdf type="diffuse"/></shape>
    <emitter type="constant"/>
</scene>"""


def test_from_scene_xml_and_bind_film(rgb):
    import lowdisc
    scene = mi.load_string(XML, bn="true")
    sampler = scene.sensors()[0].sampler()
    assert sampler.blue_noise and sampler.needs_film()
    assert lowdisc.bind_film(scene) == 1
    with lowdisc.render_guard():
        bn = np.array(mi.render(scene, seed=3))
        again = np.array(mi.render(scene, seed=3))
        plain = np.array(mi.render(mi.load_string(XML, bn="false"), seed=3))
    assert bn.shape == (12, 16, 3) and np.isfinite(bn).all()
    assert np.array_equal(bn, again) and not np.array_equal(bn, plain)
    assert not mi.load_string(XML, bn="false").sensors()[0].sampler().needs_film()


def test_load_scene_binds_the_film_itself(rgb):
    import lowdisc
    from lowdisc import benchmark_scenes as bs
    scene = bs.load("cornell", "sobol-bn", 4, 8)
    with lowdisc.render_guard():
        img = np.array(mi.render(scene, seed=1))
    assert img.shape == (8, 8, 3) and np.isfinite(img).all() and img.max() > 0


def test_mitsubas_passes_give_the_one_pass_image(rgb):
    """samples_per_pass=4 of 16: the bound sampler renders each pixel's same 16 samples."""
    import lowdisc
    one = mi.load_dict(cornell_dict(16, {"blue_noise": True}, max_depth=3))
    four = mi.load_dict(cornell_dict(16, {"blue_noise": True}, max_depth=3,
                                     samples_per_pass=4))
    lowdisc.bind_film(one), lowdisc.bind_film(four)
    with lowdisc.render_guard():
        a, b = (np.array(mi.render(s, seed=2), dtype=np.float64) for s in (one, four))
    assert np.abs(a - b).max() <= 1e-5 * a.max()


def test_path_tracer_depth8_unbiased_with_blue_noise(rgb):
    """Mean brightness of a depth-8 Cornell box under blue-noise sobol equals
    independent's within a 4-sigma bound from the spread over seeds."""
    import lowdisc
    means = {}
    for name, props in (("independent", None), ("sobol", {"blue_noise": True})):
        d = cornell_dict(16, props or {}, size=32)
        if props is None:
            d["sensor"]["sampler"] = {"type": "independent", "sample_count": 16}
        scene = mi.load_dict(d)
        lowdisc.bind_film(scene)
        with lowdisc.render_guard():
            means[name] = np.array([np.mean(np.array(mi.render(scene, seed=s)))
                                    for s in range(8)])
        del scene
    a, b = means["independent"], means["sobol"]
    se = np.sqrt(a.var(ddof=1) / len(a) + b.var(ddof=1) / len(b))
    assert abs(a.mean() - b.mean()) < 4 * se + 1e-4 * a.mean(), (a.mean(), b.mean(), se)


def test_rendered_error_is_blue_and_unbiased_under_a_large_light():
    """A diffuse plane under a large triangle light (exact pixel values, direct light by
    solid angle), 32x32, 16 spp, 12 seeds: the seed mean of the image error is zero within
    4 standard errors, the MSE is the default's within 15%, and the error's low-frequency
    energy is well under the default's (measured 0.41x; asserted below 0.6x), which is
    white. (Not on the zone plate: where the integrand's local frequency nears the pixel
    spacing, neighbours' errors no longer cancel; docs/design.md.)"""
    import lowdisc
    from lowdisc.mitsuba_plugins.scenes import load_scene, plane_light_reference
    use_variant(jit_variant("mono"))
    try:
        errs = {}
        for label, props in (("default", None), ("blue", {"blue_noise": True})):
            scene = load_scene("plane_large_triangle", sampler="sobol", spp=16,
                               sampler_props=props, width=32, height=32)
            ref = plane_light_reference(scene)
            with lowdisc.render_guard():
                errs[label] = np.stack([np.array(mi.render(scene, seed=s))[..., 0] - ref
                                        for s in range(12)])
            del scene
    finally:
        use_variant("llvm_ad_rgb")
    b, d = errs["blue"], errs["default"]
    per_seed = b.mean(axis=(1, 2))
    assert abs(per_seed.mean()) < 4 * per_seed.std(ddof=1) / np.sqrt(len(per_seed)) + 1e-6
    assert abs(np.mean(b ** 2) / np.mean(d ** 2) - 1) < 0.15
    low_b, low_d = (error_spectrum.low_frequency_ratio(e[..., None]) for e in (b, d))
    assert 0.8 < low_d < 1.25 and low_b < 0.6 * low_d, (low_b, low_d)


def test_render_helpers_bind_the_film_themselves(rgb):
    """render_passes and render_progressive bind a blue-noise sampler's film: passes give
    the one-pass image, and the progressive loop (its own lane layout) renders."""
    import lowdisc
    from lowdisc import render
    scene = mi.load_dict(cornell_dict(16, {"blue_noise": True}, max_depth=3))
    split = render.render_passes(scene, 16, 4, seed=2)          # unbound before the call
    with lowdisc.render_guard():
        one = np.array(mi.render(scene, spp=16, seed=2), dtype=np.float64)
    assert np.abs(split - one).max() <= 1e-5 * one.max()
    fresh = mi.load_dict(cornell_dict(16, {"blue_noise": True}, max_depth=3))
    result = render.render_progressive(fresh, start_spp=8, max_spp=32, replicates=4)
    assert np.isfinite(result.image).all() and result.image.max() > 0


@pytest.mark.parametrize("film_props", [
    {"sample_border": True, "rfilter": {"type": "gaussian"}},           # crop + border
    {"crop_offset_x": 3, "crop_offset_y": 2, "crop_width": 10, "crop_height": 7}])
def test_bordered_and_cropped_films_are_laid_out_as_mitsuba_does(rgb, film_props):
    """The wavefront covers the crop, plus the filter's border where the film samples it:
    the bound sampler finds it a pass over the film (else it would raise) and renders."""
    import lowdisc
    d = cornell_dict(16, {"blue_noise": True}, max_depth=3)
    d["sensor"]["film"].update(film_props)
    scene = mi.load_dict(d)
    lowdisc.bind_film(scene)
    with lowdisc.render_guard():
        img = np.array(mi.render(scene, seed=1))
    crop = (film_props.get("crop_height", 16), film_props.get("crop_width", 16))
    assert img.shape[:2] == crop and np.isfinite(img).all() and img.max() > 0
