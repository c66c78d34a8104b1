"""Move bounds for every pair of targets: one wavefront per distinct target (docs/program.md).

A target is an approach pose (a stage's start or end, or home). The positioning move from
target ``p`` to target ``q`` has the certified lower bound ``exact_ends_duration_bound``
(framework/problem/bounds.py, docs/method.md "The exact-ends bound") of the wavefront distance
between their cells, with the end-set term of docs/dynamics.md, Theorem 3. The wavefront graph
is undirected, so one wavefront per distinct cell gives the bounds both ways.
"""

from __future__ import annotations

import time
from concurrent.futures import Executor
from dataclasses import dataclass

import numpy as np

from framework.problem.bounds import (
    end_cells,
    end_set_terms,
    exact_ends_duration_bound,
    stack_ends,
)
from framework.problem.definition import warm_wavefront
from framework.program.spec import Job, Target
from framework.space.wavefront import distance_field


@dataclass
class Costs:
    """``targets`` (the distinct approach poses), ``key`` (a ``Target.name`` -> its index),
    ``fields`` (a cell -> its wavefront distance field), ``bound[p, q]`` (seconds) and the
    ``seconds`` the wavefronts took."""

    targets: list[Target]
    key: dict[str, int]
    fields: dict[tuple[int, ...], np.ndarray]
    bound: np.ndarray
    seconds: float
    wavefronts: int

    def of(self, a: Target, b: Target) -> float:
        return float(self.bound[self.key[a.name], self.key[b.name]])


def job_targets(job: Job) -> list[Target]:
    """Every approach pose of the job, in file order (stage 0 start, stage 0 end, ...), home last."""
    out = [t for s in job.stages for t in ((s.start,) if s.dwell else (s.start, s.end))]
    return out + ([job.home] if job.home is not None else [])


def dedupe(targets: list[Target]) -> tuple[list[Target], dict[str, int]]:
    """Targets with the same exact lengths are one target."""
    uniq: list[Target] = []
    seen: dict[bytes, int] = {}
    key: dict[str, int] = {}
    for t in targets:
        b = np.asarray(t.lengths, dtype=float).tobytes()
        if b not in seen:
            seen[b] = len(uniq)
            uniq.append(t)
        key[t.name] = seen[b]
    return uniq, key


def wavefronts(free: np.ndarray, cells: list[tuple[int, ...]],
               executor: Executor | None = None) -> dict[tuple[int, ...], np.ndarray]:
    """One distance field per distinct cell (``framework.space.wavefront.distance_field``), in this
    process or mapped over a ``concurrent.futures.Executor`` (a process pool, or Dask's
    ``Client.get_executor()`` so a large program runs on a cluster)."""
    uniq = list(dict.fromkeys(cells))
    if executor is None:
        warm_wavefront()
        return {c: distance_field(free, c) for c in uniq}
    return dict(zip(uniq, executor.map(distance_field, [free] * len(uniq), uniq), strict=True))


def move_costs(job: Job, executor: Executor | None = None) -> Costs:
    """Bounds between every pair of the job's targets (seconds, NaN = unreachable); the
    wavefronts on ``executor`` when given (``wavefronts``)."""
    targets, key = dedupe(job_targets(job))
    for s in job.stages:  # a dwell's end is its start
        key.setdefault(s.end.name, key[s.start.name])
    t0 = time.perf_counter()
    fields = wavefronts(job.space.free, [t.cell for t in targets], executor)
    secs = time.perf_counter() - t0
    grid = job.space.grid
    n = len(targets)
    L = np.array([t.lengths for t in targets])
    C = np.array([grid.lengths(np.array(t.cell)) for t in targets])
    steps = np.empty((n, n))
    for q, t in enumerate(targets):
        d = fields[t.cell]
        steps[:, q] = [d[s.cell] for s in targets]
    ends = [end_cells(job.space.free, grid.index(t.lengths)) for t in targets]
    stack = stack_ends(ends)
    # near[p, q]: Theorem 3 with p's own cell alone; a move's term is the better way round
    near = np.array([end_set_terms(ends[p], t.cell, stack, fields[t.cell]) for p, t in enumerate(targets)])
    cells = np.array([t.cell for t in targets])
    same = (cells[:, None, :] == cells[None, :, :]).all(axis=-1)
    sets = np.where(same, -np.inf, np.maximum(near, near.T) * grid.h)
    bound = exact_ends_duration_bound(steps, grid.h, L[:, None, :], C[:, None, :], L[None, :, :],
                                      C[None, :, :], job.limits, sets)
    return Costs(targets, key, fields, np.asarray(bound), secs, len(fields))


__all__ = ["Costs", "dedupe", "job_targets", "move_costs", "wavefronts"]
