"""Random 3-RPR scenes for measurements on scenes the project has not seen.

    python tests/random_scenes.py OUTDIR [--n 6] [--seed 0] [--safety grid|certified|mixed]
    python tests/bench_dynamics.py --scenes OUTDIR/*.yaml --pipelines clear+fir+casadi_time

Each scene has a random mechanism (platform angle and radius, rod range, Jacobian margin, phi
range), one to three obstacles (rectangles and discs), a random clearance, resolution and
drive limits (vmax, amax, and a jerk limit in about a third of them), and random start and goal
poses whose cells are allowed and connected. Written as YAML scene files (the format of
experiments/scenes/), reproducible from ``--seed``.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import yaml

from framework.base.errors import TripodError


def _round(x: float, nd: int = 3) -> float:
    return float(round(float(x), nd))


def random_scene(rng: np.random.Generator, safety: str = "grid") -> dict:
    """A scene mapping without start and goal (``with_ends`` adds them)."""
    lmin = rng.uniform(0.2, 0.32)
    shapes = []
    for _ in range(int(rng.integers(1, 4))):
        cx, cy = rng.uniform(-0.3, 0.3, 2)
        if rng.random() < 0.5:
            w, h = rng.uniform(0.05, 0.2, 2)
            shapes.append({"rect": [_round(cx - w / 2), _round(cx + w / 2), _round(cy - h / 2), _round(cy + h / 2)]})
        else:
            shapes.append({"disc": [_round(cx), _round(cy), _round(rng.uniform(0.04, 0.1))]})
    drives: dict = {"amax": float(rng.choice([0.1, 0.3, 0.5, 1.0]))}
    if rng.random() < 0.35:
        drives["jmax"] = float(rng.choice([1.0, 5.0]))
    lo = float(rng.choice([-20.0, 0.0]))
    return {
        "mechanism": {"kind": "planar_3rpr", "theta": _round(rng.uniform(0.6, 1.0)), "r": _round(rng.uniform(0.25, 0.42)),
                      "lmin": _round(lmin), "lmax": _round(lmin + rng.uniform(0.85, 1.1)),
                      "jmin": _round(rng.uniform(0.2, 0.5)), "aspect": 1, "phi_range": [lo, lo + 90.0]},
        "workpiece": {"extent": [-0.65, 0.65, -0.65, 0.65], "size": [220, 220], "shapes": shapes},
        "clearance": _round(rng.uniform(0.015, 0.035)),
        "grid": {"L": int(rng.choice([64, 96, 128]))},
        "safety": safety,
        "alpha": 0.001,
        "vmax": _round(rng.uniform(0.05, 0.12)),
        "drives": drives,
    }


def with_ends(rng: np.random.Generator, scene: dict, tries: int = 60) -> dict | None:
    """``scene`` with random start and goal poses, at least a third of the workspace apart,
    whose cells are allowed and connected at the scene's resolution; None when none found."""
    from framework.problem import build_problem
    from framework.problem.endpoints import require_connected_ends
    from framework.problem.scene import parse_scene

    lo, hi = scene["mechanism"]["phi_range"]
    for _ in range(tries):
        a, b = rng.uniform(-0.4, 0.4, 2), rng.uniform(-0.4, 0.4, 2)
        if np.linalg.norm(a - b) < 0.3:
            continue
        trial = {**scene,
                 "start": {"pose": [_round(a[0]), _round(a[1]), _round(rng.uniform(lo + 5, hi - 5), 1)]},
                 "goal": {"pose": [_round(b[0]), _round(b[1]), _round(rng.uniform(lo + 5, hi - 5), 1)]}}
        try:
            prob = build_problem(parse_scene(trial), use_cache=False)
            prob.require_reachable()
            require_connected_ends(prob)
            return trial
        except TripodError:  # an end outside the workspace, in a forbidden cell or cut off
            continue
    return None


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out", type=Path)
    ap.add_argument("--n", type=int, default=6)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--safety", choices=["grid", "certified", "mixed"], default="mixed")
    args = ap.parse_args()
    rng = np.random.default_rng(args.seed)
    args.out.mkdir(parents=True, exist_ok=True)
    k = 0
    while k < args.n:
        safety = args.safety if args.safety != "mixed" else ("certified" if k % 2 else "grid")
        scene = with_ends(rng, random_scene(rng, safety))
        if scene is None:
            continue
        name = f"random_{args.seed}_{k}"
        path = args.out / f"{name}.yaml"
        path.write_text(yaml.safe_dump({"name": name, **scene}, sort_keys=False))
        print(path, scene["grid"]["L"], scene["safety"], scene["drives"])
        k += 1


if __name__ == "__main__":
    main()
