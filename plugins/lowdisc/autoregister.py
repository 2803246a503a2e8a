"""Importing this module registers lowdisc's plugins for the active Mitsuba variant.

It is the module that ``pyproject.toml`` names in the ``mitsuba`` entry-point group.
Mitsuba 3.9.1 has no plugin discovery; the discovery that Mitsuba merged for 3.10
(mitsuba-renderer/mitsuba3 pull request #1943, August 2026) imports the module named by
each entry point of that group when a variant first becomes active, and reloads it after
every later variant change, expecting registration at module scope. So this module
registers on import (and again on reload); with no active variant it does nothing, and
``lowdisc.register()`` after ``mi.set_variant`` stays the way on Mitsuba 3.9.1.
"""

import mitsuba as _mi

if _mi.variant() is not None:
    from . import register as _register

    _register()
