"""The command line's contract: ``check`` exits 0 / 1 / 2, ``--L 0`` is rejected, refiners'
messages are printed, start = goal is the one-point move, the sidecar ``TRAJ.meta.json`` and
its warnings, and a database that cannot be written is one line."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml

from framework.cli import main
from framework.problem.sidecar import meta_path, read_meta

from .conftest import DEFAULT, TWO_LINK


def _scene(tmp_path, base=DEFAULT, name="scene.yaml", **over) -> str:
    data = yaml.safe_load(base.read_text())
    data.update(over)
    path = tmp_path / name
    path.write_text(yaml.safe_dump(data))
    return str(path)


def _two_link(tmp_path, rng, name="two.yaml") -> str:
    """A two-drive joint-space scene with random rectangles on the start-goal diagonal."""
    rects = []
    for _ in range(int(rng.integers(1, 4))):  # each holds a point (c, c) of the diagonal
        c, w, h = rng.uniform(25, 75), rng.uniform(2, 6), rng.uniform(2, 6)
        rects.append({"rect": [float(c - w), float(c + w), float(c - h), float(c + h)]})
    L = int(rng.integers(20, 60))
    return _scene(tmp_path, TWO_LINK, name, forbidden={"shapes": rects}, grid={"L": L},
                  start={"lengths": [10.0, 10.0]}, goal={"lengths": [90.0, 90.0]})


def _run(capsys, argv) -> tuple[int, str, str]:
    code = main(argv)
    out, err = capsys.readouterr()
    return code, out, err


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_check_exit_codes(capsys, tmp_path, seed):
    rng = np.random.default_rng(seed)
    scene = _two_link(tmp_path, rng)
    path = tmp_path / "w.csv"
    assert _run(capsys, ["plan", scene, "--seeder", "wave", "--out", str(path)])[0] == 0
    code, out, _ = _run(capsys, ["check", scene, str(path), "--json"])
    ev = json.loads(out)
    assert code == 0 and ev["failed"] == [] and ev["segment_safe"]
    # the straight line from start to goal crosses the rectangles' diagonal band
    line = tmp_path / "line.csv"
    line.write_text("l1,l2\n10,10\n90,90\n")
    code, out, _ = _run(capsys, ["check", scene, str(line), "--json"])
    ev = json.loads(out)
    assert code == 1 and "segment_safe" in ev["failed"] and ev["unsafe_segments"] >= 1
    code, out, _ = _run(capsys, ["check", scene, str(line)])
    assert code == 1 and out.strip().splitlines()[-1].startswith("failed: ") and "segment_safe" in out
    # a path that stops short of the goal
    pd.read_csv(path).iloc[:-3].to_csv(tmp_path / "short.csv", index=False)
    code, out, _ = _run(capsys, ["check", scene, str(tmp_path / "short.csv"), "--json"])
    assert code == 1 and json.loads(out)["failed"] == ["endpoints_match"]


@pytest.mark.parametrize("text, words", [
    ("l1,x\n10,10\n90,90\n", ["missing column", "l2"]),
    ("l1,l2\n10,10\n", ["single point", "start and goal differ"]),
    ("l1,l2\n10,10\n101,90\n", ["row 2, column l1", "outside", "[0, 100]"]),
    ("l1,l2\n-3,10\n90,90\n", ["row 1, column l1", "outside"]),
])
def test_check_bad_input_is_exit_2(capsys, tmp_path, text, words):
    scene = _two_link(tmp_path, np.random.default_rng(5))
    bad = tmp_path / "bad.csv"
    bad.write_text(text)
    code, out, err = _run(capsys, ["check", scene, str(bad)])
    assert code == 2 and out == "" and len(err.strip().splitlines()) == 1
    for w in words:
        assert w in err


def test_grid_mode_clearance_is_a_warning(capsys, tmp_path):
    scene = _scene(tmp_path, clearance=0.05, grid={"L": 16})
    path = tmp_path / "w.csv"
    assert _run(capsys, ["plan", scene, "--seeder", "wave", "--out", str(path)])[0] == 0
    code, out, err = _run(capsys, ["check", scene, str(path), "--json"])
    ev = json.loads(out)
    assert ev["min_clearance"] < 0.05  # wave hugs the obstacle: between the cells it comes closer
    assert code == 0 and ev["failed"] == [] and len(ev["warnings"]) == 1
    assert "warning: min clearance" in err and "< R = 0.05" in err


@pytest.mark.parametrize("cmd", ["plan", "check", "grid", "refine"])
def test_L_zero_is_rejected_like_one(capsys, tmp_path, cmd):
    traj = tmp_path / "t.csv"
    traj.write_text("l1,l2\n10,20\n70,35\n")
    out = tmp_path / "out.csv"
    args = {"plan": ["plan", str(TWO_LINK), "--seeder", "wave", "--out", str(out)],
            "check": ["check", str(TWO_LINK), str(traj)],
            "grid": ["grid", str(TWO_LINK)],
            "refine": ["refine", str(TWO_LINK), str(traj), "--refine", "discrete_local", "--out", str(out)]}[cmd]
    for L, shown in (("0", "got 0"), ("1", "got 1"), ("-5", "got -5")):
        code, stdout, err = _run(capsys, [*args, "--L", L])
        assert code == 2 and "grid.L: must be an integer >= 2" in err and shown in err, err
        assert not out.exists() and stdout == ""


def test_every_refiner_says_why(capsys, tmp_path):
    scene = _scene(tmp_path, grid={"L": 16})  # no drives.amax: fir has nothing to do
    code, out, _ = _run(capsys, ["plan", scene, "--seeder", "wave", "--refine", "fir,discrete_local",
                                 "--out", str(tmp_path / "t.csv")])
    lines = out.splitlines()
    fir = next(ln for ln in lines if ln.startswith("fir: "))
    assert code == 0 and "not_improved" in fir and "acceleration limit" in fir
    assert any(ln.startswith("discrete_local: ") for ln in lines)
    code, out, _ = _run(capsys, ["plan", scene, "--seeder", "wave", "--refine", "fir", "--json",
                                 "--out", str(tmp_path / "t.csv")])
    (st,) = json.loads(out)["refiners"]
    assert st["name"] == "fir" and st["status"] == "not_improved" and "acceleration limit" in st["message"]


def test_start_equal_to_goal_is_one_point(capsys, tmp_path):
    data = yaml.safe_load(DEFAULT.read_text())
    scene = _scene(tmp_path, goal=data["start"], grid={"L": 16}, drives={"vmax": 0.05, "amax": 0.5})
    path = tmp_path / "t.csv"
    code, out, _ = _run(capsys, ["plan", scene, "--seeder", "wave", "--json", "--out", str(path)])
    ev = json.loads(out)
    assert code == 0 and ev["n_points"] == 1 and ev["duration_dynamic"] == 0 and ev["reversals"] == 0
    assert ev["gap"] == 0 and ev["gap_dynamic"] == 0
    assert len(pd.read_csv(path)) == 1 and len(pd.read_csv(tmp_path / "t_schedule.csv")) == 1
    assert _run(capsys, ["check", scene, str(path)])[0] == 0  # one row is fine when start = goal


def test_sidecar_and_its_warnings(capsys, tmp_path):
    rng = np.random.default_rng(7)
    scene = _two_link(tmp_path, rng)
    L = yaml.safe_load(open(scene))["grid"]["L"]
    path = tmp_path / "w.csv"
    assert _run(capsys, ["plan", scene, "--seeder", "wave", "--L", str(L + 4), "--out", str(path)])[0] == 0
    meta = read_meta(path)
    assert meta_path(path).name == "w.meta.json" and meta["L"] == L + 4 and meta["safety"] == "grid"
    assert len(meta["scene_sha256"]) == 64
    assert list(pd.read_csv(path).columns) == ["l1", "l2"]  # the CSV has its columns only
    code_same, _, err = _run(capsys, ["check", scene, str(path), "--L", str(L + 4)])
    assert "warning" not in err
    code, _, err = _run(capsys, ["check", scene, str(path)])  # the scene's own L
    assert f"written at L={L + 4}" in err and f"uses L={L}" in err
    other = _scene(tmp_path, Path(scene), "other.yaml", alpha=0.01)
    code, _, err = _run(capsys, ["check", other, str(path), "--L", str(L + 4)])
    assert "another scene" in err and code == code_same
    meta_path(path).unlink()  # no sidecar: no warning, same exit code
    code, _, err = _run(capsys, ["check", other, str(path)])
    assert "written" not in err and "another scene" not in err
    # the digest leaves grid.L out: the same scene at another L has the same digest
    again = _scene(tmp_path, Path(scene), "again.yaml", grid={"L": L + 4})
    assert _run(capsys, ["plan", again, "--seeder", "wave", "--out", str(path)])[0] == 0
    assert read_meta(path)["scene_sha256"] == meta["scene_sha256"]


def test_export_ompl_unwritable_is_one_line(capsys, tmp_path):
    folder = tmp_path / "res"
    folder.mkdir()
    pd.DataFrame({"scene": ["s"], "seeder": ["wave"], "pipeline": ["none"], "status": ["ok"]}).to_parquet(
        folder / "results.parquet")
    blocker = tmp_path / "file"
    blocker.write_text("x")
    for out in (blocker / "x.db", tmp_path):
        code, stdout, err = _run(capsys, ["export-ompl", str(folder), "--out", str(out)])
        assert code == 2 and len(err.strip().splitlines()) == 1 and "cannot write" in err, err
        assert "Traceback" not in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file", "res"]


def test_animate_warns_on_another_L(capsys, tmp_path):
    scene = _scene(tmp_path, grid={"L": 12})
    path = tmp_path / "a.csv"
    assert _run(capsys, ["plan", scene, "--seeder", "wave", "--out", str(path)])[0] == 0
    code, _, err = _run(capsys, ["animate", scene, str(path), "--L", "14", "--frames", "2",
                                 "--out", str(tmp_path / "strip.png")])
    assert code == 0 and "written at L=12" in err and "uses L=14" in err
    assert (tmp_path / "strip.png").stat().st_size > 0
