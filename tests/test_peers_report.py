"""The peers report (framework.report.figures.peers) on a tiny synthetic results table, checked by hand."""

from __future__ import annotations

import json
import math

import pandas as pd
import pytest

from framework.report.figures import peers


def _row(seeder, name, pipeline, seed, objective, seeding, refine=0.0, wave=0.09, status="ok", index=0,
         budget=None, progress=None):
    return {
        "scene": "s", "seeder": seeder, "seeder_name": name, "pipeline": pipeline, "seed": seed, "index": index,
        "seeder_params": json.dumps({"time_limit": budget} if budget else {}),
        "status": status, "objective": objective, "objective_bound": 1.0,
        "gap": (objective - 0.0005) / 0.9995 - 1.0 if math.isfinite(objective) else math.nan,
        "seconds_seeding": seeding, "seconds_refine": refine, "seconds_wavefront": wave,
        "cost_progress": json.dumps(progress) if progress else "",
    }


def _table() -> pd.DataFrame:
    rows = []
    for seed, (obj, secs) in enumerate([(1.10, 31.0), (1.05, 32.0), (1.20, 33.0)]):
        rows.append(_row("ompl_rrtstar_30s", "ompl_rrtstar", "none", seed, obj, secs, budget=30,
                         progress=[[0.5, 1.5], [10.0, obj]]))
    rows.append(_row("ompl_bitstar_1s", "ompl_bitstar", "none", 0, 1.02, 2.0, budget=1, status="unsafe"))
    for seed in range(3):
        for i, obj in enumerate([1.002, 1.001]):
            rows.append(_row("wave", "wave", "none", seed, obj, 0.01, index=i))
            rows.append(_row("wave", "wave", "discrete_local", seed, obj - 0.0005, 0.01, refine=0.2, index=i))
        # faster than wave, but its gap (30 %) is worse than RRT*'s
        rows.append(_row("prm", "prm", "none", seed, 1.3, 0.001))
        # faster and better, but one of its runs failed: not a candidate
        rows.append(_row("genetic", "genetic", "none", seed, 1.0 if seed else math.nan, 0.001,
                         status="ok" if seed else "no_trajectory"))
    return pd.DataFrame(rows)


def test_runs_methods_and_ratio_by_hand():
    runs = peers.runs_table(_table())
    w = runs[(runs["seeder"] == "wave") & (runs["pipeline"] == "discrete_local")]
    # best of the run's two trajectories; wall = wavefront + seeding + both refinements
    assert w["objective_gap"].tolist() == pytest.approx([0.0005] * 3)
    assert w["wall_seconds"].tolist() == pytest.approx([0.09 + 0.01 + 0.4] * 3)
    r = runs[runs["seeder"] == "ompl_rrtstar_30s"]
    assert r["wall_seconds"].tolist() == pytest.approx([31.0, 32.0, 33.0])  # no wavefront for a peer
    assert set(r["budget"]) == {30.0}

    methods = peers.methods_table(runs).set_index("method")
    rr = methods.loc["ompl_rrtstar_30s"]
    assert rr["objective_gap_median"] == pytest.approx(0.10) and rr["wall_seconds_median"] == pytest.approx(32.0)
    bit = methods.loc["ompl_bitstar_1s"]
    assert (bit["runs"], bit["failed_runs"], bit["unsafe"]) == (1, 1, 1)  # counted, not scored
    assert math.isnan(bit["objective_gap_median"])
    assert methods.loc["genetic", "failed_runs"] == 1
    assert methods.loc["wave + discrete_local", "kind"] == "ours"

    ratio = peers.ratio_table(runs).iloc[0]
    assert ratio["rrtstar_objective_gap"] == pytest.approx(0.10)
    assert ratio["method"] == "wave"
    assert ratio["objective_gap"] == pytest.approx(0.001)
    assert ratio["wall_seconds"] == pytest.approx(0.1)
    assert ratio["ratio"] == pytest.approx(300.0)


def test_progress_and_files(tmp_path):
    df = _table()
    prog = peers.progress_table(df)
    assert len(prog) == 6 and set(prog["planner"]) == {"RRT*"}
    assert prog["objective_gap"].iloc[0] == pytest.approx(0.5)
    df.to_parquet(tmp_path / "results.parquet", index=False)
    files = peers.write_report(tmp_path)
    names = {p.name for p in files}
    assert {"peers.md", "peers_methods.csv", "peers_ratio.csv", "peers_gap_vs_time.png",
            "peers_cost_progress.png"} <= names
    text = (tmp_path / "peers.md").read_text()
    assert "| s | 10.00 (0 of 3) | 32.0 | wave | 0.10 | 0.100 | 300x |" in text
