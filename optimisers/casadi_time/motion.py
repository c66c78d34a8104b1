"""The exact motion of ``casadi_time``'s solution: N equal intervals of a constant highest
derivative (acceleration of a double integrator, jerk of a triple one with ``jmax``),
integrated from rest at the start (docs/duration_refiners.md, "casadi_time").

The solver's knots satisfy the dynamics only to IPOPT's tolerance, so the motion is rebuilt
from its controls alone: integrated from the exact start at rest, corrected by the
least-norm change of the controls that puts the integrated end exactly at the goal at rest,
and scaled in time until ``|v| <= vmax``, ``|a| <= amax``, ``|j| <= jmax`` hold on the whole
motion (the peaks are found exactly: between knots the speed is linear or quadratic).
"""

from __future__ import annotations

import math

import numpy as np

from framework.model.drives import DriveLimits


def transition(dt: float, order: int) -> tuple[np.ndarray, np.ndarray]:
    """``s_{k+1} = Phi s_k + Gamma u_k`` for the state ``(x, v[, a])`` of one drive over one
    interval ``dt`` of constant ``order``-th derivative ``u``."""
    if order == 2:
        return np.array([[1.0, dt], [0.0, 1.0]]), np.array([dt * dt / 2, dt])
    return (np.array([[1.0, dt, dt * dt / 2], [0.0, 1.0, dt], [0.0, 0.0, 1.0]]),
            np.array([dt**3 / 6, dt * dt / 2, dt]))


class PolyPiece:
    """``N`` intervals of lengths ``dt`` (one number or one per interval), a constant
    ``order``-th derivative ``U[k]`` on each:
    ``duration`` and ``at(t) -> (pos, vel, acc)`` (jerks too with ``jerk=True``), the
    ``Motion`` piece of ``casadi_time`` (framework/motion/dynamics.py)."""

    def __init__(self, start: np.ndarray, U: np.ndarray, dt, order: int) -> None:
        self.start, self.U = np.asarray(start, dtype=float), np.asarray(U, dtype=float)
        self.N, self.order = len(self.U), int(order)
        self.dt = np.broadcast_to(np.asarray(dt, dtype=float), (self.N,)).copy()
        self.t0 = np.concatenate([[0.0], np.cumsum(self.dt)])
        self.duration = float(self.t0[-1])
        self.S = knot_states(self.start, self.U, self.dt, self.order)

    def at(self, t: np.ndarray, jerk: bool = False):
        """Positions, speeds, accelerations ``(n, m)`` (and jerks) at times ``t``."""
        t = np.clip(np.asarray(t, dtype=float), 0.0, self.duration)
        k = np.clip(np.searchsorted(self.t0, t, side="right") - 1, 0, self.N - 1)
        tau = (t - self.t0[k])[:, None]
        S, u = self.S[k], self.U[k]
        x, v = S[:, 0], S[:, 1]
        a0 = S[:, 2] if self.order == 3 else np.zeros_like(x)
        if self.order == 2:
            pos, vel, acc, jrk = x + v * tau + u * tau**2 / 2, v + u * tau, u, np.zeros_like(u)
        else:
            pos = x + v * tau + a0 * tau**2 / 2 + u * tau**3 / 6
            vel, acc, jrk = v + a0 * tau + u * tau**2 / 2, a0 + u * tau, u
        return (pos, vel, acc, jrk) if jerk else (pos, vel, acc)

    def peaks(self) -> dict:
        """Largest ``|v|``, ``|a|`` and ``|j|`` over the whole motion, exact: with constant
        acceleration the speed is linear between knots; with constant jerk the acceleration
        is, and the speed's inner extremes are where the acceleration crosses zero."""
        S, U = self.S, self.U
        v = np.abs(S[:, 1]).max(initial=0.0)
        if self.order == 2:
            return {"v": float(v), "a": float(np.abs(U).max(initial=0.0)), "j": math.inf}
        A0, A1 = S[:-1, 2], S[1:, 2]
        with np.errstate(divide="ignore", invalid="ignore"):
            tau = np.where(U != 0, -A0 / U, -1.0)
        inner = (tau > 0) & (tau < self.dt[:, None])
        vin = S[:-1, 1] + A0 * tau + U * tau**2 / 2
        v = max(v, float(np.abs(np.where(inner, vin, 0.0)).max(initial=0.0)))
        a = float(max(np.abs(A0).max(initial=0.0), np.abs(A1).max(initial=0.0)))
        return {"v": float(v), "a": a, "j": float(np.abs(U).max(initial=0.0))}

    def knots(self, per_interval: int) -> np.ndarray:
        """Sample times: every knot and ``per_interval - 1`` evenly spaced times inside each
        interval (every chord between samples then lies inside one interval)."""
        frac = np.arange(per_interval) / per_interval
        t = (self.t0[:-1, None] + self.dt[:, None] * frac[None]).ravel()
        return np.append(t, self.duration)


def knot_states(start: np.ndarray, U: np.ndarray, dt, order: int) -> np.ndarray:
    """Knot states ``(N + 1, order, m)``, ``(x, v[, a])`` per drive, from rest at ``start``."""
    N, m = U.shape
    dt = np.broadcast_to(np.asarray(dt, dtype=float), (N,))
    S = np.zeros((N + 1, order, m))
    S[0, 0] = start
    for k in range(N):
        Phi, Gam = transition(float(dt[k]), order)
        S[k + 1] = Phi @ S[k] + Gam[:, None] * U[k][None]
    return S


def end_map(N: int, dt, order: int) -> np.ndarray:
    """``G (order, N)``: the end state of one drive from rest at 0 is ``G @ u``."""
    dt = np.broadcast_to(np.asarray(dt, dtype=float), (N,))
    G = np.zeros((order, N))
    P = np.eye(order)  # Phi_{N-1} ... Phi_{k+1}
    for k in range(N - 1, -1, -1):
        Phi, Gam = transition(float(dt[k]), order)
        G[:, k] = P @ Gam
        P = P @ Phi
    return G


def exact_ends(start: np.ndarray, goal: np.ndarray, U: np.ndarray, dt, order: int) -> np.ndarray:
    """The least-norm correction of the controls ``U (N, m)`` that puts the integrated motion
    exactly at ``goal`` at rest (speed, and acceleration for a triple integrator, zero):
    ``U + G^T (G G^T)^-1 (target - G U)`` per drive, ``G`` from ``end_map`` (rows scaled)."""
    N, _ = U.shape
    G = end_map(N, dt, order)
    scale = 1.0 / np.abs(G).max(axis=1)
    Gs = G * scale[:, None]
    target = np.zeros((order, U.shape[1]))
    target[0] = np.asarray(goal, float) - np.asarray(start, float)
    resid = (target - G @ U) * scale[:, None]
    return U + Gs.T @ np.linalg.solve(Gs @ Gs.T, resid)


def time_scale(piece: PolyPiece, limits: DriveLimits) -> float:
    """The least factor ``s >= 1`` on the time (speeds ``/ s``, accelerations ``/ s^2``, jerks
    ``/ s^3``) after which the piece's exact peaks are within ``limits``."""
    pk = piece.peaks()
    s = max(1.0, pk["v"] / limits.vmax)
    if limits.amax is not None:
        s = max(s, math.sqrt(pk["a"] / limits.amax))
    if limits.jmax is not None and piece.order == 3:
        s = max(s, (pk["j"] / limits.jmax) ** (1 / 3))
    return s


def scaled(piece: PolyPiece, s: float) -> PolyPiece:
    """The same path ``s`` times slower (positions unchanged)."""
    return PolyPiece(piece.start, piece.U / s**piece.order, piece.dt * s, piece.order)


def within_limits(piece: PolyPiece, limits: DriveLimits) -> PolyPiece:
    """``piece`` scaled in time until its exact peaks are at most the limits (a few rounding
    steps past the least factor, so the check holds with no tolerance)."""
    for _ in range(8):
        s = time_scale(piece, limits)
        if s <= 1.0:
            return piece
        piece = scaled(piece, s * (1 + 4e-12))
    return piece


def sample_motion(pieces: list, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Positions, speeds, accelerations of the pieces one after the other at times ``t``."""
    t0 = np.concatenate([[0.0], np.cumsum([p.duration for p in pieces])])
    k = np.clip(np.searchsorted(t0, t, side="right") - 1, 0, len(pieces) - 1)
    out = None
    for r, piece in enumerate(pieces):
        sel = np.flatnonzero(k == r)
        if not len(sel):
            continue
        vals = piece.at(t[sel] - t0[r])[:3]
        if out is None:
            out = [np.zeros((len(t), v.shape[1])) for v in vals]
        for o, v in zip(out, vals, strict=True):
            o[sel] = v
    return out[0], out[1], out[2]
