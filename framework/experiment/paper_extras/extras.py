"""The paper's extras of a sweep with a ``paper:`` block (``experiments/paper.yaml``):
Table 1 (CSV + Markdown) and the comparison table; its figures (Figs. 2-6, 9, 10) are drawn by
``framework.report.sweep_outputs``."""

from __future__ import annotations

import time
from pathlib import Path

import pandas as pd

from framework.experiment.schema import Sweep
from framework.experiment.summary import markdown_table, summarise


def make_paper(sw: Sweep, folder: Path, df: pd.DataFrame, log=print) -> dict:
    """Write the paper block's tables into ``folder``; returns files, notes, lines, timings and
    the Table 1 result (``table1``, for its figures)."""
    pp = sw.paper
    assert pp is not None
    folder = Path(folder)
    out: dict = {"files": [], "notes": [], "lines": [], "timings": {}}
    if pp.table1:
        t0 = time.perf_counter()
        _table1(sw, folder, out)
        out["timings"]["table1"] = time.perf_counter() - t0
    if not df.empty:
        s = summarise(df)
        s.to_csv(folder / "comparison.csv", index=False, float_format="%.6g")
        (folder / "comparison.md").write_text(
            "Every seeder x pipeline on the default scene (objective and gap over the ok rows; time per "
            "trajectory = seeding time / n + refining time).\n\n" + markdown_table(s))
        out["files"] += ["comparison.csv", "comparison.md"]
    log("paper extras: " + ", ".join(f"{k} {v:.1f} s" for k, v in out["timings"].items()))
    return out


def _table1(sw: Sweep, folder: Path, out: dict) -> None:
    from framework.experiment.paper_extras.table1 import table1, table1_markdown
    from framework.problem import load_problem, write_trajectory

    pp = sw.paper
    prob2 = load_problem(sw.resolve(pp.table1))
    res = table1(prob2, pp.family.name, pp.family.n, pp.seed, pp.family.params,
                 pp.refiner.name, pp.refiner.params)
    res.table.to_csv(folder / "table1.csv", index=False, float_format="%.4f")
    md = table1_markdown(res)
    head = (f"Table 1 (scene `{Path(pp.table1).name}`, alpha = {prob2.alpha:g}): {len(res.routes)} "
            f"trajectories from `{pp.family.name}` (half seeded on each side of the obstacle), each "
            f"refined by `{pp.refiner.name}`; the best route of each side.\n\n")
    (folder / "table1.md").write_text(head + md)
    for r, name in ((res.red, "red"), (res.green, "green")):
        if r is not None:
            write_trajectory(prob2, r.refined, folder / f"table1_{name}.csv")
            out["files"].append(f"table1_{name}.csv")
    out["files"] += ["table1.csv", "table1.md"]
    out["notes"] += res.notes
    out["lines"].append("Table 1:\n" + md)
    out["table1"] = res
