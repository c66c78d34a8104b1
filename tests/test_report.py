"""`tripod report`: a self-contained page whose tables, gap plot and scene views load in a real
headless Chromium without console errors, with plots that are not blank."""

import json
import re
import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from framework.cli import main
from framework.report import browser
from framework.report.html_report import block_mean, joint_figure, pose_figure, write_report
from tests.conftest import SCENES

ROOT = Path(__file__).resolve().parents[1]
needs_chromium = pytest.mark.skipif(browser.find_chromium() is None, reason="no chromium (apt-get install chromium)")


@pytest.fixture(autouse=True)
def _keep_exit(monkeypatch):
    monkeypatch.setenv("TRIPOD_KEEP_EXIT", "1")  # main() leaves by os._exit once OMPL is loaded


@pytest.fixture(scope="module")
def page(tiny_results, tmp_path_factory):
    return write_report(tiny_results, tmp_path_factory.mktemp("report") / "report.html")


def test_block_mean_by_hand():
    free = np.zeros((5, 5, 5), bool)
    free[:2, :2, :2] = True  # one full block
    free[2, 2, 2] = True  # one cell of the next block (1/8)
    vol, s = block_mean(free, target=2)
    assert s == 2 and vol.shape == (2, 2, 2)  # the fifth layer does not fill a block: dropped
    assert vol[0, 0, 0] == 1.0 and vol[1, 1, 1] == 0.125 and vol.sum() == 1.125


def test_page_is_self_contained(page, tiny_results):
    text = page.read_text()
    assert not re.search(r"<script[^>]+src=", text)  # nothing fetched: plotly.js is in the page
    assert "plotly.js v" in text[:200_000] and len(text) > 3_000_000
    ids = re.findall(r'<div id="([\w-]+)" class="plotly-graph-div"', text)
    assert ids == ["gap-time", "joint-0", "pose-0"]
    summary = re.search(r'<table class="sortable" id="summary">.*?</table>', text, re.S).group(0)
    groups = pd.read_parquet(tiny_results / "results.parquet").groupby(["seeder", "pipeline"]).ngroups
    assert groups == 4 and summary.count("<tr>") - 1 == groups  # one row per seeder x pipeline


def test_scene_views_for_two_drive_mechanisms():
    from framework.base.registry import SEEDERS
    from framework.problem import load_problem

    for scene, L, pose in (("two_rod.yaml", 24, True), ("table1.yaml", 50, False)):
        prob = load_problem(SCENES / scene, L=L)
        t = SEEDERS.make("wave")(prob, 1, np.random.default_rng(0)).trajectories[0]
        poses = prob.path_poses(t.lengths) if pose else None
        trajs = [{"label": "wave", "seeder": "wave", "pipeline": "none", "lengths": t.lengths, "poses": poses}]
        jf = joint_figure(prob, trajs)
        assert [tr.type for tr in jf.data] == ["heatmap", "scatter"]
        assert np.allclose(jf.data[1].x, t.lengths[:, 0])
        assert np.array_equal(np.asarray(jf.data[0].z), (~prob.free).T.astype(np.uint8))
        pf = pose_figure(prob, trajs)
        if pose:
            assert [tr.type for tr in pf.data][:2] == ["heatmap", "scatter"] and np.allclose(pf.data[1].y, poses[:, 1])
            robot = {tr.name: tr for tr in pf.data[2:]}  # two rods from their pivots, the tool at C0
            assert set(robot) == {"robot at C0: rods", "robot at C0: base", "robot at C0: tool"}
            rods = np.column_stack([robot["robot at C0: rods"].x, robot["robot at C0: rods"].y]).astype(float)
            ends = rods.reshape(-1, 3, 2)[:, :2]
            assert np.allclose(np.hypot(*(ends[:, 1] - ends[:, 0]).T), prob.start_lengths)
        else:
            assert pf is None


@needs_chromium
def test_page_in_headless_chromium(page):
    with browser.Browser(width=900, height=700) as b:  # software WebGL: fewer pixels, faster
        b.open(page, ready=browser.PLOTS_READY)
        ids = b.evaluate("Array.prototype.map.call(document.querySelectorAll('.js-plotly-plot'), d => d.id)")
        assert ids == ["gap-time", "joint-0", "pose-0"]
        assert b.evaluate("document.querySelector('#joint-0 canvas') !== null")  # the WebGL scene is there
        for i in ids:
            assert browser.colours(b.screenshot(f"#{i}")) > 1, i
        # sorting: click a numeric column twice (ascending, then descending)
        col = b.evaluate("Array.prototype.map.call(document.querySelectorAll('#methods thead th'), "
                         "th => th.textContent).indexOf('objective_gap_median')")
        assert col >= 0
        read = (f"Array.prototype.map.call(document.querySelectorAll('#methods tbody tr'), "
                f"r => parseFloat(r.cells[{col}].textContent))")
        for direction in (1, -1):
            b.evaluate(f"document.querySelectorAll('#methods thead th')[{col}].click()")
            vals = [v for v in b.evaluate(read) if v is not None]
            assert len(vals) >= 3 and vals == sorted(vals, reverse=direction < 0)
        assert b.errors() == []


@needs_chromium
def test_the_browser_check_can_fail(tmp_path):
    bad = tmp_path / "bad.html"
    bad.write_text("<html><body style='margin:0;background:#fff'><div id='blank' style='width:300px;height:200px'>"
                   "</div><script>console.error('planted'); undefinedFunction();</script></body></html>")
    with browser.Browser() as b:
        b.open(bad)
        errs = b.errors()
        assert any("planted" in e for e in errs) and any("undefinedFunction" in e for e in errs)
        assert browser.colours(b.screenshot("#blank")) == 1


def test_missing_table_and_missing_scene(capsys, tmp_path, tiny_results):
    empty = tmp_path / "empty"
    empty.mkdir()
    (empty / "sweep.json").write_text((tiny_results / "sweep.json").read_text())
    assert main(["report", str(empty)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "missing results.parquet" in err[0] and str(empty) in err[0]
    assert not (empty / "report.html").exists()
    # a folder whose sweep file is elsewhere and with no trajectories: tables and notes, no views
    moved = tmp_path / "moved"
    moved.mkdir()
    shutil.copy(tiny_results / "results.parquet", moved)
    meta = json.loads((tiny_results / "sweep.json").read_text())
    (moved / "sweep.json").write_text(json.dumps(meta | {"source": "nowhere/paper.yaml"}))
    assert main(["report", str(moved)]) == 0
    text = (moved / "report.html").read_text()
    assert "could not be rebuilt" in text and 'id="gap-time"' in text and 'id="joint-0"' not in text
    assert len(pd.read_parquet(moved / "results.parquet")) == len(pd.read_parquet(tiny_results / "results.parquet"))


def _views_and_text(path: Path) -> tuple[list[str], str]:
    text = path.read_text()
    return re.findall(r'<div id="([\w-]+)" class="plotly-graph-div"', text), text


def test_a_copied_folder_gives_the_same_page(tiny_results, tmp_path):
    """The folder keeps its scenes (views/, scenes/): a copy elsewhere, whose sweep file
    is not at the recorded place, gives the same page; an old folder without them rebuilds
    the same views from the sweep file."""
    here = write_report(tiny_results, tmp_path / "here.html")
    copy = tmp_path / "else" / "where" / "out"
    shutil.copytree(tiny_results, copy)
    meta = json.loads((copy / "sweep.json").read_text())
    assert not (copy / meta["source"]).exists() and (tiny_results / meta["source"]).exists()
    there = write_report(copy, tmp_path / "there.html")
    ids, text = _views_and_text(here)
    assert ids == ["gap-time", "joint-0", "pose-0"] and _views_and_text(there) == (ids, text)
    old = tiny_results.parent / "old_out"
    shutil.copytree(tiny_results, old, ignore=shutil.ignore_patterns("views", "scenes"))
    assert _views_and_text(write_report(old, tmp_path / "old.html")) == (ids, text)


def test_experiments_with_the_same_B_share_one_copy(tiny_results, tmp_path):
    """Two experiments (a swept value that leaves B alone) draw two views from one copy."""
    two = tmp_path / "two"
    shutil.copytree(tiny_results, two)
    df = pd.read_parquet(two / "results.parquet")
    a, b = df.assign(**{"drives.amax": 0.1}), df.assign(**{"drives.amax": 0.2})
    b["row_id"] = b["row_id"] + "-b"
    for rid in b["row_id"]:
        shutil.copy(two / "trajectories" / f"{rid[:-2]}.csv", two / "trajectories" / f"{rid}.csv")
    pd.concat([a, b], ignore_index=True).to_parquet(two / "results.parquet")
    meta = json.loads((two / "sweep.json").read_text())
    (two / "sweep.json").write_text(json.dumps(meta | {"sweep": {"drives.amax": [0.1, 0.2]}}))
    index = json.loads((two / "views" / "index.json").read_text())
    (entry,) = index.values()
    (two / "views" / "index.json").write_text(json.dumps({"default[drives.amax=0.1]": entry,
                                                          "default[drives.amax=0.2]": entry}))
    ids, text = _views_and_text(write_report(two, tmp_path / "two.html"))
    assert ids == ["gap-time", "joint-0", "pose-0", "joint-1", "pose-1"]
    one = write_report(tiny_results, tmp_path / "one.html").read_text()
    shared = json.loads(re.search(r"var TRIPOD_SHARED = (\{.*?\});</script>", text, re.S).group(1))
    shared_one = json.loads(re.search(r"var TRIPOD_SHARED = (\{.*?\});</script>", one, re.S).group(1))
    assert set(shared) == set(shared_one) and len(shared) >= 4  # B, its grid, the workpiece prism
    assert len(text) - len(one) < 0.1 * len(json.dumps(shared))  # the second copy costs little


def test_pose_view_draws_the_robot_at_its_start_pose(default_problem_24):
    from framework.base.registry import SEEDERS

    prob = default_problem_24
    t = SEEDERS.make("wave")(prob, 1, np.random.default_rng(0)).trajectories[0]
    trajs = [{"label": "wave", "seeder": "wave", "pipeline": "none", "lengths": t.lengths,
              "poses": prob.path_poses(t.lengths)}]
    fig = pose_figure(prob, trajs)
    parts = {tr.name: tr for tr in fig.data if tr.name.startswith("robot at C0")}
    assert set(parts) == {"robot at C0: rods", "robot at C0: platform", "robot at C0: base", "robot at C0: tool"}
    start = prob.path_poses(prob.start_lengths[None, :])[0]
    rods = np.column_stack([parts["robot at C0: rods"].x, parts["robot at C0: rods"].y]).astype(float)
    pieces = rods.reshape(-1, 3, 2)[:, :2]  # base joint, moving end, NaN separator
    assert np.allclose(pieces[:, 0], prob.mechanism.base_points())
    assert np.allclose(np.hypot(*(pieces[:, 1] - pieces[:, 0]).T), prob.start_lengths)  # the rods' lengths are C0
    assert np.allclose(np.asarray(parts["robot at C0: tool"].x, float), start[0])
    z = np.asarray(parts["robot at C0: platform"].z, float)
    assert np.allclose(z, start[2])  # in the plane phi = phi(C0)
