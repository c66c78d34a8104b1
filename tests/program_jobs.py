"""Random machining jobs on random joint-space scenes for the tests of framework/program."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import yaml

from framework.motion.profiles import rest_to_rest_time
from framework.problem.build import build_space
from framework.problem.scene import parse_scene


def random_scene(rng: np.random.Generator, L: int | None = None) -> dict:
    """A two-drive joint-space scene with random limits, obstacles, drives and resolution."""
    lmax = float(rng.uniform(5.0, 20.0))
    shapes = []
    for _ in range(int(rng.integers(1, 4))):
        if rng.random() < 0.5:
            x0, y0 = rng.uniform(0.15, 0.7, 2) * lmax
            w, h = rng.uniform(0.05, 0.2, 2) * lmax
            shapes.append({"rect": [x0, x0 + w, y0, y0 + h]})
        else:
            cx, cy = rng.uniform(0.2, 0.8, 2) * lmax
            shapes.append({"disc": [cx, cy, float(rng.uniform(0.04, 0.12) * lmax)]})
    vmax = float(rng.uniform(0.5, 2.0)) * lmax / 20
    return {"name": "random", "mechanism": {"kind": "joint_space", "m": 2, "lmin": 0.0, "lmax": lmax},
            "forbidden": {"shapes": [{k: [float(x) for x in v] for k, v in s.items()} for s in shapes]},
            "grid": {"L": int(L or rng.choice([24, 32, 40]))},
            "drives": {"vmax": vmax, "amax": float(vmax * rng.uniform(0.5, 3.0))}}


def _free_point(rng, space) -> list[float]:
    """Random lengths whose own cell and its neighbours are allowed."""
    g = space.grid
    while True:
        q = rng.uniform(g.lmin, g.lmax, g.m)
        c = np.rint(g.index(q)).astype(int)
        lo, hi = np.maximum(c - 1, 0), np.minimum(c + 2, space.free.shape)
        if space.free[tuple(slice(a, b) for a, b in zip(lo, hi, strict=True))].all():
            return [round(float(x), 6) for x in q]


def random_problem(seed: int):
    """A random joint-space problem (``random_scene``) with random off-grid requested ends, and
    the generator that made it."""
    from framework.problem import build_problem

    rng = np.random.default_rng(seed)
    scene = random_scene(rng, L=int(rng.choice([16, 24, 31])))
    spec = parse_scene({**scene, "start": {"index": [0, 0]}, "goal": {"index": [0, 0]}})
    space = build_problem(spec, use_cache=False).space
    a, b = _free_point(rng, space), _free_point(rng, space)
    spec = parse_scene({**scene, "start": {"lengths": a}, "goal": {"lengths": b}})
    return build_problem(spec, use_cache=False), rng


def random_job(rng: np.random.Generator, n: int, order: str = "free", home: bool = True,
               L: int | None = None, passes: float = 0.3) -> dict:
    """A job on a random scene: ``n`` stages (dwells, and passes with probability ``passes``,
    reversible at random), durations at least what the drives need."""
    scene = random_scene(rng, L)
    spec = parse_scene({**scene, "start": {"index": [0, 0]}, "goal": {"index": [0, 0]}})
    space = build_space(spec, ".", None, use_cache=False)
    limits = spec.drive_limits()
    stages = []
    for _ in range(n):
        a = _free_point(rng, space)
        b = _free_point(rng, space) if rng.random() < passes else a
        need = float(rest_to_rest_time(float(np.abs(np.subtract(b, a)).max()), limits))
        stages.append({"start": {"lengths": a}, "end": {"lengths": b},
                       "duration": round(need * 1.2 + float(rng.uniform(0.1, 1.0)), 6),
                       "reversible": bool(rng.random() < 0.5)})
    prog: dict = {"order": order, "stages": stages}
    if home:
        prog["home"] = {"lengths": _free_point(rng, space)}
    return {**scene, "program": prog}


def write_job(job: dict, path: Path) -> Path:
    path.write_text(yaml.safe_dump(job, sort_keys=False))
    return path
