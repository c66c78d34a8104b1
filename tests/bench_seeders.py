"""Benchmark of the seeders on the default scene: ``python tests/bench_seeders.py``.

Per seeder and grid resolution: seconds for N = 10 trajectories, mean and best Chebyshev
gap to the certified bound (``S_inf / (d h) - 1``), mean number of points, and whether
every trajectory passed the core's segment check. B and the wavefront field are built
before the clock starts (they are shared by every seeder of a scene). Not collected by
pytest (the name does not match ``test_*.py``).

Options: ``--L 64 128``, ``--n 10``, ``--seed 0``, ``--seeders wave genetic ...``
(default: every registered seeder; one that cannot be loaded or fails is reported as such).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from framework.base.registry import SEEDERS  # noqa: E402
from framework.problem import load_problem  # noqa: E402


def bench(names: list[str], Ls: list[int], n: int, seed: int) -> list[dict]:
    rows = []
    for L in Ls:
        problem = load_problem(ROOT / "experiments" / "scenes" / "default.yaml", L=L)
        problem.dist  # noqa: B018 - the wavefront is shared by all seeders: build it off the clock
        for name in names:
            row = {"L": L, "seeder": name}
            try:
                seeder = SEEDERS.make(name)
                t0 = time.perf_counter()
                res = seeder(problem, n, np.random.default_rng(seed))
                row["seconds"] = time.perf_counter() - t0
            except Exception as e:  # a benchmark reports a failure, it does not stop
                row["error"] = f"{type(e).__name__}: {e}"
                rows.append(row)
                continue
            ev = [problem.evaluate(t, continuous=False) for t in res.trajectories]
            gaps = np.array([e["gap"] for e in ev])
            row.update(
                got=len(ev),
                gap_mean=float(gaps.mean()) if len(ev) else np.nan,
                gap_best=float(gaps.min()) if len(ev) else np.nan,
                points=float(np.mean([e["n_points"] for e in ev])) if ev else np.nan,
                safe=all(e["segment_safe"] and e["endpoints_match"] for e in ev),
                reason=res.reason,
            )
            rows.append(row)
    return rows


def table(rows: list[dict], n: int) -> str:
    head = f"| seeder | L | seconds (N={n}) | got | gap mean | gap best | mean points | all safe |"
    out = [head, "|" + "---|" * 8]
    for r in rows:
        if "error" in r:
            out.append(f"| {r['seeder']} | {r['L']} | failed: {r['error'][:60]} | | | | | |")
            continue
        out.append(
            f"| {r['seeder']} | {r['L']} | {r['seconds']:.3f} | {r['got']} | {100 * r['gap_mean']:.2f} % | "
            f"{100 * r['gap_best']:.2f} % | {r['points']:.1f} | {'yes' if r['safe'] else 'NO'} |"
        )
    notes = [f"- {r['seeder']} L={r['L']}: {r['reason']}" for r in rows if r.get("reason")]
    return "\n".join(out + ([""] + notes if notes else []))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--L", type=int, nargs="+", default=[64, 128])
    ap.add_argument("--n", type=int, default=10)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--seeders", nargs="+", default=None)
    args = ap.parse_args(argv)
    names = args.seeders or SEEDERS.names()
    rows = bench(names, args.L, args.n, args.seed)
    print(table(rows, args.n))
    return 0 if all("error" not in r and r.get("safe", False) for r in rows) else 1


if __name__ == "__main__":
    sys.exit(main())
