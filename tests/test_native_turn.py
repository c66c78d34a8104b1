"""The C kernels of optimisers/turn_kernels.py (framework/native/turn.c): the turn-penalised
A* and the step-penalty A*, checked against plain Dijkstra searches on random grids."""

from __future__ import annotations

import heapq

import numpy as np
import pytest

from framework.drives import DriveLimits
from framework.wavefront import distance_field, padded_layout
from optimisers.turn_kernels import penalty_astar, turn_astar
from seeders.turn_wavefront import corner_penalty, run_increments


def _random_free(rng: np.random.Generator, m: int, L: int) -> np.ndarray:
    shape = (L + 1,) * m
    g = np.indices(shape).reshape(m, -1).T.astype(float)
    forb = rng.random(len(g)) < 0.05
    for _ in range(int(rng.integers(1, 4))):
        c, r = rng.uniform(0, L, m), rng.uniform(0.1, 0.3) * L
        forb |= ((g - c) ** 2).sum(axis=1) <= r * r
    return ~forb.reshape(shape)


def _ends(rng: np.random.Generator, free: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    cells = np.argwhere(free)
    return cells[0], cells[-1 - int(rng.integers(3))]


def _dijkstra(nbrs, start_states, step_cost, is_goal) -> float:
    """Least cost over a generic state graph (``nbrs(s)`` yields ``(s2, move)``)."""
    heap = list(start_states)
    heapq.heapify(heap)
    done = set()
    while heap:
        g, s = heapq.heappop(heap)
        if s in done:
            continue
        done.add(s)
        if is_goal(s):
            return g
        for s2, move in nbrs(s):
            if s2 not in done:
                heapq.heappush(heap, (g + step_cost(s, move), s2))
    return np.inf


@pytest.mark.parametrize("m, L, seed", [(2, 10, 0), (2, 18, 1), (3, 6, 2), (2, 14, 3)])
def test_penalty_astar_is_the_least_cost_path(m, L, seed):
    rng = np.random.default_rng(seed)
    free = _random_free(rng, m, L)
    a, b = _ends(rng, free)
    pad = np.pad(free, 1)
    strides, offsets = padded_layout(free.shape)
    pen = np.where(pad, rng.uniform(0, 3, pad.shape), 0.0).ravel()
    dist = distance_field(free, b)
    hc = np.pad(np.where(dist >= 0, dist, 0).astype(float), 1).ravel()
    start, goal = int((a + 1) @ strides), int((b + 1) @ strides)
    flat = pad.ravel()
    path = penalty_astar(flat, offsets, pen, hc, start, goal)

    def nbrs(c):
        return [(c + o, o) for o in offsets if flat[c + o]]

    best = _dijkstra(nbrs, [(0.0, start)], lambda c, o: 1.0 + pen[c + o], lambda c: c == goal)
    if dist[tuple(a)] < 0:
        assert len(path) == 0 and best == np.inf
        return
    assert path[0] == start and path[-1] == goal and flat[path].all()
    assert np.all(np.isin(np.diff(path), offsets))
    assert float(np.sum(1.0 + pen[path[1:]])) == pytest.approx(best, rel=1e-12)


def test_penalty_astar_unreachable_goal_is_empty():
    free = np.ones((6, 5), dtype=bool)
    free[:, 2] = False
    pad = np.pad(free, 1)
    strides, offsets = padded_layout(free.shape)
    z = np.zeros(pad.size)
    out = penalty_astar(pad.ravel(), offsets, z, z, int(np.dot([1, 1], strides)), int(np.dot([1, 5], strides)))
    assert out.dtype == np.int64 and out.shape == (0,)


def _band(free: np.ndarray):
    pad = np.zeros(tuple(np.array(free.shape) + 2), dtype=bool)
    pad[(slice(1, -1),) * free.ndim] = free
    cells = np.flatnonzero(pad).astype(np.int64)
    band_id = np.full(pad.size, -1, dtype=np.int32)
    band_id[cells] = np.arange(len(cells))
    return cells, band_id


@pytest.mark.parametrize("m, L, seed", [(2, 10, 0), (2, 16, 1), (3, 5, 2)])
def test_turn_astar_finds_the_optimum_of_the_run_cost_model(m, L, seed):
    rng = np.random.default_rng(seed)
    free = _random_free(rng, m, L)
    a, b = _ends(rng, free)
    dist = distance_field(free, b)
    if dist[tuple(a)] < 0:
        pytest.skip("ends in different components")
    lim = DriveLimits(vmax=float(rng.uniform(0.5, 2)), amax=float(rng.uniform(0.2, 3)))
    inc = run_increments(lim, 1.0 / L)
    K = len(inc) - 1
    cells, band_id = _band(free)
    strides, offsets = padded_layout(free.shape)
    nd = len(offsets)
    coords = np.stack(np.unravel_index(cells, tuple(np.array(free.shape) + 2)), axis=1) - 1
    hcost = dist[tuple(coords.T)].astype(float) * float(inc.min())
    start = int(band_id[int((a + 1) @ strides)])
    goal = int(band_id[int((b + 1) @ strides)])
    pen = corner_penalty(inc) * (1 + 1e-12) + 1e-12
    s, cost, parent, pops, pushes = turn_astar(band_id, cells, offsets, hcost, inc, K, start, goal, pen, np.inf)

    def nbrs(state):  # (cell, direction, r) with r the run's steps minus one, capped at K - 1
        c, d, r = state
        for d2 in range(nd):
            c2 = int(band_id[cells[c] + offsets[d2]])
            if c2 >= 0:
                yield (c2, d2, min(r + 1, K - 1) if d2 == d else 0), (d2 == d, r)

    first = [(inc[0], (int(band_id[cells[start] + offsets[d]]), d, 0)) for d in range(nd)
             if band_id[cells[start] + offsets[d]] >= 0]
    best = _dijkstra(nbrs, first, lambda st, mv: inc[mv[1] + 1] if mv[0] else inc[0],
                     lambda st: st[0] == goal)
    assert s >= 0 and cost == pytest.approx(best, rel=1e-12) and 0 < pops <= pushes
    # the parent chain is a unit-step path from a neighbour of start to goal of that cost
    chain = []
    while s >= 0:
        chain.append(s)
        s = int(parent[s])
    chain = chain[::-1]
    c_of = [st // (nd * K) for st in chain]
    d_of = [st // K % nd for st in chain]
    assert c_of[-1] == goal
    assert band_id[cells[start] + offsets[d_of[0]]] == c_of[0]
    for i in range(1, len(chain)):
        assert band_id[cells[c_of[i - 1]] + offsets[d_of[i]]] == c_of[i]
    # recount: a run of k steps costs inc[0] + inc[1] + ... + inc[k - 1] (inc[K] from K on)
    total, run = 0.0, 0
    for i, d in enumerate(d_of):
        run = run + 1 if i and d == d_of[i - 1] else 1
        total += inc[0] if run == 1 else inc[min(run - 1, K)]
    assert total == pytest.approx(cost, rel=1e-12)
    # a bound below the optimum: nothing reached
    s2, cost2, _, _, _ = turn_astar(band_id, cells, offsets, hcost, inc, K, start, goal, pen, 0.5 * best)
    assert s2 == -1 and cost2 == np.inf


def test_turn_astar_rejects_mismatched_inputs():
    free = np.ones((4, 4), dtype=bool)
    cells, band_id = _band(free)
    _, offsets = padded_layout(free.shape)
    with pytest.raises(ValueError, match="increments"):
        turn_astar(band_id, cells, offsets, np.zeros(len(cells)), np.ones(2), 3, 0, 5, 1.0, np.inf)
