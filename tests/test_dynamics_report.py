"""The dynamics report (framework.report.figures.dynamics_report) of a tiny real sweep, checked against its rows."""

from __future__ import annotations

import math
import re
from pathlib import Path

import matplotlib.image as mpimg
import numpy as np
import pandas as pd
import pytest
import yaml

from framework.report.figures import dynamics_report as dyn

from .conftest import DEFAULT

SWEEP = """\
name: dynrep
output: {out}
seeds: [0]
scenes:
  - {{file: {scene}, name: default_L16, set: {{grid.L: 16}}}}
sweep:
  drives.amax: [0.1, 0.5]
seeders:
  - {{name: wave, n: 1}}
  - {{name: genetic, n: 1}}
refiners:
  - []
  - [blend]
executor: {{kind: serial}}
time_limit: 300
"""


@pytest.fixture(scope="module")
def swept(tmp_path_factory) -> Path:
    """Run the sweep once (``tripod run`` writes the report: the rows carry ``drives.amax``)."""
    from framework.report.sweep_outputs import run_sweep

    tmp = tmp_path_factory.mktemp("dynrep")
    src = tmp / "dynrep.yaml"
    src.write_text(SWEEP.format(out=tmp / "out", scene=DEFAULT))
    run_sweep(src, progress=False, log=lambda m: None)
    return tmp / "out"


def _hand_ranks(values: dict[str, float]) -> dict[str, int]:
    """Rank 1 = least; ties share the lower rank."""
    return {k: 1 + sum(w < v for w in values.values()) for k, v in values.items()}


def _by_method(df: pd.DataFrame, value) -> dict[str, float]:
    out = {}
    for (s, p), g in df.groupby(["seeder", "pipeline"]):
        ok = g[g["status"] == "ok"]
        out[s if p == "none" else f"{s} + {p}"] = float(np.median([value(r) for _, r in ok.iterrows()]))
    return out


def test_ranks_and_best_method_match_the_rows(swept):
    df = pd.read_parquet(swept / "results.parquet")
    methods = pd.read_csv(swept / "dynamics_methods.csv")
    text = (swept / "dynamics.md").read_text()
    assert set(df["drives.amax"]) == {0.1, 0.5} and len(methods) == 8
    for amax, g in df.groupby("drives.amax"):
        paper = _by_method(g, lambda r: r["chebyshev_length"] + r["alpha"] * r["euclidean_length"])
        drives = _by_method(g, lambda r: r["duration_dynamic"])
        m = methods[methods["drives.amax"] == amax].set_index("method")
        assert m["rank_paper"].astype(int).to_dict() == _hand_ranks(paper)
        assert m["rank_drives"].astype(int).to_dict() == _hand_ranks(drives)
        ok = g[g["status"] == "ok"]
        for method, v in drives.items():
            assert m.loc[method, "duration_dynamic_median"] == pytest.approx(v, rel=1e-6)
        assert m["gap_dynamic_best"].min() == pytest.approx(ok["gap_dynamic"].min(), rel=1e-6)
        best = min(drives, key=drives.get)
        gap = (drives[best] / float(ok["duration_bound"].iloc[0]) - 1) * 100
        line = next(ln for ln in text.splitlines() if ln.startswith(f"| default_L16, L = 16, amax = {amax:g} |"))
        cells = [c.strip() for c in line.strip("|").split("|")]
        assert cells[1] == best and float(cells[2].split(",")[0]) == pytest.approx(gap, abs=0.006)


def test_unsafe_rows_are_counted_by_hand(swept):
    df = pd.read_parquet(swept / "results.parquet")
    R = float(yaml.safe_load(DEFAULT.read_text())["clearance"])
    traj = df[df["segment_safe"].notna()]
    unsafe = ((~traj["segment_safe"].astype(bool)) | (traj["min_clearance"] < R * (1 - 1e-9))
              | (~traj["certified_safe"].astype(bool)))
    text = (swept / "dynamics.md").read_text()
    m = re.search(r"\*\*Unsafe rows: (\d+)\*\* of (\d+) rows", text)
    assert m and (int(m.group(1)), int(m.group(2))) == (int(unsafe.sum()), len(traj))
    assert f"min_clearance < R {int((traj['min_clearance'] < R * (1 - 1e-9)).sum())}" in text


def test_figures_are_written_and_not_blank(swept):
    for name in ("dynamics_rank.png", "dynamics_gap.png", "dynamics_schedule.png"):
        img = mpimg.imread(swept / "figures" / name)
        assert img.shape[0] > 200 and img.shape[1] > 200
        assert float(img[..., :3].std()) > 0.05, name  # drawn, not one colour
        assert f"(figures/{name})" in (swept / "dynamics.md").read_text()


def test_tripod_figures_rewrites_the_report(swept):
    from framework.cli import main

    for f in ("dynamics.md", "dynamics_methods.csv", "figures/dynamics_schedule.png"):
        (swept / f).unlink()
    assert main(["figures", str(swept)]) == 0
    assert (swept / "dynamics.md").exists() and (swept / "figures" / "dynamics_schedule.png").exists()
    assert (swept / "dynamics_methods.csv").exists()


def test_has_drive_limits():
    assert dyn.has_drive_limits(pd.DataFrame({"drives.amax": [0.1, math.nan]}))
    assert not dyn.has_drive_limits(pd.DataFrame({"drives.amax": [math.nan, math.nan]}))
    assert not dyn.has_drive_limits(pd.DataFrame({"gap": [0.1]}))


def test_goal_checks_pass_and_fail_by_the_numbers():
    rows = pd.DataFrame({"scene": ["d", "n", "t"], "scene_file": ["x/default.yaml", "x/narrow.yaml", "two_rod.yaml"]})
    best = pd.DataFrame({
        "scene": ["d", "d", "n", "t"], "L": [128, 128, 128, 128], "drives.amax": [0.1, 0.5, 0.5, 0.1],
        "best_method": ["a", "b", "c", "d"], "gap_dynamic_median": [0.029, 0.011, 0.005, 0.5],
        "seconds_per_trajectory_median": [1.5, 0.5, 2.5, 0.1]})
    g = dyn.goal_checks(best, rows).set_index("method")
    assert list(g.index) == ["a", "b", "c"]  # no goal on the two-rod scene
    assert g["goal_gap"].tolist() == [0.03, 0.01, 0.01]
    assert g["gap_ok"].tolist() == [True, False, True]
    assert g["seconds_ok"].tolist() == [True, True, False]


def test_goal_checks_pick_the_quickest_method_that_meets_the_gap():
    rows = pd.DataFrame({"scene": ["d"], "scene_file": ["x/default.yaml"]})
    best = pd.DataFrame({"scene": ["d"], "L": [128], "drives.amax": [0.1], "best_method": ["slow"],
                         "gap_dynamic_median": [0.0], "seconds_per_trajectory_median": [12.0]})
    methods = pd.DataFrame({"scene": ["d"] * 3, "L": [128] * 3, "drives.amax": [0.1] * 3,
                            "method": ["slow", "quick", "quicker_but_worse"], "ok_rows": [3, 3, 3],
                            "gap_dynamic_median": [0.0, 0.02, 0.04], "seconds_per_trajectory_median": [12.0, 0.5, 0.1]})
    g = dyn.goal_checks(best, rows, methods).iloc[0]
    assert g["method"] == "quick" and g["gap_ok"] and g["seconds_ok"]
    g = dyn.goal_checks(best, rows, methods.iloc[[0, 2]]).iloc[0]
    assert g["method"] == "slow" and g["gap_ok"] and not g["seconds_ok"]


def _rows(durations: dict[tuple[str, str], list[float]], bound: float, jmax: float | None) -> list[dict]:
    out = []
    for (seeder, pipeline), ds in durations.items():
        for i, d in enumerate(ds):
            out.append({"scene": "s", "scene_file": "scenes/s.yaml", "L": 64, "drives.amax": 0.1,
                        "drives.jmax": math.nan if jmax is None else jmax, "seeder": seeder, "pipeline": pipeline,
                        "status": "ok", "job_id": f"{seeder}{i}", "chebyshev_length": 1.0 + d, "alpha": 0.001,
                        "euclidean_length": 1.0, "gap": 0.1, "segment_safe": True, "certified_safe": True,
                        "min_clearance": 1.0, "duration_dynamic": d, "duration_bound": bound,
                        "gap_dynamic": d / bound - 1, "seconds_per_trajectory": 0.5})
    return out


def test_gap_best_and_the_ocp_columns_by_hand():
    """gap_best is the median duration over the best any row of the group found, minus 1; the
    best table names casadi_time's best method, its gaps and its gain over its input, per
    group, and a jmax group is a group of its own."""
    durs = {("clear", "fir"): [20.0, 22.0, 21.0], ("clear", "fir+casadi_time"): [19.0, 19.5, 21.0],
            ("wave", "none"): [30.0], ("wave", "fir+casadi_time"): [19.8]}
    jerk = {("clear", "fir"): [24.0], ("clear", "fir+casadi_time"): [23.0]}
    rows = dyn.prepare(pd.DataFrame(_rows(durs, 18.0, None) + _rows(jerk, 18.5, 1.0)))
    methods = dyn.methods_table(rows)
    plain = methods[methods["drives.jmax"].isna()].set_index("method")
    assert (plain["duration_found_best"] == 19.0).all()
    assert plain.loc["clear + fir", "gap_best"] == pytest.approx(21.0 / 19.0 - 1)
    assert plain.loc["clear + fir + casadi_time", "gap_best"] == pytest.approx(19.5 / 19.0 - 1)
    assert plain.loc["wave", "gap_best"] == pytest.approx(30.0 / 19.0 - 1)
    best = dyn.best_table(methods)
    assert len(best) == 2
    b = best[best["drives.jmax"].isna()].iloc[0]
    assert b["best_method"] == "clear + fir + casadi_time" and b["ocp_method"] == "clear + fir + casadi_time"
    assert b["ocp_gap_dynamic_median"] == pytest.approx(19.5 / 18.0 - 1)
    assert b["ocp_vs_input"] == pytest.approx(19.5 / 21.0 - 1)
    j = best[best["drives.jmax"] == 1.0].iloc[0]
    assert j["duration_found_best"] == 23.0 and j["ocp_vs_input"] == pytest.approx(23.0 / 24.0 - 1)
    text = dyn.best_markdown(best)
    assert "s, L = 64, amax = 0.1, jmax = 1 |" in text and "jmax = nan" not in text
    assert f"| {100 * (19.5 / 21.0 - 1):.2f} |" in text
    # a group without casadi_time shows dashes
    none = dyn.best_table(dyn.methods_table(rows[rows["pipeline"] != "fir+casadi_time"]))
    assert (none["ocp_method"] == "").all() and none["ocp_vs_input"].isna().all()
    assert "| - | -, - | - |" in dyn.best_markdown(none)
    md = dyn.methods_markdown(methods)
    assert f"| {100 * (21.0 / 19.0 - 1):.2f} |" in md
