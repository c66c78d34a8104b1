"""Benchmark of the refiners on the default scene: ``python tests/bench_refiners.py``.

1. discrete_local: the vectorised candidate scan vs the plain loop (``refine_reference``) on
   the same wave paths, both modes; seconds and ratio (and that the outputs are identical).
2. discrete_local on a 200-point grid trajectory at L = 128 (a wave path forced through a
   via point so that it has 200 points).
3. casadi: seconds, IPOPT iterations and metrics (input -> continuous -> snapped -> returned)
   at L = 64 and 128.

B and the wavefront are built before the clock starts. Not collected by pytest.
Options: ``--n 3`` (trajectories per row), ``--seed 0``.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from framework.problem import load_problem  # noqa: E402
from framework.space.wavefront import distance_field  # noqa: E402
from optimisers.casadi_relaxation import CasadiRefiner  # noqa: E402
from optimisers.discrete_local import DiscreteLocalRefiner  # noqa: E402
from seeders.wave import descend  # noqa: E402

SCENE = ROOT / "experiments" / "scenes" / "default.yaml"


def long_path(problem, n_points: int, rng) -> np.ndarray:
    """A grid path C0 -> V -> CK of unit steps with exactly ``n_points`` points (V chosen so)."""
    ds, dg = distance_field(problem.free, problem.start), problem.dist
    total = np.where((ds >= 0) & (dg >= 0), ds + dg, -1)
    cells = np.argwhere(total == n_points - 1)
    v = tuple(cells[rng.integers(len(cells))])
    return np.concatenate([descend(problem, rng, ds, v)[::-1], descend(problem, rng, dg, v)[1:]])


def md(rows: list[dict], cols: list[str]) -> str:
    def f(v):
        return f"{v:.4g}" if isinstance(v, float) else str(v)
    out = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    out += ["| " + " | ".join(f(r.get(c, "")) for c in cols) + " |" for r in rows]
    return "\n".join(out)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=3)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    rng = np.random.default_rng(args.seed)
    probs = {L: load_problem(SCENE, L=L) for L in (32, 64, 128)}
    for p in probs.values():
        p.dist  # noqa: B018

    rows = []
    for L in (32, 64):
        p = probs[L]
        paths = [p.trajectory(descend(p, rng)) for _ in range(args.n)]
        for mode in ("safe", "faithful"):
            ref = DiscreteLocalRefiner(mode=mode)
            ref.refine(p, paths[0])  # numba warm-up
            t0 = time.perf_counter()
            vec = [ref.refine(p, t) for t in paths]
            tv = time.perf_counter() - t0
            t0 = time.perf_counter()
            loop = [ref.refine_reference(p, t) for t in paths]
            tl = time.perf_counter() - t0
            same = all(np.array_equal(a.trajectory.idx, b.trajectory.idx) for a, b in zip(vec, loop, strict=True))
            rows.append({"L": L, "mode": mode, "paths": len(paths), "points": int(np.mean([len(t) for t in paths])),
                         "vectorised_s": tv / len(paths), "loop_s": tl / len(paths), "ratio": tl / tv, "identical": same})
    print("## discrete_local: vectorised vs plain loop (seconds per trajectory)\n")
    print(md(rows, ["L", "mode", "paths", "points", "vectorised_s", "loop_s", "ratio", "identical"]))

    rows = []
    p = probs[128]
    for k in range(args.n):
        t = p.trajectory(long_path(p, 200, rng))
        for mode in ("safe", "faithful"):
            res = DiscreteLocalRefiner(mode=mode)(p, t)
            ev0, ev = p.evaluate(t, continuous=False), p.evaluate(res.trajectory, continuous=False)
            rows.append({"path": k, "mode": mode, "points_in": len(t), "points_out": len(res.trajectory),
                         "seconds": res.seconds, "passes": res.info["passes"], "cheb_in": ev0["chebyshev_length"],
                         "cheb_out": ev["chebyshev_length"], "eucl_in": ev0["euclidean_length"],
                         "eucl_out": ev["euclidean_length"], "segment_safe": ev["segment_safe"]})
    print("\n## discrete_local: 200-point trajectories at L = 128\n")
    print(md(rows, ["path", "mode", "points_in", "points_out", "seconds", "passes", "cheb_in", "cheb_out",
                    "eucl_in", "eucl_out", "segment_safe"]))

    rows = []
    for L in (64, 128):
        p = probs[L]
        CasadiRefiner()._workpiece_field(p, cap=2 * (p.clearance * 31 / 30) + 0.02)  # bspline built off the clock
        for k in range(args.n):
            t = p.trajectory(descend(p, rng))
            for label, ref in (("default", CasadiRefiner()), ("margin=R/3", CasadiRefiner(margin=p.clearance / 3))):
                res = ref(p, t)
                i = res.info
                c, s, r = i.get("continuous", {}), i.get("snapped", {}), i.get("returned", {})
                rows.append({"L": L, "path": k, "setting": label, "points": len(t), "seconds": res.seconds,
                             "solve_s": i.get("solve_seconds"), "iters": i.get("solver_iterations"),
                             "cheb_in_gap": i["input"]["gap"], "cont_gap": c.get("gap"),
                             "cont_eucl_%": 100 * (c.get("euclidean_length", np.nan) / i["input"]["euclidean_length"] - 1),
                             "cont_min_clear": c.get("min_clearance"), "snap_gap": s.get("gap"),
                             "snap_safe": s.get("segment_safe"), "ret_gap": r.get("gap"),
                             "ret_eucl_%": 100 * (r.get("euclidean_length", np.nan) / i["input"]["euclidean_length"] - 1),
                             "returned": "result" if res.trajectory is not t else "input"})
    print("\n## casadi (R = 0.03; gaps = S_inf / bound - 1; eucl % vs the input)\n")
    print(md(rows, ["L", "path", "setting", "points", "seconds", "solve_s", "iters", "cont_gap", "cont_eucl_%",
                    "cont_min_clear", "snap_gap", "snap_safe", "ret_gap", "ret_eucl_%", "returned"]))


if __name__ == "__main__":
    main()
