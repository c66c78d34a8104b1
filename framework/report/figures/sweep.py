"""Comparison figures of a sweep: gap to the certified bound, time against objective."""

from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt
import pandas as pd
import seaborn as sns

import framework.report.figures  # noqa: F401  (the Agg backend)


def _ok(df: pd.DataFrame) -> pd.DataFrame:
    return df[df["status"] == "ok"].copy()


def gap_figure(df: pd.DataFrame, path: Path) -> Path | None:
    """Gap to the bound (%) per seeder and pipeline, one panel per scene."""
    ok = _ok(df)
    if ok.empty:
        return None
    ok["gap %"] = 100 * ok["gap"]
    scenes = list(dict.fromkeys(ok["scene"]))
    order = list(dict.fromkeys(df["seeder"]))
    hue_order = list(dict.fromkeys(df["pipeline"]))
    fig, axes = plt.subplots(1, len(scenes), figsize=(max(6.0, 1.1 * len(order) + 3) * len(scenes), 4.2),
                             squeeze=False)
    for ax, sc in zip(axes[0], scenes, strict=True):
        d = ok[ok["scene"] == sc]
        sns.boxplot(data=d, x="seeder", y="gap %", hue="pipeline", order=order, hue_order=hue_order,
                    ax=ax, fliersize=0, linewidth=0.8)
        sns.stripplot(data=d, x="seeder", y="gap %", hue="pipeline", order=order, hue_order=hue_order,
                      ax=ax, dodge=True, size=2.5, palette="dark:k", alpha=0.5, legend=False)
        ax.axhline(0, color="0.3", lw=0.8, ls="--")
        ax.set_title(f"{sc}: Chebyshev length over the certified bound")
        ax.set_ylabel("gap to the bound (%)")
        ax.tick_params(axis="x", rotation=20)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def time_objective_figure(df: pd.DataFrame, path: Path) -> Path | None:
    """Time per trajectory (log) against the objective, by seeder (colour) and pipeline (marker)."""
    ok = _ok(df)
    if ok.empty or "seconds_per_trajectory" not in ok:
        return None
    scenes = list(dict.fromkeys(ok["scene"]))
    fig, axes = plt.subplots(1, len(scenes), figsize=(7.0 * len(scenes), 4.6), squeeze=False)
    for ax, sc in zip(axes[0], scenes, strict=True):
        d = ok[ok["scene"] == sc]
        sns.scatterplot(data=d, x="seconds_per_trajectory", y="objective", hue="seeder", style="pipeline",
                        ax=ax, s=40, alpha=0.8)
        lb = d["objective_bound"].dropna()
        if len(lb):
            ax.axhline(float(lb.min()), color="0.3", lw=0.8, ls="--", label="bound")
        ax.set_xscale("log")
        ax.set_xlabel("seconds per trajectory (seeding / n + refining)")
        ax.set_ylabel("objective F = S_inf + alpha S_2")
        ax.set_title(f"{sc}: time against objective")
        ax.legend(fontsize=7, loc="best")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def sweep_figures(df: pd.DataFrame, folder: Path) -> list[Path]:
    folder.mkdir(parents=True, exist_ok=True)
    out = [gap_figure(df, folder / "gap_by_seeder.png"), time_objective_figure(df, folder / "time_vs_objective.png")]
    return [p for p in out if p is not None]
