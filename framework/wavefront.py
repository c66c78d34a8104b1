"""The wavefront distance field over allowed cells (docs/method.md#the-lower-bound)."""

from __future__ import annotations

import itertools

import numpy as np

from framework import kernels


def neighbour_steps(m: int) -> np.ndarray:
    """The 3^m - 1 unit steps, ``(3^m - 1, m)``."""
    steps = np.array(list(itertools.product((-1, 0, 1), repeat=m)), dtype=np.int64)
    return steps[np.any(steps != 0, axis=1)]


def padded_layout(shape: tuple[int, ...]) -> tuple[np.ndarray, np.ndarray]:
    """Strides and the 3^m - 1 neighbour offsets of the flat grid padded by one cell on every
    side (C order): cell ``c`` is at ``dot(c + 1, strides)``."""
    pshape = np.array(shape, dtype=np.int64) + 2
    strides = np.ones(len(shape), dtype=np.int64)
    for d in range(len(shape) - 2, -1, -1):
        strides[d] = strides[d + 1] * pshape[d + 1]
    return strides, neighbour_steps(len(shape)) @ strides


def distance_field(free: np.ndarray, source: tuple[int, ...] | np.ndarray) -> np.ndarray:
    """Breadth-first (3^m - 1)-neighbour distance in steps from ``source``; -1 = unreachable."""
    free = np.asarray(free, dtype=bool)
    src = tuple(int(v) for v in source)
    if len(src) != free.ndim or any(not 0 <= s < n for s, n in zip(src, free.shape, strict=True)):
        raise ValueError(f"source {src} is outside the grid {free.shape}")
    # padded flat layout: one forbidden cell on every side, so neighbour offsets are
    # constants; built row by row straight into the int32 field (no padded mask copy)
    pshape = np.array(free.shape, dtype=np.int64) + 2
    pstrides, offsets = padded_layout(free.shape)
    base = np.zeros((1,), dtype=np.int64) + pstrides[-1]  # +1 along the last axis
    for d in range(free.ndim - 1):
        base = (base[:, None] + (np.arange(free.shape[d], dtype=np.int64) + 1) * pstrides[d]).reshape(-1)
    free2 = np.ascontiguousarray(free).reshape(-1, free.shape[-1])
    size = int(np.prod(pshape))
    flat_src = int(np.dot(np.array(src) + 1, pstrides))
    state = kernels.pad_state(free2, base, size)
    kernels.bfs_padded(state, offsets, flat_src, int(np.count_nonzero(free2)))
    return kernels.unpad_state(state, base, free2.shape[0], free2.shape[1]).reshape(free.shape)
