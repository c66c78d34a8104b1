"""Reading a results folder written by ``tripod run``: the table, the sweep's record, the
trajectories and the scenes (rebuilt from the sweep file the folder names)."""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from framework.base.errors import TripodError


@dataclass
class Results:
    """A results folder: ``table`` (results.parquet) and ``meta`` (sweep.json, {} if absent)."""

    folder: Path
    table: pd.DataFrame
    meta: dict = field(default_factory=dict)

    @property
    def name(self) -> str:
        return str(self.meta.get("name") or (self.table["sweep"].iloc[0] if len(self.table) else self.folder.name))

    @property
    def swept(self) -> list[str]:
        """The swept scene keys (columns of the table), in the sweep file's order."""
        keys = list((self.meta.get("sweep") or {}).keys())
        return [k for k in keys if k in self.table.columns]

    def trajectory_path(self, row_id: str) -> Path:
        return self.folder / "trajectories" / f"{row_id}.csv"

    def experiments(self) -> list[tuple[str, dict, pd.DataFrame]]:
        """One experiment per scene and swept values: (name without spaces, values, rows)."""
        keys = ["scene", *self.swept]
        out = []
        for k, g in self.table.groupby(keys, sort=False, dropna=False):
            k = k if isinstance(k, tuple) else (k,)
            values = dict(zip(self.swept, k[1:], strict=True))
            name = str(k[0]) + ("[" + ",".join(f"{a}={_plain(v)}" for a, v in values.items()) + "]" if values else "")
            out.append((name.replace(" ", "_"), values, g))
        return out


def _plain(v) -> str:
    if isinstance(v, (float, np.floating)) and float(v).is_integer():
        return str(int(v))
    return str(v)


def load_results(folder: str | Path) -> Results:
    """The folder's table; a folder without ``results.parquet`` is one clear error."""
    folder = Path(folder)
    if not folder.is_dir():
        raise TripodError(f"{folder}: no such results folder")
    table = folder / "results.parquet"
    if not table.exists():
        raise TripodError(f"{folder}: missing results.parquet (the table `tripod run SWEEP.yaml` writes)")
    try:
        df = pd.read_parquet(table)
    except Exception as e:
        raise TripodError(f"{table}: cannot read: {type(e).__name__}: {e}") from None
    missing = [c for c in ("scene", "seeder", "pipeline", "status") if c not in df.columns]
    if missing:
        raise TripodError(f"{table}: missing column(s) {', '.join(missing)}; is this a tripod results table?")
    meta = {}
    if (folder / "sweep.json").exists():
        try:
            meta = json.loads((folder / "sweep.json").read_text())
        except ValueError as e:
            raise TripodError(f"{folder / 'sweep.json'}: not valid JSON: {e}") from None
    return Results(folder, df.reset_index(drop=True), meta)


def best_rows(res: Results) -> pd.DataFrame:
    """Per scene, swept values, seeder and pipeline: the ok row with the lowest objective."""
    ok = res.table[res.table["status"] == "ok"]
    if ok.empty:
        return ok
    keys = ["scene", *res.swept, "seeder", "pipeline"]
    idx = ok.groupby(keys, sort=False, dropna=False)["objective"].idxmin()
    return ok.loc[idx.dropna().astype(int)]


def experiment_jobs(res: Results, jobs: list) -> dict[str, object]:
    """One job of every experiment of the table (by its name) among ``jobs``."""
    names = {(sc, tuple(sorted(v.items()))): n for n, v, g in res.experiments() for sc in [g["scene"].iloc[0]]}
    out: dict[str, object] = {}
    for job in jobs:
        swept = {k: v for k, v in job.swept.items() if k in res.swept}
        name = names.get((job.scene, tuple(sorted(swept.items()))))
        if name is not None and name not in out:
            out[name] = job
    return out


def _sweep_problems(res: Results, log=None) -> dict[str, object]:
    """The problems rebuilt from the sweep file recorded in ``sweep.json`` (old folders)."""
    from framework.experiment.jobs import expand
    from framework.experiment.schema import load_sweep

    src = res.meta.get("source")
    path = (res.folder / src) if src else None
    if path is None or not path.is_file():
        if log:
            log(f"{res.folder}: the sweep file {src or '(not recorded)'} is not there: no scene views")
        return {}
    built: dict[str, object] = {}
    out = {}
    for name, job in experiment_jobs(res, expand(load_sweep(path))).items():
        if job.problem_key not in built:
            built[job.problem_key] = job.build_problem()
        out[name] = built[job.problem_key]
    return out


def scene_problems(res: Results, log=None) -> dict[str, object]:
    """The Problem of every experiment (by its name): from the scene kept in the folder
    (``scenes/``, ``framework.experiment.views``), else rebuilt from the sweep file recorded in
    ``sweep.json``; {} when neither is there (a note goes to ``log``)."""
    import yaml

    from framework.experiment.views import stored_index
    from framework.problem import build_problem
    from framework.problem.scene import parse_scene

    index = stored_index(res.folder)
    out: dict[str, object] = {}
    for name, entry in index.items():
        p = res.folder / entry.get("scene", "")
        if p.is_file():
            spec = parse_scene(yaml.safe_load(p.read_text()), f"scene {p}")
            out[name] = build_problem(spec, p.parent, name=entry.get("name") or name)
    if len(out) < len(res.experiments()):
        out = _sweep_problems(res, log) | out
    return out


def scene_views(res: Results, log=None) -> dict[str, object]:
    """What the report draws of every experiment (``framework.experiment.views.SceneView``): the
    views kept in the folder, else rebuilt from the sweep file (old folders)."""
    from framework.experiment.views import load_views, view_of

    out = load_views(res.folder)
    if len(out) < len(res.experiments()):
        out = {n: view_of(p) for n, p in _sweep_problems(res, log).items() if n not in out} | out
    return out


def finite(v) -> float | None:
    try:
        f = float(v)
    except (TypeError, ValueError):
        return None
    return f if math.isfinite(f) else None
