"""Which MIS heuristic for which light sampling: lowdisc_direct on
scenes/plane_large_triangle.xml (exact reference, Lambert's formula), 16x16 pixels, 16 spp,
6 seeds, Owen-scrambled Sobol and independent pixel positions, solid-angle and
projected-solid-angle light sampling, each with the power, balance and max heuristics:
relative RMSE (RMSE over all seeds' pixels / RMS of the reference) and NaN pixels.

    PYTHONPATH=plugins .venv/bin/python experiments/psa_mis_heuristics.py
"""

import gc

import numpy as np


def main(seeds=range(6)):
    import mitsuba as mi
    mi.set_variant("llvm_ad_mono")
    import lowdisc
    from lowdisc.mitsuba_plugins.scenes import load_scene, plane_light_reference
    lowdisc.register()
    for sampler in ("sobol", "independent"):
        scene = load_scene("plane_large_triangle", sampler=sampler, spp=16, width=16,
                           height=16, light_sampling="solid_angle")
        ref = plane_light_reference(scene)
        for strategy in ("solid_angle", "projected_solid_angle"):
            for mis in ("power", "balance", "max"):
                integrator = mi.load_dict({"type": "lowdisc_direct",
                                           "light_sampling": strategy, "mis": mis})
                with lowdisc.render_guard():
                    imgs = np.array([np.array(mi.render(scene, seed=s,
                                                        integrator=integrator))[..., 0]
                                     for s in seeds], dtype=np.float64)
                rel = np.sqrt(np.mean((imgs - ref) ** 2)) / np.sqrt(np.mean(ref ** 2))
                print(f"{sampler:11s} {strategy:21s} {mis:7s} relative RMSE {rel:.3g}  "
                      f"NaN {int(np.isnan(imgs).sum())}", flush=True)
                del integrator
        del scene
        gc.collect()


if __name__ == "__main__":
    import argparse
    # no options: the measurement is fixed (the docstring says what it runs); --help works
    argparse.ArgumentParser(description=__doc__,
                            formatter_class=argparse.RawDescriptionHelpFormatter).parse_args()
    main()
