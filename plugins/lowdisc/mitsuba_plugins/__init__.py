"""Mitsuba 3 plugins of lowdisc: samplers, pattern textures, light-sampling integrators.

Mitsuba 3.9.1 has no plugin discovery: Python plugins are registered per variant with
``mi.register_*``. ``register()`` does that for the active variant and must be called again
after ``mi.set_variant`` switches to another (Mitsuba's discovery, merged for 3.10,
imports ``lowdisc.autoregister`` through the ``mitsuba`` entry point in pyproject.toml,
which calls it).
"""

from __future__ import annotations

import importlib

# Modules that provide a ``register()`` of their own, in registration order.
_PLUGIN_MODULES = ("samplers", "textures", "integrators")


def register(variant: str | None = None) -> None:
    """Register every lowdisc plugin for ``variant`` (default: the active one)."""
    import mitsuba as mi
    if variant is not None and mi.variant() != variant:
        mi.set_variant(variant)
    if mi.variant() is None:
        raise RuntimeError("lowdisc.register(): no Mitsuba variant is active; call "
                           "mi.set_variant(...) first or pass variant=")
    for name in _PLUGIN_MODULES:
        importlib.import_module(f"{__name__}.{name}").register()
