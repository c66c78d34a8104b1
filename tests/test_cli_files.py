"""The trajectory and schedule CSVs written without pandas: the same bytes as pandas'
``to_csv(index=False, float_format="%.12g")``, read back, checked against the drive range."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from framework.base.errors import TripodError
from framework.motion.trajectory import (
    Trajectory,
    format_table,
    read_csv,
    trajectory_columns,
    write_csv,
)
from framework.space.grid import JointGrid


def _pandas_text(names, cols) -> str:
    return pd.DataFrame(dict(zip(names, cols, strict=True))).to_csv(index=False, float_format="%.12g")


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_table_bytes_equal_pandas(seed):
    rng = np.random.default_rng(seed)
    n, m = int(rng.integers(1, 300)), int(rng.integers(1, 5))
    scale = 10.0 ** rng.integers(-8, 8)
    lengths = rng.normal(size=(n, m)) * scale
    lengths[rng.random((n, m)) < 0.05] = 0.0
    lengths[rng.random((n, m)) < 0.02] = -0.0
    idx = rng.integers(-5, 10**6, size=(n, m))
    poses = rng.normal(size=(n, 3))
    poses[rng.random((n, 3)) < 0.1] = np.nan  # no FK pose there: pandas writes an empty field
    poses[0, 0] = np.inf
    traj = Trajectory(lengths, idx)
    names, cols = trajectory_columns(traj, poses)
    assert format_table(names, cols) == _pandas_text(names, cols)
    names, cols = trajectory_columns(Trajectory(lengths))
    assert format_table(names, cols) == _pandas_text(names, cols)


def test_fields_equal_python_percent_g():
    """The C formatter against Python's own ``"%.12g"``: every magnitude, the fast path's
    edges (powers of ten, rounding to the next power, near-ties) and their neighbours."""
    rng = np.random.default_rng(7)
    edges = [1e-4, 9.99999999999949e-5, 9.9999999999995e-5, 999999999999.5, 999999999999.4, 1e12,
             0.5, 0.05, 2.5, 0.1 + 0.2, 1 / 3, 123456789012.5, 12345678901.25, 0.0, -0.0, np.inf, -np.inf]
    vals = np.concatenate([rng.normal(size=20000) * 10.0 ** rng.integers(-9, 15, 20000),
                           10.0 ** rng.uniform(-4.5, 12.5, 20000),
                           np.round(rng.random(20000) * 1e4) / 1e3,  # short decimals
                           rng.integers(-10**6, 10**6, 20000) * 0.5e-11,  # ties at the 12th digit
                           [10.0 ** k for k in range(-7, 15)], edges])
    vals = np.concatenate([vals, np.nextafter(vals, np.inf), np.nextafter(vals, -np.inf)])
    text = format_table(["x"], [vals])
    assert text == "x\n" + "".join("%.12g\n" % v for v in vals.tolist())  # noqa: UP031 - the % operator is the reference


def test_schedule_bytes_equal_pandas(tmp_path, default_problem_24):
    from framework.motion.dynamics import schedule_arrays, schedule_for
    from framework.motion.sampling import schedule_columns
    from seeders.wave import descend

    p = default_problem_24
    traj = p.trajectory(descend(p, np.random.default_rng(0)))
    names, cols = schedule_columns(*schedule_arrays(p, traj, 250.0))
    assert len(cols[0]) > 100
    assert format_table(names, cols) == schedule_for(p, traj, 250.0).to_csv(index=False, float_format="%.12g")


def test_read_back_and_range(tmp_path):
    grid = JointGrid(2, 0.5, 1.5, 10)
    idx = np.array([[0, 0], [3, 4], [10, 10]])
    path = tmp_path / "t.csv"
    write_csv(Trajectory.from_indices(idx, grid), path)
    back = read_csv(path, 2, grid)
    assert np.array_equal(back.idx, idx) and np.allclose(back.lengths, grid.lengths(idx))
    path.write_text("l1,l2\n0.5,0.5\n1.6,1.0\n")
    with pytest.raises(TripodError, match=r"row 2, column l1 = 1.6 is outside .*\[0.5, 1.5\]"):
        read_csv(path, 2, grid)
    path.write_text("i1,i2\n0,0\n11,3\n")
    with pytest.raises(TripodError, match="not a grid index 0..10"):
        read_csv(path, 2, grid)
    path.write_text("l1,l2\n\n0.5,0.75\n\n1.0,x\n")
    with pytest.raises(TripodError, match="row 2, column l2 is NaN or not a number"):
        read_csv(path, 2, grid)
    path.write_text("")
    with pytest.raises(TripodError, match="empty file"):
        read_csv(path, 2, grid)
    path.write_bytes(b"l1,l2\n\xff\xfe,1\n")
    with pytest.raises(TripodError, match="cannot read"):
        read_csv(path, 2, grid)


def test_schedule_with_jerks_bytes_equal_pandas(tmp_path):
    import yaml

    from framework.motion.dynamics import schedule_arrays, schedule_for
    from framework.motion.sampling import schedule_columns
    from framework.problem import load_problem
    from seeders.wave import descend

    from .conftest import DEFAULT

    data = yaml.safe_load(DEFAULT.read_text())
    data["drives"] = {"vmax": 0.05, "amax": 0.4, "jmax": 3.0}
    scene = tmp_path / "jerk.yaml"
    scene.write_text(yaml.safe_dump(data))
    p = load_problem(scene, L=16)
    traj = p.trajectory(descend(p, np.random.default_rng(2)))
    names, cols = schedule_columns(*schedule_arrays(p, traj, 200.0))
    assert names[-3:] == ["j1", "j2", "j3"]
    assert format_table(names, cols) == schedule_for(p, traj, 200.0).to_csv(index=False, float_format="%.12g")
