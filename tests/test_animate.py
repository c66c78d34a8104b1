"""`tripod animate`: schedule sampling, frame count, start/goal poses in the written frames,
the red clearance circle, and the one-line error for a trajectory that is not the scene's."""

import math
import subprocess
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from PIL import Image, ImageSequence

from framework.cli import main
from framework.model.drives import DriveLimits
from framework.motion.dynamics import polyline_schedule
from framework.motion.trajectory import Trajectory, write_csv
from framework.report import animate as A
from framework.report import frames as F
from framework.report import video as V
from tests.conftest import DEFAULT, SCENES

TWO_ROD = SCENES / "two_rod.yaml"
TABLE1 = SCENES / "table1.yaml"


@pytest.fixture(autouse=True)
def _keep_exit(monkeypatch):
    monkeypatch.setenv("TRIPOD_KEEP_EXIT", "1")  # main() leaves by os._exit once OMPL is loaded


def _wave(problem) -> Trajectory:
    from framework.base.registry import SEEDERS

    res = SEEDERS.make("wave")(problem, 1, np.random.default_rng(0))
    return res.trajectories[0]


@pytest.fixture(scope="module")
def two_rod_24():
    from framework.problem import load_problem

    return load_problem(TWO_ROD, L=24)


@pytest.fixture(scope="module")
def table1_problem():
    from framework.problem import load_problem

    return load_problem(TABLE1, L=50)


def _tool_pixel(img: np.ndarray) -> tuple[float, float]:
    """Centroid (column, row) of the tool marker's colour."""
    a = img.astype(int)
    r, g, b = a[..., 0], a[..., 1], a[..., 2]
    mask = (r > 200) & (g < 70) & (b > 200)
    assert mask.sum() >= 4, "tool marker not found"
    rows, cols = np.nonzero(mask)
    return float(cols.mean()), float(rows.mean())


def _gif_frames(path: Path) -> list[np.ndarray]:
    with Image.open(path) as im:
        return [np.asarray(f.convert("RGB")) for f in ImageSequence.Iterator(im)]


# --- the schedule --------------------------------------------------------------------------


def test_frame_count_rounding():
    assert F.frame_count(2.0, 10) == 21  # t = 0, 0.1, ..., 2.0
    assert F.frame_count(2.05, 10) == 22  # ..., 2.0, then the goal at 2.05
    assert F.frame_count(0.3, 10) == 4  # 0.3 * 10 is 3.0000000000000004 in floats
    assert F.frame_count(0.0, 10) == 1


def test_paper_schedule_by_hand():
    L = np.array([[0.0, 0.0], [1.0, 0.5], [1.0, 0.5], [1.0, 2.0]])  # a repeated point lasts 0 s
    s = polyline_schedule(L, DriveLimits(0.5), rate=2.0)
    # segment 1 lasts 1/0.5 = 2 s, segment 2 lasts 1.5/0.5 = 3 s: T = 5 s, 11 frames
    assert len(s) == 11 and s["t"].iloc[-1] == pytest.approx(5.0)
    row = s[np.isclose(s["t"], 1.0)].iloc[0]
    assert (row["l1"], row["l2"]) == pytest.approx((0.5, 0.25))
    assert (row["v1"], row["v2"]) == pytest.approx((0.5, 0.25))
    row = s[np.isclose(s["t"], 3.5)].iloc[0]
    assert (row["l1"], row["l2"]) == pytest.approx((1.0, 1.25))
    assert (row["v1"], row["v2"]) == pytest.approx((0.0, 0.5))
    assert s[["v1", "v2"]].iloc[-1].tolist() == [0.0, 0.0]
    assert np.abs(s[["v1", "v2"]].to_numpy()).max() <= 0.5 + 1e-12
    assert {"a1", "a2"} <= set(s.columns)  # the paper's model: no acceleration limit to hold


def test_paper_schedule_lasts_the_trajectorys_duration(default_problem_24):
    traj = _wave(default_problem_24)
    T = default_problem_24.evaluate(traj, continuous=False)["duration"]  # eq. 1: S_inf / vmax
    s = F.schedule_of(default_problem_24, traj, 3.0)
    assert s["t"].iloc[-1] == pytest.approx(T)
    assert len(s) == F.frame_count(T, 3.0) == math.ceil(T * 3.0 - 1e-9) + 1


def test_schedule_of_contract(default_problem_24):
    """What the animation needs of the schedule (the paper's now, the drives' later): rows at
    k / rate from C0, a last row at CK, drive speeds within vmax."""
    traj = _wave(default_problem_24)
    s = F.schedule_of(default_problem_24, traj, 3.0)
    t = s["t"].to_numpy()
    assert t[0] == 0 and np.allclose(np.diff(t)[:-1], 1 / 3.0) and 0 < t[-1] - t[-2] <= 1 / 3.0 + 1e-12
    assert len(s) == F.frame_count(t[-1], 3.0)
    assert np.allclose(s[["l1", "l2", "l3"]].iloc[0], traj.lengths[0])
    assert np.allclose(s[["l1", "l2", "l3"]].iloc[-1], traj.lengths[-1])
    assert np.abs(s[["v1", "v2", "v3"]].to_numpy()).max() <= default_problem_24.vmax * (1 + 1e-9)


# --- the frames ------------------------------------------------------------------------------


@pytest.mark.parametrize("which", ["default", "two_rod"])
def test_gif_frames_start_and_goal(which, default_problem_24, two_rod_24, tmp_path):
    prob = default_problem_24 if which == "default" else two_rod_24
    traj = _wave(prob)
    fps = 0.7
    out = tmp_path / "m.gif"
    res = A.animate(prob, traj, out, fps=fps, dpi=60)
    T = F.schedule_of(prob, traj, fps)["t"].iloc[-1]
    assert T > 0 and res["duration"] == pytest.approx(T)
    frames = _gif_frames(out)
    assert len(frames) == res["frames"] == F.frame_count(T, fps)
    # where start and goal poses are drawn, from their own forward kinematics
    ends = prob.path_poses(np.vstack([prob.start_lengths, prob.goal_lengths]))
    xy = prob.mechanism.tool_xy(ends)
    r = A.Renderer(prob, F.frames_of(prob, traj, fps), dpi=60)
    try:
        want0, want1 = r.pixel_of(xy[0]), r.pixel_of(xy[1])
    finally:
        r.close()
    assert np.hypot(*np.subtract(want0, want1)) > 10  # the test can tell them apart
    assert np.allclose(_tool_pixel(frames[0]), want0, atol=1.5)
    assert np.allclose(_tool_pixel(frames[-1]), want1, atol=1.5)


def test_frame_state_follows_the_kinematics(two_rod_24):
    traj = _wave(two_rod_24)
    fr = F.frames_of(two_rod_24, traj, 2.0)
    assert np.allclose(two_rod_24.mechanism.ik(fr.poses), fr.lengths, atol=1e-9)  # every frame
    assert np.allclose(fr.lengths[0], two_rod_24.start_lengths)
    assert np.allclose(fr.lengths[-1], two_rod_24.goal_lengths)


def test_joint_space_point_moves_in_joint_space(table1_problem, tmp_path):
    prob = table1_problem
    traj = _wave(prob)
    fr = F.frames_of(prob, traj, 0.25)
    assert fr.poses is None
    assert np.allclose(fr.lengths[0], prob.start_lengths) and np.allclose(fr.lengths[-1], prob.goal_lengths)
    out = tmp_path / "j.gif"
    A.animate(prob, traj, out, fps=0.25, dpi=60)
    frames = _gif_frames(out)
    assert len(frames) == len(fr) == F.frame_count(fr.duration, 0.25) > 2
    r = A.Renderer(prob, fr, dpi=60)
    try:
        want0, want1 = r.pixel_of(prob.start_lengths), r.pixel_of(prob.goal_lengths)
    finally:
        r.close()
    assert np.allclose(_tool_pixel(frames[0]), want0, atol=1.5)
    assert np.allclose(_tool_pixel(frames[-1]), want1, atol=1.5)


def test_clearance_circle_turns_red(default_problem_24):
    """The straight joint-space line from C0 to CK crosses the workpiece."""
    prob = default_problem_24
    traj = Trajectory(np.vstack([prob.start_lengths, prob.goal_lengths]))
    fr = F.frames_of(prob, traj, 4.0)
    assert fr.violated.any() and not fr.violated[0]
    assert np.array_equal(fr.violated, fr.clearance < prob.clearance)
    bad, good = int(np.argmax(fr.violated)), 0
    r = A.Renderer(prob, fr, dpi=60)
    try:
        red = [(np.abs(r.draw(k).astype(int) - (224, 16, 16)).sum(axis=-1) < 40).sum() for k in (bad, good)]
    finally:
        r.close()
    assert red[0] > 5 and red[1] == 0


def test_png_strip_and_mp4(default_problem_24, tmp_path):
    prob = default_problem_24
    traj = _wave(prob)
    res = A.animate(prob, traj, tmp_path / "s.png", fps=2.0, strip=4, dpi=40)
    with Image.open(tmp_path / "s.png") as im:
        w, h = im.size
    assert res["frames"] == 4 and w > h  # 3 columns, 2 rows
    if V.find_ffmpeg() is None:
        pytest.skip("no ffmpeg")
    res = A.animate(prob, traj, tmp_path / "m.mp4", fps=1.0, dpi=40)
    probe = subprocess.run(["ffprobe", "-v", "error", "-count_frames", "-select_streams", "v:0",
                            "-show_entries", "stream=nb_read_frames", "-of", "csv=p=0", str(tmp_path / "m.mp4")],
                           capture_output=True, text=True, check=True)
    assert int(probe.stdout.strip()) == res["frames"] == F.frame_count(res["duration"], 1.0)


# --- bad input ------------------------------------------------------------------------------


def _fails(capsys, argv, *words):
    code = main(argv)
    _, err = capsys.readouterr()
    lines = [ln for ln in err.strip().splitlines() if ln]
    assert code == 2 and len(lines) == 1 and "Traceback" not in err, err
    for w in words:
        assert w in lines[0], lines[0]


@pytest.fixture()
def good_csv(default_problem_24, tmp_path):
    traj = _wave(default_problem_24)
    path = tmp_path / "t.csv"
    write_csv(traj, path)
    return path


def test_cli_writes_gif(capsys, good_csv, tmp_path):
    out = tmp_path / "m.gif"
    assert main(["animate", str(DEFAULT), str(good_csv), "--L", "24", "--fps", "1", "--out", str(out)]) == 0
    assert "frames" in capsys.readouterr().out and out.exists()


@pytest.mark.parametrize("case, words", [
    ("wrong_m", ["2 drives", "has 3"]),
    ("not_at_goal", ["not the scene's CK"]),
    ("not_at_start", ["not the scene's C0"]),
    ("outside_limits", ["outside the drive limits", "l2"]),
    ("bad_format", ["unknown format", ".gif"]),
    ("no_ffmpeg", ["ffmpeg"]),
])
def test_trajectory_not_of_the_scene(case, words, capsys, good_csv, tmp_path, monkeypatch):
    df = pd.read_csv(good_csv)
    out = tmp_path / "m.gif"
    if case == "wrong_m":
        df = df[["l1", "l2"]]
    elif case == "not_at_goal":
        df = df.iloc[:-1]
    elif case == "not_at_start":
        df = df.iloc[1:]
    elif case == "outside_limits":
        df = df[["l1", "l2", "l3"]].copy()
        df.loc[len(df) // 2, "l2"] = 1.5  # lmax is 1.3
    elif case == "bad_format":
        out = tmp_path / "m.avi"
    else:
        monkeypatch.setattr(A, "find_ffmpeg", lambda: None)
        out = tmp_path / "m.mp4"
    df.to_csv(good_csv, index=False)
    _fails(capsys, ["animate", str(DEFAULT), str(good_csv), "--L", "24", "--out", str(out)], *words)
    assert not out.exists()


def test_motion_strip_of_a_results_folder(tmp_path, tiny_results):
    """The README's strip: the best ok row of a results folder, first frame at C0, last at CK."""
    paper = tiny_results
    out = tmp_path / "strip.png"
    info = A.motion_strip(paper, out, count=3, dpi=30)
    df = pd.read_parquet(paper / "results.parquet")
    ok = df[df["status"] == "ok"]
    assert info["frames"] == 3 and out.exists()
    assert df.set_index("row_id").loc[info["row_id"], "objective"] == ok["objective"].min()


@pytest.mark.parametrize("which", ["default", "two_rod"])
def test_blitted_frames_equal_full_redraws(which, default_problem_24, two_rod_24):
    """Each frame drawn over the kept static bitmap is the frame a full redraw gives."""
    prob = default_problem_24 if which == "default" else two_rod_24
    fr = F.frames_of(prob, _wave(prob), 2.0)
    r = A.Renderer(prob, fr, dpi=50)
    try:
        ks = [0, len(fr) // 2, len(fr) - 1]
        fast = [r.draw(k) for k in ks]
        for a in r.moving():
            a.set_animated(False)
        full = []
        for k in ks:
            r.update(k)
            r.fig.canvas.draw()
            full.append(r.caption(np.asarray(r.fig.canvas.buffer_rgba())[..., :3]))
    finally:
        r.close()
    assert not np.array_equal(fast[0], fast[-1])  # the frames differ: something moves
    assert (fast[0][: fast[0].shape[0] // 20] < 100).all(axis=-1).sum() > 50  # the title is written
    for a, b in zip(fast, full, strict=True):  # moving artists are drawn over the legend: a few pixels
        assert (np.abs(a.astype(int) - b).max(axis=-1) > 8).mean() < 1e-2
