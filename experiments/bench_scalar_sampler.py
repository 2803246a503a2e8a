"""What one sample costs a Python sampler in a scalar variant, beside Mitsuba's own.

In scalar_* variants Mitsuba calls a Python sampler for every sample of every pixel, so
each ``next_2d`` pays the Python call and the family's numpy code for one value. This
measures the median time of one seed + next_1d + next_2d + advance round for every
lowdisc sampler and for ``independent``, in one run; the warning lowdisc prints before a
scalar render quotes it.

    .venv/bin/python experiments/bench_scalar_sampler.py [--calls 1024] [--repeats 5]
"""

from __future__ import annotations

import argparse
import json


def draw(sampler, calls: int) -> None:
    """``calls`` samples' worth of sampler calls (two next_* calls per sample)."""
    sampler.seed(1)
    for _ in range(calls):
        sampler.next_1d()
        sampler.next_2d()
        sampler.advance()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--calls", type=int, default=1024)
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    import mitsuba as mi
    from lowdisc import timing, variants
    from lowdisc.mitsuba_plugins import samplers
    variant = variants.set_variant("scalar_rgb")
    rows = {}
    for name in ("independent",) + samplers.SAMPLER_TYPES:
        s = mi.load_dict({"type": name, "sample_count": args.calls})
        # Every repeat is timed, the first too (no kernel to compile; the median discounts
        # a slow first call).
        series = timing.repeat(lambda: draw(s, args.calls), args.repeats, warmup=False,
                               timer=timing.time_host)
        rows[name] = series.median / (2 * args.calls)
    base = rows["independent"]
    print(f"{variant}: median seconds per next_1d/next_2d call ({args.repeats} repeats of "
          f"{args.calls} samples)")
    for name, t in rows.items():
        print(f"  {name:<12} {t * 1e6:9.1f} us   {t / base:7.0f}x independent")
    print(json.dumps({"variant": variant, "seconds_per_call": rows}))


if __name__ == "__main__":
    main()
