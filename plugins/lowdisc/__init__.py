"""lowdisc: low-discrepancy samplers for Mitsuba 3, and the study of what they cost.

``lowdisc.sequences`` holds the sequence math (numpy and Dr.Jit), ``lowdisc.metrics`` the
discrepancy and image-error measures, ``lowdisc.mitsuba_plugins`` the Mitsuba plugins. After
``mi.set_variant(...)``, call ``lowdisc.register()`` (again after any variant change) so
that scenes can say ``<sampler type="sobol">``. Render inside ``lowdisc.render_guard()`` (or
free finished scenes with ``gc.collect()``): see ``lowdisc.tracing`` for the Dr.Jit abort
it prevents. ``lowdisc.bind_film(scene)`` lets the scene's samplers render the multi-pass
images Mitsuba makes of wavefronts over 2^32 samples (see ``lowdisc.render``), and gives
sobol's ``blue_noise`` option the image size it needs.
"""

__version__ = "0.1.0"

from .tracing import free_garbage, render_guard  # noqa: E402  (see lowdisc.tracing)

# The subpackages a user reaches as ``lowdisc.<name>`` after a bare ``import lowdisc``,
# imported on first use (so that ``import lowdisc`` stays light: no Mitsuba, no SciPy).
SUBMODULES = ("sequences", "metrics", "variants", "render", "sampling", "patterns",
              "references", "study", "images", "benchmark_scenes", "mitsuba_plugins")


def __getattr__(name: str):
    if name in SUBMODULES:
        import importlib
        return importlib.import_module(f".{name}", __name__)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(SUBMODULES))


def register(variant: str | None = None) -> None:
    """Register every lowdisc plugin for the active Mitsuba variant (or set ``variant``)."""
    from . import mitsuba_plugins as plugins
    plugins.register(variant)


def bind_film(scene, integrator=None) -> int:
    """Bind every lowdisc sampler of ``scene``'s sensors to its sensor's film, and to the
    integrator that will render (default: the scene's), so that it renders Mitsuba's
    multi-pass renders correctly, and so that sobol's ``blue_noise`` option, which needs
    the image's width and height, can render at all (``lowdisc.render.bind_film``).
    Returns how many samplers were bound."""
    from .render import bind_film as bind
    return bind(scene, integrator)
