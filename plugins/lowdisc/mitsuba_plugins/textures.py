"""Mitsuba 3 textures of the two analytic test patterns (``lowdisc.patterns``): plugin types
``zoneplate`` (width, height, optional k) and ``diagonal_grid`` (width, height, spacing,
line_width), after Doi, Yamaguchi and Chiba (1997), section 4, and ``lowdisc_pattern``
(width, height, pattern), which renders any pattern of the registry
(``lowdisc.patterns.register``) by name, so that a new pattern needs no texture here.
width and height are integers (``validation.check_int``: 8.0 is refused); k is at most
``patterns.zoneplate_max_k`` for the film and the variant's precision (beyond it the
variant's floats cannot render the rings), and every error names the texture.

A texture evaluates its pattern at the film point of the surface uv: x = u W, y = (1 - v) H.
That is the film point when Mitsuba's ``rectangle`` (v grows along its local +y) fills an
``orthographic`` film viewed with +y up, as in ``scenes/zoneplate.xml`` and
``scenes/diagonal_grid.xml``; as the radiance of an ``area`` emitter seen through a box
filter, each pixel then averages the pattern over its square. The pattern code is the
same one the numpy analysis runs, traced into the kernel in JIT variants.

The patterns are grey: ``eval`` returns the value in every channel or wavelength, so the
textures work in mono, RGB and spectral variants. ``mean`` is the exact image average
(from ``lowdisc.references``), ``max`` is 1, and ``sample_position`` samples uv
uniformly, so the textures also serve as emitters under next-event estimation.
"""

from __future__ import annotations

from .. import patterns
from ..validation import check_int


def _parameter(props, name: str, default=None):
    """``props[name]``, or ``default``; a missing parameter without default is an error."""
    if name in props:
        return props[name]
    if default is None:
        raise ValueError(f"{name} is required: a positive integer, the film's {name} in "
                         f"pixels (texture parameter {name!r})")
    return default


def _size(kind: str, props, name: str) -> int:
    """Texture parameter ``name`` (width or height): an integer >= 1 by the package's one
    integer rule (8.0 and "8" are refused, as for the samplers' counts)."""
    return check_int(_named(kind, _parameter, props, name), name, 1,
                     what=f" (the film's {name} in pixels, {kind} texture)")


def _named(kind: str, check, *args):
    """``check(*args)``, its ValueError naming the texture (the message still starts with
    the parameter's name)."""
    try:
        return check(*args)
    except ValueError as err:
        raise ValueError(f"{err} ({kind} texture)") from None


def _precisions() -> tuple[str, str]:
    """(arithmetic, film coordinates) of the active variant: a JIT variant evaluates the
    pattern in its Float; a scalar variant in numpy float64, at float32 coordinates
    unless the variant is a double one."""
    import drjit as dr
    import mitsuba as mi
    coordinates = "float64" if "double" in mi.variant() else "float32"
    return (coordinates if dr.is_jit_v(mi.Float) else "float64"), coordinates


def _classes():
    """The texture classes, built for the active variant (``mi.Texture`` is per variant)."""
    import drjit as dr
    import mitsuba as mi

    class PatternTexture(mi.Texture):
        """A grey pattern over the film, evaluated at the film point of the surface uv."""

        kind = ""

        def __init__(self, props):
            mi.Texture.__init__(self, props)
            self.width = _size(self.kind, props, "width")
            self.height = _size(self.kind, props, "height")
            self._mean = None

        def value(self, x, y):
            raise NotImplementedError

        def reference(self):
            raise NotImplementedError

        def eval_1(self, si, active=True):
            x = si.uv.x * self.width
            y = (1.0 - si.uv.y) * self.height
            f = self.value(x, y)
            return f if dr.is_array_v(f) else mi.Float(float(f))

        def eval(self, si, active=True):
            return mi.UnpolarizedSpectrum(self.eval_1(si, active))

        def eval_3(self, si, active=True):
            return mi.Color3f(self.eval_1(si, active))

        def mean(self):
            if self._mean is None:
                self._mean = float(self.reference().mean())
            return mi.Float(self._mean)

        def max(self):
            return 1.0

        def is_spatially_varying(self):
            return True

        def sample_position(self, sample, active=True):
            return mi.Point2f(sample), mi.Float(1.0)

        def pdf_position(self, p, active=True):
            return mi.Float(1.0)

        def resolution(self):
            return mi.ScalarVector2i(self.width, self.height)

        def to_string(self):
            return f"{type(self).__name__}[{self.describe()}]"

        def describe(self):
            return f"width={self.width}, height={self.height}"

    class ZonePlateTexture(PatternTexture):
        """(1 + cos(k r^2)) / 2 about the film centre; k defaults to pi / width."""

        kind = "zoneplate"

        def __init__(self, props):
            super().__init__(props)
            # refused beyond what the variant's floats can render, not rendered wrong
            self.k = _named(self.kind, patterns.check_zoneplate_k, self.width, self.height,
                            props["k"] if "k" in props else None, *_precisions(),
                            f" texture in {mi.variant()}")

        def value(self, x, y):
            return patterns.zoneplate(x, y, self.width, self.height, self.k)

        def reference(self):
            from ..references import zoneplate
            return zoneplate(self.width, self.height, self.k)

        def describe(self):
            return f"{super().describe()}, k={self.k!r}"

    class DiagonalGridTexture(PatternTexture):
        """1 on the lines x +- y = spacing m (width line_width), 0 elsewhere."""

        kind = "diagonal_grid"

        def __init__(self, props):
            super().__init__(props)
            self.spacing, self.line_width = _named(
                self.kind, patterns.check_grid, _parameter(props, "spacing", 16.0),
                _parameter(props, "line_width", 0.5))

        def value(self, x, y):
            return patterns.diagonal_grid(x, y, self.spacing, self.line_width)

        def reference(self):
            from ..references import diagonal_grid
            return diagonal_grid(self.width, self.height, self.spacing, self.line_width)

        def describe(self):
            return f"{super().describe()}, spacing={self.spacing!r}, line_width={self.line_width!r}"

    class RegisteredPatternTexture(PatternTexture):
        """Any pattern of the registry (``patterns.register``), named by its ``pattern``
        parameter: a new pattern renders without a texture class of its own."""

        kind = patterns.GENERIC_TEXTURE

        def __init__(self, props):
            super().__init__(props)
            if "pattern" not in props:
                raise ValueError(f"pattern is required: the name of a registered pattern "
                                 f"({', '.join(patterns.names())}; {self.kind} texture)")
            self.pattern = _named(self.kind, patterns.get, props["pattern"])

        def value(self, x, y):
            return self.pattern.image(x, y, self.width, self.height)

        def reference(self):
            return self.pattern.reference(self.width, self.height)

        def describe(self):
            return f"{super().describe()}, pattern={self.pattern.name!r}"

    return {"zoneplate": ZonePlateTexture, "diagonal_grid": DiagonalGridTexture,
            patterns.GENERIC_TEXTURE: RegisteredPatternTexture}


def register() -> None:
    """Register ``zoneplate``, ``diagonal_grid`` and ``lowdisc_pattern`` for the active
    Mitsuba variant."""
    import mitsuba as mi
    if mi.variant() is None:
        raise RuntimeError("lowdisc.mitsuba_plugins.textures.register(): no Mitsuba variant is "
                           "active; call mi.set_variant(...) first")
    if mi.variant() in _REGISTERED:
        return
    for name, cls in _classes().items():
        mi.register_texture(name, cls)
    _REGISTERED.add(mi.variant())


_REGISTERED: set[str] = set()   # variants whose texture classes are registered
