"""One pipeline call: seed, refine, evaluate (``framework.plan``).

``plan(problem, seeder, refiners, n, rng)`` calls the seeder once for ``n`` trajectories,
applies the refiners to each and evaluates every result (extended to the requested start
and goal lengths, ``attach_endpoints``: rows carry the exact ends), like scipy's ``minimize`` with one
``OptimizeResult``. The CLI (``tripod plan``), the sweep jobs, ``tripod bench`` and the
paper's Table 1 all run through it.

``refiners`` is one pipeline (a list of refiners) or several (a list of lists): pipelines
that share a prefix refine each seed with that prefix once. Every (pipeline, trajectory)
gives exactly one row, whatever happens: a refiner that raises, or a seeder that found fewer
trajectories than asked, becomes a row with a status and an error text.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from framework.base.errors import TripodError
from framework.motion.trajectory import Trajectory, metrics
from framework.planning.paths import warm_up
from framework.problem import Problem
from framework.problem.endpoints import attach_endpoints
from framework.problem.evaluate import METRICS

#: statuses of a row; only ``ok`` counts as a success
STATUSES = ("ok", "unsafe", "refiner_gave_up", "no_trajectory", "error", "timeout")


@dataclass
class PlanResult:
    """What ``plan`` gives: one row per (pipeline, trajectory), the final trajectory of each
    row (None without one), the seeder's result and the seconds of each part.

    ``seconds = {"seeding", "refining", "wavefront"}``: the seeder's call, the sum of every
    refiner call and the wavefront distance field (compilation is never inside them).
    """

    rows: list[dict]
    trajectories: list[Trajectory | None]
    seeds: Any = None
    seconds: dict[str, float] = field(default_factory=dict)
    #: per row, each refiner's ``{name, status, message, seconds, ...}`` (what the CLI prints)
    stages: list[list[dict]] = field(default_factory=list)

    @property
    def table(self):
        """The rows as a ``pandas.DataFrame``."""
        import pandas as pd

        return pd.DataFrame(self.rows)

    def best(self) -> tuple[dict, Trajectory] | None:
        """The ``ok`` row of least objective and its trajectory (None when no row is ok)."""
        ok = [k for k, r in enumerate(self.rows) if r["status"] == "ok"]
        if not ok:
            return None
        k = min(ok, key=lambda k: self.rows[k]["objective"])
        return self.rows[k], self.trajectories[k]


def _one_line(e: BaseException) -> str:
    return f"{type(e).__name__}: {e}".replace("\n", " ").strip()[:500]


def _make(kind: str, spec):
    """A seeder or refiner from an instance, ``"NAME[:k=v...]"`` or ``(name, params)``."""
    from framework.base.registry import REFINERS, SEEDERS, parse_spec

    if not isinstance(spec, (str, tuple)):
        return spec
    name, params = parse_spec(spec) if isinstance(spec, str) else (spec[0], dict(spec[1]))
    return (SEEDERS if kind == "seeder" else REFINERS).make(name, **params)


def _pipelines(refiners) -> list[tuple]:
    """One pipeline or several -> a list of tuples of refiner instances (equal specs give the
    same instance, so pipelines that share a prefix share its work)."""
    refiners = list(refiners or [])
    made: dict[str, Any] = {}

    def one(x):
        key = repr(x) if isinstance(x, (str, tuple)) else None
        if key is None:
            return x
        if key not in made:
            made[key] = _make("refiner", x)
        return made[key]

    if refiners and all(isinstance(r, (list, tuple)) and not _is_pair(r) for r in refiners):
        return [tuple(one(x) for x in p) for p in refiners]
    return [tuple(one(x) for x in refiners)]


def _is_pair(r) -> bool:
    return isinstance(r, tuple) and len(r) == 2 and isinstance(r[0], str) and isinstance(r[1], dict)


def label(refiner) -> str:
    return getattr(refiner, "name", type(refiner).__name__)


def pipeline_name(stages: Sequence) -> str:
    return "+".join(label(r) for r in stages) if stages else "none"


def plan(problem: Problem, seeder, refiners: Sequence = (), n: int = 1,
         rng: np.random.Generator | int | None = None, continuous: bool = True) -> PlanResult:
    """Seed ``n`` trajectories, refine each through every pipeline, evaluate every result.

    ``seeder`` and each refiner are instances or specs (``"genetic:population=20"``);
    ``rng`` is a ``numpy.random.Generator`` or a seed. ``continuous`` adds the dense
    FK check of each result (``Problem.evaluate``).
    """
    seeder = _make("seeder", seeder)
    pipes = _pipelines(refiners)
    rng = rng if isinstance(rng, np.random.Generator) else np.random.default_rng(rng)
    warm_up()  # loading the kernels is in no reported time
    _ = problem.dist  # the wavefront is timed on its own, not inside the seeder
    res = seeder(problem, int(n), rng)
    trajs = list(res.trajectories)[: int(n)]
    out = refine_all(problem, trajs, pipes, int(n), continuous, reason=res.reason)
    out.seeds = res
    out.seconds = {"seeding": float(res.seconds), "refining": out.seconds["refining"],
                   "wavefront": float(problem.dist_seconds)}
    for r in out.rows:
        r["seconds_seeding"] = float(res.seconds)
        if math.isfinite(r["seconds_refine"]):
            r["seconds_per_trajectory"] = res.seconds / max(len(trajs), 1) + r["seconds_refine"]
    return out


def refine_trajectory(problem: Problem, trajectory: Trajectory, refiners: Sequence = (),
                      continuous: bool = True) -> PlanResult:
    """``plan`` without a seeder: refine and evaluate one given trajectory."""
    warm_up()
    _ = problem.dist
    out = refine_all(problem, [trajectory], _pipelines(refiners), 1, continuous)
    out.seconds = {"seeding": 0.0, "refining": out.seconds["refining"], "wavefront": float(problem.dist_seconds)}
    return out


def refine_all(problem: Problem, trajs: list[Trajectory], pipes: list[tuple], n: int,
               continuous: bool = True, reason: str = "") -> PlanResult:
    """Rows ``pipeline x index`` for ``n`` seeds (the missing ones are ``no_trajectory``)."""
    rows: list[dict] = []
    finals: list[Trajectory | None] = []
    stage_info: list[list[dict]] = []
    spent: list[float] = []
    for i in range(n):
        seed = trajs[i] if i < len(trajs) else None
        cache: dict = {(): (seed, [], None)}
        seed_ev = _safe_eval(problem, seed)
        for p, stages in enumerate(pipes):
            row = _empty_row(i, p, stages)
            if seed is None:
                row.update(status="no_trajectory", error=reason or f"the seeder returned {len(trajs)} of {n} trajectories")
                rows.append(row)
                finals.append(None)
                stage_info.append([])
                continue
            if seed_ev is not None:
                row.update(seed_chebyshev_length=seed_ev["chebyshev_length"], seed_objective=seed_ev["objective"])
            traj, info, err = _run_stages(problem, stages, cache, spent)
            _stage_columns(row, info)
            final = _finish_row(problem, row, traj, err, continuous)
            if reason and i == len(trajs) - 1 and len(trajs) < n:
                row["error"] = (row["error"] + "; " if row["error"] else "") + reason
            rows.append(row)
            finals.append(final)
            stage_info.append(info)
    return PlanResult(rows, finals, seconds={"refining": float(sum(spent))}, stages=stage_info)


def _safe_eval(problem: Problem, traj: Trajectory | None) -> dict | None:
    """The seed's ``chebyshev_length`` and ``objective`` (the rows' ``seed_*`` columns); the
    safety and bounds only where the objective is the duration on the drives."""
    if traj is None:
        return None
    try:
        if problem.objective.units == "s":
            return problem.evaluate(traj, continuous=False)
        return metrics(traj.lengths, problem.objective, problem.vmax, traj.idx, problem.grid.h)
    except Exception:  # noqa: BLE001 - a row reports it, the run goes on
        return None


def _empty_row(index: int, pipe: int, stages: tuple) -> dict:
    row: dict = {"index": index, "pipeline_index": pipe, "pipeline": pipeline_name(stages),
                 "status": "error", "error": ""}
    for m in METRICS:
        row[m] = math.nan
    row.update(seed_chebyshev_length=math.nan, seed_objective=math.nan, seconds_refine=math.nan)
    return row


def _stage_columns(row: dict, info: list[dict]) -> None:
    for st in info:
        key = f"seconds_{st['name']}"
        row[key] = row.get(key, 0.0) + st["seconds"]
    row["seconds_refine"] = float(sum(st["seconds"] for st in info))
    row["refine_iterations"] = int(sum(st["iterations"] for st in info))
    row["refine_status"] = ";".join(f"{st['name']}={st['status']}" for st in info)
    row["_gave_up"] = [f"{st['name']}: {st['status']}" + (f" ({st['message']})" if st["message"] else "")
                       for st in info if not st["success"]]


def _finish_row(problem: Problem, row: dict, traj: Trajectory | None, err: str | None,
                continuous: bool) -> Trajectory | None:
    """Evaluate the pipeline's result into ``row``: its metrics and its status."""
    gave_up = row.pop("_gave_up", [])
    if err is not None:
        row.update(status="error", error=err)
        return None
    try:
        traj = attach_endpoints(problem, traj)  # every row runs from the requested start to goal
    except TripodError as e:
        row.update(status="unsafe", error=str(e))
        return None
    try:
        ev = problem.evaluate(traj, continuous=continuous)
    except Exception as e:  # noqa: BLE001
        row.update(status="error", error=f"evaluation failed: {_one_line(e)}")
        return None
    for m in METRICS:
        if m in ev:
            row[m] = ev[m]
    if not (ev["segment_safe"] and ev["endpoints_match"]):
        row["status"] = "unsafe"
        row["error"] = ("not segment-safe" if not ev["segment_safe"] else "") + (
            "" if ev["endpoints_match"] else " does not join C0 and CK")
    elif gave_up:
        row.update(status="refiner_gave_up", error="; ".join(gave_up))
    else:
        row["status"] = "ok"
    return traj


def _run_stages(problem: Problem, stages: tuple, cache: dict,
                spent: list[float]) -> tuple[Trajectory | None, list[dict], str | None]:
    """Apply ``stages`` (reusing the longest cached prefix); an exception stops the pipeline.
    The seconds of every refiner call made go to ``spent``."""
    if stages in cache:
        return cache[stages]
    prev_traj, prev_info, prev_err = _run_stages(problem, stages[:-1], cache, spent)
    if prev_err is not None or prev_traj is None:
        cache[stages] = (prev_traj, prev_info, prev_err)
        return cache[stages]
    refiner = stages[-1]
    t0 = time.perf_counter()
    try:
        r = refiner(problem, prev_traj)
        info = {"name": label(refiner), "seconds": float(r.seconds), "success": bool(r.success),
                "status": str(r.status), "message": r.message, "iterations": int(r.iterations or 0)}
        cache[stages] = (r.trajectory, prev_info + [info], None)
    except Exception as e:  # noqa: BLE001 - a failing refiner is a row, never the end of a sweep
        info = {"name": label(refiner), "seconds": time.perf_counter() - t0, "success": False,
                "status": "exception", "message": _one_line(e), "iterations": 0}
        cache[stages] = (prev_traj, prev_info + [info], f"{label(refiner)}: {_one_line(e)}")
    spent.append(info["seconds"])
    return cache[stages]


def require_trajectory(result: PlanResult, what: str) -> Trajectory:
    """The first row's trajectory, or a ``TripodError`` saying why there is none."""
    if result.trajectories and result.trajectories[0] is not None:
        return result.trajectories[0]
    reason = result.rows[0]["error"] if result.rows else ""
    raise TripodError(f"{what} found no trajectory from C0 to CK" + (f": {reason}" if reason else ""))


__all__ = ["METRICS", "STATUSES", "PlanResult", "plan", "refine_all", "refine_trajectory"]
