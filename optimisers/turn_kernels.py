"""Numba kernel of the turn-penalised wavefront: A* over (cell, incoming direction, run length).

The state space is a band of cells mapped to compact ids (``band_id`` over the padded flat
grid, -1 outside the band or the grid), times the 3^m - 1 unit directions, times ``K`` run
lengths (``r = 0..K-1`` stands for a straight run of ``r + 1`` unit steps, ``K - 1`` for ``K``
or more). ``inc[0]`` is the cost of a run's first step, ``inc[k]`` (``1 <= k <= K``) the cost of
extending a run of ``k`` steps by one; from ``K`` steps on the increment is ``inc[K]``.
The heuristic ``hcost`` must be consistent (at most the cheapest step times the number of
steps left), so the first time a goal state is popped its cost is the optimum.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def _push(keys, vals, n, key, val):
    if n == keys.shape[0]:
        k2 = np.empty(2 * n, dtype=keys.dtype)
        v2 = np.empty(2 * n, dtype=vals.dtype)
        k2[:n] = keys
        v2[:n] = vals
        keys, vals = k2, v2
    i = n
    keys[i] = key
    vals[i] = val
    while i > 0:
        p = (i - 1) >> 1
        if keys[p] <= keys[i]:
            break
        keys[p], keys[i] = keys[i], keys[p]
        vals[p], vals[i] = vals[i], vals[p]
        i = p
    return keys, vals, n + 1


@njit(cache=True)
def _pop(keys, vals, n):
    """Remove the root; returns (key, val, new size)."""
    key, val = keys[0], vals[0]
    n -= 1
    keys[0] = keys[n]
    vals[0] = vals[n]
    i = 0
    while True:
        lft = 2 * i + 1
        if lft >= n:
            break
        c = lft
        if lft + 1 < n and keys[lft + 1] < keys[lft]:
            c = lft + 1
        if keys[i] <= keys[c]:
            break
        keys[c], keys[i] = keys[i], keys[c]
        vals[c], vals[i] = vals[i], vals[c]
        i = c
    return key, val, n


@njit(cache=True)
def turn_astar(band_id, cells, offsets, hcost, inc, K, start, goal, penalty):
    """Least-cost path from band cell ``start`` to band cell ``goal``.

    Returns ``(goal_state, cost, parent, pops)``; ``goal_state`` is -1 when the goal cannot
    be reached inside the band. A state id is ``(cell * nd + direction) * K + r``.

    Dominance: ``penalty`` is the most a corner can cost, ``max t(a) + t(b) - t(a + b)`` over
    run lengths ``a, b >= 1``. All states of a cell share its heuristic, so the first one
    popped has the cell's least cost ``g0``; from it every continuation of another state of
    the cell costs at most ``penalty`` more (turn into that state's direction: the first run
    costs ``t(k)`` instead of ``t(r + k) - t(r)``), so states with ``g > g0 + penalty`` are
    never needed and are dropped.
    """
    nb = cells.shape[0]
    nd = offsets.shape[0]
    ns = nb * nd * K
    g = np.full(ns, np.inf)
    parent = np.full(ns, -1, dtype=np.int32)
    closed = np.zeros(ns, dtype=np.uint8)
    g0 = np.full(nb, np.inf)
    keys = np.empty(1 << 14, dtype=np.float64)
    vals = np.empty(1 << 14, dtype=np.int64)
    n = 0
    for d in range(nd):
        c = band_id[cells[start] + offsets[d]]
        if c < 0:
            continue
        s = (c * nd + d) * K
        g[s] = inc[0]
        keys, vals, n = _push(keys, vals, n, inc[0] + hcost[c], s)
    pops = 0
    while n > 0:
        _, s, n = _pop(keys, vals, n)
        if closed[s]:
            continue
        closed[s] = 1
        r = s % K
        cd = s // K
        d = cd % nd
        c = cd // nd
        if g[s] > g0[c] + penalty:
            continue
        if g[s] < g0[c]:
            g0[c] = g[s]
        pops += 1
        if c == goal:
            return s, g[s], parent, pops
        base = cells[c]
        gs = g[s]
        for d2 in range(nd):
            c2 = band_id[base + offsets[d2]]
            if c2 < 0:
                continue
            if d2 == d:
                r2 = r + 1 if r + 1 < K else K - 1
                ng = gs + inc[r + 1]
            else:
                r2 = 0
                ng = gs + inc[0]
            if ng > g0[c2] + penalty:
                continue
            s2 = (c2 * nd + d2) * K + r2
            if ng < g[s2]:
                g[s2] = ng
                parent[s2] = s
                keys, vals, n = _push(keys, vals, n, ng + hcost[c2], s2)
    return -1, np.inf, parent, pops
