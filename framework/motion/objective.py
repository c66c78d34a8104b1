"""The objective of a trajectory: one implementation per cost, used everywhere.

Every place that prices a trajectory or a segment (the metrics of a row, the seeders'
fitness, roadmap edge weights, OMPL's motion cost, the exact shortcut DP, the discrete local
optimiser's local objective and the certified bound) calls an ``Objective``. A second cost
(the drive-dynamics objective) is a second subclass; nothing else changes.

Costs are in the objective's ``units``: ``"length"`` for the paper's eq. 3 (joint length,
i.e. the duration times ``vmax``) and ``"s"`` for a time objective. See docs/method.md
(section "bound") for the certified lower bound.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Sequence

import numpy as np


def sums(lengths: np.ndarray) -> tuple[float, float]:
    """``(S_inf, S_2)`` of the polyline through joint lengths ``(K+1, m)`` (eqs. 1 and 2)."""
    d = np.diff(np.asarray(lengths, dtype=float), axis=0)
    if not len(d):
        return 0.0, 0.0
    return float(np.abs(d).max(axis=1).sum()), float(np.linalg.norm(d, axis=1).sum())


def grid_sums(idx: np.ndarray, h: float) -> tuple[float, float]:
    """``(S_inf, S_2)`` of a grid path ``idx (K+1, m)``; ``S_inf`` is exactly ``k h``."""
    d = np.abs(np.diff(np.asarray(idx, dtype=np.int64), axis=0))
    if not len(d):
        return 0.0, 0.0
    return int(d.max(axis=1).sum()) * h, float(np.sqrt((d * d).sum(axis=1)).sum()) * h


def _step_parts(steps: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``max_j |s_j|`` and ``||s||_2`` of steps ``(..., m)``; integer up to the square root."""
    s = np.asarray(steps)
    s = s.astype(np.int64) if np.issubdtype(s.dtype, np.integer) else s.astype(float)
    return np.abs(s).max(axis=-1), np.sqrt((s * s).sum(axis=-1).astype(float))


class Objective(ABC):
    """A trajectory cost over the points ``C0..CK`` joined by straight segments.

    ``segment_costs`` is the vectorised cost of joint-length differences ``d (K, m)``;
    for an ``additive`` objective ``path_cost(L) == segment_costs(diff(L)).sum()``.
    ``bound(s_min, chord)`` is a certified lower bound on ``path_cost`` of every safe
    trajectory whose Chebyshev length is at least ``s_min`` and whose ends are ``chord`` apart
    (Euclidean): the problem passes its exact-ends bound (docs/method.md).
    """

    name: str = "abstract"
    units: str = "length"
    additive: bool = True
    #: ``segment_costs(c d) == c segment_costs(d)`` for ``c > 0``: callers that only compare
    #: costs of grid steps may then do so in index units (``h = 1``), where eq. 3's integer
    #: steps make equal costs exactly equal
    homogeneous: bool = False

    @abstractmethod
    def segment_costs(self, d: np.ndarray) -> np.ndarray:
        """Cost of each segment with joint-length differences ``d (K, m)``, shape ``(K,)``."""

    @abstractmethod
    def bound(self, s_min: float, chord: float) -> float:
        """Certified lower bound on ``path_cost`` given a bound ``s_min`` on the Chebyshev length
        and the Euclidean distance ``chord`` between the ends (NaN if ``s_min`` is NaN)."""

    def path_cost(self, lengths: np.ndarray) -> float:
        """Cost of the polyline through joint lengths ``lengths (K+1, m)``."""
        d = np.diff(np.asarray(lengths, dtype=float), axis=0)
        return float(self.segment_costs(d).sum()) if len(d) else 0.0

    def segment_cost(self, d: Sequence[float]) -> float:
        """One segment's cost (a scalar path for per-motion callbacks such as OMPL's)."""
        return float(self.segment_costs(np.asarray(d, dtype=float).reshape(1, -1))[0])

    def grid_segment_costs(self, steps: np.ndarray, h: float) -> np.ndarray:
        """Cost of grid steps ``steps (..., m)`` (index units, integer or not) at spacing ``h``."""
        s = np.asarray(steps, dtype=float)
        return self.segment_costs((s * h).reshape(-1, s.shape[-1])).reshape(s.shape[:-1])

    def local_costs(self, da: np.ndarray, db: np.ndarray, h: float) -> np.ndarray:
        """Cost of the two segments ``a -> c -> b`` of candidates ``c``, from the steps
        ``da = c - a`` and ``db = b - c`` (``(..., m)``, index units); only compared with each
        other, so any positive multiple of the cost will do (eq. 12)."""
        return self.grid_segment_costs(da, h) + self.grid_segment_costs(db, h)

    def grid_path_cost(self, idx: np.ndarray, h: float) -> float:
        """Cost of a path of grid cells ``idx (K+1, m)`` at spacing ``h``."""
        d = np.diff(np.asarray(idx), axis=0)
        return float(self.grid_segment_costs(d, h).sum()) if len(d) else 0.0

    def describe(self) -> dict:
        return {"objective": self.name, "objective_units": self.units}


class PaperObjective(Objective):
    """Paper eq. 3: ``F = S_inf + alpha S_2`` with ``S_inf = sum_n max_j |d_nj|`` (the
    duration times ``vmax``, eq. 1) and ``S_2 = sum_n ||d_n||_2``; in length units."""

    name = "paper"
    units = "length"
    additive = True
    homogeneous = True

    def __init__(self, alpha: float = 0.001, vmax: float = 0.05) -> None:
        if not (math.isfinite(alpha) and alpha >= 0):
            raise ValueError(f"alpha must be a finite number >= 0 (got {alpha})")
        if not (math.isfinite(vmax) and vmax > 0):
            raise ValueError(f"vmax must be a finite number > 0 (got {vmax})")
        self.alpha = float(alpha)
        self.vmax = float(vmax)

    def __repr__(self) -> str:
        return f"PaperObjective(alpha={self.alpha!r}, vmax={self.vmax!r})"

    def __eq__(self, other: object) -> bool:
        return isinstance(other, PaperObjective) and (other.alpha, other.vmax) == (self.alpha, self.vmax)

    def __hash__(self) -> int:
        return hash((self.name, self.alpha, self.vmax))

    def combine(self, s_inf, s_2):
        """Eq. 3 from its two sums; works on numbers, arrays and CasADi expressions alike."""
        return s_inf + self.alpha * s_2

    def segment_costs(self, d: np.ndarray) -> np.ndarray:
        """Eq. 3 per segment: ``max_j |d_j| + alpha ||d||_2``."""
        a = np.abs(np.asarray(d, dtype=float))
        return self.combine(a.max(axis=-1), np.sqrt((a * a).sum(axis=-1)))

    def segment_cost(self, d: Sequence[float]) -> float:
        mx = sq = 0.0
        for v in d:
            v = abs(v)
            mx = v if v > mx else mx
            sq += v * v
        return self.combine(mx, math.sqrt(sq))

    def grid_segment_costs(self, steps: np.ndarray, h: float) -> np.ndarray:
        """Eq. 3 of grid steps: integer arithmetic up to the square root, so a step's cost
        does not depend on the other steps computed with it."""
        cheb, eucl = _step_parts(steps)
        return cheb * h + self.alpha * eucl * h

    def local_costs(self, da: np.ndarray, db: np.ndarray, h: float) -> np.ndarray:
        """Eq. 12 divided by ``h``: the Chebyshev and the Euclidean parts of the two segments
        are summed before they are combined, so equal costs compare exactly equal (integer
        steps up to the square roots)."""
        ca, ea = _step_parts(da)
        cb, eb = _step_parts(db)
        return self.combine(ca + cb, ea + eb)

    def path_cost(self, lengths: np.ndarray) -> float:
        return float(self.combine(*sums(lengths)))

    def grid_path_cost(self, idx: np.ndarray, h: float) -> float:
        """``S_inf + alpha S_2`` of a grid path from its integer steps."""
        d = np.diff(np.asarray(idx, dtype=np.int64), axis=0)
        if not len(d):
            return 0.0
        cheb, eucl = _step_parts(d)
        return float(int(cheb.sum()) * h + self.alpha * float(eucl.sum()) * h)

    def bound(self, s_min: float, chord: float) -> float:
        """``s_min + alpha chord``: the bound on ``S_inf`` plus the straight line's ``S_2``
        (docs/method.md#the-lower-bound)."""
        return float(self.combine(s_min, chord))

    def describe(self) -> dict:
        return {**super().describe(), "alpha": self.alpha, "vmax": self.vmax}


__all__ = ["Objective", "PaperObjective", "grid_sums", "sums"]
