"""The C kernels of framework/paths.py (framework/native/paths.c): the stopped wavefront and
the random steepest descent, checked against the full distance field on random grids."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from framework.paths import _bfs_until, _descend, connect
from framework.wavefront import distance_field, neighbour_steps, padded_layout


def _blobs(rng: np.random.Generator, m: int, L: int) -> np.ndarray:
    """Allowed cells of a random grid: ``(L + 1)^m`` with a few forbidden balls and specks."""
    shape = (L + 1,) * m
    g = np.indices(shape).reshape(m, -1).T.astype(float)
    forb = rng.random(len(g)) < 0.03
    for _ in range(int(rng.integers(1, 6))):
        c, r = rng.uniform(0, L, m), rng.uniform(0.05, 0.3) * L
        forb |= ((g - c) ** 2).sum(axis=1) <= r * r
    return ~forb.reshape(shape)


def _flat(free: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    strides, offsets = padded_layout(free.shape)
    return np.pad(free, 1).ravel().view(np.uint8), strides, offsets


CASES = [(2, 9, 0), (2, 33, 1), (2, 64, 2), (3, 8, 3), (3, 17, 4)]


@pytest.mark.parametrize("m, L, seed", CASES)
def test_bfs_until_labels_exact_distances_up_to_the_target(m, L, seed):
    rng = np.random.default_rng(seed)
    free = _blobs(rng, m, L)
    cells = np.argwhere(free)
    flat, strides, offsets = _flat(free)
    pshape = tuple(np.array(free.shape) + 2)
    for _ in range(5):
        a, b = cells[rng.integers(len(cells), size=2)]
        full = distance_field(free, b)
        dist = _bfs_until(flat, offsets, int((b + 1) @ strides), int((a + 1) @ strides))
        inner = dist.reshape(pshape)[(slice(1, -1),) * m]
        assert (dist.reshape(pshape) >= 0).sum() == (inner >= 0).sum()  # the padding stays -1
        got = inner >= 0
        assert np.array_equal(inner[got], full[got])  # every label is the exact distance
        d_t = int(inner[tuple(a)])
        assert d_t == full[tuple(a)]
        if d_t >= 0:  # every layer below the target's is complete
            assert np.all(got[(full >= 0) & (full < d_t)])
        else:
            assert np.array_equal(got, full >= 0)  # target unreachable: the whole component


@pytest.mark.parametrize("m, L, seed", CASES)
def test_descend_steps_one_layer_down_and_follows_the_draws(m, L, seed):
    rng = np.random.default_rng(seed + 10)
    free = _blobs(rng, m, L)
    flat, strides, offsets = _flat(free)
    cells = np.argwhere(free)
    b = cells[0]
    dist = _bfs_until(flat, offsets, int((b + 1) @ strides), -1)  # never stopped
    reach = np.flatnonzero(dist > 0)
    for start in rng.choice(reach, size=min(5, len(reach)), replace=False):
        d = int(dist[start])
        for u in (np.zeros(d), np.full(d, np.nextafter(1.0, 0.0)), rng.random(d)):
            path = _descend(dist, offsets, int(start), u)
            assert len(path) == d + 1 and path[0] == start
            assert np.array_equal(dist[path], np.arange(d, -1, -1))
            assert np.all(np.isin(np.diff(path), offsets))  # unit steps
        # u = 0 takes the first candidate in offset order, u -> 1 the last
        for u, pick in ((0.0, 0), (np.nextafter(1.0, 0.0), -1)):
            path = _descend(dist, offsets, int(start), np.full(d, u))
            cand = [int(start) + o for o in offsets if dist[int(start) + o] == d - 1]
            assert path[1] == cand[pick]


def test_descend_rejects_a_field_without_a_downhill_neighbour():
    offsets = padded_layout((3,))[1]
    dist = np.array([-1, 2, -1, -1, -1], dtype=np.int32)  # cell 1 at distance 2, no layer 1
    with pytest.raises(ValueError, match="one layer closer"):
        _descend(dist, offsets, 1, np.zeros(2))


@pytest.mark.parametrize("m, L, seed", CASES)
def test_connect_is_a_shortest_path_and_reproducible(m, L, seed):
    rng = np.random.default_rng(seed + 20)
    free = _blobs(rng, m, L)
    prob = SimpleNamespace(free=free)
    cells = np.argwhere(free)
    steps = {tuple(s) for s in neighbour_steps(m)}
    for _ in range(6):
        a, b = cells[rng.integers(len(cells), size=2)]
        d = int(distance_field(free, b)[tuple(a)])
        path = connect(prob, a, b, np.random.default_rng(7))
        if d < 0:
            assert path is None
            continue
        assert len(path) == d + 1  # the grown box reaches the whole grid if it must
        assert tuple(path[0]) == tuple(a) and tuple(path[-1]) == tuple(b)
        assert free[tuple(path.T)].all()
        assert all(tuple(s) in steps for s in np.diff(path, axis=0))
        again = connect(prob, a, b, np.random.default_rng(7))
        assert np.array_equal(path, again)
