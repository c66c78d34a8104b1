"""What the report draws of a scene, kept inside the results folder so that the folder travels.

``tripod run`` writes, for every experiment (scene and swept values) of the table:

- ``scenes/<digest>.yaml``: the scene file's contents with the swept values applied;
- ``views/<digest>.npz``: a summary of B (block means for m = 3, B itself for m = 2), the
  grid, C0 and CK, the workpiece and the robot at its start pose (``SceneView``);
- ``views/index.json``: experiment name -> those two files.

Files are named by a digest of their contents, so experiments with the same B (a sweep over
drive limits) share one file. ``tripod report`` reads them and never needs the sweep file or
the scene files again; a folder written before has no index and the report falls back to
rebuilding the scenes from the sweep file (docs/look.md).
"""

from __future__ import annotations

import hashlib
import io
import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

from framework.model.workpiece import Workpiece
from framework.space.grid import JointGrid

#: grid points per axis of the B surface (B is averaged over blocks down to about this)
VOLUME_POINTS = 32
INDEX = Path("views") / "index.json"


def block_mean(free: np.ndarray, target: int = VOLUME_POINTS) -> tuple[np.ndarray, int]:
    """B averaged over blocks of ``s`` cells per axis (``s`` so that ``target`` or a few more
    blocks remain; trailing cells that do not fill a block are dropped): the allowed fraction per block."""
    s = max(1, free.shape[0] // target)
    n = free.shape[0] // s
    crop = free[tuple(slice(0, n * s) for _ in range(free.ndim))].astype(np.float32)
    shape = [v for _ in range(free.ndim) for v in (n, s)]
    return crop.reshape(shape).mean(axis=tuple(range(1, 2 * free.ndim, 2))), s


@dataclass
class SceneView:
    """A scene as the report draws it: no B building, no kinematics needed."""

    name: str
    describe: str
    grid: JointGrid
    start_lengths: np.ndarray
    goal_lengths: np.ndarray
    pose_names: tuple[str, ...]
    #: m = 2: B itself; m = 3: the allowed fraction per block of ``block`` cells; else None
    volume: np.ndarray | None
    block: int
    workpiece: Workpiece | None
    #: the robot at C0: base joints (k, 2), the rods' moving ends (k, 2), the platform polygon
    #: (or an empty array), the tool point (2,) and the pose; None without forward kinematics
    robot: dict | None

    @property
    def m(self) -> int:
        return self.grid.m

    @property
    def free(self) -> np.ndarray:
        """B (m = 2 only: the views keep the block means of larger B)."""
        if self.m != 2:
            raise AttributeError("SceneView.free: only kept for m = 2")
        return self.volume.astype(bool)


def view_of(prob) -> SceneView:
    """The view of a Problem (or a SceneView as it is)."""
    if isinstance(prob, SceneView):
        return prob
    volume, block = (prob.free, 1) if prob.m == 2 else block_mean(prob.free) if prob.m == 3 else (None, 1)
    wp = prob.workpiece
    return SceneView(prob.name, prob.mechanism.describe(), prob.grid, np.asarray(prob.start_lengths, float),
                     np.asarray(prob.goal_lengths, float), tuple(prob.mechanism.pose_names or ()), volume,
                     block, wp if wp is not None and wp.A.any() else None, _robot(prob))


def _robot(prob) -> dict | None:
    from framework.model.mechanisms.linkage import linkage

    mech = prob.mechanism
    if not mech.has_fk:
        return None
    try:
        pose = prob.path_poses(np.asarray(prob.start_lengths, float)[None, :])[0]
        base, ends, plat = linkage(mech, pose)
        tool = np.asarray(mech.tool_xy(pose), float)
    except Exception:  # a mechanism without a drawing: the view has no robot
        return None
    if not np.isfinite(pose).all():
        return None
    return {"base": np.asarray(base, float), "ends": np.asarray(ends, float),
            "platform": np.zeros((0, 2)) if plat is None else np.asarray(plat, float), "tool": tool,
            "pose": np.asarray(pose, float)}


# --- storing --------------------------------------------------------------------------------


def _digest(data: bytes) -> str:
    return hashlib.sha1(data).hexdigest()[:16]


def _npz_bytes(v: SceneView) -> bytes:
    g = v.grid
    meta = {"name": v.name, "describe": v.describe, "m": g.m, "lmin": g.lmin, "lmax": g.lmax, "L": g.L,
            "pose_names": list(v.pose_names), "block": v.block,
            "extent": list(v.workpiece.extent) if v.workpiece is not None else None}
    arrays = {"meta": np.array(json.dumps(meta)), "start": v.start_lengths, "goal": v.goal_lengths}
    if v.volume is not None:
        arrays["volume"] = v.volume.astype(np.float32 if v.m == 3 else bool)
    if v.workpiece is not None:
        arrays["A"] = np.asarray(v.workpiece.A, bool)
    for k, a in (v.robot or {}).items():
        arrays[f"robot_{k}"] = a
    buf = io.BytesIO()
    np.savez_compressed(buf, **arrays)
    return buf.getvalue()


def _load_npz(path: Path) -> SceneView:
    with np.load(path, allow_pickle=False) as z:
        meta = json.loads(str(z["meta"]))
        robot = {k[6:]: z[k] for k in z.files if k.startswith("robot_")} or None
        vol = z["volume"] if "volume" in z.files else None
        wp = Workpiece(z["A"], tuple(meta["extent"])) if "A" in z.files else None
        grid = JointGrid(int(meta["m"]), float(meta["lmin"]), float(meta["lmax"]), int(meta["L"]))
        return SceneView(meta["name"], meta["describe"], grid, z["start"], z["goal"], tuple(meta["pose_names"]),
                         vol, int(meta["block"]), wp, robot)


def _put(folder: Path, sub: str, data: bytes, ext: str) -> str:
    name = f"{_digest(data)}{ext}"
    (folder / sub).mkdir(parents=True, exist_ok=True)
    path = folder / sub / name
    if not path.exists():
        path.write_bytes(data)
    return f"{sub}/{name}"


def write_views(folder: str | Path, experiments: dict[str, tuple[dict, object]]) -> Path:
    """Store ``{experiment name: (scene data with swept values applied, Problem)}`` in the
    results folder; one file per distinct scene and per distinct view."""
    folder = Path(folder)
    index: dict[str, dict] = {}
    for name, (data, prob) in experiments.items():
        scene = yaml.safe_dump(data, sort_keys=True).encode()
        index[name] = {"name": prob.name, "scene": _put(folder, "scenes", scene, ".yaml"),
                       "view": _put(folder, "views", _npz_bytes(view_of(prob)), ".npz")}
    path = folder / INDEX
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(index, indent=1, sort_keys=True) + "\n")
    return path


def stored_index(folder: str | Path) -> dict[str, dict]:
    """``views/index.json`` of a results folder ({} when it has none)."""
    path = Path(folder) / INDEX
    if not path.is_file():
        return {}
    try:
        return json.loads(path.read_text())
    except ValueError:
        return {}


def load_views(folder: str | Path) -> dict[str, SceneView]:
    """The stored view of every experiment whose file is there."""
    folder = Path(folder)
    out = {}
    for name, entry in stored_index(folder).items():
        p = folder / entry.get("view", "")
        if p.is_file():
            out[name] = _load_npz(p)
    return out
