"""``tripod run | plan | refine | figures | list`` (added to the parser of ``framework.cli``)."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from framework.errors import TripodError


def _refine_specs(text: str | None) -> list[tuple[str, dict]]:
    """``NAME[:k=v...][,NAME...]`` -> [(name, params)]."""
    from framework.registry import parse_spec

    if not text:
        return []
    return [parse_spec(part) for part in text.split(",") if part.strip()]


def _make_refiners(text: str | None) -> list:
    from framework.registry import REFINERS

    return [REFINERS.make(name, **params) for name, params in _refine_specs(text)]


def _schedule_path(out: Path) -> Path:
    return out.with_name(out.stem + "_schedule.csv")


def _write(prob, traj, out: str) -> tuple[Path, Path]:
    from framework.problem import write_trajectory
    from framework.trajectory import drive_schedule

    path = Path(out)
    path.parent.mkdir(parents=True, exist_ok=True)
    write_trajectory(prob, traj, path)
    sched = _schedule_path(path)
    drive_schedule(traj.lengths, prob.vmax).to_csv(sched, index=False, float_format="%.10g")
    return path, sched


def _refine_lines(results) -> list[str]:
    return [f"{r_name}: {r.status} ({r.iterations} iterations, {r.seconds:.3f} s)" + ("" if r.success else " [gave up: input kept]")
            for r_name, r in results]


# --- run -------------------------------------------------------------------------------------


def cmd_run(args) -> int:
    from framework.experiment.runner import run_sweep

    rep = run_sweep(args.sweep, fresh=args.fresh, workers=args.workers, executor=args.executor,
                    progress=not args.no_progress, figures=not args.no_figures)
    df = rep.table
    ok = int((df["status"] == "ok").sum()) if len(df) else 0
    out = rep.sweep.output
    print(f"sweep {rep.sweep.name}: {len(df)} rows ({ok} ok, {len(df) - ok} not ok); "
          f"{rep.ran} jobs run, {rep.skipped} skipped as done; {rep.seconds:.1f} s")
    print(f"wrote {out}/results.parquet, results.csv, summary.md, trajectories/, figures/")
    for line in rep.extras.get("lines", []):
        print(line)
    return 0


# --- plan / refine ----------------------------------------------------------------------------


def cmd_plan(args) -> int:
    from framework.problem import load_problem
    from framework.registry import SEEDERS, parse_spec

    name, params = parse_spec(args.seeder)
    seeder = SEEDERS.make(name, **params)
    refiners = _make_refiners(args.refine)
    prob = load_problem(args.scene, L=args.L)
    if not prob.reachable:
        raise TripodError(prob.unreachable_reason())
    res = seeder(prob, 1, np.random.default_rng(args.seed))
    if not res.trajectories:
        raise TripodError(f"seeder '{name}' found no trajectory from C0 to CK" + (f": {res.reason}" if res.reason else ""))
    header = f"{name}: 1 trajectory in {res.seconds:.3f} s (seed {args.seed})"
    return _refine_and_report(prob, res.trajectories[0], refiners, args, header)


def cmd_refine(args) -> int:
    from framework.problem import load_problem
    from framework.trajectory import read_csv

    refiners = _make_refiners(args.refine)
    if not refiners:
        raise TripodError("--refine: give at least one refiner, e.g. --refine discrete_local")
    prob = load_problem(args.scene, L=args.L)
    traj = read_csv(args.traj, prob.m, prob.grid)
    if traj.m != prob.m:
        raise TripodError(f"trajectory {args.traj}: {traj.m} drives, the scene has {prob.m}")
    before = prob.evaluate(traj, continuous=False)
    header = (f"input: objective {before['objective']:.6g}, Chebyshev {before['chebyshev_length']:.6g}, "
              f"segment-safe {before['segment_safe']}")
    return _refine_and_report(prob, traj, refiners, args, header)


def _refine_and_report(prob, traj, refiners, args, header: str) -> int:
    """Apply the pipeline, write the trajectory and its schedule, print what ``check`` prints."""
    from framework.cli import check_report, emit, format_report
    from optimisers.base import run_pipeline

    out, results = run_pipeline(prob, traj, refiners)
    path, sched = _write(prob, out, args.out)
    ev = check_report(prob, out)
    lines = [header, *_refine_lines([(r.name, x) for r, x in zip(refiners, results, strict=True)])]
    lines += format_report(ev) + [f"wrote {path} and {sched}"]
    emit(ev, args.json, lines)
    return 0


# --- figures / list ---------------------------------------------------------------------------


def cmd_figures(args) -> int:
    import pandas as pd

    from framework.figures.sweep import sweep_figures

    folder = Path(args.results)
    table = folder / "results.parquet"
    if not table.exists():
        raise TripodError(f"{folder}: no results.parquet (run the sweep first: tripod run SWEEP.yaml)")
    df = pd.read_parquet(table)
    made = sweep_figures(df, folder / "figures")
    meta_path = folder / "sweep.json"
    if meta_path.exists():
        meta = json.loads(meta_path.read_text())
        source = folder / meta.get("source", "")
        if meta.get("paper") and source.is_file():
            from framework.experiment.paper import make_paper
            from framework.experiment.schema import load_sweep

            sw = load_sweep(source)
            extras = make_paper(sw, folder, df, log=lambda m: print(m, file=sys.stderr))
            made += [folder / f for f in extras.get("files", [])]
    for p in made:
        print(f"wrote {p}")
    return 0


def cmd_list(args) -> int:
    from framework.cli import emit
    from framework.registry import REFINERS, SEEDERS

    result: dict = {}
    lines: list[str] = []
    for title, reg in (("seeders", SEEDERS), ("refiners", REFINERS)):
        result[title] = {}
        lines.append(f"{title}:")
        for name in reg.names():
            try:
                params = reg.parameters(name)
                cls = reg.get(name)
                doc = (cls.__doc__ or "").strip().splitlines()[0] if cls.__doc__ else ""
                missing, hint = reg.missing(name)
                result[title][name] = {"parameters": params, "doc": doc}
                if missing:
                    hint = hint or "pip install " + " ".join(missing)
                    result[title][name]["unavailable"] = f"needs {', '.join(missing)}: {hint}"
                    lines.append(f"  {name}: (unavailable: needs {', '.join(missing)}; {hint})")
                    continue
                ps = ", ".join(f"{k}={v!r}" for k, v in params.items()) or "(no parameters)"
                lines.append(f"  {name}: {ps}" + (f"  -- {doc}" if doc else ""))
            except TripodError as e:
                result[title][name] = {"error": str(e)}
                lines.append(f"  {name}: (cannot be loaded: {e})")
    emit(result, args.json, lines)
    return 0


def add_commands(sub: argparse._SubParsersAction) -> None:
    r = sub.add_parser("run", help="run a YAML sweep (resumes: finished jobs are skipped)")
    r.add_argument("sweep")
    r.add_argument("--fresh", action="store_true", help="forget finished jobs and start over")
    r.add_argument("--workers", type=int, default=None, help="worker processes (overrides executor.workers)")
    r.add_argument("--executor", choices=("serial", "processes", "dask"), default=None,
                   help="overrides executor.kind of the sweep file")
    r.add_argument("--no-progress", action="store_true", help="no progress bar")
    r.add_argument("--no-figures", action="store_true", help="tables only")
    r.set_defaults(func=cmd_run)

    p = sub.add_parser("plan", help="one trajectory of a scene: seeder, then refiners")
    p.add_argument("scene")
    p.add_argument("--seeder", required=True, help="NAME[:key=value...], e.g. prm:time_limit=2")
    p.add_argument("--refine", default=None, help="NAME[:key=value...][,NAME...], e.g. discrete_local,casadi")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--L", type=int, default=None, help="grid resolution (overrides the scene's grid.L)")
    p.add_argument("--json", action="store_true", help="one JSON object (the keys of tripod check --json)")
    p.add_argument("--out", required=True, help="trajectory CSV; the drive schedule goes beside it (*_schedule.csv)")
    p.set_defaults(func=cmd_plan)

    f = sub.add_parser("refine", help="refine a trajectory CSV that came from anywhere")
    f.add_argument("scene")
    f.add_argument("traj")
    f.add_argument("--refine", required=True, help="NAME[:key=value...][,NAME...]")
    f.add_argument("--L", type=int, default=None)
    f.add_argument("--json", action="store_true")
    f.add_argument("--out", required=True)
    f.set_defaults(func=cmd_refine)

    g = sub.add_parser("figures", help="redraw the figures of a results folder")
    g.add_argument("results")
    g.set_defaults(func=cmd_figures)

    s = sub.add_parser("list", help="registered seeders and refiners with their parameters")
    s.add_argument("--json", action="store_true")
    s.set_defaults(func=cmd_list)
