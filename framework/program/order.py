"""The order of the stages: an asymmetric TSP with one direction choice per reversible stage
(docs/program.md).

A *variant* is a stage machined forwards (start -> end) or, if reversible, backwards. The
positioning move from variant ``u`` to variant ``w`` costs ``W[u, w]`` (the bound from
``u``'s exit to ``w``'s entry); ``first[w]`` is the move from home to ``w``'s entry and
``last[u]`` the move from ``u``'s exit back home (zeros without home: the job starts at
its first stage and ends at its last). A tour visits exactly one variant of every stage.

- ``held_karp``: exact dynamic programming over subsets of stages (small programs);
- ``routing``: OR-Tools' routing solver, variants of one stage as a disjunction;
- ``fixed_directions``: the file's order, the best direction of each stage (a chain DP);
- ``assignment_bound``: the assignment relaxation (``scipy.optimize.linear_sum_assignment``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from framework.base.errors import TripodError
from framework.program.costs import Costs
from framework.program.spec import Job

#: costs go to OR-Tools as integers in these units per second
SCALE = 1e6


@dataclass(frozen=True)
class Tour:
    """Stages in execution order, each ``(stage, reversed)``, and the sum of its move bounds."""

    steps: tuple[tuple[int, bool], ...]
    cost: float


@dataclass(frozen=True)
class Arcs:
    """Variants ``(stage, reversed)`` and their costs ``W``, ``first``, ``last`` (seconds)."""

    variants: tuple[tuple[int, bool], ...]
    W: np.ndarray
    first: np.ndarray
    last: np.ndarray
    n: int

    def of_stage(self, i: int) -> list[int]:
        return [k for k, (s, _) in enumerate(self.variants) if s == i]

    def cost(self, steps) -> float:
        """Sum of the move bounds of a tour given as ``(stage, reversed)`` steps."""
        ix = {v: k for k, v in enumerate(self.variants)}
        ks = [ix[(int(s), bool(r))] for s, r in steps]
        total = self.first[ks[0]] + self.last[ks[-1]]
        return float(total + sum(self.W[a, b] for a, b in zip(ks[:-1], ks[1:], strict=True)))


def job_arcs(job: Job, costs: Costs) -> Arcs:
    """The variants of a job and the bound of every move between them."""
    variants = tuple((s.index, r) for s in job.stages for r in ((False, True) if s.reversible else (False,)))
    ent = [costs.key[job.stages[i].entry(r).name] for i, r in variants]
    ext = [costs.key[job.stages[i].exit(r).name] for i, r in variants]
    B = costs.bound
    W = B[np.ix_(ext, ent)]
    if job.home is not None:
        h = costs.key[job.home.name]
        first, last = B[h, ent], B[ext, h]
    else:
        first = last = np.zeros(len(variants))
    if not np.all(np.isfinite(W)) or not np.all(np.isfinite(first)) or not np.all(np.isfinite(last)):
        raise TripodError(_unreachable(job, costs))
    return Arcs(variants, W, np.asarray(first), np.asarray(last), job.n)


def _unreachable(job: Job, costs: Costs) -> str:
    bad = np.argwhere(~np.isfinite(costs.bound))[0]
    a, b = costs.targets[bad[0]].name, costs.targets[bad[1]].name
    return f"{b} cannot be reached from {a}: they lie in different components of the allowed grid"


def held_karp(arcs: Arcs) -> Tour:
    """The best tour, exactly, by dynamic programming over subsets of stages (Held-Karp),
    layer by layer in the number of stages visited; ``O(2^n V^2)`` with V variants."""
    n, V = arcs.n, len(arcs.variants)
    if n > 20:
        raise TripodError(f"Held-Karp is for small programs (n <= 20, got {n})")
    stage = np.array([s for s, _ in arcs.variants])
    dp = np.full((1 << n, V), math.inf)
    par = np.full((1 << n, V), -1, dtype=np.int64)
    for u in range(V):
        dp[1 << stage[u], u] = arcs.first[u]
    masks = np.arange(1 << n)
    pop = np.array([bin(m).count("1") for m in masks])
    for k in range(2, n + 1):
        layer = masks[pop == k]
        for j in range(n):
            ms = layer[(layer >> j) & 1 == 1]
            prev = ms ^ (1 << j)
            us = arcs.of_stage(j)
            vals = dp[prev][:, :, None] + arcs.W[None, :, us]  # (M, V, |us|)
            best = vals.argmin(axis=1)
            dp[ms[:, None], np.array(us)[None, :]] = np.take_along_axis(vals, best[:, None, :], 1)[:, 0, :]
            par[ms[:, None], np.array(us)[None, :]] = best
    full = (1 << n) - 1
    end = dp[full] + arcs.last
    u = int(np.argmin(end))
    cost = float(end[u])
    seq, mask = [], full
    while u >= 0:
        seq.append(arcs.variants[u])
        prev_u = int(par[mask, u])
        mask ^= 1 << int(stage[u])
        u = prev_u
    return Tour(tuple(reversed(seq)), cost)


def fixed_directions(arcs: Arcs, order: list[int]) -> Tour:
    """The stages in ``order``, each in its best direction (a chain DP, exact)."""
    groups = [arcs.of_stage(i) for i in order]
    best = {u: arcs.first[u] for u in groups[0]}
    back: list[dict[int, int]] = []
    for g in groups[1:]:
        nxt, bk = {}, {}
        for w in g:
            u = min(best, key=lambda x, w=w: best[x] + arcs.W[x, w])
            nxt[w], bk[w] = best[u] + arcs.W[u, w], u
        best = nxt
        back.append(bk)
    u = min(best, key=lambda x: best[x] + arcs.last[x])
    cost = float(best[u] + arcs.last[u])
    seq = [u]
    for bk in reversed(back):
        seq.append(bk[seq[-1]])
    return Tour(tuple(arcs.variants[k] for k in reversed(seq)), cost)


#: solutions of the guided local search (deterministic; ~1.5 s for 30 stages on 2 cores)
ROUTING_SOLUTIONS = 100


def routing(arcs: Arcs, seconds: float = 30.0, initial: Tour | None = None) -> Tour:
    """A tour from OR-Tools' routing solver (cheapest arc, then guided local search for
    ``ROUTING_SOLUTIONS`` solutions, at most ``seconds``; the count, not the clock, ends it,
    so the tour is reproducible): node 0 is home (or a free depot), node ``1 + k`` is variant ``k``, the
    variants of a stage form a disjunction of which exactly one is visited."""
    from ortools.constraint_solver import pywrapcp, routing_enums_pb2

    V = len(arcs.variants)
    M = np.zeros((V + 1, V + 1))
    M[0, 1:], M[1:, 0], M[1:, 1:] = arcs.first, arcs.last, arcs.W
    cost = np.rint(M * SCALE).astype(np.int64).tolist()
    manager = pywrapcp.RoutingIndexManager(V + 1, 1, 0)
    model = pywrapcp.RoutingModel(manager)
    cb = model.RegisterTransitCallback(
        lambda a, b: cost[manager.IndexToNode(a)][manager.IndexToNode(b)])
    model.SetArcCostEvaluatorOfAllVehicles(cb)
    for i in range(arcs.n):
        ks = arcs.of_stage(i)
        if len(ks) > 1:
            model.AddDisjunction([manager.NodeToIndex(1 + k) for k in ks])
    params = pywrapcp.DefaultRoutingSearchParameters()
    params.first_solution_strategy = routing_enums_pb2.FirstSolutionStrategy.PATH_CHEAPEST_ARC
    params.local_search_metaheuristic = routing_enums_pb2.LocalSearchMetaheuristic.GUIDED_LOCAL_SEARCH
    params.solution_limit = ROUTING_SOLUTIONS  # the same tour on any machine, under any load
    params.time_limit.FromMilliseconds(max(1, int(seconds * 1000)))  # a cap, rarely reached
    sol = None
    if initial is not None:
        ix = {v: k for k, v in enumerate(arcs.variants)}
        route = [manager.NodeToIndex(1 + ix[s]) for s in initial.steps]
        start = model.ReadAssignmentFromRoutes([route], True)
        sol = model.SolveFromAssignmentWithParameters(start, params) if start is not None else None
    if sol is None:
        sol = model.SolveWithParameters(params)
    if sol is None:
        raise TripodError("the routing solver found no tour")
    idx, steps = model.Start(0), []
    while not model.IsEnd(idx := sol.Value(model.NextVar(idx))):
        steps.append(arcs.variants[manager.IndexToNode(idx) - 1])
    return Tour(tuple(steps), arcs.cost(steps))


def assignment_bound(arcs: Arcs, home: bool) -> float:
    """The assignment relaxation: every stage gets one successor (a stage or the depot), each
    pair's cost the minimum over both directions of both stages; a lower bound on every tour."""
    from scipy.optimize import linear_sum_assignment

    n = arcs.n
    stage = np.array([s for s, _ in arcs.variants])
    C = np.full((n + 1, n + 1), math.inf)
    for a in range(n):
        for b in range(n):
            if a != b:
                C[a, b] = arcs.W[np.ix_(stage == a, stage == b)].min()
        C[a, n] = arcs.last[stage == a].min() if home else 0.0
        C[n, a] = arcs.first[stage == a].min() if home else 0.0
    big = 1e3 * (float(np.nanmax(np.where(np.isfinite(C), C, 0.0))) + 1.0)
    Cf = np.where(np.isfinite(C), C, big)
    r, c = linear_sum_assignment(Cf)
    return float(Cf[r, c].sum())


__all__ = ["Arcs", "Tour", "assignment_bound", "fixed_directions", "held_karp", "job_arcs", "routing"]
