"""What the OMPL-based seeders share (``prm`` and the ``ompl_*`` peers).

- ``seeders.ompl.space``: B's joint-space box in index units as OMPL's space information
  (validity checker, exact motion validator), the paper's objective as an OMPL objective,
  the endpoints; ``Scene`` is what a planning child needs of a Problem.
- ``seeders.ompl.roadmap``: a roadmap planner's graph and its queries (Dijkstra, alternative
  routes by the penalty method), with numpy / scipy.
- ``seeders.ompl.jobs``: the planning jobs (roadmap, peer, motions), each in a fresh child
  process started by ``framework.base.isolation``, and the child's entry point.

Snapping off-grid paths to segment-safe grid paths (``framework.planning.paths.snap_to_grid``) runs in
the parent. OMPL itself is imported only inside a child.

Facts about the OMPL 2.x Python bindings (PyPI ``ompl`` 2.0.1) this package relies on:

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
