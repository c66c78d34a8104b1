"""What the OMPL-based seeders share (``prm`` and the ``ompl_*`` peers).

- The joint-space box in **index units**: an ``ob.RealVectorStateSpace(m)`` with bounds
  ``[0, L]`` per drive, so a state's coordinates are fractional grid indices and B's voxels
  are the open unit cubes around integer points (SPEC section 3).
- ``make_validity_checker``: a state is valid iff it is point-safe (the cell whose voxel holds
  it is allowed), the semantics of ``framework.safety.points_safe``.
- ``ExactMotionValidator``: an ``ob.MotionValidator`` subclass that checks a motion exactly
  against B's cells with ``framework.safety.segments_safe``. OMPL's discrete checker samples
  at a resolution that is a fraction of the space's extent and, even at h/2, lets a segment
  clip a forbidden cell's corner.
- ``ChebyshevObjective``: the problem's ``Objective`` (eq. 3 by default) in its units, with the
  straight-line cost as ``motionCostHeuristic`` (admissible: the straight segment is the
  cheapest path between two points for any norm).
- ``run_jobs``: each planning job runs in a fresh ``python`` subprocess. OMPL's RNG is
  process-global (``ompl.util.RNG.setSeed`` must precede any planning), so one process per
  (planner, seed) makes results independent of whatever the caller ran before. The child ends
  with ``os._exit`` after writing its result, so nanobind's leak report at interpreter exit
  never reaches the user; OMPL's own log goes to a file that is shown only on failure.
- Roadmap queries (``roadmap_paths``) and snapping of off-grid paths to segment-safe grid
  paths (``framework.paths.snap_to_grid``) run in the parent with numpy / scipy.

Facts about the OMPL 2.x Python bindings (PyPI ``ompl`` 2.0.1) this module relies on:

- ``PRM.solve`` / ``PRMstar.solve`` start a solution-checking thread. It deadlocks as soon as
  that thread must call into Python while the main thread holds the GIL: with a Python
  ``OptimizationObjective`` and also with a Python ``PlannerTerminationCondition`` (even
  with OMPL's C++ path-length objective). ``solve(ob.timedPlannerTerminationCondition(0.0))``
  (a C++ condition, already expired) is safe and adds the start and goal milestones; the
  roadmap is then grown from the main thread with ``growRoadmapPtc`` / ``expandRoadmapPtc``
  / ``constructRoadmap`` and a Python condition (evaluated on the calling thread), and the
  query is answered here from ``getPlannerData``.
- ``getPlannerProgressProperties()`` cannot be converted to Python (a map of
  ``std::function``) and ``ProblemDefinition.setIntermediateSolutionCallback`` rejects Python
  callables. RRT*, BIT* and AORRTC expose ``bestCost()``; the best-cost progress is sampled
  from inside a Python termination condition, which those planners evaluate on the main
  thread at every iteration. AORRTC's ``bestCost()`` is the Euclidean length of its path
  (``path->length()``): AORRTC optimises path length in the state space whatever the
  objective, so its progress is read from the problem definition's solution path, scored
  under the objective.
- ``PlannerTerminationCondition(fn)`` without a period evaluates ``fn`` on the planner's
  thread; with a period OMPL evaluates it on a helper thread, which needs the GIL.
- ``DiscreteMotionValidator`` is not bound; it is what ``SpaceInformation`` uses when no
  validator is set. Many methods are bound but unusable from Python: ``setCostToGoHeuristic``
  (so informed samplers warn that the objective has no cost-to-go heuristic).
- The compiled safety kernels are loaded before the clock starts (their first call in a
  fresh process costs about a second, which would otherwise eat a short budget).
"""

from __future__ import annotations

import math
import os
import pickle
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass

import numpy as np

from framework.objective import Objective
from framework.safety import TOL, points_safe, segments_safe

# --- the payload sent to a child -------------------------------------------------------------


@dataclass
class Scene:
    """What a planning child needs of a Problem (a Problem may not pickle cheaply)."""

    free_bits: np.ndarray
    shape: tuple[int, ...]
    start: tuple[int, ...]
    goal: tuple[int, ...]
    L: int
    h: float
    objective: Objective

    @classmethod
    def of(cls, problem) -> Scene:
        free = np.ascontiguousarray(problem.free, dtype=bool)
        return cls(np.packbits(free.ravel()), free.shape, tuple(map(int, problem.start)),
                   tuple(map(int, problem.goal)), int(problem.grid.L), float(problem.grid.h),
                   problem.objective)

    def free(self) -> np.ndarray:
        n = int(np.prod(self.shape))
        return np.unpackbits(self.free_bits, count=n).astype(bool).reshape(self.shape)

    @property
    def m(self) -> int:
        return len(self.shape)


def objective_np(pts: np.ndarray, h: float, objective: Objective) -> float:
    """The objective of points in index units (``Objective.path_cost`` of their lengths)."""
    return objective.path_cost(np.asarray(pts, dtype=float) * h)


# --- OMPL setup (imported only inside a child) -----------------------------------------------


def make_space_information(scene: Scene, free: np.ndarray, exact: bool = True, resolution: float | None = None):
    """Space (index units, bounds [0, L]), validity checker and exact motion validator.

    ``exact=False`` keeps OMPL's default sampling validator (``DiscreteMotionValidator``, not
    bound in Python) at ``resolution`` (a fraction of the space's maximum extent): for
    diagnostics only."""
    from ompl import base as ob

    m = scene.m
    # load the compiled safety kernels now, not inside the first (timed) check
    points_safe(free, np.zeros((1, m)))
    segments_safe(free, np.zeros((1, m)), np.ones((1, m)))
    space = ob.RealVectorStateSpace(m)
    bounds = ob.RealVectorBounds(m)
    bounds.setLow(0.0)
    bounds.setHigh(float(scene.L))
    space.setBounds(bounds)
    si = ob.SpaceInformation(space)
    si.setStateValidityChecker(make_validity_checker(free))
    mv = None
    if exact:
        mv = ExactMotionValidator.create(si, free)
        si.setMotionValidator(mv)
    elif resolution is not None:
        si.setStateValidityCheckingResolution(float(resolution))
    si.setup()
    return space, si, mv


def state_array(state, m: int) -> np.ndarray:
    return np.array([state[j] for j in range(m)], dtype=float)


def make_validity_checker(free: np.ndarray):
    """A state is valid iff its point is safe (``points_safe`` semantics, exact on faces)."""
    m = free.ndim
    hi = np.array(free.shape) - 1

    def valid(state) -> bool:
        p = [state[j] for j in range(m)]
        r = [math.floor(v + 0.5) for v in p]
        # off a voxel face the nearest cell decides; on a face every touching cell must be allowed
        if all(abs(abs(v - c) - 0.5) > TOL for v, c in zip(p, r, strict=True)):
            if any(c < 0 or c > hi[j] for j, c in enumerate(r)):
                return False
            return bool(free[tuple(r)])
        return bool(points_safe(free, np.array(p)[None])[0])

    return valid


def _exact_motion_validator_class():
    from ompl import base as ob

    class _ExactMotionValidator(ob.MotionValidator):
        """``checkMotion(s1, s2)`` = the segment passes only through allowed cells (exact)."""

        def __init__(self, si, free: np.ndarray) -> None:
            super().__init__(si)
            self.free = np.ascontiguousarray(free, dtype=bool)
            self.m = free.ndim
            self.calls = 0
            self.rejected = 0

        def checkMotion(self, s1, s2) -> bool:  # noqa: N802 (OMPL's name)
            self.calls += 1
            a = np.array([[s1[j] for j in range(self.m)]])
            b = np.array([[s2[j] for j in range(self.m)]])
            ok = bool(segments_safe(self.free, a, b)[0])
            if not ok:
                self.rejected += 1
            return ok

    return _ExactMotionValidator


class ExactMotionValidator:
    """Factory for the Python ``ob.MotionValidator`` subclass (OMPL is imported lazily)."""

    _cls = None

    @classmethod
    def create(cls, si, free: np.ndarray):
        if cls._cls is None:
            cls._cls = _exact_motion_validator_class()
        return cls._cls(si, free)


def make_objective(si, scene: Scene):
    """The paper's objective as a Python ``ob.OptimizationObjective`` (length units)."""
    from ompl import base as ob

    m, h, objective = scene.m, scene.h, scene.objective

    class ChebyshevObjective(ob.OptimizationObjective):
        """Cost of a motion = the objective's cost of the segment ``h d``, d in index units."""

        def __init__(self, si) -> None:
            super().__init__(si)

        def stateCost(self, s):  # noqa: N802
            return ob.Cost(0.0)

        def motionCost(self, s1, s2):  # noqa: N802
            return ob.Cost(objective.segment_cost([h * (s1[j] - s2[j]) for j in range(m)]))

        def motionCostHeuristic(self, s1, s2):  # noqa: N802
            return self.motionCost(s1, s2)

    return ChebyshevObjective(si)


def set_endpoints(space, pdef, scene: Scene) -> None:
    s = space.allocState()
    g = space.allocState()
    for j in range(scene.m):
        s[j] = float(scene.start[j])
        g[j] = float(scene.goal[j])
    pdef.setStartAndGoalStates(s, g)


def planner_graph(planner, si, m: int) -> tuple[np.ndarray, np.ndarray, int, int]:
    """A roadmap planner's graph: ``(V (n, m), E (k, 2) undirected, start, goal)``."""
    from ompl import base as ob

    pd = ob.PlannerData(si)
    planner.getPlannerData(pd)
    n = pd.numVertices()
    V = np.empty((n, m))
    edges: list[tuple[int, int]] = []
    for i in range(n):
        s = pd.getVertex(i).getState()
        for j in range(m):
            V[i, j] = s[j]
        for k in pd.getEdges(i):
            if k > i:
                edges.append((i, int(k)))
    E = np.array(edges, dtype=np.int64).reshape(-1, 2)
    start = pd.getStartIndex(0) if pd.numStartVertices() else -1
    goal = pd.getGoalIndex(0) if pd.numGoalVertices() else -1
    return V, E, int(start), int(goal)


# --- roadmap queries (numpy / scipy, parent or child) ----------------------------------------


def edge_weights(V: np.ndarray, E: np.ndarray, h: float, objective: Objective) -> np.ndarray:
    """The objective's cost of each roadmap edge (vertices in index units)."""
    return objective.segment_costs((V[E[:, 1]] - V[E[:, 0]]) * h)


def shortest_path(n: int, E: np.ndarray, w: np.ndarray, s: int, g: int) -> list[int] | None:
    """Dijkstra on the undirected roadmap; the vertex list ``s .. g`` or None."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import dijkstra

    if s < 0 or g < 0 or not len(E):
        return None
    # zero-length edges would vanish from a sparse matrix; they cost a hair instead
    ww = np.maximum(w, 1e-12)
    A = coo_matrix((np.concatenate([ww, ww]), (np.concatenate([E[:, 0], E[:, 1]]), np.concatenate([E[:, 1], E[:, 0]]))), shape=(n, n)).tocsr()
    dist, pred = dijkstra(A, directed=True, indices=s, return_predecessors=True)
    if not np.isfinite(dist[g]):
        return None
    out = [g]
    while out[-1] != s:
        out.append(int(pred[out[-1]]))
    return out[::-1]


def roadmap_paths(V: np.ndarray, E: np.ndarray, s: int, g: int, h: float, objective: Objective, k: int,
                  penalty: float = 0.25) -> list[np.ndarray]:
    """Up to ``k`` roadmap paths ``s -> g``: the shortest, then alternatives found by raising
    the weight of every edge already used by ``1 + penalty`` per use (the penalty method).
    Paths are returned as point arrays in index units; they may repeat."""
    w = edge_weights(V, E, h, objective)
    key = {(int(a), int(b)): i for i, (a, b) in enumerate(E)}
    out = []
    for _ in range(k):
        p = shortest_path(len(V), E, w, s, g)
        if p is None:
            break
        out.append(V[p])
        for a, b in zip(p[:-1], p[1:], strict=True):
            i = key.get((a, b), key.get((b, a)))
            w[i] *= 1.0 + penalty
    return out


# --- snapping off-grid paths to segment-safe grid paths ---------------------------------------


# --- the planning jobs (run inside a child) ---------------------------------------------------


def run_job(job: dict) -> dict:
    """Dispatch one job: ``kind`` is "roadmap" (prm) or "peer" (an optimal planner)."""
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


def _connected(n: int, E: np.ndarray, s: int, g: int) -> bool:
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    if s < 0 or g < 0:
        return False
    A = coo_matrix((np.ones(len(E)), (E[:, 0], E[:, 1])), shape=(n, n))
    _, lab = connected_components(A, directed=False)
    return bool(lab[s] == lab[g])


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
        done = _connected(len(V), E, s, g)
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


def _peer_job(job: dict) -> dict:
    """One asymptotically optimal planner with the paper's objective and a time budget.

    The best cost is sampled from inside the (Python) termination condition, which these
    planners evaluate on the main thread each iteration: ``bestCost()`` for RRT*, BIT*,
    AORRTC. PRM*'s ``solve`` deadlocks with a Python objective (its solution thread), so
    PRM* grows its roadmap with ``constructRoadmap`` from the main thread and is queried
    here (Dijkstra on its roadmap under the same objective), also for the progress samples.
    """
    from ompl import base as ob
    from ompl import geometric as og

    t0 = time.monotonic()
    scene, space, si, mv, pdef, obj = _setup(job, objective=True)
    name = job["planner"]
    planner = getattr(og, name)(si)
    planner.setProblemDefinition(pdef)
    planner.setup()
    T = float(job["time_limit"])
    interval = float(job.get("progress_interval", 0.05))
    progress: list[tuple[float, float]] = []
    st = {"next": 0.0, "calls": 0}
    setup_s = time.monotonic() - t0
    ts = time.monotonic()

    def record(t: float, c: float) -> None:
        if math.isfinite(c) and (not progress or c < progress[-1][1] - 1e-12):
            progress.append((t, c))

    if name == "PRMstar":
        planner.solve(ob.timedPlannerTerminationCondition(0.0))  # start and goal milestones only

        def roadmap_best() -> tuple[float, np.ndarray | None]:
            V, E, s, g = planner_graph(planner, si, scene.m)
            p = shortest_path(len(V), E, edge_weights(V, E, scene.h, scene.objective), s, g)
            if p is None:
                return math.inf, None
            return objective_np(V[p], scene.h, scene.objective), V[p]

        def stop() -> bool:
            st["calls"] += 1
            t = time.monotonic() - ts
            if t >= st["next"]:
                q0 = time.monotonic()
                c, _ = roadmap_best()
                record(time.monotonic() - ts, c)
                # keep the queries below ~20 % of the budget as the roadmap grows
                st["next"] = t + max(interval, 4.0 * (time.monotonic() - q0))
            return t > T

        planner.constructRoadmap(ob.PlannerTerminationCondition(stop))
        solve_s = time.monotonic() - ts
        c, pts = roadmap_best()
        record(time.monotonic() - ts, c)
        status = "Exact solution" if pts is not None else "Timeout"
        exact = pts is not None
        iterations = planner.milestoneCount()
    else:
        # AORRTC's bestCost() is the Euclidean length of its path in the state space (it
        # ignores the objective), but it stores every improvement in the problem definition:
        # score that path under the objective. RRT* and BIT* report the objective's cost.
        from_pdef = name == "AORRTC"

        def current() -> float:
            if from_pdef:
                if not pdef.hasExactSolution():
                    return math.inf
                return pdef.getSolutionPath().cost(obj).value()
            return planner.bestCost().value()

        def stop() -> bool:
            st["calls"] += 1
            t = time.monotonic() - ts
            if t >= st["next"]:
                record(t, current())
                st["next"] = t + interval
            return t > T

        status = str(planner.solve(ob.PlannerTerminationCondition(stop)))
        solve_s = time.monotonic() - ts
        exact = bool(pdef.hasExactSolution())
        pts = None
        if pdef.hasSolution():
            path = pdef.getSolutionPath()
            pts = np.array([state_array(s, scene.m) for s in path.getStates()])
            record(solve_s, objective_np(pts, scene.h, scene.objective))
        iterations = int(planner.numIterations()) if hasattr(planner, "numIterations") else None
    return {"points": pts, "exact": exact, "status": status, "cost_progress": progress,
            "cost": objective_np(pts, scene.h, scene.objective) if pts is not None else math.inf,
            "iterations": iterations, "motion_checks": mv.calls, "motions_rejected": mv.rejected,
            "setup_seconds": setup_s, "solve_seconds": solve_s, "seconds": time.monotonic() - t0}


# --- running jobs in fresh processes ------------------------------------------------------------


class ChildError(RuntimeError):
    pass


def run_jobs(jobs: list[dict], workers: int = 1, timeout: float | None = None) -> list[dict]:
    """Run ``jobs`` (payload dicts for ``_child_main``), at most ``workers`` at a time, each in
    a fresh ``python`` process. Returns one result dict per job, in order; a failed child
    gives ``{"error": ...}`` with the tail of its log."""
    workers = max(1, int(workers))
    results: list[dict | None] = [None] * len(jobs)
    # the child imports this very checkout, whatever the caller's sys.path was
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([root, *filter(None, [env.get("PYTHONPATH")])])
    with tempfile.TemporaryDirectory(prefix="tripod-ompl-") as tmp:
        running: list[tuple[int, subprocess.Popen, float, str, str, object]] = []
        pending = list(range(len(jobs)))
        while pending or running:
            while pending and len(running) < workers:
                i = pending.pop(0)
                inp = os.path.join(tmp, f"job{i}.pkl")
                out = os.path.join(tmp, f"res{i}.pkl")
                log = os.path.join(tmp, f"log{i}.txt")
                with open(inp, "wb") as f:
                    pickle.dump(jobs[i], f, protocol=pickle.HIGHEST_PROTOCOL)
                logf = open(log, "wb")  # noqa: SIM115 (closed when the child ends)
                proc = subprocess.Popen(
                    [sys.executable, "-c", "import seeders._ompl as m; m._child_main()", inp, out],
                    stdin=subprocess.DEVNULL, stdout=logf, stderr=subprocess.STDOUT, env=env,
                )
                running.append((i, proc, time.monotonic(), out, log, logf))
            time.sleep(0.005)
            still = []
            for item in running:
                i, proc, t0, out, log, logf = item
                rc = proc.poll()
                if rc is None and timeout is not None and time.monotonic() - t0 > timeout:
                    proc.kill()
                    proc.wait()
                    rc = "timeout"
                if rc is None:
                    still.append(item)
                    continue
                logf.close()
                if rc == 0 and os.path.exists(out):
                    with open(out, "rb") as f:
                        results[i] = pickle.load(f)
                else:
                    with open(log, "rb") as f:
                        tail = f.read()[-2000:].decode(errors="replace")
                    what = f"killed after {timeout:g} s" if rc == "timeout" else f"exit code {rc}"
                    results[i] = {"error": f"OMPL child process failed ({what}): {tail.strip()}"}
            running = still
    return results  # type: ignore[return-value]


def _child_main() -> None:
    """Entry point of a planning child: ``argv = [job.pkl, result.pkl]``."""
    inp, out = sys.argv[1], sys.argv[2]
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
