"""Measures of point sets and images: discrepancy, net properties, image error.

``discrepancy``: exact star discrepancy (1D, 2D), Warnock's L2-star discrepancy, and the
estimator of Doi, Yamaguchi and Chiba (1997, Table 3). ``nets``: (t, m, d)-nets, N-rooks
and stratification. ``image_error``: RMS error and Student-t confidence intervals.
"""

from .discrepancy import l2_star_discrepancy, paper_discrepancy, star_discrepancy
from .image_error import mean_and_ci, relative_rmse, rmse, rmse_per_channel
from .nets import is_n_rooks, is_net, is_stratified, net_defects

__all__ = [
    "star_discrepancy", "l2_star_discrepancy", "paper_discrepancy",
    "is_net", "net_defects", "is_n_rooks", "is_stratified",
    "rmse", "rmse_per_channel", "relative_rmse", "mean_and_ci",
]
