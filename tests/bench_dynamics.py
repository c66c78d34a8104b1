"""Benchmark of the duration refiners: ``python tests/bench_dynamics.py [--L 128] [--seeds 0 1 2]``.

For each scene, limits (``amax``, ``jmax``) and seed: a seeder's paths, then refiners, through
the pipeline every sweep and ``tripod plan`` use (``framework.plan``), so the rows carry the
exact requested ends and the bound of those ends (``duration_bound``). A pipeline is a seeder
(``wave``: one random descent; ``turn_wavefront``: the fastest grid path when the drives rest
at corners; ``clear``: the wall-avoiding paths, one per wall weight) and its refiners: ``turn``,
``turn+blend``, ``dl+blend`` (after wave), ``clear+fir``, ``clear+fir+casadi_time``,
``wave+fir``, ``wave+gcs_corridor``; the fastest path of a seeder's is kept. Reported per row:
``gap_dynamic = duration / duration_bound - 1`` (the row's bound, with the end-set term of
docs/dynamics.md Theorem 3) and ``gap_basic`` against the basic exact-ends bound without it
(``bound_basic``), the seeder's seconds (``seconds_seeding``, all
its paths) apart from the refiners' on the kept path (``seconds_refine``; ``seconds_refine_all``
over every path), whether the output is segment-safe, its smallest clearance and
``aspect * J`` along dense samples and whether it is certified. B and the wavefront are built
before any clock starts, and each pipeline runs once untimed first (imports, compilation). Then the best pipeline per scene and limits. Not collected by pytest.

Scenes are the named ones (``default``, ``narrow``, ``two_rod``) or scene files: a file keeps
its own L, safety mode and limits unless ``--L``, ``--safety``, ``--amax`` or ``--jmax`` is
given (the named scenes: L 128, grid mode, amax 0.1, 0.5 and 2.0, no jerk limit).
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np
import pandas as pd

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from framework.planning.pipeline import plan  # noqa: E402
from framework.problem import load_problem  # noqa: E402
from framework.problem.bounds import exact_ends_duration_bound  # noqa: E402
from framework.problem.endpoints import requested_lengths  # noqa: E402

SCENES = {"default": "default.yaml", "narrow": "narrow.yaml", "two_rod": "two_rod.yaml"}
#: name -> (seeder, trajectories asked, refiners); the fastest result of a seeder's paths is kept
PIPELINES = {
    "turn": ("turn_wavefront", 1, []),
    "turn+blend": ("turn_wavefront", 1, ["blend"]),
    "dl+blend": ("wave", 1, ["discrete_local", "blend"]),
    "clear+fir": ("clear", 3, ["fir"]),
    "clear+fir+casadi_time": ("clear", 3, ["fir", "casadi_time"]),
    "wave+fir": ("wave", 1, ["fir"]),
    "wave+gcs_corridor": ("wave", 1, ["gcs_corridor"]),
}
DEFAULT_PIPELINES = ["turn", "turn+blend", "dl+blend", "clear+fir", "clear+fir+casadi_time", "wave+fir"]


def run(problem, pipeline: tuple[str, int, list[str]], seed: int) -> dict:
    """The pipeline's rows for one seed; the kept row is the ok one of least duration."""
    seeder, n, refiners = pipeline
    res = plan(problem, seeder, [list(refiners)], n, seed, continuous=True)
    rows = [r for r in res.rows if np.isfinite(r.get("duration_dynamic", math.nan))]
    if not rows:
        return {"gap_dynamic": math.nan, "gap_basic": math.nan, "status": "; ".join(r["status"] for r in res.rows),
                "seconds_seeding": res.seconds["seeding"], "seconds_refine": math.nan}
    ok = [r for r in rows if r["status"] == "ok"] or rows
    r = min(ok, key=lambda r: r["duration_dynamic"])
    rs, rg = requested_lengths(problem)
    basic = exact_ends_duration_bound(problem.bound_steps, problem.grid.h, rs, problem.start_lengths, rg,
                                      problem.goal_lengths, problem.limits)
    return {"gap_dynamic": r["gap_dynamic"], "duration": r["duration_dynamic"], "bound": r["duration_bound"],
            "bound_basic": basic, "gap_basic": r["duration_dynamic"] / basic - 1,
            "seconds_seeding": res.seconds["seeding"], "seconds_refine": r["seconds_refine"],
            "seconds_refine_all": res.seconds["refining"], "segment_safe": r["segment_safe"],
            "certified_safe": r.get("certified_safe"), "min_clearance": r["min_clearance"],
            "min_jacobian": r["min_jacobian"], "status": r["status"], "refine_status": r.get("refine_status", "")}


def scene_problems(scene: str, args) -> list[tuple[str, object]]:
    """``(label, problem)`` per limits of a named scene or a scene file."""
    named = scene in SCENES
    path = ROOT / "experiments" / "scenes" / SCENES[scene] if named else Path(scene)
    if not path.is_file():
        raise SystemExit(f"bench_dynamics: scene '{scene}' is neither {', '.join(SCENES)} nor a file")
    over: dict = {}
    if args.safety or named:
        over["safety"] = args.safety or "grid"
    L = args.L or (128 if named else None)
    amaxes = args.amax or ([0.1, 0.5, 2.0] if named else [None])
    out = []
    for amax in amaxes:
        for jmax in args.jmax or [None]:
            o = dict(over)
            if amax is not None:
                o["drives.amax"] = amax
            if jmax is not None:
                o["drives.jmax"] = jmax
            p = load_problem(path, L=L, overrides=o) if L else load_problem(path, overrides=o)
            p.dist  # noqa: B018 - the wavefront is built before any clock starts
            out.append((Path(scene).stem if not named else scene, p))
    return out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--L", type=int, default=None, help="resolution (named scenes: 128; files: their own)")
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    ap.add_argument("--amax", type=float, nargs="+", default=None,
                    help="acceleration limits (named scenes: 0.1 0.5 2.0; files: their own)")
    ap.add_argument("--jmax", type=float, nargs="+", default=None, help="jerk limits (default: none)")
    ap.add_argument("--scenes", nargs="+", default=list(SCENES), help="named scenes or scene files")
    ap.add_argument("--pipelines", nargs="+", default=DEFAULT_PIPELINES, choices=list(PIPELINES))
    ap.add_argument("--safety", choices=["grid", "certified"], default=None,
                    help="B's safety mode (named scenes: grid; files: their own)")
    ap.add_argument("--out", type=Path, default=None, help="also write the rows as CSV")
    args = ap.parse_args()
    rows, warm = [], set()
    for scene in args.scenes:
        for label, p in scene_problems(scene, args):
            lim = p.limits
            for seed in args.seeds:
                for name in args.pipelines:
                    if name not in warm:  # imports (pydrake, casadi) and first compilations: no row counts them
                        run(p, PIPELINES[name], seed)
                        warm.add(name)
                    r = run(p, PIPELINES[name], seed)
                    rows.append({"scene": label, "L": p.grid.L, "amax": lim.amax, "jmax": lim.jmax,
                                 "seed": seed, "pipeline": name, **r})
                    print(f"{label:12s} L={p.grid.L} a={lim.amax} j={lim.jmax} seed={seed} {name:22s} "
                          f"gap={r['gap_dynamic']:+.4%} seed={r['seconds_seeding']:.2f}s "
                          f"refine={r['seconds_refine']:.2f}s safe={r.get('segment_safe')} "
                          f"clr={r.get('min_clearance', math.nan):.4f} {r['status']}", flush=True)
    df = pd.DataFrame(rows)
    if args.out:
        df.to_csv(args.out, index=False)
    keys = ["scene", "L", "amax", "jmax", "pipeline"]
    g = df.groupby(keys, dropna=False).agg(
        gap_mean=("gap_dynamic", "mean"), gap_max=("gap_dynamic", "max"), gap_basic_max=("gap_basic", "max"),
        seeding_max=("seconds_seeding", "max"), refine_max=("seconds_refine", "max"),
        safe=("segment_safe", lambda s: bool(s.fillna(False).all())))
    print(g.to_string(float_format=lambda v: f"{v:.4f}"))
    best = g.reset_index().sort_values("gap_max").groupby(keys[:-1], dropna=False).head(1)
    print("\nbest pipeline per scene and limits (by the worst seed):")
    print(best.sort_values(keys[:-1]).to_string(index=False, float_format=lambda v: f"{v:.4f}"))


if __name__ == "__main__":
    main()
