"""`tripod grid` / `tripod check` and the one-line error every bad input gets."""

import json
from pathlib import Path

import numpy as np
import pytest
import yaml

from framework.cli import main
from tests.conftest import DEFAULT, TWO_LINK


def _scene(tmp_path: Path, **changes) -> Path:
    data = yaml.safe_load(DEFAULT.read_text())
    data["grid"] = {"L": 16}
    for key, value in changes.items():
        node = data
        *parents, last = key.split(".")
        for p in parents:
            node = node.setdefault(p, {})
        if value is None:
            node.pop(last, None)
        else:
            node[last] = value
    p = tmp_path / "scene.yaml"
    p.write_text(yaml.safe_dump(data))
    return p


def _fails(capsys, argv, *words):
    code = main(argv)
    out, err = capsys.readouterr()
    assert code != 0
    lines = [ln for ln in err.strip().splitlines() if ln]
    assert len(lines) == 1, err
    assert "Traceback" not in err
    for w in words:
        assert w in lines[0], lines[0]
    return lines[0]


def test_grid_json(capsys, tmp_path):
    out = tmp_path / "B.npz"
    assert main(["grid", str(DEFAULT), "--L", "16", "--json", "--out", str(out)]) == 0
    st = json.loads(capsys.readouterr().out)
    for key in ("cells", "allowed_fraction", "build_seconds", "cached", "poses_0", "poses_1", "poses_2plus"):
        assert key in st
    assert st["cells"] == 17**3
    z = np.load(out)
    assert z["B"].shape == (17, 17, 17) and set(np.unique(z["B"])) <= {0, 1}
    assert abs((z["B"] == 0).mean() - st["allowed_fraction"]) < 1e-12
    # a second run is a load
    assert main(["grid", str(DEFAULT), "--L", "16", "--json"]) == 0
    st2 = json.loads(capsys.readouterr().out)
    assert st2["cached"] and st2["build_seconds"] == 0.0
    assert main(["grid", str(DEFAULT), "--L", "16", "--json", "--no-cache"]) == 0
    assert not json.loads(capsys.readouterr().out)["cached"]


def test_check_wave_path(capsys, tmp_path, two_link_problem):
    from framework.motion.trajectory import write_csv
    from seeders.wave import descend

    p = two_link_problem
    path = tmp_path / "t.csv"
    write_csv(p.trajectory(descend(p, np.random.default_rng(1))), path)
    assert main(["check", str(TWO_LINK), str(path), "--json"]) == 0
    ev = json.loads(capsys.readouterr().out)
    assert ev["segment_safe"] and ev["point_safe"]
    assert ev["chebyshev_length"] == ev["lower_bound"] == p.lower_bound and ev["gap"] == 0.0
    for key in ("euclidean_length", "objective"):
        assert key in ev


def test_check_reports_unsafe_straight_line(capsys, tmp_path, two_link_problem):
    p = two_link_problem
    path = tmp_path / "line.csv"
    path.write_text(f"l1,l2\n{p.start_lengths[0]},{p.start_lengths[1]}\n60,70\n{p.goal_lengths[0]},{p.goal_lengths[1]}\n")
    assert main(["check", str(TWO_LINK), str(path), "--json"]) == 1
    ev = json.loads(capsys.readouterr().out)
    assert ev["point_safe"] is False  # (60, 70) is the disc's centre
    assert ev["failed"] == ["point_safe", "segment_safe"]


@pytest.mark.parametrize(
    "changes, words",
    [
        ({"clearence": 0.03}, ["unknown key 'clearence'", "did you mean 'clearance'"]),
        ({"mechanism.kind": "planar_3rrp"}, ["unknown mechanism kind 'planar_3rrp'", "did you mean 'planar_3rpr'"]),
        ({"mechanism.lmin": 1.5}, ["lmin must be < lmax"]),
        ({"grid.L": 1}, ["grid.L", "greater than or equal to 2"]),
        ({"start": {"pose": [-0.35, 0.0, 95]}}, ["start.pose", "phi above phi_range", "by 5"]),
        ({"goal": {"pose": [0.0, 0.0, 50]}}, ["goal.pose", "too close to the workpiece"]),
        ({"start": {"pose": [-0.35, 0.0, 2]}}, ["start.pose", "aspect margin"]),
        ({"start": {"pose": [-0.9, 0.6, 40]}}, ["start.pose", "rod length"]),
        ({"start": {"lengths": [0.1, 1.0, 1.0]}}, ["start.lengths", "drive 1", "outside"]),
        ({"workpiece.shapes": None, "workpiece.file": "missing.png"}, ["workpiece.file", "not found"]),
    ],
)
def test_bad_scene_gets_one_line(capsys, tmp_path, changes, words):
    scene = _scene(tmp_path, **changes)
    out = tmp_path / "B.npz"
    _fails(capsys, ["grid", str(scene), "--out", str(out)], *words)
    assert not out.exists()


def test_corrupt_and_wrong_shaped_workpiece(capsys, tmp_path):
    (tmp_path / "part.png").write_bytes(b"\x89PNG\r\n\x1a\n garbage")
    scene = _scene(tmp_path, **{"workpiece.shapes": None, "workpiece.file": "part.png"})
    _fails(capsys, ["grid", str(scene)], "workpiece.file", "cannot read")
    np.save(tmp_path / "part.npy", np.zeros((10, 12)))
    scene = _scene(tmp_path, **{"workpiece.shapes": None, "workpiece.file": "part.npy", "workpiece.size": [256, 256]})
    _fails(capsys, ["grid", str(scene)], "10x12 pixels", "256x256")
    np.save(tmp_path / "part.npy", np.zeros(10))
    scene = _scene(tmp_path, **{"workpiece.shapes": None, "workpiece.file": "part.npy", "workpiece.size": None})
    _fails(capsys, ["grid", str(scene)], "2-D matrix")


def test_start_and_goal_in_different_components(capsys, tmp_path):
    data = yaml.safe_load(TWO_LINK.read_text())
    data["forbidden"]["shapes"].append({"rect": [50, 52, 0, 100]})  # a wall across the grid
    scene = tmp_path / "walled.yaml"
    scene.write_text(yaml.safe_dump(data))
    traj = tmp_path / "t.csv"
    traj.write_text("l1,l2\n10,20\n70,35\n")
    _fails(capsys, ["check", str(scene), str(traj)], "different components")


def test_bad_trajectory_csv(capsys, tmp_path):
    bad = tmp_path / "bad.csv"
    bad.write_text("l1,x\n1,2\n")
    _fails(capsys, ["check", str(TWO_LINK), str(bad)], "missing column", "l2")
    bad.write_text("l1,l2\n1,2\nnan,3\n")
    _fails(capsys, ["check", str(TWO_LINK), str(bad)], "NaN")


def test_joint_space_forbidden_file_wrong_shape(capsys, tmp_path):
    np.save(tmp_path / "blocked.npy", np.zeros((50, 50)))
    data = yaml.safe_load(TWO_LINK.read_text())
    data["forbidden"] = {"file": "blocked.npy"}
    scene = tmp_path / "js.yaml"
    scene.write_text(yaml.safe_dump(data))
    _fails(capsys, ["grid", str(scene)], "forbidden.file", "(101, 101)")


def test_bad_yaml_syntax(capsys, tmp_path):
    p = tmp_path / "broken.yaml"
    p.write_text("mechanism: {kind: planar_3rpr\ngrid: [\n")
    _fails(capsys, ["grid", str(p)], "not valid YAML")
