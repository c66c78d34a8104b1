"""Drive limits, rest-to-rest durations, the certified duration bound and schedules."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from framework.base.errors import TripodError
from framework.model.drives import DriveLimits
from framework.motion.dynamics import (
    DriveObjective,
    double_s_phases,
    duration_bound,
    polyline_duration,
    polyline_schedule,
    rest_to_rest_time,
    straight_runs,
)
from framework.motion.sampling import schedule_limits_ratio

#: the 5-waypoint test path: four runs with Chebyshev travels 0.1, 0.15, 0.1, 0.15 (sum 0.5)
FIVE = np.array([[0.0, 0.0], [0.1, 0.05], [0.1, 0.2], [0.0, 0.25], [0.0, 0.4]])


def ruckig_time(s: float, v: float, a: float, j: float) -> float:
    from ruckig import InputParameter, Result, Ruckig, Trajectory

    inp = InputParameter(1)
    inp.current_position, inp.target_position = [0.0], [s]
    inp.max_velocity, inp.max_acceleration, inp.max_jerk = [v], [a], [j]
    traj = Trajectory(1)
    assert Ruckig(1).calculate(inp, traj) == Result.Working
    return traj.duration


def random_path(rng, k: int, m: int, collinear: float = 0.3) -> np.ndarray:
    """Random polyline; some steps repeat the previous direction (runs longer than one step)."""
    steps = rng.normal(size=(k, m)) * rng.uniform(0.001, 0.2, size=(k, 1))
    for i in range(1, k):
        if rng.random() < collinear:
            steps[i] = steps[i - 1] * rng.uniform(0.1, 3.0)
    return np.vstack([np.zeros(m), np.cumsum(steps, axis=0)]) + 0.7


# --- limits ---------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "args, match",
    [
        ((0.0,), "vmax must be a positive"),
        ((-1.0,), "vmax must be a positive"),
        ((math.nan,), "vmax must be a positive"),
        ((math.inf,), "vmax must be a positive"),
        (("0.1",), "vmax must be a positive number"),
        ((True,), "vmax must be a positive number"),
        ((None,), "vmax is required"),
        ((0.1, 0.0), "amax must be a positive"),
        ((0.1, -2.0), "amax must be a positive"),
        ((0.1, 1.0, math.nan), "jmax must be a positive"),
        ((0.1, None, 5.0), "jmax needs drives.amax"),
    ],
)
def test_bad_limits_are_one_line_errors(args, match):
    with pytest.raises(TripodError, match=match) as e:
        DriveLimits(*args)
    assert "\n" not in str(e.value)


def test_limits_frozen_and_model():
    lim = DriveLimits(0.1, 0.5, 5)
    assert lim.jmax == 5.0 and isinstance(lim.jmax, float)
    assert (DriveLimits(1).model, DriveLimits(1, 1).model, lim.model) == ("velocity", "trapezoid", "double_s")
    with pytest.raises(AttributeError):
        lim.vmax = 1.0


# --- runs -----------------------------------------------------------------------------------


def test_straight_runs_merge_collinear_and_split_reversals():
    L = np.array([[0, 0], [1, 1], [2, 2], [2, 2], [3, 3], [3, 4], [3, 3], [3, 2]], dtype=float) * 0.01
    assert straight_runs(L) == [(0, 4), (4, 5), (5, 7)]  # up, then back down twice
    assert straight_runs(L[:1]) == [] and straight_runs(np.zeros((3, 2))) == []
    # float grid lengths (lmin + i h) of a long diagonal stay one run
    h = 1.0 / 128
    i = np.arange(60)[:, None] * np.array([1, 1, 0])
    assert straight_runs(0.3 + i * h) == [(0, 59)]


# --- rest-to-rest times ---------------------------------------------------------------------


def test_trapezoid_and_triangle_by_hand():
    lim = DriveLimits(0.05, 0.1)
    # s = 0.2 >= v^2/a = 0.025: 0.2/0.05 + 0.05/0.1 = 4.5 s
    assert rest_to_rest_time(0.2, lim) == pytest.approx(4.5, rel=1e-15)
    # s = 0.01 < 0.025: 2 sqrt(0.01/0.1) = 0.632455...
    assert rest_to_rest_time(0.01, lim) == pytest.approx(2 * math.sqrt(0.1), rel=1e-15)
    # the two branches meet at s = v^2/a: 2 v / a = 1 s
    assert rest_to_rest_time(0.025, lim) == pytest.approx(1.0, rel=1e-15)
    assert rest_to_rest_time(0.0, lim) == 0.0
    assert rest_to_rest_time(0.2, DriveLimits(0.05)) == pytest.approx(4.0)
    np.testing.assert_allclose(rest_to_rest_time(np.array([0.2, 0.01]), lim), [4.5, 2 * math.sqrt(0.1)])


def test_double_s_by_hand():
    # v j = 0.5 >= a^2 = 0.25: s/v + v/a + a/j = 1 + 0.2 + 0.1 (s = 0.1 >= v Ta = 0.03)
    lim = DriveLimits(0.1, 0.5, 5.0)
    assert rest_to_rest_time(0.1, lim) == pytest.approx(1.3, rel=1e-14)
    # pure jerk (neither v nor a reached): T = 4 (s / 2j)^(1/3)
    assert rest_to_rest_time(1e-6, lim) == pytest.approx(4 * (1e-6 / 10) ** (1 / 3), rel=1e-14)
    Tj, Ta, Tv = double_s_phases(np.array([0.1]), lim)
    assert (Tj[0], Ta[0], Tv[0]) == pytest.approx((0.1, 0.3, 0.7))


def test_double_s_matches_ruckig():
    rng = np.random.default_rng(7)
    worst = 0.0
    for s, v, a, j in 10.0 ** rng.uniform(-3, 1, size=(400, 4)):
        T = rest_to_rest_time(s, DriveLimits(v, a, j))
        worst = max(worst, abs(T - ruckig_time(s, v, a, j)) / T)
    assert worst < 1e-9


def test_five_waypoint_example():
    assert straight_runs(FIVE) == [(0, 1), (1, 2), (2, 3), (3, 4)]
    assert polyline_duration(FIVE, DriveLimits(0.1)) == pytest.approx(5.00, abs=1e-12)
    assert polyline_duration(FIVE, DriveLimits(0.1, 0.5)) == pytest.approx(5.80, abs=1e-12)
    assert polyline_duration(FIVE, DriveLimits(0.1, 0.5, 5.0)) == pytest.approx(6.20, abs=1e-12)


# --- the bound ------------------------------------------------------------------------------


def test_bound_by_hand():
    assert duration_bound(0.875, DriveLimits(0.05, 0.1)) == pytest.approx(17.5 + 0.5)
    assert duration_bound(0.01, DriveLimits(0.05, 0.1)) == pytest.approx(2 * math.sqrt(0.1))
    assert duration_bound(0.875, DriveLimits(0.05)) == pytest.approx(17.5)
    # with jerk, long travel: s/v + v/a + a/j - a^3 / (12 j^2 v)
    v, a, j = 0.05, 0.1, 5.0
    assert duration_bound(0.875, DriveLimits(v, a, j)) == pytest.approx(
        0.875 / v + v / a + a / j - a**3 / (12 * j * j * v), rel=1e-14
    )
    assert math.isnan(duration_bound(math.nan, DriveLimits(v, a)))


@pytest.mark.parametrize("jerk", [False, True])
def test_bound_below_every_run_time_and_above_lighter_models(jerk):
    rng = np.random.default_rng(3)
    for s, v, a, j in 10.0 ** rng.uniform(-3, 1, size=(2000, 4)):
        lim = DriveLimits(v, a, j if jerk else None)
        b = duration_bound(s, lim)
        assert b <= rest_to_rest_time(s, lim) * (1 + 1e-12)
        assert b >= duration_bound(s, DriveLimits(v, a)) * (1 - 1e-12)
        assert b >= s / v * (1 - 1e-12)


@settings(max_examples=60, deadline=None)
@given(
    seed=st.integers(0, 2**31),
    k=st.integers(1, 25),
    m=st.integers(1, 4),
    v=st.floats(0.01, 1.0),
    a=st.floats(0.01, 5.0),
    j=st.one_of(st.none(), st.floats(0.1, 100.0)),
)
def test_bound_at_most_polyline_duration(seed, k, m, v, a, j):
    L = random_path(np.random.default_rng(seed), k, m)
    lim = DriveLimits(v, a, j)
    s_inf = float(np.abs(np.diff(L, axis=0)).max(axis=1).sum())
    assert duration_bound(s_inf, lim) <= polyline_duration(L, lim) * (1 + 1e-12)


# --- schedules ------------------------------------------------------------------------------


@pytest.mark.parametrize("limits", [DriveLimits(0.1), DriveLimits(0.1, 0.5), DriveLimits(0.1, 0.5, 5.0)])
def test_schedule_five_waypoints(limits):
    df = polyline_schedule(FIVE, limits, rate=200.0)
    jerks = ["j1", "j2"] if limits.jmax is not None else []  # jerk columns under jmax
    assert list(df.columns) == ["t", "l1", "l2", "v1", "v2", "a1", "a2", *jerks]
    assert df.t.iloc[-1] == pytest.approx(polyline_duration(FIVE, limits), rel=1e-12)
    np.testing.assert_array_equal(df[["l1", "l2"]].to_numpy()[[0, -1]], FIVE[[0, -1]])
    np.testing.assert_allclose(np.diff(df.t.to_numpy())[:-1], 1 / 200.0, rtol=1e-9)
    r = schedule_limits_ratio(df, limits)
    assert r["v"] <= 1 + 1e-9 and r["a"] <= 1 + 1e-9
    if jerks:
        assert 0.99 < r["j"] <= 1 + 1e-9
    assert r["v"] > 0.99  # the leading drive reaches vmax on these runs


@pytest.mark.parametrize("jerk", [None, 2.0])
def test_schedules_on_random_paths_within_limits_and_on_the_path(jerk):
    rng = np.random.default_rng(11)
    for _ in range(8):
        L = random_path(rng, int(rng.integers(2, 10)), 3)
        lim = DriveLimits(float(rng.uniform(0.05, 0.5)), float(rng.uniform(0.2, 2.0)), jerk)
        df = polyline_schedule(L, lim, rate=500.0)
        r = schedule_limits_ratio(df, lim)
        assert r["v"] <= 1 + 1e-9 and r["a"] <= 1 + 1e-9
        assert df.t.iloc[-1] == pytest.approx(polyline_duration(L, lim), rel=1e-9)
        pos = df[["l1", "l2", "l3"]].to_numpy()
        np.testing.assert_array_equal(pos[[0, -1]], L[[0, -1]])
        # every sample lies on the polyline (distance to the nearest segment)
        a, b = L[:-1], L[1:]
        ab = b - a
        w = np.clip(np.einsum("pkm,km->pk", pos[:, None] - a, ab) / np.maximum((ab * ab).sum(1), 1e-300), 0, 1)
        dist = np.linalg.norm(pos[:, None] - (a + w[..., None] * ab), axis=2).min(axis=1)
        assert dist.max() < 1e-12
        # the speeds integrate to the positions (trapezoid rule, loose)
        t = df.t.to_numpy()
        v = df[["v1", "v2", "v3"]].to_numpy()
        integ = L[0] + np.concatenate([[np.zeros(3)], np.cumsum((v[1:] + v[:-1]) / 2 * np.diff(t)[:, None], 0)])
        assert np.abs(integ[-1] - L[-1]).max() < 1e-3


def test_bad_rate():
    for rate in (0, -5, math.nan, "x"):
        with pytest.raises(TripodError, match="--rate must be a positive"):
            polyline_schedule(FIVE, DriveLimits(0.1, 0.5), rate=rate)


# --- objective ------------------------------------------------------------------------------


def test_drive_objective():
    obj = DriveObjective(DriveLimits(0.1, 0.5))
    assert (obj.units, obj.additive) == ("s", False)
    assert obj.path_cost(FIVE) == pytest.approx(5.8)
    d = np.diff(FIVE, axis=0)
    assert obj.segment_costs(d).sum() == pytest.approx(5.0)
    with pytest.raises(TripodError):
        DriveObjective(0.1)


# --- the scene key --------------------------------------------------------------------------


def _scene(**extra) -> dict:
    from pathlib import Path

    import yaml

    with open(Path(__file__).parents[1] / "experiments/scenes/default.yaml") as f:
        data = yaml.safe_load(f)
    data.update(extra)
    return data


def test_scene_drives_key():
    from framework.problem.scene import parse_scene

    spec = parse_scene(_scene(drives={"amax": 0.1, "jmax": 5}))
    assert spec.drive_limits() == DriveLimits(0.05, 0.1, 5.0)
    assert parse_scene(_scene()).drive_limits() == DriveLimits(0.05)
    no_top = _scene(drives={"vmax": 0.08, "amax": 0.5})
    del no_top["vmax"]
    spec = parse_scene(no_top)
    assert spec.vmax == 0.08 and spec.drive_limits() == DriveLimits(0.08, 0.5)
    assert parse_scene(_scene(drives={"vmax": 0.05})).vmax == 0.05  # agreeing values are fine


@pytest.mark.parametrize(
    "drives, match",
    [
        ({"amax": 0}, "drives: amax must be a positive finite number"),
        ({"amax": -1}, "drives: amax must be a positive finite number"),
        ({"amax": float("nan")}, "drives: amax must be a positive finite number"),
        ({"amax": "fast"}, "drives.amax: Input should be a valid number"),
        ({"amax": True}, "drives.amax: Input should be a valid number"),
        ({"jmax": 5}, "jmax needs drives.amax"),
        ({"vmax": 0.07}, "vmax 0.07 disagrees with the top-level vmax 0.05"),
        ({"amx": 0.1}, "unknown key 'drives.amx'"),
    ],
)
def test_scene_bad_drives(drives, match):
    from framework.problem.scene import parse_scene

    with pytest.raises(TripodError, match=match) as e:
        parse_scene(_scene(drives=drives), "s.yaml")
    assert "\n" not in str(e.value)


# --- smooth paths (TOPP-RA) -----------------------------------------------------------------


def blended_corner(n: int = 60, delta: float = 0.03) -> np.ndarray:
    """Two straight segments with the corner replaced by a quadratic Bezier (dense samples)."""
    a, c, b = np.array([0.5, 0.5]), np.array([0.7, 0.5]), np.array([0.7, 0.7])
    p0, p2 = c + (a - c) / np.linalg.norm(a - c) * delta, c + (b - c) / np.linalg.norm(b - c) * delta
    w = np.linspace(0, 1, n)[:, None]
    arc = (1 - w) ** 2 * p0 + 2 * w * (1 - w) * c + w**2 * p2
    return np.vstack([a, arc, b])


def test_toppra_straight_line_matches_trapezoid():
    q = np.linspace([0.5, 0.5], [0.9, 0.7], 40)
    from framework.motion.dynamics import smooth_duration

    lim = DriveLimits(0.05, 0.1)
    assert smooth_duration(q, lim) == pytest.approx(polyline_duration(q, lim), rel=1e-3)
    assert smooth_duration(q, DriveLimits(0.05)) == pytest.approx(0.4 / 0.05, rel=1e-12)


def test_smooth_schedule_within_limits_and_exact_ends():
    from framework.motion.dynamics import smooth_duration, smooth_schedule

    q = blended_corner()
    lim = DriveLimits(0.05, 0.1)
    df = smooth_schedule(q, lim, rate=1000.0)
    r = schedule_limits_ratio(df, lim)
    assert r["v"] <= 1 + 1e-9 and r["a"] <= 1 + 1e-9 and r["v"] > 0.99
    assert df.t.iloc[-1] == smooth_duration(q, lim)
    np.testing.assert_array_equal(df[["l1", "l2"]].to_numpy()[[0, -1]], q[[0, -1]])
    assert np.abs(df[["v1", "v2"]].to_numpy()[[0, -1]]).max() == 0.0
    # faster than stopping at the corner, never below the certified bound
    T = df.t.iloc[-1]
    s_inf = float(np.abs(np.diff(q, axis=0)).max(axis=1).sum())
    corner = np.array([[0.5, 0.5], [0.7, 0.5], [0.7, 0.7]])
    assert duration_bound(s_inf, lim) <= T < polyline_duration(corner, lim)


def test_toppra_on_a_raw_polyline_cuts_its_corners():
    """Why corners must be blended first: through the waypoints of a polyline the spline leaves
    it by centimetres, and TOPP-RA then 'beats' the exact rest-at-corners time."""
    from framework.motion.dynamics import smooth_duration
    from framework.motion.topp import spline_deviation

    lim = DriveLimits(0.1, 0.5)
    assert spline_deviation(FIVE) > 0.02
    assert smooth_duration(FIVE, lim) < polyline_duration(FIVE, lim) - 0.3


def test_path_pieces_and_path_duration():
    from framework.motion.dynamics import path_duration, path_pieces, path_schedule

    q = blended_corner()
    assert path_pieces(q) == [(0, len(q) - 1)]  # gentle turns only: one smooth piece
    assert path_pieces(FIVE) == [(0, 1), (1, 2), (2, 3), (3, 4)]
    lim = DriveLimits(0.05, 0.5)
    assert path_duration(FIVE, lim) == pytest.approx(polyline_duration(FIVE, lim))
    # a smooth piece whose spline leaves its polyline by more than smooth_tol stops at every turn
    assert path_duration(q, lim, smooth_tol=0.0) == pytest.approx(polyline_duration(q, lim))
    t_smooth = path_duration(q, lim)
    assert t_smooth < polyline_duration(q, lim)
    df = path_schedule(q, lim, rate=500.0)
    assert df.t.iloc[-1] == pytest.approx(t_smooth, rel=1e-12)
    r = schedule_limits_ratio(df, lim)
    assert r["v"] <= 1 + 1e-9 and r["a"] <= 1 + 1e-9


def test_bad_smooth_samples():
    from framework.motion.dynamics import smooth_duration

    with pytest.raises(TripodError, match="smooth path: need finite samples"):
        smooth_duration(np.array([[0.0, np.nan], [1.0, 1.0]]), DriveLimits(1, 1))
    assert smooth_duration(np.ones((4, 2)), DriveLimits(1, 1)) == 0.0


# --- exact endpoints ------------------------------------------------------------------------


def _joint_problem(start, goal, objective=None):
    from framework.problem import build_problem
    from framework.problem.scene import parse_scene

    spec = parse_scene({
        "mechanism": {"kind": "joint_space", "m": 2, "lmin": 0.0, "lmax": 20.0},
        "forbidden": {"shapes": [{"rect": [9.9, 10.1, 0.0, 14.0]}]},
        "grid": {"L": 20}, "start": {"lengths": start}, "goal": {"lengths": goal},
        "vmax": 1.0, "drives": {"amax": 2.0},
    })
    return build_problem(spec, use_cache=False, objective=objective)


def test_attach_endpoints_exact_and_checked():
    from framework.motion.dynamics import schedule_for
    from framework.problem.endpoints import attach_endpoints
    from seeders.wave import descend

    prob = _joint_problem([3.3, 4.2], [16.7, 5.1])
    assert (prob.start, prob.goal) == ((3, 4), (17, 5))
    traj = prob.trajectory(descend(prob, np.random.default_rng(0)))
    full = attach_endpoints(prob, traj)
    np.testing.assert_array_equal(full.lengths[0], [3.3, 4.2])
    np.testing.assert_array_equal(full.lengths[-1], [16.7, 5.1])
    np.testing.assert_array_equal(full.lengths[1:-1], traj.lengths)
    assert full.idx is None
    df = schedule_for(prob, full, rate=100.0)
    np.testing.assert_array_equal(df[["l1", "l2"]].to_numpy()[[0, -1]], full.lengths[[0, -1]])
    assert df.t.iloc[-1] == pytest.approx(polyline_duration(full.lengths, DriveLimits(1.0, 2.0)))
    assert attach_endpoints(prob, full) is full  # already there: nothing to add


def test_attach_endpoints_unsafe_connector_is_an_error():
    from framework.problem.endpoints import attach_endpoints
    from seeders.wave import descend

    # (10.4, 5) lies in the voxel of the forbidden cell (10, 5); it snaps to (11, 5)
    prob = _joint_problem([10.4, 5.0], [16.7, 5.1])
    assert prob.start == (11, 5)
    traj = prob.trajectory(descend(prob, np.random.default_rng(0)))
    with pytest.raises(TripodError, match=r"start: the segment from the requested lengths \[10.4, 5\]"):
        attach_endpoints(prob, traj)


def test_drive_objective_on_a_problem_and_row_metrics():
    from framework.motion.objective import Objective
    from framework.problem.evaluate import dynamics_columns
    from seeders.wave import descend

    lim = DriveLimits(1.0, 2.0)
    prob = _joint_problem([3.3, 4.2], [16.7, 5.1], objective=DriveObjective(lim))
    assert isinstance(prob.objective, Objective) and prob.limits == lim
    # from the scene when the objective is the paper's
    assert _joint_problem([3.3, 4.2], [16.7, 5.1]).limits == lim
    rng = np.random.default_rng(5)
    for _ in range(5):
        traj = prob.trajectory(descend(prob, rng))
        row = dynamics_columns(prob, traj, prob.lower_bound)
        assert row["duration_dynamic"] == pytest.approx(polyline_duration(traj.lengths, lim))
        assert row["duration_bound"] == prob.objective_bound == duration_bound(prob.lower_bound, lim)
        assert 0 <= row["gap_dynamic"] == pytest.approx(row["duration_dynamic"] / row["duration_bound"] - 1)
        ev = prob.evaluate(traj)
        assert ev["objective"] == pytest.approx(row["duration_dynamic"], rel=1e-12)
        assert ev["objective_bound"] == row["duration_bound"] <= ev["objective"]


def blend_polyline(V: np.ndarray, frac: float = 0.3, n: int = 25) -> np.ndarray:
    """Every corner of the polyline ``V`` replaced by a densely sampled quadratic Bezier."""
    out = [V[0]]
    for a, c, b in zip(V[:-2], V[1:-1], V[2:], strict=True):
        p0, p2 = c + frac * (a - c), c + frac * (b - c)
        w = np.linspace(0, 1, n)[:, None]
        out.extend((1 - w) ** 2 * p0 + 2 * w * (1 - w) * c + w**2 * p2)
    out.append(V[-1])
    return np.array(out)


def test_smooth_schedules_on_random_blended_paths():
    from framework.motion.dynamics import path_pieces, path_schedule

    rng = np.random.default_rng(21)
    for _ in range(4):
        V = random_path(rng, 5, 3, collinear=0.0)
        q = blend_polyline(V, n=200)
        assert len(path_pieces(q)) == 1  # dense enough: every turn between samples is gentle
        lim = DriveLimits(float(rng.uniform(0.05, 0.2)), float(rng.uniform(0.1, 1.0)))
        df = path_schedule(q, lim, rate=200.0)
        r = schedule_limits_ratio(df, lim)
        assert r["v"] <= 1 + 1e-9 and r["a"] <= 1 + 1e-9
        np.testing.assert_array_equal(df[["l1", "l2", "l3"]].to_numpy()[[0, -1]], q[[0, -1]])
        s_inf = float(np.abs(np.diff(q, axis=0)).max(axis=1).sum())
        assert df.t.iloc[-1] >= duration_bound(s_inf, lim)


def test_plot_schedule(tmp_path):
    from framework.report.figures.schedule import plot_schedule

    lim = DriveLimits(0.1, 0.5)
    out = plot_schedule(polyline_schedule(FIVE, lim, rate=100.0), tmp_path / "s.png", lim, "five")
    assert out.exists() and out.stat().st_size > 1000
