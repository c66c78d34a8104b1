"""Figures (matplotlib with the Agg backend, seaborn): the paper's and the sweeps'."""

import matplotlib

matplotlib.use("Agg")
