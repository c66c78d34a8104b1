"""The experiment harness: sweep validation, resuming after kill -9, failed rows, executors,
and the plan/check/refine CLI."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pandas as pd
import pytest

from framework.base.errors import TripodError
from framework.base.registry import SEEDERS
from framework.cli import main as cli
from framework.experiment import load_sweep
from framework.experiment.store import timing_columns
from framework.planning.seeder import Seeder, SeedResult
from framework.report.sweep_outputs import run_sweep

from .conftest import DEFAULT, ROOT, TWO_LINK


def _write(tmp_path: Path, text: str, name: str = "sweep.yaml") -> Path:
    p = tmp_path / name
    p.write_text(textwrap.dedent(text))
    return p


def _sweep(tmp_path: Path, body: str, name: str = "sweep.yaml") -> Path:
    """A valid two-link sweep with ``body`` appended (later keys of the same name win)."""
    head = f"""
    name: t
    output: out
    seeds: [0]
    scenes: [{TWO_LINK}]
    seeders: [{{name: wave, n: 2}}]
    refiners: [[]]
    """
    return _write(tmp_path, textwrap.dedent(head) + textwrap.dedent(body), name)


# --- validation -------------------------------------------------------------------------------

BAD = [
    ("seeder: []\n", ["unknown key 'seeder'", "did you mean 'seeders'"]),
    ("seeders: [{name: wav, n: 2}]\n", ["seeders[0].name", "unknown seeder 'wav'", "did you mean 'wave'"]),
    ("seeders: [{name: wave, nn: 2}]\n", ["seeders[0]", "unknown key 'nn'", "did you mean 'n'"]),
    ("seeders: [{name: wave, params: {max_attempts: 3}}]\n",
     ["seeders[0].params", "unknown parameter 'max_attempts'", "did you mean 'max_attempts_factor'"]),
    ("seeders: [{name: wave, n: 0}]\n", ["seeders[0]", "n:", "(got 0)"]),
    ("refiners: [[], [discrete_locl]]\n", ["refiners[1][0]", "unknown refiner 'discrete_locl'", "did you mean 'discrete_local'"]),
    ("refiners: [['discrete_local:mod=safe']]\n", ["refiners[0][0]", "unknown parameter 'mod'", "did you mean 'mode'"]),
    ("refiners: [[{name: discrete_local, param: {}}]]\n", ["refiners[0][0]", "unknown key 'param'", "did you mean 'params'"]),
    ("scenes: [no/such/scene.yaml]\n", ["scenes[0]", "scene file not found", "no/such/scene.yaml"]),
    ("scenes: [{fiel: x.yaml}]\n", ["scenes[0]", "unknown key 'fiel'", "did you mean 'file'"]),
    ("sweep: {grid.LL: [32]}\n", ["sweep.grid.LL", "unknown key 'grid.LL'", "did you mean 'L'"]),
    ("sweep: {grid.L: [1]}\n", ["sweep.grid.L", "value 1", "greater than or equal to 2"]),
    ("sweep: {alpha: []}\n", ["sweep", "empty list of values"]),
    ("executor: {kind: threads}\n", ["executor.kind", "'threads'"]),
    ("executor: {kind: serial, address: 'tcp://x:1'}\n", ["executor", "only for kind: dask"]),
    ("time_limit: -1\n", ["time_limit", "(got -1)"]),
    ("seeds: [0, 0]\n", ["seeds", "seeds repeat"]),
    ("paper: {famly: {name: wave}}\n", ["unknown key 'paper.famly'", "did you mean 'family'"]),
]


@pytest.mark.parametrize(("body", "expected"), BAD, ids=[b[0].split(":")[0] + str(i) for i, b in enumerate(BAD)])
def test_bad_sweep_files_are_named_precisely(tmp_path, body, expected):
    path = _sweep(tmp_path, body)
    with pytest.raises(TripodError) as e:
        load_sweep(path)
    msg = str(e.value)
    assert msg.startswith(str(path)), msg
    assert "\n" not in msg
    for part in expected:
        assert part in msg, f"{part!r} not in {msg!r}"


def test_more_bad_files(tmp_path):
    # missing key, not YAML, a scene file with its own error (named with its path)
    p = _write(tmp_path, "name: x\nseeders: [wave]\n")
    with pytest.raises(TripodError, match=r"missing required key 'scenes'"):
        load_sweep(p)
    p = _write(tmp_path, "name: [unclosed\n")
    with pytest.raises(TripodError, match="not valid YAML"):
        load_sweep(p)
    scene = _write(tmp_path, "mechanism: {kind: planar_3rpx}\nstart: {index: [0, 0, 0]}\ngoal: {index: [1, 1, 1]}\n", "bad_scene.yaml")
    p = _sweep(tmp_path, f"scenes: [{scene}]\n")
    with pytest.raises(TripodError) as e:
        load_sweep(p)
    assert "bad_scene.yaml" in str(e.value) and "planar_3rpx" in str(e.value) and "did you mean 'planar_3rpr'" in str(e.value)


def test_validation_runs_before_anything(tmp_path):
    # the second seeder is misspelt: nothing runs, no output folder appears
    p = _sweep(tmp_path, "seeders: [{name: wave, n: 2}, {name: swarn, n: 2}]\n")
    with pytest.raises(TripodError, match="did you mean 'swarm'"):
        run_sweep(p, progress=False, figures=False)
    assert not (tmp_path / "out").exists()
    assert cli(["run", str(p)]) == 2


# --- running --------------------------------------------------------------------------------------


class FailingSeeder(Seeder):
    """A seeder that always raises (a failed run must become rows, not the end of the sweep)."""

    name = "failing_test"

    def seed(self, problem, n, rng) -> SeedResult:
        raise RuntimeError("deliberate failure for the test")


class SleepySeeder(Seeder):
    """Hangs past any small time limit."""

    name = "sleepy_test"

    def seed(self, problem, n, rng) -> SeedResult:
        time.sleep(30)
        return SeedResult([])


class ShortSeeder(Seeder):
    """Finds one trajectory when asked for more."""

    name = "short_test"

    def seed(self, problem, n, rng) -> SeedResult:
        from seeders.wave import descend

        return SeedResult([problem.trajectory(descend(problem, rng))], reason="only one on purpose")


class CrashingSeeder(Seeder):
    """Ends its process at once (outside the warm-up's dry run), as a crash in C code would."""

    name = "crashing_test"

    def seed(self, problem, n, rng) -> SeedResult:
        from framework.experiment.executors import WARM_L

        if problem.grid.L != WARM_L:
            os._exit(3)
        return SeedResult([])


@pytest.fixture()
def test_seeders():
    names = {"failing_test": FailingSeeder, "sleepy_test": SleepySeeder, "short_test": ShortSeeder,
             "crashing_test": CrashingSeeder}
    for name, cls in names.items():
        SEEDERS.register(name, cls)
    yield
    for name in names:
        SEEDERS._entries.pop(name, None)


# the serial executor's variant is slow-marked: the processes one runs by default
@pytest.mark.parametrize("executor", [pytest.param("serial", marks=pytest.mark.slow), "processes"])
def test_failures_and_timeouts_become_rows(tmp_path, test_seeders, executor):
    p = _sweep(tmp_path, """
    seeders: [{name: wave, n: 2}, {name: failing_test, n: 2}, {name: sleepy_test, n: 1}, {name: short_test, n: 3}]
    refiners: [[], [discrete_local]]
    time_limit: 5
    warmup_limit: 3
    """)
    rep = run_sweep(p, executor=executor, workers=2, progress=False, figures=False)
    df = rep.table
    assert len(df) == (2 + 2 + 1 + 3) * 2  # n x pipelines per seeder: no missing row
    by = {s: g for s, g in df.groupby("seeder")}
    assert (by["wave"]["status"] == "ok").all()
    assert (by["failing_test"]["status"] == "error").all()
    assert by["failing_test"]["error"].str.contains("deliberate failure for the test").all()
    assert (by["sleepy_test"]["status"] == "timeout").all()
    assert by["sleepy_test"]["error"].str.contains("timed out after 5 s").all()
    short = by["short_test"]
    assert (short["index"] == 0).sum() == 2 and (short.loc[short["index"] == 0, "status"] == "ok").all()
    assert (short.loc[short["index"] > 0, "status"] == "no_trajectory").all()
    assert short.loc[short["index"] > 0, "error"].str.contains("only one on purpose").all()
    # every ok row has its trajectory CSV, named by the row id
    out = rep.sweep.output
    for rid in df.loc[df["status"] == "ok", "row_id"]:
        assert (out / "trajectories" / f"{rid}.csv").exists()
    assert (out / "results.csv").exists() and (out / "summary.md").exists()
    assert "failing_test" in (out / "summary.md").read_text()


def test_a_dying_worker_gives_error_rows_and_is_replaced(tmp_path, test_seeders):
    """The processes executor: a worker that dies mid-job gives that job error rows, and the
    jobs after it run on a new worker."""
    p = _sweep(tmp_path, """
    seeds: [0, 1, 2]
    seeders: [{name: crashing_test, n: 1}, {name: wave, n: 1}]
    """)
    df = run_sweep(p, executor="processes", workers=2, progress=False, figures=False).table
    by = {s: g for s, g in df.groupby("seeder")}
    assert len(by["crashing_test"]) == 3 and (by["crashing_test"]["status"] == "error").all()
    assert by["crashing_test"]["error"].str.contains("worker process died").all()
    assert len(by["wave"]) == 3 and (by["wave"]["status"] == "ok").all()


def test_rows_carry_the_design_columns(tmp_path):
    p = _sweep(tmp_path, """
    refiners: [[], [discrete_local]]
    sweep: {alpha: [0.0, 0.001], grid.L: [50, 100]}
    """)
    rep = run_sweep(p, progress=False, figures=True)
    df = rep.table
    assert len(df) == 2 * 2 * 2 * 2
    need = ["row_id", "scene", "alpha", "grid.L", "seeder", "pipeline", "seed", "index", "chebyshev_length",
            "euclidean_length", "objective", "duration", "n_points", "reversals", "point_safe", "segment_safe",
            "lower_bound", "gap", "min_clearance", "min_jacobian", "seconds_B", "seconds_seeding",
            "seconds_discrete_local", "status", "error", "deterministic"]
    assert not [c for c in need if c not in df.columns]
    assert df["row_id"].is_unique
    assert set(df["L"]) == {50, 100}
    assert (df["status"] == "ok").all() and (df["gap"] >= -1e-12).all()
    ref = df[df["pipeline"] == "discrete_local"]
    assert (ref["objective"] <= df[df["pipeline"] == "none"]["objective"].to_numpy() + 1e-12).all()
    assert (rep.sweep.output / "figures" / "gap_by_seeder.png").exists()
    # a rerun skips every job and gives the same table
    rep2 = run_sweep(p, progress=False, figures=False)
    assert rep2.ran == 0 and rep2.skipped == rep.jobs
    pd.testing.assert_frame_equal(df.drop(columns=timing_columns(df)), rep2.table.drop(columns=timing_columns(df)))


SLOW_MODULE = '''
import time
from seeders.wave import WaveSeeder

class SlowWave(WaveSeeder):
    name = "slow_wave"

    def seed(self, problem, n, rng):
        time.sleep(0.25)
        return super().seed(problem, n, rng)
'''

RUNNER = '''
import sys
from framework.base.registry import SEEDERS
SEEDERS.register("slow_wave", "slow_mod:SlowWave")
from framework.cli import main
sys.exit(main(["run", sys.argv[1], "--no-progress", "--no-figures"] + sys.argv[2:]))
'''


@pytest.mark.slow  # 14 s: a real sweep killed and resumed
def test_killed_sweep_resumes_without_losing_or_repeating_rows(tmp_path):
    (tmp_path / "slow_mod.py").write_text(SLOW_MODULE)
    (tmp_path / "runner.py").write_text(RUNNER)
    p = _sweep(tmp_path, """
    seeds: [0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11]
    seeders: [{name: slow_wave, n: 2}]
    refiners: [[], [discrete_local]]
    executor: {kind: serial}
    """)
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(tmp_path), str(ROOT), os.environ.get("PYTHONPATH", "")]))
    parts = tmp_path / "out" / "parts"
    proc = subprocess.Popen([sys.executable, str(tmp_path / "runner.py"), str(p)], env=env, cwd=tmp_path,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, start_new_session=True)
    t0 = time.time()
    while time.time() - t0 < 60:
        if parts.exists() and len(list(parts.glob("*.parquet"))) >= 3:
            break
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    before = {f.name: f.stat().st_mtime_ns for f in parts.glob("*.parquet")}
    assert 3 <= len(before) < 12, "the sweep should have been killed in the middle"
    rows_before = pd.concat([pd.read_parquet(parts / f) for f in before])
    # rerun to the end
    r = subprocess.run([sys.executable, str(tmp_path / "runner.py"), str(p)], env=env, cwd=tmp_path,
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert f"{12 - len(before)} jobs run, {len(before)} skipped" in r.stdout
    after = {f.name: f.stat().st_mtime_ns for f in parts.glob("*.parquet")}
    assert all(after[k] == v for k, v in before.items())  # finished jobs were not redone
    df = pd.read_parquet(tmp_path / "out" / "results.parquet")
    assert len(df) == 12 * 2 * 2 and df["row_id"].is_unique  # nothing lost, nothing twice
    assert set(rows_before["row_id"]) <= set(df["row_id"])
    assert sorted(df["seed"].unique()) == list(range(12))
    # --fresh starts over
    r = subprocess.run([sys.executable, str(tmp_path / "runner.py"), str(p), "--fresh"], env=env, cwd=tmp_path,
                       capture_output=True, text=True, timeout=120)
    assert "12 jobs run, 0 skipped" in r.stdout


def test_dask_local_cluster_gives_the_serial_table(tmp_path):
    body = textwrap.dedent("""
    seeds: [0, 1]
    seeders: [{name: wave, n: 2}]
    refiners: [[], [discrete_local]]
    """)
    serial = run_sweep(_sweep(tmp_path, body + "output: out_serial\n", "a.yaml"), progress=False, figures=False)
    dask = run_sweep(_sweep(tmp_path, body + "output: out_dask\nexecutor: {kind: dask, workers: 2, processes: false}\n",
                            "b.yaml"), progress=False, figures=False)
    a, b = serial.table, dask.table
    drop = timing_columns(a)
    assert len(a) == 8
    pd.testing.assert_frame_equal(a.drop(columns=drop), b.drop(columns=drop))


# --- plan / refine / check / list -------------------------------------------------------------


def test_plan_writes_a_trajectory_that_check_accepts(tmp_path, capsys):
    out = tmp_path / "traj.csv"
    assert cli(["plan", str(DEFAULT), "--seeder", "wave", "--refine", "discrete_local", "--L", "24",
                "--seed", "3", "--json", "--out", str(out)]) == 0
    planned = json.loads(capsys.readouterr().out)
    assert out.exists() and (tmp_path / "traj_schedule.csv").exists()
    sched = pd.read_csv(tmp_path / "traj_schedule.csv")
    assert ["t", "l1", "l2", "l3", "v1", "v2", "v3", "a1", "a2", "a3"] == list(sched.columns)
    # the paper's model (no amax): the schedule lasts the paper's duration, and it starts and
    # ends at the requested lengths, which are the trajectory's first and last rows
    assert sched["t"].iloc[-1] == pytest.approx(planned["duration"], rel=1e-9)
    assert planned["duration_dynamic"] == pytest.approx(planned["duration"], rel=1e-12)
    traj = pd.read_csv(out)
    for j in (1, 2, 3):
        assert sched[f"l{j}"].iloc[0] == pytest.approx(traj[f"l{j}"].iloc[0], abs=1e-12)
        assert sched[f"l{j}"].iloc[-1] == pytest.approx(traj[f"l{j}"].iloc[-1], abs=1e-12)
    assert cli(["check", str(DEFAULT), str(out), "--L", "24", "--json"]) == 0
    checked = json.loads(capsys.readouterr().out)
    # plan reports the seconds of each part on its own, then exactly the keys of check
    assert set(planned["seconds"]) == {"seeding", "refining", "wavefront"}
    assert all(v >= 0 for v in planned["seconds"].values())
    assert set(planned) - {"seconds", "refiners"} == set(checked)
    assert checked["segment_safe"] and checked["endpoints_match"]
    assert checked["chebyshev_length"] == pytest.approx(planned["chebyshev_length"])
    # refine the planned trajectory again (a fixed point: nothing gets worse)
    out2 = tmp_path / "refined.csv"
    assert cli(["refine", str(DEFAULT), str(out), "--refine", "discrete_local:mode=safe", "--L", "24",
                "--json", "--out", str(out2)]) == 0
    refined = json.loads(capsys.readouterr().out)
    assert refined["objective"] <= planned["objective"] + 1e-12 and refined["segment_safe"]
    assert refined["seconds"]["seeding"] == 0.0 and refined["seconds"]["refining"] > 0


def test_plan_errors_are_one_line(tmp_path, capsys):
    unreachable = _write(tmp_path, """
    name: walled
    mechanism: {kind: joint_space, m: 2, lmin: 0.0, lmax: 100.0}
    forbidden: {shapes: [{rect: [40.0, 45.0, -1.0, 101.0]}]}
    grid: {L: 50}
    start: {lengths: [10.0, 20.0]}
    goal: {lengths: [70.0, 35.0]}
    """, "walled.yaml")
    assert cli(["plan", str(unreachable), "--seeder", "wave", "--out", str(tmp_path / "x.csv")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "cannot be reached" in err
    assert cli(["plan", str(TWO_LINK), "--seeder", "wave:max_attempts=2", "--out", str(tmp_path / "x.csv")]) == 2
    assert "did you mean 'max_attempts_factor'" in capsys.readouterr().err
    assert cli(["plan", str(TWO_LINK), "--seeder", "wave", "--refine", "discrete_locale", "--out", str(tmp_path / "x.csv")]) == 2
    assert "did you mean 'discrete_local'" in capsys.readouterr().err
    assert not (tmp_path / "x.csv").exists()


def test_list_names_every_registered_method(capsys):
    assert cli(["list", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert "wave" in out["seeders"] and "discrete_local" in out["refiners"]
    assert "max_attempts_factor" in out["seeders"]["wave"]["parameters"]
    assert out["refiners"]["discrete_local"]["parameters"]["mode"] == "safe"


def test_table1_reproduces_the_paper_shape():
    from framework.experiment.paper_extras.table1 import table1
    from framework.problem import load_problem

    prob = load_problem(ROOT / "experiments" / "scenes" / "table1.yaml")
    res = table1(prob, "wave", 4, 0)
    red, green = res.red.metrics, res.green.metrics
    assert red["segment_safe"] and green["segment_safe"]
    assert red["euclidean_length"] == pytest.approx(green["euclidean_length"], rel=1e-3)  # same length
    slower = green["chebyshev_length"] / red["chebyshev_length"] - 1
    assert slower == pytest.approx(0.085, abs=0.005)  # the paper's 8.5 %


@pytest.mark.slow
def test_paper_job(tmp_path):
    """The whole paper job, into a temporary folder (about a minute on 2 cores)."""
    text = (ROOT / "experiments" / "paper.yaml").read_text().replace("../results/paper", str(tmp_path / "paper"))
    text = text.replace("scenes/", str(ROOT / "experiments" / "scenes") + "/")
    p = _write(tmp_path, text, "paper.yaml")
    rep = run_sweep(p, progress=False)
    out = tmp_path / "paper"
    for f in ("results.parquet", "results.csv", "summary.md", "table1.csv", "table1.md", "comparison.md",
              "figures/fig2_workspace_xyphi.png", "figures/fig3_workspace_l123.png", "figures/fig4_workpiece.png",
              "figures/fig5_equal_duration.png", "figures/fig6_equal_length.png", "figures/fig9_family.png",
              "figures/fig10_routes.png", "figures/gap_by_seeder.png", "figures/time_vs_objective.png"):
        assert (out / f).exists(), f
    assert (rep.table["status"] == "ok").mean() > 0.9
