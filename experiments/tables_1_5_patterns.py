"""The paper's Tables 1-5 again: time, discrepancy and RMSE (exact and jittered-256 references) of every sampler on the zone plate and the diagonal grid, 512x512, 16/64/256 spp, several seeds, with the paper's numbers beside ours.

    python experiments/tables_1_5_patterns.py [--quick] [lowdisc study options]

Runs `lowdisc study --full --parts patterns` into results/tables_1_5_patterns/ (see _study_part.py); the
tables and plots are in results/tables_1_5_patterns/report.md.
"""

import sys

from _study_part import run_part

if __name__ == "__main__":
    sys.exit(run_part("patterns", "tables_1_5_patterns"))
