"""The sidecar ``TRAJ.meta.json`` beside every trajectory CSV tripod writes.

A trajectory CSV holds joint lengths and grid indices but not the grid they were planned
on: the same file can be segment-safe at one ``L`` and not at another. The sidecar records
``L``, ``scene_sha256`` (sha256 of the validated scene model dumped as sorted JSON, with
``grid.L`` left out, so a run with ``--L`` has the scene's digest) and ``safety`` (``grid`` or
``certified``, docs/certified.md). Commands that read a trajectory warn when they run it on
another ``L``, scene or safety; a CSV without a sidecar gets no warning.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

SIDECAR_KEYS = ("L", "scene_sha256", "safety")


def meta_path(traj_path: str | Path) -> Path:
    """``dir/TRAJ.csv`` -> ``dir/TRAJ.meta.json``."""
    p = Path(traj_path)
    return p.with_name(p.stem + ".meta.json")


def scene_sha256(spec) -> str:
    """sha256 of the scene model (a ``SceneSpec``) as sorted JSON, without ``grid.L``."""
    data = spec.model_dump(mode="json")
    grid = dict(data.get("grid") or {})
    grid.pop("L", None)
    data["grid"] = grid
    text = json.dumps(data, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()


def scene_meta(spec, L: int) -> dict:
    """The sidecar of a trajectory planned on ``spec`` at resolution ``L``."""
    return {"L": int(L), "scene_sha256": scene_sha256(spec), "safety": str(spec.safety)}


def write_meta(traj_path: str | Path, meta: dict) -> Path:
    out = meta_path(traj_path)
    out.write_text(json.dumps({k: meta[k] for k in SIDECAR_KEYS}, indent=1) + "\n")
    return out


def read_meta(traj_path: str | Path) -> dict | None:
    """The sidecar's keys, or None when there is none or it is not a sidecar of ours."""
    p = meta_path(traj_path)
    try:
        data = json.loads(p.read_text())
    except (OSError, ValueError):
        return None
    return data if isinstance(data, dict) and all(k in data for k in SIDECAR_KEYS) else None


def mismatches(traj_path: str | Path, now: dict) -> list[str]:
    """One warning line per sidecar key that differs from ``now`` (empty without a sidecar)."""
    old = read_meta(traj_path)
    if old is None:
        return []
    name = meta_path(traj_path).name
    out = []
    if old["L"] != now["L"]:
        out.append(f"{traj_path} was written at L={old['L']} ({name}); this run uses L={now['L']}: "
                   "its safety and gap are for another grid")
    if old["scene_sha256"] != now["scene_sha256"]:
        out.append(f"{traj_path} was written for another scene ({name}: scene_sha256 "
                   f"{str(old['scene_sha256'])[:12]}..., this scene {now['scene_sha256'][:12]}...)")
    if old["safety"] != now["safety"]:
        out.append(f"{traj_path} was written with safety: {old['safety']} ({name}); this run uses "
                   f"safety: {now['safety']}")
    return out


__all__ = ["SIDECAR_KEYS", "meta_path", "mismatches", "read_meta", "scene_meta", "scene_sha256", "write_meta"]
