"""The peers report's Markdown tables: every method's gap and seconds, and the speed ratio against the best OMPL peer (docs/gcs.md, README)."""

from __future__ import annotations

import math

import pandas as pd


def _pct(v: float, digits: int = 2) -> str:
    return "-" if v is None or not math.isfinite(v) else f"{100 * v:.{digits}f}"


def _secs(v: float) -> str:
    if v is None or not math.isfinite(v):
        return "-"
    return f"{v:.3f}" if v < 10 else f"{v:.1f}"


def methods_markdown(methods: pd.DataFrame) -> str:
    head = ("| method | kind | runs (failed) | unsafe / trajectories | objective gap % (median, max) "
            "| Chebyshev gap % (median) | wall s (median) |\n|---|---|---:|---:|---:|---:|---:|\n")
    parts = []
    for scene, g in methods.groupby("scene", sort=False):
        lines = [f"### {scene}\n", head.rstrip("\n")]
        for _, r in g.iterrows():
            lines.append(
                f"| {r['method']} | {r['kind']} | {r['runs']} ({r['failed_runs']}) | {r['unsafe']} / {r['trajectories']} "
                f"| {_pct(r['objective_gap_median'])}, {_pct(r['objective_gap_max'])} "
                f"| {_pct(r['chebyshev_gap_median'])} | {_secs(r['wall_seconds_median'])} |")
        parts.append("\n".join(lines))
    return "\n\n".join(parts) + "\n"


def ratio_markdown(ratio: pd.DataFrame) -> str:
    lines = ["| scene | RRT* 30 s: objective gap % (median; failed runs) | RRT* wall s | our fastest method at that gap "
             "| its gap % | its wall s | ratio 30 s / its time |", "|---|---:|---:|---|---:|---:|---:|"]
    for _, r in ratio.iterrows():
        ratio_s = "-" if not math.isfinite(r["ratio"]) else f"{r['ratio']:.0f}x"
        lines.append(
            f"| {r['scene']} | {_pct(r['rrtstar_objective_gap'])} ({r['rrtstar_failed_runs']} of {r['rrtstar_runs']}) "
            f"| {_secs(r['rrtstar_wall_seconds_median'])} | {r['method'] or '(none reaches it)'} "
            f"| {_pct(r['objective_gap'])} | {_secs(r['wall_seconds'])} | {ratio_s} |")
    return "\n".join(lines) + "\n"
