"""The drive schedule figure: speed and acceleration of every drive over time, with the
limits (docs/dynamics.md, section 6)."""

from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt
import pandas as pd

import framework.report.figures  # noqa: F401  (the Agg backend)
from framework.model.drives import DriveLimits

DPI = 100


def plot_schedule(df: pd.DataFrame, path: str | Path, limits: DriveLimits | None = None,
                  title: str | None = None) -> Path:
    """Two panels over ``t``: ``v1..vm`` and ``a1..am`` of a schedule table, the limits dashed."""
    path = Path(path)
    vcols = [c for c in df.columns if c.startswith("v") and c[1:].isdigit()]
    acols = [c for c in df.columns if c.startswith("a") and c[1:].isdigit()]
    fig, (ax_v, ax_a) = plt.subplots(2, 1, figsize=(9, 5.5), sharex=True)
    for cols, ax, unit, lim in ((vcols, ax_v, "m/s", limits.vmax if limits else None),
                                (acols, ax_a, "m/s$^2$", limits.amax if limits else None)):
        for j, c in enumerate(cols):
            ax.plot(df["t"], df[c], lw=1.0, label=f"drive {j + 1}")
        if lim is not None:
            for sgn in (1, -1):
                ax.axhline(sgn * lim, color="0.4", ls="--", lw=0.8)
        ax.set_ylabel(f"{'speed' if ax is ax_v else 'acceleration'} ({unit})")
        ax.grid(alpha=0.3)
    ax_v.legend(loc="lower right", bbox_to_anchor=(1.0, 1.0), fontsize=8, ncol=len(vcols), frameon=False)
    ax_a.set_xlabel("t (s)")
    if title:
        ax_v.set_title(title, loc="left", fontsize=10)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    return path
