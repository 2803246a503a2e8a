"""The one rule for integer parameters, shared by every part of lowdisc.

Plugin properties, command-line values, sequence counts and function arguments all pass
through ``check_int``: Python or numpy integers only (4.0, True and "4" are refused, never
truncated or converted), within a stated range, and the message names the parameter, the
range and the value given, in one style: ``<name> must be an integer in lo..hi, got x``.
"""

from __future__ import annotations

import numpy as np


def is_int(x) -> bool:
    """A Python or numpy integer, and not a bool."""
    return isinstance(x, (int, np.integer)) and not isinstance(x, bool)


def check_int(value, name: str, lo: int, hi: int | None = None, what: str = "") -> int:
    """``value`` as an int, or ValueError naming ``name`` and the range lo..hi (hi None: no
    upper bound; ``what`` is added after the range, e.g. " (2^32)")."""
    if not is_int(value) or value < lo or (hi is not None and value > hi):
        span = f"in {lo}..{hi}" if hi is not None else f">= {lo}"
        raise ValueError(f"{name} must be an integer {span}{what}, got {value!r}")
    return int(value)
