"""Speed of B and of the wavefront (the performance goals). Deselected by default; run with

    pytest -m benchmark --benchmark-enable -n 0 tests/test_bench_grid.py -s

No wall-clock assertions: the machine is shared, the numbers are printed and compared by
people (and by ``tripod bench``, which writes results/bench/bench.md).
"""

from __future__ import annotations

import time

import numpy as np
import pytest

from framework.model.mechanisms import Planar3RPR
from framework.model.workpiece import Workpiece, rasterize_shapes
from framework.space.grid import JointGrid, build_free, faithful_free
from framework.space.wavefront import distance_field

pytestmark = pytest.mark.benchmark

EXT = (-0.65, 0.65, -0.65, 0.65)


@pytest.fixture(scope="module")
def scene():
    """The default scene's mechanism, workpiece and clearance, kernels warmed up."""
    wp = Workpiece(rasterize_shapes([{"rect": [-0.1, 0.1, -0.3, 0.3]}], EXT, (256, 256)), EXT)
    mech = Planar3RPR()
    build_free(mech, JointGrid(3, mech.lmin, mech.lmax, 8), wp, 0.03)  # library load and EDT, not timed
    distance_field(np.ones((4, 4, 4), dtype=bool), (0, 0, 0))
    return mech, wp, 0.03


@pytest.mark.parametrize("L", [128, 256])
def test_build_B(benchmark, scene, L):
    mech, wp, R = scene
    grid = JointGrid(3, mech.lmin, mech.lmax, L)
    free, counts = benchmark.pedantic(build_free, args=(mech, grid, wp, R), rounds=5, iterations=1)
    assert free.shape == (L + 1,) * 3 and sum(counts) == free.size
    print(f"\nB L={L}: {free.size} cells, allowed {free.mean():.4f}")


def test_distance_field_256(benchmark, scene):
    mech, wp, R = scene
    grid = JointGrid(3, mech.lmin, mech.lmax, 256)
    free, _ = build_free(mech, grid, wp, R)
    goal = tuple(int(v) for v in np.argwhere(free)[free.sum() // 2])
    dist = benchmark.pedantic(distance_field, args=(free, goal), rounds=5, iterations=1)
    assert dist[goal] == 0 and (dist >= 0).sum() > 0.5 * free.sum()


def test_faithful_vs_production_ratio_L24(benchmark, scene):
    """Both in one run; the per-cell ratio is printed (goal: >= 1000x)."""
    mech, wp, R = scene
    grid = JointGrid(3, mech.lmin, mech.lmax, 24)
    t0 = time.perf_counter()
    ref, _ = faithful_free(mech, grid, wp, R)
    t_ref = time.perf_counter() - t0
    fast, _ = benchmark.pedantic(build_free, args=(mech, grid, wp, R), rounds=5, iterations=1)
    assert np.array_equal(fast, ref)
    t_fast = benchmark.stats.stats.min
    big = JointGrid(3, mech.lmin, mech.lmax, 256)
    t_big = min(_timed(build_free, mech, big, wp, R) for _ in range(3))
    per_ref = t_ref / ref.size
    print(f"\nfaithful L=24: {1e6 * per_ref:.1f} us/cell; production L=24: {1e9 * t_fast / ref.size:.1f} ns/cell "
          f"(ratio {per_ref / (t_fast / ref.size):,.0f}x); production L=256: {1e9 * t_big / big.shape[0] ** 3:.1f} "
          f"ns/cell (ratio {per_ref / (t_big / big.shape[0] ** 3):,.0f}x)")


def _timed(fn, *args) -> float:
    t0 = time.perf_counter()
    fn(*args)
    return time.perf_counter() - t0
