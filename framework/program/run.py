"""One job end to end: bounds, order, planning, schedule (docs/program.md).

``solve(job, seeder, refiners)`` gives a ``ProgramResult``: the chosen tour, its planned
moves, the certified program bound and the seconds of each part. ``plan_tour`` plans any
tour the same way (the file's order, a nearest-neighbour order) for comparisons.
"""

from __future__ import annotations

import time
from concurrent.futures import Executor
from dataclasses import dataclass, field

import numpy as np

from framework.program.costs import Costs, move_costs
from framework.program.moves import Move, Planner, Setup
from framework.program.order import (
    Arcs,
    Tour,
    assignment_bound,
    fixed_directions,
    held_karp,
    job_arcs,
    routing,
)
from framework.program.parallel import executor_for, plan_all
from framework.program.spec import Job, Target

#: programs up to this many stages are ordered and bounded exactly (Held-Karp)
EXACT_STAGES = 12


@dataclass
class ProgramResult:
    job: Job
    costs: Costs
    arcs: Arcs
    tour: Tour
    moves: list[Move]
    positioning_bound: float
    bound_kind: str
    given: list[Move] = field(default_factory=list)
    seconds: dict[str, float] = field(default_factory=dict)
    planner: Planner | None = None
    #: seconds spent planning the file's order (its moves not already in the chosen tour)
    given_seconds: float = 0.0

    @property
    def positioning_seconds(self) -> float:
        return float(sum(m.duration for m in self.moves))

    @property
    def working_seconds(self) -> float:
        return float(sum(s.duration for s in self.job.stages))


def tour_targets(job: Job, tour: Tour) -> list[tuple[Target, Target]]:
    """The (from, to) targets of every move of a tour: N + 1 with home, N - 1 without."""
    ends: list[tuple[Target, Target]] = []
    prev = job.home
    for i, r in tour.steps:
        st = job.stages[i]
        if prev is not None:
            ends.append((prev, st.entry(r)))
        prev = st.exit(r)
    if job.home is not None:
        ends.append((prev, job.home))
    return ends


def plan_tour(planner: Planner, tour: Tour) -> list[Move]:
    return [planner.move(a, b) for a, b in tour_targets(planner.job, tour)]


def choose_order(job: Job, arcs: Arcs, solver_seconds: float | None = None) -> tuple[Tour, float, str]:
    """The tour and the certified program bound with its kind (item 4 of docs/program.md)."""
    if job.order == "fixed":
        t = fixed_directions(arcs, list(range(job.n)))
        return t, t.cost, "fixed order, best directions"
    if job.n <= EXACT_STAGES:
        t = held_karp(arcs)
        return t, t.cost, "Held-Karp (exact)"
    secs = solver_seconds if solver_seconds is not None else 30.0 + 0.2 * job.n  # a cap
    start = nearest_neighbour(job, arcs)
    t = routing(arcs, secs, initial=start)
    return t, min(assignment_bound(arcs, job.home is not None), t.cost), "assignment relaxation"


def nearest_neighbour(job: Job, arcs: Arcs, task_space: bool = False) -> Tour:
    """Greedy: from home (or stage 0) always to the nearest unvisited stage entry (for a fixed
    order: the next stage's nearer entry); by the move bounds, or by the tool's task-space
    distance (what a CAM system does) with ``task_space``."""
    pts = _tool_points(job) if task_space else None
    ix = {v: k for k, v in enumerate(arcs.variants)}

    def dist(u: int | None, w: int) -> float:
        if pts is None:
            return float(arcs.first[w] if u is None else arcs.W[u, w])
        a = pts["home"] if u is None else pts[_exit_name(job, arcs.variants[u])]
        return float(np.linalg.norm(pts[_entry_name(job, arcs.variants[w])] - a))

    if job.order == "fixed":  # the file's order; only the directions are greedy
        return _greedy_directions(job, arcs, dist)
    left = set(range(job.n))
    cur: int | None = None if job.home is not None else ix[(0, False)]
    steps = []
    if cur is not None:
        steps.append(arcs.variants[cur])
        left.discard(0)
    while left:
        cands = [k for k, (s, _) in enumerate(arcs.variants) if s in left]
        w = min(cands, key=lambda k: dist(cur, k))
        steps.append(arcs.variants[w])
        left.discard(arcs.variants[w][0])
        cur = w
    return Tour(tuple(steps), arcs.cost(steps))


def _greedy_directions(job: Job, arcs: Arcs, dist) -> Tour:
    cur: int | None = None
    steps = []
    for i in range(job.n):
        cands = arcs.of_stage(i)
        w = cands[0] if cur is None and job.home is None else min(cands, key=lambda k: dist(cur, k))
        steps.append(arcs.variants[w])
        cur = w
    return Tour(tuple(steps), arcs.cost(steps))


def _entry_name(job: Job, v) -> str:
    return job.stages[v[0]].entry(v[1]).name


def _exit_name(job: Job, v) -> str:
    return job.stages[v[0]].exit(v[1]).name


def _tool_points(job: Job) -> dict[str, np.ndarray]:
    """Task-space tool point (or the lengths without FK) of every target, by name."""
    from framework.program.figure import target_points

    return target_points(job)


def solve(job: Job, seeder, refiners, seed: int = 0, given: bool = True,
          solver_seconds: float | None = None, rate: float = 1000.0,
          executor: Executor | None = None, n: int = 1, workers: int = 1,
          kind: str | None = None) -> ProgramResult:
    """Bounds (one wavefront per distinct target), the order, its planned moves and, with
    ``given``, the file's order planned the same way (a pair of targets is planned once).
    ``kind`` (``serial``, ``processes``, ``dask``; default ``processes`` when ``workers`` > 1)
    plans the moves on ``workers`` workers (framework/program/parallel.py); a caller's
    ``executor`` runs the wavefronts."""
    kind = kind or ("processes" if workers > 1 else "serial")
    setup = Setup(job, seeder, refiners, seed, rate, int(n))
    with executor_for(kind, workers, setup) as pool:
        t0 = time.perf_counter()
        # the wavefronts here: a field pickled back from a worker costs about what it saves
        costs = move_costs(job, executor)
        arcs = job_arcs(job, costs)
        t1 = time.perf_counter()
        tour, bound, kind_of_bound = choose_order(job, arcs, solver_seconds)
        t2 = time.perf_counter()
        planner = Planner(job, costs, seeder, refiners, seed, rate, n)
        mine = tour_targets(job, tour)
        theirs = tour_targets(job, file_tour(arcs, job.n)) if given else []
        plan_all(planner, mine + theirs, pool)
        t3 = time.perf_counter()
    moves = [planner.move(a, b) for a, b in mine]
    given_moves = [planner.move(a, b) for a, b in theirs]
    own = {(a.name, b.name) for a, b in theirs} - {(a.name, b.name) for a, b in mine}
    res = ProgramResult(job, costs, arcs, tour, moves, bound, kind_of_bound, given_moves,
                        {"bounds": t1 - t0, "order": t2 - t1, "planning": t3 - t2}, planner)
    # the moves only the file's order has, in worker seconds (they are planned with the rest)
    res.given_seconds = float(sum(planner.cache[k].seconds for k in own))
    return res


def file_tour(arcs: Arcs, n: int) -> Tour:
    """The file's order, every stage forwards."""
    steps = tuple((i, False) for i in range(n))
    return Tour(steps, arcs.cost(steps))


__all__ = ["EXACT_STAGES", "ProgramResult", "choose_order", "file_tour", "nearest_neighbour",
           "plan_tour", "solve", "tour_targets"]
