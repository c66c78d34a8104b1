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
from framework.viz import browser
from framework.viz.report import block_mean, joint_figure, pose_figure, write_report
from tests.conftest import SCENES

ROOT = Path(__file__).resolve().parents[1]
PAPER = ROOT / "results" / "paper"
needs_chromium = pytest.mark.skipif(browser.find_chromium() is None, reason="no chromium (apt-get install chromium)")


@pytest.fixture(autouse=True)
def _keep_exit(monkeypatch):
    monkeypatch.setenv("TRIPOD_KEEP_EXIT", "1")  # main() leaves by os._exit once OMPL is loaded


@pytest.fixture(scope="module")
def page(tmp_path_factory):
    return write_report(PAPER, tmp_path_factory.mktemp("report") / "report.html")


def test_block_mean_by_hand():
    free = np.zeros((5, 5, 5), bool)
    free[:2, :2, :2] = True  # one full block
    free[2, 2, 2] = True  # one cell of the next block (1/8)
    vol, s = block_mean(free, target=2)
    assert s == 2 and vol.shape == (2, 2, 2)  # the fifth layer does not fill a block: dropped
    assert vol[0, 0, 0] == 1.0 and vol[1, 1, 1] == 0.125 and vol.sum() == 1.125


def test_page_is_self_contained(page):
    text = page.read_text()
    assert not re.search(r"<script[^>]+src=", text)  # nothing fetched: plotly.js is in the page
    assert "plotly.js v" in text[:200_000] and len(text) > 3_000_000
    ids = re.findall(r'<div id="([\w-]+)" class="plotly-graph-div"', text)
    assert ids == ["gap-time", "joint-0", "pose-0"]
    summary = re.search(r'<table class="sortable" id="summary">.*?</table>', text, re.S).group(0)
    assert summary.count("<tr>") - 1 == 27  # one row per seeder x pipeline, and the header


def test_scene_views_for_two_drive_mechanisms():
    from framework.problem import load_problem
    from framework.registry import SEEDERS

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
            assert [tr.type for tr in pf.data] == ["heatmap", "scatter"] and np.allclose(pf.data[1].y, poses[:, 1])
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
            assert len(vals) > 5 and vals == sorted(vals, reverse=direction < 0)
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


def test_missing_table_and_missing_scene(capsys, tmp_path):
    empty = tmp_path / "empty"
    empty.mkdir()
    (empty / "sweep.json").write_text((PAPER / "sweep.json").read_text())
    assert main(["report", str(empty)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "missing results.parquet" in err[0] and str(empty) in err[0]
    assert not (empty / "report.html").exists()
    # a folder whose sweep file is elsewhere and with no trajectories: tables and notes, no views
    moved = tmp_path / "moved"
    moved.mkdir()
    shutil.copy(PAPER / "results.parquet", moved)
    meta = json.loads((PAPER / "sweep.json").read_text())
    (moved / "sweep.json").write_text(json.dumps(meta | {"source": "nowhere/paper.yaml"}))
    assert main(["report", str(moved)]) == 0
    text = (moved / "report.html").read_text()
    assert "could not be rebuilt" in text and 'id="gap-time"' in text and 'id="joint-0"' not in text
    assert len(pd.read_parquet(moved / "results.parquet")) == 114
