"""The result store: one Parquet part file per finished job, consolidated at the end.

A part is written to a temporary name and renamed into place after the job's trajectory
CSVs, so a part file on disk means a job that finished completely: ``kill -9`` loses only
the jobs that were running, and a rerun skips every job that has a part.
"""

from __future__ import annotations

import json
import math
import os
import shutil
from pathlib import Path

import numpy as np
import pandas as pd

from framework.experiment.jobs import METRICS, Job, JobOutput, write_job_trajectories

#: columns first in the table, in this order (the swept keys follow ``scene_file``)
LEAD = ["row_id", "sweep", "scene", "scene_file"]
MIDDLE = ["seeder", "pipeline", "seed", "index", "status", "error", "deterministic", "git_commit"]
TAIL = ["seed_chebyshev_length", "seed_objective", "L", "alpha", "B_cached", "seconds_warmup", "seconds_B",
        "seconds_wavefront", "seconds_seeding"]
#: JSON columns at the end: the seeder's info and the row's best-cost progress (OMPL peers)
INFO = ["seeder_info", "cost_progress"]


class ResultStore:
    """The output folder of a sweep."""

    def __init__(self, folder: str | Path) -> None:
        self.folder = Path(folder)
        self.parts = self.folder / "parts"
        self.trajectories = self.folder / "trajectories"
        self.figures = self.folder / "figures"

    def reset(self) -> None:
        """``--fresh``: forget every finished job of an earlier run."""
        for sub in (self.parts, self.trajectories, self.figures):
            if sub.exists():
                shutil.rmtree(sub)
        for f in ("results.parquet", "results.csv", "summary.md"):
            (self.folder / f).unlink(missing_ok=True)

    def prepare(self) -> None:
        self.parts.mkdir(parents=True, exist_ok=True)

    def done(self) -> set[str]:
        """Ids of the jobs whose part file is complete."""
        if not self.parts.exists():
            return set()
        return {p.stem for p in self.parts.glob("*.parquet")}

    def write(self, out: JobOutput) -> None:
        """Append one finished job (its trajectories first, then its part file, atomically)."""
        write_job_trajectories(out, self.trajectories)
        df = _frame(out.rows)
        tmp = self.parts / f".{out.job_id}.{os.getpid()}.tmp"
        df.to_parquet(tmp, index=False)
        os.replace(tmp, self.parts / f"{out.job_id}.parquet")

    def load(self, jobs: list[Job] | None = None) -> pd.DataFrame:
        """Rows of the given jobs (default: every part on disk), sorted by job then row."""
        files = sorted(self.parts.glob("*.parquet")) if self.parts.exists() else []
        if jobs is not None:
            wanted = {j.job_id for j in jobs}
            files = [f for f in files if f.stem in wanted]
        frames = [pd.read_parquet(f) for f in files]
        frames = [f for f in frames if len(f)]
        if not frames:
            return pd.DataFrame(columns=LEAD + MIDDLE + METRICS + TAIL)
        df = pd.concat(frames, ignore_index=True)
        if jobs is not None:
            order = {j.job_id: j.order for j in jobs}
            df["order"] = df["job_id"].map(order)
        df = df.sort_values(["order", "pipeline_index", "index"], kind="stable").reset_index(drop=True)
        return order_columns(df)

    def consolidate(self, jobs: list[Job] | None = None, meta: dict | None = None) -> pd.DataFrame:
        """Write ``results.parquet`` and ``results.csv`` from the parts (and ``sweep.json``)."""
        df = self.load(jobs)
        self.folder.mkdir(parents=True, exist_ok=True)
        df.to_parquet(self.folder / "results.parquet", index=False)
        df.to_csv(self.folder / "results.csv", index=False, float_format="%.10g")
        if meta is not None:
            (self.folder / "sweep.json").write_text(json.dumps(meta, indent=2, default=str) + "\n")
        return df


def _frame(rows: list[dict]) -> pd.DataFrame:
    df = pd.DataFrame(rows)
    for c in df.columns:
        if df[c].dtype == object:
            vals = [v for v in df[c] if v is not None and not (isinstance(v, float) and math.isnan(v))]
            if vals and all(isinstance(v, str) for v in vals):
                df[c] = df[c].fillna("").astype(str)
            elif vals and not all(isinstance(v, (int, float, bool, np.number, np.bool_)) for v in vals):
                df[c] = df[c].map(lambda v: json.dumps(v, default=str) if not isinstance(v, str) else v)
    return df


def order_columns(df: pd.DataFrame) -> pd.DataFrame:
    """Identity, swept values, method, status, metrics, timings (docs/method.md has none of it:
    this order is the table's own)."""
    fixed = set(LEAD + MIDDLE + METRICS + TAIL) | {"job_id", "order", "seeder_name", "seeder_params",
                                                    "pipeline_index", "seconds_refine", "seconds_total",
                                                    "refine_status", "refine_iterations", *INFO}
    swept = [c for c in df.columns if c not in fixed and not c.startswith("seconds_")]
    stage_secs = sorted(c for c in df.columns if c.startswith("seconds_") and c not in
                        {"seconds_warmup", "seconds_B", "seconds_wavefront", "seconds_seeding", "seconds_refine", "seconds_per_trajectory", "seconds_total"})
    cols = (LEAD + swept + MIDDLE + METRICS + TAIL + stage_secs
            + ["seconds_refine", "seconds_per_trajectory", "seconds_total", "refine_status", "refine_iterations",
               "seeder_name", "seeder_params", "pipeline_index", "job_id", "order"] + INFO)
    cols = [c for c in cols if c in df.columns]
    return df[cols]


def timing_columns(df: pd.DataFrame) -> list[str]:
    """Columns that legitimately differ between two runs of the same sweep (the seeder's info
    holds the OMPL runs' seconds)."""
    return [c for c in df.columns if c.startswith("seconds_") or c in ("B_cached", *INFO)]
