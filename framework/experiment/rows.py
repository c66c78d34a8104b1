"""Reading the boolean columns of a results table.

A row that timed out or failed before its trajectory existed has no value in the metric
columns (``segment_safe``, ``certified_safe``, ...): Parquet gives NaN or None there, and
``bool(nan)`` is True. Every reader of a results table (summary, report, figures, the OMPL
export) goes through ``flag`` so that such a row never counts as safe (docs/harness.md lists
the columns).
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

_TRUE = {"true", "1", "yes", "t", "1.0"}
_FALSE = {"false", "0", "no", "f", "0.0"}


def flag_value(v) -> bool | None:
    """One cell as True, False or None (missing: None, NaN, NA, empty or unknown text)."""
    if v is None or v is pd.NA:
        return None
    if isinstance(v, (bool, np.bool_)):
        return bool(v)
    if isinstance(v, (int, float, np.integer, np.floating)):
        f = float(v)
        return None if math.isnan(f) else f != 0.0
    if isinstance(v, str):
        s = v.strip().lower()
        return True if s in _TRUE else False if s in _FALSE else None
    return None


def flag(df: pd.DataFrame, col: str, missing: bool | None = False) -> pd.Series:
    """Column ``col`` of ``df`` as booleans; a missing cell (or a missing column) is
    ``missing``: False by default, so a timed-out row is never safe; ``None`` keeps it as
    ``pd.NA`` (a nullable ``boolean`` Series) for callers that count rows with a value."""
    if col not in df.columns:
        vals = [None] * len(df)
    else:
        vals = [flag_value(v) for v in df[col].to_numpy(dtype=object)]
    s = pd.Series(vals, index=df.index, dtype="boolean")
    if missing is None:
        return s
    return s.fillna(bool(missing)).astype(bool)
