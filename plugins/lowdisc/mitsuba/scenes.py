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
               sampler_props: dict | None = None, **params):
    """Load scene ``name`` with sampler type ``sampler`` at ``spp`` samples per pixel.

    ``sampler_props`` are extra properties of the sampler node (e.g. ``{"scramble":
    "none"}``); ``params`` are the scene's other XML parameters (``width=128``, ...).
    """
    import mitsuba as mi
    from . import register
    register()
    args = {k: str(v) for k, v in params.items()}
    if sampler is not None:
        args["sampler"] = sampler
    if spp is not None:
        args["spp"] = str(int(spp))
    config = mi.parser.ParserConfig(mi.variant())
    state = mi.parser.parse_file(config, str(scene_path(name)), **args)
    if sampler_props:
        nodes = [n for n in state.nodes if n.type == mi.ObjectType.Sampler]
        if len(nodes) != 1:
            raise ValueError(f"scene {name!r} has {len(nodes)} sampler nodes; expected one")
        for key, value in sampler_props.items():
            nodes[0].props[key] = value
    mi.parser.transform_all(config, state)
    return mi.parser.instantiate(config, state)
