"""The cost of certified safety: grid mode against ``safety: certified`` (docs/certified.md).

``python -m framework.experiment.paper_extras.certified_table [--out results/paper]`` writes
``certified.csv`` and ``certified.md``: per scene, L and mode, the allowed fraction, the
bound, the best gap of a few planners (with ``discrete_local``), how many of their
segment-safe results the certified verdict proves continuously safe, and the build seconds
(the grid-mode build and the certification pass timed in one run).
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np
import pandas as pd

from framework.experiment.summary import markdown_table

SCENES = ("default", "narrow")
LS = (64, 128, 256)
SEEDERS = ("wave", "decomposition", "genetic:population=20:generations=20")
N = 3


def _plan_rows(prob, seed: int) -> list[dict]:
    from framework.planning.pipeline import plan

    rows = []
    for s in SEEDERS:
        res = plan(prob, s, ["discrete_local"], N, np.random.default_rng(seed))
        rows += [r for r in res.rows if r.get("status") == "ok"]
    return rows


def scene_rows(scene_path: Path, L: int, seed: int = 0) -> list[dict]:
    """Both modes of one scene at one L."""
    from framework.experiment.bench.certified import measure
    from framework.problem import load_problem

    out = []
    for mode in ("grid", "certified"):
        prob = load_problem(scene_path, L=L, overrides={"safety": mode})
        row = {"scene": prob.name, "L": L, "safety": mode, "allowed_fraction": float(prob.free.mean()),
               "bound": prob.lower_bound, "bound_steps": prob.bound_steps}
        if prob.reachable:
            rows = _plan_rows(prob, seed)
            gaps = [r["gap"] for r in rows if r.get("segment_safe")]
            row.update(best_gap=min(gaps) if gaps else math.nan, planned=len(gaps),
                       certified_safe=sum(bool(r.get("certified_safe")) for r in rows if r.get("segment_safe")))
        out.append(row)
    t = measure(prob.mechanism, prob.grid, prob.workpiece, prob.clearance, repeats=1)
    out[0]["build_seconds"] = t["grid_s"]
    out[1]["build_seconds"] = t["certified_s"]
    out[1]["cost_x"] = t["ratio"]
    g, c = out
    c["bound_change_%"] = 100 * (c["bound"] / g["bound"] - 1) if g["bound"] else math.nan
    return out


def sampled_row(scene_path: Path, L: int) -> dict:
    """The sampled voxel test (9 points per axis; not rigorous, an upper limit on any exact
    test) for comparison: allowed fraction, bound, and whether the certified B is inside it."""
    from framework.problem import load_problem
    from framework.space.certified.reference import sampled_voxel_free
    from framework.space.wavefront import distance_field

    g = load_problem(scene_path, L=L)
    c = load_problem(scene_path, L=L, overrides={"safety": "certified"})
    s = sampled_voxel_free(g.mechanism, g.grid, g.workpiece, g.clearance, g.free, n=9)
    d = int(distance_field(s, g.goal)[g.start])
    return {"scene": g.name, "L": L, "safety": "sampled 9/axis (reference)", "allowed_fraction": float(s.mean()),
            "bound": d * g.grid.h if d >= 0 else math.nan, "bound_steps": d if d >= 0 else None,
            "certified_vs_sampled_%": 100 * c.free.sum() / s.sum(),
            "certified_subset": bool(not (c.free & ~s).any()),
            "certified_extra_steps": (c.bound_steps - d) if c.bound_steps is not None and d >= 0 else None}


def build_table(scenes_dir: Path, seed: int = 0, Ls=LS, scenes=SCENES, sampled_L=()) -> pd.DataFrame:
    rows = []
    for name in scenes:
        for L in Ls:
            rows += scene_rows(scenes_dir / f"{name}.yaml", L, seed)
        for L in sampled_L:
            rows.append(sampled_row(scenes_dir / f"{name}.yaml", L))
    return pd.DataFrame(rows)


def write(df: pd.DataFrame, folder: Path) -> None:
    folder.mkdir(parents=True, exist_ok=True)
    for c in ("bound_steps", "planned", "certified_safe", "certified_extra_steps"):
        if c in df:
            df[c] = df[c].astype("Int64")
    df.to_csv(folder / "certified.csv", index=False)
    cols = ["scene", "L", "safety", "allowed_fraction", "bound", "bound_steps", "bound_change_%", "best_gap",
            "planned", "certified_safe", "build_seconds", "cost_x"]
    ref = ["scene", "L", "safety", "allowed_fraction", "bound", "bound_steps", "certified_vs_sampled_%",
           "certified_subset", "certified_extra_steps"]
    main_df = df[~df["safety"].str.startswith("sampled")] if "safety" in df else df
    ref_df = df[df["safety"].str.startswith("sampled")] if "safety" in df else df.iloc[:0]
    text = [
        "# Certified continuous safety: what it costs",
        "",
        "Written by `python -m framework.experiment.paper_extras.certified_table` (docs/certified.md). Per scene, L "
        "and mode: the allowed fraction of B, the bound (Chebyshev length, and its change against grid "
        f"mode), the best gap of {', '.join(f'`{s}`' for s in SEEDERS)} ({N} trajectories each, then "
        "`discrete_local`), how many of those segment-safe results the certified verdict proves "
        "continuously safe (`certified_safe`), and the build seconds: grid mode, and grid mode plus "
        "the voxel certification, timed in one run (`cost_x` = their ratio; the machine is shared, so "
        "the seconds are noisy, the ratio less so).",
        "",
        markdown_table(main_df[[c for c in cols if c in main_df]]),
        "",
    ]
    if len(ref_df):
        text += [
            "Against a sampled voxel test (9 points per axis per voxel, through the numpy FK; not "
            "rigorous, so an upper limit on what any exact test keeps): the certified allowed cells "
            "as a percentage of the sampled test's, whether they are a subset of them, and the "
            "certified bound's extra grid steps over the sampled test's bound.",
            "",
            markdown_table(ref_df[[c for c in ref if c in ref_df]]),
            "",
        ]
    (folder / "certified.md").write_text("\n".join(text).replace("<NA>", "-"))


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m framework.experiment.paper_extras.certified_table")
    p.add_argument("--out", default="results/paper")
    p.add_argument("--scenes", default="experiments/scenes")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--L", type=int, nargs="*", default=list(LS))
    p.add_argument("--sampled-L", type=int, nargs="*", default=[64],
                   help="grids to compare against the sampled voxel test (slow: minutes at L = 64)")
    a = p.parse_args(argv)
    df = build_table(Path(a.scenes), a.seed, tuple(a.L), sampled_L=tuple(a.sampled_L))
    write(df, Path(a.out))
    print((Path(a.out) / "certified.md").read_text())
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
