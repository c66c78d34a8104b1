"""``framework.experiment.rows.flag``: a boolean column whose timed-out or failed rows have no
value is never read as True, in the summary either."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from framework.experiment.jobs import expand, failed_rows
from framework.experiment.rows import flag, flag_value
from framework.experiment.schema import load_sweep
from framework.experiment.summary import summarise

from .conftest import write_tiny_sweep


@pytest.mark.parametrize(("v", "want"), [
    (True, True), (False, False), (np.bool_(True), True), (1, True), (0.0, False), (2.5, True),
    (math.nan, None), (np.float64("nan"), None), (None, None), (pd.NA, None), ("true", True),
    ("False", False), ("0", False), ("", None), ("maybe", None), ([1], None),
])
def test_flag_value(v, want):
    assert flag_value(v) is want


def _rows(tmp_path) -> pd.DataFrame:
    """Two ok rows (one segment-safe but not certified) and the rows of a job that timed out
    and of one that failed, as the store reads them (one Parquet part per job, concatenated:
    a part with no trajectory has float NaN there)."""
    job = expand(load_sweep(write_tiny_sweep(tmp_path)))[0]
    ok = failed_rows(job, "ok", "")[:2]
    ok[0].update(segment_safe=True, certified_safe=True, objective=1.0, gap=0.1)
    ok[1].update(segment_safe=True, certified_safe=False, objective=2.0, gap=0.3)
    bad = failed_rows(job, "timeout", "timed out") + failed_rows(job, "error", "boom")
    parts = []
    for k, rows in enumerate((ok, bad)):
        pd.DataFrame(rows).to_parquet(tmp_path / f"{k}.parquet")
        parts.append(pd.read_parquet(tmp_path / f"{k}.parquet"))
    return pd.concat(parts, ignore_index=True)


def test_timed_out_rows_are_not_safe(tmp_path):
    df = _rows(tmp_path)
    assert df["segment_safe"].iloc[2:].isna().all() and len(df) == 2 + 2 * job_rows(df)
    assert bool(df["segment_safe"].iloc[-1]) is True  # the trap: bool(nan)
    seg = flag(df, "segment_safe")
    assert seg.dtype == bool and seg.tolist() == [True, True] + [False] * (len(df) - 2)
    kept = flag(df, "certified_safe", missing=None)
    assert kept.iloc[:2].tolist() == [True, False] and kept.iloc[2:].isna().all()
    assert flag(df, "no_such_column").sum() == 0 and flag(df, "no_such_column", missing=True).all()


def job_rows(df: pd.DataFrame) -> int:
    return int((df["status"] == "timeout").sum())


def test_summary_counts_with_failed_rows(tmp_path):
    df = _rows(tmp_path)
    s = summarise(df)
    row = s[s["pipeline"] == "none"].iloc[0]
    assert row["count"] == 2 + 2 + 2 and row["success"] == 2  # pipeline none: both ok, 2 timeout, 2 error
    assert row["mean_objective"] == 1.5 and row["mean_gap_%"] == pytest.approx(20.0)
    both = s["segment_safe_not_certified"].sum()
    assert both == 1  # only ok[1]; the timed-out rows' NaN is not "segment-safe"
    assert "timeout 2" in row["failures"] and "error 2" in row["failures"]
