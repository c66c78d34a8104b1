"""Point and segment safety (exact voxel traversal) and the certified lower bound."""

import heapq
import itertools

import numpy as np
import pytest

from framework.space.safety import path_safety, points_safe, segments_safe
from framework.space.wavefront import distance_field, neighbour_steps


def test_unit_steps_between_allowed_cells_are_safe():
    rng = np.random.default_rng(0)
    for m in (2, 3):
        free = rng.random((7,) * m) < 0.6
        cells = np.argwhere(free)
        a, b = [], []
        for c in cells:
            for s in neighbour_steps(m):
                n = c + s
                if np.all((n >= 0) & (n < 7)) and free[tuple(n)]:
                    a.append(c)
                    b.append(n)
        assert segments_safe(free, np.array(a), np.array(b)).all()
        # float lengths with rounding noise must not turn a corner into a detour
        noise = rng.normal(0, 1e-10, (len(a), m))
        assert segments_safe(free, np.array(a) + noise, np.array(b) - noise).all()


def test_unit_step_to_forbidden_cell_is_unsafe():
    free = np.ones((3, 3), dtype=bool)
    free[1, 1] = False
    assert not segments_safe(free, [[0, 0]], [[1, 1]])[0]


def test_long_step_clipping_a_forbidden_cell_is_caught():
    free = np.ones((6, 6), dtype=bool)
    free[2, 1] = False
    # (0,0) -> (5,2): passes through the voxel of (2,1) (at x=2, y=0.8)
    assert points_safe(free, [[0, 0], [5, 2]]).all()
    assert not segments_safe(free, [[0, 0]], [[5, 2]])[0]
    free2 = np.ones((6, 6), dtype=bool)
    free2[2, 2] = False  # (2,2) is not touched: at x in (1.5, 2.5), y in (0.6, 1.0)
    assert segments_safe(free2, [[0, 0]], [[5, 2]])[0]


def test_touching_only_a_corner_does_not_count():
    free = np.ones((3, 3), dtype=bool)
    free[0, 1] = False
    free[1, 0] = False
    # the diagonal (0,0) -> (1,1) passes the corner (0.5, 0.5) shared with both forbidden cells
    assert segments_safe(free, [[0, 0]], [[1, 1]])[0]
    # but a segment that is slightly off the diagonal enters one of them
    assert not segments_safe(free, [[0, 0]], [[1, 1.2]])[0]


def test_sampling_agrees_with_traversal_on_random_segments():
    """Dense sampling finds a subset of the traversed cells; traversal must be as strict."""
    rng = np.random.default_rng(3)
    free = rng.random((12, 12, 12)) < 0.85
    a = rng.uniform(0, 11, (300, 3))
    b = rng.uniform(0, 11, (300, 3))
    exact = segments_safe(free, a, b)
    t = np.linspace(0, 1, 4001)[:, None]
    for k in range(300):
        pts = a[k] + t * (b[k] - a[k])
        sampled = free[tuple(np.floor(pts + 0.5).astype(int).T)].all()
        if exact[k]:
            assert sampled  # traversal safe => every sample safe
        # the converse can fail only by sampling missing a sliver


def test_outside_the_grid_is_unsafe():
    free = np.ones((4, 4), dtype=bool)
    assert not points_safe(free, [[-1, 0]])[0]
    assert not segments_safe(free, [[0, 0]], [[4, 0]])[0]


def test_path_safety_shapes():
    free = np.ones((5, 5), dtype=bool)
    pt, seg = path_safety(free, np.array([[0, 0], [1, 1], [2, 2]]))
    assert pt.shape == (3,) and seg.shape == (2,) and pt.all() and seg.all()


def _dijkstra(free, src):
    m = free.ndim
    steps = [s for s in itertools.product((-1, 0, 1), repeat=m) if any(s)]
    dist = {tuple(src): 0}
    pq = [(0, tuple(src))]
    while pq:
        d, c = heapq.heappop(pq)
        if d > dist[c]:
            continue
        for s in steps:
            n = tuple(ci + si for ci, si in zip(c, s, strict=True))
            if all(0 <= v < k for v, k in zip(n, free.shape, strict=True)) and free[n] and d + 1 < dist.get(n, 1 << 30):
                dist[n] = d + 1
                heapq.heappush(pq, (d + 1, n))
    out = np.full(free.shape, -1)
    for k, v in dist.items():
        out[k] = v
    return out


@pytest.mark.parametrize("m, n, p", [(2, 15, 0.6), (3, 8, 0.7), (2, 30, 0.5), (4, 5, 0.8)])
def test_bound_equals_bruteforce_dijkstra(m, n, p):
    rng = np.random.default_rng(m * 100 + n)
    free = rng.random((n,) * m) < p
    src = tuple(np.argwhere(free)[0])
    assert np.array_equal(distance_field(free, src), _dijkstra(free, src))


def test_bound_is_exact_minimum_of_chebyshev(two_link_problem):
    """The bound d h is attained by a wave path and no safe grid path is shorter."""
    from seeders.wave import descend

    p = two_link_problem
    path = descend(p, np.random.default_rng(0))
    ev = p.evaluate(p.trajectory(path))
    assert ev["segment_safe"] and ev["chebyshev_length"] == p.lower_bound
    assert ev["gap"] == 0.0


def test_straight_line_through_the_workpiece_is_caught(default_problem_32):
    p = default_problem_32
    ev = p.evaluate(p.trajectory(np.array([p.start, p.goal])))
    assert ev["point_safe"] and not ev["segment_safe"]
    assert ev["chebyshev_length"] < p.lower_bound  # the blocked straight line "beats" the bound
