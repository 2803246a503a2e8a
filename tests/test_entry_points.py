"""The command runs the same way as ``lowdisc`` and as ``python -m lowdisc``."""

import subprocess
import sys


def test_python_dash_m_lowdisc_is_the_lowdisc_command():
    done = subprocess.run([sys.executable, "-m", "lowdisc", "--help"], capture_output=True,
                          text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    for command in ("study", "sequences", "info"):
        assert command in done.stdout
    bad = subprocess.run([sys.executable, "-m", "lowdisc", "study", "--parts", "nope"],
                         capture_output=True, text=True, timeout=300)
    assert bad.returncode == 2 and "unknown part 'nope'" in bad.stderr, bad.stderr


def test_mitsuba_entry_point_module_registers_on_import_and_reload():
    """The module that pyproject.toml names in the ``mitsuba`` entry-point group registers
    the plugins when imported with a variant active, and again when reloaded after a
    variant change: what Mitsuba 3.10's discovery (pull request #1943) does with it."""
    import importlib
    import tomllib
    from pathlib import Path

    import pytest
    from conftest import use_variant
    mi = pytest.importorskip("mitsuba")
    project = tomllib.loads((Path(__file__).parents[1] / "pyproject.toml").read_text())
    target = project["project"]["entry-points"]["mitsuba"]["lowdisc"]
    assert ":" not in target, "the discovery imports a module; it calls nothing"
    use_variant("scalar_rgb")
    module = importlib.import_module(target)
    assert mi.load_dict({"type": "sobol"}).sample_count() == 4
    use_variant("llvm_ad_rgb")
    from lowdisc.mitsuba_plugins import samplers
    samplers._REGISTERED.pop(mi.variant(), None)   # as if this variant had not been seen
    importlib.reload(module)
    assert mi.variant() in samplers._REGISTERED
    assert mi.load_dict({"type": "halton"}).sample_count() == 4


def test_the_subpackages_are_reached_from_a_bare_import():
    # as the README writes them: lowdisc.sequences.points, lowdisc.variants.set_variant,
    # lowdisc.metrics, lowdisc.render, after `import lowdisc` alone (a fresh interpreter:
    # this one has imported them all); and the bare import stays light
    code = ("import sys, lowdisc\n"
            "assert 'mitsuba' not in sys.modules and 'scipy' not in sys.modules\n"
            "assert lowdisc.sequences.points('sobol', 4, 2).shape == (4, 2)\n"
            "assert callable(lowdisc.variants.set_variant)\n"
            "assert callable(lowdisc.metrics.discrepancy.l2_star_discrepancy)\n"
            "assert callable(lowdisc.render.render_passes)\n"
            "assert 'sequences' in dir(lowdisc)\n"
            "try:\n    lowdisc.nope\nexcept AttributeError as err:\n"
            "    assert \"has no attribute 'nope'\" in str(err)\n"
            "else:\n    raise SystemExit('lowdisc.nope resolved')\n")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 0, done.stderr
