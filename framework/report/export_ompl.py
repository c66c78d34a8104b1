"""``tripod export-ompl``: a sweep as an OMPL benchmark log and, through OMPL's own parser
(``ompl.tools.readBenchmarkLog``), the SQLite database that Planner Arena opens.

The log follows the grammar of OMPL's ``doc/markdown/benchmark.md`` (what
``Benchmark::saveResultsToStream`` writes): one experiment per scene and swept values (the
swept values as experiment properties), one planner per seeder x pipeline, one run per row of
``results.parquet``. Run properties: ``time`` (the row's seconds per trajectory: seeding time
/ n + its refining), ``solved`` (status ok: segment-safe and joining C0 and CK), ``best cost``
(the objective F), ``gap``, ``chebyshev length``, ``euclidean length``, ``segment_safe``, and
``seed`` and ``trajectory`` (the row's index in its job), which identify the row. A peer's
best cost over time goes into the progress table. See docs/look.md.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import re
import subprocess
import sys
from datetime import UTC, datetime
from pathlib import Path

import numpy as np
import pandas as pd

from framework.base.errors import TripodError
from framework.experiment.results import Results, load_results
from framework.experiment.rows import flag_value

#: (OMPL property name with its type, column of results.parquet or a function of the rows)
RUN_PROPERTIES = [
    ("time REAL", "seconds_per_trajectory"),
    ("solved BOOLEAN", lambda g: (g["status"] == "ok").to_numpy()),
    ("best cost REAL", "objective"),
    ("gap REAL", "gap"),
    ("chebyshev length REAL", "chebyshev_length"),
    ("euclidean length REAL", "euclidean_length"),
    ("segment_safe BOOLEAN", "segment_safe"),
    ("seed INTEGER", "seed"),
    ("trajectory INTEGER", "index"),
]


def planner_name(seeder: str, pipeline: str) -> str:
    """``seeder`` for the seeds as they are, else ``seeder + refiner + ...``."""
    return seeder if pipeline == "none" else f"{seeder} + {pipeline.replace('+', ' + ')}"


def _value(v, kind: str) -> str:
    if kind == "BOOLEAN":  # a row without the value (timed out, failed) is not true
        return "1" if flag_value(v) else "0"
    if v is None or (isinstance(v, (float, np.floating)) and not math.isfinite(float(v))):
        return "nan"
    if pd.isna(v):
        return "nan"
    if kind == "INTEGER":
        return str(int(v))
    return repr(float(v))


def _column(g: pd.DataFrame, src) -> np.ndarray:
    if callable(src):
        return np.asarray(src(g))
    return g[src].to_numpy() if src in g.columns else np.full(len(g), np.nan)


def _sql_name(key: str) -> str:
    """A swept key as a column name the parser can add (``grid.L`` -> ``grid_L``)."""
    return re.sub(r"\W", "_", key)


def _sql_type(values) -> str:
    vals = [v for v in values if not pd.isna(v)]
    if vals and all(isinstance(v, (int, np.integer)) or (isinstance(v, float) and v.is_integer()) for v in vals):
        return "INTEGER"
    if vals and all(isinstance(v, (int, float, np.number)) for v in vals):
        return "REAL"
    return "VARCHAR(512)"


def _planner_block(name: str, g: pd.DataFrame) -> list[str]:
    first = g.iloc[0]
    common = {"seeder": first.get("seeder_name", first["seeder"]), "pipeline": first["pipeline"],
              "params": first.get("seeder_params", "{}") or "{}"}
    lines = [name, f"{len(common)} common properties", *[f"{k} = {v}" for k, v in common.items()],
             f"{len(RUN_PROPERTIES)} properties for each run", *[p for p, _ in RUN_PROPERTIES], f"{len(g)} runs"]
    cols = [(_column(g, src), prop.split()[-1]) for prop, src in RUN_PROPERTIES]
    for i in range(len(g)):
        lines.append("".join(_value(c[i], kind) + "; " for c, kind in cols))
    progress = [_progress(s) for s in (g["cost_progress"] if "cost_progress" in g else [""] * len(g))]
    if any(progress):
        lines += ["2 progress properties for each run", "time REAL", "best cost REAL", f"{len(g)} runs"]
        lines += ["".join(f"{t!r},{c!r},;" for t, c in p) for p in progress]
    lines.append(".")
    return lines


def _progress(text) -> list[tuple[float, float]]:
    if not isinstance(text, str) or not text.strip():
        return []
    try:
        samples = json.loads(text)
    except ValueError:
        return []
    seen, out = set(), []
    for t, c in samples:  # the progress table's key is (run, time)
        if float(t) not in seen and math.isfinite(float(c)):
            seen.add(float(t))
            out.append((float(t), float(c)))
    return out


def _experiment_block(res: Results, name: str, values: dict, g: pd.DataFrame, date: str) -> list[str]:
    from framework import __version__

    first = g.iloc[0]
    props = {_sql_name(k): (v, _sql_type([v])) for k, v in values.items()}
    for key, col in (("L", "L"), ("alpha", "alpha"), ("lower_bound", "lower_bound"),
                     ("objective_bound", "objective_bound")):
        if col in g.columns and key not in props and g[col].nunique(dropna=True) == 1:
            props[key] = (g[col].dropna().iloc[0], "INTEGER" if key == "L" else "REAL")
    setup = [f"tripod sweep '{res.name}', scene '{first['scene']}' ({first.get('scene_file', '')})",
             *[f"{k} = {v}" for k, v in values.items()],
             "objective: F = S_inf + alpha S_2 (best cost); gap = S_inf / certified bound - 1",
             "time: seconds per trajectory (seeding / n + refining); solved: segment-safe, joins C0 and CK"]
    per_planner = g.groupby(["seeder", "pipeline"], sort=False).size()
    jobs = g.drop_duplicates("job_id") if "job_id" in g.columns else g.iloc[:0]
    total = float(pd.to_numeric(jobs.get("seconds_total", pd.Series(dtype=float)), errors="coerce").sum())
    lines = [f"tripod version {__version__}", f"Experiment {name}", f"{len(props)} experiment properties"]
    lines += [f"{k} {t} = {_value(v, t) if t != 'VARCHAR(512)' else v}" for k, (v, t) in props.items()]
    lines += ["Running on unrecorded", f"Starting at {date}", "<<<|", *setup, "|>>>",
              f"{int(g['seed'].min()) if 'seed' in g else 0} is the random seed",
              f"{float(res.meta.get('time_limit') or 0.0)!r} seconds per run", "0.0 MB per run"]
    if per_planner.nunique() == 1:
        lines.append(f"{int(per_planner.iloc[0])} runs per planner")
    lines += [f"{total!r} seconds spent to collect the data", f"{len(per_planner)} planners"]
    for (seeder, pipeline), pg in g.groupby(["seeder", "pipeline"], sort=False):
        lines += _planner_block(planner_name(seeder, pipeline), pg)
    return lines


def benchmark_logs(res: Results) -> list[tuple[str, str]]:
    """One OMPL benchmark log (text) per experiment: ``[(experiment name, log)]``."""
    stamp = (res.folder / "results.parquet").stat().st_mtime
    date = datetime.fromtimestamp(stamp, UTC).strftime("%Y-%m-%d %H:%M:%S")
    order = [c for c in ("order", "pipeline_index", "index") if c in res.table.columns]
    out = []
    for name, values, g in res.experiments():
        g = g.sort_values(order, kind="stable") if order else g
        out.append((name, "\n".join(_experiment_block(res, name, values, g, date)) + "\n"))
    return out


#: OMPL's parser, run in a child process: OMPL's bindings stay out of this one
_PARSE = """
import contextlib, io, sys
from ompl.tools import computeViews, readBenchmarkLog
with contextlib.redirect_stdout(io.StringIO()):  # it prints a line per file and planner
    readBenchmarkLog(sys.argv[1], sys.argv[2:], False)
    computeViews(sys.argv[1], False)
"""


def ompl_parse(db: Path, logs: list[Path]) -> None:
    """``ompl.tools.readBenchmarkLog`` and ``computeViews`` (what ``ompl_benchmark_statistics.py``
    does): the logs into the database ``db``."""
    r = subprocess.run([sys.executable, "-c", _PARSE, str(db), *map(str, logs)], capture_output=True,
                       text=True, timeout=900)
    if r.returncode != 0:
        lines = [ln for ln in r.stderr.strip().splitlines() if ln.strip()]
        db.unlink(missing_ok=True)
        raise TripodError(f"OMPL's benchmark parser failed on {logs[0].parent}: "
                          f"{lines[-1] if lines else f'exit {r.returncode}'}")


def require_writable(out: Path, folder_logs: Path) -> None:
    """One line, before anything is written, when the database ``out`` or its logs folder
    cannot be written (a folder in the way, a file where a folder should be, no permission)."""
    for p, kind in ((out, "file"), (folder_logs, "folder")):
        if p.exists() and p.is_dir() != (kind == "folder"):
            raise TripodError(f"--out {out}: cannot write: {p} exists and is not a {kind}")
    anc = out.parent
    while not anc.exists() and anc != anc.parent:
        anc = anc.parent
    if not anc.is_dir() or not os.access(anc, os.W_OK | os.X_OK):
        raise TripodError(f"--out {out}: cannot write: {anc} is not a writable folder")


def _write_logs(folder_logs: Path, logs: list[tuple[str, str]]) -> list[Path]:
    folder_logs.mkdir(parents=True, exist_ok=True)
    for old in folder_logs.glob("*.log"):
        old.unlink()
    paths = []
    for i, (name, text) in enumerate(logs):
        p = folder_logs / f"{i:03d}_{re.sub(r'[^A-Za-z0-9_.=,-]', '_', name)}.log"
        p.write_text(text)
        paths.append(p)
    return paths


def export_ompl(folder: str | Path, out: str | Path) -> dict:
    """Write the logs (one per experiment, as OMPL's parser reads them, in ``OUT_logs/``) and
    the database ``out`` that OMPL's parser makes of them (with its summary views)."""
    res = load_results(folder)
    if res.table.empty:
        raise TripodError(f"{res.folder}: results.parquet has no rows")
    out = Path(out)
    if out.suffix.lower() in (".log", ".csv", ".parquet", ".html"):
        raise TripodError(f"--out {out}: give the SQLite database to write (e.g. bench.db)")
    folder_logs = out.with_name(out.stem + "_logs")
    require_writable(out, folder_logs)
    logs = benchmark_logs(res)
    try:
        paths = _write_logs(folder_logs, logs)
        out.unlink(missing_ok=True)
    except OSError as e:
        raise TripodError(f"--out {out}: cannot write: {e.strerror or e}") from None
    ompl_parse(out, paths)
    return {"db": str(out), "logs": str(folder_logs), "experiments": len(logs), "runs": len(res.table),
            "planners": int(res.table.groupby(["seeder", "pipeline"]).ngroups)}


def cmd_export_ompl(args) -> int:
    r = export_ompl(args.results, args.out)
    print(f"wrote {r['db']} ({r['experiments']} experiments, {r['planners']} planners, {r['runs']} runs) "
          f"and its OMPL logs in {r['logs']}/; open the database in Planner Arena")
    return 0


def add_parser(sub: argparse._SubParsersAction) -> None:
    e = sub.add_parser("export-ompl", help="a sweep as an OMPL benchmark log and database (Planner Arena)")
    e.add_argument("results", help="results folder of a sweep (results.parquet)")
    e.add_argument("--out", required=True, help="the SQLite database to write, e.g. bench.db (logs go to bench_logs/)")
    e.set_defaults(func=cmd_export_ompl)
