"""One compiled specialisation per kernel, whatever the workpiece's source: a PNG (a flipped
view), a .npy of integers, a .csv of floats or shapes give the kernels the same dtypes and
layouts, so no source triggers a compile inside a timed build."""

from __future__ import annotations

import numpy as np
from PIL import Image

from framework import kernels
from framework.problem import build_problem
from framework.scene import parse_scene
from framework.workpiece import rasterize_shapes

EXTENT = [-0.65, 0.65, -0.65, 0.65]
SHAPES = [{"rect": [-0.1, 0.1, -0.3, 0.3]}]


def _scene(workpiece: dict) -> dict:
    return {
        "mechanism": {"kind": "planar_3rpr", "theta": 1, "r": 0.4, "lmin": 0.3, "lmax": 1.3, "jmin": 0.5},
        "workpiece": {"extent": EXTENT, **workpiece}, "clearance": 0.03, "grid": {"L": 8},
        "start": {"pose": [-0.35, 0.0, 40]}, "goal": {"pose": [0.35, 0.0, 50]},
    }


def _signatures() -> dict[str, int]:
    return {k: len(getattr(kernels, k).signatures)
            for k in ("build_3rpr", "blocked_points", "points_free", "segments_free", "pad_state", "bfs_padded")}


def test_every_workpiece_source_uses_the_same_specialisation(tmp_path):
    A = rasterize_shapes(SHAPES, tuple(EXTENT), (64, 48))
    np.save(tmp_path / "wp.npy", A.astype(np.int64))
    np.savetxt(tmp_path / "wp.csv", A.astype(float), delimiter=",")
    # a picture: row 0 on top (largest y), columns from the smallest x
    Image.fromarray(np.where(A.T[::-1], 0, 255).astype(np.uint8)).save(tmp_path / "wp.png")
    sources = [{"shapes": SHAPES, "size": [64, 48]}, {"file": "wp.npy"}, {"file": "wp.csv"}, {"file": "wp.png"}]
    frees = []
    for k, src in enumerate(sources):
        p = build_problem(parse_scene(_scene(src)), tmp_path, L=8, use_cache=False)
        _ = p.dist
        p.evaluate(p.trajectory(np.array([p.start, p.goal])), continuous=True)
        frees.append(p.free)
        if k == 0:
            first = _signatures()
    assert _signatures() == first
    for f in frees[1:]:
        assert np.array_equal(f, frees[0])  # the same workpiece from every source
