"""Where the Cornell box's noise comes from, for solid-angle and projected-solid-angle
light sampling: the seed noise (RMS over pixels of the standard deviation across 4
seeds, relative to the RMS of the seeds' mean image) of scenes/cornell_box.xml at 64x64,
64 spp, Owen-scrambled Sobol, light hidden, with and without the BSDF samples.

    PYTHONPATH=plugins .venv/bin/python experiments/psa_cornell_noise.py
"""

import numpy as np


def main(spp=64, size=64, seeds=(1, 2, 3, 4)):
    import mitsuba as mi
    mi.set_variant("llvm_ad_rgb")
    import lowdisc
    from lowdisc.study import part_lights
    from lowdisc.study.specs import spec
    lowdisc.register()
    for bsdf_samples in (0, 1):
        for strategy in ("solid_angle", "projected_solid_angle"):
            scene = part_lights.load_light_scene("cornell_box", spec("sobol"), spp, size,
                                                 strategy)
            integrator = mi.load_dict({"type": "lowdisc_direct", "light_sampling": strategy,
                                       "bsdf_samples": bsdf_samples, "hide_emitters": True})
            with lowdisc.render_guard():
                imgs = np.array([np.array(mi.render(scene, seed=s, integrator=integrator))
                                 for s in seeds], dtype=np.float64)
            noise = np.sqrt(np.mean(imgs.var(axis=0, ddof=1))) / np.sqrt(
                np.mean(imgs.mean(axis=0) ** 2))
            print(f"bsdf_samples={bsdf_samples} {strategy}: seed noise {noise:.4g}")
            del scene, integrator


if __name__ == "__main__":
    import argparse
    # no options: the measurement is fixed (the docstring says what it runs); --help works
    argparse.ArgumentParser(description=__doc__,
                            formatter_class=argparse.RawDescriptionHelpFormatter).parse_args()
    main()
