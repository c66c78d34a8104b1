"""The order solvers of framework/program/order.py against brute force and each other, and the
exact-ends bound of framework/problem/bounds.py."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from framework.model.drives import DriveLimits
from framework.motion.profiles import duration_bound
from framework.problem.bounds import exact_ends_duration_bound, exact_ends_length_bound
from framework.program.order import Arcs, assignment_bound, fixed_directions, held_karp, routing


def random_arcs(rng: np.random.Generator, n: int, home: bool = True) -> Arcs:
    """Random targets in the plane; variants of reversible stages; asymmetric costs from the
    distances between exits and entries."""
    variants, ent, ext = [], [], []
    pts = []
    for i in range(n):
        a, b = rng.uniform(0, 10, 2), rng.uniform(0, 10, 2)
        if rng.random() < 0.4:
            b = a
        pts.append((a, b))
        rev = rng.random() < 0.5 and not np.array_equal(a, b)
        for r in (False, True) if rev else (False,):
            variants.append((i, r))
            ent.append(b if r else a)
            ext.append(a if r else b)
    E, X = np.array(ent), np.array(ext)
    W = np.abs(X[:, None, :] - E[None, :, :]).max(axis=2) + rng.uniform(0, 0.5, (len(E), len(E)))
    h = rng.uniform(0, 10, 2)
    first = np.abs(E - h).max(axis=1) if home else np.zeros(len(E))
    last = np.abs(X - h).max(axis=1) if home else np.zeros(len(E))
    return Arcs(tuple(variants), W, first, last, n)


def brute(arcs: Arcs, orders=None) -> float:
    best = np.inf
    for perm in orders or itertools.permutations(range(arcs.n)):
        for dirs in itertools.product(*[[r for s, r in arcs.variants if s == i] for i in perm]):
            best = min(best, arcs.cost(list(zip(perm, dirs, strict=True))))
    return best


@pytest.mark.parametrize("seed", range(6))
def test_held_karp_is_exact(seed):
    rng = np.random.default_rng(seed)
    arcs = random_arcs(rng, int(rng.integers(1, 7)), home=bool(seed % 2))
    t = held_karp(arcs)
    assert sorted(s for s, _ in t.steps) == list(range(arcs.n))
    assert t.cost == pytest.approx(arcs.cost(t.steps), rel=1e-12)
    assert t.cost == pytest.approx(brute(arcs), rel=1e-12)


@pytest.mark.parametrize("seed", range(2))
def test_routing_matches_held_karp(seed):
    """Guided local search finds the optimum of 9 stages within a few seconds (a time limit, so
    the margin is generous for a loaded machine)."""
    rng = np.random.default_rng(100 + seed)
    arcs = random_arcs(rng, 9, home=bool(seed % 2))
    exact = held_karp(arcs)
    t = routing(arcs, seconds=3.0)
    assert sorted(s for s, _ in t.steps) == list(range(9))
    assert t.cost >= exact.cost * (1 - 1e-9)
    assert t.cost <= exact.cost * 1.01


@pytest.mark.parametrize("seed", range(4))
def test_fixed_directions_and_assignment_bound(seed):
    rng = np.random.default_rng(200 + seed)
    arcs = random_arcs(rng, 6, home=bool(seed % 2))
    order = list(rng.permutation(6))
    t = fixed_directions(arcs, order)
    assert [s for s, _ in t.steps] == order
    assert t.cost == pytest.approx(brute(arcs, [order]), rel=1e-12)
    lb = assignment_bound(arcs, home=bool(seed % 2))
    assert lb <= held_karp(arcs).cost * (1 + 1e-12)
    assert lb > 0


def test_exact_ends_length_bound_numbers():
    c0, ck = np.array([1.0, 1.0]), np.array([5.0, 1.0])
    rs, rg = np.array([1.2, 0.9]), np.array([4.7, 1.1])
    # d h = 10 * 0.5 = 5; connectors 0.2 and 0.3
    assert exact_ends_length_bound(10, 0.5, rs, c0, rg, ck) == pytest.approx(4.5)
    # a short wavefront distance: the straight line |rg - rs|_inf = 3.5 holds
    assert exact_ends_length_bound(4, 0.5, rs, c0, rg, ck) == pytest.approx(3.5)
    assert np.isnan(exact_ends_length_bound(-1, 0.5, rs, c0, rg, ck))
    lim = DriveLimits(0.5, 0.25)
    assert exact_ends_duration_bound(10, 0.5, rs, c0, rg, ck, lim) == pytest.approx(duration_bound(4.5, lim))
    many = exact_ends_duration_bound(np.array([[10, 4]]), 0.5, rs, c0, rg, ck, lim)
    assert many.shape == (1, 2)
    assert many[0, 1] == pytest.approx(duration_bound(3.5, lim))


def test_wavefronts_on_an_executor_equal_the_serial_ones(tmp_path):
    from concurrent.futures import ThreadPoolExecutor

    from framework.program.costs import move_costs
    from framework.program.spec import load_job
    from tests.program_jobs import random_job, write_job

    job = load_job(write_job(random_job(np.random.default_rng(3), 5, L=16), tmp_path / "job.yaml"))
    serial = move_costs(job)
    with ThreadPoolExecutor(2) as ex:
        mapped = move_costs(job, ex)
    assert mapped.wavefronts == serial.wavefronts
    assert np.array_equal(mapped.bound, serial.bound, equal_nan=True)
    assert all(np.array_equal(mapped.fields[c], serial.fields[c]) for c in serial.fields)


@pytest.mark.parametrize("seed", range(3))
def test_stage_line_takes_exactly_its_duration(seed):
    from framework.motion.profiles import rest_to_rest_time
    from framework.program.schedule import StagePiece, cruise_speed

    rng = np.random.default_rng(seed)
    lim = DriveLimits(float(rng.uniform(0.5, 2)), float(rng.uniform(0.5, 3)))
    a, b = rng.uniform(0, 5, 3), rng.uniform(0, 5, 3)
    s = float(np.abs(b - a).max())
    T = float(rest_to_rest_time(s, lim)) * float(rng.uniform(1.0, 3.0))
    v = cruise_speed(s, T, lim)
    assert s / v + v / lim.amax == pytest.approx(T, rel=1e-12)
    p = StagePiece(a, b, T, lim)
    t = np.linspace(0, T, 2001)
    pos, vel, acc = p.at(t)
    assert np.allclose(pos[0], a) and np.allclose(pos[-1], b, atol=1e-12)
    assert np.abs(vel).max() <= lim.vmax * (1 + 1e-12) and np.abs(acc).max() <= lim.amax * (1 + 1e-12)
    assert np.abs(vel[0]).max() == 0 and np.abs(vel[-1]).max() < 1e-12
