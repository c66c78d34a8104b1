"""Helpers shared by the search-based seeders (genetic, swarm, decomposition).

Everything works on grid cells in index units. The path operations (``connect``,
``shortcut``, ``unit_line``, ...) live in ``framework.planning.paths``; here:

- ``reach_mask``: the allowed cells of the goal's component (``problem.dist >= 0``); a
  waypoint there can always be joined to C0 and CK by unit steps.
- ``repair``: every unsafe segment of a waypoint sequence replaced by a shortcut
  ``connect`` path, so the result is point-safe and segment-safe.
- ``batch_objective``: the penalised objective (``problem.objective``) of a whole population
  in one safety call.
- ``Pool``: distinct safe trajectories with their objective, best first.

All randomness comes from the ``numpy.random.Generator`` passed in.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable

import numpy as np

from framework.motion.trajectory import Trajectory
from framework.planning.paths import (  # noqa: F401  (re-exported for the seeders)
    connect,
    dedupe,
    erase_loops,
    merge_collinear,
    shortcut,
    unit_line,
)
from framework.planning.snap import nearest_cells as snap  # noqa: F401
from framework.planning.snap import rasterise, reach_mask  # noqa: F401  (re-exported for the seeders)
from framework.problem import Problem
from framework.space.safety import path_safety, points_safe, segments_safe


def full_path(problem: Problem, inner: np.ndarray) -> np.ndarray:
    """``C0, inner..., CK`` as one ``(k + 2, m)`` array."""
    inner = np.asarray(inner, dtype=np.int64).reshape(-1, problem.m)
    return np.vstack([np.array(problem.start)[None], inner, np.array(problem.goal)[None]])


def repair(problem: Problem, path: np.ndarray, rng: np.random.Generator, margin: int = 3,
           limit: int | None = None, max_margin: int | None = None) -> np.ndarray | None:
    """Replace unsafe segments of a waypoint sequence (cells of the goal's component) by
    shortcut ``connect`` paths. ``limit`` repairs only that many (the first ones).

    With ``limit=None`` and ``max_margin=None`` the result is point-safe and segment-safe;
    with a ``max_margin`` cap, ``None`` when some segment cannot be reconnected locally.
    """
    path = dedupe(path)
    ok = segments_safe(problem.free, path[:-1], path[1:])
    if ok.all():
        return path
    bad = np.flatnonzero(~ok)
    if limit is not None:
        bad = bad[:limit]
    parts: list[np.ndarray] = []
    prev = 0
    for s in bad:
        parts.append(path[prev:s])
        det = connect(problem, path[s], path[s + 1], rng, margin, max_margin=max_margin)
        if det is None and max_margin is not None:
            return None
        if det is None:  # cannot happen inside one component; keep the caller's contract
            raise RuntimeError(f"cells {path[s].tolist()} and {path[s + 1].tolist()} are not connected")
        parts.append(shortcut(problem.free, det)[:-1])
        prev = s + 1
    parts.append(path[prev:])
    return dedupe(np.concatenate(parts))


def objective_of(problem: Problem, path: np.ndarray) -> float:
    """The problem's objective of a cell path (``Objective.grid_path_cost``)."""
    return problem.objective.grid_path_cost(np.asarray(path, dtype=np.int64), problem.grid.h)


def batch_objective(problem: Problem, paths: list[np.ndarray], penalty: float) -> tuple[np.ndarray, np.ndarray]:
    """Objective with penalty of many cell paths, all segments in one ``segments_safe`` call.

    Returns ``(F_penalised, n_unsafe)`` per path. Each unsafe segment costs
    ``penalty * (1 + 2 * blocked / L)`` drive ranges, where ``blocked`` counts the forbidden
    cells met at unit spacing along it: the penalty is graded (a segment that only clips an
    obstacle ranks better than one that runs through it), and a safe path always beats an
    unsafe one of similar length.
    """
    counts = np.array([len(p) - 1 for p in paths])
    a = np.concatenate([p[:-1] for p in paths])
    b = np.concatenate([p[1:] for p in paths])
    ok = segments_safe(problem.free, a, b)
    cheb = np.abs(b - a).max(axis=1)
    h, L = problem.grid.h, problem.grid.L
    seg_f = problem.objective.grid_segment_costs(b - a, h)
    span = L * h
    bad = np.flatnonzero(~ok)
    if len(bad):
        k = np.maximum(cheb[bad], 1)
        reps = k + 1
        seg = np.repeat(np.arange(len(bad)), reps)
        first = np.cumsum(reps) - reps
        t = (np.arange(int(reps.sum())) - first[seg]) / k[seg]
        pts = a[bad][seg] + t[:, None] * (b - a)[bad][seg]
        blocked = np.add.reduceat((~points_safe(problem.free, pts)).astype(np.int64), first)
        seg_f[bad] += penalty * span * (1.0 + 2.0 * blocked / L)
    starts = np.concatenate([[0], np.cumsum(counts)[:-1]])
    F = np.add.reduceat(seg_f, starts)
    unsafe = np.add.reduceat((~ok).astype(np.int64), starts)
    empty = counts == 0
    F[empty] = 0.0
    unsafe[empty] = 0
    return F, unsafe


class Pool:
    """Distinct safe cell paths with their objective; ``best(n)`` returns the n lowest."""

    def __init__(self, problem: Problem) -> None:
        self.problem = problem
        self._items: dict[bytes, tuple[float, np.ndarray]] = {}

    def __len__(self) -> int:
        return len(self._items)

    def __contains__(self, path: np.ndarray) -> bool:
        return np.ascontiguousarray(path, dtype=np.int64).tobytes() in self._items

    def add(self, path: np.ndarray, F: float | None = None, checked: bool = False) -> bool:
        """Add ``path`` if it is new, starts at C0, ends at CK and is safe (core check)."""
        path = np.ascontiguousarray(path, dtype=np.int64)
        key = path.tobytes()
        if key in self._items:
            return False
        p = self.problem
        if tuple(path[0]) != tuple(p.start) or tuple(path[-1]) != tuple(p.goal):
            return False
        if not checked:
            pt, seg = path_safety(p.free, path)
            if not (pt.all() and seg.all()):
                return False
        self._items[key] = (objective_of(p, path) if F is None else float(F), path)
        return True

    def first(self, n: int) -> list[np.ndarray]:
        """The first ``n`` paths added (generation order)."""
        return [p for _, p in list(self._items.values())[:n]]

    def best(self, n: int) -> list[np.ndarray]:
        items = list(self._items.values())
        order = np.argsort(np.array([f for f, _ in items]), kind="stable")
        return [items[i][1] for i in order[:n]]


def fill(pool: Pool, n: int, make: Callable[[], np.ndarray | None], attempts: int) -> int:
    """Call ``make`` until the pool holds ``n`` paths or ``attempts`` run out; returns tries."""
    tries = 0
    while len(pool) < n and tries < attempts:
        tries += 1
        path = make()
        if path is not None:
            pool.add(path)
    return tries


def to_trajectories(problem: Problem, paths: Iterable[np.ndarray]) -> list[Trajectory]:
    return [problem.trajectory(p) for p in paths]


def shortfall_reason(name: str, got: int, n: int, detail: str) -> str:
    return "" if got >= n else f"{name}: only {got} distinct safe trajectories of {n} asked ({detail})"


def index_scale(problem: Problem, frac: float) -> int:
    """``frac`` of the grid resolution L, in whole cells (at least 1)."""
    return max(1, int(math.ceil(frac * problem.grid.L)))
