"""The pattern registry (lowdisc.patterns.register): a pattern registered at run time, with
no source file of its own, renders through the study's pattern path (the generic
``lowdisc_pattern`` texture in scenes/pattern.xml), is scored against its closed-form
reference, and is a scene the command line accepts.

The toy pattern is a linear ramp f = x / width: a pixel's exact average is
(column + 0.5) / width, and an image mirrored left to right is far from it, so a wrong
orientation or an offset shows.
"""

import numpy as np
import pytest
from conftest import use_variant, jit_variant

from lowdisc import patterns


def ramp_image(x, y, width, height):
    return x * (1.0 / width) + 0.0 * y


def ramp_reference(width, height):
    return np.tile((np.arange(width) + 0.5) / width, (height, 1))


@pytest.fixture
def ramp():
    pattern = patterns.register(patterns.Pattern("test_ramp", ramp_image, ramp_reference))
    yield pattern
    patterns.unregister("test_ramp")


def test_registry_lists_the_paper_patterns_and_refuses_duplicates(ramp):
    assert patterns.names()[:2] == ("zoneplate", "diagonal_grid")
    assert "test_ramp" in patterns.names()
    with pytest.raises(ValueError, match="already registered"):
        patterns.register(ramp)
    with pytest.raises(ValueError, match="unknown pattern 'nope'"):
        patterns.get("nope")


def test_runtime_pattern_renders_through_the_study(ramp, tmp_path):
    pytest.importorskip("mitsuba")
    variant = jit_variant("mono")
    use_variant(variant)
    from lowdisc.study import part_patterns as study_patterns
    from lowdisc.study.specs import spec
    size = 8
    rows = study_patterns.render_job("test_ramp", spec("stratified"), 16, seeds=(0,),
                                     repeats=1, size=size, variant=variant, out_dir=tmp_path)
    assert [r["pattern"] for r in rows] == ["test_ramp"]
    # 4 x 4 jittered strata: each pixel's x-mean is within 1/8 px of its centre
    assert rows[0]["rmse_exact"] < 0.5 / 8 / size
    from lowdisc import images
    image = np.squeeze(images.read_exr(tmp_path / rows[0]["image"]))
    reference = ramp_reference(size, size)
    assert np.abs(image - reference).max() < 1.0 / 8 / size
    assert np.abs(image - reference[:, ::-1]).max() > 0.5   # not mirrored


def test_command_line_accepts_a_runtime_pattern(ramp):
    from lowdisc import cli
    args = cli.build_parser().parse_args(
        ["study", "--parts", "patterns", "--scenes", "test_ramp", "--samplers", "sobol",
         "--spp", "4", "--size", "8"])
    assert cli._study_config(args).patterns == ("test_ramp",)


@pytest.mark.parametrize("name", patterns.names())
def test_each_pattern_scene_uses_its_texture(name):
    from lowdisc.mitsuba_plugins.scenes import scene_path
    pattern = patterns.get(name)
    assert f'type="{pattern.texture}"' in scene_path(pattern.scene).read_text()


@pytest.mark.parametrize("name", patterns.names())
def test_generic_texture_renders_the_paper_patterns_bit_for_bit(name):
    mi = pytest.importorskip("mitsuba")
    use_variant(jit_variant("mono"))
    from lowdisc.mitsuba_plugins.scenes import load_scene
    own = load_scene(name, sampler="sobol", spp=4, width=16, height=12)
    generic = load_scene("pattern", pattern=name, sampler="sobol", spp=4, width=16, height=12)
    assert np.array_equal(np.array(mi.render(own, seed=3)), np.array(mi.render(generic, seed=3)))
