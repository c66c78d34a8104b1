"""Warm starts of ``casadi_time``'s NLP (docs/duration_refiners.md, "casadi_time", warm start):
the input's motion at equal intervals, at knots fitted to the corridor (``knots``), its path
alone as one rest-to-rest profile, or a solved motion; and the Bezier control points the box
sequence is chosen from."""

from __future__ import annotations

import numpy as np

from framework.motion.sampling import RunPiece
from framework.motion.trajectory import Trajectory
from framework.problem import Problem
from optimisers.casadi_time import knots as kn
from optimisers.casadi_time import motion as mo
from optimisers.casadi_time.ocp import Scaled
from optimisers.casadi_time.sequence import regions


def from_motion(pieces: list, trajectory: Trajectory, sc: Scaled) -> dict:
    """The input's executable motion (``pieces``) sampled at the ``N + 1`` knots, in the
    NLP's units."""
    t = np.linspace(0.0, sc.T0, sc.N + 1)
    pos, vel, acc = mo.sample_motion(pieces, t)
    pos[[0, -1]] = np.asarray(trajectory.lengths, float)[[0, -1]]
    return scaled_warm(pos, vel, acc, sc.T0, sc)


def scaled_warm(pos: np.ndarray, vel: np.ndarray, acc: np.ndarray, T, sc: Scaled) -> dict:
    """Knot positions, speeds and accelerations of a motion in the NLP's units (at rest at
    both ends; controls from the differences, clipped to the limits); ``T`` is the duration
    (equal intervals) or the ``(N,)`` interval lengths."""
    vel, acc = vel.copy(), acc.copy()
    vel[[0, -1]] = 0.0
    dt = np.full(sc.N, T / sc.N) if np.ndim(T) == 0 else np.asarray(T, dtype=float)
    warm = {"X": (pos - sc.lmin) / sc.h, "V": vel / sc.limits.vmax, "dt": dt}
    if sc.order == 2:
        warm["U"] = np.clip(np.diff(vel, axis=0) / dt[:, None] / sc.limits.amax, -1, 1)
    else:
        acc[[0, -1]] = 0.0
        warm["A"] = np.clip(acc / sc.limits.amax, -1, 1)
        warm["U"] = np.clip(np.diff(acc, axis=0) / dt[:, None] / sc.limits.jmax, -1, 1)
    return warm


def fitted_warm(pieces: list, ends: np.ndarray, sc: Scaled, boxes, margin: float,
                 upper: np.ndarray) -> dict | None:
    """The motion ``pieces`` as a warm start whose knots are fitted to the corridor
    ``boxes`` (``knots.fitted_knots``: every interval inside one box, equal lengths within a
    run of one box), with that box sequence (``box``) and runs (``run``); None when it does
    not fit (e.g. boxes that only touch, which the dynamic programme of ``sequence`` handles)."""
    T = float(sum(p.duration for p in pieces))
    t = kn.sample_times(T, T * sc.limits.vmax / sc.h)  # at most vmax: at most that travel
    P = (mo.sample_motion(pieces, t)[0] - sc.lmin) / sc.h
    P[[0, -1]] = ends
    lo, hi = regions(boxes, margin, upper)
    fit = kn.fitted_knots(t, P, lo, hi, sc.N, (boxes.lo - 0.5, boxes.hi + 0.5))
    if fit is None:
        return None
    knots, box, run = fit
    pos, vel, acc = mo.sample_motion(pieces, knots)
    pos[[0, -1]] = sc.lmin + sc.h * ends
    warm = scaled_warm(pos, vel, acc, np.diff(knots), sc)
    warm.update(box=box, run=run, margin=margin)
    return warm


def from_path(trajectory: Trajectory, sc: Scaled) -> dict:
    """A warm start from the input's path alone: its points run as one straight rest-to-rest
    profile of Chebyshev arc length (``RunPiece``: trapezoid, double-S with ``jmax``), so the
    time is spread along the path as a near-optimal motion spreads it (an input that rests
    at its corners spends most of its time near them)."""
    L = np.asarray(trajectory.lengths, dtype=float)
    d = np.diff(L, axis=0)
    cheb = np.abs(d).max(axis=1)
    keep = cheb > 0
    L, d, cheb = np.vstack([L[:1], L[1:][keep]]), d[keep], cheb[keep]
    arc = np.concatenate([[0.0], np.cumsum(cheb)])
    run = RunPiece(np.zeros(1), arc[-1:], sc.limits)
    t = np.linspace(0.0, run.duration, sc.N + 1)
    sp, sv, sa = (x[:, 0] for x in run.at(t))
    seg = np.clip(np.searchsorted(arc, sp, side="right") - 1, 0, len(cheb) - 1)
    pos = L[seg] + ((sp - arc[seg]) / cheb[seg])[:, None] * d[seg]
    pos[-1] = L[-1]
    unit = d[seg] / cheb[seg][:, None]
    vel, acc = unit * sv[:, None], unit * sa[:, None]
    return scaled_warm(pos, vel, acc, run.duration, sc)


def from_piece(problem: Problem, piece: mo.PolyPiece, sc: Scaled) -> dict:
    """A solved motion's knot states and controls as the next round's warm start."""
    lim = sc.limits
    warm = {"X": problem.grid.index(piece.S[:, 0]), "V": piece.S[:, 1] / lim.vmax,
            "U": piece.U / sc.umax, "dt": piece.dt.copy()}
    if sc.order == 3:
        warm["A"] = piece.S[:, 2] / lim.amax
    return warm


def warm_points(warm: dict, sc: Scaled) -> list[np.ndarray]:
    """Every interval's Bezier control points of the warm start (index units), knots included."""
    X, V = warm["X"], warm["V"] * (sc.limits.vmax / sc.h)
    c = warm["dt"][:, None]  # interval k's length
    if sc.order == 2:
        return [X[:-1], X[:-1] + V[:-1] * c / 2, X[1:]]
    return [X[:-1], X[:-1] + V[:-1] * c / 3, X[1:] - V[1:] * c / 3, X[1:]]
