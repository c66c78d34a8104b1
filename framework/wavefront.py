"""The wavefront distance field over allowed cells and the certified lower bound (SPEC s. 3)."""

from __future__ import annotations

import itertools

import numpy as np

from framework import kernels


def neighbour_steps(m: int) -> np.ndarray:
    """The 3^m - 1 unit steps, ``(3^m - 1, m)``."""
    steps = np.array(list(itertools.product((-1, 0, 1), repeat=m)), dtype=np.int64)
    return steps[np.any(steps != 0, axis=1)]


def distance_field(free: np.ndarray, source: tuple[int, ...] | np.ndarray) -> np.ndarray:
    """Breadth-first (3^m - 1)-neighbour distance in steps from ``source``; -1 = unreachable."""
    free = np.asarray(free, dtype=bool)
    src = tuple(int(v) for v in source)
    if len(src) != free.ndim or any(not 0 <= s < n for s, n in zip(src, free.shape, strict=True)):
        raise ValueError(f"source {src} is outside the grid {free.shape}")
    padded = np.pad(free, 1, constant_values=False)
    strides = np.array(padded.strides, dtype=np.int64) // padded.itemsize
    offsets = neighbour_steps(free.ndim) @ strides
    flat_src = int(np.dot(np.array(src) + 1, strides))
    dist = kernels.bfs_distance(padded.ravel(), np.array(padded.shape), offsets, flat_src)
    inner = tuple(slice(1, -1) for _ in range(free.ndim))
    return np.ascontiguousarray(dist.reshape(padded.shape)[inner])


def lower_bound(dist_steps: int, h: float, alpha: float, start_lengths: np.ndarray, goal_lengths: np.ndarray) -> tuple[float, float]:
    """Certified bounds: S_inf >= d h, and F >= d h + alpha ||L_K - L_0||_2 (SPEC section 3)."""
    cheb = dist_steps * h
    return cheb, cheb + alpha * float(np.linalg.norm(np.asarray(goal_lengths) - np.asarray(start_lengths)))
