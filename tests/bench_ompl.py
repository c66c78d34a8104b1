"""Benchmark of the OMPL seeders on the default scene (not collected by pytest).

    python tests/bench_ompl.py [--L 64 128] [--budgets 1 5] [--runs 1] [--n-prm 10]

Per method: wall seconds of the seeder call (process start-up included), trajectories
returned, Chebyshev gap to the certified grid bound (``problem.lower_bound``; off-grid peer
paths can come out slightly below it), objective gap to ``problem.objective_bound``, and
how many returned paths are segment-safe by the core's check.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from framework.base.registry import SEEDERS
from framework.problem import load_problem

PEERS = ["ompl_rrtstar", "ompl_bitstar", "ompl_aorrtc", "ompl_prmstar"]


def _row(problem, label, budget, res, seconds, n):
    evs = [problem.evaluate(t, continuous=False) for t in res.trajectories]
    gaps = [e["gap"] for e in evs]
    fgap = [e["objective"] / problem.objective_bound - 1 for e in evs]
    safe = sum(e["segment_safe"] for e in evs)
    pts = [e["n_points"] for e in evs]
    fmt = lambda v: f"{v:+.4f}" if v == v else "   -  "  # noqa: E731
    return (f"| {problem.grid.L:4d} | {label:13s} | {budget:>6s} | {seconds:7.2f} | {len(evs):2d}/{n:<2d} | "
            f"{fmt(np.mean(gaps) if gaps else float('nan'))} | {fmt(min(gaps) if gaps else float('nan'))} | "
            f"{fmt(min(fgap) if fgap else float('nan'))} | {safe:2d}/{len(evs):<2d} | "
            f"{np.mean(pts) if pts else 0:6.1f} |" + (f" {res.reason[:60]}" if res.reason else ""))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--L", type=int, nargs="+", default=[64, 128])
    ap.add_argument("--budgets", type=float, nargs="+", default=[1.0, 5.0])
    ap.add_argument("--runs", type=int, default=1, help="runs (seeds) per peer and budget")
    ap.add_argument("--n-prm", type=int, default=10)
    ap.add_argument("--scene", default="experiments/scenes/default.yaml")
    args = ap.parse_args()
    print("| L | method | budget | seconds | paths | mean Cheb. gap | best Cheb. gap | best F gap | seg-safe | mean points |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for L in args.L:
        problem = load_problem(args.scene, L=L)
        for label, seeder, budget, n in (
            [("wave", SEEDERS.make("wave"), "-", args.n_prm),
             ("prm", SEEDERS.make("prm"), "ms", args.n_prm)]
            + [(name[5:], SEEDERS.make(name, time_limit=b), f"{b:g} s", args.runs)
               for b in args.budgets for name in PEERS]
        ):
            t0 = time.perf_counter()
            res = seeder(problem, n, np.random.default_rng(0))
            print(_row(problem, label, budget, res, time.perf_counter() - t0, n), flush=True)


if __name__ == "__main__":
    main()
