"""Results as JSON: numbers, arrays and non-finite floats (NaN and inf become null)."""

from __future__ import annotations

import math


def jsonable(obj):
    """Numbers, arrays and non-finite floats as JSON (NaN and inf become null)."""
    import numpy as np  # start-up cost: `tripod --help` does not need numpy

    if isinstance(obj, dict):
        return {k: jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return jsonable(obj.tolist())
    if isinstance(obj, (np.bool_, bool)):
        return bool(obj)
    if isinstance(obj, (np.integer,)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        f = float(obj)
        return f if math.isfinite(f) else None
    return obj
