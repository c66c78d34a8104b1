"""The dynamics report: every method ranked under the paper's measure and under real drives.

``tripod figures RESULTS_DIR`` (and ``tripod run`` of a sweep whose rows carry drive limits,
a ``drives.amax`` column, e.g. ``experiments/dynamics.yaml``) writes, beside
``results.parquet`` (docs/dynamics.md explains the durations and the bound):

- ``dynamics.md``: per scene x L x swept limits (amax, jmax), each method (seeder + pipeline)
  with its ok rows, median and best ``gap`` (the paper's Chebyshev measure), ``gap_dynamic``,
  ``gap_best`` (its median duration over the best duration any method of the group found,
  minus 1), ``duration_dynamic``, the bound ``duration_bound`` and the seconds per trajectory; its rank
  under the paper's objective F = S_inf + alpha S_2 and under the drives (``duration_dynamic``)
  side by side; the best method per group with the best duration found and ``casadi_time``'s
  result (its gaps, and how far below its input it gets); the goals; the unsafe rows;
- ``dynamics_methods.csv``: the per-method table;
- ``figures/dynamics_rank.png``, ``figures/dynamics_gap.png``, ``figures/dynamics_schedule.png``.

A method's rank is that of its median over its ok rows (seeds and trajectories) within the
group, ties sharing the lower rank (``pandas.Series.rank(method="min")``).
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pandas as pd

from framework.report.figures.dynamics_tables import (  # noqa: F401  (the report's tables, re-exported)
    AMAX,
    CLEARANCE_RTOL,
    GOAL_SECONDS,
    GOALS,
    _best,
    _flag,
    _median,
    _method_row,
    _num,
    _scene_stem,
    best_table,
    goal_checks,
    group_keys,
    has_drive_limits,
    job_clearances,
    method_label,
    methods_table,
    prepare,
    sweep_jobs,
    unsafe_counts,
)

# --- figures ----------------------------------------------------------------------------------


def _amax_values(df: pd.DataFrame) -> list:
    return sorted(pd.to_numeric(df[AMAX], errors="coerce").dropna().unique()) if AMAX in df else [math.nan]


def rank_figure(methods: pd.DataFrame, path: Path) -> Path | None:
    """Rank under the paper's objective (x) against rank under the drives (y), every method of
    every scene and L, one panel per amax; above the diagonal: slower on the drives than the
    paper's measure says."""
    import matplotlib.pyplot as plt
    import seaborn as sns

    import framework.report.figures  # noqa: F401  (the Agg backend)

    m = methods.dropna(subset=["rank_paper", "rank_drives"]).copy()
    if m.empty:
        return None
    rng = np.random.default_rng(0)  # a small fixed jitter so tied methods stay visible
    m["rank under the paper's F"] = m["rank_paper"] + rng.uniform(-0.15, 0.15, len(m))
    m["rank under the drives"] = m["rank_drives"] + rng.uniform(-0.15, 0.15, len(m))
    amaxes = _amax_values(m)
    top = float(max(m["rank_paper"].max(), m["rank_drives"].max())) + 0.5
    fig, axes = plt.subplots(1, len(amaxes), figsize=(5.2 * len(amaxes), 4.8), squeeze=False)
    for ax, a in zip(axes[0], amaxes, strict=True):
        d = m[m[AMAX] == a] if AMAX in m else m
        sns.scatterplot(data=d, x="rank under the paper's F", y="rank under the drives", hue="pipeline",
                        style="seeder", hue_order=list(dict.fromkeys(methods["pipeline"])),
                        style_order=list(dict.fromkeys(methods["seeder"])), ax=ax, s=40, alpha=0.8,
                        legend=ax is axes[0][-1])
        ax.plot([0.5, top], [0.5, top], color="0.4", lw=0.8, ls="--")
        ax.set_xlim(0.5, top)
        ax.set_ylim(0.5, top)
        ax.set_title(f"amax = {a:g} m/s$^2$ (1 = best)", fontsize=10)
    leg = axes[0][-1].get_legend()
    if leg is not None:
        leg.set_bbox_to_anchor((1.02, 1.0))
        leg.set_loc("upper left")
    fig.suptitle("Rank of each method within its scene and L: the paper's measure against the real drives",
                 fontsize=11)
    fig.tight_layout()
    fig.savefig(path, dpi=110, bbox_inches="tight")
    plt.close(fig)
    return path


def gap_figure(rows: pd.DataFrame, path: Path) -> Path | None:
    """``gap_dynamic`` (%, symlog) of the ok rows by pipeline and amax, one panel per scene."""
    import matplotlib.pyplot as plt
    import seaborn as sns

    import framework.report.figures  # noqa: F401

    ok = rows[(rows["status"] == "ok") & _num(rows, "gap_dynamic").notna()].copy()
    if ok.empty:
        return None
    ok["gap_dynamic (%)"] = 100 * _num(ok, "gap_dynamic")
    ok["amax"] = [f"{a:g}" for a in _num(ok, AMAX)]
    scenes = list(dict.fromkeys(ok["scene"]))
    order = list(dict.fromkeys(rows["pipeline"]))
    fig, axes = plt.subplots(len(scenes), 1, figsize=(max(7.0, 1.3 * len(order) + 3), 3.4 * len(scenes)),
                             squeeze=False)
    for ax, sc in zip(axes[:, 0], scenes, strict=True):
        d = ok[ok["scene"] == sc]
        hue_order = [f"{a:g}" for a in _amax_values(d)]
        sns.boxplot(data=d, x="pipeline", y="gap_dynamic (%)", hue="amax", order=order, hue_order=hue_order,
                    ax=ax, fliersize=0, linewidth=0.8)
        sns.stripplot(data=d, x="pipeline", y="gap_dynamic (%)", hue="amax", order=order, hue_order=hue_order,
                      ax=ax, dodge=True, size=2.5, palette="dark:k", alpha=0.5, legend=False)
        ax.set_yscale("symlog", linthresh=1.0)
        ax.set_ylim(bottom=0.0)
        for goal in sorted(set(GOALS.values())):
            ax.axhline(100 * goal, color="0.5", lw=0.7, ls=":")
        ax.set_title(f"{sc}: duration on the drives over the certified bound (dotted: goals)", fontsize=10)
        ax.set_xlabel("")
        ax.tick_params(axis="x", rotation=15)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def schedule_choice(rows: pd.DataFrame, best: pd.DataFrame) -> pd.Series | None:
    """The row of the schedule figure: the best method's fastest ok row of the default scene
    at L = 128, amax = 0.1 when there is one, else of the first group."""
    if best.empty:
        return None
    stems = [_scene_stem(rows, s) for s in best["scene"]]
    pick = [(st == "default") and int(b.get("L", -1)) == 128 and math.isclose(float(b.get(AMAX, math.nan)), 0.1)
            for st, (_, b) in zip(stems, best.iterrows(), strict=True)]
    b = best[pick].iloc[0] if any(pick) else best.iloc[0]
    sel = (rows["status"] == "ok") & (rows["method"] == b["best_method"])
    for k in group_keys(rows):
        sel &= rows[k] == b[k]
    cand = rows[sel & _num(rows, "duration_dynamic").notna()]
    return cand.loc[_num(cand, "duration_dynamic").idxmin()] if len(cand) else None


def schedule_figure(folder: Path, row: pd.Series, jobs: dict, path: Path, rate: float = 1000.0) -> Path | None:
    """Speed and acceleration of each drive over time (``schedule_for``) for one row: its
    trajectory file, its problem rebuilt from the sweep. A file holds points, not a refiner's
    own motion (``fir``, ``gcs_corridor``): those points are timed again, and the title says
    so when that differs from the row's duration."""
    from framework.motion.dynamics import schedule_for
    from framework.motion.trajectory import read_csv
    from framework.report.figures.schedule import plot_schedule

    job = jobs.get(row.get("job_id"))
    traj_path = folder / "trajectories" / f"{row['row_id']}.csv"
    if job is None or not traj_path.exists():
        return None
    problem = job.build_problem()
    traj = read_csv(traj_path, problem.m, problem.grid)
    sched = schedule_for(problem, traj, rate)
    T, own = float(sched["t"].iloc[-1]), float(row["duration_dynamic"])
    note = "" if math.isclose(T, own, rel_tol=1e-5) else f" (timed from the file's points; the row's own motion: {own:.3f} s)"
    title = (f"{row['scene']}, amax = {float(row[AMAX]):g} m/s$^2$: {row['method']} (seed {row['seed']})\n"
             f"T = {T:.3f} s, bound {float(row['duration_bound']):.3f} s{note}")
    return plot_schedule(sched, path, problem.limits, title)


# --- markdown ---------------------------------------------------------------------------------


def _pct(v, digits: int = 2) -> str:
    return "-" if v is None or not math.isfinite(float(v)) else f"{100 * float(v):.{digits}f}"


def _f(v, digits: int = 3) -> str:
    return "-" if v is None or not math.isfinite(float(v)) else f"{float(v):.{digits}f}"


def _rank(v) -> str:
    return "-" if v is None or not math.isfinite(float(v)) else str(int(v))


def _group_title(r: pd.Series) -> str:
    parts = [str(r["scene"])]
    if "L" in r and math.isfinite(float(r["L"])):
        parts.append(f"L = {int(r['L'])}")
    for k in (k for k in r.index if "." in k):
        v = r[k]
        if isinstance(v, float) and math.isnan(v):
            continue  # a swept key this group leaves to the scene (no jerk limit)
        parts.append(f"{k.removeprefix('drives.')} = {v:g}" if isinstance(v, (int, float)) else f"{k} = {v}")
    return ", ".join(parts)


def methods_markdown(methods: pd.DataFrame) -> str:
    head = ["| method | ok / rows | rank paper | rank drives | gap % (median, best) | gap_dynamic % "
            "(median, best) | gap_best % | duration_dynamic s (median, best) | bound s | s / trajectory |",
            "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    parts = []
    keys = group_keys(methods)
    for _, g in methods.groupby(keys, sort=False, dropna=False):
        lines = [f"### {_group_title(g.iloc[0])}\n", *head]
        for _, r in g.sort_values(["rank_drives", "rank_paper"], na_position="last").iterrows():
            lines.append(
                f"| {r['method']} | {r['ok_rows']} / {r['rows']} | {_rank(r['rank_paper'])} | "
                f"{_rank(r['rank_drives'])} | {_pct(r['gap_median'])}, {_pct(r['gap_min'])} | "
                f"{_pct(r['gap_dynamic_median'])}, {_pct(r['gap_dynamic_best'])} | {_pct(r['gap_best'])} | "
                f"{_f(r['duration_dynamic_median'])}, {_f(r['duration_dynamic_best'])} | "
                f"{_f(r['duration_bound'])} | {_f(r['seconds_per_trajectory_median'], 4)} |")
        parts.append("\n".join(lines))
    return "\n\n".join(parts) + "\n"


def best_markdown(best: pd.DataFrame) -> str:
    lines = ["| group | fastest on the drives | gap_dynamic % (median, max) | duration s (median) | bound s "
             "| s / trajectory | best under the paper's F | its rank on the drives | its gap_dynamic % "
             "| best found s | casadi_time | its gap_dynamic %, gap_best % | vs its input % |",
             "|---|---|---:|---:|---:|---:|---|---:|---:|---:|---|---:|---:|"]
    for _, b in best.iterrows():
        lines.append(
            f"| {_group_title(b)} | {b['best_method']} | {_pct(b['gap_dynamic_median'])}, "
            f"{_pct(b['gap_dynamic_max'])} | {_f(b['duration_dynamic_median'])} | {_f(b['duration_bound'])} "
            f"| {_f(b['seconds_per_trajectory_median'], 4)} | {b['paper_best_method']} "
            f"| {_rank(b['paper_best_rank_drives'])} | {_pct(b['paper_best_gap_dynamic_median'])} "
            f"| {_f(b['duration_found_best'])} | {b['ocp_method'] or '-'} | {_pct(b['ocp_gap_dynamic_median'])}, "
            f"{_pct(b['ocp_gap_best'])} | {_pct(b['ocp_vs_input'])} |")
    return "\n".join(lines) + "\n"


def goals_markdown(goals: pd.DataFrame) -> str:
    if goals.empty:
        return ("No group of the goals (default and narrow scenes at L = 128, amax 0.1 and 0.5) is in "
                "this sweep.\n")
    lines = []
    for _, g in goals.iterrows():
        ok = g["gap_ok"] and g["seconds_ok"]
        lines.append(
            f"- {'PASS' if ok else 'FAIL'} {g['scene']}, L = {g['L']}, amax = {g[AMAX]:g}: {g['method']}: "
            f"gap_dynamic {_pct(g['gap_dynamic_median'])} % (goal <= {_pct(g['goal_gap'], 0)} %: "
            f"{'met' if g['gap_ok'] else 'missed'}), {_f(g['seconds'], 3)} s per trajectory (goal <= "
            f"{g['goal_seconds']:g} s: {'met' if g['seconds_ok'] else 'missed'})")
    met = int((goals["gap_ok"] & goals["seconds_ok"]).sum())
    return f"**{met} of {len(goals)} goals met.**\n\n" + "\n".join(lines) + "\n"


def safety_markdown(counts: dict[str, int]) -> str:
    text = (f"**Unsafe rows: {counts['unsafe']}** of {counts['rows_with_trajectory']} rows with a trajectory "
            "(goal: 0). A row is unsafe when it is not `segment_safe` (the exact segment test), or its "
            "`min_clearance` (dense FK samples) is below the scene's clearance R, or `certified_safe` is "
            f"false. By test: not segment-safe {counts['not_segment_safe']}, min_clearance < R "
            f"{counts['min_clearance_below_R']}, not certified safe {counts['not_certified_safe']}.")
    if counts["clearance_unknown"]:
        text += (f" The clearance R of {counts['clearance_unknown']} rows is unknown (the sweep file is "
                 "not there), so they were not tested against it.")
    return text + "\n"


INTRO = """# Real drives: the methods ranked under the paper's measure and under the drives

Sweep `{name}` ({rows} rows, {ok} ok). The paper scores a trajectory by F = S_inf + alpha S_2
(its duration is S_inf / vmax, drives that change speed instantly); real drives have an
acceleration limit amax, and their duration `duration_dynamic` is that of the executable
schedule (rest at every corner of a polyline, TOPP-RA along blended curves; docs/dynamics.md).
`duration_bound` is the certified lower bound on any safe rest-to-rest motion between the
row's own ends, the requested start and goal lengths (docs/dynamics.md, section 5), and
`gap_dynamic = duration_dynamic / duration_bound - 1`; `gap` is S_inf over the exact-ends
length bound, minus 1;
`gap_best` is a method's median duration over the best duration any method of the group found,
minus 1. Per group (scene, L, amax, jmax), each method's **rank paper** is that of its median F over its ok
rows, **rank drives** that of its median `duration_dynamic` (1 = best, ties share a rank).
Seconds per trajectory: the seeder's seconds / n plus the refining seconds (building B and the
wavefront not counted). Regenerate with `tripod figures {folder}`.
"""


def _shown(folder: Path) -> str:
    """The results folder as a user types it: relative to the working directory when inside it."""
    try:
        return str(Path(folder).resolve().relative_to(Path.cwd().resolve()))
    except ValueError:
        return str(folder)


def report_markdown(name: str, folder: Path, rows: pd.DataFrame, methods: pd.DataFrame, best: pd.DataFrame,
                    goals: pd.DataFrame, counts: dict[str, int], figures: list[Path]) -> str:
    changed = int((methods["rank_change"].abs() > 0).sum()) if "rank_change" in methods else 0
    text = [INTRO.format(name=name, rows=len(rows), ok=int((rows["status"] == "ok").sum()), folder=_shown(folder)),
            "## Goals\n\n" + goals_markdown(goals),
            "## Safety\n\n" + safety_markdown(counts),
            "## Best method per group\n\nThe fastest method on the drives, beside the method that is best "
            "under the paper's objective and the rank that one gets on the drives.\n\n" + best_markdown(best),
            f"## Every method\n\n{changed} of {len(methods)} methods change rank between the two measures. "
            "Sorted by the rank on the drives.\n\n" + methods_markdown(methods)]
    if figures:
        text.insert(4, "## Figures\n\n" + "\n\n".join(f"![{p.stem}](figures/{p.name})" for p in figures) + "\n")
    return "\n".join(text)


def write_dynamics_report(results_dir: str | Path, figures: bool = True, log=None) -> list[Path]:
    """Write ``dynamics.md``, ``dynamics_methods.csv`` and (with ``figures``) the three
    ``figures/dynamics_*.png`` of a results folder; return the files written."""
    from framework.experiment.results import load_results

    res = load_results(results_dir)
    folder = res.folder
    log = log or (lambda m: print(m, file=sys.stderr))
    jobs = sweep_jobs(folder, log)
    rows = prepare(res.table, job_clearances(jobs))
    methods = methods_table(rows)
    best = best_table(methods)
    goals = goal_checks(best, rows, methods)
    counts = unsafe_counts(rows)
    methods.to_csv(folder / "dynamics_methods.csv", index=False, float_format="%.10g")
    made: list[Path] = []
    if figures:
        figs = folder / "figures"
        figs.mkdir(parents=True, exist_ok=True)
        made = [rank_figure(methods, figs / "dynamics_rank.png"), gap_figure(rows, figs / "dynamics_gap.png")]
        choice = schedule_choice(rows, best)
        try:
            if choice is not None:
                made.append(schedule_figure(folder, choice, jobs, figs / "dynamics_schedule.png"))
        except Exception as e:  # the tables and the other figures still land
            log(f"dynamics report: no schedule figure for {choice['row_id']}: {type(e).__name__}: {e}")
        made = [p for p in made if p is not None]
    (folder / "dynamics.md").write_text(report_markdown(res.name, folder, rows, methods, best, goals, counts, made))
    return [folder / "dynamics.md", folder / "dynamics_methods.csv", *made]


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    for p in write_dynamics_report(Path(args[0]) if args else Path("results/dynamics")):
        print(f"wrote {p}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
