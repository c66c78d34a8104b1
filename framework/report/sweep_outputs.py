"""What ``tripod run`` draws after a sweep: the comparison figures, the paper's Figs. 2-6, 9
and 10 (a sweep with a ``paper:`` block) and the dynamics report (a sweep with drive limits).
``run_sweep`` is ``framework.experiment.runner.run_sweep`` with these outputs."""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from pathlib import Path

import pandas as pd

from framework.experiment.runner import RunReport
from framework.experiment.runner import run_sweep as run_tables
from framework.experiment.schema import Sweep


def run_sweep(sweep: Sweep | str | Path, **kwargs) -> RunReport:
    """Run a sweep (``framework.experiment.runner.run_sweep``), then write its figures and
    reports (``figures=False``: the tables and the dynamics report's tables only)."""
    return run_tables(sweep, outputs=write_outputs, **kwargs)


def write_outputs(sw: Sweep, folder: Path, df: pd.DataFrame, extras: dict, figures: bool,
                  log: Callable = print) -> list[str]:
    """The figures and reports of a finished sweep; returns the files, relative to ``folder``."""
    from framework.report.figures.dynamics_report import write_dynamics_report
    from framework.report.figures.dynamics_tables import has_drive_limits

    files: list[str] = []
    if figures and sw.paper is not None:
        t0 = time.perf_counter()
        files += paper_figures(sw, folder, extras.get("table1"))
        log(f"paper figures: {time.perf_counter() - t0:.1f} s")
    if figures and not df.empty:
        from framework.report.figures.sweep import sweep_figures

        files += [str(p.relative_to(folder)) for p in sweep_figures(df, folder / "figures")]
    if not df.empty and has_drive_limits(df):  # a sweep over drive limits: the dynamics report
        files += [str(p.relative_to(folder)) for p in write_dynamics_report(folder, figures, log)]
    return files


def paper_figures(sw: Sweep, folder: Path, table1=None) -> list[str]:
    """Figs. 9 and 10 of the Table 1 result, and Figs. 2-6 of the paper block's scene."""
    from framework.problem import load_problem
    from framework.report.figures.paper import (
        fig2_workspace,
        fig3_joint_workspace,
        fig4_workpiece,
        fig5_equal_duration,
        fig6_equal_length,
        fig9_family,
        fig10_routes,
    )

    pp = sw.paper
    figs = folder / "figures"
    made: list[Path] = []
    if table1 is not None:
        made += [fig9_family(table1, figs / "fig9_family.png"), fig10_routes(table1, figs / "fig10_routes.png")]
    files: list[str] = []
    if pp is not None and pp.scene:
        prob3 = load_problem(sw.resolve(pp.scene), L=pp.L)
        made += [fig2_workspace(prob3, figs / "fig2_workspace_xyphi.png"),
                 fig3_joint_workspace(prob3, figs / "fig3_workspace_l123.png"),
                 fig4_workpiece(prob3, figs / "fig4_workpiece.png")]
        p5, rows5 = fig5_equal_duration(figs / "fig5_equal_duration.png")
        p6, info6 = fig6_equal_length(figs / "fig6_equal_length.png")
        made += [p5, p6]
        pd.DataFrame(rows5).to_csv(folder / "fig5_paths.csv", index=False, float_format="%.6g")
        (folder / "fig6_numbers.json").write_text(json.dumps(info6, indent=2) + "\n")
        files += ["fig5_paths.csv", "fig6_numbers.json"]
    return [str(p.relative_to(folder)) for p in made] + files
