"""``tripod animate``: the mechanism moving along a trajectory, timed by its drive schedule.

Each frame shows one instant of the schedule: the base joints, the rods at their current
lengths, the platform and the tool point, the workpiece, the clearance circle around the tool
(red where the clearance is violated), the path traced so far, and a panel with the drive
lengths and speeds against time. A mechanism without forward kinematics (``joint_space``)
moves as a point over B in the (l1, l2) plane.

Frames are the schedule sampled at ``fps``: ``t_k = k / fps`` for ``k = 0 .. ceil(T fps) - 1``
and a last frame at ``t = T`` (the goal), so a motion of ``T`` seconds has
``ceil(T fps) + 1`` frames (``frame_count``); the file plays at ``fps``. See docs/look.md.
"""

from __future__ import annotations

import math
import re
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pandas as pd

from framework.base.errors import TripodError
from framework.model.mechanisms.linkage import linkage
from framework.motion.trajectory import Trajectory, read_csv
from framework.report.frames import Frames, frames_of
from framework.report.video import find_ffmpeg, strip_indices, write_gif, write_mp4

#: the tool marker's colour (nothing else is drawn in it: tests find the tool by it)
TOOL_RGB = (255, 0, 255)
FORMATS = (".gif", ".mp4", ".png")




# --- checking the input -----------------------------------------------------------------------


def _csv_drives(path: Path) -> int | None:
    try:
        header = pd.read_csv(path, nrows=0).columns
    except Exception:
        return None  # read_csv names the problem
    ls = [int(c[1:]) for c in header if re.fullmatch(r"l\d+", str(c))]
    return max(ls) if ls else None


def check_trajectory(problem, path: str | Path) -> Trajectory:
    """Read a trajectory CSV and check that it belongs to the scene: as many drives, lengths
    within the drive limits, first point at C0 and last at CK. One clear line otherwise."""
    path = Path(path)
    if path.exists():
        m = _csv_drives(path)
        if m is not None and m != problem.m:
            raise TripodError(f"trajectory {path}: {m} drives (l1..l{m}), the scene '{problem.name}' has {problem.m}")
    traj = read_csv(path, problem.m, problem.grid)
    lo, hi = problem.mechanism.joint_limits()
    tol = 1e-9 * float(np.max(hi - lo))
    bad = np.argwhere((traj.lengths < lo - tol) | (traj.lengths > hi + tol))
    if len(bad):
        k, j = bad[0]
        raise TripodError(f"trajectory {path}: point {k}, l{j + 1} = {traj.lengths[k, j]:.6g} is outside the "
                          f"drive limits [{lo[j]:.6g}, {hi[j]:.6g}]")
    g = problem.grid
    for end, k, cell, req in (("start", 0, problem.start, problem.start_request),
                              ("end", -1, problem.goal, problem.goal_request)):
        want = g.lengths(np.array(cell))
        off = float(np.abs(traj.lengths[k] - want).max())
        exact = req is not None and float(np.abs(traj.lengths[k] - req).max()) <= 1e-6 * g.h
        if off > 1e-6 * g.h and not exact:
            name = "C0" if k == 0 else "CK"
            raise TripodError(f"trajectory {path}: its {end} {np.round(traj.lengths[k], 6).tolist()} is not the "
                              f"scene's {name} {np.round(want, 6).tolist()} (off by {off:.4g}; at L = {g.L})")
    return traj




# --- drawing ----------------------------------------------------------------------------------


class Renderer:
    """One matplotlib figure (Agg) whose moving artists are updated frame by frame.

    The static layers (workpiece or B, base joints, planned path, the panel's curves, axes,
    legends) are drawn once and kept as a bitmap; each frame restores it and draws only the
    moving artists on top (matplotlib's blitting), which is what makes a GIF of a few hundred
    frames take seconds (docs/look.md)."""

    def __init__(self, problem, frames: Frames, dpi: int = 80) -> None:
        import matplotlib.pyplot as plt
        from matplotlib.gridspec import GridSpec

        import framework.report.figures  # noqa: F401  (the Agg backend)

        self.problem, self.frames = problem, frames
        self.fig = plt.figure(figsize=(9.6, 5.4), dpi=dpi)
        gs = GridSpec(2, 2, width_ratios=[1.5, 1], figure=self.fig, hspace=0.32, wspace=0.28,
                      left=0.07, right=0.97, top=0.9, bottom=0.1)
        self.ax = self.fig.add_subplot(gs[:, 0])
        self.ax_l = self.fig.add_subplot(gs[0, 1])
        self.ax_v = self.fig.add_subplot(gs[1, 1], sharex=self.ax_l)
        self.joint = frames.poses is None
        (self._static_joint if self.joint else self._static_mechanism)()
        self._static_panel()
        # the title changes every frame; Agg's text rendering would be most of a frame's
        # time, so it is written into the image with Pillow (``caption``)
        self.title = self.fig.suptitle("", fontsize=10)
        self.title.set_visible(False)
        self._font = None
        self._background = None

    def _static_mechanism(self) -> None:
        from matplotlib.patches import Circle, Polygon

        ax, prob, fr = self.ax, self.problem, self.frames
        mech = prob.mechanism
        wp = prob.workpiece
        if wp is not None and wp.A.any():
            dx, dy = wp.spacing
            x0, x1, y0, y1 = wp.extent
            ax.imshow(wp.A.T, origin="lower", cmap="Greys", vmin=0, vmax=1.4, interpolation="nearest",
                      extent=(x0 - dx / 2, x1 + dx / 2, y0 - dy / 2, y1 + dy / 2), zorder=0)
        base, _, _ = linkage(mech, fr.poses[0])
        ax.plot(base[:, 0], base[:, 1], "k^", ms=9, zorder=3, label="base joints")
        ax.plot(fr.tool[:, 0], fr.tool[:, 1], color="0.6", lw=0.8, ls="--", zorder=1, label="planned path")
        self.rods = [ax.plot([], [], color="0.15", lw=2.2, zorder=4)[0] for _ in range(len(base))]
        self.platform = Polygon(np.zeros((3, 2)), closed=True, fc="#f5c26b", ec="#8a5a00", lw=1.5, alpha=0.8, zorder=5)
        self.platform.set_visible(mech.kind == "planar_3rpr")
        ax.add_patch(self.platform)
        self.circle = Circle((0, 0), max(prob.clearance, 1e-9), fill=False, lw=1.6, zorder=9)
        self.circle.set_visible(prob.clearance > 0 and wp is not None)
        ax.add_patch(self.circle)
        self.trace = ax.plot([], [], color="#1f4fd1", lw=1.8, zorder=6, label="path so far")[0]
        self.tool = ax.plot([], [], "o", color=np.array(TOOL_RGB) / 255, ms=5, zorder=8)[0]
        pts = [base, fr.tool]
        for k in np.linspace(0, len(fr) - 1, min(len(fr), 40)).astype(int):
            pts.append(linkage(mech, fr.poses[k])[1])
        if wp is not None:
            pts.append(np.array(wp.extent).reshape(2, 2).T)
        _fit(ax, np.vstack(pts))
        ax.set_xlabel("x")
        ax.set_ylabel("y")
        ax.set_title("tool: magenta dot; clearance circle R: green, red when violated", fontsize=8)
        ax.legend(loc="upper right", fontsize=7, framealpha=0.8)

    def _static_joint(self) -> None:
        ax, prob, fr = self.ax, self.problem, self.frames
        g = prob.grid
        free2 = prob.free if prob.m == 2 else prob.free.any(axis=tuple(range(2, prob.m)))
        ext = (g.lmin - g.h / 2, g.lmax + g.h / 2, g.lmin - g.h / 2, g.lmax + g.h / 2)
        ax.imshow((~free2).T, origin="lower", extent=ext, cmap="Greys", vmin=0, vmax=1.4,
                  interpolation="nearest", zorder=0)
        ax.plot(*fr.lengths[:, :2].T, color="0.6", lw=0.8, ls="--", zorder=1, label="planned path")
        ax.plot(*fr.lengths[0, :2], "ks", ms=7, zorder=3)
        ax.plot(*fr.lengths[-1, :2], "k*", ms=11, zorder=3)
        self.trace = ax.plot([], [], color="#1f4fd1", lw=1.8, zorder=6, label="path so far")[0]
        self.tool = ax.plot([], [], "o", color=np.array(TOOL_RGB) / 255, ms=7, zorder=8)[0]
        self.rods, self.platform, self.circle = [], None, None
        ax.set_xlabel("l1")
        ax.set_ylabel("l2")
        ax.set_title("the point (magenta) in joint space over B" + ("" if prob.m == 2 else
                     f" (l1, l2; allowed for some l3..l{prob.m})"), fontsize=8)
        ax.set_aspect("equal")
        ax.legend(loc="upper right", fontsize=7, framealpha=0.8)

    def _static_panel(self) -> None:
        fr = self.frames
        colors = [f"C{j % 10}" for j in range(self.problem.m)]
        self.dots_l, self.dots_v = [], []
        for j in range(self.problem.m):
            self.ax_l.plot(fr.t, fr.lengths[:, j], color=colors[j], lw=1.2, label=f"l{j + 1}")
            self.ax_v.plot(fr.t, fr.speeds[:, j], color=colors[j], lw=1.2, drawstyle="steps-post")
            self.dots_l.append(self.ax_l.plot([], [], "o", color=colors[j], ms=4)[0])
            self.dots_v.append(self.ax_v.plot([], [], "o", color=colors[j], ms=4)[0])
        vmax = self.problem.vmax
        for s in (-1, 1):
            self.ax_v.axhline(s * vmax, color="0.4", lw=0.8, ls=":")
        self.cursor = [a.axvline(0, color="0.3", lw=0.8) for a in (self.ax_l, self.ax_v)]
        self.ax_l.set_ylabel("drive length")
        self.ax_v.set_ylabel("drive speed")
        self.ax_v.set_xlabel("time (s)")
        self.ax_l.legend(loc="best", fontsize=7, ncol=min(self.problem.m, 3))
        self.ax_l.tick_params(labelbottom=False)

    def update(self, k: int) -> None:
        fr, prob = self.frames, self.problem
        t = fr.t[k]
        if self.joint:
            pt, trail = fr.lengths[k, :2], fr.lengths[: k + 1, :2]
        else:
            pt, trail = fr.tool[k], fr.tool[: k + 1]
            base, ends, plat = linkage(prob.mechanism, fr.poses[k])
            for rod, a, b in zip(self.rods, base, ends, strict=True):
                rod.set_data([a[0], b[0]], [a[1], b[1]])
            if plat is not None:
                self.platform.set_xy(plat)
            self.circle.center = tuple(pt)
            self.circle.set_edgecolor("#e01010" if fr.violated[k] else "#2a9d3a")
        self.trace.set_data(trail[:, 0], trail[:, 1])
        self.tool.set_data([pt[0]], [pt[1]])
        for j in range(prob.m):
            self.dots_l[j].set_data([t], [fr.lengths[k, j]])
            self.dots_v[j].set_data([t], [fr.speeds[k, j]])
        for c in self.cursor:
            c.set_xdata([t, t])
        lens = ", ".join(f"{v:.3f}" for v in fr.lengths[k])
        extra = ""
        if np.isfinite(fr.clearance[k]):
            extra = f"   clearance {fr.clearance[k]:.4f} (R = {prob.clearance:g})" + ("  VIOLATED" if fr.violated[k] else "")
        self.title.set_text(f"{prob.name}: t = {t:6.2f} s of {fr.duration:.2f} s   lengths ({lens}){extra}")

    def moving(self) -> list:
        """The artists that change from frame to frame (drawn over the static bitmap)."""
        arts = [*self.rods, self.trace, self.tool, *self.dots_l, *self.dots_v, *self.cursor]
        arts += [a for a in (self.platform, self.circle) if a is not None]
        return sorted(arts, key=lambda a: a.get_zorder())  # the order a full draw uses

    def _static(self):
        """The bitmap of everything but the moving artists (drawn once)."""
        if self._background is None:
            for a in self.moving():
                a.set_animated(True)  # a full draw skips them
            self.fig.canvas.draw()
            self._background = self.fig.canvas.copy_from_bbox(self.fig.bbox)
        return self._background

    def draw(self, k: int) -> np.ndarray:
        """Frame ``k`` as an ``(H, W, 3)`` uint8 RGB array."""
        canvas = self.fig.canvas
        background = self._static()
        self.update(k)
        canvas.restore_region(background)
        for a in self.moving():
            if a.get_visible():
                self.fig.draw_artist(a)
        return self.caption(np.asarray(canvas.buffer_rgba())[..., :3])

    def caption(self, img: np.ndarray) -> np.ndarray:
        """A copy of ``img`` with the title text written centred at the top (Pillow)."""
        from PIL import Image, ImageDraw, ImageFont

        if self._font is None:
            from matplotlib import font_manager

            path = font_manager.findfont(self.title.get_fontproperties())
            self._font = ImageFont.truetype(path, max(1, round(self.title.get_fontsize() * self.fig.dpi / 72)))
        pic = Image.fromarray(np.ascontiguousarray(img))
        w, h = pic.size
        ImageDraw.Draw(pic).text((w / 2, h * (1 - 0.98)), self.title.get_text(), fill=(0, 0, 0), font=self._font,
                                 anchor="ma")
        return np.asarray(pic).copy()

    def pixel_of(self, xy) -> tuple[float, float]:
        """(column, row) of a data point of the main view in the image (row 0 at the top)."""
        self.fig.canvas.draw()
        x, y = self.ax.transData.transform(np.asarray(xy, dtype=float))
        return float(x), float(self.fig.canvas.get_width_height()[1] - y)

    def close(self) -> None:
        import matplotlib.pyplot as plt

        plt.close(self.fig)


def _fit(ax, pts: np.ndarray, pad: float = 0.06) -> None:
    lo, hi = np.nanmin(pts, axis=0), np.nanmax(pts, axis=0)
    span = float(np.max(hi - lo)) or 1.0
    ax.set_xlim(lo[0] - pad * span, hi[0] + pad * span)
    ax.set_ylim(lo[1] - pad * span, hi[1] + pad * span)
    ax.set_aspect("equal", adjustable="box")


# --- writing ----------------------------------------------------------------------------------


def _images(renderer: Renderer, ks) -> Iterator[np.ndarray]:
    for k in ks:
        yield renderer.draw(k)


def write_strip(renderer: Renderer, path: Path, count: int = 6, cols: int = 3) -> int:
    """A PNG of ``count`` frames (first = start, last = goal) in a grid of ``cols`` columns."""
    from PIL import Image

    imgs = list(_images(renderer, strip_indices(len(renderer.frames), count)))
    h, w = imgs[0].shape[:2]
    cols = min(cols, len(imgs))
    rows = -(-len(imgs) // cols)
    sheet = np.full((rows * h, cols * w, 3), 255, np.uint8)
    for i, img in enumerate(imgs):
        r, c = divmod(i, cols)
        sheet[r * h:(r + 1) * h, c * w:(c + 1) * w] = img
    Image.fromarray(sheet).save(path, optimize=True)
    return len(imgs)


def animate(problem, traj: Trajectory, out: str | Path, fps: float = 10.0, strip: int = 6,
            dpi: int = 80) -> dict:
    """Write the motion to ``out`` (.gif, .mp4, or .png for a strip of ``strip`` frames)."""
    out = Path(out)
    suffix = out.suffix.lower()
    if suffix not in FORMATS:
        raise TripodError(f"--out {out}: unknown format '{suffix}'; use .gif, .mp4 or .png (a frame strip)")
    if not (math.isfinite(fps) and fps > 0):
        raise TripodError(f"--fps: must be a positive number (got {fps:g})")
    ffmpeg = find_ffmpeg() if suffix == ".mp4" else None
    if suffix == ".mp4" and ffmpeg is None:
        raise TripodError(f"--out {out}: writing MP4 needs ffmpeg, which is not on PATH; write a .gif instead")
    frames = frames_of(problem, traj, fps)
    renderer = Renderer(problem, frames, dpi=dpi)
    out.parent.mkdir(parents=True, exist_ok=True)
    try:
        ks = range(len(frames))
        if suffix == ".gif":
            n = write_gif(_images(renderer, ks), out, fps)
        elif suffix == ".mp4":
            n = write_mp4(_images(renderer, ks), out, fps, ffmpeg)
        else:
            n = write_strip(renderer, out, strip)
    finally:
        renderer.close()
    return {"out": str(out), "frames": n, "duration": frames.duration, "fps": fps,
            "schedule_frames": len(frames), "clearance_violated_frames": int(frames.violated.sum()),
            "min_clearance": float(frames.clearance.min())}


def motion_strip(folder: str | Path, out: str | Path | None = None, count: int = 6, fps: float = 10.0,
                 dpi: int = 60) -> dict:
    """The frame strip of a results folder's best trajectory (lowest objective among the ok
    rows of its first scene), by default ``RESULTS_DIR/figures/motion_strip.png``."""
    from framework.experiment.results import best_rows, load_results, scene_problems

    res = load_results(folder)
    name, _, _ = res.experiments()[0]
    problems = scene_problems(res)
    if name not in problems:
        raise TripodError(f"{res.folder}: cannot rebuild scene '{name}' (its sweep file is not there)")
    best = best_rows(res)
    best = best[best["row_id"].map(lambda r: res.trajectory_path(r).exists())]
    if best.empty:
        raise TripodError(f"{res.folder}: no ok row with a trajectory file in trajectories/")
    row = best.sort_values("objective", kind="stable").iloc[0]
    prob = problems[name]
    traj = check_trajectory(prob, res.trajectory_path(row["row_id"]))
    out = Path(out) if out is not None else res.folder / "figures" / "motion_strip.png"
    info = animate(prob, traj, out, fps=fps, strip=count, dpi=dpi)
    return info | {"row_id": row["row_id"], "seeder": row["seeder"], "pipeline": row["pipeline"]}


