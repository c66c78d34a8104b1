"""``tripod plan`` / ``refine`` / ``check`` under drive limits: exact endpoints, the executable
schedule within its limits, the dynamic duration against its certified bound, bad input."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest
import yaml

from framework.cli import main as cli
from framework.problem import load_problem

from .conftest import DEFAULT, ROOT


def _scene(tmp_path, name="drives.yaml", **over) -> str:
    spec = yaml.safe_load(DEFAULT.read_text())
    spec.update(over)
    path = tmp_path / name
    path.write_text(yaml.safe_dump(spec))
    return str(path)


@pytest.mark.parametrize("drives", [{"vmax": 0.05, "amax": 0.5}, {"vmax": 0.05, "amax": 0.5, "jmax": 5.0}])
def test_plan_schedule_is_exact_and_within_limits(tmp_path, capsys, drives):
    scene = _scene(tmp_path, drives=drives)
    out = tmp_path / "traj.csv"
    assert cli(["plan", scene, "--seeder", "wave", "--L", "24", "--seed", "1", "--json",
                "--rate", "500", "--out", str(out)]) == 0
    ev = json.loads(capsys.readouterr().out)
    prob = load_problem(scene, L=24)
    traj = pd.read_csv(out)
    sched = pd.read_csv(tmp_path / "traj_schedule.csv")
    L = traj[["l1", "l2", "l3"]].to_numpy()
    S = sched[["l1", "l2", "l3"]].to_numpy()
    # the first and last rows are the requested lengths (the poses through IK), not the cells
    assert np.allclose(L[0], prob.start_request, atol=1e-12) and np.allclose(L[-1], prob.goal_request, atol=1e-12)
    assert np.allclose(S[0], L[0], atol=1e-12) and np.allclose(S[-1], L[-1], atol=1e-12)
    assert not np.allclose(prob.start_request, prob.grid.lengths(np.array(prob.start)))
    # sampled at 500 Hz, it lasts duration_dynamic, and no drive exceeds vmax or amax
    assert np.allclose(np.diff(sched["t"].to_numpy())[:-1], 1 / 500)
    assert sched["t"].iloc[-1] == pytest.approx(ev["duration_dynamic"], rel=1e-6)
    v = sched[["v1", "v2", "v3"]].abs().to_numpy().max()
    a = sched[["a1", "a2", "a3"]].abs().to_numpy().max()
    assert v <= drives["vmax"] * (1 + 1e-9) and a <= drives["amax"] * (1 + 1e-9)
    assert np.allclose(sched[["v1", "v2", "v3"]].iloc[[0, -1]].to_numpy(), 0, atol=1e-12)  # at rest
    # the bound is certified, and the gap is the ratio to it
    assert ev["duration_bound"] <= ev["duration_dynamic"]
    assert ev["gap_dynamic"] == pytest.approx(ev["duration_dynamic"] / ev["duration_bound"] - 1)
    assert ev["duration_dynamic"] > ev["duration"]  # resting at the corners costs time
    # check accepts the off-grid ends and agrees
    assert cli(["check", scene, str(out), "--L", "24", "--json"]) == 0
    checked = json.loads(capsys.readouterr().out)
    assert checked["endpoints_match"] and checked["segment_safe"]
    assert checked["duration_dynamic"] == pytest.approx(ev["duration_dynamic"], rel=1e-9)  # CSV digits
    assert checked["schedule_duration"] == pytest.approx(sched["t"].iloc[-1], rel=1e-12)


def test_check_reports_the_schedule_of_a_refined_motion(tmp_path, capsys):
    """A duration refiner's motion is in the schedule, not in the trajectory's points:
    ``check`` re-times the points (longer) and reports the schedule beside them as well, with
    its limit ratios; without a schedule it has no such keys."""
    scene = _scene(tmp_path, drives={"vmax": 0.05, "amax": 0.5})
    out = tmp_path / "traj.csv"
    assert cli(["plan", scene, "--seeder", "clear", "--refine", "fir", "--L", "32", "--json",
                "--out", str(out)]) == 0
    ev = json.loads(capsys.readouterr().out)
    assert cli(["check", scene, str(out), "--L", "32", "--json"]) == 0
    checked = json.loads(capsys.readouterr().out)
    assert checked["schedule_duration"] == pytest.approx(ev["duration_dynamic"], rel=1e-6)
    assert checked["schedule_gap_dynamic"] == pytest.approx(ev["gap_dynamic"], abs=1e-6)
    assert checked["duration_dynamic"] >= checked["schedule_duration"] * (1 - 1e-9)
    assert checked["schedule_v_ratio"] <= 1 + 1e-9 and checked["schedule_a_ratio"] <= 1 + 1e-9
    alone = tmp_path / "alone.csv"
    alone.write_text(out.read_text())
    assert cli(["check", scene, str(alone), "--L", "32", "--json"]) == 0
    assert "schedule_duration" not in json.loads(capsys.readouterr().out)


@pytest.mark.parametrize("rate", ["0", "-5", "nan"])
def test_bad_rate_writes_nothing(tmp_path, capsys, rate):
    out = tmp_path / "traj.csv"
    assert cli(["plan", str(DEFAULT), "--seeder", "wave", "--L", "16", "--rate", rate, "--out", str(out)]) == 2
    assert "--rate must be a positive" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("drives, message", [
    ({"vmax": 0.05, "jmax": 5.0}, "jerk limit without an acceleration limit"),
    ({"vmax": 0.05, "amax": 0}, "amax must be a positive"),
    ({"vmax": 0.05, "amax": "fast"}, "amax"),
])
def test_bad_drive_limits_write_nothing(tmp_path, capsys, drives, message):
    scene = _scene(tmp_path, drives=drives)
    out = tmp_path / "out" / "traj.csv"
    assert cli(["plan", scene, "--seeder", "wave", "--L", "16", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and len(err.splitlines()) == 1
    assert not out.parent.exists()


def test_unsafe_connecting_segment_is_an_error(tmp_path, capsys):
    """A requested start that satisfies every constraint but lies in a forbidden cell's voxel:
    the segment to its snapped cell crosses that voxel, so it cannot be executed exactly."""
    spec = yaml.safe_load((ROOT / "experiments/scenes/table1.yaml").read_text())
    spec["start"] = {"lengths": [42.55, 40.0]}  # just left of the blade; its voxel (l1 = 43) is forbidden
    path = tmp_path / "t.yaml"
    path.write_text(yaml.safe_dump(spec))
    out = tmp_path / "out" / "traj.csv"
    assert cli(["plan", str(path), "--seeder", "wave", "--out", str(out)]) == 2
    err = capsys.readouterr().err  # said up front, before any planning
    assert "start: the requested lengths [42.55, 40] lie in a forbidden cell of B" in err
    assert "not segment-safe" in err and err.count("\n") == 1
    assert not out.parent.exists()
    # a row's exact ends meet the same segment test (framework.problem.endpoints)
    from framework.base.errors import TripodError
    from framework.problem.endpoints import attach_endpoints
    from seeders.wave import descend

    prob = load_problem(path)
    traj = prob.trajectory(descend(prob, np.random.default_rng(0)))
    with pytest.raises(TripodError, match="start: the segment from the requested lengths .*not segment-safe"):
        attach_endpoints(prob, traj)
