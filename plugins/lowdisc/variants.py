"""The one place that chooses and checks a Mitsuba variant.

Order of precedence: an explicit request (``--variant`` on the command line, or the
``variant`` argument) wins, then the ``LOWDISC_VARIANT`` environment variable; otherwise
``cuda_ad_<colour>`` if a CUDA device works, ``llvm_ad_<colour>`` if the loaded libLLVM is
new enough, else ``scalar_<colour>`` with a warning.

Why the LLVM check: Mitsuba 3.9.1's CPU JIT variants load the system libLLVM at run time.
With LLVM 15 or 16, rendering even Mitsuba's own Cornell box aborts the whole process
(``LLVM ERROR: Cannot select: ... fminimum``), which no ``try`` can catch. LLVM 19 is the
oldest version measured to work, so anything older is refused here, before Mitsuba runs.
"""

from __future__ import annotations

import os
import warnings

MIN_LLVM = (19, 0, 0)
COLOURS = ("mono", "rgb", "spectral")
ENV_VAR = "LOWDISC_VARIANT"
LLVM_FIX = ("install libLLVM 19 (Debian/Ubuntu, as root: apt-get install -y libllvm19), "
            "or point DRJIT_LIBLLVM_PATH at a libLLVM.so of version >= 19, "
            "or choose a scalar_* or cuda_ad_* variant")


class VariantError(RuntimeError):
    """A Mitsuba variant was asked for that cannot run on this machine."""


def llvm_version() -> tuple[int, int, int] | None:
    """Version of the libLLVM that Dr.Jit loaded, or None if it loaded none."""
    import drjit as dr
    if not dr.has_backend(dr.JitBackend.LLVM):
        return None
    version = tuple(dr.detail.llvm_version())
    return None if version[0] < 0 else version


def cuda_works() -> bool:
    import drjit as dr
    try:
        return bool(dr.has_backend(dr.JitBackend.CUDA))
    except Exception:  # a broken driver must not stop a CPU run
        return False


def _scalar_name(colour: str) -> str:
    # Mitsuba's wheels ship no scalar_mono; scalar_rgb renders grey patterns identically.
    return "scalar_rgb" if colour == "mono" else f"scalar_{colour}"


def check_variant(name: str) -> str:
    """Raise VariantError unless variant ``name`` exists and can run here."""
    import mitsuba as mi
    available = mi.variants()
    if name not in available:
        raise VariantError(f"unknown Mitsuba variant {name!r}; this build has: "
                           + ", ".join(available))
    if name.startswith("llvm_"):
        version = llvm_version()
        if version is None:
            raise VariantError(f"variant {name!r} needs libLLVM >= {MIN_LLVM[0]}, but Dr.Jit "
                               f"could not load any libLLVM; fix: {LLVM_FIX}")
        if version < MIN_LLVM:
            raise VariantError(
                f"variant {name!r} needs libLLVM >= {'.'.join(map(str, MIN_LLVM))}, but Dr.Jit "
                f"loaded libLLVM {'.'.join(map(str, version))}, which aborts Mitsuba 3.9.1 "
                f"while compiling kernels; fix: {LLVM_FIX}")
    if name.startswith("cuda_") and not cuda_works():
        raise VariantError(f"variant {name!r} needs a working CUDA device and driver; "
                           "none was found (choose an llvm_ad_* variant, or for single "
                           "renders and tests a scalar_* one)")
    return name


def choose_variant(requested: str | None = None, colour: str = "rgb") -> str:
    """Name of the variant to use (checked), following the precedence above."""
    if colour not in COLOURS:
        raise ValueError(f"colour must be one of {', '.join(COLOURS)}, not {colour!r}")
    explicit = requested or os.environ.get(ENV_VAR) or None
    if explicit:
        return check_variant(explicit)
    if cuda_works():
        return check_variant(f"cuda_ad_{colour}")
    version = llvm_version()
    if version is not None and version >= MIN_LLVM:
        return check_variant(f"llvm_ad_{colour}")
    found = "none" if version is None else ".".join(map(str, version))
    name = _scalar_name(colour)
    warnings.warn(f"no CUDA device and no libLLVM >= {MIN_LLVM[0]} (found: {found}); falling back "
                  f"to the slow {name} variant, where lowdisc's Python samplers cost about 1 ms "
                  f"per sample dimension (a 16x16 image at 16 spp takes about half a minute, "
                  f"against milliseconds in a JIT variant). For the JIT variants: {LLVM_FIX}",
                  RuntimeWarning, stacklevel=2)
    return check_variant(name)


def set_variant(requested: str | None = None, colour: str = "rgb") -> str:
    """Choose a variant, activate it in Mitsuba, register lowdisc's plugins; return its name."""
    import mitsuba as mi
    name = choose_variant(requested, colour)
    if mi.variant() != name:
        mi.set_variant(name)
    from . import mitsuba_plugins as plugins
    plugins.register()
    return name


def in_colour(requested: str | None, colour: str) -> str:
    """The variant of the same backend as ``requested`` in colour mode ``colour``.

    Parts of a study need different colour modes (mono for grey patterns, rgb for coloured
    scenes): ``in_colour("cuda_ad_mono", "rgb") == "cuda_ad_rgb"``. With no request (and no
    ``LOWDISC_VARIANT``) the automatic choice is made for that colour.
    """
    requested = requested or os.environ.get(ENV_VAR) or None
    if not requested:
        return choose_variant(None, colour)
    backend, _, current = requested.rpartition("_")
    if current not in COLOURS or not backend:
        return check_variant(requested)  # e.g. a polarized variant: use as given
    if backend == "scalar":
        return check_variant(_scalar_name(colour))
    return check_variant(f"{backend}_{colour}")
