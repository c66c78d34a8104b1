"""The C interface of the grid-mode kernels (framework/kernels.py over framework/native/grid.c):
inputs of any dtype or layout are converted to the one the C code reads and give the same
answers; shapes that do not fit are a ValueError, never a crash or a silent misread."""

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image

from framework import kernels
from framework.grid import _workpiece_args, clearance_blocked
from framework.problem import build_problem
from framework.safety import points_safe, segments_safe
from framework.scene import parse_scene
from framework.wavefront import distance_field
from framework.workpiece import Workpiece, rasterize_shapes

EXTENT = [-0.65, 0.65, -0.65, 0.65]
SHAPES = [{"rect": [-0.1, 0.1, -0.3, 0.3]}]


def _scene(workpiece: dict) -> dict:
    return {
        "mechanism": {"kind": "planar_3rpr", "theta": 1, "r": 0.4, "lmin": 0.3, "lmax": 1.3, "jmin": 0.5},
        "workpiece": {"extent": EXTENT, **workpiece}, "clearance": 0.03, "grid": {"L": 8},
        "start": {"pose": [-0.35, 0.0, 40]}, "goal": {"pose": [0.35, 0.0, 50]},
    }


def test_every_workpiece_source_gives_the_same_grid(tmp_path):
    A = rasterize_shapes(SHAPES, tuple(EXTENT), (64, 48))
    np.save(tmp_path / "wp.npy", A.astype(np.int64))
    np.savetxt(tmp_path / "wp.csv", A.astype(float), delimiter=",")
    # a picture: row 0 on top (largest y), columns from the smallest x
    Image.fromarray(np.where(A.T[::-1], 0, 255).astype(np.uint8)).save(tmp_path / "wp.png")
    sources = [{"shapes": SHAPES, "size": [64, 48]}, {"file": "wp.npy"}, {"file": "wp.csv"}, {"file": "wp.png"}]
    frees = [build_problem(parse_scene(_scene(src)), tmp_path, L=8, use_cache=False).free for src in sources]
    assert 0 < frees[0].sum() < frees[0].size
    for f in frees[1:]:
        assert np.array_equal(f, frees[0])


def _grid(rng, shape):
    free = rng.random(shape) < 0.7
    return free, np.ascontiguousarray(free).view(np.uint8).ravel(), np.array(shape), np.array(free.strides)


def test_dtypes_and_layouts_are_converted():
    rng = np.random.default_rng(3)
    free, f, shape, strides = _grid(rng, (9, 11, 7))
    pts = rng.uniform(-0.5, [8.5, 10.5, 6.5], (200, 3))
    a, b = pts[:100], pts[100:]
    ref_p = kernels.points_free(f, shape, strides, pts, 1e-7)
    ref_s = kernels.segments_free(f, shape, strides, a, b, 1e-7)
    assert 0 < ref_p.sum() < len(pts) and 0 < ref_s.sum() < len(a)
    wide = np.zeros((200, 6))
    wide[:, ::2] = pts  # a strided, non-contiguous view
    for fr in (f.astype(np.int64), f.astype(bool), f.astype(np.float32)):
        for p in (np.asfortranarray(pts), wide[:, ::2], pts.astype(np.longdouble)):
            assert np.array_equal(kernels.points_free(fr, shape.astype(np.int32), strides, p, 1e-7), ref_p)
        assert np.array_equal(kernels.segments_free(fr, shape, strides.astype(np.uint16), wide[:100, ::2],
                                                    np.asfortranarray(b), 1e-7), ref_s)
    # the public wrappers accept any bool-like grid and integer points
    ipts = rng.integers(0, 7, (50, 3))
    assert np.array_equal(points_safe(free.astype(np.int8), ipts), points_safe(free, ipts.astype(float)))
    assert np.array_equal(segments_safe(free[::1, :, :], a, b), ref_s)


def test_bad_shapes_are_rejected():
    rng = np.random.default_rng(4)
    free, f, shape, strides = _grid(rng, (5, 6))
    pts = rng.uniform(0, 4, (10, 2))
    with pytest.raises(ValueError, match=r"\(K, 2\)"):
        kernels.points_free(f, shape, strides, rng.uniform(0, 4, (10, 3)), 1e-7)
    with pytest.raises(ValueError, match="exceeds"):
        kernels.points_free(f[:-3], shape, strides, pts, 1e-7)
    with pytest.raises(ValueError, match="do not match"):
        kernels.segments_free(f, shape, strides[:1], pts, pts, 1e-7)
    with pytest.raises(ValueError, match="starts"):
        kernels.segments_free(f, shape, strides, pts, pts[:4], 1e-7)
    with pytest.raises(ValueError, match="2-d"):
        kernels.build_3rpr(4, 0.3, 1.3, 1.0, 0.4, 0.5, 1.0, 0.0, 1.0, np.zeros(4, bool), 0, 1, 0, 1, 0.0,
                           np.zeros((1, 1)), 0)
    with pytest.raises(ValueError, match=r"\(K, 2\)"):
        kernels.blocked_points_exact(np.zeros((3, 3)), np.ones((4, 4), bool), 0, 1, 0, 1, 0.1)


def test_wavefront_arrays_are_checked():
    free = np.ones((4, 5), dtype=bool)
    free[1, 1:4] = False
    base = np.array([8, 15, 22, 29])  # padded rows of width 7, one border row above
    dist = kernels.pad_state(free, base, 42)
    assert dist.dtype == np.int32 and (dist == -1).sum() == free.sum() and (dist == -2).sum() == 42 - free.sum()
    offsets = np.array([-8, -7, -6, -1, 1, 6, 7, 8])
    for bad in (dist.astype(np.int64), np.repeat(dist, 2)[::2], np.asarray(dist).copy().reshape(6, 7)):
        with pytest.raises(ValueError, match="int32"):
            kernels.bfs_padded(bad, offsets, 8, int(free.sum()))
    frozen = dist.copy()
    frozen.flags.writeable = False
    with pytest.raises(ValueError, match="writeable"):
        kernels.bfs_padded(frozen, offsets, 8, int(free.sum()))
    with pytest.raises(ValueError, match="outside"):
        kernels.bfs_padded(dist.copy(), offsets, 42, int(free.sum()))
    with pytest.raises(ValueError, match="inconsistent"):  # a queue too short for the free cells
        kernels.bfs_padded(dist.copy(), offsets, 8, 3)
    with pytest.raises(ValueError, match="row"):
        kernels.pad_state(free, base + 1, 42)
    reached = kernels.bfs_padded(dist, offsets, 8, int(free.sum()))
    assert reached == free.sum()
    out = kernels.unpad_state(dist, base, 4, 5)
    assert np.array_equal(out, distance_field(free, (0, 0)))
    assert out[1, 4] == 4 and out[2, 2] == 3 and out[3, 4] == 5  # around the wall in row 1


def _random_workpiece(rng) -> Workpiece:
    A = rng.random((int(rng.integers(20, 90)), int(rng.integers(20, 90)))) < rng.uniform(0.01, 0.1)
    x0, y0 = rng.uniform(-1, 0, 2)
    return Workpiece(A, (float(x0), float(x0 + rng.uniform(0.5, 2)), float(y0), float(y0 + rng.uniform(0.5, 2))))


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_few_point_clearance_scan_equals_the_distance_transform(seed):
    rng = np.random.default_rng(seed)
    wp = _random_workpiece(rng)
    R = float(rng.uniform(0.02, 0.2))
    x0, x1, y0, y1 = wp.extent
    xy = np.column_stack([rng.uniform(x0 - 0.3, x1 + 0.3, 600), rng.uniform(y0 - 0.3, y1 + 0.3, 600)])
    few = clearance_blocked(wp, R, xy)  # before any distance transform exists: direct scan
    A, ext, R2, D, pad = _workpiece_args(wp, R)
    bulk = kernels.blocked_points(xy, A, *ext, R2, D, pad)
    assert 0 < few.sum() < len(xy)
    assert np.array_equal(few, bulk)
    assert np.array_equal(clearance_blocked(wp, R, xy), bulk)  # now through the cached transform
    # eqs. 9-11 by brute force over every forbidden pixel
    M, N = wp.A.shape[0] - 1, wp.A.shape[1] - 1
    m, n = np.nonzero(wp.A)
    px, py = x0 + m / M * (x1 - x0), y0 + n / N * (y1 - y0)
    brute = (np.hypot(xy[:, :1] - px, xy[:, 1:] - py) < R).any(axis=1)
    assert np.array_equal(few, brute)
