"""The workpiece: a binary matrix A over the output plane (paper eq. 11).

Pixel ``(m, n)``, ``m = 0..M``, ``n = 0..N`` (the matrix has M+1 rows along x and N+1
columns along y), stands for the point

    (xmin + m/M (xmax - xmin),  ymin + n/N (ymax - ymin)),

and ``A[m, n] = 1`` means forbidden. Outside the extent there is no workpiece.

Sources: ``.npy`` and ``.csv`` hold A itself (rows along x, columns along y); ``.png`` is a
picture as a person looks at it: image row 0 is the top (largest y), image column 0 the
left (smallest x), and pixels darker than ``threshold`` (0-255) are forbidden. Shapes
(``rect: [xmin, xmax, ymin, ymax]``, ``disc: [cx, cy, radius]``, ``polygon: [[x, y], ...]``)
forbid every pixel point inside them, boundary included.
"""

from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

import numpy as np

from framework.base.errors import TripodError


@dataclass(frozen=True, eq=False)
class Workpiece:
    """Forbidden pixels ``A`` (bool, ``(M+1, N+1)``) on ``extent = (xmin, xmax, ymin, ymax)``."""

    A: np.ndarray
    extent: tuple[float, float, float, float]

    def __post_init__(self) -> None:
        A = np.asarray(self.A)
        if A.ndim != 2 or min(A.shape) < 2:
            raise TripodError(f"workpiece: A must be a 2-D matrix with at least 2x2 pixels (got shape {A.shape})")
        xmin, xmax, ymin, ymax = (float(v) for v in self.extent)
        if not (xmin < xmax and ymin < ymax):
            raise TripodError(f"workpiece.extent: need xmin < xmax and ymin < ymax (got {list(self.extent)})")
        # one dtype and layout whatever the source (a PNG gives a flipped view): the kernels
        # then have one specialisation and no source triggers a compile inside a timed build
        object.__setattr__(self, "A", np.ascontiguousarray(A, dtype=np.bool_))
        object.__setattr__(self, "extent", (xmin, xmax, ymin, ymax))

    @property
    def spacing(self) -> tuple[float, float]:
        """Pixel pitch (dx, dy) = ((xmax - xmin)/M, (ymax - ymin)/N)."""
        xmin, xmax, ymin, ymax = self.extent
        return (xmax - xmin) / (self.A.shape[0] - 1), (ymax - ymin) / (self.A.shape[1] - 1)

    def pixel_xy(self, m: np.ndarray, n: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Paper eq. 11: the point a pixel stands for."""
        xmin, xmax, ymin, ymax = self.extent
        M, N = self.A.shape[0] - 1, self.A.shape[1] - 1
        return xmin + m / M * (xmax - xmin), ymin + n / N * (ymax - ymin)

    @cached_property
    def forbidden_points(self) -> np.ndarray:
        """(K, 2) coordinates of the forbidden pixels."""
        m, n = np.nonzero(self.A)
        return np.column_stack(self.pixel_xy(m, n))

    def digest(self) -> str:
        h = hashlib.sha256(np.packbits(self.A).tobytes())
        h.update(repr((self.A.shape, self.extent)).encode())
        return h.hexdigest()[:16]

    def clearance(self, xy: np.ndarray) -> np.ndarray:
        """Exact distance from each point ``(..., 2)`` to the nearest forbidden pixel (inf if none).

        The nearest forbidden pixel is a boundary one (``boundary_points``) or the pixel
        nearest the point: from a pixel whose four neighbours are forbidden, the neighbour
        towards a point more than half a pixel away along an axis is closer. So the distance
        is the least over the boundary pixels and that one pixel, without a k-d tree (scipy's
        import is most of a command's start-up) unless there are very many of both."""
        xy = np.asarray(xy, dtype=float)
        pts = xy.reshape(-1, 2)
        bnd = self.boundary_points
        if len(bnd) == 0:
            return np.full(xy.shape[:-1], np.inf)
        if len(pts) * len(bnd) > _BRUTE_PAIRS:
            d = self._tree.query(pts)[0]
        else:
            d = np.full(len(pts), np.inf)
            step = max(1, _CHUNK_PAIRS // len(bnd))
            for s in range(0, len(pts), step):
                diff = pts[s : s + step, None, :] - bnd[None, :, :]
                d[s : s + step] = np.sqrt(np.einsum("kbi,kbi->kb", diff, diff).min(axis=1))
        return np.minimum(d, self._own_pixel_distance(pts)).reshape(xy.shape[:-1])

    def _own_pixel_distance(self, pts: np.ndarray) -> np.ndarray:
        """Distance to the pixel nearest each point where that pixel is forbidden, else inf."""
        xmin, _, ymin, _ = self.extent
        dx, dy = self.spacing
        with np.errstate(invalid="ignore"):
            m = np.clip(np.rint((pts[:, 0] - xmin) / dx), 0, self.A.shape[0] - 1)
            n = np.clip(np.rint((pts[:, 1] - ymin) / dy), 0, self.A.shape[1] - 1)
        ok = np.isfinite(m) & np.isfinite(n)
        mi, ni = np.where(ok, m, 0).astype(np.int64), np.where(ok, n, 0).astype(np.int64)
        px, py = self.pixel_xy(mi, ni)
        own = np.hypot(pts[:, 0] - px, pts[:, 1] - py)
        return np.where(ok & self.A[mi, ni], own, np.inf)

    @cached_property
    def boundary_points(self) -> np.ndarray:
        """(K, 2) coordinates of the forbidden pixels with a free 4-neighbour or on the edge
        of the matrix (outside the extent there is no workpiece)."""
        P = np.pad(self.A, 1, constant_values=False)
        inner = P[:-2, 1:-1] & P[2:, 1:-1] & P[1:-1, :-2] & P[1:-1, 2:]
        m, n = np.nonzero(self.A & ~inner)
        return np.column_stack(self.pixel_xy(m, n))

    @cached_property
    def _tree(self):
        from scipy.spatial import cKDTree  # start-up cost: only for very many points and pixels

        return cKDTree(self.boundary_points)

    def padded_distance(self, R: float) -> tuple[np.ndarray, int]:
        """Euclidean distance transform of the free pixels on a grid padded by ``pad`` pixels.

        ``D[m + pad, n + pad]`` is the exact distance from pixel point (m, n) to the nearest
        forbidden pixel; points more than ``pad`` pixels outside the extent are farther than
        ``R`` from every pixel. Used by the B builder to decide most cells without a scan.
        """
        dx, dy = self.spacing
        pad = int(math.ceil(R / min(dx, dy))) + 2
        free = np.pad(~self.A, pad, constant_values=True)
        if not self.A.any():
            return np.full(free.shape, np.inf), pad
        return distance_transform(free, (dx, dy)), pad

    def signed_distance(self) -> np.ndarray:
        """Signed distance field on the pixel grid: > 0 outside the workpiece, < 0 inside."""
        dx, dy = self.spacing
        if not self.A.any():
            return np.full(self.A.shape, np.inf)
        outside = distance_transform(~self.A, (dx, dy))
        inside = distance_transform(self.A, (dx, dy))
        return np.where(self.A, -inside, outside)


def distance_transform(a: np.ndarray, sampling: tuple[float, float],
                       threads: int | None = None) -> np.ndarray:
    """Euclidean distance from every element of the 2-D array ``a`` to its nearest zero element,
    with grid spacing ``sampling`` per axis: the same array as
    ``scipy.ndimage.distance_transform_edt(a, sampling=sampling)``, bit for bit, in C
    (framework/base/native/edt.c) and without scipy's start-up cost. Without any zero element the
    values are scipy's too (distances to a placeholder feature at (-1, 0)). ``threads``
    (default: ``native.threads`` of the size) changes the time, never the result."""
    from framework.base import native

    a = np.ascontiguousarray(a)
    if a.ndim != 2:
        raise ValueError(f"distance_transform: expected a 2-d array, got shape {a.shape}")
    s0, s1 = (float(s) for s in sampling)
    if not (s0 > 0 and s1 > 0 and math.isfinite(s0) and math.isfinite(s1)):
        raise ValueError(f"distance_transform: sampling must be positive and finite, got {sampling}")
    out = np.empty(a.shape, dtype=np.float64)
    if a.size == 0:
        return out
    u8 = a.astype(bool).view(np.uint8) if a.dtype != np.bool_ else a.view(np.uint8)
    f = native.fn("tp_edt", native.I32, native.PTR, native.I64, native.I64, native.F64,
                  native.F64, native.PTR, native.I32)
    nt = native.threads(int(a.size)) if threads is None else max(1, int(threads))
    if f(native.ptr(u8), a.shape[0], a.shape[1], s0, s1, native.ptr(out), nt) != 0:
        raise MemoryError("distance_transform: out of memory in the native kernel")
    return out


#: point-pixel pairs up to which ``clearance`` compares directly (above: a k-d tree), and per chunk
_BRUTE_PAIRS = 1 << 24
_CHUNK_PAIRS = 1 << 18


def rasterize_shapes(
    shapes: list[dict], extent: tuple[float, float, float, float], size: tuple[int, int]
) -> np.ndarray:
    """A from shapes: a pixel is forbidden when its point (eq. 11) lies in a shape."""
    nx, ny = (int(v) for v in size)
    if nx < 2 or ny < 2:
        raise TripodError(f"workpiece.size: need at least 2 pixels along x and y (got {list(size)})")
    xmin, xmax, ymin, ymax = extent
    X, Y = np.meshgrid(np.linspace(xmin, xmax, nx), np.linspace(ymin, ymax, ny), indexing="ij")
    pts = np.column_stack([X.ravel(), Y.ravel()])
    return shapes_mask(shapes, pts, where="workpiece.shapes").reshape(nx, ny)


def shapes_mask(shapes: list[dict], pts: np.ndarray, where: str) -> np.ndarray:
    """Points ``(K, d)`` inside any shape (boundary included) of ``rect``/``disc``/``polygon``."""
    d = pts.shape[1]
    inside = np.zeros(len(pts), dtype=bool)
    eps = 1e-12
    for i, shape in enumerate(shapes):
        if not isinstance(shape, dict) or len(shape) != 1:
            raise TripodError(f"{where}[{i}]: each shape is one of {{rect: ...}}, {{disc: ...}}, {{polygon: ...}} (got {shape!r})")
        (kind, v), = shape.items()
        try:
            if kind == "rect":
                v = np.asarray(v, dtype=float)
                if v.shape != (2 * d,):
                    raise ValueError(f"rect needs {2 * d} numbers [min1, max1, min2, max2, ...]")
                lo, hi = v[0::2], v[1::2]
                if np.any(lo > hi):
                    raise ValueError("rect has min > max")
                inside |= np.all((pts >= lo - eps) & (pts <= hi + eps), axis=1)
            elif kind == "disc":
                v = np.asarray(v, dtype=float)
                if v.shape != (d + 1,) or v[-1] < 0:
                    raise ValueError(f"disc needs {d + 1} numbers [c1, ..., c{d}, radius >= 0]")
                inside |= np.sum((pts - v[:-1]) ** 2, axis=1) <= v[-1] ** 2 * (1 + 1e-12) + eps
            elif kind == "polygon":
                from matplotlib.path import Path as MplPath

                poly = np.asarray(v, dtype=float)
                if d != 2 or poly.ndim != 2 or poly.shape[1] != 2 or len(poly) < 3:
                    raise ValueError("polygon needs at least 3 [x, y] vertices (2-D only)")
                path = MplPath(poly)
                r = 1e-9 * float(np.ptp(poly))
                # contains_points' radius sign depends on orientation; take both to include the boundary
                inside |= path.contains_points(pts, radius=r) | path.contains_points(pts, radius=-r)
            else:
                from framework.base.errors import did_you_mean

                raise ValueError(f"unknown shape '{kind}'{did_you_mean(kind, ['rect', 'disc', 'polygon'])}")
        except (TypeError, ValueError) as e:
            raise TripodError(f"{where}[{i}]: {e} (got {shape!r})") from None
    return inside


def load_matrix(path: Path, what: str, threshold: float = 128.0) -> np.ndarray:
    """A binary matrix from ``.npy``/``.csv`` (as stored) or ``.png`` (a picture, row 0 on top)."""
    path = Path(path)
    if not path.exists():
        raise TripodError(f"{what}: file not found: {path}")
    suffix = path.suffix.lower()
    try:
        if suffix == ".npy":
            arr = np.load(path, allow_pickle=False)
        elif suffix == ".csv":
            arr = np.loadtxt(path, delimiter=",", ndmin=2)
        elif suffix == ".png":
            from PIL import Image

            with Image.open(path) as im:
                gray = np.asarray(im.convert("L"), dtype=float)
            # picture rows run from the top (largest y) down; columns from smallest x
            arr = (gray < threshold).T[:, ::-1]
        else:
            raise TripodError(f"{what}: unsupported file type '{suffix}' (use .npy, .png or .csv): {path}")
    except TripodError:
        raise
    except Exception as e:  # corrupt files raise many different things
        raise TripodError(f"{what}: cannot read {path}: {type(e).__name__}: {e}") from None
    arr = np.asarray(arr)
    if arr.dtype == object or not (np.issubdtype(arr.dtype, np.number) or arr.dtype == bool):
        raise TripodError(f"{what}: {path} does not hold a numeric matrix (dtype {arr.dtype})")
    if not np.all(np.isfinite(arr.astype(float))):
        raise TripodError(f"{what}: {path} contains NaN or infinite values")
    return arr != 0
