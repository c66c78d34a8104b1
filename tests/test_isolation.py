"""framework.base.isolation with real processes: no child outlives a stop, a timeout, an exception
or a SIGTERM of ``tripod run`` (serial and processes executors, OMPL jobs running).

Every process a test starts carries a marker in its environment (inherited by all its
descendants, whatever their process group or session); after the run, no live process may
carry it.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import threading
import time
import uuid
from pathlib import Path
from types import SimpleNamespace

import pandas as pd
import pytest

from framework.base import isolation
from framework.experiment.executors import _alarm
from framework.experiment.jobs import JobTimeout

from .conftest import ROOT, TWO_LINK

pytestmark = pytest.mark.skipif(not Path("/proc/self/environ").exists(), reason="needs /proc")

MARK = "TRIPOD_ISOLATION_TEST"
SLEEPER = "import time; time.sleep(120)"
#: a parent that starts a grandchild in its own group (no new session) and sleeps
FAMILY = ("import subprocess, sys, time; "
          f"subprocess.Popen([sys.executable, '-c', {SLEEPER!r}]); time.sleep(120)")


def _marked(mark: str, needle: str | None = None) -> list[int]:
    """Live (non-zombie) processes whose environment holds ``MARK=mark`` (and whose command
    line holds ``needle``)."""
    out = []
    for d in Path("/proc").iterdir():
        if not d.name.isdigit() or int(d.name) == os.getpid():
            continue
        try:
            if f"{MARK}={mark}".encode() not in (d / "environ").read_bytes().split(b"\0"):
                continue
            if (d / "stat").read_text().rsplit(")", 1)[1].split()[0] == "Z":
                continue
            if needle and needle.encode() not in (d / "cmdline").read_bytes():
                continue
        except OSError:  # gone meanwhile, or not ours
            continue
        out.append(int(d.name))
    return out


def _wait_for(fn, timeout: float, what: str):
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        v = fn()
        if v:
            return v
        time.sleep(0.05)
    raise AssertionError(f"timed out waiting for {what}")


def _gone(mark: str, within: float = 3.0) -> list[int]:
    """The marked processes still alive after ``within`` seconds (their killer may be
    reaping them)."""
    t0 = time.monotonic()
    while _marked(mark) and time.monotonic() - t0 < within:
        time.sleep(0.05)
    return _marked(mark)


@pytest.fixture
def mark(monkeypatch):
    m = uuid.uuid4().hex
    monkeypatch.setenv(MARK, m)
    yield m
    for pid in _marked(m):  # never leave anything behind, whatever the test's outcome
        try:
            os.kill(pid, signal.SIGKILL)
        except OSError:
            pass


# --- the runner itself ------------------------------------------------------------------------


def test_stop_ends_the_whole_group(mark):
    before = signal.getsignal(signal.SIGTERM)
    proc = isolation.spawn([sys.executable, "-c", FAMILY])
    _wait_for(lambda: len(_marked(mark)) == 2, 20, "child and grandchild")
    assert os.getpgid(proc.pid) == proc.pid != os.getpgrp()  # its own group
    assert [g.pid for g in isolation.live()] == [proc.pid]
    assert signal.getsignal(signal.SIGTERM) is isolation._on_sigterm  # while a child lives
    isolation.stop(proc, grace=0.5)
    assert proc.returncode == -signal.SIGTERM
    assert _gone(mark) == []
    assert isolation.live() == []
    assert signal.getsignal(signal.SIGTERM) is before  # put back


def test_run_timeout_stops_the_group(mark):
    with pytest.raises(subprocess.TimeoutExpired):
        isolation.run([sys.executable, "-c", FAMILY], timeout=1.5)
    assert _gone(mark) == []
    r = isolation.run([sys.executable, "-c", "print(6 * 7)"], timeout=30)
    assert (r.returncode, r.stdout.strip()) == (0, "42")
    assert isolation.live() == []


def test_sigterm_handler_stops_children_then_raises(mark):
    before = signal.getsignal(signal.SIGTERM)
    proc = isolation.spawn([sys.executable, "-c", FAMILY])
    _wait_for(lambda: len(_marked(mark)) == 2, 20, "child and grandchild")
    with pytest.raises(isolation.Terminated) as e:
        os.kill(os.getpid(), signal.SIGTERM)
        time.sleep(5)  # the handler raises here
    assert e.value.code == 143
    assert proc.poll() is not None and _gone(mark) == []
    assert isolation.live() == [] and signal.getsignal(signal.SIGTERM) is before


def test_alarm_inside_run_jobs_leaves_no_ompl_child(mark):
    import numpy as np

    from framework.motion.objective import PaperObjective
    from framework.space.grid import JointGrid
    from seeders.ompl.jobs import run_jobs
    from seeders.ompl.space import Scene

    free = np.ones((9, 9), bool)
    prob = SimpleNamespace(free=free, start=(0, 0), goal=(8, 8), grid=JointGrid(2, 0.0, 8.0, 8),
                           objective=PaperObjective(0.001))
    job = {"kind": "peer", "scene": Scene.of(prob), "seed": 1, "planner": "RRTstar",
           "time_limit": 60.0}
    seen: list[int] = []
    stop = threading.Event()

    def watch() -> None:  # the planning child was really running when the alarm came
        while not stop.is_set():
            seen.extend(_marked(mark, "_child_main"))
            time.sleep(0.05)

    watcher = threading.Thread(target=watch)
    watcher.start()
    try:
        with pytest.raises(JobTimeout):
            with _alarm(3.0):  # the serial executor's job timeout
                run_jobs([job])
    finally:
        stop.set()
        watcher.join()
    assert seen, "no OMPL child was started"
    assert _gone(mark) == [] and isolation.live() == []


def test_child_dies_with_a_killed_parent(mark):
    # kill -9 of the parent runs no handler: the kernel's parent-death signal ends the child
    child = ("import os, sys, time; from framework.base import isolation; "
             "isolation.die_with_parent(os.getppid()); time.sleep(120)")
    parent = ("import subprocess, sys, time; "
              f"subprocess.Popen([sys.executable, '-c', {child!r}]); time.sleep(120)")
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]))
    proc = isolation.spawn([sys.executable, "-c", parent], env=env)
    try:
        _wait_for(lambda: len(_marked(mark, "die_with_parent")) == 2, 30, "parent and child")
        time.sleep(0.5)  # the child has called prctl
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(10)
        if sys.platform.startswith("linux"):
            assert _gone(mark) == []
    finally:
        isolation.stop(proc, grace=0.0)


# --- tripod run, killed or timed out during an OMPL job ---------------------------------------


def _sweep(tmp_path: Path, executor: str, seeds: list[int], time_limit: float, budget: float) -> Path:
    p = tmp_path / "sweep.yaml"
    p.write_text(textwrap.dedent(f"""
        name: iso
        output: out
        seeds: {seeds}
        scenes: [{{file: {TWO_LINK}, name: two_link_24, set: {{grid.L: 24}}}}]
        seeders: [{{name: ompl_rrtstar, n: 1, params: {{time_limit: {budget}}}}}]
        refiners: [[]]
        executor: {executor}
        time_limit: {time_limit}
        """))
    return p


def _tripod_run(sweep: Path, **kw):
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]))
    cmd = [sys.executable, "-m", "framework.cli", "run", str(sweep), "--no-progress",
           "--no-figures"]
    return subprocess.Popen(cmd, env=env, cwd=sweep.parent, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, start_new_session=True, **kw)


def _terminate_during_ompl(tmp_path: Path, mark: str, executor: str, n_jobs: int) -> None:
    run = _tripod_run(_sweep(tmp_path, executor, list(range(n_jobs)), 300, 120))
    try:
        _wait_for(lambda: len(_marked(mark, "_child_main")) >= n_jobs, 90,
                  f"{n_jobs} OMPL planning children")
        time.sleep(0.5)  # planning, well inside the 120 s budget
        run.send_signal(signal.SIGTERM)
        _, err = run.communicate(timeout=60)
    finally:
        if run.poll() is None:
            os.killpg(run.pid, signal.SIGKILL)
    assert run.returncode == 143, err
    assert _gone(mark) == [], "a child process outlived tripod run"


def test_sigterm_of_tripod_run_serial_leaves_no_child(tmp_path, mark):
    _terminate_during_ompl(tmp_path, mark, "{kind: serial}", 1)


def test_sigterm_of_tripod_run_processes_leaves_no_child(tmp_path, mark):
    # executor children in their own groups, each running an OMPL child in a group of its own
    _terminate_during_ompl(tmp_path, mark, "{kind: processes, workers: 2}", 2)


def _timeout_during_ompl(tmp_path: Path, mark: str, executor: str, n_jobs: int) -> None:
    run = _tripod_run(_sweep(tmp_path, executor, list(range(n_jobs)), 4, 120))
    try:
        # the OMPL children must have started before the jobs' 4 s ran out
        _wait_for(lambda: len(_marked(mark, "_child_main")) >= n_jobs, 60,
                  f"{n_jobs} OMPL planning children")
        _, err = run.communicate(timeout=120)
    finally:
        if run.poll() is None:
            os.killpg(run.pid, signal.SIGKILL)
    assert run.returncode == 0, err
    rows = pd.read_csv(tmp_path / "out" / "results.csv")
    assert len(rows) == n_jobs and (rows["status"] == "timeout").all(), rows[["status", "error"]]
    assert _gone(mark) == [], "a child process outlived its job's timeout"


def test_job_timeout_serial_leaves_no_child(tmp_path, mark):
    _timeout_during_ompl(tmp_path, mark, "{kind: serial}", 1)


@pytest.mark.slow
def test_job_timeout_processes_leaves_no_child(tmp_path, mark):
    _timeout_during_ompl(tmp_path, mark, "{kind: processes, workers: 2}", 2)
