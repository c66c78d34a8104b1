"""The peers report: our pipelines against OMPL's optimal planners, from one sweep.

``python experiments/peers_report.py results/peers`` (or ``python -m framework.report.figures.peers``)
reads ``results.parquet`` of ``experiments/peers.yaml`` and writes, beside it:

- ``peers.md``: the per-method table (per scene), the ratio table, how they were computed;
- ``peers_methods.csv``, ``peers_ratio.csv``, ``peers_runs.csv``: the same numbers;
- ``figures/peers_gap_vs_time.png``: objective gap against wall time, every method;
- ``figures/peers_cost_progress.png``: the peers' best cost over time (``cost_progress``).

Units of the comparison.

- A **run** is one seeder call and the pipeline applied to each trajectory it returned (one
  job of the sweep, one pipeline). Its result is its best safe trajectory (lowest objective);
  its **wall time** is what producing all of it took: the seeder's seconds (for a peer, its
  planning budget plus process start-up and setup), the refining seconds of every trajectory
  of the run, and for our seeders also the wavefront (every one of them uses the distance
  field; the peers do not need it). Building B is common to all methods and left out.
- **Objective gap** = F / F_bound - 1 with F_bound = d h + alpha ||L_K - L_0|| (a certified
  bound for grid trajectories; an off-grid path, a peer's or the continuous relaxation's, may
  come out slightly below it). **Chebyshev gap** = S_inf / (d h) - 1.
- **Safety**: a trajectory counts only if it is segment-safe and joins C0 and CK (status
  ``ok``). Unsafe trajectories are counted in the table (``unsafe``), never scored; a run
  with no safe trajectory is a failed run.
- **Ratio** (per scene): g = the median over seeds of RRT*'s objective gap after 30 s
  (``ompl_rrtstar_30s``, raw path). Among our methods (seeders wave, prm, genetic, swarm,
  decomposition, any pipeline) whose median gap over seeds is <= g and that never failed,
  the one with the smallest median wall time t; ratio = 30 s / t (RRT*'s budget, not counting
  its start-up, which only favours RRT*).
"""

from __future__ import annotations

import json
import math
import re
import sys
from pathlib import Path

import numpy as np
import pandas as pd

from framework.report.figures.peers_markdown import methods_markdown, ratio_markdown

#: our seeders; every other seeder of the table is a peer
OURS = ("wave", "prm", "genetic", "swarm", "decomposition")
#: the reference of the ratio: RRT* with a 30 s budget, its raw path
REFERENCE = ("ompl_rrtstar", 30.0, "none")

_PEER_NAMES = {"ompl_rrtstar": "RRT*", "ompl_bitstar": "BIT*", "ompl_prmstar": "PRM*", "ompl_aorrtc": "AORRTC",
               "gcs": "GCS"}


# --- runs -------------------------------------------------------------------------------------


def _budget(row: pd.Series) -> float:
    try:
        params = json.loads(row.get("seeder_params") or "{}")
    except (TypeError, ValueError):
        params = {}
    if "time_limit" in params:
        return float(params["time_limit"])
    m = re.search(r"_(\d+(?:\.\d+)?)s$", str(row["seeder"]))
    return float(m.group(1)) if m else math.nan


def _num(df: pd.DataFrame, col: str) -> pd.Series:
    return pd.to_numeric(df[col], errors="coerce") if col in df else pd.Series(np.nan, index=df.index)


def runs_table(df: pd.DataFrame) -> pd.DataFrame:
    """One row per run (scene, seeder label, pipeline, seed): best safe result and wall time."""
    df = df.copy()
    df["seeder_name"] = df["seeder_name"] if "seeder_name" in df else df["seeder"]
    df["ours"] = df["seeder_name"].isin(OURS)
    df["budget"] = [_budget(r) if not o else math.nan for (_, r), o in zip(df.iterrows(), df["ours"], strict=True)]
    df["objective_gap"] = _num(df, "objective") / _num(df, "objective_bound") - 1.0
    df["ok"] = df["status"] == "ok"
    refine = _num(df, "seconds_refine").fillna(0.0)
    df["_refine"] = refine
    keys = ["scene", "seeder", "pipeline", "seed"]
    out = []
    for k, g in df.groupby(keys, sort=False, dropna=False):
        ok = g[g["ok"] & g["objective_gap"].notna()]
        best = ok.loc[ok["objective_gap"].idxmin()] if len(ok) else None
        first = g.iloc[0]
        seeding = float(_num(g, "seconds_seeding").iloc[0]) if "seconds_seeding" in g else math.nan
        wave = float(_num(g, "seconds_wavefront").iloc[0]) if "seconds_wavefront" in g else math.nan
        ours = bool(first["ours"])
        wall = seeding + float(g["_refine"].sum()) + (wave if ours and math.isfinite(wave) else 0.0)
        out.append({
            **dict(zip(keys, k, strict=True)),
            "seeder_name": first["seeder_name"], "ours": ours, "budget": first["budget"],
            "trajectories": int(len(g)), "safe": int(g["ok"].sum()),
            "unsafe": int((g["status"] == "unsafe").sum()),
            "not_ok": int((~g["ok"]).sum()),
            "objective_gap": float(best["objective_gap"]) if best is not None else math.nan,
            "chebyshev_gap": float(best["gap"]) if best is not None else math.nan,
            "objective": float(best["objective"]) if best is not None else math.nan,
            "wall_seconds": wall if math.isfinite(wall) else math.nan,
            "failed": best is None,
        })
    return pd.DataFrame(out)


def _method_label(seeder: str, pipeline: str) -> str:
    return seeder if pipeline == "none" else f"{seeder} + {pipeline.replace('+', ' + ')}"


def methods_table(runs: pd.DataFrame) -> pd.DataFrame:
    """Per scene and method (seeder label x pipeline): medians over the runs (seeds)."""
    rows = []
    for (scene, seeder, pipeline), g in runs.groupby(["scene", "seeder", "pipeline"], sort=False):
        good = g[~g["failed"]]
        rows.append({
            "scene": scene, "method": _method_label(seeder, pipeline), "seeder": seeder,
            "pipeline": pipeline, "kind": "ours" if bool(g["ours"].iloc[0]) else "peer",
            "budget_s": g["budget"].iloc[0],
            "runs": int(len(g)), "failed_runs": int(g["failed"].sum()),
            "trajectories": int(g["trajectories"].sum()), "unsafe": int(g["unsafe"].sum()),
            "not_ok": int(g["not_ok"].sum()),
            "objective_gap_median": float(good["objective_gap"].median()) if len(good) else math.nan,
            "objective_gap_max": float(good["objective_gap"].max()) if len(good) else math.nan,
            "chebyshev_gap_median": float(good["chebyshev_gap"].median()) if len(good) else math.nan,
            "wall_seconds_median": float(g["wall_seconds"].median()),
        })
    return pd.DataFrame(rows)


def ratio_table(runs: pd.DataFrame, methods: pd.DataFrame | None = None) -> pd.DataFrame:
    """Per scene: RRT*'s 30 s gap, our fastest method that matches it, and 30 s / its time."""
    methods = methods_table(runs) if methods is None else methods
    name, budget, pipe = REFERENCE
    rows = []
    for scene in dict.fromkeys(runs["scene"]):
        r = runs[(runs["scene"] == scene) & (runs["seeder_name"] == name) & (runs["budget"] == budget)
                 & (runs["pipeline"] == pipe)]
        good = r[~r["failed"]]
        row = {"scene": scene, "rrtstar_runs": int(len(r)), "rrtstar_failed_runs": int(r["failed"].sum()),
               "rrtstar_budget_s": budget,
               "rrtstar_wall_seconds_median": float(r["wall_seconds"].median()) if len(r) else math.nan,
               "rrtstar_objective_gap": float(good["objective_gap"].median()) if len(good) else math.nan,
               "method": "", "objective_gap": math.nan, "wall_seconds": math.nan, "ratio": math.nan}
        target = row["rrtstar_objective_gap"]
        if math.isfinite(target):
            m = methods[(methods["scene"] == scene) & (methods["kind"] == "ours") & (methods["failed_runs"] == 0)
                        & (methods["objective_gap_median"] <= target)]
            if len(m):
                best = m.loc[m["wall_seconds_median"].idxmin()]
                row.update(method=best["method"], objective_gap=float(best["objective_gap_median"]),
                           wall_seconds=float(best["wall_seconds_median"]))
                row["ratio"] = budget / row["wall_seconds"] if row["wall_seconds"] > 0 else math.inf
        rows.append(row)
    return pd.DataFrame(rows)


# --- progress curves --------------------------------------------------------------------------


def progress_table(df: pd.DataFrame) -> pd.DataFrame:
    """The peers' best objective over time: one row per sample (scene, seeder, seed, seconds, gap)."""
    if "cost_progress" not in df:
        return pd.DataFrame(columns=["scene", "seeder", "planner", "budget", "seed", "seconds", "objective", "objective_gap"])
    d = df[(df["pipeline"] == "none") & df["cost_progress"].fillna("").astype(str).str.len().gt(0)]
    rows = []
    for _, r in d.iterrows():
        try:
            samples = json.loads(r["cost_progress"])
        except ValueError:
            continue
        bound = float(r["objective_bound"])
        name = r.get("seeder_name", r["seeder"])
        for t, c in samples:
            rows.append({"scene": r["scene"], "seeder": r["seeder"], "planner": _PEER_NAMES.get(name, name),
                         "budget": _budget(r), "seed": r["seed"], "seconds": float(t), "objective": float(c),
                         "objective_gap": float(c) / bound - 1.0})
    return pd.DataFrame(rows)




def key_rows(methods: pd.DataFrame, ratio: pd.DataFrame) -> pd.DataFrame:
    """A short table: per scene, the peers' raw rows at each budget and our method of the ratio
    plus wave + discrete_local (what the README shows)."""
    keep = []
    for scene, g in methods.groupby("scene", sort=False):
        ours = set(ratio.loc[ratio["scene"] == scene, "method"]) | {"wave + discrete_local"}
        keep.append(g[(g["method"].isin(ours) & (g["kind"] == "ours")) | ((g["kind"] == "peer") & (g["pipeline"] == "none"))])
    return pd.concat(keep, ignore_index=True) if keep else methods.iloc[:0]


def gap_time_figure(runs: pd.DataFrame, path: Path) -> Path | None:
    """Objective gap (symlog %) against wall time (log), one panel per scene, every method."""
    import matplotlib.pyplot as plt
    import seaborn as sns
    from matplotlib.ticker import NullFormatter

    import framework.report.figures  # noqa: F401  (the Agg backend)

    ok = runs[~runs["failed"]].copy()
    if ok.empty:
        return None
    ok["family"] = [_PEER_NAMES.get(n, n) for n in ok["seeder_name"]]
    ok["objective gap (%)"] = 100 * ok["objective_gap"]
    ok["wall time (s)"] = ok["wall_seconds"].clip(lower=1e-4)
    scenes = list(dict.fromkeys(runs["scene"]))
    fam_order = [f for f in list(OURS) + list(_PEER_NAMES.values()) if f in set(ok["family"])]
    pipes = list(dict.fromkeys(runs["pipeline"]))
    palette = dict(zip(fam_order, sns.color_palette("tab10", len(fam_order)), strict=True))
    fig, axes = plt.subplots(1, len(scenes), figsize=(6.4 * len(scenes), 5.2), squeeze=False, sharey=True)
    for ax, sc in zip(axes[0], scenes, strict=True):
        d = ok[ok["scene"] == sc]
        sns.scatterplot(data=d, x="wall time (s)", y="objective gap (%)", hue="family", style="pipeline",
                        hue_order=fam_order, style_order=pipes, palette=palette, ax=ax, s=36, alpha=0.75,
                        legend=ax is axes[0][0])
        # the peers' raw medians joined across budgets
        peers = d[(~d["ours"]) & (d["pipeline"] == "none")]
        if len(peers):
            med = peers.groupby(["family", "budget"], as_index=False)[["wall time (s)", "objective gap (%)"]].median()
            for fam, m in med.groupby("family"):
                m = m.sort_values("budget")
                ax.plot(m["wall time (s)"], m["objective gap (%)"], color=palette[fam], lw=1.2, alpha=0.8)
        ax.set_xscale("log")
        ax.xaxis.set_minor_formatter(NullFormatter())
        ax.set_yscale("symlog", linthresh=0.1)
        ax.axhline(0, color="0.3", lw=0.8, ls="--")
        fails = runs[(runs["scene"] == sc) & runs["failed"]]
        note = f"{len(fails)} runs without a safe result not shown" if len(fails) else "every run shown"
        ax.set_title(f"{sc}  ({note})", fontsize=10)
        ax.set_xlabel("wall time of the run (s, log): seeding + refining (+ wavefront for ours)")
    axes[0][0].set_ylabel("objective gap to the bound (%, symlog)")
    leg = axes[0][0].get_legend()
    if leg is not None:  # one legend for all panels, right of the last one
        handles, labels = axes[0][0].get_legend_handles_labels()
        leg.remove()
        fig.legend(handles, labels, loc="center left", bbox_to_anchor=(1.0, 0.5), fontsize=8, frameon=False)
    fig.suptitle("Best safe trajectory of each run: our pipelines and OMPL's planners (lines: peers' medians over 1, 5, 30 s)",
                 fontsize=11)
    fig.tight_layout()
    fig.savefig(path, dpi=110, bbox_inches="tight")
    plt.close(fig)
    return path


def progress_figure(progress: pd.DataFrame, methods: pd.DataFrame, path: Path) -> Path | None:
    """The peers' best objective gap over time (30 s runs), with our methods' medians as points."""
    import matplotlib.pyplot as plt
    import seaborn as sns
    from matplotlib.ticker import NullFormatter

    import framework.report.figures  # noqa: F401

    if progress.empty:
        return None
    top = progress["budget"].max()
    prog = progress[progress["budget"] == top]
    scenes = list(dict.fromkeys(methods["scene"])) or list(dict.fromkeys(prog["scene"]))
    planners = [p for p in _PEER_NAMES.values() if p in set(prog["planner"])]
    palette = dict(zip(planners, sns.color_palette("tab10", 10)[5:5 + len(planners)], strict=True))
    fig, axes = plt.subplots(1, len(scenes), figsize=(6.4 * len(scenes), 4.8), squeeze=False, sharey=True)
    for ax, sc in zip(axes[0], scenes, strict=True):
        d = prog[prog["scene"] == sc]
        for (planner, seed), g in d.groupby(["planner", "seed"], sort=False):
            g = g.sort_values("seconds")
            t = np.append(g["seconds"].to_numpy(), top)
            y = 100 * np.append(g["objective_gap"].to_numpy(), g["objective_gap"].iloc[-1])
            ax.step(t, y, where="post", color=palette[planner], lw=1.1, alpha=0.8,
                    label=planner if seed == d[d["planner"] == planner]["seed"].iloc[0] else None)
        ours = methods[(methods["scene"] == sc) & (methods["kind"] == "ours") & (methods["failed_runs"] == 0)]
        ax.scatter(ours["wall_seconds_median"].clip(lower=1e-4), 100 * ours["objective_gap_median"], s=14,
                   color="0.35", marker="o", label="ours (median per method)", zorder=3)
        if len(ours):
            best = ours.loc[ours["wall_seconds_median"].idxmin()]
            ax.annotate(best["method"], (max(best["wall_seconds_median"], 1e-4), 100 * best["objective_gap_median"]),
                        fontsize=7, xytext=(4, 6), textcoords="offset points")
        ax.set_xscale("log")
        ax.set_yscale("symlog", linthresh=0.1)
        ax.axhline(0, color="0.3", lw=0.8, ls="--")
        ax.set_title(f"{sc}: best cost over time ({top:g} s runs, {d['seed'].nunique()} seeds)", fontsize=10)
        ax.set_xlabel("seconds (peers: since solve() started; ours: wall time of the run)")
        ax.xaxis.set_minor_formatter(NullFormatter())
    axes[0][0].set_ylabel("objective gap to the bound (%, symlog)")
    handles, labels = axes[0][0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="center left", bbox_to_anchor=(1.0, 0.5), fontsize=8, frameon=False)
    fig.tight_layout()
    fig.savefig(path, dpi=110, bbox_inches="tight")
    plt.close(fig)
    return path


INTRO = """# Our pipelines against OMPL's optimal planners

Sweep `experiments/peers.yaml` ({rows} rows, {runs} runs), measured in one run on one machine
({workers} worker processes in parallel). Every method plans on the same grid B, is scored by the
same objective F = S_inf + alpha S_2, safety check and certified bound. Regenerate this page
with `python experiments/peers_report.py results/peers`.

- **run**: one seeder call (ours: n = 5 trajectories; a peer: one planner run in a fresh process,
  n = 1) and the pipeline applied to what it returned; its result is its best safe trajectory.
- **wall s**: the run's seeding seconds + refining seconds of all its trajectories, plus the
  wavefront for our seeders (they use the distance field; peers do not). A peer's seconds
  include process start-up and setup on top of its budget (the `_1s`, `_5s`, `_30s` suffix).
  Building B is common to all methods and not counted.
- **objective gap** = F / (d h + alpha ||L_K - L_0||) - 1, **Chebyshev gap** = S_inf / (d h) - 1
  (d: wavefront steps). Off-grid paths (the peers' raw paths, the CasADi relaxation) can come out
  slightly below the grid bound.
- **unsafe**: trajectories that are not segment-safe (or do not join C0 and CK); they are
  counted here and never scored. A run with no safe trajectory is a failed run.
- Peers are refined by our pipelines too (`ompl_rrtstar_30s + discrete_local`, ...): their
  `none` rows are OMPL as it comes.
"""

RATIO_TEXT = """## The ratio: time for our best pipeline to reach RRT*'s 30-s gap

Per scene: RRT*'s objective gap after 30 s (median over its seeds, raw path), then, among our
methods (any of our seeders x pipelines) that never failed and whose median gap is at most
that, the one with the smallest median wall time; ratio = 30 s / that time (RRT*'s budget
alone: its start-up is not counted, which favours RRT*). Goal: >= 100x.

"""


def write_report(folder: str | Path) -> list[Path]:
    """Build the tables and figures of ``folder/results.parquet``; return the files written."""
    folder = Path(folder)
    df = pd.read_parquet(folder / "results.parquet")
    runs = runs_table(df)
    methods = methods_table(runs)
    ratio = ratio_table(runs, methods)
    progress = progress_table(df)
    figs = folder / "figures"
    figs.mkdir(parents=True, exist_ok=True)
    files = []
    for name, table in (("peers_runs.csv", runs), ("peers_methods.csv", methods), ("peers_ratio.csv", ratio)):
        table.to_csv(folder / name, index=False, float_format="%.6g")
        files.append(folder / name)
    made = [gap_time_figure(runs, figs / "peers_gap_vs_time.png"),
            progress_figure(progress, methods, figs / "peers_cost_progress.png")]
    files += [p for p in made if p is not None]
    workers = "?"
    meta = folder / "sweep.json"
    if meta.exists():
        workers = json.loads(meta.read_text()).get("executor", {}).get("workers", "?")
    unsafe_peer = int(methods.loc[methods["kind"] == "peer", "unsafe"].sum())
    unsafe_ours = int(methods.loc[methods["kind"] == "ours", "unsafe"].sum())
    kinds = np.where(df["seeder_name" if "seeder_name" in df else "seeder"].isin(OURS), "ours", "peer")
    counts = df.groupby([kinds, df["status"]]).size().unstack(fill_value=0)
    status_md = "| rows | " + " | ".join(counts.columns) + " |\n|---|" + "---:|" * len(counts.columns) + "\n" + "\n".join(
        f"| {k} | " + " | ".join(str(int(v)) for v in counts.loc[k]) + " |" for k in counts.index) + "\n"
    text = [INTRO.format(rows=len(df), runs=len(runs), workers=workers), RATIO_TEXT + ratio_markdown(ratio),
            "## Key rows\n\nThe peers' raw paths at each budget, wave + discrete_local and the method of the ratio.\n\n"
            + methods_markdown(key_rows(methods, ratio)),
            f"## Safety\n\nUnsafe trajectories: {unsafe_peer} of the peers' rows, {unsafe_ours} of ours "
            "(per method in the table below, column `unsafe / trajectories`). Rows by status (every "
            "pipeline; `refiner_gave_up` on a peer's row: our refiner kept the peer's off-grid path "
            "unchanged, e.g. when its snap to the grid is not segment-safe):\n\n" + status_md,
            "## Figures\n\n![objective gap against wall time](figures/peers_gap_vs_time.png)\n\n"
            "![peers' best cost over time](figures/peers_cost_progress.png)\n",
            "## Every method\n\n" + methods_markdown(methods)]
    (folder / "peers.md").write_text("\n".join(text))
    files.insert(0, folder / "peers.md")
    return files


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    folder = Path(args[0]) if args else Path("results/peers")
    for p in write_report(folder):
        print(f"wrote {p}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
