"""The OMPL planning jobs, each run in a fresh child process (``run_jobs``).

Three job kinds, each a payload dict with a ``kind``, a ``scene`` (``space.Scene``) and an
OMPL ``seed``:

- ``"roadmap"`` (seeder ``prm``): OMPL's PRM (or PRM*) grown from the main thread with a
  milestone budget; the graph goes back to the parent, which queries it.
- ``"peer"`` (seeders ``ompl_*``): one asymptotically optimal planner with the paper's
  objective and a wall-time budget; its path and best-cost progress go back.
- ``"motions"`` (diagnostics): ``si.checkMotion`` / ``si.isValid`` for given segments and
  points, through the exact validator or OMPL's sampling one.

Each job runs in a fresh ``python`` process: OMPL's RNG is process-global
(``ompl.util.RNG.setSeed`` must precede any planning), so one process per (planner, seed)
makes results independent of whatever the caller ran before. The children are started and
stopped by ``framework.base.isolation`` (own process group, stopped in ``finally`` and on SIGTERM;
a child also dies with its parent). A child ends with ``os._exit`` after writing its result,
so nanobind's leak report at interpreter exit never reaches the user; OMPL's own log goes to
a file that is shown only on failure.
"""

from __future__ import annotations

import math
import os
import pickle
import subprocess
import sys
import tempfile
import time

import numpy as np

from framework.base import isolation
from seeders.ompl.roadmap import connected, edge_weights, planner_graph, shortest_path
from seeders.ompl.space import (
    Scene,
    make_objective,
    make_space_information,
    objective_np,
    set_endpoints,
    state_array,
)

# --- the planning jobs (run inside a child) ---------------------------------------------------


def run_job(job: dict) -> dict:
    """Dispatch one job by its ``kind``: "roadmap" (prm), "peer" (an optimal planner) or
    "motions" (validator diagnostics)."""
    if job["kind"] == "roadmap":
        return _roadmap_job(job)
    if job["kind"] == "peer":
        return _peer_job(job)
    if job["kind"] == "motions":
        return _motions_job(job)
    raise ValueError(f"unknown job kind {job['kind']!r}")


def _setup(job: dict, objective: bool):
    from ompl import base as ob

    scene: Scene = job["scene"]
    free = scene.free()
    space, si, mv = make_space_information(scene, free)
    pdef = ob.ProblemDefinition(si)
    set_endpoints(space, pdef, scene)
    obj = None
    if objective:
        obj = make_objective(si, scene)
        pdef.setOptimizationObjective(obj)
    return scene, space, si, mv, pdef, obj


def _roadmap_job(job: dict) -> dict:
    """Grow OMPL's PRM roadmap from the main thread with a milestone budget.

    ``solve`` is called once with an expired C++ termination condition: that adds the start
    and goal milestones without ever letting PRM's solution thread call into Python. Then
    ``growRoadmapPtc`` and ``expandRoadmapPtc`` alternate (2:1 in milestones, OMPL's own ratio
    is 2:1 in time) under a Python condition that counts milestones, so the roadmap depends
    only on the seed. If start and goal are not connected at ``milestones``, the budget
    doubles up to ``max_milestones``. ``time_limit`` (if given) also stops growth."""
    from ompl import base as ob
    from ompl import geometric as og

    t0 = time.monotonic()
    scene, space, si, mv, pdef, _ = _setup(job, objective=False)
    planner = og.PRMstar(si) if job.get("star") else og.PRM(si)
    if job.get("max_nearest") and not job.get("star"):
        planner.setMaxNearestNeighbors(int(job["max_nearest"]))
    planner.setProblemDefinition(pdef)
    planner.setup()
    planner.solve(ob.timedPlannerTerminationCondition(0.0))
    time_limit = job.get("time_limit")
    st = {"target": 0, "calls": 0, "timed_out": False}
    call_cap = 2000 * int(job["max_milestones"])

    def stop() -> bool:
        st["calls"] += 1
        if time_limit is not None and time.monotonic() - t0 > time_limit:
            st["timed_out"] = True
            return True
        return planner.milestoneCount() >= st["target"] or st["calls"] > call_cap

    ptc = ob.PlannerTerminationCondition(stop)
    chunk = max(1, int(job.get("chunk", 50)))
    total = int(job["milestones"])
    rounds = 0
    while True:
        while planner.milestoneCount() < total and not st["timed_out"] and st["calls"] <= call_cap:
            st["target"] = min(planner.milestoneCount() + 2 * chunk, total)
            planner.growRoadmapPtc(ptc)
            st["target"] = min(planner.milestoneCount() + chunk, total)
            planner.expandRoadmapPtc(ptc)
        rounds += 1
        V, E, s, g = planner_graph(planner, si, scene.m)
        done = connected(len(V), E, s, g)
        if done or total >= int(job["max_milestones"]) or st["timed_out"] or st["calls"] > call_cap:
            break
        total = min(2 * total, int(job["max_milestones"]))
    return {"V": V, "E": E, "start": s, "goal": g, "connected": done, "milestones": len(V),
            "edges": len(E), "rounds": rounds, "timed_out": st["timed_out"],
            "motion_checks": mv.calls, "motions_rejected": mv.rejected,
            "seconds": time.monotonic() - t0}


def _motions_job(job: dict) -> dict:
    """Diagnostics: ``si.checkMotion`` / ``si.isValid`` through OMPL for given segments and
    points, with the exact validator or (``discrete`` = a resolution, a fraction of the
    space's extent) OMPL's own sampling ``DiscreteMotionValidator``."""
    scene: Scene = job["scene"]
    free = scene.free()
    res = job.get("discrete")
    space, si, _ = make_space_information(scene, free, exact=not res, resolution=res)

    def state(p):
        s = space.allocState()
        for j in range(scene.m):
            s[j] = float(p[j])
        return s

    motions = [bool(si.checkMotion(state(a), state(b))) for a, b in job.get("segments", [])]
    points = [bool(si.isValid(state(p))) for p in job.get("points", [])]
    return {"motions": motions, "points": points}


class _Progress:
    """Best objective over time: ``(seconds since solve started, F)``, strictly decreasing."""

    def __init__(self) -> None:
        self.t0 = time.monotonic()
        self.samples: list[tuple[float, float]] = []

    def elapsed(self) -> float:
        return time.monotonic() - self.t0

    def record(self, t: float, c: float) -> None:
        if math.isfinite(c) and (not self.samples or c < self.samples[-1][1] - 1e-12):
            self.samples.append((t, c))


def _peer_job(job: dict) -> dict:
    """One asymptotically optimal planner with the paper's objective and a time budget.

    The best cost is sampled from inside the (Python) termination condition, which these
    planners evaluate on the main thread each iteration: ``bestCost()`` for RRT*, BIT*,
    AORRTC. PRM*'s ``solve`` deadlocks with a Python objective (its solution thread), so
    PRM* grows its roadmap with ``constructRoadmap`` from the main thread and is queried
    here (Dijkstra on its roadmap under the same objective), also for the progress samples.
    """
    from ompl import geometric as og

    t0 = time.monotonic()
    scene, space, si, mv, pdef, obj = _setup(job, objective=True)
    name = job["planner"]
    planner = getattr(og, name)(si)
    planner.setProblemDefinition(pdef)
    planner.setup()
    T = float(job["time_limit"])
    interval = float(job.get("progress_interval", 0.05))
    setup_s = time.monotonic() - t0
    progress = _Progress()
    if name == "PRMstar":
        pts, status, iterations, solve_s = _solve_prmstar(planner, si, scene, T, interval,
                                                          progress)
    else:
        pts, status, iterations, solve_s = _solve_tree(planner, pdef, obj, scene, name, T,
                                                       interval, progress)
    exact = bool(pdef.hasExactSolution()) if name != "PRMstar" else pts is not None
    return {"points": pts, "exact": exact, "status": status, "cost_progress": progress.samples,
            "cost": objective_np(pts, scene.h, scene.objective) if pts is not None else math.inf,
            "iterations": iterations, "motion_checks": mv.calls, "motions_rejected": mv.rejected,
            "setup_seconds": setup_s, "solve_seconds": solve_s, "seconds": time.monotonic() - t0}


def _solve_prmstar(planner, si, scene: Scene, T: float, interval: float, progress: _Progress):
    """PRM*'s roadmap grown for ``T`` s by ``constructRoadmap``, queried here by Dijkstra."""
    from ompl import base as ob

    planner.solve(ob.timedPlannerTerminationCondition(0.0))  # start and goal milestones only
    st = {"next": 0.0}

    def roadmap_best() -> tuple[float, np.ndarray | None]:
        V, E, s, g = planner_graph(planner, si, scene.m)
        p = shortest_path(len(V), E, edge_weights(V, E, scene.h, scene.objective), s, g)
        if p is None:
            return math.inf, None
        return objective_np(V[p], scene.h, scene.objective), V[p]

    def stop() -> bool:
        t = progress.elapsed()
        if t >= st["next"]:
            q0 = time.monotonic()
            c, _ = roadmap_best()
            progress.record(progress.elapsed(), c)
            # keep the queries below ~20 % of the budget as the roadmap grows
            st["next"] = t + max(interval, 4.0 * (time.monotonic() - q0))
        return t > T

    planner.constructRoadmap(ob.PlannerTerminationCondition(stop))
    solve_s = progress.elapsed()
    c, pts = roadmap_best()
    progress.record(progress.elapsed(), c)
    status = "Exact solution" if pts is not None else "Timeout"
    return pts, status, planner.milestoneCount(), solve_s


def _solve_tree(planner, pdef, obj, scene: Scene, name: str, T: float, interval: float,
                progress: _Progress):
    """RRT*, BIT* or AORRTC: ``solve`` for ``T`` s, the best cost sampled every ``interval``."""
    from ompl import base as ob

    # AORRTC's bestCost() is the Euclidean length of its path in the state space (it
    # ignores the objective), but it stores every improvement in the problem definition:
    # score that path under the objective. RRT* and BIT* report the objective's cost.
    from_pdef = name == "AORRTC"
    st = {"next": 0.0}

    def current() -> float:
        if from_pdef:
            if not pdef.hasExactSolution():
                return math.inf
            return pdef.getSolutionPath().cost(obj).value()
        return planner.bestCost().value()

    def stop() -> bool:
        t = progress.elapsed()
        if t >= st["next"]:
            progress.record(t, current())
            st["next"] = t + interval
        return t > T

    status = str(planner.solve(ob.PlannerTerminationCondition(stop)))
    solve_s = progress.elapsed()
    pts = None
    if pdef.hasSolution():
        path = pdef.getSolutionPath()
        pts = np.array([state_array(s, scene.m) for s in path.getStates()])
        progress.record(solve_s, objective_np(pts, scene.h, scene.objective))
    iterations = int(planner.numIterations()) if hasattr(planner, "numIterations") else None
    return pts, status, iterations, solve_s


# --- running jobs in fresh processes ------------------------------------------------------------

#: the command of a planning child; ``argv = [job.pkl, result.pkl, parent pid]``
CHILD = "import seeders.ompl.jobs as m; m._child_main()"


def run_jobs(jobs: list[dict], workers: int = 1, timeout: float | None = None) -> list[dict]:
    """Run ``jobs`` (payload dicts for ``run_job``), at most ``workers`` at a time, each in a
    fresh ``python`` process (``framework.base.isolation``: its own process group, stopped on a
    timeout, on any exception here and on SIGTERM). Returns one result dict per job, in order;
    a failed child gives ``{"error": ...}`` with the tail of its log."""
    workers = max(1, int(workers))
    results: list[dict | None] = [None] * len(jobs)
    with tempfile.TemporaryDirectory(prefix="tripod-ompl-") as tmp:
        running: list[_Running] = []
        pending = list(range(len(jobs)))
        try:
            while pending or running:
                while pending and len(running) < workers:
                    i = pending.pop(0)
                    running.append(_Running.start(i, jobs[i], tmp))
                time.sleep(0.005)
                still = []
                for r in running:
                    res = r.poll(timeout)
                    if res is None:
                        still.append(r)
                    else:
                        results[r.i] = res
                running = still
        finally:
            for r in running:
                r.close()
    return results  # type: ignore[return-value]


class _Running:
    """One planning child: its process, start time and files."""

    def __init__(self, i: int, proc, out: str, log: str, logf) -> None:
        self.i, self.proc, self.out, self.log, self.logf = i, proc, out, log, logf
        self.t0 = time.monotonic()

    @classmethod
    def start(cls, i: int, job: dict, tmp: str) -> _Running:
        inp, out, log = (os.path.join(tmp, f"{k}{i}.{e}") for k, e in
                         (("job", "pkl"), ("res", "pkl"), ("log", "txt")))
        with open(inp, "wb") as f:
            pickle.dump(job, f, protocol=pickle.HIGHEST_PROTOCOL)
        logf = open(log, "wb")  # noqa: SIM115 (closed when the child ends)
        try:
            proc = isolation.spawn([sys.executable, "-c", CHILD, inp, out, str(os.getpid())],
                                   stdin=subprocess.DEVNULL, stdout=logf,
                                   stderr=subprocess.STDOUT, env=_child_env())
        except BaseException:
            logf.close()
            raise
        return cls(i, proc, out, log, logf)

    def poll(self, timeout: float | None) -> dict | None:
        """The job's result once the child has ended (killed past ``timeout``), else None."""
        rc = self.proc.poll()
        if rc is None and timeout is not None and time.monotonic() - self.t0 > timeout:
            isolation.stop(self.proc, grace=0.0)
            rc = "timeout"
        if rc is None:
            return None
        self.close()
        if rc == 0 and os.path.exists(self.out):
            with open(self.out, "rb") as f:
                return pickle.load(f)
        with open(self.log, "rb") as f:
            tail = f.read()[-2000:].decode(errors="replace")
        what = f"killed after {timeout:g} s" if rc == "timeout" else f"exit code {rc}"
        return {"error": f"OMPL child process failed ({what}): {tail.strip()}"}

    def close(self) -> None:
        isolation.stop(self.proc, grace=0.0)
        self.logf.close()


def _child_env() -> dict:
    """The caller's environment, with this very checkout first on the child's path."""
    root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([root, *filter(None, [env.get("PYTHONPATH")])])
    return env


def _child_main() -> None:
    """Entry point of a planning child: ``argv = [job.pkl, result.pkl, parent pid]``."""
    inp, out = sys.argv[1], sys.argv[2]
    isolation.die_with_parent(int(sys.argv[3]) if len(sys.argv) > 3 else None)
    code = 0
    try:
        with open(inp, "rb") as f:
            job = pickle.load(f)
        from ompl import util as ou

        ou.RNG.setSeed(int(job["seed"]))  # before anything allocates an RNG
        ou.setLogLevel(ou.LOG_ERROR if not job.get("verbose") else ou.LOG_INFO)
        res = run_job(job)
        tmp = out + ".part"
        with open(tmp, "wb") as f:
            pickle.dump(res, f, protocol=pickle.HIGHEST_PROTOCOL)
        os.replace(tmp, out)
    except BaseException:  # noqa: BLE001 - report any failure through the log and the exit code
        import traceback

        traceback.print_exc()
        code = 1
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)  # skip interpreter teardown: nanobind's leak report stays unseen


def child_seeds(rng: np.random.Generator, n: int) -> list[int]:
    """OMPL seeds (positive 31-bit) drawn from the caller's Generator."""
    return [int(s) for s in rng.integers(1, 2**31 - 1, size=n)]
