"""Every pipeline's output, under drive limits: the executable schedule (exact endpoints
included) stays within vmax and amax to 1e-9 relative, lasts ``duration_dynamic``, and the
duration is never below its certified bound."""

from __future__ import annotations

import importlib.util

import numpy as np
import pytest

from framework.motion.dynamics import schedule_for
from framework.motion.sampling import schedule_limits_ratio
from framework.planning.pipeline import plan
from framework.problem import load_problem
from framework.problem.endpoints import attach_endpoints

from .conftest import DEFAULT

PIPELINES = [[], ["discrete_local"], ["blend"], ["discrete_local", "blend"], ["fir"], ["discrete_local", "fir"],
             ["fir", ("casadi_time", {"intervals": 60})]]
if importlib.util.find_spec("pydrake") is not None:
    PIPELINES.append(["gcs_corridor"])


@pytest.fixture(scope="module", params=[{"vmax": 0.05, "amax": 0.5}, {"vmax": 0.05, "amax": 0.1, "jmax": 2.0}],
                ids=["trapezoid", "double_s"])
def problem(request):
    return load_problem(DEFAULT, L=20, overrides={"drives": request.param})


@pytest.mark.parametrize("seeder", ["wave", "genetic:generations=5", "turn_wavefront", "clear"])
def test_every_pipeline_schedule_within_limits(problem, seeder):
    res = plan(problem, seeder, PIPELINES, n=1, rng=4)
    limits = problem.objective.limits
    for row, traj in zip(res.rows, res.trajectories, strict=True):
        assert row["status"] in ("ok", "refiner_gave_up"), (row["pipeline"], row["error"])
        assert row["segment_safe"], row["pipeline"]
        assert row["duration_bound"] <= row["duration_dynamic"] * (1 + 1e-12), row["pipeline"]
        full = attach_endpoints(problem, traj)
        df = schedule_for(problem, full, rate=250.0)
        ratio = schedule_limits_ratio(df, limits)
        assert ratio["v"] <= 1 + 1e-9 and ratio["a"] <= 1 + 1e-9, (row["pipeline"], ratio)
        pos = df.filter(regex=r"^l\d+$").to_numpy()
        assert np.allclose(pos[[0, -1]], full.lengths[[0, -1]], atol=1e-12), row["pipeline"]
        assert np.abs(df.filter(regex=r"^v\d+$").to_numpy()[[0, -1]]).max() <= 1e-9 * limits.vmax
        # the schedule of the trajectory as planned (connectors aside) lasts duration_dynamic
        T = schedule_for(problem, traj, rate=250.0)["t"].iloc[-1]
        assert T == pytest.approx(row["duration_dynamic"], rel=1e-5), row["pipeline"]


def test_blend_declines_a_jerk_limit():
    """TOPP-RA does not limit jerk, so under ``jmax`` blend returns its input with the reason."""
    p = load_problem(DEFAULT, L=20, overrides={"drives": {"vmax": 0.05, "amax": 0.1, "jmax": 2.0}})
    res = plan(p, "wave", [["blend"]], n=1, rng=1)
    row = res.rows[0]
    assert row["refine_status"] == "blend=gave_up" and "does not limit jerk" in row["error"]
    assert row["status"] == "refiner_gave_up" and row["segment_safe"]
