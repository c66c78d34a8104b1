"""The figure of a job's order in task space (docs/program.md): the workpiece, every stage
(a dot for a dwell, a line for a pass), the positioning moves as the tool's path, numbered in
execution order. A mechanism without forward kinematics is drawn in the (l1, l2) plane."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from framework.program.spec import Job


def _point(job: Job, lengths: np.ndarray) -> np.ndarray:
    space = job.space
    if not space.mechanism.has_fk:
        return np.asarray(lengths, dtype=float)[:2]
    poses = space.path_poses(np.asarray(lengths, dtype=float)[None])
    return space.mechanism.tool_xy(poses)[0]


def target_points(job: Job) -> dict[str, np.ndarray]:
    """The tool point of every target (by ``Target.name``); ``home`` included when given."""
    out = {}
    for s in job.stages:
        out[s.start.name] = _point(job, s.start.lengths)
        out[s.end.name] = _point(job, s.end.lengths)
    if job.home is not None:
        out["home"] = _point(job, job.home.lengths)
    return out


def path_points(job: Job, lengths: np.ndarray) -> np.ndarray:
    """Tool points along a joint-space path (the lengths themselves without FK)."""
    L = np.asarray(lengths, dtype=float)
    if not job.space.mechanism.has_fk:
        return L[:, :2]
    return job.space.mechanism.tool_xy(job.space.path_poses(L))


def order_figure(result, path: str | Path) -> Path:
    """Draw the result's tour (``ProgramResult``) into ``path`` (PNG)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    job = result.job
    fig, ax = plt.subplots(figsize=(6.5, 6.5), dpi=110)
    wp = job.space.workpiece
    if wp is not None and job.space.mechanism.has_fk:
        x0, x1, y0, y1 = wp.extent
        ax.imshow(np.asarray(wp.A).T, origin="lower", extent=(x0, x1, y0, y1), cmap="Greys",
                  alpha=0.5, vmin=0, vmax=1)
    for k, mv in enumerate(result.moves):
        p = path_points(job, mv.traj.lengths)
        ax.plot(p[:, 0], p[:, 1], "-", color="tab:blue", lw=1.0)
        mid = p[len(p) // 2]
        ax.annotate(str(k), mid, fontsize=6, color="tab:blue")
    pts = target_points(job)
    for s in job.stages:
        a, b = pts[s.start.name], pts[s.end.name]
        if s.dwell:
            ax.plot(*a, "o", color="tab:red", ms=4)
        else:
            ax.plot([a[0], b[0]], [a[1], b[1]], "-", color="tab:red", lw=2.5)
    if job.home is not None:
        ax.plot(*pts["home"], "s", color="black", ms=6, label="home")
    ax.set_aspect("equal")
    names = ("x", "y") if job.space.mechanism.has_fk else ("l1", "l2")
    ax.set_xlabel(names[0])
    ax.set_ylabel(names[1])
    ax.set_title(f"{job.name}: {job.n} stages, positioning {result.positioning_seconds:.2f} s "
                 f"(bound {result.positioning_bound:.2f} s)", fontsize=9)
    path = Path(path)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path


__all__ = ["order_figure", "path_points", "target_points"]
