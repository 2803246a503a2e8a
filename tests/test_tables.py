"""Look-up tables (the paper's section 5.2): a sampler reading its base points from a table
gives exactly the samples it generates on the fly, and its memory is bounded."""

import numpy as np
import pytest
from conftest import use_variant

mi = pytest.importorskip("mitsuba")

from lowdisc import sequences  # noqa: E402


@pytest.fixture(scope="module", autouse=True)
def rgb():
    use_variant("llvm_ad_rgb")


def samples(kind, table, scramble, spp=16, pixels=8, pairs=3):
    s = mi.load_dict({"type": kind, "sample_count": spp, "scramble": scramble, "table": table})
    s.set_samples_per_wavefront(spp)
    s.seed(7, spp * pixels)
    out = np.array([np.array(s.next_2d()) for _ in range(pairs)])
    s.seed(7, spp * pixels)
    out1 = np.array([np.array(s.next_1d()) for _ in range(pairs)])
    return out, out1, s


def table_serves(kind, scramble):
    """Whether a sampler of ``kind`` can read ``scramble``'s base words from a table."""
    family = sequences.record(kind)
    if family.own_table is not None:
        return False          # it always reads its own (tests/test_gfsr.py)
    try:
        family.impl.base_table_length(16, scramble)
    except ValueError:
        return False
    return True


CASES = [(k, sc) for k in sequences.SAMPLER_NAMES for sc in sequences.record(k).scrambles
         if table_serves(k, sc)]


@pytest.mark.parametrize("kind,scramble", CASES)
@pytest.mark.parametrize("spp", [16, 100])
def test_table_samples_equal_generated_ones(kind, scramble, spp):
    a, a1, _ = samples(kind, False, scramble, spp)
    b, b1, s = samples(kind, True, scramble, spp)
    assert np.array_equal(a, b) and np.array_equal(a1, b1)
    assert s.table_bytes() > 0


def test_table_memory_is_bounded_and_reported():
    s = mi.load_dict({"type": "sobol", "sample_count": 256, "table": True, "table_max_mb": 1e-4})
    s.set_samples_per_wavefront(256)
    s.seed(0, 256)
    with pytest.raises(ValueError, match="table_max_mb"):
        s.next_2d()
    ok = mi.load_dict({"type": "sobol", "sample_count": 256, "table": True})
    ok.set_samples_per_wavefront(256)
    ok.seed(0, 256)
    ok.next_2d()
    assert ok.table_bytes() == 256 * 8        # two words per point, 2^8 points


def test_unrandomised_sequence_table_covers_every_pixel():
    """Unrandomised Sobol reads one global sequence: its table has a block per pixel."""
    _, _, s = samples("sobol", True, "none", spp=16, pixels=8)
    assert s.table_bytes() == 8 * 16 * 8


def test_gfsr_always_reads_a_table():
    with pytest.raises(Exception, match="table must be true"):
        mi.load_dict({"type": "gfsr", "table": False})
    from lowdisc.sequences import gfsr
    _, _, s = samples("gfsr", True, "xor")
    assert s.table_bytes() == 4 * 2 * gfsr.WINDOW_POINTS     # the window table


def test_halton_table_refuses_scrambles_it_cannot_hold():
    with pytest.raises(Exception, match="scramble 'none' only"):
        mi.load_dict({"type": "halton", "table": True, "scramble": "owen"})


def test_table_in_a_scalar_variant_is_said_not_silent(monkeypatch):
    """Scalar variants generate every sample (Mitsuba's per-pixel seeds have no bounded
    range for a table): table=true there says so when the sampler loads, naming the
    option and the variant, and its samples are the generated ones; in llvm no warning."""
    warnings = []
    real_log = mi.Log
    monkeypatch.setattr(mi, "Log", lambda level, msg: warnings.append(msg)
                        if level == mi.LogLevel.Warn else real_log(level, msg))
    mi.load_dict({"type": "sobol", "sample_count": 16, "table": True})
    assert warnings == [], warnings
    use_variant("scalar_rgb")
    try:
        for kind, scramble in CASES:
            warnings.clear()
            s = mi.load_dict({"type": kind, "sample_count": 16, "table": True,
                              "scramble": scramble})
            said = [w for w in warnings if "table=true has no effect" in w]
            assert len(said) == 1 and "scalar_rgb" in said[0] and kind in said[0], warnings
            g = mi.load_dict({"type": kind, "sample_count": 16, "scramble": scramble})
            for sampler in (s, g):
                sampler.seed(3)
            assert np.array_equal([list(s.next_2d()) for _ in range(3)],
                                  [list(g.next_2d()) for _ in range(3)])
    finally:
        use_variant("llvm_ad_rgb")
