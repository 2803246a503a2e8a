"""The one place that picks a Mitsuba variant: precedence, and the refusal of an old libLLVM
before Mitsuba could abort the process."""

import pytest

from lowdisc import variants


def test_explicit_request_wins_over_environment(monkeypatch):
    monkeypatch.setenv(variants.ENV_VAR, "scalar_rgb")
    assert variants.choose_variant("llvm_ad_mono", "mono") == "llvm_ad_mono"


def test_environment_wins_over_automatic(monkeypatch):
    monkeypatch.setenv(variants.ENV_VAR, "scalar_rgb")
    assert variants.choose_variant(None, "mono") == "scalar_rgb"


def test_automatic_prefers_cuda_then_llvm_then_scalar(monkeypatch):
    monkeypatch.delenv(variants.ENV_VAR, raising=False)
    monkeypatch.setattr(variants, "cuda_works", lambda: False)
    monkeypatch.setattr(variants, "llvm_version", lambda: (19, 1, 7))
    assert variants.choose_variant(None, "rgb") == "llvm_ad_rgb"
    monkeypatch.setattr(variants, "llvm_version", lambda: (15, 0, 6))
    with pytest.warns(RuntimeWarning, match="falling back(.|\n)*1 ms per sample dimension"):
        assert variants.choose_variant(None, "mono") == "scalar_rgb"
    monkeypatch.setattr(variants, "cuda_works", lambda: True)
    # cuda_ad_* exists in the wheel; checking it needs a working device, which we faked.
    assert variants.choose_variant(None, "mono") == "cuda_ad_mono"


def test_old_llvm_is_refused_with_version_minimum_and_fix(monkeypatch):
    monkeypatch.setattr(variants, "llvm_version", lambda: (15, 0, 6))
    with pytest.raises(variants.VariantError) as err:
        variants.check_variant("llvm_ad_rgb")
    text = str(err.value)
    assert "15.0.6" in text and "19" in text and "apt-get install -y libllvm19" in text


def test_missing_llvm_is_refused(monkeypatch):
    monkeypatch.setattr(variants, "llvm_version", lambda: None)
    with pytest.raises(variants.VariantError, match="could not load any libLLVM"):
        variants.check_variant("llvm_ad_mono")


def test_unknown_variant_lists_the_available_ones():
    with pytest.raises(variants.VariantError, match="scalar_rgb"):
        variants.check_variant("llvm_ad_bogus")


def test_cuda_without_device_is_refused(monkeypatch):
    monkeypatch.setattr(variants, "cuda_works", lambda: False)
    with pytest.raises(variants.VariantError, match="CUDA"):
        variants.check_variant("cuda_ad_rgb")


def test_in_colour_keeps_the_backend(monkeypatch):
    monkeypatch.setattr(variants, "llvm_version", lambda: (19, 1, 7))
    assert variants.in_colour("llvm_ad_mono", "rgb") == "llvm_ad_rgb"
    assert variants.in_colour("scalar_rgb", "mono") == "scalar_rgb"   # no scalar_mono wheel
    with pytest.raises(ValueError, match="colour"):
        variants.choose_variant(None, "purple")
