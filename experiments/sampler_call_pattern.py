"""Which sampler calls Mitsuba's ``path`` integrator makes per sample, in order.

A recording sampler (pseudo-random values; it logs "2" for next_2d, "1" for next_1d and
"|" at advance()) renders a 4x4 Cornell box in a scalar variant, where Mitsuba calls the
sampler sample by sample; the script prints the most frequent call strings per sample for
each configuration: pinhole at max_depth 1, 2, 3 and 8, a thin lens, and the same in
spectral. What it showed (Mitsuba 3.9.1): the camera draws next_2d (position in the
pixel), then next_2d (aperture) for a thin lens, then next_1d (wavelength) in spectral
variants; each bounce then draws next_2d (emitter sample), next_1d (BSDF lobe), next_2d
(BSDF direction), next_1d (Russian roulette). This decides sobol's ``layout="4d"`` blocks
(docs/design.md).

    python experiments/sampler_call_pattern.py
"""

from __future__ import annotations

import random
from collections import Counter

import mitsuba as mi


def recording_sampler(logs):
    class Recording(mi.Sampler):
        def __init__(self, props):
            super().__init__(props)
            self.log, self.rng = [], random.Random(0)

        def seed(self, seed, wavefront_size=0xFFFFFFFF):
            super().seed(seed, wavefront_size)
            self.rng = random.Random(int(seed))

        def next_1d(self, active=True):
            self.log.append("1")
            return self.rng.random()

        def next_2d(self, active=True):
            self.log.append("2")
            return mi.Point2f(self.rng.random(), self.rng.random())

        def advance(self):
            super().advance()
            self.log.append("|")

        def fork(self):
            other = Recording(mi.Properties())
            other.set_sample_count(self.sample_count())
            logs.append(other)
            return other

        def clone(self):
            return self.fork()
    return Recording


def patterns(depth: int, sensor: dict | None = None) -> list[tuple[str, int]]:
    logs = []
    cls = recording_sampler(logs)
    mi.register_sampler("lowdisc_recording", lambda props: cls(props))
    d = mi.cornell_box()
    d["integrator"]["max_depth"] = depth
    d["sensor"]["film"]["width"] = d["sensor"]["film"]["height"] = 4
    d["sensor"]["sampler"] = {"type": "lowdisc_recording", "sample_count": 4}
    if sensor:
        d["sensor"].update(sensor)
    mi.render(mi.load_dict(d), spp=4)
    calls = Counter(s for o in logs for s in "".join(o.log).split("|") if s)
    return calls.most_common(3)


def main():
    thin = {"type": "thinlens", "aperture_radius": 0.1, "focus_distance": 4.0}
    for variant in ("scalar_rgb", "scalar_spectral"):
        mi.set_variant(variant)
        for depth in (1, 2, 3, 8):
            print(f"{variant:<16} pinhole  max_depth {depth}: {patterns(depth)}")
        print(f"{variant:<16} thinlens max_depth 2: {patterns(2, thin)}")


if __name__ == "__main__":
    import argparse
    # no options: the measurement is fixed (the docstring says what it runs); --help works
    argparse.ArgumentParser(description=__doc__,
                            formatter_class=argparse.RawDescriptionHelpFormatter).parse_args()
    main()
