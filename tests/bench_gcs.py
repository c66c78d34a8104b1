"""Benchmark of ``gcs_corridor`` on the default scene: ``python tests/bench_gcs.py``.

1. Paper model after ``wave`` at L = 128: S_2 cut, Chebyshev gap, seconds (the first call of
   the process, which imports Drake, and the warm calls).
2. Drive limits (amax = 0.1 by default) after ``wave`` at L = 64 and 128: the curve's own
   duration against the certified bound (gap_dynamic), the LPs of the time search, seconds,
   and the duration that TOPP-RA re-timing of the dense samples gives
   (``framework.problem.evaluate.dynamics_columns``, what a result row reports).

B and the wavefront are built before the clock starts. Not collected by pytest.
Options: ``--seeds 1 2 3``, ``--amax 0.1``.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from framework.base.registry import REFINERS, SEEDERS  # noqa: E402
from framework.problem import load_problem  # noqa: E402
from framework.problem.evaluate import dynamics_columns  # noqa: E402

SCENE = ROOT / "experiments" / "scenes" / "default.yaml"


def md(rows: list[dict]) -> str:
    cols = list(rows[0])
    out = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    out += ["| " + " | ".join(f"{r[c]:.4g}" if isinstance(r[c], float) else str(r[c]) for c in cols) + " |"
            for r in rows]
    return "\n".join(out)


def paper(seeds: list[int]) -> list[dict]:
    p = load_problem(SCENE, L=128)
    p.dist  # noqa: B018
    ref = REFINERS.make("gcs_corridor")
    rows = []
    for k, seed in enumerate(seeds):
        tr = SEEDERS.make("wave")(p, 1, np.random.default_rng(seed)).trajectories[0]
        before = p.evaluate(tr, continuous=False)
        t0 = time.perf_counter()
        res = ref(p, tr)
        secs = time.perf_counter() - t0
        ev = p.evaluate(res.trajectory, continuous=False)
        rows.append({"L": 128, "seed": seed, "call": "first (imports Drake)" if k == 0 else "warm",
                     "status": res.status.value, "boxes": res.info.get("boxes"),
                     "S2 cut %": 100 * (1 - ev["euclidean_length"] / before["euclidean_length"]),
                     "gap": ev["gap"], "segment_safe": ev["segment_safe"], "seconds": secs})
    return rows


def drives(seeds: list[int], amax: float) -> list[dict]:
    rows = []
    for L in (64, 128):
        p = load_problem(SCENE, L=L, overrides={"drives.amax": amax})
        p.dist  # noqa: B018
        for seed in seeds:
            tr = SEEDERS.make("wave")(p, 1, np.random.default_rng(seed)).trajectories[0]
            t0 = time.perf_counter()
            res = REFINERS.make("gcs_corridor")(p, tr)
            secs = time.perf_counter() - t0
            i = res.info
            row = dynamics_columns(p, res.trajectory, p.evaluate(res.trajectory, continuous=False)["lower_bound"])
            rows.append({"L": L, "seed": seed, "amax": amax, "status": res.status.value,
                         "input (s)": i.get("duration_input"), "curve (s)": i.get("duration_dynamic"),
                         "bound (s)": i.get("duration_bound"), "gap_dynamic": i.get("gap_dynamic"),
                         "TOPP-RA re-timing (s)": row["duration_dynamic"], "LPs": i.get("lps"),
                         "seconds": secs,
                         "segment_safe": p.evaluate(res.trajectory, continuous=False)["segment_safe"]})
    return rows


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3])
    ap.add_argument("--amax", type=float, default=0.1)
    args = ap.parse_args()
    print("## gcs_corridor, paper model (default scene)\n")
    print(md(paper(args.seeds)))
    print(f"\n## gcs_corridor, drive limits amax = {args.amax} (default scene)\n")
    print(md(drives(args.seeds, args.amax)))


if __name__ == "__main__":
    main()
