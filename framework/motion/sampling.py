"""Sampling a motion into a schedule: rest-to-rest runs (ruckig under a jerk limit), the
sample times at a rate, and the sampled positions, speeds, accelerations and jerks
(docs/dynamics.md)."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from framework.base.errors import TripodError
from framework.model.drives import DriveLimits
from framework.motion.profiles import (
    rest_to_rest_time,
    trapezoid_at,
)
from framework.motion.topp import SmoothPiece

if TYPE_CHECKING:  # start-up cost: pandas only where a table is made
    import pandas as pd


def check_rate(rate) -> float:
    if isinstance(rate, bool) or not isinstance(rate, int | float) or not math.isfinite(rate) or rate <= 0:
        raise TripodError(f"--rate must be a positive number of samples per second (got {rate!r})")
    return float(rate)


def sample_times(T: float, rate: float) -> np.ndarray:
    """``0, 1/rate, 2/rate, ...`` up to ``T``; the last sample is exactly ``T``."""
    rate = check_rate(rate)
    n = int(math.floor(T * rate + 1e-9))
    t = np.arange(n + 1) / rate
    if T - t[-1] > 1e-9 / rate:
        t = np.append(t, T)
    else:
        t[-1] = T
    return t


class RunPiece:
    """One straight run ``p0 -> p1`` from rest to rest: the leading drive's profile, every
    drive scaled by its share of the travel (so the drives stay on the line). Constant speed
    without ``amax``, the closed-form trapezoid with it, ruckig's double-S with ``jmax``
    (phase-synchronised: ruckig scales the leading drive's profile in the same way)."""

    def __init__(self, p0: np.ndarray, p1: np.ndarray, limits: DriveLimits) -> None:
        self.p0, self.p1, self.limits = np.asarray(p0, float), np.asarray(p1, float), limits
        self.delta = self.p1 - self.p0
        self.s = float(np.abs(self.delta).max())
        self._ruckig = _ruckig_run(self.p0, self.p1, limits) if limits.jmax is not None else None
        if self._ruckig is not None:
            self.duration = float(self._ruckig.duration)
        else:
            self.duration = float(rest_to_rest_time(self.s, limits))

    def at(self, t: np.ndarray, jerk: bool = False):
        """Positions, speeds, accelerations ``(n, m)`` at times ``t`` since the run's start
        (and jerks when ``jerk``: ruckig's per-phase constant jerk; zero without ``jmax``)."""
        t = np.clip(np.asarray(t, dtype=float), 0.0, self.duration)
        if jerk:
            return (*self.at(t), self._jerk(t))
        if self._ruckig is not None:
            out = np.array([np.concatenate(self._ruckig.at_time(float(x))) for x in t])
            m = len(self.p0)
            return out[:, :m], out[:, m : 2 * m], out[:, 2 * m :]
        lim = self.limits
        if lim.amax is None:
            p, sp, ac = np.minimum(lim.vmax * t, self.s), np.full(len(t), lim.vmax), np.zeros(len(t))
        else:
            p, sp, ac = trapezoid_at(t, self.s, lim)
        u = self.delta / self.s
        return self.p0 + p[:, None] * u, sp[:, None] * u, ac[:, None] * u


    def _jerk(self, t: np.ndarray) -> np.ndarray:
        """Jerks ``(n, m)`` at times ``t``: each drive's jerk of the profile phase holding
        ``t`` (the later phase at a phase boundary)."""
        out = np.zeros((len(t), len(self.p0)))
        if self._ruckig is None:
            return out
        for j, prof in enumerate(self._ruckig.profiles[0]):
            ends = prof.brake.duration + np.cumsum(prof.t)
            k = np.clip(np.searchsorted(ends, t, side="right"), 0, len(prof.j) - 1)
            out[:, j] = np.asarray(prof.j)[k]
        return out


def _ruckig_run(p0: np.ndarray, p1: np.ndarray, limits: DriveLimits):
    from ruckig import InputParameter, Result, Ruckig, Synchronization, Trajectory

    m = len(p0)
    inp = InputParameter(m)
    inp.current_position, inp.target_position = list(p0), list(p1)
    inp.max_velocity = [limits.vmax] * m
    inp.max_acceleration = [limits.amax] * m
    inp.max_jerk = [limits.jmax] * m
    inp.synchronization = Synchronization.Phase
    traj = Trajectory(m)
    res = Ruckig(m).calculate(inp, traj)
    if res not in (Result.Working, Result.Finished):
        raise TripodError(f"ruckig could not plan the straight run {list(p0)} -> {list(p1)} ({res})")
    return traj


def schedule_names(m: int, jerk: bool = False) -> list[str]:
    """The schedule's columns: ``t, l1..lm, v1..vm, a1..am`` (and ``j1..jm`` with jerks)."""
    return ["t"] + [f"{k}{j + 1}" for k in ("lvaj" if jerk else "lva") for j in range(m)]


def schedule_columns(t, pos, vel, acc, jrk=None) -> tuple[list[str], list[np.ndarray]]:
    """``schedule_names`` and the matching columns of ``schedule_arrays``' output."""
    arrays = (pos, vel, acc) + ((jrk,) if jrk is not None else ())
    return schedule_names(pos.shape[1], jrk is not None), [t] + [a[:, j] for a in arrays for j in range(a.shape[1])]


def schedule_frame(t, pos, vel, acc, jrk=None) -> pd.DataFrame:
    """The schedule table (``schedule_columns`` as a DataFrame)."""
    import pandas as pd  # start-up cost: `tripod plan` writes its schedule without pandas

    names, cols = schedule_columns(t, pos, vel, acc, jrk)
    return pd.DataFrame(dict(zip(names, cols, strict=True)))


def _piece_jerk(piece, t: np.ndarray) -> np.ndarray:
    """A piece's jerks at ``t``: its own (``at(t, jerk=True)``), else finite differences of
    its accelerations (a piece without a jerk model, e.g. a TOPP-RA spline)."""
    try:
        return piece.at(t, jerk=True)[3]
    except TypeError:
        acc = piece.at(t)[2]
        return np.gradient(acc, t, axis=0) if len(t) > 1 else np.zeros_like(acc)


def _sample(pieces: list, first: np.ndarray, last: np.ndarray, rate: float, rest: bool, jerk: bool = False):
    """``(t, pos, vel, acc, piece, jrk)``: the pieces one after the other on one clock at
    ``rate`` (``jrk`` None unless ``jerk``)."""
    first, last = np.asarray(first, float), np.asarray(last, float)
    m = len(first)
    if not pieces:
        z = np.zeros((1, m))
        return np.zeros(1), first[None], z, z, np.zeros(1, dtype=int), (z if jerk else None)
    t0 = np.concatenate([[0.0], np.cumsum([p.duration for p in pieces])])
    t = sample_times(float(t0[-1]), rate)
    k = np.clip(np.searchsorted(t0, t, side="right") - 1, 0, len(pieces) - 1)
    pos, vel, acc = np.empty((len(t), m)), np.zeros((len(t), m)), np.zeros((len(t), m))
    jrk = np.zeros((len(t), m)) if jerk else None
    for r, piece in enumerate(pieces):
        sel = np.flatnonzero(k == r)
        if len(sel):
            pos[sel], vel[sel], acc[sel] = piece.at(t[sel] - t0[r])[:3]
            if jerk:
                jrk[sel] = _piece_jerk(piece, t[sel] - t0[r])
    pos[0], pos[-1] = first, last
    vel[-1] = 0.0  # the motion has ended at t = T (the paper's model stops there instantly)
    if rest:
        vel[0] = 0.0
    return t, pos, vel, acc, k, jrk


def assemble(pieces: list, first: np.ndarray, last: np.ndarray, rate: float, rest: bool,
             limits: DriveLimits | None = None, tries: int = 8) -> pd.DataFrame:
    """Pieces one after the other, sampled at ``rate`` Hz on one clock; the first and last rows
    are exactly ``first`` and ``last`` (at rest when ``rest``), the last at ``t = T``.

    With ``limits``, a smooth piece with a written sample over a limit is slowed down by the
    excess and everything sampled again (TOPP-RA's own check is on a finite sampling). Under
    a jerk limit (``limits.jmax``) the table gains the jerk columns ``j1..jm``."""
    return schedule_frame(*assemble_arrays(pieces, first, last, rate, rest, limits, tries))


def assemble_arrays(pieces: list, first: np.ndarray, last: np.ndarray, rate: float, rest: bool,
                    limits: DriveLimits | None = None, tries: int = 8) -> tuple:
    """``assemble``'s samples as arrays ``(t, pos, vel, acc, jrk)`` (``jrk`` None without
    ``limits.jmax``)."""
    rate = check_rate(rate)
    jerk = limits is not None and limits.jmax is not None
    for _ in range(tries):
        t, pos, vel, acc, k, jrk = _sample(pieces, first, last, rate, rest, jerk)
        if limits is None:
            break
        over = np.abs(vel).max(axis=1) / limits.vmax
        if limits.amax is not None:
            over = np.maximum(over, np.sqrt(np.abs(acc).max(axis=1) / limits.amax))
        bumped = False
        for r in np.unique(k[over > 1.0]):
            if isinstance(pieces[r], SmoothPiece):
                pieces[r].slow_down(float(over[k == r].max()) * (1 + 1e-10))
                bumped = True
        if not bumped:
            break
    return t, pos, vel, acc, jrk


def schedule_limits_ratio(df: pd.DataFrame, limits: DriveLimits) -> dict:
    """Largest ``|v_j| / vmax``, ``|a_j| / amax`` and (with ``jmax`` and jerk columns)
    ``|j_j| / jmax`` of a schedule (1.0 = at the limit)."""
    v = df.filter(regex=r"^v\d+$").to_numpy()
    a = df.filter(regex=r"^a\d+$").to_numpy()
    out = {"v": float(np.abs(v).max() / limits.vmax) if v.size else 0.0}
    out["a"] = float(np.abs(a).max() / limits.amax) if limits.amax is not None and a.size else 0.0
    j = df.filter(regex=r"^j\d+$").to_numpy()
    if limits.jmax is not None and j.size:
        out["j"] = float(np.abs(j).max() / limits.jmax)
    return out
