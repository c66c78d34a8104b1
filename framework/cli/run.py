"""``tripod run`` (a sweep), ``tripod figures`` (redraw a results folder), ``tripod list``."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from framework.base.errors import TripodError
from framework.cli import emit


def cmd_run(args) -> int:
    from framework.report.sweep_outputs import run_sweep

    rep = run_sweep(args.sweep, fresh=args.fresh, workers=args.workers, executor=args.executor,
                    progress=not args.no_progress, figures=not args.no_figures)
    df = rep.table
    ok = int((df["status"] == "ok").sum()) if len(df) else 0
    out = rep.sweep.output
    print(f"sweep {rep.sweep.name}: {len(df)} rows ({ok} ok, {len(df) - ok} not ok); "
          f"{rep.ran} jobs run, {rep.skipped} skipped as done; {rep.seconds:.1f} s")
    print(f"wrote {out}/results.parquet, results.csv, summary.md, trajectories/, figures/")
    if "dynamics.md" in rep.files:
        print(f"wrote {out}/dynamics.md, dynamics_methods.csv (the dynamics report)")
    for line in rep.extras.get("lines", []):
        print(line)
    return 0


def cmd_figures(args) -> int:
    import pandas as pd

    from framework.report.figures.sweep import sweep_figures

    folder = Path(args.results)
    table = folder / "results.parquet"
    if not table.exists():
        raise TripodError(f"{folder}: no results.parquet (run the sweep first: tripod run SWEEP.yaml)")
    df = pd.read_parquet(table)
    made = sweep_figures(df, folder / "figures")
    from framework.report.figures.dynamics_report import write_dynamics_report
    from framework.report.figures.dynamics_tables import has_drive_limits

    if has_drive_limits(df):  # a sweep over drive limits: the dynamics report
        made += write_dynamics_report(folder, log=lambda m: print(m, file=sys.stderr))
    meta_path = folder / "sweep.json"
    if meta_path.exists():
        meta = json.loads(meta_path.read_text())
        source = folder / meta.get("source", "")
        if meta.get("paper") and source.is_file():
            from framework.experiment.paper_extras.extras import make_paper
            from framework.experiment.schema import load_sweep

            sw = load_sweep(source)
            extras = make_paper(sw, folder, df, log=lambda m: print(m, file=sys.stderr))
            made += [folder / f for f in extras.get("files", [])]
    for p in made:
        print(f"wrote {p}")
    return 0


def _describe(reg, name: str) -> tuple[dict, str]:
    params = reg.parameters(name)
    cls = reg.get(name)
    doc = (cls.__doc__ or "").strip().splitlines()[0] if cls.__doc__ else ""
    entry: dict = {"parameters": params, "doc": doc}
    specs = getattr(cls, "specs", None)
    if specs is not None:
        entry["specs"] = {k: bool(getattr(specs, k)) for k in ("on_grid", "deterministic", "anytime")}
    missing, hint = reg.missing(name)
    if missing:  # an optional plug-in whose module is not installed
        hint = hint or "pip install " + " ".join(missing)
        entry["unavailable"] = f"needs {', '.join(missing)}: {hint}"
        return entry, f"  {name}: (unavailable: needs {', '.join(missing)}; {hint})"
    ps = ", ".join(f"{k}={v!r}" for k, v in params.items()) or "(no parameters)"
    return entry, f"  {name}: {ps}" + (f"  -- {doc}" if doc else "")


def cmd_list(args) -> int:
    from framework.base.registry import REFINERS, SEEDERS

    result: dict = {}
    lines: list[str] = []
    for title, reg in (("seeders", SEEDERS), ("refiners", REFINERS)):
        result[title] = {}
        lines.append(f"{title}:")
        for name in reg.names():
            try:
                result[title][name], line = _describe(reg, name)
                lines.append(line)
            except TripodError as e:
                result[title][name] = {"error": str(e)}
                lines.append(f"  {name}: (cannot be loaded: {e})")
    emit(result, args.json, lines)
    return 0


def add_parser(sub: argparse._SubParsersAction) -> None:
    r = sub.add_parser("run", help="run a YAML sweep (resumes: finished jobs are skipped)")
    r.add_argument("sweep")
    r.add_argument("--fresh", action="store_true", help="forget finished jobs and start over")
    r.add_argument("--workers", type=int, default=None, help="worker processes (overrides executor.workers)")
    r.add_argument("--executor", choices=("serial", "processes", "dask"), default=None,
                   help="overrides executor.kind of the sweep file")
    r.add_argument("--no-progress", action="store_true", help="no progress bar")
    r.add_argument("--no-figures", action="store_true", help="tables only")
    r.set_defaults(func=cmd_run)

    g = sub.add_parser("figures", help="redraw the figures of a results folder")
    g.add_argument("results")
    g.set_defaults(func=cmd_figures)

    s = sub.add_parser("list", help="registered seeders and refiners with their parameters")
    s.add_argument("--json", action="store_true")
    s.set_defaults(func=cmd_list)
