"""The paper's extras of a sweep with a ``paper:`` block (``experiments/paper.yaml``):
Table 1 (CSV + Markdown), the comparison table, and Figs. 2-6, 9, 10."""

from __future__ import annotations

import json
import time
from pathlib import Path

import pandas as pd

from framework.experiment.schema import Sweep
from framework.experiment.summary import markdown_table, summarise


def make_paper(sw: Sweep, folder: Path, df: pd.DataFrame, log=print, figures: bool = True) -> dict:
    """Write everything the paper block asks for into ``folder``; returns files, notes, lines."""
    pp = sw.paper
    assert pp is not None
    folder = Path(folder)
    out: dict = {"files": [], "notes": [], "lines": [], "timings": {}}
    if pp.table1:
        t0 = time.perf_counter()
        _table1(sw, folder, figures, out)
        out["timings"]["table1"] = time.perf_counter() - t0
    if figures and pp.scene:
        t0 = time.perf_counter()
        _figures(sw, folder, out)
        out["timings"]["figures"] = time.perf_counter() - t0
    if not df.empty:
        s = summarise(df)
        s.to_csv(folder / "comparison.csv", index=False, float_format="%.6g")
        (folder / "comparison.md").write_text(
            "Every seeder x pipeline on the default scene (objective and gap over the ok rows; time per "
            "trajectory = seeding time / n + refining time).\n\n" + markdown_table(s))
        out["files"] += ["comparison.csv", "comparison.md"]
    log("paper extras: " + ", ".join(f"{k} {v:.1f} s" for k, v in out["timings"].items()))
    return out


def _table1(sw: Sweep, folder: Path, figures: bool, out: dict) -> None:
    from framework.experiment.table1 import table1, table1_markdown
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
    if figures:
        from framework.report.figures.paper import fig9_family, fig10_routes

        figs = folder / "figures"
        out["files"] += [str(p.relative_to(folder)) for p in (fig9_family(res, figs / "fig9_family.png"),
                                                                fig10_routes(res, figs / "fig10_routes.png"))]


def _figures(sw: Sweep, folder: Path, out: dict) -> None:
    from framework.problem import load_problem
    from framework.report.figures.paper import (
        fig2_workspace,
        fig3_joint_workspace,
        fig4_workpiece,
        fig5_equal_duration,
        fig6_equal_length,
    )

    pp = sw.paper
    figs = folder / "figures"
    prob3 = load_problem(sw.resolve(pp.scene), L=pp.L)
    made = [fig2_workspace(prob3, figs / "fig2_workspace_xyphi.png"),
            fig3_joint_workspace(prob3, figs / "fig3_workspace_l123.png"),
            fig4_workpiece(prob3, figs / "fig4_workpiece.png")]
    p5, rows5 = fig5_equal_duration(figs / "fig5_equal_duration.png")
    p6, info6 = fig6_equal_length(figs / "fig6_equal_length.png")
    made += [p5, p6]
    pd.DataFrame(rows5).to_csv(folder / "fig5_paths.csv", index=False, float_format="%.6g")
    (folder / "fig6_numbers.json").write_text(json.dumps(info6, indent=2) + "\n")
    out["files"] += [str(p.relative_to(folder)) for p in made] + ["fig5_paths.csv", "fig6_numbers.json"]
