"""The one objective (framework/motion/objective.py): hand-computed values, the vectorised and the
scalar paths agree, the bound holds, and no other module computes eq. 3 itself."""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pytest

from framework.motion.objective import Objective, PaperObjective
from framework.motion.trajectory import metrics
from seeders.wave import WaveSeeder
from seeders.waypoints import batch_objective, objective_of

ROOT = Path(__file__).resolve().parents[1]


def test_paper_objective_hand_computed():
    obj = PaperObjective(alpha=0.1, vmax=2.0)
    L = np.array([[0.0, 0.0], [3.0, 4.0], [3.0, 1.0], [5.0, 1.0]])
    # S_inf = 4 + 3 + 2, S_2 = 5 + 3 + 2
    assert obj.path_cost(L) == pytest.approx(9 + 0.1 * 10)
    assert obj.segment_costs(np.diff(L, axis=0)) == pytest.approx([4.5, 3.3, 2.2])
    assert obj.segment_cost([3.0, -4.0]) == pytest.approx(4.5)
    assert obj.additive and obj.homogeneous and obj.units == "length"
    assert obj.path_cost(L) == pytest.approx(obj.segment_costs(np.diff(L, axis=0)).sum())


def test_grid_costs_match_length_costs():
    obj = PaperObjective(alpha=0.001)
    rng = np.random.default_rng(0)
    idx = np.cumsum(rng.integers(-3, 4, size=(30, 3)), axis=0)
    h = 0.0125
    assert obj.grid_path_cost(idx, h) == pytest.approx(obj.path_cost(idx * h), rel=1e-12)
    steps = np.diff(idx, axis=0)
    assert obj.grid_segment_costs(steps, h) == pytest.approx(obj.segment_costs(steps * h), rel=1e-12)
    # eq. 12 in index units is the two segments' cost divided by h
    a, c, b = idx[0], idx[1:10], idx[11]
    two = obj.grid_segment_costs(c - a, h) + obj.grid_segment_costs(b - c, h)
    assert obj.local_costs(c - a, b - c, h) * h == pytest.approx(two, rel=1e-12)
    # the metrics of a row use the same numbers
    m = metrics(idx * h, obj, 0.05, idx, h)
    assert m["objective"] == obj.grid_path_cost(idx, h)
    assert m["objective"] == pytest.approx(m["chebyshev_length"] + 0.001 * m["euclidean_length"])


def test_bound_holds_and_seeders_use_the_objective(default_problem_24):
    p = default_problem_24
    assert p.objective == PaperObjective(p.alpha, p.vmax)
    res = WaveSeeder()(p, 3, np.random.default_rng(0))
    for t in res.trajectories:
        F = p.evaluate(t, continuous=False)["objective"]
        assert F >= p.objective_bound - 1e-12
        assert objective_of(p, t.idx) == pytest.approx(F, rel=1e-12)
    F, bad = batch_objective(p, [t.idx for t in res.trajectories], penalty=1.0)
    assert (bad == 0).all()
    assert F == pytest.approx([p.evaluate(t, continuous=False)["objective"] for t in res.trajectories], rel=1e-12)


def test_a_second_objective_plugs_in(default_problem_24):
    """An objective that is not eq. 3 changes what every caller computes (here: S_2 only)."""

    class Euclid(Objective):
        name = "euclid"

        def segment_costs(self, d):
            return np.linalg.norm(d, axis=-1)

        def bound(self, s_min, chord):
            return chord

    p = default_problem_24
    q = type(p)(p.name, p.space, p.start, p.goal, objective=Euclid(), vmax=p.vmax)
    t = WaveSeeder()(p, 1, np.random.default_rng(0)).trajectories[0]
    ev = q.evaluate(t, continuous=False)
    assert ev["objective"] == pytest.approx(ev["euclidean_length"], rel=1e-12)
    assert objective_of(q, t.idx) == pytest.approx(ev["euclidean_length"], rel=1e-12)
    assert ev["objective_bound"] <= ev["objective"]


def test_bad_objective_parameters():
    with pytest.raises(ValueError):
        PaperObjective(alpha=-1)
    with pytest.raises(ValueError):
        PaperObjective(vmax=0)
    assert math.isfinite(PaperObjective().alpha)


#: eq. 3 written out: a max of |d| plus alpha times a norm (or alpha times a sum of squares)
EQ3 = [
    re.compile(r"max\(.*\)\s*\+\s*[\w.]*alpha\s*\*"),
    re.compile(r"[\w.]*alpha\s*\*\s*(np\.|math\.)?(sqrt|linalg\.norm|hypot)"),
    re.compile(r"[\w.]*alpha\s*\*\s*(eucl|s2|s_2|euclidean)"),
]


def test_no_module_computes_eq3_outside_objective_py():
    offenders = []
    for folder in ("framework", "seeders", "optimisers"):
        for path in sorted((ROOT / folder).rglob("*.py")):
            if path.name == "objective.py" and path.parent.name == "motion":
                continue
            for n, line in enumerate(path.read_text().splitlines(), 1):
                code = line.split("#", 1)[0]
                if any(rx.search(code) for rx in EQ3):
                    offenders.append(f"{path.relative_to(ROOT)}:{n}: {line.strip()}")
    assert not offenders, "eq. 3 computed outside framework/motion/objective.py:\n" + "\n".join(offenders)


def test_the_grep_finds_a_copy(tmp_path):
    """The patterns above catch the forms eq. 3 took before it moved (so the test can fail)."""
    copies = [
        "return d.max(axis=1) + alpha * np.sqrt((d**2).sum(axis=1))",
        "cost = np.abs(dv).max(axis=1) + problem.alpha * np.sqrt((dv * dv).sum(axis=1))",
        "seg_f = cheb * h + problem.alpha * np.sqrt((d**2).sum(axis=1)) * h",
        "return cheb + alpha * eucl",
        "opti.minimize(ca.sum1(t) + problem.alpha * eucl)",
    ]
    for c in copies:
        assert any(rx.search(c) for rx in EQ3), c
