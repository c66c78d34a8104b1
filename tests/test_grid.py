"""B (paper Fig. 7) from the production builder equals the faithful per-cell reference."""

import numpy as np
import pytest
from PIL import Image

from framework.base.errors import TripodError
from framework.model.mechanisms import JointSpace, Planar3RPR
from framework.model.workpiece import Workpiece, load_matrix, rasterize_shapes
from framework.space.grid import JointGrid, build_free, build_grid, faithful_free

EXT = (-0.65, 0.65, -0.65, 0.65)


def _rect_workpiece():
    return Workpiece(rasterize_shapes([{"rect": [-0.1, 0.1, -0.3, 0.3]}], EXT, (256, 256)), EXT)


def _blob_workpiece():
    ext = (-0.5, 0.6, -0.7, 0.4)
    shapes = [{"disc": [0.15, -0.1, 0.12]}, {"polygon": [[-0.3, 0.1], [-0.1, 0.3], [-0.35, 0.35]]}]
    return Workpiece(rasterize_shapes(shapes, ext, (97, 130)), ext)


CASES = [
    (Planar3RPR(), _rect_workpiece, 0.03),
    (Planar3RPR(theta=1.1, r=0.35, lmin=0.25, lmax=1.45, jmin=0.2, aspect=1, phi_range=(-30, 120)), _blob_workpiece, 0.05),
    (Planar3RPR(theta=1.0, r=0.5, lmin=0.3, lmax=1.4, jmin=0.3, aspect=-1, phi_range=None), _blob_workpiece, 0.04),
]


@pytest.mark.parametrize("case", range(len(CASES)))
@pytest.mark.parametrize("L", [6, 11, 16])
def test_production_equals_faithful(case, L):
    mech, wp, R = CASES[case]
    wp = wp()
    grid = JointGrid(3, mech.lmin, mech.lmax, L)
    fast, counts_fast = build_free(mech, grid, wp, R)
    ref, counts_ref = faithful_free(mech, grid, wp, R)
    assert fast.shape == (L + 1,) * 3
    assert np.array_equal(fast, ref), f"{(fast != ref).sum()} cells differ"
    assert counts_fast == counts_ref
    assert 0 < fast.mean() < 1


def test_production_equals_faithful_L24_default():
    mech, wp, R = CASES[0]
    grid = JointGrid(3, mech.lmin, mech.lmax, 24)
    fast, _ = build_free(mech, grid, wp(), R)
    ref, _ = faithful_free(mech, grid, wp(), R)
    assert np.array_equal(fast, ref)


def test_generic_builder_equals_fused():
    """The mechanism-agnostic batched path (any fk_all) gives the same cells."""
    from framework.space.grid import _build_generic

    mech, wp, R = CASES[1]
    grid = JointGrid(3, mech.lmin, mech.lmax, 14)
    a, ca = build_free(mech, grid, wp(), R)
    b, cb = _build_generic(mech, grid, wp(), R)
    assert np.array_equal(a, b) and ca == cb


def test_workpiece_reduces_allowed_cells_and_clearance_monotone():
    mech = Planar3RPR()
    grid = JointGrid(3, mech.lmin, mech.lmax, 16)
    none, _ = build_free(mech, grid, None, 0.0)
    fracs = [build_free(mech, grid, _rect_workpiece(), R)[0] for R in (0.0, 0.03, 0.1)]
    assert np.array_equal(fracs[0], none)
    assert np.all(fracs[1] <= fracs[0]) and np.all(fracs[2] <= fracs[1])
    assert fracs[2].sum() < fracs[1].sum() < fracs[0].sum()


def test_default_scene_fraction(default_problem_32):
    st = default_problem_32.grid_result.stats()
    assert 0.40 < st["allowed_fraction"] < 0.48  # about 44 % (measured)
    assert st["poses_0"] + st["poses_1"] + st["poses_2plus"] == st["cells"]


def test_cache_second_build_is_a_load(tmp_path, monkeypatch):
    monkeypatch.setenv("TRIPOD_CACHE", str(tmp_path))  # an empty cache: other tests fill theirs
    mech = Planar3RPR()
    wp = _rect_workpiece()
    a = build_grid(mech, 12, wp, 0.03)
    b = build_grid(mech, 12, wp, 0.03)
    assert not a.cached and b.cached
    assert np.array_equal(a.free, b.free) and a.pose_counts == b.pose_counts
    assert b.stats()["build_seconds"] == 0.0
    # anything B depends on changes the key
    c = build_grid(mech, 12, wp, 0.031)
    assert not c.cached and c.key != a.key
    d = build_grid(Planar3RPR(jmin=0.4), 12, wp, 0.03)
    assert d.key != a.key


def test_joint_space_shapes():
    mech = JointSpace(2, 0.0, 10.0)
    grid = JointGrid(2, 0.0, 10.0, 10)
    from framework.model.workpiece import shapes_mask

    mask = shapes_mask([{"rect": [2, 4, 3, 3]}, {"disc": [8, 8, 1]}], grid.all_lengths(), "forbidden").reshape(grid.shape)
    free, counts = build_free(mech, grid, None, 0.0, mask)
    assert counts is None
    assert not free[2, 3] and not free[4, 3] and free[5, 3] and free[3, 4]
    assert not free[8, 8] and not free[9, 8] and not free[8, 7] and free[9, 9]  # boundary included


def test_png_orientation(tmp_path):
    """Image row 0 is the top (largest y); image column 0 the left (smallest x)."""
    img = np.full((4, 6), 255, dtype=np.uint8)  # 4 rows (y), 6 columns (x)
    img[0, 5] = 0  # top-right pixel is dark
    Image.fromarray(img).save(tmp_path / "a.png")
    A = load_matrix(tmp_path / "a.png", "workpiece.file")
    assert A.shape == (6, 4)
    assert A[5, 3] and A.sum() == 1  # largest x, largest y


def test_npy_and_csv(tmp_path):
    A = np.zeros((5, 7), dtype=np.uint8)
    A[1, 2] = 1
    np.save(tmp_path / "a.npy", A)
    np.savetxt(tmp_path / "a.csv", A, delimiter=",", fmt="%d")
    assert np.array_equal(load_matrix(tmp_path / "a.npy", "w"), A.astype(bool))
    assert np.array_equal(load_matrix(tmp_path / "a.csv", "w"), A.astype(bool))


def test_corrupt_files(tmp_path):
    (tmp_path / "bad.png").write_bytes(b"not a png at all")
    with pytest.raises(TripodError, match="cannot read"):
        load_matrix(tmp_path / "bad.png", "workpiece.file")
    (tmp_path / "bad.csv").write_text("1,2\n3,x\n")
    with pytest.raises(TripodError, match="cannot read"):
        load_matrix(tmp_path / "bad.csv", "workpiece.file")
    with pytest.raises(TripodError, match="unsupported file type"):
        load_matrix(tmp_path / "bad.csv".replace("csv", "txt"), "workpiece.file") if False else load_matrix(_touch(tmp_path / "a.txt"), "w")


def _touch(p):
    p.write_text("")
    return p


def test_eq11_pixel_points():
    wp = Workpiece(np.zeros((5, 3), dtype=bool), (0.0, 4.0, -1.0, 1.0))
    x, y = wp.pixel_xy(np.array([0, 4, 2]), np.array([0, 2, 1]))
    assert x.tolist() == [0.0, 4.0, 2.0] and y.tolist() == [-1.0, 1.0, 0.0]


def test_two_rod_generic_builder_equals_faithful():
    from framework.problem import load_problem
    from tests.conftest import SCENES

    p = load_problem(SCENES / "two_rod.yaml", L=24)
    fast, c1 = build_free(p.mechanism, p.grid, p.workpiece, p.clearance)
    ref, c2 = faithful_free(p.mechanism, p.grid, p.workpiece, p.clearance)
    assert np.array_equal(fast, ref) and c1 == c2
    assert p.reachable and 0.5 < fast.mean() < 0.95
