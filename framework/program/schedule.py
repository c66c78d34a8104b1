"""The whole-job schedule: every move and every stage on one clock (docs/program.md).

A move's samples come from ``framework.motion.dynamics.schedule_for``. A dwell rests at its approach
pose for ``duration``; any other stage moves along its straight joint-space line from rest to
rest in exactly ``duration`` (``StagePiece``). Each segment is sampled at ``rate`` from its own
start; a boundary instant is one sample, of the segment that starts there; the last row is
the job's end.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from framework.base.errors import TripodError
from framework.model.drives import DriveLimits
from framework.motion.profiles import trapezoid_at
from framework.motion.sampling import assemble, schedule_limits_ratio


def cruise_speed(s: float, T: float, limits: DriveLimits) -> float:
    """The cruise speed of the rest-to-rest trapezoid that covers ``s`` in exactly ``T`` under
    ``amax``: the smaller root of ``v^2 - a T v + a s = 0`` (``s / v + v / a = T``)."""
    a = limits.amax
    disc = (a * T) ** 2 - 4 * a * s
    if disc < 0:
        disc = 0.0  # T is the triangle's least time, up to rounding
    return min(limits.vmax, (a * T - math.sqrt(disc)) / 2)


class StagePiece:
    """A stage's straight line ``p0 -> p1`` from rest to rest in exactly ``T`` seconds: the
    leading drive on a slowed trapezoid (constant speed without ``amax``), every drive scaled
    by its share of the travel; a dwell when ``p0 == p1``. ``jmax`` is not modelled here."""

    def __init__(self, p0: np.ndarray, p1: np.ndarray, T: float, limits: DriveLimits) -> None:
        self.p0, self.p1, self.duration = np.asarray(p0, float), np.asarray(p1, float), float(T)
        self.delta = self.p1 - self.p0
        self.s = float(np.abs(self.delta).max())
        self.limits = limits
        if self.s > 0 and limits.jmax is not None:
            raise TripodError("a working line under a jerk limit is not supported (drop drives.jmax)")
        if self.s > 0 and limits.amax is not None:
            self.v = cruise_speed(self.s, self.duration, limits)
            self.lim = DriveLimits(self.v, limits.amax)

    def at(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        t = np.clip(np.asarray(t, dtype=float), 0.0, self.duration)
        n, m = len(t), len(self.p0)
        if self.s == 0:
            return np.tile(self.p0, (n, 1)), np.zeros((n, m)), np.zeros((n, m))
        u = self.delta / self.s
        if self.limits.amax is None:
            sp = np.full(n, self.s / self.duration)
            p, ac = sp * t, np.zeros(n)
        else:
            p, sp, ac = trapezoid_at(t, self.s, self.lim)
        return self.p0 + p[:, None] * u, sp[:, None] * u, ac[:, None] * u


def stage_frame(p0, p1, T: float, limits: DriveLimits, rate: float) -> pd.DataFrame:
    """A stage's samples at ``rate`` (exact ends, at rest at both)."""
    piece = StagePiece(p0, p1, T, limits)
    return assemble([piece] if T > 0 else [], p0, p1, rate, rest=True)


def job_schedule(segments: list[tuple[str, pd.DataFrame]]) -> pd.DataFrame:
    """Segments ``(label, frame)`` one after the other; a segment's last row is dropped (its
    instant is the next segment's first), except the job's last row."""
    parts, t0 = [], 0.0
    for k, (label, df) in enumerate(segments):
        T = float(df["t"].iloc[-1])
        keep = df if k == len(segments) - 1 else df.iloc[:-1]
        if len(keep) == 0:
            continue
        keep = keep.copy()
        keep["t"] = keep["t"] + t0
        keep["segment"] = label
        parts.append(keep)
        t0 += T
    return pd.concat(parts, ignore_index=True)


def check_schedule(df: pd.DataFrame, limits: DriveLimits, stage_ends: dict[str, tuple]) -> dict:
    """The checks of a single move on the whole job: speeds and accelerations within the
    limits (``v``, ``a`` ratios), rest and the exact approach pose where each stage begins,
    the exact pose where it ends; ``stage_ends`` maps ``stage I`` to its (entry, exit) lengths."""
    m = len(next(iter(stage_ends.values()))[0]) if stage_ends else 0
    lcols = [f"l{j + 1}" for j in range(m)]
    vcols = [f"v{j + 1}" for j in range(m)]
    L, V, seg = df[lcols].to_numpy(), df[vcols].to_numpy(), df["segment"].to_numpy()
    first_rest, start_err, end_err = True, 0.0, 0.0
    for label, (entry, exit_) in stage_ends.items():
        rows = np.flatnonzero(seg == label)
        if len(rows) == 0:  # a zero-length stage: its instant is the next segment's first row
            continue
        r0, r1 = rows[0], rows[-1] + 1  # the stage's end is the next segment's first row
        first_rest &= bool(np.abs(V[r0]).max() == 0)
        start_err = max(start_err, float(np.abs(L[r0] - entry).max()))
        end_err = max(end_err, float(np.abs(L[min(r1, len(L) - 1)] - exit_).max()))
    ratio = schedule_limits_ratio(df, limits)
    return {"v_ratio": ratio["v"], "a_ratio": ratio["a"], "rest_at_stage_starts": first_rest,
            "stage_start_error": start_err, "stage_end_error": end_err,
            "within_limits": bool(ratio["v"] <= 1 + 1e-9 and ratio["a"] <= 1 + 1e-9)}


__all__ = ["StagePiece", "check_schedule", "cruise_speed", "job_schedule", "stage_frame"]
