"""``tripod report``: one self-contained HTML page of a results folder (plotly, its JavaScript
embedded, so it opens offline).

It holds the sweep's tables (click a column header to sort), the gap against the wall time
of every run, and for each scene B as a 3-D surface (the boundary of the allowed region, an
isosurface of B averaged over small blocks) with the best trajectory of every method in joint
space, and the same trajectories in (x, y, phi) with the workpiece. See docs/look.md.
"""

from __future__ import annotations

import argparse
import hashlib
import html
import json
import math
from pathlib import Path

import numpy as np
import pandas as pd

from framework.base.errors import TripodError
from framework.experiment.results import Results, best_rows, load_results, scene_views
from framework.experiment.views import VOLUME_POINTS, block_mean, view_of

__all__ = ["VOLUME_POINTS", "block_mean", "joint_figure", "pose_figure", "write_report"]

SORT_JS = """
document.querySelectorAll('table.sortable').forEach(function (t) {
  t.querySelectorAll('thead th').forEach(function (th, i) {
    th.title = 'click to sort';
    th.addEventListener('click', function () {
      var asc = th.dataset.dir !== 'asc';
      t.querySelectorAll('thead th').forEach(function (o) { delete o.dataset.dir; });
      th.dataset.dir = asc ? 'asc' : 'desc';
      var body = t.tBodies[0];
      var rows = Array.prototype.slice.call(body.rows);
      rows.sort(function (a, b) {
        var x = a.cells[i].textContent.trim(), y = b.cells[i].textContent.trim();
        var nx = parseFloat(x), ny = parseFloat(y);
        var c = (!isNaN(nx) && !isNaN(ny)) ? nx - ny : (isNaN(nx) === isNaN(ny) ? x.localeCompare(y) : (isNaN(nx) ? 1 : -1));
        return asc ? c : -c;
      });
      rows.forEach(function (r) { body.appendChild(r); });
    });
  });
});
"""

CSS = """
body { font-family: sans-serif; margin: 1.5em auto; max-width: 1400px; color: #222; }
h1 { font-size: 1.5em; } h2 { font-size: 1.2em; margin-top: 2em; border-bottom: 1px solid #ccc; }
table.sortable { border-collapse: collapse; font-size: 0.8em; margin: 0.5em 0 1.5em; }
table.sortable th { background: #eef; cursor: pointer; padding: 3px 6px; position: sticky; top: 0; }
table.sortable th[data-dir=asc]::after { content: ' \\25B2'; }
table.sortable th[data-dir=desc]::after { content: ' \\25BC'; }
table.sortable td { padding: 2px 6px; border-bottom: 1px solid #eee; text-align: right; white-space: nowrap; }
.note { color: #555; font-size: 0.9em; }
.scroll { max-height: 480px; overflow: auto; }
"""


def _html_table(df: pd.DataFrame, tid: str) -> str:
    def cell(v) -> str:
        if isinstance(v, (float, np.floating)):
            if not math.isfinite(float(v)):
                return "-"
            return f"{v:.6g}"
        return html.escape(str(v))

    head = "".join(f"<th>{html.escape(str(c))}</th>" for c in df.columns)
    rows = "".join("<tr>" + "".join(f"<td>{cell(v)}</td>" for v in r) + "</tr>" for r in df.itertuples(index=False))
    return (f'<div class="scroll"><table class="sortable" id="{tid}"><thead><tr>{head}</tr></thead>'
            f"<tbody>{rows}</tbody></table></div>")


def method_label(seeder: str, pipeline: str) -> str:
    return seeder if pipeline == "none" else f"{seeder} + {pipeline.replace('+', ' + ')}"


def tables(res: Results) -> dict[str, pd.DataFrame]:
    """The summary (per scene, swept values, seeder, pipeline), the per-run table (best safe
    trajectory and wall time of every seeder call) and the per-method medians over runs."""
    from framework.experiment.summary import summarise
    from framework.report.figures.peers import methods_table, runs_table

    runs = runs_table(res.table)
    return {"summary": summarise(res.table), "methods": methods_table(runs), "runs": runs}


def gap_time_figure(runs: pd.DataFrame):
    """Objective gap (%) of each run's best safe trajectory against its wall time (log)."""
    import plotly.express as px

    ok = runs[~runs["failed"]].copy()
    if ok.empty:
        return None
    ok["objective gap (%)"] = 100 * ok["objective_gap"]
    ok["wall time (s)"] = ok["wall_seconds"].clip(lower=1e-4)
    fig = px.scatter(ok, x="wall time (s)", y="objective gap (%)", color="seeder", symbol="pipeline",
                     facet_col="scene", log_x=True, hover_data=["seed", "objective", "chebyshev_gap"],
                     title="Best safe trajectory of each run: objective gap to the bound against wall time")
    fig.add_hline(y=0, line_dash="dash", line_color="gray")
    fig.update_layout(height=520, legend={"font": {"size": 10}})
    return fig


# --- scenes -----------------------------------------------------------------------------------

_DASHES = ["solid", "dash", "dot", "dashdot", "longdash", "longdashdot"]


def _styles(trajs: list[dict]) -> list[dict]:
    import plotly.express as px

    seeders = list(dict.fromkeys(t["seeder"] for t in trajs))
    pipes = list(dict.fromkeys(t["pipeline"] for t in trajs))
    pal = px.colors.qualitative.Dark24
    return [{"color": pal[seeders.index(t["seeder"]) % len(pal)],
             "dash": _DASHES[pipes.index(t["pipeline"]) % len(_DASHES)]} for t in trajs]


def joint_figure(prob, trajs: list[dict]):
    """B's boundary (m = 3: isosurface; m = 2: the forbidden cells) and the trajectories."""
    import plotly.graph_objects as go

    v = view_of(prob)
    g = v.grid
    if v.m == 2:
        ax = g.lengths(np.arange(g.L + 1))
        fig = go.Figure(go.Heatmap(x=ax, y=ax, z=(~v.free).T.astype(np.uint8), showscale=False,
                                   colorscale=[[0, "white"], [1, "#888"]], name="forbidden"))
        for t, st in zip(trajs, _styles(trajs), strict=True):
            fig.add_trace(go.Scatter(x=t["lengths"][:, 0], y=t["lengths"][:, 1], mode="lines", name=t["label"],
                                     line={"color": st["color"], "dash": st["dash"]}))
        fig.update_layout(xaxis_title="l1", yaxis_title="l2", yaxis_scaleanchor="x", height=600)
        return fig
    if v.m != 3 or v.volume is None:
        return None
    vol, s = v.volume, v.block
    c = g.lengths(np.arange(vol.shape[0]) * s + (s - 1) / 2).astype(np.float32)
    X, Y, Z = np.meshgrid(c, c, c, indexing="ij")
    fig = go.Figure(go.Isosurface(x=X.ravel(), y=Y.ravel(), z=Z.ravel(), value=vol.ravel(), isomin=0.5,
                                  isomax=0.5, surface_count=1, opacity=0.25, showscale=False,
                                  colorscale=[[0, "#7a9cc6"], [1, "#7a9cc6"]], caps={"x_show": False, "y_show": False, "z_show": False},
                                  name=f"boundary of B (blocks of {s}^3 cells)", showlegend=True))
    _add_lines3d(fig, trajs, lambda t: t["lengths"].T)
    ends = np.vstack([v.start_lengths, v.goal_lengths])
    fig.add_trace(go.Scatter3d(x=ends[:, 0], y=ends[:, 1], z=ends[:, 2], mode="markers+text", text=["C0", "CK"],
                               marker={"size": 5, "color": "black"}, name="C0, CK"))
    fig.update_layout(scene={"xaxis_title": "l1", "yaxis_title": "l2", "zaxis_title": "l3"}, height=700,
                      margin={"l": 0, "r": 0, "t": 30, "b": 0})
    return fig


def _add_lines3d(fig, trajs: list[dict], coords) -> None:
    import plotly.graph_objects as go

    for t, st in zip(trajs, _styles(trajs), strict=True):
        x, y, z = coords(t)
        fig.add_trace(go.Scatter3d(x=x, y=y, z=z, mode="lines", name=t["label"],
                                   line={"color": st["color"], "dash": st["dash"], "width": 4}))


def pose_figure(prob, trajs: list[dict]):
    """The trajectories in the pose space with the workpiece ((x, y, phi): the workpiece as the
    prism it forbids at every phi; (x, y): as an image). None without forward kinematics."""
    import plotly.graph_objects as go

    v = view_of(prob)
    names, wp = v.pose_names, v.workpiece
    trajs = [t for t in trajs if t.get("poses") is not None]
    if not names or not trajs:
        return None
    if len(names) == 2:
        fig = go.Figure()
        if wp is not None:
            xs, ys = wp.pixel_xy(np.arange(wp.A.shape[0]), np.arange(wp.A.shape[1]))
            fig.add_trace(go.Heatmap(x=xs, y=ys, z=wp.A.T.astype(np.uint8), showscale=False,
                                     colorscale=[[0, "white"], [1, "#888"]], name="workpiece"))
        for t, st in zip(trajs, _styles(trajs), strict=True):
            fig.add_trace(go.Scatter(x=t["poses"][:, 0], y=t["poses"][:, 1], mode="lines", name=t["label"],
                                     line={"color": st["color"], "dash": st["dash"]}))
        _add_robot(fig, v.robot, None)
        fig.update_layout(xaxis_title=names[0], yaxis_title=names[1], yaxis_scaleanchor="x", height=600)
        return fig
    fig = go.Figure()
    if wp is not None and wp.A.any():
        fig.add_trace(_workpiece_prism(wp, trajs))
    _add_lines3d(fig, trajs, lambda t: t["poses"][:, :3].T)
    _add_robot(fig, v.robot, float(v.robot["pose"][2]) if v.robot is not None and len(names) > 2 else None)
    fig.update_layout(scene={"xaxis_title": names[0], "yaxis_title": names[1], "zaxis_title": f"{names[2]} (deg)"},
                      height=700, margin={"l": 0, "r": 0, "t": 30, "b": 0})
    return fig


def robot_lines(robot: dict) -> dict[str, np.ndarray]:
    """The robot at C0 as polylines ``(k, 2)`` (NaN rows separate pieces): ``rods`` (each base
    joint to its moving end), ``platform`` (closed), and the points ``base`` and ``tool``."""
    base, ends = robot["base"], robot["ends"]
    gap = np.full((1, 2), np.nan)
    rods = np.vstack([np.vstack([a, b, gap[0]]) for a, b in zip(base, ends, strict=True)])
    plat = robot["platform"]
    plat = np.vstack([plat, plat[:1]]) if len(plat) else plat
    return {"rods": rods, "platform": plat, "base": base, "tool": np.asarray(robot["tool"]).reshape(1, 2)}


def _add_robot(fig, robot: dict | None, z: float | None) -> None:
    """The robot at its start pose (base joints, rods, platform, tool point); in the plane
    phi = ``z`` of the 3-D pose view, or in the (x, y) view when ``z`` is None."""
    import plotly.graph_objects as go

    if robot is None:
        return
    parts = robot_lines(robot)
    styles = {"rods": ("lines", {"color": "#222", "width": 5}, None),
              "platform": ("lines", {"color": "#8a5a00", "width": 5}, None),
              "base": ("markers", None, {"color": "black", "size": 6, "symbol": "diamond" if z is not None else "triangle-up"}),
              "tool": ("markers", None, {"color": "magenta", "size": 6})}
    for key, (mode, line, marker) in styles.items():
        xy = parts[key]
        if not len(xy):
            continue
        name = f"robot at C0: {key}"
        kw = {"mode": mode, "name": name, "legendgroup": "robot", "line": line, "marker": marker}
        kw = {k: v for k, v in kw.items() if v is not None}
        if z is None:
            fig.add_trace(go.Scatter(x=xy[:, 0], y=xy[:, 1], **kw))
        else:
            fig.add_trace(go.Scatter3d(x=xy[:, 0], y=xy[:, 1], z=np.where(np.isnan(xy[:, 0]), np.nan, z), **kw))


def _workpiece_prism(wp, trajs: list[dict]):
    """The workpiece extruded over the trajectories' phi range, as an isosurface."""
    import plotly.graph_objects as go

    step = max(1, math.ceil(max(wp.A.shape) / 96))
    A = wp.A[::step, ::step].astype(np.float32)
    xs, ys = wp.pixel_xy(np.arange(0, wp.A.shape[0], step), np.arange(0, wp.A.shape[1], step))
    phi = np.concatenate([t["poses"][:, 2] for t in trajs])
    zs = np.linspace(float(np.nanmin(phi)) - 5, float(np.nanmax(phi)) + 5, 3)
    X, Y, Z = (a.astype(np.float32) for a in np.meshgrid(xs, ys, zs, indexing="ij"))
    V = np.repeat(A[:, :, None], len(zs), axis=2)
    return go.Isosurface(x=X.ravel(), y=Y.ravel(), z=Z.ravel(), value=V.ravel(), isomin=0.5, isomax=0.5,
                         surface_count=1, opacity=0.25, showscale=False, colorscale=[[0, "#555"], [1, "#555"]],
                         name="workpiece (every phi)", showlegend=True)


def scene_trajectories(res: Results, prob, rows: pd.DataFrame) -> tuple[list[dict], int]:
    """The best trajectory of every method of one experiment, read from ``trajectories/``;
    and how many of them had no file."""
    prob = view_of(prob)
    out, missing = [], 0
    for _, r in rows.iterrows():
        p = res.trajectory_path(r["row_id"])
        if not p.exists():
            missing += 1
            continue
        df = pd.read_csv(p)
        lengths = df[[f"l{j + 1}" for j in range(prob.m)]].to_numpy(float)
        names = prob.pose_names
        poses = df[list(names)].to_numpy(float) if names and all(n in df for n in names) else None
        out.append({"label": method_label(r["seeder"], r["pipeline"]), "seeder": r["seeder"],
                    "pipeline": r["pipeline"], "lengths": lengths, "poses": poses, "row_id": r["row_id"]})
    return out, missing


# --- the page ---------------------------------------------------------------------------------


#: arrays of a figure's JSON larger than this (base64 characters) are kept once in the page
SHARE_CHARS = 2048

RESOLVE_JS = """
function tripodResolve(o) {
  if (Array.isArray(o)) { return o.map(tripodResolve); }
  if (o && typeof o === 'object') {
    if (typeof o.$ref === 'string') { return TRIPOD_SHARED[o.$ref]; }
    var out = {}; for (var k in o) { out[k] = tripodResolve(o[k]); } return out;
  }
  return o;
}
"""


class _Page:
    """Sections of HTML and plots. A plot is its figure's JSON in which every large array
    (B's block means, the isosurface grid, the workpiece prism) is a reference into one table
    of the page, so experiments with the same B or the same workpiece share one copy."""

    def __init__(self) -> None:
        self.parts: list[str] = []
        self.shared: dict[str, dict] = {}
        self.plots = 0

    def add(self, text: str) -> None:
        self.parts.append(text)

    def _share(self, o):
        if isinstance(o, list):
            return [self._share(v) for v in o]
        if not isinstance(o, dict):
            return o
        if isinstance(o.get("bdata"), str) and len(o["bdata"]) > SHARE_CHARS:
            key = hashlib.sha1(json.dumps(o, sort_keys=True).encode()).hexdigest()[:16]
            self.shared.setdefault(key, o)
            return {"$ref": key}
        return {k: self._share(v) for k, v in o.items()}

    def plot(self, fig, div_id: str) -> None:
        spec = self._share(json.loads(fig.to_json()))
        height = spec.get("layout", {}).get("height") or 500
        args = ", ".join(json.dumps(spec.get(k, d)) for k, d in (("data", []), ("layout", {})))
        self.parts.append(
            f'<div id="{div_id}" class="plotly-graph-div" style="height:{int(height)}px; width:100%;"></div>'
            f'<script>Plotly.newPlot("{div_id}", tripodResolve({args}), '
            f'{{"displaylogo": false, "responsive": true}});</script>')
        self.plots += 1

    def html(self, title: str, tail: str) -> str:
        head = ""
        if self.plots:
            from plotly.offline import get_plotlyjs

            head = (f"<script>{get_plotlyjs()}</script><script>{RESOLVE_JS}\nvar TRIPOD_SHARED = "
                    f"{json.dumps(self.shared)};</script>")
        return (f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>{html.escape(title)}</title>"
                f"<style>{CSS}</style>{head}</head><body>{''.join(self.parts)}<script>{tail}</script></body></html>")


def _scene_sections(page: _Page, res: Results, log) -> None:
    views = scene_views(res, log=log)
    best = best_rows(res)
    for k, (name, _, group) in enumerate(res.experiments()):
        page.add(f"<h2>Scene {html.escape(name)}</h2>")
        view = views.get(name)
        if view is None:
            page.add('<p class="note">The scene could not be rebuilt (its sweep file is not there): no views.</p>')
            continue
        rows = best[best.index.isin(group.index)]
        trajs, missing = scene_trajectories(res, view, rows)
        page.add(f'<p class="note">{html.escape(view.describe)}, L = {view.grid.L}; '
                 f"best safe trajectory (lowest F) of each of {len(rows)} methods"
                 + (f"; {missing} trajectory files are not in this folder" if missing else "") + ".</p>")
        jf = joint_figure(view, trajs)
        if jf is not None:
            jf.update_layout(title=f"{name}: B (allowed region) and the best trajectories in joint space")
            page.plot(jf, f"joint-{k}")
        pf = pose_figure(view, trajs)
        if pf is not None:
            pf.update_layout(title=f"{name}: the same trajectories in the pose space, with the workpiece "
                             "and the robot at C0")
            page.plot(pf, f"pose-{k}")


def write_report(folder: str | Path, out: str | Path | None = None, log=None) -> Path:
    """Write the report of a results folder (default ``RESULTS_DIR/report.html``)."""
    res = load_results(folder)
    if res.table.empty:
        raise TripodError(f"{res.folder}: results.parquet has no rows")
    out = Path(out) if out is not None else res.folder / "report.html"
    if out.suffix.lower() not in (".html", ".htm"):
        raise TripodError(f"--out {out}: the report is an .html file")
    t = tables(res)
    page = _Page()
    n_ok = int((res.table["status"] == "ok").sum())
    page.add(f"<h1>tripod sweep '{html.escape(res.name)}'</h1><p>{len(res.table)} rows, {n_ok} ok "
             f"(segment-safe, joining C0 and CK), {len(res.experiments())} scene(s). Gap = Chebyshev length / "
             "certified bound - 1; objective gap = F / F_bound - 1. Click a column header to sort.</p>")
    page.add("<h2>Gap against time</h2>")
    fig = gap_time_figure(t["runs"])
    if fig is not None:
        page.plot(fig, "gap-time")
    else:
        page.add('<p class="note">No run has a safe trajectory.</p>')
    page.add("<h2>Summary per seeder and pipeline</h2>" + _html_table(t["summary"], "summary"))
    page.add("<h2>Methods: medians over runs</h2>" + _html_table(t["methods"], "methods"))
    page.add("<h2>Runs: the best safe trajectory of each seeder call</h2>" + _html_table(t["runs"], "runs"))
    _scene_sections(page, res, log)
    text = page.html(f"tripod: {res.name}", SORT_JS)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(text, encoding="utf-8")
    return out


def cmd_report(args) -> int:
    import sys

    out = write_report(args.results, args.out, log=lambda m: print(m, file=sys.stderr))
    print(f"wrote {out} ({out.stat().st_size / 1e6:.1f} MB, opens offline)")
    return 0


def add_parser(sub: argparse._SubParsersAction) -> None:
    r = sub.add_parser("report", help="one self-contained interactive HTML page of a results folder")
    r.add_argument("results", help="results folder of a sweep (results.parquet)")
    r.add_argument("--out", default=None, help="where to write it (default RESULTS_DIR/report.html)")
    r.set_defaults(func=cmd_report)
