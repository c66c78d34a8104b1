"""``summary.md``: per seeder x pipeline (and scene and swept values, where they vary)."""

from __future__ import annotations

import math
from pathlib import Path

import pandas as pd

from framework.experiment.rows import flag

IDENT = {"row_id", "sweep", "scene_file", "seeder", "pipeline", "seed", "index", "status", "error",
         "deterministic", "job_id", "order", "seeder_name", "seeder_params", "pipeline_index",
         "refine_status", "refine_iterations", "B_cached", "seeder_info", "cost_progress", "git_commit"}


def group_columns(df: pd.DataFrame) -> list[str]:
    """``scene`` and the swept keys when they take more than one value, then seeder, pipeline."""
    from framework.experiment.jobs import METRICS

    extra = [c for c in df.columns if c not in IDENT and c not in METRICS and not c.startswith(("seconds_", "seed_"))]
    if "grid.L" in extra:
        extra.remove("L")  # the same values, once as the swept key
    keep = [c for c in extra if df[c].nunique(dropna=False) > 1]
    return keep + ["seeder", "pipeline"]


def summarise(df: pd.DataFrame) -> pd.DataFrame:
    """count, successes, mean/min objective, mean gap and gap_grid, time per trajectory, per group."""
    if df.empty:
        return pd.DataFrame()
    keys = group_columns(df)
    rows = []
    for k, g in df.groupby(keys, sort=False, dropna=False):
        k = k if isinstance(k, tuple) else (k,)
        ok = g[g["status"] == "ok"]
        rows.append({
            **dict(zip(keys, k, strict=True)),
            "count": len(g),
            "success": int(len(ok)),
            "mean_objective": ok["objective"].mean() if len(ok) else math.nan,
            "min_objective": ok["objective"].min() if len(ok) else math.nan,
            "mean_gap_%": 100 * ok["gap"].mean() if len(ok) else math.nan,
            # against the best grid path between the same ends: the paper's gap (docs/method.md)
            "mean_gap_grid_%": 100 * ok["gap_grid"].mean() if len(ok) and "gap_grid" in ok else math.nan,
            "mean_euclidean": ok["euclidean_length"].mean() if len(ok) else math.nan,
            "mean_reversals": ok["reversals"].mean() if len(ok) else math.nan,
            "seconds_per_trajectory": g["seconds_per_trajectory"].mean() if "seconds_per_trajectory" in g else math.nan,
            # segment-safe on B, but not proven safe between the cells (docs/certified.md)
            "segment_safe_not_certified": _not_certified(g),
            "failures": ", ".join(f"{s} {n}" for s, n in g.loc[g["status"] != "ok", "status"].value_counts().items()),
        })
    return pd.DataFrame(rows)


def _not_certified(g: pd.DataFrame) -> int:
    if "certified_safe" not in g or "segment_safe" not in g:
        return 0
    seg, cert = flag(g, "segment_safe"), flag(g, "certified_safe")
    return int((seg & ~cert).sum())


def _fmt(v) -> str:
    if isinstance(v, float):
        if math.isnan(v):
            return "-"
        return f"{v:.4f}" if abs(v) < 1000 else f"{v:.1f}"
    return str(v)


def markdown_table(df: pd.DataFrame) -> str:
    """A GitHub Markdown table (no extra dependency)."""
    if df.empty:
        return "(no rows)\n"
    cols = list(df.columns)
    lines = ["| " + " | ".join(str(c) for c in cols) + " |",
             "|" + "|".join("---:" if pd.api.types.is_numeric_dtype(df[c]) else "---" for c in cols) + "|"]
    for _, r in df.iterrows():
        lines.append("| " + " | ".join(_fmt(r[c]) for c in cols) + " |")
    return "\n".join(lines) + "\n"


def warmup_note(df: pd.DataFrame) -> str | None:
    """The sweep's warm-up (``seconds_warmup``: kernels loaded or compiled, B built or loaded,
    before each job's timer started), per job, apart from every timed column."""
    if df.empty or "seconds_warmup" not in df:
        return None
    key = "job_id" if "job_id" in df else "row_id"
    per_job = pd.to_numeric(df.groupby(key, sort=False)["seconds_warmup"].first(), errors="coerce").dropna()
    if per_job.empty:
        return None
    return (f"Warm-up (kernels loaded or compiled once per worker process, B built or loaded; before "
            f"each job's timer, so in no time limit and no other seconds_ column): "
            f"{per_job.sum():.1f} s in total over {len(per_job)} jobs, at most {per_job.max():.1f} s "
            f"for one job, median {per_job.median():.2f} s.")


def write_summary(df: pd.DataFrame, folder: Path, title: str, notes: list[str] | None = None) -> pd.DataFrame:
    s = summarise(df)
    warm = warmup_note(df)
    notes = ([warm] if warm else []) + list(notes or [])
    text = [f"# {title}", ""]
    if not df.empty:
        n_ok = int((df["status"] == "ok").sum())
        text.append(f"{len(df)} rows, {n_ok} ok, {len(df) - n_ok} not ok. "
                    "Objective and gap are over the ok rows (segment-safe, joining C0 and CK); "
                    "gap = Chebyshev length / certified lower bound - 1. "
                    "Time = seeding time / n + refining time, per trajectory.")
        text.append("")
    text.append(markdown_table(s))
    for n in notes or []:
        text += [n, ""]
    (folder / "summary.md").write_text("\n".join(text))
    return s
