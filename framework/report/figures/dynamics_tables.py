"""The dynamics report's tables: every method of a sweep with drive limits, ranked under the paper's measure and under the drives, the best per group, the goals and the safety counts (docs/dynamics.md)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pandas as pd

from framework.experiment.rows import flag

#: the swept drive-limit column that makes a sweep a dynamics sweep
AMAX = "drives.amax"
#: (scene file stem, L, amax) -> the goal on the best method's median gap_dynamic
GOALS = {("default", 128, 0.1): 0.03, ("default", 128, 0.5): 0.01,
         ("narrow", 128, 0.1): 0.03, ("narrow", 128, 0.5): 0.01}
#: the goal on the best method's planning time (median seconds per trajectory)
GOAL_SECONDS = 2.0
#: relative slack of the clearance test (the dense samples' float rounding)
CLEARANCE_RTOL = 1e-9



def has_drive_limits(df: pd.DataFrame) -> bool:
    """Whether the rows carry swept drive limits (a ``drives.amax`` column with values)."""
    return AMAX in df.columns and bool(pd.to_numeric(df[AMAX], errors="coerce").notna().any())


def group_keys(df: pd.DataFrame) -> list[str]:
    """The columns of a group: the scene, L and the swept values (the dotted columns,
    ``drives.amax`` and any other swept key)."""
    return ["scene", *(["L"] if "L" in df.columns else []), *(c for c in df.columns if "." in c)]


def method_label(seeder: str, pipeline: str) -> str:
    return seeder if pipeline == "none" else f"{seeder} + {pipeline.replace('+', ' + ')}"


def _num(df: pd.DataFrame, col: str) -> pd.Series:
    return pd.to_numeric(df[col], errors="coerce") if col in df else pd.Series(np.nan, index=df.index)


def _flag(df: pd.DataFrame, col: str) -> pd.Series:
    """A boolean column with missing values as NA (rows without a trajectory)."""
    return flag(df, col, missing=None)


def prepare(df: pd.DataFrame, clearances: dict[str, float] | None = None) -> pd.DataFrame:
    """The rows with ``method``, the paper's objective ``objective_paper`` (eq. 3:
    S_inf + alpha S_2), the scene's clearance ``R`` (by job id) and the unsafe flags."""
    d = df.copy()
    d["method"] = [method_label(s, p) for s, p in zip(d["seeder"], d["pipeline"], strict=True)]
    if "L" in d:  # rows that failed before the problem was built have no L: their group's
        swept = [k for k in group_keys(d) if k != "L"]
        d["L"] = d.groupby(swept, sort=False, dropna=False)["L"].transform("max")
    d["objective_paper"] = _num(d, "chebyshev_length") + _num(d, "alpha") * _num(d, "euclidean_length")
    d["R"] = d["job_id"].map(clearances or {}).astype(float) if "job_id" in d else math.nan
    has_traj = _flag(d, "segment_safe").notna()
    mc = _num(d, "min_clearance")
    d["unsafe_segment"] = has_traj & ~_flag(d, "segment_safe").fillna(True)
    d["unsafe_clearance"] = has_traj & (mc < d["R"] * (1 - CLEARANCE_RTOL)).fillna(False)
    d["unsafe_certified"] = has_traj & ~_flag(d, "certified_safe").fillna(True)
    d["unsafe"] = d["unsafe_segment"] | d["unsafe_clearance"] | d["unsafe_certified"]
    d["has_trajectory"] = has_traj
    return d


def _median(s: pd.Series) -> float:
    s = s.dropna()
    return float(s.median()) if len(s) else math.nan


def _best(s: pd.Series) -> float:
    s = s.dropna()
    return float(s.min()) if len(s) else math.nan


def _method_row(g: pd.DataFrame) -> dict:
    ok = g[g["status"] == "ok"]
    return {
        "seeder": g["seeder"].iloc[0], "pipeline": g["pipeline"].iloc[0],
        "rows": int(len(g)), "ok_rows": int(len(ok)), "unsafe": int(g["unsafe"].sum()),
        "objective_paper_median": _median(ok["objective_paper"]),
        "gap_median": _median(_num(ok, "gap")), "gap_min": _best(_num(ok, "gap")),
        "gap_dynamic_median": _median(_num(ok, "gap_dynamic")),
        "gap_dynamic_best": _best(_num(ok, "gap_dynamic")),
        "gap_dynamic_max": float(_num(ok, "gap_dynamic").max()) if len(ok) else math.nan,
        "duration_dynamic_median": _median(_num(ok, "duration_dynamic")),
        "duration_dynamic_best": _best(_num(ok, "duration_dynamic")),
        "duration_bound": _median(_num(g, "duration_bound")),
        "seconds_per_trajectory_median": _median(_num(ok, "seconds_per_trajectory")),
    }


def methods_table(rows: pd.DataFrame) -> pd.DataFrame:
    """Per (scene, L, amax) and method: the ``_method_row`` numbers, the two ranks and
    ``gap_best``: the median duration over the best duration any row of the group found
    (``duration_found_best``), minus 1."""
    keys = group_keys(rows)
    out = []
    for k, g in rows.groupby([*keys, "method"], sort=False, dropna=False):
        out.append({**dict(zip([*keys, "method"], k, strict=True)), **_method_row(g)})
    m = pd.DataFrame(out)
    if m.empty:
        return m
    by = m.groupby(keys, sort=False, dropna=False)
    m["rank_paper"] = by["objective_paper_median"].rank(method="min")
    m["rank_drives"] = by["duration_dynamic_median"].rank(method="min")
    m["rank_change"] = m["rank_paper"] - m["rank_drives"]
    m["duration_found_best"] = by["duration_dynamic_best"].transform("min")
    m["gap_best"] = m["duration_dynamic_median"] / m["duration_found_best"] - 1
    return m


#: the minimum-time OCP refiner whose result the best table shows per group
OCP = "casadi_time"


def ocp_columns(g: pd.DataFrame) -> dict:
    """The OCP's best method of a group (least median duration among the pipelines that end in
    ``casadi_time``), its gaps, and its median duration over that of the same seeder's
    pipeline without it (its input), minus 1: how far below its input it gets."""
    ocp = g[g["pipeline"].str.split("+").str[-1] == OCP].sort_values("duration_dynamic_median")
    if ocp.empty:
        return {"ocp_method": "", "ocp_gap_dynamic_median": math.nan, "ocp_gap_best": math.nan,
                "ocp_vs_input": math.nan}
    o = ocp.iloc[0]
    before = "+".join(o["pipeline"].split("+")[:-1]) or "none"
    src = g[(g["seeder"] == o["seeder"]) & (g["pipeline"] == before)]
    vs = o["duration_dynamic_median"] / src["duration_dynamic_median"].iloc[0] - 1 if len(src) else math.nan
    return {"ocp_method": o["method"], "ocp_gap_dynamic_median": o["gap_dynamic_median"],
            "ocp_gap_best": o["gap_best"], "ocp_vs_input": vs}


def best_table(methods: pd.DataFrame) -> pd.DataFrame:
    """Per group: the fastest method on the drives (least median ``duration_dynamic``, then
    fewer seconds) beside the best method under the paper's objective."""
    keys = group_keys(methods)
    rows = []
    for k, g in methods.groupby(keys, sort=False, dropna=False):
        g = g[g["ok_rows"] > 0]
        if g.empty:
            continue
        fast = g.sort_values(["duration_dynamic_median", "seconds_per_trajectory_median"]).iloc[0]
        paper = g.sort_values(["objective_paper_median", "seconds_per_trajectory_median"]).iloc[0]
        rows.append({**dict(zip(keys, k if isinstance(k, tuple) else (k,), strict=True)),
                     "best_method": fast["method"], "seeder": fast["seeder"], "pipeline": fast["pipeline"],
                     "gap_dynamic_median": fast["gap_dynamic_median"], "gap_dynamic_max": fast["gap_dynamic_max"],
                     "duration_dynamic_median": fast["duration_dynamic_median"],
                     "duration_bound": fast["duration_bound"],
                     "seconds_per_trajectory_median": fast["seconds_per_trajectory_median"],
                     "paper_best_method": paper["method"], "paper_best_rank_drives": paper["rank_drives"],
                     "paper_best_gap_dynamic_median": paper["gap_dynamic_median"],
                     "duration_found_best": fast["duration_found_best"], **ocp_columns(g)})
    return pd.DataFrame(rows)


def _scene_stem(rows: pd.DataFrame, scene: str) -> str:
    files = rows.loc[rows["scene"] == scene, "scene_file"] if "scene_file" in rows else pd.Series([], dtype=str)
    return Path(str(files.iloc[0])).stem if len(files) else str(scene)


def goal_checks(best: pd.DataFrame, rows: pd.DataFrame, methods: pd.DataFrame | None = None) -> pd.DataFrame:
    """The goals: on the default and narrow scenes at L = 128 a pipeline whose median
    ``gap_dynamic`` is at most 3 % (amax 0.1) or 1 % (amax 0.5) and whose planning time is
    at most 2 s. With ``methods``, the method checked per group is the fastest to plan among
    those that meet the gap goal (the fastest on the drives when none does); without it, the
    group's fastest method on the drives (``best``)."""
    keys = group_keys(best)
    out = []
    for _, b in best.iterrows():
        if math.isfinite(float(pd.to_numeric(b.get("drives.jmax", math.nan), errors="coerce"))):
            continue  # the goals are set without a jerk limit
        key = (_scene_stem(rows, b["scene"]), int(b["L"]) if "L" in b else -1, float(b.get(AMAX, math.nan)))
        goal = next((v for (s, L, a), v in GOALS.items() if (s, L) == key[:2] and math.isclose(a, key[2])), None)
        if goal is None:
            continue
        pick = {"method": b["best_method"], "gap": float(b["gap_dynamic_median"]),
                "secs": float(b["seconds_per_trajectory_median"])}
        if methods is not None:
            g = methods[(methods[keys] == b[keys]).all(axis=1) & (methods["ok_rows"] > 0)
                        & (methods["gap_dynamic_median"] <= goal)]
            if len(g):
                m = g.sort_values(["seconds_per_trajectory_median", "gap_dynamic_median"]).iloc[0]
                pick = {"method": m["method"], "gap": float(m["gap_dynamic_median"]),
                        "secs": float(m["seconds_per_trajectory_median"])}
        out.append({"scene": b["scene"], "L": key[1], AMAX: key[2], "method": pick["method"],
                    "gap_dynamic_median": pick["gap"], "goal_gap": goal, "gap_ok": bool(pick["gap"] <= goal),
                    "seconds": pick["secs"], "goal_seconds": GOAL_SECONDS, "seconds_ok": bool(pick["secs"] <= GOAL_SECONDS)})
    return pd.DataFrame(out)


def unsafe_counts(rows: pd.DataFrame) -> dict[str, int]:
    """Rows with a trajectory that fail a safety test (any status), by test and in all."""
    return {"rows_with_trajectory": int(rows["has_trajectory"].sum()),
            "unsafe": int(rows["unsafe"].sum()),
            "not_segment_safe": int(rows["unsafe_segment"].sum()),
            "min_clearance_below_R": int(rows["unsafe_clearance"].sum()),
            "not_certified_safe": int(rows["unsafe_certified"].sum()),
            "clearance_unknown": int((rows["has_trajectory"] & rows["R"].isna()).sum())}


def sweep_jobs(folder: Path, log=None) -> dict:
    """The sweep's jobs by job id, from the sweep file ``sweep.json`` names ({} without it)."""
    from framework.experiment.jobs import expand
    from framework.experiment.schema import load_sweep

    meta_path = folder / "sweep.json"
    src = json.loads(meta_path.read_text()).get("source") if meta_path.exists() else None
    path = folder / src if src else None
    if path is None or not path.is_file():
        if log:
            log(f"{folder}: the sweep file {src or '(not recorded)'} is not there: no clearance test, "
                "no schedule figure")
        return {}
    return {j.job_id: j for j in expand(load_sweep(path))}


def job_clearances(jobs: dict) -> dict[str, float]:
    """The clearance R of each job's scene (with its swept values), by job id."""
    from framework.problem.scene import apply_overrides, parse_scene

    out = {}
    for jid, job in jobs.items():
        swept = job.scene_swept
        data = apply_overrides(job.scene_data, swept, job.scene) if swept else job.scene_data
        out[jid] = float(parse_scene(data, f"scene '{job.scene}'").clearance)
    return out
