"""The paper's section 5.1: Figs. 7-11 (N = 256 and 1024 directions per sampler on one spherical triangle), error against time per sampler x {area, solid angle} on the four light scenes, and the time of sample generation plus Arvo's map.

    python experiments/light_sampling_3d.py [--quick] [lowdisc study options]

Runs `lowdisc study --full --parts lights` into results/light_sampling_3d/ (see _study_part.py); the
tables and plots are in results/light_sampling_3d/report.md.
"""

import sys

from _study_part import run_part

if __name__ == "__main__":
    sys.exit(run_part("lights", "light_sampling_3d"))
