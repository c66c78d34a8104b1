"""The frozen Problem: built once from a space, the endpoints and the objective."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from framework.base.errors import TripodError
from framework.motion.objective import PaperObjective
from framework.problem import Problem, build_problem
from framework.problem.scene import parse_scene
from framework.space.config_space import Space


def test_problem_is_frozen_and_keeps_the_requests(default_problem_24):
    p = default_problem_24
    with pytest.raises(dataclasses.FrozenInstanceError):
        p.start = (0, 0, 0)
    with pytest.raises(dataclasses.FrozenInstanceError):
        p.objective = PaperObjective(0.5)
    assert isinstance(p.space, Space) and p.free is p.space.free and p.grid is p.space.grid
    # the pose endpoints' joint lengths, before snapping: IK of the requested pose
    pose = np.array([-0.35, 0.0, np.radians(40.0)])
    assert np.allclose(p.start_request, p.mechanism.ik(pose))
    assert np.allclose(p.endpoints["start"]["lengths"], p.start_request)
    # the snapped cell is the allowed cell nearest the request (within one cell diagonal)
    assert np.linalg.norm(p.grid.index(p.start_request) - np.array(p.start)) <= np.sqrt(3) / 2 + 1e-9
    assert p.alpha == 0.001 and p.vmax == 0.05 and p.objective == PaperObjective(0.001, 0.05)


def test_index_and_length_endpoints(two_link_problem):
    p = two_link_problem
    assert np.allclose(p.start_request, [10.0, 20.0]) and np.allclose(p.goal_request, [70.0, 35.0])
    spec = parse_scene({"mechanism": {"kind": "joint_space", "m": 2, "lmin": 0.0, "lmax": 10.0},
                        "grid": {"L": 10}, "start": {"index": [1, 2]}, "goal": {"lengths": [9.0, 9.0]}})
    q = build_problem(spec, ".", use_cache=False)
    assert q.start == (1, 2) and q.start_request is None and np.allclose(q.goal_request, [9.0, 9.0])


def test_with_free_and_bad_endpoints(two_link_problem):
    p = two_link_problem
    free = p.free.copy()
    free[tuple(np.array(p.goal) + [0, 1])] = False
    q = p.with_free(free)
    assert q.free is not p.free and q.start == p.start and "_wavefront" not in q.__dict__
    assert q.dist is not p.dist
    blocked = p.free.copy()
    blocked[p.start] = False
    with pytest.raises(TripodError, match="not an allowed cell"):
        Problem(p.name, p.space.with_free(blocked), p.start, p.goal)
