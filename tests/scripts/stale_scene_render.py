"""Render a scene while a stale scene (garbage in a reference cycle) is still registered
with Mitsuba, and let the cyclic collector run inside the trace, between two of the
integrator's calls on emitters; run by tests/test_tracing.py in a subprocess, since the
failure it looks for aborts the process.

    python stale_scene_render.py guarded   # lowdisc as shipped: the guard holds the collector off
    python stale_scene_render.py unguarded # the guard neutralised: the collection frees the
                                           # stale scene mid-trace (Dr.Jit 1.5 aborts)

The collection is triggered where an allocation-triggered one could run: in the sampler's
second next_2d of the trace (the light sample, after the first emitter call), and only
when the collector is enabled, as the automatic one.
"""

import gc
import sys

import drjit as dr
import mitsuba as mi

from lowdisc import variants

mode = sys.argv[1]
variants.set_variant("llvm_ad_rgb")

from lowdisc.mitsuba_plugins import samplers  # noqa: E402

Sobol = samplers._REGISTERED[mi.variant()]["sobol"]


class CollectingSobol(Sobol):
    calls = 0

    def next_2d(self, active=True):
        CollectingSobol.calls += 1
        if CollectingSobol.calls == 2 and gc.isenabled():
            print(f"collected {gc.collect()} objects inside the trace", file=sys.stderr)
        return super().next_2d(active)


mi.register_sampler("collecting_sobol", lambda props: CollectingSobol(props))


def box(sampler):
    scene = mi.cornell_box()
    scene["sensor"]["sampler"] = {"type": sampler, "sample_count": 4}
    scene["sensor"]["film"]["width"] = scene["sensor"]["film"]["height"] = 16
    scene["integrator"] = {"type": "lowdisc_direct"}
    return scene


gc.disable()
gc.set_threshold(10 ** 9)          # only the collection above runs
stale = mi.load_dict(box("sobol"))
cycle = [stale]
cycle.append(cycle)
del stale, cycle                   # garbage, still registered: it waits for the collector
scene = mi.load_dict(box("collecting_sobol"))
gc.enable()
if mode == "unguarded":
    gc.disable = lambda: None      # what lowdisc did before it guarded its traces
elif mode != "guarded":
    raise SystemExit(f"mode must be 'guarded' or 'unguarded', got {mode!r}")
image = mi.render(scene)
print(f"rendered, mean {dr.mean(image, axis=None)}")
