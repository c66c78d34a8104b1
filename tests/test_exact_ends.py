"""Rows carry the exact ends, and the duration refiners time them inside the motion
(docs/dynamics.md, section 5 "Exact endpoints"), on random joint-space scenes with random
off-grid requested ends."""

from __future__ import annotations

import numpy as np
import pytest

import framework
from framework.motion.dynamics import schedule_for
from framework.problem.endpoints import requested_lengths
from framework.problem.evaluate import ends_duration_bound
from tests.program_jobs import random_problem

PIPES = [[], ["fir"], ["discrete_local"], ["fir", "discrete_local"], ["blend"]]


@pytest.mark.parametrize("seed", range(6))
def test_every_row_runs_between_the_requested_lengths(seed):
    prob, _ = random_problem(seed)
    if not prob.reachable:
        pytest.skip("the random ends are not connected")
    res = framework.plan(prob, "clear", PIPES, n=1, rng=seed, continuous=False)
    rs, rg = requested_lengths(prob)
    assert not np.allclose(rs, prob.grid.lengths(np.array(prob.start)))  # off the grid
    by = {}
    for row, traj in zip(res.rows, res.trajectories, strict=True):
        assert row["status"] in ("ok", "refiner_gave_up"), row["error"]
        assert row["segment_safe"] and row["endpoints_match"]
        np.testing.assert_allclose(traj.lengths[[0, -1]], np.stack([rs, rg]), atol=1e-12)
        assert row["duration_bound"] == pytest.approx(ends_duration_bound(prob, traj.lengths), rel=1e-12)
        assert row["duration_dynamic"] >= row["duration_bound"] * (1 - 1e-9)
        by[row["pipeline"]] = row
    # every refiner is never worse than its input as a row measures it (exact ends on both)
    assert by["fir"]["duration_dynamic"] <= by["none"]["duration_dynamic"] * (1 + 1e-12)
    assert by["blend"]["duration_dynamic"] <= by["none"]["duration_dynamic"] * (1 + 1e-12)
    assert by["discrete_local"]["objective"] <= by["none"]["objective"] * (1 + 1e-12)
    assert by["fir+discrete_local"]["objective"] <= by["fir"]["objective"] * (1 + 1e-12)


@pytest.mark.parametrize("seed", range(6))
def test_fir_rests_only_at_the_ends(seed):
    """fir's motion moves at every inner sample: no rest at the requested ends' connectors."""
    prob, _ = random_problem(seed)
    if not prob.reachable:
        pytest.skip("the random ends are not connected")
    res = framework.plan(prob, "wave", [["fir"]], n=1, rng=seed, continuous=False)
    assert res.rows[0]["refine_status"] == "fir=ok"
    traj = res.trajectories[0]
    df = schedule_for(prob, traj, 200.0)
    v = np.abs(df[[f"v{j + 1}" for j in range(prob.m)]].to_numpy()).max(axis=1)
    T = float(df["t"].iloc[-1])
    inner = (df["t"] > 0.02 * T) & (df["t"] < 0.98 * T)
    assert v[0] == 0 and v[-1] == 0
    assert v[inner.to_numpy()].min() > 0


def test_a_grid_refiner_after_exact_ends_is_never_worse():
    """``discrete_local`` on an input that already runs between the requested lengths: its
    result, with the ends attached, is no worse than that input."""
    for seed in range(4):
        prob, _ = random_problem(seed)
        if not prob.reachable:
            continue
        row, best = framework.plan(prob, "wave", ["fir"], n=1, rng=seed, continuous=False).best()
        again = framework.refine_trajectory(prob, best, ["discrete_local"], continuous=False)
        assert again.rows[0]["objective"] <= row["objective"] * (1 + 1e-12)
        np.testing.assert_allclose(again.trajectories[0].lengths[[0, -1]], best.lengths[[0, -1]], atol=1e-12)


@pytest.mark.parametrize("seed", range(3))
def test_rows_carry_the_schedule_limit_ratios(seed):
    """Every row's executed 1 kHz schedule stays within vmax and amax to 1e-9 relative; the
    columns are what ``schedule_limits_ratio`` finds on the written schedule."""
    from framework.motion.sampling import schedule_limits_ratio

    prob, _ = random_problem(seed)
    if not prob.reachable:
        pytest.skip("the random ends are not connected")
    res = framework.plan(prob, "wave", [[], ["fir"], ["blend"]], n=1, rng=seed)
    for row, traj in zip(res.rows, res.trajectories, strict=True):
        assert 0.5 < row["schedule_v_ratio"] <= 1 + 1e-9 and 0.5 < row["schedule_a_ratio"] <= 1 + 1e-9
        assert np.isnan(row["schedule_j_ratio"])  # no jerk limit
        ratio = schedule_limits_ratio(schedule_for(prob, traj, 1000.0), prob.limits)
        assert ratio["v"] == row["schedule_v_ratio"] and ratio["a"] == row["schedule_a_ratio"]


@pytest.mark.parametrize("drives", [{}, {"amax": 0.5}])
def test_seed_columns_are_the_seeds_own(drives):
    """``seed_chebyshev_length`` and ``seed_objective`` are those of the seeder's path itself
    (as ``Problem.evaluate`` measures it), also where the objective is the drives' duration."""
    from tests.conftest import block_problem

    prob = block_problem(16, **drives)
    res = framework.plan(prob, "wave", [[], ["discrete_local"]], n=2, rng=3, continuous=False)
    for row in res.rows:
        ev = prob.evaluate(res.seeds.trajectories[row["index"]], continuous=False)
        assert row["seed_chebyshev_length"] == pytest.approx(ev["chebyshev_length"], rel=1e-12)
        assert row["seed_objective"] == pytest.approx(ev["objective"], rel=1e-12)
