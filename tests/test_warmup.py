"""Warm-up before a job's timer (``framework.experiment.executors.warm_up``): a seeder whose
first call in a process is slow (as a kernel's compilation is) is not timed out by a time limit
shorter than that first call; the rows and the summary report the warm-up apart. And a sweep
run by ``tripod run`` leaves no leaked semaphore behind."""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest

from framework.base.registry import SEEDERS
from framework.report.sweep_outputs import run_sweep
from seeders.wave import WaveSeeder

from .conftest import DEFAULT, write_tiny_sweep

ROOT = Path(__file__).resolve().parents[1]
COLD = 3.0


class ColdStartSeeder(WaveSeeder):
    """``wave`` whose first call in a process takes ``COLD`` seconds more."""

    name = "cold_start_test"
    _calls: list[float] = []

    def seed(self, problem, n, rng):
        if not ColdStartSeeder._calls:
            time.sleep(COLD)
        ColdStartSeeder._calls.append(time.perf_counter())
        return super().seed(problem, n, rng)


SWEEP = """\
name: cold
output: out
seeds: [0, 1]
scenes:
  - {{file: {scene}, set: {{grid.L: 16}}}}
seeders:
  - {{name: cold_start_test, n: 1}}
refiners: [[]]
executor: {{kind: {kind}, workers: 2}}
time_limit: 2
"""


@pytest.fixture
def cold_seeder():
    if "cold_start_test" not in SEEDERS:
        SEEDERS.register("cold_start_test", ColdStartSeeder)
    ColdStartSeeder._calls.clear()
    yield


@pytest.mark.parametrize("kind", ["serial", "processes"])
def test_first_call_costs_are_not_in_the_time_limit(kind, cold_seeder, tmp_path):
    src = tmp_path / "cold.yaml"
    src.write_text(SWEEP.format(scene=DEFAULT, kind=kind))
    rep = run_sweep(src, progress=False, figures=False, log=lambda m: None)
    df = rep.table
    assert len(df) == 2 and (df["status"] == "ok").all(), df["error"].tolist()
    warm = df.groupby("seed")["seconds_warmup"].first()
    if kind == "serial":  # one process: the first job pays the warm-up, the second does not
        assert warm[0] >= COLD and warm[1] < COLD
    else:  # two workers, one job each: each pays it
        assert (warm >= COLD).all()
    assert (df["seconds_total"] < COLD).all()  # the first call's cost is not in the job's time
    text = (rep.sweep.output / "summary.md").read_text()
    line = next(x for x in text.splitlines() if x.startswith("Warm-up"))
    assert f"{warm.sum():.1f} s in total over 2 jobs" in line


def test_processes_workers_warm_once_and_match_serial(cold_seeder, tmp_path):
    """Four jobs on two long-lived workers: each worker pays the first call's cost once, so
    exactly two jobs report it; the table is the serial executor's."""
    tables = {}
    for kind in ("processes", "serial"):
        src = tmp_path / f"{kind}.yaml"
        text = SWEEP.format(scene=DEFAULT, kind=kind).replace("seeds: [0, 1]", "seeds: [0, 1, 2, 3]")
        if kind == "serial":  # this process may be warm already: the first call then runs timed
            text = text.replace("time_limit: 2", "time_limit: 30")
        src.write_text(text.replace("output: out", f"output: out_{kind}"))
        ColdStartSeeder._calls.clear()
        tables[kind] = run_sweep(src, progress=False, figures=False, log=lambda m: None).table
    df = tables["processes"]
    assert len(df) == 4 and (df["status"] == "ok").all(), df["error"].tolist()
    assert (df["seconds_warmup"] >= COLD).sum() == 2
    cols = ["seed", "chebyshev_length", "objective", "duration", "n_points"]
    pd.testing.assert_frame_equal(df[cols].sort_values("seed").reset_index(drop=True),
                                  tables["serial"][cols].sort_values("seed").reset_index(drop=True))


def test_warmup_limit_is_a_sweep_option(tmp_path):
    from framework.experiment.jobs import expand
    from framework.experiment.schema import load_sweep

    src = write_tiny_sweep(tmp_path)
    src.write_text(src.read_text() + "warmup_limit: 7.5\n")
    sw = load_sweep(src)
    assert sw.warmup_limit == 7.5 and {j.warmup_limit for j in expand(sw)} == {7.5}
    assert sw.describe()["warmup_limit"] == 7.5
    bad = tmp_path / "bad.yaml"
    bad.write_text(src.read_text().replace("warmup_limit: 7.5", "warmup_limit: -1"))
    from framework.base.errors import TripodError

    with pytest.raises(TripodError, match="warmup_limit"):
        load_sweep(bad)


HANG_MODULE = """
import multiprocessing, signal, time
from seeders.wave import WaveSeeder

class HangingSeeder(WaveSeeder):
    name = "hanging_test"

    def seed(self, problem, n, rng):
        if problem.grid.L <= 12:  # the warm-up's dry run: as wave
            return super().seed(problem, n, rng)
        # a lock of the default context, as numba's thread launch made one (a named semaphore
        # under the start method "forkserver", leaked when the child is stopped)
        self.lock = multiprocessing.get_context().RLock()
        signal.signal(signal.SIGALRM, signal.SIG_IGN)  # the child's alarm cannot stop it
        time.sleep(600)
"""

RUNNER = """
import sys
from framework.base.registry import SEEDERS
SEEDERS.register("hanging_test", "hang_mod:HangingSeeder")
from framework.cli import main
if __name__ == "__main__":
    sys.exit(main(["run", sys.argv[1], "--executor", "processes", "--workers", "2"]))
"""


def test_no_leaked_semaphores(tmp_path):
    """``tripod run`` (processes executor, progress bar) in its own process, with a job the
    parent must stop at its time limit: the sweep ends without a leaked semaphore."""
    (tmp_path / "hang_mod.py").write_text(HANG_MODULE)
    (tmp_path / "runner.py").write_text(RUNNER)
    src = write_tiny_sweep(tmp_path)
    text = src.read_text().replace("{name: ompl_rrtstar, n: 1, params: {time_limit: 0.2}}", "{name: hanging_test, n: 1}")
    src.write_text(text.replace("time_limit: 120", "time_limit: 5"))
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(tmp_path), str(ROOT), os.environ.get("PYTHONPATH", "")]))
    r = subprocess.run([sys.executable, str(tmp_path / "runner.py"), str(src)], cwd=tmp_path, env=env,
                       capture_output=True, text=True, timeout=1200)
    assert r.returncode == 0, r.stderr[-2000:]
    assert "leaked semaphore" not in r.stderr, r.stderr[-2000:]
    df = pd.read_parquet(tmp_path / "out" / "results.parquet")
    assert len(df) == 6 and set(df.loc[df["seeder"] == "hanging_test", "status"]) == {"timeout"}
    assert (df.loc[df["seeder"] == "wave", "status"] == "ok").all()
