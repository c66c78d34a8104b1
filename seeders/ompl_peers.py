"""OMPL's asymptotically optimal planners as peers of our pipelines (docs/method.md#seeders).

``ompl_rrtstar``, ``ompl_bitstar``, ``ompl_aorrtc`` and ``ompl_prmstar`` plan on the same B
as every other seeder, with the same objective (F = S_inf + alpha S_2 as a Python
``ob.OptimizationObjective`` with ``motionCostHeuristic``) and motions validated exactly
against B's cells. Each run (planner x seed) is a fresh subprocess seeded from the Generator
passed in; the budget is wall time (``time_limit`` seconds of planning per run, the process
start-up and setup excluded), so these seeders are not deterministic.

What a peer returns differs from the Seeder contract on purpose: the planner's path as it
comes (``Trajectory(lengths)``, off the grid, no index), never filtered for safety, so the
caller's ``problem.evaluate`` scores it and reports ``segment_safe`` honestly. With the exact
motion validator the paths should be safe; ``info["unsafe"]`` counts those that are not
(checked with the core's ``path_safety``). ``snap=True`` instead snaps and repairs each path
to a segment-safe grid path like ``prm`` does.

``info`` holds, per returned trajectory (same order), ``cost_progress``: the best objective
over time, a list of ``(seconds since solve started, F)``; and per run, ``runs``: seed, OMPL
status, whether the solution is exact, cost, iterations, motion checks, seconds, error.

AORRTC optimises the Euclidean path length in joint space (its own ``bestCost`` is that
length, whatever the objective); its paths are still scored here by the paper's objective.

PRM*: ``PRMstar.solve`` deadlocks with a Python objective (its solution thread needs the
GIL the main thread holds). The peer therefore grows PRM*'s roadmap with
``constructRoadmap`` from the main thread and answers the query with Dijkstra on that
roadmap under the same objective (also for the progress samples, whose cost is bounded to
about 20 % of the budget).
"""

from __future__ import annotations

import math
from typing import Annotated

import numpy as np
from pydantic import Field

from framework.base.params import Params
from framework.motion.trajectory import Trajectory
from framework.planning.seeder import Seeder, SeederSpecs, SeedResult
from framework.planning.snap import snap_to_grid
from framework.problem import Problem
from framework.space.safety import path_safety
from seeders.ompl.jobs import child_seeds, run_jobs
from seeders.ompl.space import Scene


class OMPLPeerSeeder(Seeder):
    """One OMPL optimal planner, ``n`` runs with seeds from the Generator.

    Parameters
    ----------
    time_limit: planning seconds per run.
    snap: snap and repair each path to a segment-safe grid path (default: raw paths).
    workers: runs at once (default 1: parallel runs would share the CPUs and the budget).
    progress_interval: seconds between best-cost samples.
    """

    name = "ompl_peer"
    planner = ""
    specs = SeederSpecs(on_grid=False, deterministic=False, anytime=True)

    class Params(Params):
        time_limit: Annotated[float, Field(gt=0, allow_inf_nan=False)] = 1.0
        snap: bool = False
        workers: Annotated[int, Field(ge=1)] = 1
        progress_interval: Annotated[float, Field(gt=0, allow_inf_nan=False)] = 0.05

    def setup(self) -> None:
        if self.snap:
            self.specs = SeederSpecs(on_grid=True, deterministic=False, anytime=True)


    def seed(self, problem: Problem, n: int, rng: np.random.Generator) -> SeedResult:
        scene = Scene.of(problem)
        seeds = child_seeds(rng, max(n, 0))
        jobs = [{"kind": "peer", "scene": scene, "seed": s, "planner": self.planner,
                 "time_limit": self.time_limit, "progress_interval": self.progress_interval}
                for s in seeds]
        # a stuck child is killed well after its budget (start-up and setup take seconds)
        results = run_jobs(jobs, workers=self.workers, timeout=self.time_limit * 3 + 120)
        trajs: list[Trajectory] = []
        progress: list[list[tuple[float, float]]] = []
        runs: list[dict] = []
        unsafe = unsafe_segments = 0
        failures = 0
        reasons: list[str] = []
        for s, res in zip(seeds, results, strict=True):
            if "error" in res:
                failures += 1
                runs.append({"seed": s, "error": res["error"]})
                reasons.append(res["error"])
                continue
            run = {"seed": s, **{k: res[k] for k in ("status", "exact", "cost", "iterations",
                                                      "motion_checks", "motions_rejected",
                                                      "setup_seconds", "solve_seconds", "seconds")}}
            pts = res["points"]
            if pts is None or not res["exact"]:
                failures += 1
                run["returned"] = False
                runs.append(run)
                reasons.append(f"{self.planner} found no exact solution in {self.time_limit:g} s (status {res['status']})")
                continue
            pt_ok, seg_ok = path_safety(problem.free, pts)
            bad = int((~seg_ok).sum() + (~pt_ok).sum())
            run["unsafe_segments"] = bad
            if bad:
                unsafe += 1
                unsafe_segments += bad
            if self.snap:
                cells, counts = snap_to_grid(problem, pts, rng)
                run["snap"] = counts
                if cells is None:
                    failures += 1
                    run["returned"] = False
                    runs.append(run)
                    reasons.append("a path could not be snapped to a safe grid path")
                    continue
                trajs.append(problem.trajectory(cells))
            else:
                trajs.append(Trajectory(problem.grid.lengths(pts)))
            run["returned"] = True
            runs.append(run)
            progress.append([(float(t), float(c)) for t, c in res["cost_progress"]])
        reason = ""
        if len(trajs) < n:
            reason = f"{self.name}: {len(trajs)} of {n} runs returned a path ({reasons[0] if reasons else 'no run'})"
        best = min((r["cost"] for r in runs if r.get("returned")), default=math.inf)
        info = {"planner": self.planner, "time_limit": self.time_limit, "snap": self.snap,
                "cost_progress": progress, "runs": runs, "unsafe": unsafe,
                "unsafe_segments": unsafe_segments, "best_cost": best}
        return SeedResult(trajs, attempts=len(seeds), failures=failures, reason=reason,
                          deterministic=False, info=info)


class RRTstarSeeder(OMPLPeerSeeder):
    """OMPL's RRT* (``og.RRTstar``)."""

    name = "ompl_rrtstar"
    planner = "RRTstar"


class BITstarSeeder(OMPLPeerSeeder):
    """OMPL's BIT* (``og.BITstar``)."""

    name = "ompl_bitstar"
    planner = "BITstar"


class AORRTCSeeder(OMPLPeerSeeder):
    """OMPL's AORRTC (``og.AORRTC``)."""

    name = "ompl_aorrtc"
    planner = "AORRTC"


class PRMstarSeeder(OMPLPeerSeeder):
    """OMPL's PRM* roadmap (``og.PRMstar``), grown from the main thread and queried here:
    ``PRMstar.solve`` deadlocks with a Python objective."""

    name = "ompl_prmstar"
    planner = "PRMstar"
