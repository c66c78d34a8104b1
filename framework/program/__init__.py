"""Machining programs: every positioning move of a job, in the best order, as one schedule
with a certified program bound (docs/program.md).

- ``spec``: job files and their validation (``load_job``);
- ``costs``: one wavefront per distinct target, the move bounds (framework/problem/bounds.py);
- ``order``: Held-Karp, OR-Tools routing, the fixed order, the assignment bound;
- ``moves``: planning the chosen moves (framework.planning.pipeline);
- ``run``: one job end to end (``solve``);
- ``schedule``, ``output``, ``figure``: the whole-job schedule, program.json, the figure.
"""
