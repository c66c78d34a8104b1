"""Metrics on hand-made trajectories (docs/method.md#kinematics)."""

import math

import numpy as np
import pandas as pd
import pytest

from framework.base.errors import TripodError
from framework.motion.trajectory import (
    Trajectory,
    chebyshev_length,
    duration,
    euclidean_length,
    metrics,
    objective,
    read_csv,
    reversals,
    write_csv,
)
from framework.space.grid import JointGrid


def test_hand_computed_values():
    L = np.array([[0.0, 0.0], [3.0, 4.0], [3.0, 1.0], [5.0, 1.0]])
    assert chebyshev_length(L) == 4 + 3 + 2
    assert euclidean_length(L) == 5 + 3 + 2
    assert objective(L, 0.1) == pytest.approx(9 + 1.0)
    assert duration(L, vmax=2.0) == 4.5
    # drive 2 goes up (+4) then down (-3): one reversal; drive 1 never reverses
    assert reversals(L) == 1


def test_paper_table1_identity():
    """Table 1: 47.505 + 0.001 * 55.891 = 47.561 (and 51.553 -> 51.609)."""
    assert 47.505 + 0.001 * 55.891 == pytest.approx(47.561, abs=5e-4)
    assert 51.553 + 0.001 * 55.891 == pytest.approx(51.609, abs=5e-4)
    # green is 8.5 % slower than red
    assert 51.553 / 47.505 - 1 == pytest.approx(0.085, abs=5e-4)


def test_fig6_loss_of_euclidean_optimality():
    """Fig. 6: two paths of equal Euclidean length differ in duration by 1 - sin 60°."""
    a = np.array([[0.0, 0.0], [1.0, 0.0]])
    b = np.array([[0.0, 0.0], [math.cos(math.pi / 3), math.sin(math.pi / 3)]])
    assert euclidean_length(a) == pytest.approx(euclidean_length(b))
    assert 1 - chebyshev_length(b) / chebyshev_length(a) == pytest.approx(1 - math.sin(math.radians(60)))


def test_grid_metrics_are_exact_multiples_of_h():
    g = JointGrid(3, 0.3, 1.3, 64)
    idx = np.array([[0, 0, 0], [1, 1, 0], [2, 1, 1], [2, 2, 2]])
    m = metrics(g.lengths(idx), 0.001, 0.05, idx, g.h)
    assert m["chebyshev_length"] == 3 * g.h
    assert m["euclidean_length"] == pytest.approx(3 * math.sqrt(2) * g.h)
    assert m["n_points"] == 4


def test_dedupe():
    t = Trajectory(np.array([[0, 0], [0, 0], [1, 1], [1, 1], [2, 1]]), np.array([[0, 0], [0, 0], [1, 1], [1, 1], [2, 1]]))
    assert t.dedupe().idx.tolist() == [[0, 0], [1, 1], [2, 1]]


def test_csv_round_trip(tmp_path):
    g = JointGrid(2, 0.0, 10.0, 10)
    t = Trajectory.from_indices(np.array([[0, 0], [1, 2], [3, 3]]), g)
    write_csv(t, tmp_path / "t.csv")
    back = read_csv(tmp_path / "t.csv", 2, g)
    assert np.array_equal(back.idx, t.idx) and np.allclose(back.lengths, t.lengths)
    df = pd.read_csv(tmp_path / "t.csv")
    assert list(df.columns) == ["l1", "l2", "i1", "i2"]


def test_csv_errors(tmp_path):
    p = tmp_path / "bad.csv"
    p.write_text("l1,l3\n1,2\n")
    with pytest.raises(TripodError, match="missing column.*l2"):
        read_csv(p, 2)
    p.write_text("l1,l2\n1,2\n3,nan\n")
    with pytest.raises(TripodError, match="row 2, column l2 is NaN"):
        read_csv(p, 2)
    with pytest.raises(TripodError, match="not found"):
        read_csv(tmp_path / "nope.csv", 2)
