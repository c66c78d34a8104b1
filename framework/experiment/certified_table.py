"""The cost of certified safety: grid mode against ``safety: certified`` (docs/certified.md).

``python -m framework.experiment.certified_table [--out results/paper]`` writes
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
    from framework.pipeline import plan

    rows = []
    for s in SEEDERS:
        res = plan(prob, s, ["discrete_local"], N, np.random.default_rng(seed))
        rows += [r for r in res.rows if r.get("status") == "ok"]
    return rows


def scene_rows(scene_path: Path, L: int, seed: int = 0) -> list[dict]:
    """Both modes of one scene at one L."""
    from framework.certified.bench import measure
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


def build_table(scenes_dir: Path, seed: int = 0, Ls=LS, scenes=SCENES) -> pd.DataFrame:
    rows = []
    for name in scenes:
        for L in Ls:
            rows += scene_rows(scenes_dir / f"{name}.yaml", L, seed)
    return pd.DataFrame(rows)


def write(df: pd.DataFrame, folder: Path) -> None:
    folder.mkdir(parents=True, exist_ok=True)
    for c in ("bound_steps", "planned", "certified_safe"):
        if c in df:
            df[c] = df[c].astype("Int64")
    df.to_csv(folder / "certified.csv", index=False)
    cols = ["scene", "L", "safety", "allowed_fraction", "bound", "bound_change_%", "best_gap",
            "planned", "certified_safe", "build_seconds", "cost_x"]
    text = [
        "# Certified continuous safety: what it costs",
        "",
        "Written by `python -m framework.experiment.certified_table` (docs/certified.md). Per scene, L "
        "and mode: the allowed fraction of B, the bound (Chebyshev length, and its change against grid "
        f"mode), the best gap of {', '.join(f'`{s}`' for s in SEEDERS)} ({N} trajectories each, then "
        "`discrete_local`), how many of those segment-safe results the certified verdict proves "
        "continuously safe (`certified_safe`), and the build seconds: grid mode, and grid mode plus "
        "the voxel certification, timed in one run (`cost_x` = their ratio; the machine is shared, so "
        "the seconds are noisy, the ratio less so).",
        "",
        markdown_table(df[[c for c in cols if c in df]]),
        "",
    ]
    (folder / "certified.md").write_text("\n".join(text))


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m framework.experiment.certified_table")
    p.add_argument("--out", default="results/paper")
    p.add_argument("--scenes", default="experiments/scenes")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--L", type=int, nargs="*", default=list(LS))
    a = p.parse_args(argv)
    df = build_table(Path(a.scenes), a.seed, tuple(a.L))
    write(df, Path(a.out))
    print((Path(a.out) / "certified.md").read_text())
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
