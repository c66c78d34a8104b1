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
def turn_astar(band_id, cells, offsets, hcost, inc, K, start, goal, penalty, upper):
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
    exceeds ``upper`` (a known duration).
    """
    nb = cells.shape[0]
    nd = offsets.shape[0]
    nbr = np.empty((nb, nd), dtype=np.int32)  # band id of each neighbour, -1 outside
    for c in range(nb):
        for d in range(nd):
            nbr[c, d] = band_id[cells[c] + offsets[d]]
    gh = np.empty((nb, 2))  # per cell: least cost reached so far (g0), heuristic
    gh[:, 0] = np.inf
    gh[:, 1] = hcost
    ns = nb * nd * K
    g = np.full(ns, np.inf)
    parent = np.full(ns, -1, dtype=np.int32)
    keys = np.empty(1 << 14, dtype=np.float64)
    vals = np.empty(1 << 14, dtype=np.int64)
    n = 0
    for d in range(nd):
        c = nbr[start, d]
        if c < 0:
            continue
        s = (c * nd + d) * K
        g[s] = inc[0]
        gh[c, 0] = min(gh[c, 0], inc[0])
        keys, vals, n = _push(keys, vals, n, inc[0] + gh[c, 1], s)
    pops = 0
    pushes = n
    while n > 0:
        key, s, n = _pop(keys, vals, n)
        r = s % K
        cd = s // K
        d = cd % nd
        c = cd // nd
        gs = g[s]
        if key > gs + gh[c, 1] or gs > gh[c, 0] + penalty:
            continue  # stale (the state was reached cheaper since) or dominated
        pops += 1
        if c == goal:
            return s, gs, parent, pops, pushes
        for d2 in range(nd):
            c2 = nbr[c, d2]
            if c2 < 0:
                continue
            if d2 == d:
                r2 = r + 1 if r + 1 < K else K - 1
                ng = gs + inc[r + 1]
            else:
                r2 = 0
                ng = gs + inc[0]
            f = ng + gh[c2, 1]
            if ng > gh[c2, 0] + penalty or f > upper:
                continue
            s2 = (c2 * nd + d2) * K + r2
            if ng < g[s2]:
                g[s2] = ng
                parent[s2] = s
                if ng < gh[c2, 0]:
                    gh[c2, 0] = ng
                keys, vals, n = _push(keys, vals, n, f, s2)
                pushes += 1
    return -1, np.inf, parent, pops, pushes


@njit(cache=True)
def penalty_astar(free_flat, offsets, penalty, hcost, start, goal):
    """Least-cost path over the padded flat grid ``free_flat`` (neighbour ``offsets``), a step
    into cell ``c`` costing ``1 + penalty[c]``; ``hcost`` is a consistent heuristic (the
    wavefront's step count to the goal). Returns the flat cells from ``start`` to ``goal``
    (empty when the goal is not reached)."""
    n = free_flat.shape[0]
    g = np.full(n, np.inf)
    parent = np.full(n, -1, dtype=np.int64)
    done = np.zeros(n, dtype=np.bool_)
    keys = np.empty(1 << 14, dtype=np.float64)
    vals = np.empty(1 << 14, dtype=np.int64)
    g[start] = 0.0
    keys, vals, size = _push(keys, vals, 0, hcost[start], start)
    while size > 0:
        _, c, size = _pop(keys, vals, size)
        if done[c]:
            continue
        done[c] = True
        if c == goal:
            break
        for o in offsets:
            c2 = c + o
            if not free_flat[c2] or done[c2]:
                continue
            ng = g[c] + 1.0 + penalty[c2]
            if ng < g[c2]:
                g[c2] = ng
                parent[c2] = c
                keys, vals, size = _push(keys, vals, size, ng + hcost[c2], c2)
    if not done[goal]:
        return np.empty(0, dtype=np.int64)
    k = 0
    c = goal
    while c >= 0:
        k += 1
        c = parent[c]
    out = np.empty(k, dtype=np.int64)
    c = goal
    while c >= 0:
        k -= 1
        out[k] = c
        c = parent[c]
    return out
