"""The warm-start knots of ``casadi_time`` fitted to a corridor (optimisers/casadi_time/knots.py;
docs/duration_refiners.md, "casadi_time")."""

from __future__ import annotations

import numpy as np
import pytest

from optimisers.casadi_time import knots as kn


def staircase(n: int, m: int = 2, size: int = 2) -> tuple[np.ndarray, np.ndarray]:
    """``n`` boxes of ``size`` cells a side (closed regions, index units), each one cell up the
    diagonal from the last: consecutive boxes overlap by ``size - 1`` cells, the others less."""
    lo = np.arange(n)[:, None] * np.ones(m) - 0.5
    return lo, lo + size


@pytest.mark.parametrize("n, N", [(5, 40), (30, 40), (40, 40)])
def test_runs_follow_the_chain_inside_their_boxes(n, N):
    lo, hi = staircase(n)
    M = 20 * n + 1
    s = np.linspace(0.0, n - 0.6, M)
    P = np.stack([s, s + 0.2 * np.sin(s)], axis=1)  # a wavy diagonal through every box
    lo[:, 1] -= 0.5  # room for the wave
    hi[:, 1] += 0.5
    runs = kn.run_cover(P, lo, hi)
    assert runs is not None
    assert runs[0][0] == 0 and runs[-1][1] == M - 1
    boxes = [b for _, _, b in runs]
    assert boxes == sorted(boxes) and len(set(boxes)) == len(boxes)  # chain order, none twice
    for a, e, b in runs:
        seg = P[a : e + 1]
        assert np.all((seg >= lo[b]) & (seg <= hi[b]))
    for (_, e, b), (a, _, c) in zip(runs[:-1], runs[1:], strict=True):
        assert e == a  # the shared knot lies in both boxes
        assert np.all((P[e] >= np.maximum(lo[b], lo[c])) & (P[e] <= np.minimum(hi[b], hi[c])))
    fit = kn.fitted_knots(np.linspace(0.0, 10.0, M), P, lo, hi, N)
    if len(runs) > N:
        assert fit is None
        return
    knots, box, run = fit
    assert len(knots) == N + 1 and len(box) == N and np.all(np.diff(knots) > 0)
    assert knots[0] == 0.0 and knots[-1] == 10.0
    for r in np.unique(run):  # equal lengths within a run, one box per run
        dt = np.diff(knots)[run == r]
        assert np.allclose(dt, dt[0]) and len(np.unique(box[run == r])) == 1


def test_share_gives_every_run_one_and_the_rest_by_duration():
    k = kn.share(np.array([1.0, 0.0, 3.0, 6.0]), 24)
    assert k.sum() == 24 and k.min() >= 1
    assert k[1] == 1 and k[3] > k[2] > k[0]
    assert kn.share(np.ones(5), 4) is None


def test_a_crossing_between_samples_needs_touching_boxes():
    # two boxes that only touch along the plane x = 0.5: the motion crosses it between samples
    lo = np.array([[-0.5, -0.5], [0.5, -0.5]])
    hi = np.array([[0.5, 0.5], [1.5, 0.5]])
    shrunk = (lo + 1e-3, hi - 1e-3)
    P = np.stack([np.linspace(0.0, 1.0, 10), np.zeros(10)], axis=1)
    assert kn.run_cover(P, *shrunk) is None  # the regions do not meet
    runs = kn.run_cover(P, *shrunk, planes=(lo, hi))
    assert [b for _, _, b in runs] == [0, 1]
    assert runs[0][1] == 4 and P[4, 0] < 0.5 < P[5, 0]  # the knot: the last sample of the first box
    far = (lo + np.array([[0, 0], [2, 0]]), hi + np.array([[0, 0], [2, 0]]))  # a gap between them
    P2 = np.stack([np.linspace(0.0, 3.0, 31), np.zeros(31)], axis=1)
    assert kn.run_cover(P2, far[0] + 1e-3, far[1] - 1e-3, planes=far) is None


def test_excess_is_the_worst_chebyshev_distance_outside():
    from framework.space.boxes import Boxes
    from optimisers.casadi_time.sequence import excess

    boxes = Boxes(np.array([[0, 0], [2, 0]]), np.array([[1, 1], [3, 1]]))  # cells 0..1 and 2..3
    inside = [np.array([[0.0, 0.0], [2.5, 0.5]])]
    assert excess(boxes, inside, np.array([0, 1]), 0.0) == 0.0
    out = [np.array([[0.0, 0.0], [0.0, 1.8]])]  # 0.3 above both boxes, 1.5 left of box 1
    assert excess(boxes, out, np.array([0, 1]), 0.0) == pytest.approx(1.5)
    assert excess(boxes, out, np.array([0, 0]), 0.0) == pytest.approx(0.3)
    assert excess(boxes, out, np.array([0, 0]), 0.1) == pytest.approx(0.4)  # shrunk by 0.1
