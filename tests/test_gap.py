"""What ``gap`` measures (docs/method.md, "What gap measures"): no segment-safe path between a
trajectory's own ends reports a negative ``gap``, on the grid or off it, and ``wave`` reports
``gap_grid = 0`` with the requested (off-grid) ends attached, on random scenes."""

from __future__ import annotations

import numpy as np
import pytest

from framework.base.errors import TripodError
from framework.motion.trajectory import Trajectory
from framework.problem.endpoints import attach_endpoints
from tests.program_jobs import random_problem


def _jittered(prob, traj: Trajectory, rng) -> Trajectory:
    """An off-grid variant of a path: interior points moved inside their voxels at random."""
    L = traj.lengths.copy()
    L[1:-1] += rng.uniform(-0.45, 0.45, L[1:-1].shape) * prob.grid.h
    return Trajectory(np.clip(L, prob.grid.lmin, prob.grid.lmax))


@pytest.mark.parametrize("seed", range(8))
def test_no_segment_safe_path_has_a_negative_gap(seed):
    import framework

    prob, rng = random_problem(seed)
    if not prob.reachable:
        pytest.skip("the random ends are not connected")
    checked = 0
    for seeder in ("wave", "clear", "genetic:generations=5"):
        res = framework.plan(prob, seeder, [], n=2, rng=seed)
        for traj in filter(None, res.trajectories):
            try:
                exact = attach_endpoints(prob, traj)
            except TripodError:  # a connector that would leave the allowed cells
                exact = None
            for t in (traj, exact, _jittered(prob, traj, rng)):
                if t is None:
                    continue
                ev = prob.evaluate(t, continuous=False)
                if ev["segment_safe"]:
                    checked += 1
                    assert ev["gap"] >= -1e-12, (seeder, ev["gap"])
                    assert ev["gap_dynamic"] >= -1e-9
                    assert ev["objective"] >= ev["objective_bound"] * (1 - 1e-12)
    assert checked >= 3


@pytest.mark.parametrize("seed", range(6))
def test_wave_has_zero_gap_grid_with_off_grid_ends(seed):
    import framework

    prob, _ = random_problem(seed)
    if not prob.reachable:
        pytest.skip("the random ends are not connected")
    res = framework.plan(prob, "wave", [], n=1, rng=0)
    traj = res.seeds.trajectories[0]  # the seeder's grid path; the row's has the exact ends
    on_grid = prob.evaluate(traj, continuous=False)
    assert on_grid["gap_grid"] == 0.0 and on_grid["gap"] == 0.0
    assert on_grid["lower_bound"] == pytest.approx(prob.lower_bound, rel=1e-15)
    exact = attach_endpoints(prob, traj)
    assert np.array_equal(exact.lengths, res.trajectories[0].lengths)
    assert not np.allclose(exact.lengths[0], traj.lengths[0])  # the ends are off the grid
    ev = prob.evaluate(exact, continuous=False)
    assert ev["gap_grid"] == pytest.approx(0.0, abs=1e-12)
    # the exact-ends bound sits below the grid path's length by at most the two connectors
    conn = np.abs(exact.lengths[0] - traj.lengths[0]).max() + np.abs(exact.lengths[-1] - traj.lengths[-1]).max()
    assert ev["lower_bound"] >= prob.lower_bound - conn - 1e-12
    assert ev["gap"] >= 0.0
