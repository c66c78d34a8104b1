"""``gcs``: Drake's Graphs of Convex Sets over a box cover of B, as a peer (docs/gcs.md).

B is covered by disjoint greedy boxes of allowed cells (``framework.space.boxes.box_cover``); two
boxes are joined when they share a face of positive (m - 1)-dimensional measure (an edge or a
corner is not a join). ``GcsTrajectoryOptimization.SolvePath`` (convex relaxation, then
rounding; Clarabel unless MOSEK is licensed) finds one straight segment per box under the
paper's objective F = S_inf + alpha S_2 (``framework.planning.gcs_programs``). Its path is returned as it
comes (off the grid), scored like the OMPL peers: same B, objective, exact segment check and
bound.

Each run is a child process (``framework.base.isolation``: its own process group, stopped in
``finally`` and killed when the parent dies). The cover and the program are built there, and
the solve gets ``time_limit`` seconds from its start; a child still solving then is stopped
and the run returns nothing, with the reason. Runs are not deterministic (wall-time budget).
"""

from __future__ import annotations

import os
import pickle
import subprocess
import sys
import tempfile
import time
from typing import Annotated

import numpy as np
from pydantic import Field

from framework.base import isolation
from framework.base.params import Params
from framework.motion.trajectory import Trajectory
from framework.planning.gcs_programs import INSTALL_HINT, Units, solve_full
from framework.planning.seeder import Seeder, SeederSpecs, SeedResult
from framework.problem import Problem
from framework.space.boxes import box_cover, box_joins
from framework.space.safety import path_safety


def _child_main() -> None:
    """A run's child: ``argv = [job.pkl, result.pkl]``; builds the cover and the program,
    touches ``result.pkl.solving`` when the solve starts, writes the answer."""
    inp, out = sys.argv[1], sys.argv[2]
    isolation.die_with_parent(int(sys.argv[3]))
    with open(inp, "rb") as f:
        payload = pickle.load(f)
    try:
        free = np.unpackbits(payload["bits"], count=int(np.prod(payload["shape"]))).astype(bool)
        free = free.reshape(payload["shape"])
        t0 = time.perf_counter()
        boxes = box_cover(free, disjoint=True)
        pairs, _, _ = box_joins(boxes)
        cover_s = time.perf_counter() - t0
        sol = solve_full(boxes, pairs, payload["start"], payload["goal"], payload["units"],
                         max_rounded_paths=payload["max_rounded_paths"],
                         rounding_seed=payload["seed"], on_setup=lambda: open(out + ".solving", "w").close())
        res = {"points": sol.points, "message": sol.message, "cost": sol.cost, "solver": sol.solver,
               "sequence": sol.sequence, "info": {**sol.info, "cover_seconds": cover_s}}
    except Exception as e:  # noqa: BLE001 - every failure is reported to the parent
        res = {"points": None, "message": f"{type(e).__name__}: {e}", "info": {}}
    with open(out + ".part", "wb") as f:
        pickle.dump(res, f)
    os.replace(out + ".part", out)
    sys.stdout.flush()
    os._exit(0)


def run_child(payload: dict, time_limit: float, setup_timeout: float) -> dict:
    """One run in a fresh ``python`` process, killed ``time_limit`` s into its solve (or
    ``setup_timeout`` s after its start while it is still setting up)."""
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([root, *filter(None, [env.get("PYTHONPATH")])])
    with tempfile.TemporaryDirectory(prefix="tripod-gcs-") as tmp:
        inp, out, log = (os.path.join(tmp, n) for n in ("job.pkl", "res.pkl", "log.txt"))
        with open(inp, "wb") as f:
            pickle.dump(payload, f)
        t0 = time.monotonic()
        cmd = [sys.executable, "-c", "import seeders.gcs as m; m._child_main()", inp, out, str(os.getpid())]
        with open(log, "wb") as logf:
            proc = isolation.spawn(cmd, stdin=subprocess.DEVNULL, stdout=logf, stderr=subprocess.STDOUT, env=env)
            solving_at = None
            try:
                while proc.poll() is None:
                    now = time.monotonic()
                    if solving_at is None and os.path.exists(out + ".solving"):
                        solving_at = now
                    if (now - solving_at > time_limit) if solving_at is not None else (now - t0 > setup_timeout):
                        break
                    time.sleep(0.01)
            finally:
                isolation.stop(proc, grace=0.5)
        seconds = time.monotonic() - t0
        if os.path.exists(out):
            with open(out, "rb") as f:
                res = pickle.load(f)
        elif solving_at is not None and (proc.returncode is None or proc.returncode < 0):
            res = {"points": None, "timeout": True, "message": f"no answer within the time limit of {time_limit:g} s"}
        else:
            with open(log, "rb") as f:
                tail = f.read()[-1500:].decode(errors="replace").strip()
            killed = proc.returncode is None or proc.returncode < 0
            what = f"stopped after {setup_timeout:g} s of setup" if killed else f"exit code {proc.returncode}"
            res = {"points": None, "message": f"the GCS child process failed ({what}): {tail}"}
    res.setdefault("info", {})
    res["seconds"] = seconds
    return res


class GcsSeeder(Seeder):
    """Drake GCS (relaxation + rounding) over a greedy box cover of B, as a peer.

    Parameters
    ----------
    time_limit: seconds of solving per run (the child is terminated then).
    max_rounded_paths: paths Drake rounds from the relaxation.
    setup_timeout: seconds allowed for the child's start, the cover and the program.
    """

    name = "gcs"
    specs = SeederSpecs(on_grid=False, deterministic=False, anytime=False)
    requires = ("pydrake",)
    install = INSTALL_HINT

    class Params(Params):
        time_limit: Annotated[float, Field(gt=0, allow_inf_nan=False)] = 60.0
        max_rounded_paths: Annotated[int, Field(ge=1)] = 10
        setup_timeout: Annotated[float, Field(gt=0, allow_inf_nan=False)] | None = None

    def setup(self) -> None:
        if self.setup_timeout is None:
            self.setup_timeout = self.time_limit * 3 + 120


    def seed(self, problem: Problem, n: int, rng: np.random.Generator) -> SeedResult:
        free = np.ascontiguousarray(problem.free, dtype=bool)
        base = {"bits": np.packbits(free.ravel()), "shape": free.shape,
                "start": np.array(problem.start, float), "goal": np.array(problem.goal, float),
                "units": Units(problem.grid.h, problem.vmax, problem.alpha),
                "max_rounded_paths": self.max_rounded_paths}
        trajs, runs, reasons = [], [], []
        for seed in rng.integers(0, 2**31 - 1, size=max(n, 0)):
            res = run_child({**base, "seed": int(seed)}, self.time_limit, self.setup_timeout)
            run = {"seed": int(seed), "seconds": res["seconds"], "message": res.get("message", ""),
                   "cost": res.get("cost"), "solver": res.get("solver", ""), **res.get("info", {})}
            runs.append(run)
            pts = res.get("points")
            if pts is None:
                reasons.append(res.get("message") or "no path")
                continue
            pt_ok, seg_ok = path_safety(free, pts)
            run["unsafe_segments"] = int((~seg_ok).sum() + (~pt_ok).sum())
            run["boxes_on_path"] = len(res.get("sequence", []))
            trajs.append(Trajectory(problem.grid.lengths(pts)))
        reason = ""
        if len(trajs) < n:
            reason = f"gcs: {len(trajs)} of {n} runs returned a path ({reasons[0] if reasons else 'no run'})"
        info = {"time_limit": self.time_limit, "runs": runs,
                "unsafe": sum(1 for r in runs if r.get("unsafe_segments"))}
        return SeedResult(trajs, attempts=len(runs), failures=len(runs) - len(trajs), reason=reason,
                          deterministic=False, info=info)
