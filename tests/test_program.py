"""``tripod program`` end to end on random jobs (framework/program), its validation and its
interface (docs/program.md)."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

from framework.cli import main
from framework.program import costs as costs_mod
from framework.program import moves as moves_mod
from framework.program.output import write_program
from framework.program.run import nearest_neighbour, solve
from framework.program.spec import load_job
from tests.program_jobs import random_job, write_job


def _solve(path, **kw):
    job = load_job(path)
    return job, solve(job, "clear", ["fir"], **kw)


@pytest.mark.parametrize("seed", range(3))
def test_random_jobs_gap_and_schedule(seed, tmp_path):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(3, 8))
    home = seed != 1
    path = write_job(random_job(rng, n, home=home), tmp_path / "job.yaml")
    job, res = _solve(path, rate=200.0)
    data = write_program(res, tmp_path / "out", 200.0)
    assert data["bound_kind"] == "Held-Karp (exact)"
    assert len(data["moves"]) == (n + 1 if home else n - 1)
    assert sorted(o["stage"] for o in data["order"]) == list(range(n))
    assert data["program_gap"] <= 0.03
    assert data["positioning_seconds"] >= data["positioning_bound"] * (1 - 1e-9)
    for m in data["moves"]:
        assert m["duration"] >= m["bound"] * (1 - 1e-9)
    df = pd.read_csv(tmp_path / "out" / "schedule.csv")
    assert list(df.columns) == ["t", "l1", "l2", "v1", "v2", "a1", "a2", "segment"]
    assert df["t"].iloc[-1] == pytest.approx(data["total_seconds"], abs=1e-9)
    assert data["total_seconds"] == pytest.approx(data["positioning_seconds"] + data["working_seconds"], rel=1e-9)
    dt = np.diff(df["t"])
    assert np.all(dt > 0)
    # uniform at the rate inside a segment, except its last step (to a boundary or the end)
    seg = df["segment"].to_numpy()
    for label in set(seg):
        rows = np.flatnonzero(seg == label)
        steps = np.diff(df["t"].to_numpy()[rows])
        assert np.allclose(steps[:-1], 1 / 200.0, atol=1e-9) and np.all(steps <= 1 / 200.0 + 1e-9)
    assert np.all(dt <= 1 / 200.0 + 1e-9)
    ch = data["checks"]
    assert ch["within_limits"] and ch["rest_at_stage_starts"] and ch["moves_segment_safe"]
    assert ch["stage_start_error"] == 0 and ch["stage_end_error"] == 0
    _stage_samples_on_their_lines(job, data, df)
    assert len(list((tmp_path / "out" / "moves").glob("move_*.csv"))) == len(data["moves"])
    assert (tmp_path / "out" / "order.png").stat().st_size > 1000


def _stage_samples_on_their_lines(job, data, df):
    L = df[["l1", "l2"]].to_numpy()
    for o in data["order"]:
        st = job.stages[o["stage"]]
        a, b = st.entry(o["reversed"]).lengths, st.exit(o["reversed"]).lengths
        rows = L[(df["segment"] == f"stage {o['stage']}").to_numpy()]
        assert len(rows) > 0
        assert np.array_equal(rows[0], a)
        if st.dwell:
            assert np.all(rows == a)
        else:  # on the straight line a -> b
            u = (b - a) / np.linalg.norm(b - a)
            off = (rows - a) - ((rows - a) @ u)[:, None] * u
            assert np.abs(off).max() < 1e-9 * max(1.0, np.abs(b).max())


def test_fixed_order_keeps_the_file_order(tmp_path):
    rng = np.random.default_rng(7)
    path = write_job(random_job(rng, 5, order="fixed", passes=0.8), tmp_path / "job.yaml")
    job, res = _solve(path, given=False)
    assert [i for i, _ in res.tour.steps] == list(range(5))
    assert res.positioning_bound == pytest.approx(res.tour.cost)
    # best directions: no direction choice of the reversible stages gives a lower bound sum
    import itertools

    nn = nearest_neighbour(job, res.arcs, task_space=True)
    assert [i for i, _ in nn.steps] == list(range(5)) and nn.cost >= res.tour.cost * (1 - 1e-12)
    revs = [s.index for s in job.stages if s.reversible]
    for flips in itertools.product((False, True), repeat=len(revs)):
        steps = [(i, dict(zip(revs, flips, strict=True)).get(i, False)) for i in range(5)]
        assert res.arcs.cost(steps) >= res.tour.cost * (1 - 1e-12)


def test_cost_grows_with_wavefronts_and_plans(tmp_path, monkeypatch):
    """One wavefront per distinct target and one plan per distinct move: counted calls."""
    calls = {"wave": 0, "plan": 0}
    real_df, real_plan = costs_mod.distance_field, moves_mod.plan

    def counting_df(*a, **k):
        calls["wave"] += 1
        return real_df(*a, **k)

    def counting_plan(*a, **k):
        calls["plan"] += 1
        return real_plan(*a, **k)

    monkeypatch.setattr(costs_mod, "distance_field", counting_df)
    monkeypatch.setattr(moves_mod, "plan", counting_plan)
    for n in (6, 24):
        calls.update(wave=0, plan=0)
        rng = np.random.default_rng(n)
        path = write_job(random_job(rng, n, L=16, passes=0.2), tmp_path / f"job{n}.yaml")
        job = load_job(path)
        res = solve(job, "wave", [], given=True)
        targets = len({t.lengths.tobytes() for s in job.stages for t in (s.start, s.end)}) + 1
        assert calls["wave"] == len({c for c in res.costs.fields}) <= targets
        assert calls["plan"] <= 2 * (n + 1)  # the chosen tour and the file's order
        assert calls["plan"] == res.planner.plans


def _job_dict(rng):
    return random_job(rng, 4, passes=1.0)


@pytest.mark.parametrize("breaks, message", [
    (lambda j: j["program"]["stages"][2].update(duration=-1.0), "stage 2"),
    (lambda j: j["program"]["stages"][1].update(duration=1e-6), "stage 1.duration"),
    (lambda j: j["program"]["stages"][3].update(speed=2), "stage 3"),
    (lambda j: j["program"]["stages"][0]["start"].update(lengths=[-5.0, 1.0]), "stage 0.start.lengths"),
    (lambda j: j.update(start={"lengths": [1.0, 1.0]}), "has no 'start'"),
])
def test_bad_jobs_one_line_exit_2_nothing_written(breaks, message, tmp_path, capsys):
    job = _job_dict(np.random.default_rng(11))
    job["program"]["stages"][1]["end"]["lengths"] = [job["mechanism"]["lmax"] * 0.9] * 2
    breaks(job)
    path = write_job(job, tmp_path / "job.yaml")
    out = tmp_path / "out"
    code = main(["program", str(path), "--out", str(out), "--seeder", "wave", "--refine", ""])
    err = capsys.readouterr().err.strip()
    assert code == 2
    assert len(err.splitlines()) == 1 and message in err
    assert not out.exists()


def test_forbidden_approach_pose_names_the_stage(tmp_path, capsys):
    job = _job_dict(np.random.default_rng(12))
    shape = job["forbidden"]["shapes"][0]
    k, v = next(iter(shape.items()))
    inside = [(v[0] + v[1]) / 2, (v[2] + v[3]) / 2] if k == "rect" else v[:2]
    job["program"]["stages"][3]["start"]["lengths"] = inside
    path = write_job(job, tmp_path / "job.yaml")
    code = main(["program", str(path), "--out", str(tmp_path / "o"), "--refine", ""])
    err = capsys.readouterr().err
    assert code == 2 and "stage 3.start" in err and not (tmp_path / "o").exists()


def test_cli_writes_the_interface(tmp_path, capsys):
    rng = np.random.default_rng(21)
    path = write_job(random_job(rng, 4, home=False), tmp_path / "job.yaml")
    out = tmp_path / "out"
    assert main(["program", str(path), "--out", str(out), "--rate", "100", "--json"]) == 0
    printed = json.loads(capsys.readouterr().out)
    data = json.loads((out / "program.json").read_text())
    assert printed["order"] == data["order"]
    for key in ("order", "moves", "positioning_seconds", "working_seconds", "total_seconds",
                "positioning_bound", "total_bound", "program_gap", "order_gap", "motion_gap",
                "given_order_seconds", "seconds"):
        assert key in data
    assert set(data["seconds"]) == {"bounds", "order", "planning"}
    assert len(data["moves"]) == 3
    assert {m["from"] for m in data["moves"]} <= {f"stage {i}" for i in range(4)}
    seg = pd.read_csv(out / "schedule.csv")["segment"]
    assert set(seg) == {f"stage {i}" for i in range(4)} | {f"move {k}" for k in range(3)}
    assert data["total_bound"] == pytest.approx(data["positioning_bound"] + data["working_seconds"])


def test_animate_plays_a_whole_job(tmp_path, capsys):
    rng = np.random.default_rng(31)
    path = write_job(random_job(rng, 3), tmp_path / "job.yaml")
    out = tmp_path / "out"
    assert main(["program", str(path), "--out", str(out), "--rate", "50", "--refine", ""]) == 0
    data = json.loads((out / "program.json").read_text())
    capsys.readouterr()
    assert main(["animate", str(path), str(out / "schedule.csv"), "--out", str(tmp_path / "job.png"),
                 "--frames", "4", "--fps", "2"]) == 0
    line = capsys.readouterr().out
    assert f"job {data['total_seconds']:.3f} s" in line
    assert (tmp_path / "job.png").stat().st_size > 1000


@pytest.mark.parametrize("seed", range(2))
def test_certified_job_moves_are_certified(seed, tmp_path):
    """On certified B every positioning move of the whole-job schedule is certified safe."""
    rng = np.random.default_rng(100 + seed)
    job_dict = random_job(rng, 4, L=24)
    job_dict["safety"] = "certified"
    path = write_job(job_dict, tmp_path / "job.yaml")
    job, res = _solve(path, rate=200.0)
    data = write_program(res, tmp_path / "out", 200.0)
    ch = data["checks"]
    assert ch["safety"] == "certified" and ch["certified_safe"] is True
    assert ch["within_limits"] and ch["moves_segment_safe"]
