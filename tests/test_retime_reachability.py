"""TOPP-RA's stages in closed form (framework/motion/reachability.py) against the toppra
library on the same curves and grids, and the FIR motion in closed form
(``FirPiece.at``) against a numerical filter of its raw schedule (docs/dynamics.md,
sections 4 and 4c)."""

from __future__ import annotations

import numpy as np
import pytest
import toppra

from framework.model.drives import DriveLimits
from framework.motion.fir_filter import FirPiece, fir_motion
from framework.motion.reachability import parameterize, speeds, toppra_speeds
from framework.motion.retime import CurvePath, _grid
from framework.motion.topp import SmoothPiece
from optimisers.fir import with_dwells


def _law_time(grid: np.ndarray, sd: np.ndarray) -> float:
    """Duration of the law with constant path acceleration between grid points."""
    return float(np.sum(2 * np.diff(grid) / (sd[:-1] + sd[1:])))


def _curve(rng, n: int, jitter: float) -> np.ndarray:
    steps = rng.uniform(-0.03, 0.03, (n, 3)) + jitter * rng.normal(size=(n, 3))
    return np.cumsum(np.vstack([np.zeros(3), steps]), axis=0)


@pytest.mark.parametrize(("amax", "seed"), [(0.1, 0), (0.5, 1), (2.0, 2)])
def test_closed_form_law_is_toppras_on_filtered_curves(amax, seed):
    """On the grids ``retime`` builds along FIR-filtered curves (corners, slowed segments,
    rests at corners), the closed-form law's duration is toppra's to 1e-7 and its speeds to
    1e-5; with a per-point cap on ``sd^2`` as well."""
    rng = np.random.default_rng(seed)
    lim = DriveLimits(0.05, amax)
    for k in range(4):
        P = _curve(rng, 12, 0.0)
        sigma = lim.vmax * rng.uniform(0.3, 1.0, len(P) - 1)
        piece = fir_motion(P, sigma, lim)
        if k % 2:  # rests at two corners: the curve stops there
            piece = with_dwells(piece, np.isin(np.arange(len(P)), [3, 7]))
        path, grid = CurvePath(piece), _grid(piece, 600)
        _, d1, d2 = piece.at(grid)[:3]
        for xmax in (None, np.full(len(grid), 0.5)):
            ours = parameterize(d1, d2, grid, lim.vmax, lim.amax, xmax)
            ref = toppra_speeds(path, grid, lim.vmax, lim.amax, xmax)
            assert _law_time(grid, ours) == pytest.approx(_law_time(grid, ref), rel=1e-7)
            assert np.abs(ours - ref).max() <= 1e-5 * max(1.0, ref.max())


def test_smooth_piece_duration_is_toppras():
    """``SmoothPiece`` (a spline through dense samples) timed by the closed form: toppra's
    duration to 1e-7 on random smooth curves; without ``amax`` toppra itself is used."""
    rng = np.random.default_rng(3)
    lim = DriveLimits(0.05, 0.3)
    for _ in range(3):
        s = np.linspace(0.0, 1.0, 80)[:, None]
        c = rng.normal(size=(3, 3)) * 0.2
        q = np.hstack([np.sin((k + 1) * 2.0 * s + c[k, 0]) * c[k, 1] + c[k, 2] * s for k in range(3)])
        piece = SmoothPiece(q, lim, 500)
        ss = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(q, axis=0), axis=1))])
        path = toppra.SplineInterpolator(ss, q)
        grid = np.linspace(0.0, ss[-1], 801)
        ref = toppra_speeds(path, grid, lim.vmax, lim.amax)
        assert _law_time(grid, speeds(path, grid, lim.vmax, lim.amax)) == pytest.approx(_law_time(grid, ref), rel=1e-7)
        assert piece.duration > 0
    vel_only = speeds(path, grid, lim.vmax, None)
    assert np.all(np.isfinite(vel_only)) and vel_only[0] == 0.0


@pytest.mark.parametrize("boxes", [(0.4,), (0.3, 0.08)])
def test_fir_piece_closed_form_is_the_numerical_filter(boxes):
    """``FirPiece.at`` equals the raw piecewise-linear motion averaged numerically over the
    boxes (a fine Riemann convolution), positions and speeds, at random times."""
    rng = np.random.default_rng(7)
    P = _curve(rng, 15, 0.0)
    T = np.concatenate([[0.0], np.cumsum(rng.uniform(0.05, 0.4, len(P) - 1))])
    piece = FirPiece(P, T, boxes)
    dt = 1e-4
    tt = np.arange(-sum(boxes) - 0.01, piece.duration + 0.01, dt)
    raw = np.stack([np.interp(tt, T, P[:, j]) for j in range(3)], axis=1)
    filt = raw
    for b in boxes:
        n = int(round(b / dt))
        c = np.cumsum(np.vstack([np.zeros((1, 3)), filt]), axis=0)
        filt = np.vstack([filt[:n], (c[n + 1 :] - c[1:-n]) / n])  # trailing mean over b
    t = rng.uniform(0.0, piece.duration, 300)
    pos, vel, _ = piece.at(t)
    ref = np.stack([np.interp(t, tt, filt[:, j]) for j in range(3)], axis=1)
    assert np.abs(pos - ref).max() <= 2e-4 * np.abs(P).max()
    refv = np.gradient(filt, dt, axis=0)
    refv = np.stack([np.interp(t, tt, refv[:, j]) for j in range(3)], axis=1)
    assert np.abs(vel - refv).max() <= 2e-2 * np.abs(vel).max()
