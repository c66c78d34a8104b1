"""Benchmark of the duration refiners: ``python tests/bench_dynamics.py [--L 128] [--seeds 0 1 2]``.

For each scene, ``amax`` and seed: a seed path, then refiners. A pipeline is a seeder
(``wave``: one random descent; ``turn_wavefront``: the fastest grid path when the drives
rest at corners; ``clear``: the wall-avoiding paths, one per wall weight, the fastest
result kept) and its refiners: ``turn``, ``turn+blend``, ``dl+blend`` (after wave) and
``clear+fir``, ``wave+fir``. Reported per row: ``gap_dynamic = duration / duration_bound - 1`` (the blended
``duration_dynamic`` of the result rows, ``framework.problem.evaluate``), planning seconds (seeding + refiners;
B and the wavefront are built before the clock starts), whether the output is segment-safe
and its smallest clearance and ``aspect * J`` along dense samples. Then the best pipeline per
scene and ``amax``. Not collected by pytest.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from framework.base.registry import REFINERS, SEEDERS  # noqa: E402
from framework.motion.dynamics import duration_for  # noqa: E402
from framework.problem import load_problem  # noqa: E402

SCENES = {"default": "default.yaml", "narrow": "narrow.yaml", "two_rod": "two_rod.yaml"}
#: name -> (seeder, trajectories asked, refiners); the fastest result of a seeder's paths is kept
PIPELINES = {
    "turn": ("turn_wavefront", 1, []),
    "turn+blend": ("turn_wavefront", 1, ["blend"]),
    "dl+blend": ("wave", 1, ["discrete_local", "blend"]),
    "clear+fir": ("clear", 3, ["fir"]),
    "wave+fir": ("wave", 1, ["fir"]),
}


def run(problem, pipeline: tuple[str, int, list[str]], seed: int) -> dict:
    t0 = time.perf_counter()
    seeder, n, refiners = pipeline
    best, statuses = None, []
    for traj in SEEDERS.make(seeder)(problem, n, np.random.default_rng(seed)).trajectories:
        for name in refiners:
            res = REFINERS.make(name)(problem, traj)
            statuses.append(str(res.status))
            traj = res.trajectory
        t = duration_for(problem, traj)
        if best is None or t < best[0]:
            best = (t, traj)
    traj = best[1]
    seconds = time.perf_counter() - t0
    ev = dm = problem.evaluate(traj)
    return {"gap_dynamic": dm["gap_dynamic"], "duration": dm["duration_dynamic"], "bound": dm["duration_bound"],
            "seconds": seconds,
            "segment_safe": ev["segment_safe"], "min_clearance": ev["min_clearance"],
            "min_jacobian": ev["min_jacobian"], "status": "; ".join(statuses)}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--L", type=int, default=128)
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    ap.add_argument("--amax", type=float, nargs="+", default=[0.1, 0.5, 2.0])
    ap.add_argument("--scenes", nargs="+", default=list(SCENES))
    ap.add_argument("--pipelines", nargs="+", default=list(PIPELINES))
    ap.add_argument("--safety", choices=["grid", "certified"], default="grid",
                    help="B's safety mode (experiments/dynamics.yaml uses certified)")
    ap.add_argument("--out", type=Path, default=None, help="also write the rows as CSV")
    args = ap.parse_args()
    rows = []
    for scene in args.scenes:
        for amax in args.amax:
            p = load_problem(ROOT / "experiments" / "scenes" / SCENES[scene], L=args.L,
                             overrides={"drives.amax": amax, "safety": args.safety})
            p.dist  # noqa: B018
            for seed in args.seeds:
                for name in args.pipelines:
                    r = run(p, PIPELINES[name], seed)
                    rows.append({"scene": scene, "amax": amax, "seed": seed, "pipeline": name, **r})
                    print(f"{scene:8s} a={amax:<4} seed={seed} {name:14s} gap={r['gap_dynamic']:+.4%} "
                          f"t={r['seconds']:.2f}s safe={r['segment_safe']} clr={r['min_clearance']:.4f}", flush=True)
    df = pd.DataFrame(rows)
    if args.out:
        df.to_csv(args.out, index=False)
    g = df.groupby(["scene", "amax", "pipeline"]).agg(gap_mean=("gap_dynamic", "mean"), gap_max=("gap_dynamic", "max"),
                                                       seconds_max=("seconds", "max"), safe=("segment_safe", "all"))
    print(g.to_string(float_format=lambda v: f"{v:.4f}"))
    best = g.reset_index().sort_values("gap_max").groupby(["scene", "amax"]).head(1)
    print("\nbest pipeline per scene and amax (by the worst seed):")
    print(best.sort_values(["scene", "amax"]).to_string(index=False, float_format=lambda v: f"{v:.4f}"))


if __name__ == "__main__":
    main()
