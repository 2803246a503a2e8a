"""A sharper bias check than bench_scenes.py's: many seeds of small renders, compared by
their image means against independent's (a two-sample t over seeds, exact degrees of
freedom, no assumption about pixels). For the cells bench_scenes.py flags with |t| >= 3
from a handful of seeds.

    python experiments/scene_bias_check.py SCENE SPP [--seeds 24] [--size 32]
        [--samplers sobol,sobol-2d,ldsampler,multijitter]
"""

from __future__ import annotations

import argparse

import numpy as np

from lowdisc import benchmark_scenes as bs


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("scene", choices=list(bs.SCENES))
    ap.add_argument("spp", type=int)
    ap.add_argument("--seeds", type=int, default=24)
    ap.add_argument("--size", type=int, default=32)
    ap.add_argument("--samplers", default="sobol,sobol-2d,ldsampler,multijitter")
    args = ap.parse_args(argv)
    from lowdisc import variants
    import mitsuba as mi
    variants.set_variant(variants.in_colour(None, bs.SCENES[args.scene].colour))
    means = {}
    for label in ["independent"] + [s for s in args.samplers.split(",") if s != "independent"]:
        scene = bs.load(args.scene, label, args.spp, args.size)
        means[label] = np.array([float(np.mean(np.array(mi.render(scene, seed=s))))
                                 for s in range(args.seeds)])
        del scene
    a = means.pop("independent")
    print(f"{args.scene}, {args.size}x{args.size}, {args.spp} spp, {args.seeds} seeds: "
          f"independent mean {a.mean():.5f}")
    for label, b in means.items():
        se = np.sqrt(a.var(ddof=1) / len(a) + b.var(ddof=1) / len(b))
        print(f"  {label:<12} mean {b.mean():.5f}  {100 * (b.mean() / a.mean() - 1):+.2f}%  "
              f"t = {(b.mean() - a.mean()) / se:+.2f}")


if __name__ == "__main__":
    main()
