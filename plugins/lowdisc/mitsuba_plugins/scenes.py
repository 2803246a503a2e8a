"""Loading the project's scenes with a chosen sampler.

Scenes in ``scenes/`` take the sampler type and count as XML parameters (``$sampler``,
``$spp``). A sampler's own options (``scramble``, ``generator``, ...) cannot be passed that
way, because Mitsuba's built-in samplers would reject an unknown property; so
``load_scene`` parses the file, sets the options on the sampler node, and only then
instantiates the scene (Mitsuba 3.9's ``mi.parser`` API).
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

SCENES_ENV = "LOWDISC_SCENES"


def scenes_dir() -> Path:
    """The directory of the project's XML scenes (``$LOWDISC_SCENES`` overrides)."""
    if os.environ.get(SCENES_ENV):
        return Path(os.environ[SCENES_ENV])
    here = Path(__file__).resolve()
    for parent in here.parents:
        candidate = parent / "scenes"
        if (candidate / "zoneplate.xml").is_file() or (parent / "pyproject.toml").is_file():
            return candidate
    raise FileNotFoundError(f"cannot find the lowdisc scenes/ directory; set {SCENES_ENV}")


def scene_path(name: str) -> Path:
    """Path of scene ``name`` (a file in scenes/, with or without .xml, or any path)."""
    path = Path(name)
    if path.suffix == ".xml" and path.is_file():
        return path
    candidate = scenes_dir() / (name if name.endswith(".xml") else f"{name}.xml")
    if not candidate.is_file():
        available = sorted(p.stem for p in scenes_dir().glob("*.xml"))
        raise FileNotFoundError(f"unknown scene {name!r}; available: {', '.join(available)}")
    return candidate


def load_scene(name: str, sampler: str | None = None, spp: int | None = None,
               sampler_props: dict | None = None, integrator_props: dict | None = None,
               **params):
    """Load scene ``name`` with sampler type ``sampler`` at ``spp`` samples per pixel.

    ``sampler_props`` are extra properties of the sampler node (e.g. ``{"scramble":
    "none"}``), ``integrator_props`` of the integrator node (e.g. ``{"mis": "power"}``);
    ``params`` are the scene's other XML parameters (``width=128``, ...).
    """
    import mitsuba as mi
    from . import register
    register()
    args = {k: str(v) for k, v in params.items()}
    if sampler is not None:
        args["sampler"] = sampler
    if spp is not None:
        args["spp"] = str(int(spp))
    path = scene_path(name)
    # mi.load_file resolves meshes relative to the scene file; the parser API needs telling.
    resolver = mi.file_resolver()
    if str(path.parent) not in [str(p) for p in resolver]:
        resolver.prepend(str(path.parent))
    config = mi.parser.ParserConfig(mi.variant())
    state = mi.parser.parse_file(config, str(path), **args)
    for kind, props in ((mi.ObjectType.Sampler, sampler_props),
                        (mi.ObjectType.Integrator, integrator_props)):
        if not props:
            continue
        nodes = [n for n in state.nodes if n.type == kind]
        if len(nodes) != 1:
            raise ValueError(f"scene {name!r} has {len(nodes)} {kind.name.lower()} nodes; "
                             "expected one")
        for key, value in props.items():
            if not isinstance(key, str) or value is None:
                # the parser's node would refuse None with a TypeError that names no
                # property ("__setitem__(): incompatible function arguments"), and
                # mi.load_dict ends the process (SIGSEGV) on a None value, for Mitsuba's
                # own plugins too: say which property instead
                raise ValueError(f"{kind.name.lower()} property {key!r} of scene {name!r} "
                                 f"is {value!r}: a property needs a name (str) and a value "
                                 "(bool, int, float, str, ...), not None")
            nodes[0].props[key] = value
    mi.parser.transform_all(config, state)
    scene = mi.parser.instantiate(config, state)
    bind_films_needed(scene)
    return scene


def bind_films_needed(scene) -> int:
    """Bind each lowdisc sampler of ``scene`` that cannot render without its film (the
    sobol sampler's ``blue_noise`` option: ``needs_film()``) to its sensor's film, as
    ``lowdisc.bind_film`` does; returns how many. ``load_scene`` calls it, so lowdisc's
    own scenes render with blue noise as loaded; other samplers are left unbound, as
    Mitsuba's own loaders leave them."""
    bound = 0
    for sensor in scene.sensors():
        sampler = sensor.sampler()
        if getattr(sampler, "needs_film", lambda: False)():
            sampler.bind_film(sensor.film(), scene.integrator())
            bound += 1
    return bound


def plane_light_reference(scene, nodes: int = 6):
    """Exact image of a 'plane under one polygonal light' scene (scenes/plane_*.xml).

    Reads the geometry back from the loaded scene (the light's float32 vertices, its
    radiance, the plane's albedo, the orthographic camera's footprint), so the reference
    describes exactly what Mitsuba renders; returns (height, width) float64.
    """
    import mitsuba as mi
    from ..references import plane_light
    lights = [s for s in scene.shapes() if s.is_emitter()]
    planes = [s for s in scene.shapes() if not s.is_emitter()]
    if len(lights) != 1 or len(planes) != 1:
        raise ValueError("plane_light_reference needs one light shape and one plane")
    light = lights[0]
    verts = np.array(light.vertex_positions_buffer(), dtype=np.float64).reshape(-1, 3)
    faces = np.array(light.faces_buffer(), dtype=np.int64).reshape(-1, 3)
    if len(faces) != 1:
        raise ValueError("plane_light_reference supports a single-triangle light")
    params = mi.traverse(scene)
    radiance = _uniform_value(params, light.id(), "emitter.radiance.value")
    albedo = _uniform_value(params, planes[0].id(), "bsdf.reflectance.value")
    sensor = scene.sensors()[0]
    width, height = (int(v) for v in sensor.film().crop_size())
    # Footprint: world points of the film's corners, found by tracing the corner rays.
    def world_at(u, v):
        ray, _ = sensor.sample_ray(0.0, 0.5, mi.Point2f(u, v), mi.Point2f(0.5))
        o, d = np.array(ray.o).ravel(), np.array(ray.d).ravel()
        t = -o[2] / d[2]
        return o + t * d
    p00, p10, p01 = world_at(0.0, 0.0), world_at(1.0, 0.0), world_at(0.0, 1.0)
    if abs(p10[1] - p00[1]) > 1e-9 or abs(p01[0] - p00[0]) > 1e-9:
        raise ValueError("plane_light_reference needs a camera whose film axes are the "
                         "world x and y axes")
    return plane_light.pixel_averages(faces_to_vertices(verts, faces[0]), radiance, albedo,
                                      width, height, (p00[0], p10[0]), (p00[1], p01[1]),
                                      nodes=nodes)


def faces_to_vertices(verts, face):
    return verts[np.asarray(face)]


def _uniform_value(params, shape_id, key):
    import numpy as np
    full = f"{shape_id}.{key}"
    if full not in params:
        raise ValueError(f"expected a uniform {key} on shape {shape_id!r}")
    return float(np.array(params[full]).ravel()[0])
