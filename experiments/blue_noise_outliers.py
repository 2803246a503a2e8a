"""Where the blue-noise option's error energy goes on the path-traced scenes (a probe for
docs/results.md, issue 12 part 3): each sampler's error images (16 spp, 64x64, depth 8,
``--seeds`` seeds, the references that ``blue_noise.py`` cached in ``--refs``) split into
the largest 1% of the values and the rest; for each part its share of the squared error
and its low-frequency ratio (``lowdisc.metrics.error_spectrum``; the reference's white
noise subtracted from the rest, which holds nearly all of it).

    PYTHONPATH=plugins .venv/bin/python experiments/blue_noise_outliers.py [--seeds 16]
        [--refs results/blue_noise] [--out results/blue_noise_outliers.md]

References missing from ``--refs`` are rendered there first (8 x 1024 spp per scene,
minutes); ``--refs results/blue_noise_s16`` reuses those of docs/results.md's blue-noise
run. The table is printed and written to ``--out``.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_scenes import cached_reference  # noqa: E402

from lowdisc import benchmark_scenes as bs  # noqa: E402
from lowdisc.metrics import error_spectrum as es  # noqa: E402


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", type=int, default=16)
    ap.add_argument("--spp", type=int, default=16)
    ap.add_argument("--refs", default="results/blue_noise")
    ap.add_argument("--out", default="results/blue_noise_outliers.md")
    args = ap.parse_args(argv)
    from lowdisc import variants
    variants.set_variant("llvm_ad_rgb")
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    lines = []

    def say(line):
        print(line, flush=True)
        lines.append(line)
        out.write_text("\n".join(lines) + "\n")     # a partial table survives a stop
    say("| scene | sampler | low-freq all | top-1% share | low-freq top 1% | "
        "low-freq rest |\n|---|---|---|---|---|---|")
    for name in [n for n, s in bs.SCENES.items() if s.colour == "rgb"]:
        ref = cached_reference(Path(args.refs), name, 64, 1024, 8, 8)
        rows = bs.compare(name, 64, args.spp, ["independent", "sobol-2d", "sobol-bn"],
                          args.seeds, ref, 8, keep_images=True)
        for r in rows:
            e = np.stack(r.pop("images")) - ref.mean
            big = np.where(np.abs(e) > np.percentile(np.abs(e), 99), e, 0.0)
            rest = e - big
            say(f"| {name} | {r['sampler']} | "
                f"{es.low_frequency_ratio(e, 0.25, ref.var_of_mean):.2f} | "
                f"{np.sum(big ** 2) / np.sum(e ** 2):.2f} | "
                f"{es.low_frequency_ratio(big):.2f} | "
                f"{es.low_frequency_ratio(rest, 0.25, ref.var_of_mean):.2f} |")
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
