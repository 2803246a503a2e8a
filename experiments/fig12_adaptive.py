"""The paper's Fig. 12 (4x4 strata filled in rounds, per sampler) and adaptive against uniform progressive rendering: error, time to a target error, count maps, measured bias.

    python experiments/fig12_adaptive.py [--quick] [lowdisc study options]

Runs `lowdisc study --full --parts adaptive` into results/fig12_adaptive/ (see _study_part.py); the
tables and plots are in results/fig12_adaptive/report.md.
"""

import sys

from _study_part import run_part

if __name__ == "__main__":
    sys.exit(run_part("adaptive", "fig12_adaptive"))
