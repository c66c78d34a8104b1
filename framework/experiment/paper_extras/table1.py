"""The paper's Table 1: two routes after discrete local optimisation, on opposite sides of an
obstacle, in a two-drive scene (paper Figs. 9 and 10).

The obstacle is the forbidden component that blocks the straight segment C0 -> CK. The two
homotopy classes are "above" and "below" it (in the second drive's length): half the family
is seeded with the column below the obstacle blocked (so it passes above), half with the
column above blocked. Every seed is then refined on the unmodified scene, and the best
refined route of each class is reported; the faster one is red, the slower green, as in the
paper.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from framework.base.errors import TripodError
from framework.base.registry import REFINERS, SEEDERS
from framework.motion.trajectory import Trajectory
from framework.planning.pipeline import plan, refine_trajectory
from framework.problem import Problem

#: the paper's Table 1 (alpha = 0.001)
PAPER = {
    "euclidean_length": (55.891, 55.891),
    "chebyshev_length": (47.505, 51.553),
    "objective": (47.561, 51.609),
    "slower_%": 8.5,
}


@dataclass
class Route:
    side: str
    seed: Trajectory
    refined: Trajectory
    seed_metrics: dict
    metrics: dict


@dataclass
class Table1Result:
    problem: Problem
    obstacle: np.ndarray  # bool mask of the blocking forbidden component
    routes: list[Route]
    red: Route | None
    green: Route | None
    table: pd.DataFrame
    notes: list[str] = field(default_factory=list)


def blocking_obstacle(problem: Problem) -> np.ndarray:
    """The forbidden component crossed first by the straight segment from C0 to CK."""
    from scipy import ndimage

    if problem.m != 2:
        raise TripodError(f"Table 1 needs a two-drive scene (this one has m = {problem.m})")
    labels, n = ndimage.label(~problem.free, structure=np.ones((3, 3)))
    a, b = np.array(problem.start, float), np.array(problem.goal, float)
    for t in np.linspace(0, 1, 4 * int(np.abs(b - a).max()) + 2):
        c = tuple(np.rint(a + t * (b - a)).astype(int))
        if labels[c]:
            return labels == labels[c]
    raise TripodError("Table 1: the straight segment C0 -> CK is not blocked; the scene needs an obstacle between them")


def side_problems(problem: Problem, obstacle: np.ndarray) -> dict[str, Problem]:
    """Copies of the problem with the column below (or above) the obstacle forbidden."""
    cols = np.flatnonzero(obstacle.any(axis=1))
    col = int(cols[len(cols) // 2])
    rows = np.flatnonzero(obstacle[col])
    out = {}
    for side in ("above", "below"):
        free = problem.free.copy()
        if side == "above":
            free[col, : rows.min()] = False
        else:
            free[col, rows.max() + 1:] = False
        p = problem.with_free(free)
        if not p.reachable:
            raise TripodError(f"Table 1: no route passes {side} the obstacle")
        out[side] = p
    return out


def side_of(traj: Trajectory, problem: Problem, obstacle: np.ndarray) -> str:
    """Which side of the obstacle's middle column a route crosses it on."""
    cols = np.flatnonzero(obstacle.any(axis=1))
    col = float(cols[len(cols) // 2])
    mid = float(np.flatnonzero(obstacle[int(col)]).mean())
    idx = traj.index_coords(problem.grid)
    for p, q in zip(idx[:-1], idx[1:], strict=True):
        if (p[0] - col) * (q[0] - col) <= 0 and p[0] != q[0]:
            y = p[1] + (col - p[0]) / (q[0] - p[0]) * (q[1] - p[1])
            return "above" if y > mid else "below"
    return "above" if idx[:, 1].mean() > mid else "below"


def table1(problem: Problem, seeder: str = "decomposition", n: int = 12, seed: int = 0,
           seeder_params: dict | None = None, refiner: str = "discrete_local",
           refiner_params: dict | None = None) -> Table1Result:
    """Seed ``n`` routes (half per side), refine each, keep the best of each side."""
    obstacle = blocking_obstacle(problem)
    sides = side_problems(problem, obstacle)
    ref = REFINERS.make(refiner, **(refiner_params or {}))
    routes: list[Route] = []
    rng = np.random.default_rng(seed)
    for k, sp in enumerate(sides.values()):
        # seeded on the side's problem, refined on the unmodified one
        s = SEEDERS.make(seeder, **(seeder_params or {}))
        res = plan(sp, s, [], n // 2 + (n % 2 if k == 0 else 0), rng, continuous=False)
        for t in res.seeds.trajectories:
            r = refine_trajectory(problem, t, [ref], continuous=False)
            out = r.trajectories[0] if r.trajectories[0] is not None else t
            routes.append(Route(side_of(out, problem, obstacle), t, out,
                                problem.evaluate(t, continuous=False), problem.evaluate(out, continuous=False)))
    notes = []
    best: dict[str, Route] = {}
    for r in routes:
        if not r.metrics["segment_safe"]:
            continue
        if r.side not in best or r.metrics["objective"] < best[r.side].metrics["objective"]:
            best[r.side] = r
    red = green = None
    if len(best) == 2:
        red, green = sorted(best.values(), key=lambda r: r.metrics["objective"])
    else:
        notes.append(f"Table 1: refined routes found on {sorted(best)} only")
    return Table1Result(problem, obstacle, routes, red, green, _table(red, green, problem.alpha), notes)


def _table(red: Route | None, green: Route | None, alpha: float) -> pd.DataFrame:
    def val(r: Route | None, k: str) -> float:
        return float(r.metrics[k]) if r is not None else math.nan

    rows = []
    names = {"euclidean_length": "Trajectory length (Euclidean)",
             "chebyshev_length": "Length according to Chebyshev (duration x vmax)",
             "objective": f"Objective function (alpha = {alpha:g})"}
    for k, label in names.items():
        rows.append({"quantity": label, "paper_red": PAPER[k][0], "paper_green": PAPER[k][1],
                     "ours_red": val(red, k), "ours_green": val(green, k)})
    slower = 100 * (val(green, "chebyshev_length") / val(red, "chebyshev_length") - 1) if red and green else math.nan
    paper_slower = 100 * (PAPER["chebyshev_length"][1] / PAPER["chebyshev_length"][0] - 1)
    rows.append({"quantity": "Green slower than red (%)", "paper_red": math.nan,
                 "paper_green": round(paper_slower, 2), "ours_red": math.nan, "ours_green": slower})
    return pd.DataFrame(rows)


def table1_markdown(res: Table1Result) -> str:
    t = res.table

    def f(v: float) -> str:
        return "" if v is None or (isinstance(v, float) and math.isnan(v)) else f"{v:.3f}"

    lines = ["| Trajectory (Table 1) | paper: red | paper: green | ours: red | ours: green |",
             "|---|---:|---:|---:|---:|"]
    for _, r in t.iterrows():
        lines.append(f"| {r['quantity']} | {f(r['paper_red'])} | {f(r['paper_green'])} | {f(r['ours_red'])} | {f(r['ours_green'])} |")
    return "\n".join(lines) + "\n"
