"""The paper's Table 6 again: render time reading the base points from a look-up table against generating them in the kernel, per sequence, both patterns, 16/64/256 spp, alternated in one run.

    python experiments/table6_lookup.py [--quick] [lowdisc study options]

Runs `lowdisc study --full --parts tables` into results/table6_lookup/ (see _study_part.py); the
tables and plots are in results/table6_lookup/report.md.
"""

import sys

from _study_part import run_part

if __name__ == "__main__":
    sys.exit(run_part("tables", "table6_lookup"))
