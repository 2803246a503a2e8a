"""Accuracy against time: RMSE against render time per pattern, one curve per sampler over spp 4..1024, fitted convergence slopes and the equal-time table.

    python experiments/error_vs_time.py [--quick] [lowdisc study options]

Runs `lowdisc study --full --parts curves` into results/error_vs_time/ (see _study_part.py); the
tables and plots are in results/error_vs_time/report.md.
"""

import sys

from _study_part import run_part

if __name__ == "__main__":
    sys.exit(run_part("curves", "error_vs_time"))
