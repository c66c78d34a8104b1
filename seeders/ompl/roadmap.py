"""Roadmap queries on a planner's graph (numpy / scipy, in the parent or in a child).

- ``planner_graph``: a roadmap planner's vertices and undirected edges, read through OMPL's
  ``PlannerData``.
- ``edge_weights``: the problem's objective (eq. 3 by default) of each straight edge.
- ``shortest_path``: Dijkstra from the start to the goal vertex.
- ``roadmap_paths``: the shortest path, then alternatives by the penalty method.
- ``connected``: whether the start and goal vertices are in one component.
"""

from __future__ import annotations

import numpy as np

from framework.motion.objective import Objective


def planner_graph(planner, si, m: int) -> tuple[np.ndarray, np.ndarray, int, int]:
    """A roadmap planner's graph: ``(V (n, m), E (k, 2) undirected, start, goal)``."""
    from ompl import base as ob

    pd = ob.PlannerData(si)
    planner.getPlannerData(pd)
    n = pd.numVertices()
    V = np.empty((n, m))
    edges: list[tuple[int, int]] = []
    for i in range(n):
        s = pd.getVertex(i).getState()
        for j in range(m):
            V[i, j] = s[j]
        for k in pd.getEdges(i):
            if k > i:
                edges.append((i, int(k)))
    E = np.array(edges, dtype=np.int64).reshape(-1, 2)
    start = pd.getStartIndex(0) if pd.numStartVertices() else -1
    goal = pd.getGoalIndex(0) if pd.numGoalVertices() else -1
    return V, E, int(start), int(goal)


# --- roadmap queries (numpy / scipy, parent or child) ----------------------------------------


def edge_weights(V: np.ndarray, E: np.ndarray, h: float, objective: Objective) -> np.ndarray:
    """The objective's cost of each roadmap edge (vertices in index units)."""
    return objective.segment_costs((V[E[:, 1]] - V[E[:, 0]]) * h)


def shortest_path(n: int, E: np.ndarray, w: np.ndarray, s: int, g: int) -> list[int] | None:
    """Dijkstra on the undirected roadmap; the vertex list ``s .. g`` or None."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import dijkstra

    if s < 0 or g < 0 or not len(E):
        return None
    # zero-length edges would vanish from a sparse matrix; they cost a hair instead
    ww = np.maximum(w, 1e-12)
    A = coo_matrix((np.concatenate([ww, ww]), (np.concatenate([E[:, 0], E[:, 1]]), np.concatenate([E[:, 1], E[:, 0]]))), shape=(n, n)).tocsr()
    dist, pred = dijkstra(A, directed=True, indices=s, return_predecessors=True)
    if not np.isfinite(dist[g]):
        return None
    out = [g]
    while out[-1] != s:
        out.append(int(pred[out[-1]]))
    return out[::-1]


def roadmap_paths(V: np.ndarray, E: np.ndarray, s: int, g: int, h: float, objective: Objective,
                  k: int, penalty: float = 0.25) -> list[np.ndarray]:
    """Up to ``k`` roadmap paths ``s -> g``: the shortest, then alternatives found by raising
    the weight of every edge already used by ``1 + penalty`` per use (the penalty method).
    Paths are returned as point arrays in index units; they may repeat."""
    w = edge_weights(V, E, h, objective)
    key = {(int(a), int(b)): i for i, (a, b) in enumerate(E)}
    out = []
    for _ in range(k):
        p = shortest_path(len(V), E, w, s, g)
        if p is None:
            break
        out.append(V[p])
        for a, b in zip(p[:-1], p[1:], strict=True):
            i = key.get((a, b), key.get((b, a)))
            w[i] *= 1.0 + penalty
    return out


def connected(n: int, E: np.ndarray, s: int, g: int) -> bool:
    """Are vertices ``s`` and ``g`` in one component of the undirected roadmap?"""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    if s < 0 or g < 0:
        return False
    A = coo_matrix((np.ones(len(E)), (E[:, 0], E[:, 1])), shape=(n, n))
    _, lab = connected_components(A, directed=False)
    return bool(lab[s] == lab[g])
