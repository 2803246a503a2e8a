"""The scenes part of the study: samplers on path-traced scenes (issue 12).

One job per (scene, size, spp) renders every sampler of ``config.scene_samplers`` (and
``independent``, the time base) in paired rounds, one round per seed, and scores the
images against a reference of independent renders with its own noise subtracted
(``lowdisc.benchmark_scenes``: scenes, references, scores; ``experiments/bench_scenes.py``
is the stand-alone benchmark, which also runs the spectral Cornell box). The job is its
own timing group (one per scene, size and spp, all samplers), so its times are compared
only with each other. References are cached in ``references/`` of the study directory.
The study renders the benchmark's RGB scenes (its colour modes are mono and rgb).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .. import benchmark_scenes as bs
from .parts import Part, bind, runnable
from .runner import Job, Need, render_cost


def _scenes() -> tuple:
    return tuple(n for n, s in bs.SCENES.items() if s.colour == "rgb")


def _samplers(config) -> tuple:
    labels = tuple(config.scene_samplers)
    return labels if "independent" in labels else ("independent",) + labels


def _reference(scene: str, size: int, config, out_dir, variant: str) -> bs.Reference:
    path = (Path(out_dir) / "references" /
            f"scene-{scene}-{size}px-{config.scene_ref_renders}x{config.scene_ref_spp}spp-"
            f"{variant}.npz")
    if path.is_file():
        try:
            z = np.load(path)
            return bs.Reference(z["mean"], z["var_of_mean"], int(z["renders"]), int(z["spp"]))
        except (OSError, ValueError, KeyError) as err:
            print(f"lowdisc: recomputing a reference: {path}: {err}")
    ref = bs.reference(scene, size, config.scene_ref_spp, config.scene_ref_renders)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp.npz")
    np.savez(tmp, mean=ref.mean, var_of_mean=ref.var_of_mean, renders=ref.renders, spp=ref.spp)
    tmp.replace(path)
    return ref


def make_reference(scene: str, size: int, config, out_dir, *, variant: str) -> None:
    _reference(scene, size, config, out_dir, variant)


def scene_job(scene: str, size: int, spp: int, config, out_dir, *, variant: str) -> list[dict]:
    ref = _reference(scene, size, config, out_dir, variant)
    rows = bs.compare(scene, size, spp, _samplers(config), config.scene_seeds, ref)
    for r in rows:
        r.update(part="scenes", variant=variant)
    return rows


def jobs(config, job_id, out_dir) -> list[Job]:
    out = []
    for scene in config.scene_scenes:
        for n in config.scene_spp:
            jid = job_id(colour="rgb", kind="scene", scene=scene, samplers=list(_samplers(config)),
                         spp=n, size=config.scene_size, seeds=config.scene_seeds,
                         ref=[config.scene_ref_renders, config.scene_ref_spp])
            out.append(Job(jid, "scenes", "rgb", f"scene {scene} {n} spp, every sampler",
                           bind(scene_job, scene, config.scene_size, n, config, out_dir),
                           timing_group=f"scenes {scene} {config.scene_size}px {n}spp",
                           needs=(Need(f"scene reference {scene} {config.scene_size}px "
                                       f"{config.scene_ref_renders}x{config.scene_ref_spp}spp",
                                       "rgb", bind(make_reference, scene, config.scene_size,
                                                   config, out_dir),
                                       cost=render_cost(config.scene_ref_renders,
                                                        config.scene_size ** 2
                                                        * config.scene_ref_spp)),),
                           cost=render_cost(len(_samplers(config)) * config.scene_seeds,
                                            config.scene_size ** 2 * n)))
    return out


def report(doc, config, rows, out_dir) -> list[str]:
    sr = [r for r in rows if r.get("part") == "scenes"]
    if not sr:
        return []
    doc.heading("Path-traced scenes")
    for scene in dict.fromkeys(r["scene"] for r in sr):
        header, body = bs.table(sr, scene)
        r0 = next(r for r in sr if r["scene"] == scene)
        doc.table(header, body,
                  f"{scene} ({bs.SCENES[scene].about}), {r0['size']}x{r0['size']}, depth "
                  f"{r0['max_depth']}, {r0['seeds']} seeds: relative RMSE against "
                  f"{r0['ref_renders']} x {r0['ref_spp']}-spp independent renders (their "
                  "noise subtracted) / time over independent's (paired) / relative RMSE at "
                  "equal time / bias t-statistic.")
    header, body = bs.verdict(sr)
    if not body:
        return []
    doc.table(header, body, "sobol (the default) against the best of Mitsuba's samplers at "
              "equal time, and its bias.")
    met = sum(1 for b in body if b[3] == "yes")
    biased = [f"{r['sampler']} ({r['scene']}, {r['spp']} spp, t = {r['bias_t']:+.1f})"
              for r in sr if abs(r["bias_t"]) >= 3]
    return [f"**Path-traced scenes:** sobol's error at equal time is at most 0.8x the best "
            f"of Mitsuba's samplers in {met} of {len(body)} scene and spp configurations; "
            + (f"|bias t| >= 3: {', '.join(biased)}." if biased else
               "no sampler's mean differs from the reference by 3 standard errors.")]


def _configure(config, option: str, value) -> None:
    if option == "--samplers":
        config.scene_samplers = runnable(value, "scenes")
    elif option == "--scenes":
        config.scene_scenes = tuple(v for v in value if v in _scenes())
    elif option == "--spp":
        config.scene_spp = value
    elif option == "--size":
        config.scene_size = value


def _renders(config):
    out = [(config.scene_size, n, _samplers(config), "") for n in config.scene_spp]
    out.append((config.scene_size, config.scene_ref_spp, ("independent",), "its references"))
    return out


PART = Part("scenes", jobs, report, scenes=_scenes,
            selection=lambda config: (config.scene_scenes, config.scene_samplers),
            renders=_renders, options=("--seeds",), configure=_configure,
            samplers_used=_samplers)
