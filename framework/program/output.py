"""``program.json``, ``moves/move_K.csv``, ``schedule.csv`` and the order figure of a job
(docs/program.md, the interface). Everything is computed before the folder is written."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pandas as pd

from framework.program.run import ProgramResult
from framework.program.schedule import check_schedule, job_schedule, stage_frame


def move_frame(move, rate: float) -> pd.DataFrame:
    return move.frame


def _label(t) -> str:
    return "home" if t.name == "home" else t.name.split(".")[0]


def _ratio(a: float, b: float) -> float:
    if b > 0:
        return a / b - 1.0
    return 0.0 if a == 0 else math.inf


def whole_schedule(res: ProgramResult, rate: float) -> tuple[pd.DataFrame, dict]:
    """The job's schedule (segments in execution order) and its checks."""
    job = res.job
    segs, ends = [], {}
    moves = iter(enumerate(res.moves))
    if job.home is not None:
        k, mv = next(moves)
        segs.append((f"move {k}", move_frame(mv, rate)))
    for n, (i, r) in enumerate(res.tour.steps):
        st = job.stages[i]
        a, b = st.entry(r).lengths, st.exit(r).lengths
        segs.append((f"stage {i}", stage_frame(a, b, st.duration, job.limits, rate)))
        ends[f"stage {i}"] = (a, b)
        if n < len(res.tour.steps) - 1 or job.home is not None:
            k, mv = next(moves)
            segs.append((f"move {k}", move_frame(mv, rate)))
    df = job_schedule(segs)
    checks = check_schedule(df, job.limits, ends)
    checks.update(safety_of(res, df))
    return df, checks


def safety_of(res: ProgramResult, df: pd.DataFrame) -> dict:
    """Smallest clearance and aspect*J along the moves' samples (grid mode: reported), and on
    certified B the certified verdict of every move (framework.space.certified.verdict)."""
    space = res.job.space
    out: dict = {"safety": res.job.spec.safety}
    moving = df["segment"].str.startswith("move").to_numpy()
    m = space.m
    if space.mechanism.has_fk and moving.any():
        clr, jac = space.sample_margins(df.loc[moving, [f"l{j + 1}" for j in range(m)]].to_numpy())
        out.update(min_clearance=float(clr.min()), min_jacobian=float(jac.min()),
                   clearance_ok=bool(clr.min() >= space.clearance))
    segs = [bool(mv.problem.evaluate(mv.traj, continuous=False)["segment_safe"]) for mv in res.moves]
    out["moves_segment_safe"] = all(segs)
    if res.job.spec.safety == "certified":
        from framework.space.certified.verdict import certified_path_verdict

        out["certified_safe"] = all(bool(certified_path_verdict(mv.problem, mv.traj.lengths).get(
            "certified_safe", False)) for mv in res.moves)
    return out


def write_csv(df: pd.DataFrame, path: Path, float_format: str = "%.12g") -> None:
    """``df.to_csv(path, index=False, float_format=float_format)``, byte for byte, formatted one
    row per ``%`` operation (pandas formats value by value: most of the writing time at 1 kHz).
    Frames that the fast path does not cover (NaN, integers, text needing quotes) go to pandas."""
    cols = list(df.columns)
    fmts, text = [], []
    for c in cols:
        kind = df[c].dtype.kind
        if kind == "f":
            fmts.append(float_format)
        elif kind == "O" and all(isinstance(v, str) and v == v.strip() and not any(
                ch in v for ch in ',"\n\r') for v in df[c].unique()):
            fmts.append("%s")
            text.append(c)
        else:
            fmts = []
            break
    nums = [c for c in cols if c not in text]
    if not fmts or not all(isinstance(c, str) for c in cols) or \
            not np.isfinite(df[nums].to_numpy(float)).all():
        df.to_csv(path, index=False, float_format=float_format)
        return
    line = ",".join(fmts) + "\n"
    rows = zip(*[df[c].tolist() for c in cols], strict=True)
    with open(path, "w", newline="") as f:
        f.write(",".join(cols) + "\n")
        f.writelines(line % r for r in rows)


def program_json(res: ProgramResult, checks: dict, total_t: float) -> dict:
    """The keys of program.json (docs/program.md)."""
    pos, work = res.positioning_seconds, res.working_seconds
    chosen = res.tour.cost
    given = sum(m.duration for m in res.given) if res.given else math.nan
    per_plan = [m.seconds for m in res.planner.cache.values()] if res.planner else []
    return {
        "job": res.job.name, "order_rule": res.job.order, "stages": res.job.n,
        "order": [{"stage": int(i), "reversed": bool(r)} for i, r in res.tour.steps],
        "moves": [{"from": _label(m.a), "to": _label(m.b), "duration": m.duration, "bound": m.bound,
                   "gap_dynamic": m.gap} for m in res.moves],
        "positioning_seconds": pos, "working_seconds": work, "total_seconds": total_t,
        "positioning_bound": res.positioning_bound, "total_bound": res.positioning_bound + work,
        "bound_kind": res.bound_kind, "order_bound_sum": chosen,
        "program_gap": _ratio(pos, res.positioning_bound), "order_gap": _ratio(chosen, res.positioning_bound),
        "motion_gap": _ratio(pos, chosen),
        "given_order_seconds": given, "given_planning_seconds": res.given_seconds,
        "seconds": dict(res.seconds), "wavefronts": res.costs.wavefronts,
        "plans": res.planner.plans if res.planner else 0,
        "seconds_per_stage": sum(res.seconds.values()) / max(res.job.n, 1),
        "seconds_per_plan": float(np.mean(per_plan)) if per_plan else 0.0,
        "checks": checks,
    }


def write_program(res: ProgramResult, out: str | Path, rate: float) -> dict:
    """Compute the schedule, the JSON and the figure, then write the folder; the JSON dict."""
    import time

    from framework.base.jsonable import jsonable
    from framework.problem import write_trajectory
    from framework.program.figure import order_figure

    t0 = time.perf_counter()
    df, checks = whole_schedule(res, rate)
    data = program_json(res, checks, float(df["t"].iloc[-1]))
    data["schedule_seconds"] = time.perf_counter() - t0
    out = Path(out)
    (out / "moves").mkdir(parents=True, exist_ok=True)
    for k, mv in enumerate(res.moves):
        write_trajectory(mv.problem, mv.traj, out / "moves" / f"move_{k}.csv")
    write_csv(df, out / "schedule.csv")
    order_figure(res, out / "order.png")
    (out / "program.json").write_text(json.dumps(jsonable(data), indent=1) + "\n")
    return data


__all__ = ["program_json", "whole_schedule", "write_csv", "write_program"]
