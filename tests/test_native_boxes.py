"""The C kernels of framework/boxes.py (framework/native/boxes.c): greedy box growth, covers
of B and joins, checked by their definitions on random grids and random boxes."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from scipy import ndimage

from framework.boxes import _flat, _joins, _layer_clear, _mark, box_cover, grow_box


def _random_free(rng: np.random.Generator, m: int, L: int) -> np.ndarray:
    shape = (L + 1,) * m
    g = np.indices(shape).reshape(m, -1).T.astype(float)
    forb = rng.random(len(g)) < rng.uniform(0.0, 0.08)
    for _ in range(int(rng.integers(1, 6))):
        c, r = rng.uniform(0, L, m), rng.uniform(0.05, 0.3) * L
        forb |= ((g - c) ** 2).sum(axis=1) <= r * r
    return ~forb.reshape(shape)


def _box(lo: np.ndarray, hi: np.ndarray) -> tuple[slice, ...]:
    return tuple(slice(int(a), int(b) + 1) for a, b in zip(lo, hi, strict=True))


def _maximal(free: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> bool:
    """No face of ``lo..hi`` can move out by one layer of allowed cells."""
    for d in range(free.ndim):
        for side in (-1, 1):
            lo2, hi2 = lo.copy(), hi.copy()
            if side < 0:
                lo2[d] -= 1
            else:
                hi2[d] += 1
            if lo2[d] >= 0 and hi2[d] < free.shape[d] and free[_box(lo2, hi2)].all():
                return False
    return True


CASES = [(2, 12, 0), (2, 40, 1), (2, 96, 2), (3, 9, 3), (3, 20, 4)]


@pytest.mark.parametrize("m, L, seed", CASES)
def test_disjoint_cover_partitions_B_into_boxes(m, L, seed):
    free = _random_free(np.random.default_rng(seed), m, L)
    boxes = box_cover(free, disjoint=True)
    count = np.zeros(free.shape, dtype=np.int64)
    for lo, hi in zip(boxes.lo, boxes.hi, strict=True):
        assert np.all(lo <= hi) and free[_box(lo, hi)].all()
        count[_box(lo, hi)] += 1
    assert np.array_equal(count, free.astype(np.int64))  # every allowed cell exactly once
    assert boxes.all_allowed(free)


@pytest.mark.parametrize("m, L, seed", CASES)
def test_overlapping_cover_holds_maximal_boxes(m, L, seed):
    free = _random_free(np.random.default_rng(seed + 10), m, L)
    boxes = box_cover(free, disjoint=False)
    covered = np.zeros(free.shape, dtype=bool)
    for lo, hi in zip(boxes.lo, boxes.hi, strict=True):
        assert free[_box(lo, hi)].all() and _maximal(free, lo, hi)
        covered[_box(lo, hi)] = True
    assert np.array_equal(covered, free)
    # the biggest first: the first box grows from the first cell farthest from every wall
    dist = ndimage.distance_transform_cdt(np.pad(free, 1), metric="chessboard")
    dist = dist[(slice(1, -1),) * m]
    seed0 = np.unravel_index(int(np.argmax(np.where(free, dist, -1))), free.shape)
    assert boxes.contains(0, np.array(seed0))[0]


@pytest.mark.parametrize("m, L, seed", CASES)
def test_grow_box_is_maximal_and_contains_its_seed_box(m, L, seed):
    rng = np.random.default_rng(seed + 20)
    free = _random_free(rng, m, L)
    cells = np.argwhere(free)
    for c in cells[rng.integers(len(cells), size=8)]:
        lo, hi = grow_box(free, c)
        assert np.all(lo <= c) and np.all(c <= hi)
        assert free[_box(lo, hi)].all() and _maximal(free, lo, hi)
        lo2, hi2 = grow_box(free, lo, hi)  # a maximal box does not grow
        assert np.array_equal(lo2, lo) and np.array_equal(hi2, hi)


def test_layer_clear_and_mark_on_a_random_grid():
    rng = np.random.default_rng(5)
    free = _random_free(rng, 3, 10)
    blocked, shape, strides = _flat(~free)
    for _ in range(40):
        lo = rng.integers(0, 11, 3)
        hi = np.minimum(lo + rng.integers(0, 4, 3), 10)
        d, k = int(rng.integers(3)), int(rng.integers(11))
        lo2, hi2 = lo.copy(), hi.copy()
        lo2[d] = hi2[d] = k
        assert _layer_clear(blocked, strides, lo, hi, d, k) == bool(free[_box(lo2, hi2)].all())
        arr = np.zeros(blocked.size, dtype=np.uint8)
        _mark(arr, strides, lo, hi, 7)
        want = np.zeros(free.shape, dtype=np.uint8)
        want[_box(lo, hi)] = 7
        assert np.array_equal(arr.reshape(free.shape), want)


def _joins_by_definition(lo: np.ndarray, hi: np.ndarray) -> list[tuple[int, int]]:
    out = []
    for i, j in itertools.combinations(range(len(lo)), 2):
        ext = np.minimum(hi[i], hi[j]) - np.maximum(lo[i], lo[j]) + 1
        if np.all(ext >= 0) and (ext == 0).sum() <= 1:
            out.append((i, j))
    return out


@pytest.mark.parametrize("m, n, seed", [(2, 30, 0), (3, 60, 1), (4, 25, 2)])
def test_joins_match_their_definition(m, n, seed):
    rng = np.random.default_rng(seed)
    lo = rng.integers(0, 12, (n, m))
    hi = lo + rng.integers(0, 5, (n, m))
    pairs = _joins(lo, hi)
    assert pairs.dtype == np.int64 and pairs.shape[1] == 2
    assert [tuple(p) for p in pairs] == _joins_by_definition(lo, hi)


def test_joins_retry_with_a_larger_buffer():
    # 40 copies of one box: every pair joins, 780 pairs, more than the first buffer holds
    lo = np.zeros((40, 2), dtype=np.int64)
    hi = np.full((40, 2), 3, dtype=np.int64)
    pairs = _joins(lo, hi)
    assert len(pairs) == 40 * 39 // 2
    assert [tuple(p) for p in pairs] == list(itertools.combinations(range(40), 2))
    assert _joins(lo[:1], hi[:1]).shape == (0, 2)
