"""The FIR-filtered motion (framework/motion/fir_filter.py) and the ``fir`` refiner (optimisers/fir/):
closed forms against the trapezoid and double-S, exact limits, safety, reproducibility
(the refiner on the seeder ``clear``'s paths: tests/test_clear.py)."""

from __future__ import annotations

import numpy as np
import pytest

from framework.base.errors import TripodError
from framework.base.registry import REFINERS
from framework.model.drives import DriveLimits
from framework.motion.dynamics import schedule_for
from framework.motion.fir_filter import FirPiece, box_response, fir_motion, reversal_speeds
from framework.motion.profiles import rest_to_rest_time, trapezoid_at
from framework.motion.sampling import schedule_limits_ratio
from framework.planning.pipeline import plan
from framework.problem import load_problem
from framework.problem.evaluate import ends_duration_bound
from optimisers.fir import _fast_reversal, chamfer, subdivide
from seeders.wave import descend

from .conftest import DEFAULT, SCENES


def test_box_response_matches_numerical_convolution():
    """Two boxes: the closed-form step responses equal a numerical convolution of the boxes."""
    b = (0.5, 0.2)
    dt = 1e-4
    s = np.arange(0, 0.7, dt)
    h1 = np.where(s < b[0], 1 / b[0], 0.0)
    h2 = np.where(s < b[1], 1 / b[1], 0.0)
    h = np.convolve(h1, h2)[: len(s)] * dt  # impulse response
    R = np.cumsum(h) * dt  # velocity step response
    assert np.allclose(box_response(s, b, 1), h, atol=2e-2 * h.max())
    assert np.allclose(box_response(s, b, 2), R, atol=1e-3)
    assert box_response(np.array([0.7]), b, 2)[0] == pytest.approx(1.0)
    assert box_response(np.array([0.7]), b, 3)[0] == pytest.approx(0.7 - 0.35)


@pytest.mark.parametrize("S", [0.3, 0.02, 0.0004])
def test_straight_line_is_the_time_optimal_trapezoid(S):
    """Along one straight line the filtered motion is the rest-to-rest trapezoid (or the
    triangle on a short line): the same duration, the same positions."""
    lim = DriveLimits(0.05, 0.1)
    P = np.array([[0.0, 0.0, 0.0], [S, -0.5 * S, 0.2 * S]])
    piece = fir_motion(P, np.array([np.inf]), lim)
    T = float(rest_to_rest_time(S, lim))
    assert piece.duration == pytest.approx(T, rel=1e-9)
    t = np.linspace(0, T, 801)
    pos, vel, acc = piece.at(t)
    p, v, a = trapezoid_at(np.minimum(t, T), S, lim)
    u = (P[1] - P[0]) / S
    assert np.allclose(pos, P[0] + p[:, None] * u, atol=1e-9 * S + 1e-15)
    assert np.allclose(vel, v[:, None] * u, atol=1e-8 * lim.vmax)


def _random_polyline(rng, n=12, m=3):
    return np.cumsum(np.vstack([np.zeros(m), rng.uniform(-0.03, 0.03, (n, m))]), axis=0)


@pytest.mark.parametrize("jmax", [None, 3.0])
def test_limits_hold_exactly_on_random_polylines(jmax):
    """Random polylines, random speeds, reversals included: the exact peaks (breakpoints)
    and a dense sampling stay within vmax, amax and jmax; the ends are at rest."""
    rng = np.random.default_rng(7)
    lim = DriveLimits(0.05, 0.2, jmax)
    for _ in range(20):
        P = _random_polyline(rng)
        piece = fir_motion(P, rng.uniform(0.2, 1.0, len(P) - 1) * lim.vmax, lim)
        pk = piece.peaks()
        assert pk["v"] <= lim.vmax * (1 + 1e-9) and pk["a"] <= lim.amax * (1 + 1e-9)
        if jmax is not None:
            assert pk["j"] <= jmax * (1 + 1e-9)
        t = np.linspace(0, piece.duration, 4001)
        pos, vel, acc = piece.at(t)
        assert np.abs(vel).max() <= pk["v"] * (1 + 1e-9) and np.abs(acc).max() <= pk["a"] * (1 + 1e-9)
        assert np.allclose(pos[[0, -1]], P[[0, -1]], atol=1e-12)
        assert np.abs(vel[[0, -1]]).max() < 1e-12
        # velocities are the derivative of the positions (to the midpoint rule's error across
        # a kink of the velocity: at most amax times the step)
        mid = 0.5 * (t[1:] + t[:-1])
        dt = t[1] - t[0]
        assert np.allclose(np.diff(pos, axis=0) / dt, piece.at(mid)[1], atol=lim.amax * dt)


def test_without_reversal_caps_acceleration_would_break():
    """The caps matter: a drive reversing at full speed (+1 -> -1) is slowed to half."""
    u = np.array([[1.0, 1.0], [1.0, -1.0]])
    cheb = np.array([0.1, 0.1])
    sig = reversal_speeds(u, cheb, np.full(2, 0.05), b1=0.5, v_c=0.05)
    assert np.allclose(sig, 0.025)
    raw = FirPiece(np.array([[0, 0], [0.1, 0.1], [0.2, 0.0]]), np.array([0, 2.0, 4.0]), (0.5,))
    assert raw.peaks()["a"] == pytest.approx(2 * 0.1)  # 2 vmax / b1 = 2 amax without the caps


def test_chamfer_removes_fast_reversals_in_free_space():
    free = np.ones((40, 40, 40), dtype=bool)
    p = load_problem(DEFAULT, L=39)
    grid = p.grid
    h = grid.h
    V = grid.lengths(np.array([[5, 5, 5], [20, 20, 5], [35, 5, 5]]))
    W = chamfer(free, grid, V, 3.2 * h)
    d = np.diff(W, axis=0)
    u = d / np.abs(d).max(axis=1)[:, None]
    assert len(W) == 4 and not _fast_reversal(u[:-1], u[1:]).any()
    assert np.abs(d[1]).max() >= 3.2 * h * (1 - 1e-9)
    assert np.abs(d).max(axis=1).sum() <= np.abs(np.diff(V, axis=0)).max(axis=1).sum() + 1e-12
    S = subdivide(W, h)
    assert np.abs(np.diff(S, axis=0)).max() <= h * (1 + 1e-9)


@pytest.fixture(scope="module", params=["certified", "grid"])
def problem(request):
    return load_problem(DEFAULT, L=32, overrides={"drives.amax": 0.5, "safety": request.param})


def test_refiner_output_is_safe_fast_and_within_limits(problem):
    traj = problem.trajectory(descend(problem, np.random.default_rng(0)))
    res = REFINERS.make("fir")(problem, traj)
    assert res.status == "ok", res.message
    ev = problem.evaluate(res.trajectory)
    assert ev["segment_safe"] and ev["endpoints_match"]
    if problem.grid_result.safety == "certified":  # segment-safe on certified B: safe throughout
        assert ev["certified_safe"]
        assert ev["min_clearance"] >= problem.clearance and ev["min_jacobian"] >= problem.mechanism.jmin
    else:  # R and jmin, or the grid path's own minimum between cells where that is lower
        c, j = res.info["floor"]
        assert c <= problem.clearance and j <= problem.mechanism.jmin
        assert ev["min_clearance"] >= c - 1e-6 and ev["min_jacobian"] >= j - 1e-6
    lim = problem.limits
    assert ev["duration_dynamic"] == pytest.approx(res.trajectory.motion.duration)
    assert ends_duration_bound(problem, res.trajectory.lengths) <= ev["duration_dynamic"] < res.info["duration_input"]
    ratio = schedule_limits_ratio(schedule_for(problem, res.trajectory, 500.0), lim)
    assert ratio["v"] <= 1 + 1e-9 and ratio["a"] <= 1 + 1e-9


def test_refiner_is_deterministic_and_beats_stopping_at_corners(problem):
    res = plan(problem, "wave", [[], ["fir"]], n=1, rng=3)
    a = plan(problem, "wave", [["fir"]], n=1, rng=3).trajectories[0]
    assert np.array_equal(a.lengths, res.trajectories[1].lengths)
    raw, fir = res.rows
    assert fir["duration_dynamic"] < raw["duration_dynamic"]
    assert fir["gap_dynamic"] < 0.5 * raw["gap_dynamic"], (fir["gap_dynamic"], raw["gap_dynamic"])


def test_refiner_without_acceleration_limit_and_bad_params():
    p = load_problem(DEFAULT, L=24)
    traj = p.trajectory(descend(p, np.random.default_rng(0)))
    res = REFINERS.make("fir")(p, traj)
    assert res.status == "not_improved" and res.trajectory is traj
    for bad in ({"shrink": 1.5}, {"rounds": 0}, {"wall_weights": [0.0]}, {"piece_cells": "x"}):
        with pytest.raises(TripodError):
            REFINERS.make("fir", **bad)


def test_eroded_is_the_cube_erosion():
    from scipy.ndimage import binary_erosion

    from seeders.clear import eroded

    rng = np.random.default_rng(0)
    for shape in ((12, 13, 11), (9, 17)):
        f = rng.random(shape) > 0.2
        want = binary_erosion(f, np.ones((3,) * len(shape), dtype=bool), border_value=0)
        assert np.array_equal(eroded(f), want)


def test_dwells_put_the_curve_through_its_corners():
    """A rest of the filter's span at a raw vertex: the filtered curve is at that corner at
    the departure time, on the polyline's segments on both sides (no corner cut there), the
    limits still hold exactly, and the raw clock maps back onto the motion without rests."""
    from optimisers.fir import raw_clock, with_dwells

    rng = np.random.default_rng(4)
    lim = DriveLimits(0.05, 0.2)
    P = np.cumsum(np.vstack([np.zeros(3), rng.uniform(-0.05, 0.05, (6, 3))]), axis=0)
    raw = fir_motion(P, np.full(len(P) - 1, lim.vmax), lim)
    dwell = np.zeros(len(P), dtype=bool)
    dwell[[2, 4]] = True
    piece = with_dwells(raw, dwell)
    assert piece.duration == pytest.approx(raw.duration + 2 * raw.span, rel=1e-6)  # each rest lasts span (1 + 1e-6)
    at_rest = piece.times[np.flatnonzero(dwell) + np.arange(2) + 1]
    pos, vel, _ = piece.at(at_rest)
    assert np.allclose(pos, P[[2, 4]], atol=1e-12) and np.abs(vel).max() < 1e-9
    pk = piece.peaks()
    assert pk["v"] <= lim.vmax * (1 + 1e-9) and pk["a"] <= lim.amax * (1 + 1e-9)
    # just before the rest the curve lies on the segment into vertex 2 (collinear points)
    q = piece.at(np.array([at_rest[0] - 0.3 * raw.span]))[0][0]
    a, b = P[1], P[2]
    w = np.dot(q - a, b - a) / np.dot(b - a, b - a)
    assert 0 < w < 1 and np.linalg.norm(a + w * (b - a) - q) < 1e-9 * np.linalg.norm(b - a)
    t = np.linspace(0.0, piece.duration, 50)
    r = raw_clock(piece, raw, dwell, t)
    assert np.all(np.diff(r) >= -1e-12) and r[-1] == pytest.approx(raw.duration)
    for jmax in (0.5, 2.0, 8.0):  # two boxes: the exact jerk stays within jmax with rests too
        jl = DriveLimits(0.05, 0.2, jmax)
        pk = with_dwells(fir_motion(P, np.full(len(P) - 1, jl.vmax), jl), dwell, jmax).peaks()
        assert pk["j"] <= jmax * (1 + 1e-9) and pk["a"] <= jl.amax * (1 + 1e-9)


def test_narrow_slot_certified_improves_through_rests():
    """The narrow slot at L = 64 on certified B (a passage one or two cells thick): ``fir``
    rests at the corners whose chords fail instead of returning its input; the result is
    faster than the input and certified safe."""
    p = load_problem(SCENES / "narrow.yaml", L=64, overrides={"drives.amax": 0.5, "safety": "certified"})
    seed = plan(p, "clear", [], n=1, rng=0).seeds.trajectories[0]
    res = REFINERS.make("fir")(p, seed)
    assert res.status == "ok", res.message
    assert res.info["dwells"] >= 1
    ev = p.evaluate(res.trajectory)
    assert ev["certified_safe"] and ev["segment_safe"]
    assert ev["duration_dynamic"] < res.info["duration_input"]
    assert ev["gap_dynamic"] < 0.05
    ratio = schedule_limits_ratio(schedule_for(p, res.trajectory, 1000.0), p.limits)
    assert max(ratio.values()) <= 1 + 1e-9
