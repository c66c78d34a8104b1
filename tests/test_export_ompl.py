"""`tripod export-ompl`: OMPL's own parser reads the logs, the database holds one run per row
of results.parquet with the same values, and Planner Arena loads it."""

import json
import math
import os
import shutil
import sqlite3
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from framework.cli import main
from framework.report.export_ompl import export_ompl, planner_name

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def failing_results(tiny_results, tmp_path_factory):
    """The tiny sweep's folder plus the rows of one job that timed out and one that failed
    (no trajectory: their metric columns are NaN)."""
    from framework.experiment.jobs import expand, failed_rows
    from framework.experiment.schema import load_sweep
    from framework.experiment.store import order_columns

    meta = json.loads((tiny_results / "sweep.json").read_text())
    job = expand(load_sweep(tiny_results / meta["source"]))[0]
    bad = [dict(r, row_id=r["row_id"] + f"-{status}", seed=7 + k) for k, status in enumerate(("timeout", "error"))
           for r in failed_rows(job, status, f"{status} on purpose")]
    df = pd.read_parquet(tiny_results / "results.parquet")
    out = tmp_path_factory.mktemp("failing")
    both = pd.concat([df, pd.DataFrame(bad)], ignore_index=True)
    order_columns(both).to_parquet(out / "results.parquet")
    (out / "sweep.json").write_text(json.dumps(meta))
    return out


@pytest.fixture(scope="module")
def swept_results(tiny_results, tmp_path_factory):
    """A results folder with a swept key (two values of grid.L) made of the tiny sweep's rows."""
    df = pd.read_parquet(tiny_results / "results.parquet")
    a, b = df.copy(), df.copy()
    a["grid.L"], b["grid.L"] = 64, 128
    b["objective"] = b["objective"] + 1.0  # tell the two experiments apart
    out = tmp_path_factory.mktemp("swept")
    pd.concat([a, b], ignore_index=True).to_parquet(out / "results.parquet")
    meta = json.loads((tiny_results / "sweep.json").read_text())
    meta["sweep"] = {"grid.L": [64, 128]}
    (out / "sweep.json").write_text(json.dumps(meta))
    return out


def _db_runs(db: Path) -> pd.DataFrame:
    with sqlite3.connect(db) as c:
        return pd.read_sql_query(
            "SELECT experiments.name AS experiment, plannerConfigs.name AS planner, runs.* FROM runs "
            "JOIN experiments ON runs.experimentid = experiments.id "
            "JOIN plannerConfigs ON runs.plannerid = plannerConfigs.id", c)


def _same(a, b) -> bool:
    a = None if a is None or (isinstance(a, float) and math.isnan(a)) else a
    b = None if b is None or (isinstance(b, float) and math.isnan(b)) else b
    if a is None or b is None:
        return a is None and b is None
    return math.isclose(float(a), float(b), rel_tol=1e-12, abs_tol=1e-15)


def test_results_round_trip(tmp_path, failing_results):
    db = tmp_path / "bench.db"
    r = export_ompl(failing_results, db)
    df = pd.read_parquet(failing_results / "results.parquet")
    runs = _db_runs(db)
    assert len(runs) == len(df) == r["runs"]  # one run per row
    assert runs["experiment"].unique().tolist() == ["default"]
    assert runs["planner"].nunique() == df.groupby(["seeder", "pipeline"]).ngroups == 4
    df = df.assign(planner=[planner_name(s, p) for s, p in zip(df["seeder"], df["pipeline"], strict=True)])
    merged = runs.merge(df, left_on=["planner", "seed", "trajectory"], right_on=["planner", "seed", "index"],
                        how="inner", validate="one_to_one", suffixes=("_db", ""))
    assert len(merged) == len(df)
    for db_col, col in [("best_cost", "objective"), ("gap_db", "gap"), ("chebyshev_length_db", "chebyshev_length"),
                        ("euclidean_length_db", "euclidean_length"), ("time", "seconds_per_trajectory")]:
        assert all(_same(a, b) for a, b in zip(merged[db_col], merged[col], strict=True)), col
    assert (merged["solved"].astype(bool) == (merged["status"] == "ok")).all()
    failed = merged["status"].isin(["timeout", "error"])
    assert failed.sum() == 2 * 2 * 2 and merged.loc[failed, "segment_safe"].isna().all()
    # a row without a trajectory is not segment-safe (bool(nan) would say it is)
    assert (merged.loc[failed, "segment_safe_db"] == 0).all()
    assert (merged.loc[~failed, "segment_safe_db"].astype(bool) == merged.loc[~failed, "segment_safe"].astype(bool)).all()
    assert not merged.loc[failed, "solved"].astype(bool).any() and merged.loc[~failed, "solved"].astype(bool).all()
    # the peers' best cost over time goes to the progress table, as OMPL's RRT* reports it
    with sqlite3.connect(db) as c:
        prog = pd.read_sql_query("SELECT * FROM progress", c)
        views = {n for (n,) in c.execute("SELECT name FROM sqlite_master WHERE type='view'")}
    assert len(prog) > 0 and {"time", "best_cost"} <= set(prog.columns)
    assert set(runs.loc[runs["id"].isin(prog["runid"]), "planner"].str.split(" ").str[0]) <= {
        "ompl_rrtstar", "ompl_bitstar", "ompl_aorrtc", "ompl_prmstar"}
    assert {"bestPlannerConfigs", "bestPlannerConfigsPerExperiment"} <= views


def _read_benchmark_log(db: Path, log: Path) -> None:
    """OMPL's ``ompl.tools.readBenchmarkLog`` in a child process (a test process that has
    loaded OMPL's bindings cannot run ``tripod`` commands any more: ``main`` ends by os._exit)."""
    code = "import sys; from ompl.tools import readBenchmarkLog; readBenchmarkLog(sys.argv[1], [sys.argv[2]], False)"
    subprocess.run([sys.executable, "-c", code, str(db), str(log)], check=True, capture_output=True, timeout=300)


def test_each_log_parses_with_ompls_parser(tmp_path, swept_results):
    r = export_ompl(swept_results, tmp_path / "b.db")
    logs = sorted(Path(r["logs"]).glob("*.log"))
    assert len(logs) == r["experiments"] == 2
    for log in logs:  # afresh, one file at a time, into a database of its own
        db = tmp_path / (log.stem + ".db")
        _read_benchmark_log(db, log)
        with sqlite3.connect(db) as c:
            (n_exp,) = c.execute("SELECT COUNT(*) FROM experiments").fetchone()
            (n_runs,) = c.execute("SELECT COUNT(*) FROM runs").fetchone()
            cols = {row[1] for row in c.execute("PRAGMA table_info(experiments)")}
        assert n_exp == 1 and n_runs == r["runs"] // 2
        assert "grid_L" in cols  # the swept value is an experiment property


def test_swept_values_are_experiments(tmp_path, swept_results):
    db = tmp_path / "b.db"
    export_ompl(swept_results, db)
    runs = _db_runs(db)
    with sqlite3.connect(db) as c:
        exps = pd.read_sql_query("SELECT name, grid_L FROM experiments", c)
    assert sorted(exps["grid_L"]) == [64, 128]
    src = pd.read_parquet(swept_results / "results.parquet")
    for name, L in zip(exps["name"], exps["grid_L"], strict=True):
        assert name == f"default[grid.L={L}]"
        want = src.loc[src["grid.L"] == L, "objective"].sort_values().to_numpy()
        got = runs.loc[runs["experiment"] == name, "best_cost"].sort_values().to_numpy()
        assert np.allclose(got, want, rtol=1e-12)


def test_planner_arena_loads_it(tmp_path, tiny_results):
    pa = pytest.importorskip("plannerarena.database")
    db = tmp_path / "bench.db"
    export_ompl(tiny_results, db)
    data = pa.load_database(db)
    assert data["runs"].height == len(pd.read_parquet(tiny_results / "results.parquet"))
    assert data["problem_names"] == ["default"]
    assert {"time", "solved", "best cost", "gap", "segment safe"} <= set(data["attributes"])


def test_cli_and_missing_table(capsys, tmp_path, monkeypatch, tiny_results):
    monkeypatch.setenv("TRIPOD_KEEP_EXIT", "1")  # main() leaves by os._exit once OMPL is loaded
    db = tmp_path / "x.db"
    assert main(["export-ompl", str(tiny_results), "--out", str(db)]) == 0
    n = len(pd.read_parquet(tiny_results / "results.parquet"))
    assert f"{n} runs" in capsys.readouterr().out and db.exists()
    empty = tmp_path / "empty"
    shutil.copytree(tiny_results / "figures", empty / "figures")
    out = tmp_path / "y.db"
    assert main(["export-ompl", str(empty), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "missing results.parquet" in err[0] and str(empty) in err[0]
    assert not out.exists() and not (tmp_path / "y_logs").exists()


def test_ompl_stays_out_of_this_process(tmp_path, tiny_results):
    """In a fresh process: the export leaves OMPL's bindings unloaded (the parser runs aside)."""
    code = ("import sys; from framework.report.export_ompl import export_ompl; "
            f"export_ompl({str(tiny_results)!r}, {str(tmp_path / 'b.db')!r}); assert 'ompl' not in sys.modules")
    subprocess.run([sys.executable, "-c", code], check=True, cwd=ROOT, timeout=300,
                   env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert (tmp_path / "b.db").exists()
