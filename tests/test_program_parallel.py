"""``tripod program`` planned on worker processes equals the serial run (docs/program.md,
"Planning the moves"): program.json's numbers, the schedule and every move's file."""

from __future__ import annotations

import json

import numpy as np
import pytest

from framework.cli import main
from framework.program.output import write_program
from framework.program.run import solve
from framework.program.spec import load_job
from tests.program_jobs import random_job, write_job

#: program.json's keys that are timings (wall or worker seconds), not results
TIMINGS = {"seconds", "given_planning_seconds", "schedule_seconds", "seconds_per_stage",
           "seconds_per_plan"}


def _run(path, out, **kw) -> dict:
    job = load_job(path)
    res = solve(job, "clear", ["fir"], n=2, rate=200.0, **kw)
    data = write_program(res, out, 200.0)
    return {k: v for k, v in json.loads((out / "program.json").read_text()).items()
            if k not in TIMINGS} | {"_plans": data["plans"]}


@pytest.mark.parametrize("seed, n, order", [(3, 5, "free"), (11, 14, "free"), (5, 6, "fixed")])
def test_processes_equal_serial(seed, n, order, tmp_path):
    rng = np.random.default_rng(seed)
    path = write_job(random_job(rng, n, order=order, L=28, passes=0.4), tmp_path / "job.yaml")
    serial = _run(path, tmp_path / "serial")
    par = _run(path, tmp_path / "par", workers=2, kind="processes")
    assert par == serial
    assert len(serial["moves"]) == n + 1 and serial["given_order_seconds"] > 0
    for name in ["schedule.csv", *[f"moves/move_{k}.csv" for k in range(n + 1)]]:
        assert (tmp_path / "par" / name).read_bytes() == (tmp_path / "serial" / name).read_bytes()


def test_bad_workers_one_line(tmp_path, capsys):
    rng = np.random.default_rng(2)
    path = write_job(random_job(rng, 3, L=16), tmp_path / "job.yaml")
    assert main(["program", str(path), "--out", str(tmp_path / "o"), "--workers", "0"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["tripod: error: --workers must be at least 1, not 0"]
    assert not (tmp_path / "o").exists()


def test_write_csv_equals_pandas(tmp_path):
    """The schedule writer gives pandas' bytes on varied frames (and falls back where it must)."""
    import pandas as pd

    from framework.program.output import write_csv

    rng = np.random.default_rng(7)
    for k in range(6):
        n = int(rng.integers(1, 500))
        df = pd.DataFrame({"t": np.cumsum(rng.exponential(1e-3, n)),
                           "l1": rng.normal(0, 10.0 ** rng.integers(-8, 8), n),
                           "v1": np.where(rng.random(n) < 0.3, -0.0, rng.normal(size=n)),
                           "segment": [f"move {i % 3}" for i in range(n)]})
        if k == 3:
            df.loc[0, "l1"] = np.nan  # pandas writes NaN as ''
        if k == 4:
            df["segment"] = [f"a,{i}" for i in range(n)]  # needs quotes
        if k == 5:
            df["i"] = np.arange(n)  # an integer column
        write_csv(df, tmp_path / "fast.csv")
        df.to_csv(tmp_path / "pandas.csv", index=False, float_format="%.12g")
        assert (tmp_path / "fast.csv").read_bytes() == (tmp_path / "pandas.csv").read_bytes()


@pytest.mark.slow  # a Dask LocalCluster's start-up; the processes executor is tested by default
def test_dask_equals_serial(tmp_path):
    pytest.importorskip("distributed")
    rng = np.random.default_rng(4)
    path = write_job(random_job(rng, 6, L=24), tmp_path / "job.yaml")
    assert _run(path, tmp_path / "dask", workers=2, kind="dask") == _run(path, tmp_path / "serial")
