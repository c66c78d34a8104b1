"""``clear``: grid paths that keep off the walls, straightened and relaxed (docs/duration_refiners.md,
"`clear` + `fir`").

One path per wall weight ``w``: an A* over the grid in which a unit step into a cell costs
``1 + w max(0, wall_depth - margin)^2`` (``margin``: the chessboard distance in cells to the
nearest forbidden cell or the grid's edge; ``clear_path``), its staircase replaced by
farthest-visible chords that keep a cell off the walls where they can (``straighten``), and
its remaining +1/0/-1 jitter smoothed into gentle slopes (``relax``). Nothing here depends on
the drive limits: the refiner ``fir`` (optimisers/fir/) times such a path under them. With
``w = 0`` the path is a shortest grid path; larger weights trade length for room at the walls,
which the filtered motion needs where it cuts corners (docs/dynamics.md, section 4b).
"""

from __future__ import annotations

from typing import Annotated

import numpy as np
from pydantic import Field

from framework.base.params import Params
from framework.motion.trajectory import Trajectory
from framework.planning.paths import shortcut
from framework.planning.seeder import Seeder, SeederSpecs, SeedResult
from framework.problem import Problem
from framework.space.safety import segments_safe
from framework.space.turn_astar import penalty_astar
from framework.space.wavefront import padded_layout


def wall_margin(free: np.ndarray) -> np.ndarray:
    """Per cell of the padded grid (one forbidden cell on every side): the chessboard distance
    in cells to the nearest forbidden cell or the grid's edge (0 on forbidden cells)."""
    from scipy.ndimage import distance_transform_cdt  # start-up cost: scipy.ndimage

    return distance_transform_cdt(np.pad(free, 1), metric="chessboard").astype(np.int32)


def eroded(free: np.ndarray, margin: np.ndarray | None = None) -> np.ndarray:
    """Allowed cells whose every neighbour is an allowed cell of the grid (``margin``: the
    field ``wall_margin(free)``, computed when not given)."""
    margin = wall_margin(free) if margin is None else margin
    return margin[(slice(1, -1),) * free.ndim] >= 2


def clear_path(problem: Problem, weight: float, depth: int, margin: np.ndarray | None = None) -> np.ndarray:
    """A grid path from C0 to CK that keeps off the walls: each unit step costs 1 plus
    ``weight * max(0, depth - margin)^2`` of the cell it enters, ``margin`` being the chessboard
    distance in cells to the nearest forbidden cell or the grid's edge (A*, heuristic: the
    wavefront's step count). With ``weight = 0`` it is a shortest path; cells at least
    ``depth`` from every wall cost nothing extra."""
    free = problem.free
    margin = wall_margin(free) if margin is None else margin
    pad = np.pad(free, 1)
    pen = weight * np.maximum(0.0, depth - margin.astype(float)) ** 2
    hc = np.pad(np.where(problem.dist >= 0, problem.dist, 0).astype(float), 1)
    strides, offsets = padded_layout(free.shape)
    start, goal = (int(np.dot(np.asarray(c) + 1, strides)) for c in (problem.start, problem.goal))
    cells = penalty_astar(pad.ravel(), offsets, pen.ravel(), hc.ravel(), start, goal)
    return np.stack(np.unravel_index(cells, pad.shape), axis=1) - 1


def straighten(free: np.ndarray, path: np.ndarray, inner: np.ndarray | None = None) -> np.ndarray:
    """Greedy farthest-visible chords (``framework.planning.paths.shortcut``) that keep a cell off the
    walls (segment-safe in the eroded B, ``inner``) where they can, and then chords safe in B
    over what is left: a staircase through a passage too thin for the eroded B becomes one
    line. No chord lengthens the path (triangle inequality)."""
    keep = shortcut(eroded(free) if inner is None else inner, path)
    out = [keep[:1]]
    for a, b in zip(keep[:-1], keep[1:], strict=True):
        i, j = (int(np.flatnonzero((path == x).all(axis=1))[0]) for x in (a, b))
        out.append(shortcut(free, path[i : j + 1])[1:] if j > i + 1 else b[None])
    return np.vstack(out)


def relax(free: np.ndarray, grid, V: np.ndarray, passes: int = 3) -> np.ndarray:
    """Staircases smoothed: each vertex between two segments of at most 1.5 grid steps moves
    to ``(V_{i-1} + 2 V_i + V_{i+1}) / 4`` where both new chords are segment-safe (a drive's
    +1/0/-1 grid jitter becomes a gentle slope, which the filter need not slow down for)."""
    V = np.asarray(V, dtype=float).copy()
    for _ in range(passes):
        seg = np.abs(np.diff(V, axis=0)).max(axis=1) / grid.h
        inner = np.flatnonzero((seg[:-1] <= 1.5) & (seg[1:] <= 1.5)) + 1
        moved = False
        for par in (0, 1):  # alternate vertices, so neighbours of a moved vertex stay put
            i = inner[inner % 2 == par]
            if not len(i):
                continue
            new = (V[i - 1] + 2 * V[i] + V[i + 1]) / 4
            ok = segments_safe(free, grid.index(V[i - 1]), grid.index(new)) & \
                segments_safe(free, grid.index(new), grid.index(V[i + 1]))
            V[i[ok]] = new[ok]
            moved |= bool(ok.any())
        if not moved:
            break
    return V


def clear_lengths(problem: Problem, weight: float, depth: int, margin: np.ndarray | None = None,
                  passes: int = 3) -> np.ndarray:
    """The seeder's path for one wall weight, in lengths: ``clear_path``, ``straighten``,
    ``relax``."""
    margin = wall_margin(problem.free) if margin is None else margin
    idx = straighten(problem.free, clear_path(problem, weight, depth, margin), eroded(problem.free, margin))
    return relax(problem.free, problem.grid, problem.grid.lengths(idx), passes)


class ClearSeeder(Seeder):
    """Wall-avoiding paths: one per wall weight, in the order given (the first ``n``).

    The paths are off the grid (``relax`` moves vertices between cells) and segment-safe;
    the seed is not used, so the result is the same for every seed. Two weights can give the
    same path (on open scenes all do): there is still one trajectory per weight.

    Parameters
    ----------
    wall_weights: one path per weight ``w``: a step into a cell costs
        ``1 + w max(0, wall_depth - margin)^2``.
    wall_depth: margin (cells) from which a cell costs nothing extra.
    relax_passes: most smoothing passes over the straightened path's staircases.
    """

    name = "clear"
    specs = SeederSpecs(on_grid=False, deterministic=True, anytime=False)

    class Params(Params):
        wall_weights: list[Annotated[float, Field(ge=0, allow_inf_nan=False)]] = Field(
            [0.0, 0.05, 0.25], min_length=1, strict=False)  # a tuple is a list

        wall_depth: Annotated[int, Field(ge=0, le=64)] = 3
        relax_passes: Annotated[int, Field(ge=0, le=100)] = 3

    def setup(self) -> None:
        self.wall_weights = tuple(self.wall_weights)

    def seed(self, problem: Problem, n: int, rng: np.random.Generator) -> SeedResult:
        weights = self.wall_weights[: max(int(n), 0)]
        margin = wall_margin(problem.free)
        out = [Trajectory(clear_lengths(problem, w, self.wall_depth, margin, self.relax_passes)) for w in weights]
        reason = ""
        if len(out) < n:
            reason = f"one path per wall weight: {len(self.wall_weights)} weights for {n} trajectories asked"
        return SeedResult(out, attempts=len(weights), reason=reason, info={"wall_weights": list(weights)})
