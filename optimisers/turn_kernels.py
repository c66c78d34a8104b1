"""Kernels of the turn-penalised wavefront, in C (framework/native/turn.c): A* over (cell,
incoming direction, run length), and fir's A* with a per-cell step penalty.

The state space is a band of cells mapped to compact ids (``band_id`` over the padded flat
grid, -1 outside the band or the grid), times the 3^m - 1 unit directions, times ``K`` run
lengths (``r = 0..K-1`` stands for a straight run of ``r + 1`` unit steps, ``K - 1`` for ``K``
or more). ``inc[0]`` is the cost of a run's first step, ``inc[k]`` (``1 <= k <= K``) the cost of
extending a run of ``k`` steps by one; from ``K`` steps on the increment is ``inc[K]``.
The heuristic ``hcost`` must be consistent (at most the cheapest step times the number of
steps left), so the first time a goal state is popped its cost is the optimum.
"""

from __future__ import annotations

from collections.abc import Callable
from functools import cache

import numpy as np

from framework import native
from framework.native import F64, I64, PTR, ptr

#: the C functions: result type, then argument types
_SIGNATURES = {
    "tp_turn_astar": (I64, PTR, PTR, I64, PTR, I64, PTR, PTR, I64, I64, I64, F64, F64,
                      PTR, PTR, PTR),
    "tp_turn_penalty_astar": (I64, PTR, I64, PTR, I64, PTR, PTR, I64, I64, PTR),
}


@cache
def _kernel(name: str) -> Callable:
    """The ctypes function ``name`` with its signature, made once per process."""
    return native.fn(name, *_SIGNATURES[name])


def turn_astar(band_id: np.ndarray, cells: np.ndarray, offsets: np.ndarray, hcost: np.ndarray,
               inc: np.ndarray, K: int, start: int, goal: int, penalty: float,
               upper: float) -> tuple[int, float, np.ndarray, int, int]:
    """Least-cost path from band cell ``start`` to band cell ``goal``.

    Returns ``(goal_state, cost, parent, pops, pushes)``; ``goal_state`` is -1 when the
    goal cannot be reached inside the band at a cost of at most ``upper``. A state id is
    ``(cell * nd + direction) * K + r``.

    Dominance: ``penalty`` is the most a corner can cost, ``max t(a) + t(b) - t(a + b)`` over
    run lengths ``a, b >= 1``. From a state of cost ``g0`` at a cell, every continuation of
    another state of that cell costs at most ``penalty`` more (turn into that state's
    direction: the first run costs ``t(k)`` instead of ``t(r + k) - t(r)``). So a state with
    ``g > g0 + penalty`` (``g0`` the least cost reached at its cell so far) lies on no
    optimal path: replacing its start by the other state gives a strictly cheaper one. Such
    states are never pushed, nor expanded; neither are states whose ``g + heuristic``
    exceeds ``upper`` (a known duration). C: ``tp_turn_astar`` in framework/native/turn.c.
    """
    band_id = np.ascontiguousarray(band_id, dtype=np.int32)
    cells = np.ascontiguousarray(cells, dtype=np.int64)
    offsets = np.ascontiguousarray(offsets, dtype=np.int64)
    hcost = np.ascontiguousarray(hcost, dtype=np.float64)
    inc = np.ascontiguousarray(inc, dtype=np.float64)
    nb, nd, K = len(cells), len(offsets), int(K)
    if len(hcost) != nb or len(inc) < K + 1 or K < 1:
        raise ValueError(f"turn_astar: {nb} cells, {len(hcost)} heuristics, "
                         f"{len(inc)} increments, K={K}")
    parent = np.empty(nb * nd * K, dtype=np.int32)
    cost = np.empty(1)
    counts = np.zeros(2, dtype=np.int64)
    f = _kernel("tp_turn_astar")
    s = f(ptr(band_id), ptr(cells), nb, ptr(offsets), nd, ptr(hcost), ptr(inc), K, int(start),
          int(goal), float(penalty), float(upper), ptr(parent), ptr(cost), ptr(counts))
    if s == -2:
        raise MemoryError(f"turn_astar: out of memory ({nb * nd * K} states)")
    return int(s), float(cost[0]), parent, int(counts[0]), int(counts[1])


def penalty_astar(free_flat: np.ndarray, offsets: np.ndarray, penalty: np.ndarray,
                  hcost: np.ndarray, start: int, goal: int) -> np.ndarray:
    """Least-cost path over the padded flat grid ``free_flat`` (neighbour ``offsets``), a step
    into cell ``c`` costing ``1 + penalty[c]``; ``hcost`` is a consistent heuristic (the
    wavefront's step count to the goal). Returns the flat cells from ``start`` to ``goal``
    (empty when the goal is not reached). C: ``tp_turn_penalty_astar``."""
    free_flat = np.ascontiguousarray(free_flat, dtype=np.uint8)
    offsets = np.ascontiguousarray(offsets, dtype=np.int64)
    penalty = np.ascontiguousarray(penalty, dtype=np.float64)
    hcost = np.ascontiguousarray(hcost, dtype=np.float64)
    n = len(free_flat)
    if len(penalty) != n or len(hcost) != n:
        raise ValueError(f"penalty_astar: {n} cells, {len(penalty)} penalties, "
                         f"{len(hcost)} heuristics")
    path = np.empty(n, dtype=np.int64)  # a path visits distinct cells; pages untouched stay free
    f = _kernel("tp_turn_penalty_astar")
    k = f(ptr(free_flat), n, ptr(offsets), len(offsets), ptr(penalty), ptr(hcost), int(start),
          int(goal), ptr(path))
    if k == -2:
        raise MemoryError(f"penalty_astar: out of memory ({n} cells)")
    return path[:k].copy()
