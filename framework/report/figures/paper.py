"""The paper's figures: 2, 3, 4 (workspace and workpiece restrictions of the 3-RPR scene),
5 and 6 (the two metric examples), 9 and 10 (the two-drive routes of Table 1)."""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.lines import Line2D

import framework.report.figures  # noqa: F401  (the Agg backend)
from framework.motion.trajectory import chebyshev_length, euclidean_length
from framework.problem import Problem
from framework.space.grid import build_grid

DPI = 100


def _save(fig, path: Path) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    return path


def _subsample(pts: np.ndarray, k: int, seed: int = 0) -> np.ndarray:
    if len(pts) <= k:
        return pts
    return pts[np.random.default_rng(seed).choice(len(pts), k, replace=False)]


def _pose_samples(prob: Problem, n: int = 56) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A regular (x, y, phi) sample: poses, in-workspace mask, blocked-by-workpiece mask."""
    mech = prob.mechanism
    lo, hi = mech.phi_bounds_rad
    reach = mech.theta + mech.r
    xs = np.linspace(-reach, reach, n)
    phis = np.linspace(lo, hi, n // 2)
    X, Y, P = np.meshgrid(xs, xs, phis, indexing="ij")
    poses = np.stack([X.ravel(), Y.ravel(), P.ravel()], axis=-1)
    ok = mech.in_aspect(poses) & mech.in_workspace(poses)
    blocked = np.zeros(len(poses), dtype=bool)
    if prob.workpiece is not None and prob.clearance >= 0:
        blocked[ok] = prob.workpiece.clearance(poses[ok, :2]) < max(prob.clearance, 1e-12)
    return poses, ok, blocked


def _boundary_cells(free: np.ndarray) -> np.ndarray:
    """Allowed cells with a forbidden (or outside) face neighbour: the surface of B."""
    pad = np.pad(free, 1, constant_values=False)
    inner = np.ones_like(free)
    for ax in range(free.ndim):
        for s in (-1, 1):
            inner &= np.roll(pad, s, axis=ax)[tuple(slice(1, -1) for _ in range(free.ndim))]
    return np.argwhere(free & ~inner)


def fig2_workspace(prob: Problem, path: Path) -> Path:
    """Fig. 2: the workspace in (x, y, phi): rod limits, aspect with margin, hinge range."""
    poses, ok, _ = _pose_samples(prob)
    pts = _subsample(poses[ok], 7000)
    fig = plt.figure(figsize=(11, 4.6))
    ax = fig.add_subplot(1, 2, 1, projection="3d")
    sc = ax.scatter(pts[:, 0], pts[:, 1], np.degrees(pts[:, 2]), c=np.degrees(pts[:, 2]), s=1.5, cmap="viridis")
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    ax.set_zlabel("phi (deg)")
    ax.set_title("workspace in (x, y, phi)")
    fig.colorbar(sc, ax=ax, shrink=0.6, pad=0.15, label="phi (deg)")
    ax2 = fig.add_subplot(1, 2, 2)
    lo, hi = prob.mechanism.phi_bounds_rad
    levels = np.linspace(lo, hi, 6)[1:-1]
    mech = prob.mechanism
    xs = np.linspace(-(mech.theta + mech.r), mech.theta + mech.r, 241)
    X, Y = np.meshgrid(xs, xs, indexing="ij")
    cmap = plt.get_cmap("viridis")
    for k, phi in enumerate(levels):
        q = np.stack([X, Y, np.full_like(X, phi)], axis=-1)
        inside = (mech.in_aspect(q) & mech.in_workspace(q)).astype(float)
        ax2.contour(X, Y, inside, levels=[0.5], colors=[cmap(k / max(len(levels) - 1, 1))], linewidths=1.4)
    ax2.legend([Line2D([0], [0], color=cmap(k / max(len(levels) - 1, 1))) for k in range(len(levels))],
               [f"phi = {np.degrees(p):.0f} deg" for p in levels], fontsize=8, loc="upper right")
    A = mech.base_points()
    ax2.plot(*np.vstack([A, A[:1]]).T, "k--", lw=0.8)
    ax2.set_aspect("equal")
    ax2.set_title("slices of the workspace at fixed phi (base triangle dashed)")
    ax2.set_xlabel("x")
    ax2.set_ylabel("y")
    fig.suptitle(f"Fig. 2: the workspace of the planar 3-RPR ({mech.describe()})", fontsize=9)
    fig.tight_layout()
    return _save(fig, path)


def _workspace_only(prob: Problem):
    return build_grid(prob.mechanism, prob.grid.L, None, 0.0)


def fig3_joint_workspace(prob: Problem, path: Path) -> Path:
    """Fig. 3: the workspace in (l1, l2, l3): the allowed cells of B without the workpiece."""
    gr = _workspace_only(prob)
    cells = _subsample(_boundary_cells(gr.free), 9000)
    L = prob.grid.lengths(cells)
    fig = plt.figure(figsize=(6.4, 5.4))
    ax = fig.add_subplot(projection="3d")
    ax.scatter(L[:, 0], L[:, 1], L[:, 2], c=L[:, 2], s=1.2, cmap="plasma")
    ax.set_xlabel("l1")
    ax.set_ylabel("l2")
    ax.set_zlabel("l3")
    ax.set_title(f"Fig. 3: workspace in (l1, l2, l3): surface of B without the workpiece\n"
                 f"L = {prob.grid.L}, {100 * gr.free.mean():.1f} % of the cube allowed", fontsize=9)
    fig.tight_layout()
    return _save(fig, path)


def fig4_workpiece(prob: Problem, path: Path) -> Path:
    """Fig. 4: the restrictions due to the workpiece, a) in (x, y, phi), b) in (l1, l2, l3)."""
    poses, ok, blocked = _pose_samples(prob)
    fig = plt.figure(figsize=(11, 4.8))
    ax = fig.add_subplot(1, 2, 1, projection="3d")
    p_ok = _subsample(poses[ok & ~blocked], 2500)
    p_bl = _subsample(poses[blocked], 4000)
    ax.scatter(p_ok[:, 0], p_ok[:, 1], np.degrees(p_ok[:, 2]), s=0.8, c="0.75", alpha=0.4, label="allowed")
    ax.scatter(p_bl[:, 0], p_bl[:, 1], np.degrees(p_bl[:, 2]), s=2, c="crimson", label=f"clearance < R = {prob.clearance:g}")
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    ax.set_zlabel("phi (deg)")
    ax.set_title("a) workpiece restrictions in (x, y, phi)", fontsize=9)
    ax.legend(fontsize=7, loc="upper left")
    gr = _workspace_only(prob)
    removed = np.argwhere(gr.free & ~prob.free)
    ax2 = fig.add_subplot(1, 2, 2, projection="3d")
    keep = prob.grid.lengths(_subsample(_boundary_cells(prob.free), 2500))
    rem = prob.grid.lengths(_subsample(removed, 5000))
    ax2.scatter(keep[:, 0], keep[:, 1], keep[:, 2], s=0.8, c="0.75", alpha=0.4, label="surface of B")
    ax2.scatter(rem[:, 0], rem[:, 1], rem[:, 2], s=2, c="crimson", label=f"cells removed by the workpiece ({len(removed)})")
    for cell, mk, lab in ((prob.start, "o", "C0"), (prob.goal, "^", "CK")):
        q = prob.grid.lengths(np.array(cell))
        ax2.scatter(*q, s=60, marker=mk, c="k", label=lab)
    ax2.set_xlabel("l1")
    ax2.set_ylabel("l2")
    ax2.set_zlabel("l3")
    ax2.set_title("b) the same in (l1, l2, l3)", fontsize=9)
    ax2.legend(fontsize=7, loc="upper left")
    fig.suptitle("Fig. 4: additional restrictions from the workpiece", fontsize=10)
    fig.tight_layout()
    return _save(fig, path)


# --- the metric examples ---------------------------------------------------------------------


def fig5_equal_duration(path: Path) -> tuple[Path, list[dict]]:
    """Fig. 5: many grid paths of the same (optimal) duration, some with pointless speed
    changes and drive reversals: the ambiguity of the Chebyshev metric."""
    S, G = np.array([0, 0]), np.array([10, 4])
    paths = {
        "straight line": np.array([S, G]),
        "diagonal, then l1 only": np.array([S, [4, 4], G]),
        "l1 only, then diagonal": np.array([S, [6, 0], G]),
        "zig-zag (speed changes)": np.array([S, [2, 2], [4, 1], [6, 3], [8, 2], G]),
        "with l2 reversals": np.array([S, [2, 2], [4, 0], [6, 2], [7, 3], G]),
        "overshoot in l2 and back": np.array([S, [5, 5], [7, 7], G]),
    }
    fig, ax = plt.subplots(figsize=(7.5, 5.0))
    rows = []
    colors = plt.get_cmap("tab10")
    for k, (name, p) in enumerate(paths.items()):
        p = p.astype(float)
        cheb, eucl = chebyshev_length(p), euclidean_length(p)
        d = np.diff(p[:, 1])
        d = d[d != 0]
        rev = int(np.count_nonzero(np.sign(d[1:]) != np.sign(d[:-1])))
        rows.append({"path": name, "chebyshev_length": cheb, "euclidean_length": eucl, "l2_reversals": rev})
        ax.plot(p[:, 0], p[:, 1], "-o", ms=3, color=colors(k), lw=1.6,
                label=f"{name}: S_inf = {cheb:g}, S_2 = {eucl:.2f}")
    ax.plot(*S, "ks", ms=8)
    ax.plot(*G, "k*", ms=12)
    ax.annotate("C0", S, xytext=(-8, -16), textcoords="offset points")
    ax.annotate("CK", G, xytext=(8, -4), textcoords="offset points")
    ax.set_xticks(range(0, 11))
    ax.set_yticks(range(-1, 8))
    ax.grid(True, lw=0.4)
    ax.set_aspect("equal")
    ax.set_xlabel("l1 (grid steps)")
    ax.set_ylabel("l2 (grid steps)")
    ax.set_title("Fig. 5: paths of equal duration (Chebyshev length 10 each)", fontsize=10)
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(0.0, -0.14), ncol=2)
    fig.tight_layout()
    return _save(fig, path), rows


def fig6_equal_length(path: Path) -> tuple[Path, dict]:
    """Fig. 6: two moves of the same Euclidean length but different durations: along a
    drive axis every unit of length costs a unit of time, at 60 deg only sin 60 deg."""
    d = 10.0
    a = np.array([0.0, 0.0])
    red = np.array([a, a + [0.0, d]])  # one drive only
    green = np.array([a, a + d * np.array([math.cos(math.radians(60)), math.sin(math.radians(60))])])
    cr, cg = chebyshev_length(red), chebyshev_length(green)
    fig, ax = plt.subplots(figsize=(6.2, 5.6))
    t = np.linspace(0, 2 * math.pi, 400)
    ax.plot(d * np.cos(t), d * np.sin(t), color="0.6", lw=0.8, ls="--", label=f"Euclidean length {d:g} (circle)")
    for c, ls, lab in ((cr, "-", "duration of red"), (cg, ":", "duration of green")):
        sq = np.array([[-c, -c], [c, -c], [c, c], [-c, c], [-c, -c]])
        ax.plot(sq[:, 0], sq[:, 1], color="0.3", lw=0.8, ls=ls, label=f"{lab}: Chebyshev ball of radius {c:.3f}")
    ax.plot(red[:, 0], red[:, 1], "-", color="crimson", lw=2.5, label=f"red: along l2, S_2 = {d:g}, S_inf = {cr:.3f}")
    ax.plot(green[:, 0], green[:, 1], "-", color="forestgreen", lw=2.5,
            label=f"green: at 60 deg, S_2 = {d:g}, S_inf = {cg:.3f}")
    loss = 1 - cg / cr
    ax.set_title(f"Fig. 6: equal Euclidean length, different durations\n"
                 f"time lost on red: 1 - sin 60 deg = {loss:.4f} ({100 * loss:.1f} %)", fontsize=10)
    ax.set_aspect("equal")
    ax.set_xlim(-11, 11)
    ax.set_ylim(-11, 13)
    ax.set_xlabel("l1")
    ax.set_ylabel("l2")
    ax.legend(fontsize=7, loc="lower center")
    fig.tight_layout()
    return _save(fig, path), {"red_chebyshev": cr, "green_chebyshev": cg, "euclidean": d, "loss": loss,
                              "one_minus_sin60": 1 - math.sin(math.radians(60))}


# --- the two-drive routes (Table 1) ------------------------------------------------------------


def _scene_2d(ax, prob: Problem) -> None:
    g = prob.grid
    ext = [g.lmin - g.h / 2, g.lmax + g.h / 2, g.lmin - g.h / 2, g.lmax + g.h / 2]
    ax.imshow((~prob.free).T, origin="lower", extent=ext, cmap="Greys", vmin=0, vmax=1.6, interpolation="nearest")
    s, k = prob.start_lengths, prob.goal_lengths
    ax.plot(*s, "ks", ms=7)
    ax.plot(*k, "k*", ms=11)
    ax.annotate("C0", s, xytext=(-20, -12), textcoords="offset points")
    ax.annotate("CK", k, xytext=(6, 4), textcoords="offset points")
    ax.set_xlabel("l1")
    ax.set_ylabel("l2")


def _zoom(ax, trajs: list[np.ndarray], pad: float = 6.0) -> None:
    pts = np.vstack(trajs)
    lo, hi = pts.min(axis=0) - pad, pts.max(axis=0) + pad
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_aspect("equal")


def fig9_family(res, path: Path) -> Path:
    """Fig. 9: a family of random trajectories (thin) and what discrete local optimisation
    made of them (thick): they collapse onto two routes."""
    prob = res.problem
    fig, axes = plt.subplots(1, 2, figsize=(11, 5.2), sharex=True, sharey=True)
    cmap = {"above": plt.get_cmap("Reds"), "below": plt.get_cmap("Greens")}
    counts = {"above": 0, "below": 0}
    colour = {}
    for r in res.routes:
        counts[r.side] += 1
    seen = {"above": 0, "below": 0}
    for r in res.routes:
        seen[r.side] += 1
        colour[id(r)] = cmap[r.side](0.45 + 0.5 * seen[r.side] / max(counts[r.side], 1))
    for ax, which, title in ((axes[0], "seed", "the family of random trajectories"),
                             (axes[1], "refined", "after discrete local optimisation")):
        _scene_2d(ax, prob)
        for r in res.routes:
            t = getattr(r, which).lengths
            ax.plot(t[:, 0], t[:, 1], "-", color=colour[id(r)], lw=1.0 if which == "seed" else 2.2, alpha=0.85)
        ax.set_title(title, fontsize=10)
    _zoom(axes[0], [r.seed.lengths for r in res.routes] + [r.refined.lengths for r in res.routes])
    fig.suptitle(f"Fig. 9: {len(res.routes)} random trajectories (red shades pass above the obstacle, "
                 f"green below) and their optimisation", fontsize=10)
    fig.tight_layout()
    return _save(fig, path)


def fig10_routes(res, path: Path) -> Path:
    """Fig. 10: the two optimised routes compared (Table 1)."""
    prob = res.problem
    fig, ax = plt.subplots(figsize=(7, 5.6))
    _scene_2d(ax, prob)
    for r, col, name in ((res.red, "crimson", "red"), (res.green, "forestgreen", "green")):
        if r is None:
            continue
        t = r.refined.lengths
        m = r.metrics
        ax.plot(t[:, 0], t[:, 1], "-o", ms=4, color=col, lw=2.4,
                label=f"{name}: S_2 = {m['euclidean_length']:.3f}, S_inf = {m['chebyshev_length']:.3f}, "
                      f"F = {m['objective']:.3f}")
    if res.red is not None and res.green is not None:
        slower = 100 * (res.green.metrics["chebyshev_length"] / res.red.metrics["chebyshev_length"] - 1)
        ax.set_title(f"Fig. 10: the two routes after optimisation: equal length, green {slower:.1f} % slower",
                     fontsize=10)
    _zoom(ax, [r.refined.lengths for r in (res.red, res.green) if r is not None], pad=8)
    ax.legend(fontsize=8, loc="lower right")
    fig.tight_layout()
    return _save(fig, path)
