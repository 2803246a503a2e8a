"""Time projected-solid-angle sampling against an earlier version of its module, side by
side in one run (issue 13, task "speed").

``--before FILE`` is a copy of an earlier ``sampling/projected_solid_angle.py`` (e.g.
``git show 0976d9a:plugins/lowdisc/sampling/projected_solid_angle.py > /tmp/psa_before.py``).
Two measurements, each over interleaved rounds (lowdisc.timing.interleaved, medians):

- the sampler kernel alone: ``sample_projected_polygon`` on 2^20 lanes of one triangle
  and one rectangle (a kernel that writes directions and pdfs), float32 (llvm);
- ``lowdisc_direct`` renders (64x64, Owen-scrambled Sobol, 256 spp) of
  plane_large_triangle and cornell_box, with solid-angle sampling as the yardstick and
  PSA sampling through each module version (``light_shapes.psa`` swapped).

Also prints the number of Dr.Jit operations each version traces for the sampler.

    PYTHONPATH=plugins .venv/bin/python experiments/bench_psa.py --before /tmp/psa_before.py
"""

from __future__ import annotations

import argparse
import gc
import importlib.util

import numpy as np


def load_module(path, name):
    spec = importlib.util.spec_from_file_location(f"lowdisc.sampling.{name}", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--before", required=True)
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--size", type=int, default=64)
    ap.add_argument("--spp", type=int, default=256)
    args = ap.parse_args()
    import drjit as dr
    import mitsuba as mi
    mi.set_variant("llvm_ad_rgb")
    import lowdisc
    from lowdisc import timing
    from lowdisc.sampling import light_shapes
    from lowdisc.sampling import projected_solid_angle as after
    lowdisc.register()
    before = load_module(args.before, "projected_solid_angle_before")
    versions = {"before": before, "after": after}

    polys = {"triangle": [[0.2, -0.3, 1.0], [1.8, 0.1, 0.4], [0.1, 1.5, 0.3]],
             "rectangle": [[-1.0, 0.5, -0.3], [1.0, 0.5, -0.2], [1.0, 0.7, 0.7],
                           [-1.0, 0.7, 0.6]]}
    rng = np.random.default_rng(0)
    u = rng.random((2, 1 << 20)).astype(np.float32)
    print("sampler kernel, 2^20 lanes, float32 (median of rounds, s):")
    for shape, verts in polys.items():
        calls = {}
        for label, module in versions.items():
            def trace(module=module, verts=verts):
                vs = [mi.Vector3f(*p) + mi.Vector3f(0.0 * mi.Float(u[0])) for p in verts]
                d, pdf, _ = module.sample_projected_polygon(vs, mi.Vector3f(0, 0, 1),
                                                            mi.Point2f(u[0], u[1]))
                return d, pdf
            calls[label] = trace
            # operations traced: the size of the IR of one evaluation
            with dr.scoped_set_flag(dr.JitFlag.KernelHistory, True):
                dr.kernel_history()
                dr.eval(trace())
                hist = dr.kernel_history([dr.KernelType.JIT])
            print(f"  {shape} {label}: {sum(k.get('operation_count', 0) for k in hist)} "
                  "operations in its kernel")
        times = {label: [] for label in calls}
        for _ in range(args.rounds):
            for label, trace in calls.items():
                times[label].append(timing.time_kernel(trace)[1])
        med = {k: float(np.median(v)) for k, v in times.items()}
        print(f"  {shape}: before {med['before']:.4f}  after {med['after']:.4f}  "
              f"after/before {med['after'] / med['before']:.2f}")

    from lowdisc.mitsuba_plugins.scenes import load_scene
    print(f"renders {args.size}x{args.size}, sobol, {args.spp} spp (median of rounds, s):")
    for scene, variant in (("plane_large_triangle", "llvm_ad_mono"),
                           ("cornell_box", "llvm_ad_rgb")):
        mi.set_variant(variant)
        lowdisc.register()
        configs = [("solid_angle", after), ("projected_solid_angle", before),
                   ("projected_solid_angle", after)]
        loaded = {}
        for strategy, module in configs:
            loaded[(strategy, module.__name__)] = load_scene(
                scene, sampler="sobol", spp=args.spp, width=args.size, height=args.size,
                light_sampling=strategy)
        times = {key: [] for key in loaded}
        for r in range(args.rounds + 1):
            for (strategy, name), sc in loaded.items():
                light_shapes.psa = before if name == before.__name__ else after
                t = timing.time_kernel(lambda: mi.render(sc, seed=r))[1]
                if r:                      # round 0 compiles
                    times[(strategy, name)].append(t)
        light_shapes.psa = after
        med = {k: float(np.median(v)) for k, v in times.items()}
        sa = med[("solid_angle", after.__name__)]
        pb = med[("projected_solid_angle", before.__name__)]
        pa = med[("projected_solid_angle", after.__name__)]
        print(f"  {scene}: SA {sa:.3f}  PSA before {pb:.3f} ({pb / sa:.2f}x SA)  "
              f"PSA after {pa:.3f} ({pa / sa:.2f}x SA)  after/before {pa / pb:.2f}")
        del loaded
        gc.collect()


if __name__ == "__main__":
    main()
