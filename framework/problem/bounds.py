"""The exact-ends bound: lower bounds on every safe motion between two exact length vectors
(docs/method.md, section "The exact-ends bound").

The wavefront gives ``S_min = d h``, a lower bound on the Chebyshev length of every safe path
between the snapped cells C0 and CK (docs/method.md#the-lower-bound). A motion that starts at
the exact lengths ``r_s`` and ends at ``r_g`` becomes such a path once the straight connectors
``C0 -> r_s`` and ``r_g -> CK`` are added, so its own Chebyshev length is at least
``S_min - |r_s - C0|_inf - |r_g - CK|_inf``; every path is also at least as long as the straight
line, ``|r_g - r_s|_inf``. The duration version feeds the length bound to Theorems 1-2 of
docs/dynamics.md (``framework.motion.profiles.duration_bound``). One function for any ``m`` and any
mechanism; arrays of ends broadcast.
"""

from __future__ import annotations

import math

import numpy as np

from framework.model.drives import DriveLimits
from framework.motion.profiles import duration_bound


def exact_ends_length_bound(steps, h: float, r_s, c0, r_g, ck) -> np.ndarray | float:
    """Lower bound on the Chebyshev length of every safe path from ``r_s`` to ``r_g`` (lengths,
    ``(..., m)``) whose snapped cells have the lengths ``c0`` and ``ck``, given the wavefront's
    ``steps`` between the cells (``d``, negative or NaN = unreachable, giving NaN):
    ``max(d h - |r_s - c0|_inf - |r_g - ck|_inf, |r_g - r_s|_inf)``."""
    r_s, c0, r_g, ck = (np.asarray(x, dtype=float) for x in (r_s, c0, r_g, ck))
    d = np.asarray(steps, dtype=float)
    conn = np.abs(r_s - c0).max(axis=-1) + np.abs(r_g - ck).max(axis=-1)
    straight = np.abs(r_g - r_s).max(axis=-1)
    out = np.maximum(d * float(h) - conn, straight)
    out = np.where(np.isfinite(d) & (d >= 0), out, np.nan)
    return float(out) if out.ndim == 0 else out


def exact_ends_duration_bound(steps, h: float, r_s, c0, r_g, ck,
                              limits: DriveLimits) -> np.ndarray | float:
    """Lower bound on the duration of every safe rest-to-rest motion from ``r_s`` to ``r_g``:
    ``duration_bound`` (docs/dynamics.md, Theorems 1-2) of ``exact_ends_length_bound``."""
    s = exact_ends_length_bound(steps, h, r_s, c0, r_g, ck)
    if np.ndim(s) == 0:
        return duration_bound(s, limits)
    flat = np.asarray(s, dtype=float).ravel()
    out = np.array([duration_bound(x, limits) if not math.isnan(x) else math.nan for x in flat])
    return out.reshape(np.shape(s))


__all__ = ["exact_ends_duration_bound", "exact_ends_length_bound"]
