"""The C Euclidean distance transform (framework/base/native/edt.c) against
scipy.ndimage.distance_transform_edt, bit for bit, and the plan / check path without
scipy.ndimage."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pytest
import yaml
from scipy.ndimage import distance_transform_edt

from framework.model.workpiece import Workpiece, distance_transform
from framework.space.certified.build import fine_distance

from .conftest import DEFAULT, ROOT
from .test_certified import random_workpiece


def _random_case(rng: np.random.Generator) -> np.ndarray:
    """A grid of random size 1..300 (nonzero = not a feature) of one of several kinds."""
    M, N = rng.integers(1, 301, 2) if rng.random() < 0.6 else rng.integers(1, 25, 2)
    kind = rng.integers(0, 5)
    if kind == 0:  # any density
        return rng.random((M, N)) > rng.random()
    a = np.ones((M, N), dtype=bool)
    if kind == 1:  # one feature
        a[rng.integers(M), rng.integers(N)] = False
    elif kind == 2:  # a few features in a large empty region
        a[rng.integers(M, size=3), rng.integers(N, size=3)] = False
    elif kind == 3:  # a sparse lattice of features, as fine_distance builds
        F = rng.integers(2, 6)
        a[::F, ::F] = rng.random(a[::F, ::F].shape) < 0.4
    # kind 4: no feature at all
    return a


def _random_sampling(rng: np.random.Generator) -> tuple[float, float]:
    kind = rng.integers(0, 3)
    if kind == 0:
        return (1.0, 1.0)
    if kind == 1:
        v = float(rng.uniform(1e-3, 10.0))
        return (v, v)
    return (float(rng.uniform(1e-3, 10.0)), float(rng.uniform(1e-3, 10.0)))


@pytest.mark.parametrize("seed", range(4))
def test_identical_to_scipy_on_random_grids(seed):
    rng = np.random.default_rng(seed)
    for _ in range(75):
        a, s = _random_case(rng), _random_sampling(rng)
        got, want = distance_transform(a, s), distance_transform_edt(a, sampling=s)
        assert got.dtype == np.float64 and got.shape == a.shape
        assert np.array_equal(got, want), (a.shape, s, int((got != want).sum()))


def test_known_values_and_edge_shapes():
    a = np.ones((3, 4), dtype=np.uint8)
    a[0, 0] = 0
    d = distance_transform(a, (2.0, 0.5))
    assert d[0, 0] == 0.0 and d[2, 3] == np.sqrt(4.0**2 + 1.5**2) and d[1, 0] == 2.0
    row = np.array([[1, 0, 1, 1, 1]], dtype=bool)
    assert np.array_equal(distance_transform(row, (1.0, 3.0)), [[3.0, 0.0, 3.0, 6.0, 9.0]])
    col = row.T.copy()
    assert np.array_equal(distance_transform(col, (3.0, 1.0)), [[3.0], [0.0], [3.0], [6.0], [9.0]])
    # no feature: scipy's placeholder feature (-1, 0), kept identical
    none = np.ones((2, 3), dtype=bool)
    assert np.array_equal(distance_transform(none, (1.0, 1.0)), distance_transform_edt(none))
    assert distance_transform(np.ones((0, 3)), (1.0, 1.0)).shape == (0, 3)


def test_threads_change_nothing():
    rng = np.random.default_rng(11)
    a = rng.random((401, 263)) > 0.98
    one = distance_transform(a, (0.3, 1.7), threads=1)
    assert np.array_equal(one, distance_transform(a, (0.3, 1.7), threads=2))
    assert np.array_equal(one, distance_transform_edt(a, sampling=(0.3, 1.7)))


def test_bad_input_is_one_clear_error():
    with pytest.raises(ValueError, match="2-d"):
        distance_transform(np.ones(5), (1.0, 1.0))
    with pytest.raises(ValueError, match="positive"):
        distance_transform(np.ones((2, 2)), (0.0, 1.0))


def test_fine_lattices_of_random_workpieces():
    rng = np.random.default_rng(7)
    for _ in range(4):
        wp = random_workpiece(rng)
        R, F = float(rng.uniform(0.0, 0.05)), int(rng.integers(2, 5))
        D, pad = fine_distance(wp, R, F)
        M, N = wp.A.shape
        feat = np.ones(D.shape, dtype=bool)
        feat[pad : pad + (M - 1) * F + 1 : F, pad : pad + (N - 1) * F + 1 : F] = ~wp.A
        dx, dy = wp.spacing
        assert np.array_equal(D, distance_transform_edt(feat, sampling=(dx / F, dy / F)))
        got, gpad = wp.padded_distance(R)
        free = np.pad(~wp.A, gpad, constant_values=True)
        assert np.array_equal(got, distance_transform_edt(free, sampling=(dx, dy)))


def test_signed_distance_matches_scipy():
    wp = random_workpiece(np.random.default_rng(3))
    dx, dy = wp.spacing
    want = np.where(wp.A, -distance_transform_edt(wp.A, sampling=(dx, dy)),
                    distance_transform_edt(~wp.A, sampling=(dx, dy)))
    assert np.array_equal(wp.signed_distance(), want)
    assert np.isinf(Workpiece(np.zeros((3, 3), bool), (0, 1, 0, 1)).signed_distance()).all()


def test_plan_and_check_do_not_import_scipy_ndimage(tmp_path):
    scene = tmp_path / "s.yaml"
    data = yaml.safe_load(DEFAULT.read_text())
    data["grid"] = {"L": 12}
    data["safety"] = "certified"
    scene.write_text(yaml.safe_dump(data))
    code = (f"from framework.cli import main\n"
            f"assert main(['plan', {str(scene)!r}, '--seeder', 'wave', '--out', 'w.csv']) == 0\n"
            f"assert main(['check', {str(scene)!r}, 'w.csv']) == 0\n"
            "import json, sys\nprint(json.dumps(sorted(sys.modules)))\n")
    env = dict(os.environ, PYTHONPATH=str(ROOT), TRIPOD_CACHE=str(tmp_path / "cache"))
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env,
                       cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    mods = set(json.loads(r.stdout.strip().splitlines()[-1]))
    assert "framework.space.certified.build" in mods  # the verdict's distance transform ran
    assert "scipy.ndimage" not in mods


def test_fine_distance_lattice_cached_on_disk(tmp_path, monkeypatch):
    """The certified prefilter's lattice is kept in TRIPOD_CACHE: a new process's load equals
    the computed array bit for bit, and a corrupt file is recomputed, not trusted."""
    from framework.model.workpiece import Workpiece
    from framework.space.certified.build import fine_distance

    monkeypatch.setenv("TRIPOD_CACHE", str(tmp_path))
    rng = np.random.default_rng(3)
    A = rng.random((23, 31)) < 0.1
    first = fine_distance(Workpiece(A, (-0.5, 0.5, -0.4, 0.6)), 0.03)
    files = list((tmp_path / "fine_distance").glob("*.npy"))
    assert len(files) == 1
    again = fine_distance(Workpiece(A, (-0.5, 0.5, -0.4, 0.6)), 0.03)  # a fresh workpiece: loaded
    assert again[1] == first[1] and np.array_equal(again[0], first[0])
    files[0].write_bytes(b"not an array")
    third = fine_distance(Workpiece(A, (-0.5, 0.5, -0.4, 0.6)), 0.03)
    assert np.array_equal(third[0], first[0])
