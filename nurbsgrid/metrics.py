"""Metrics of a structured surface grid.

Cells are the quadrilaterals (l, m), (l+1, m), (l+1, m+1), (l, m+1) of a
``(nl, nm, 3)`` grid. A cell with a side of zero length (at a pole) is *degenerate*:
it counts apart and is left out of the angle and area metrics.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from . import _validate
from ._jit import jit
from .parameter_space import cross3, norm3

__all__ = ["Quality", "quality", "fold_mask", "folded_cells", "knife_points", "FOLD_COSINE", "KNIFE_COSINE"]

FOLD_COSINE = -0.5  # cells whose normals turn by more than 120 degrees are folded


@dataclass(frozen=True)
class Quality:
    """Grid metrics.

    Attributes
    ----------
    skewness_max, skewness_mean : float
        Equiangle skewness ``max((amax - 90) / 90, (90 - amin) / 90)`` over the
        corner angles of each cell, in degrees (0 for a rectangle, 1 for a fold).
    length_ratio_i, length_ratio_j : float
        Largest ratio of neighbouring cell lengths along i and along j (>= 1).
    aspect_ratio : float
        Largest cell aspect ratio (mean i-length over mean j-length, or its inverse).
    area_ratio : float
        Largest over smallest cell area.
    folded : int
        Cells whose normal is turned by more than 120 degrees from the normal of a
        neighbour across one of their sides (looking through cells of zero area):
        the grid folds there. :func:`fold_mask` says which.
    degenerate : int
        Cells with a side of zero length.
    distance_max, distance_mean : float or None
        Distance of the grid points to the true surface, when a surface was given.
    """

    skewness_max: float
    skewness_mean: float
    length_ratio_i: float
    length_ratio_j: float
    aspect_ratio: float
    area_ratio: float
    folded: int
    degenerate: int
    distance_max: float | None = None
    distance_mean: float | None = None

    def as_dict(self) -> dict[str, Any]:
        return asdict(self)

    def __str__(self) -> str:
        rows = [
            ("equiangle skewness max / mean", f"{self.skewness_max:.4f} / {self.skewness_mean:.4f}"),
            ("neighbour length ratio i / j", f"{self.length_ratio_i:.4f} / {self.length_ratio_j:.4f}"),
            ("aspect ratio max", f"{self.aspect_ratio:.4f}"),
            ("cell area ratio max/min", f"{self.area_ratio:.4f}"),
            ("folded / degenerate cells", f"{self.folded} / {self.degenerate}"),
        ]
        if self.distance_max is not None:
            rows.append(
                ("distance to surface max / mean", f"{self.distance_max:.3e} / {self.distance_mean:.3e}")
            )
        width = max(len(r[0]) for r in rows)
        return "\n".join(f"{name:<{width}}  {value}" for name, value in rows)


def fold_mask(points: Any) -> np.ndarray:
    """Which cells fold.

    A cell folds when its orientation (the normal of its diagonals) is turned by more
    than 120 degrees from that of a neighbour across a common side: a fold turns it by
    about 180, whereas a coarse grid on a round leading edge may turn it by 90 or a
    little more. Cells of zero area (a row collapsed to a line) are looked through: the
    cells on their two sides are compared, so a grid that reverses across a collapsed
    row folds there. Cells are not compared across a side of zero length: at a pole (a
    grid line whose points coincide) the triangles around the pole do not fold. Nor are
    the two cells that meet at a knife point (:func:`knife_points`: a boundary line of
    the grid runs back along itself there, as it does along a section collapsed to its
    chord): the surface closes on itself there and they meet back to back, as its two
    sheets do.

    Parameters
    ----------
    points : (nl, nm, 3) float, or a SurfaceGrid

    Returns
    -------
    (nl - 1, nm - 1) bool
        True for each folded cell ``(l, m)``, the cell with corners ``(l, m)`` and
        ``(l + 1, m + 1)``. Cells of zero area are never marked.
    """
    p = _scaled(_validate.grid_array("points", _points_of(points), 3))
    nl, nm = p.shape[:2]
    mask = np.zeros((nl - 1, nm - 1), dtype=np.bool_)
    unit = np.empty((3, nl - 1, nm - 1))
    solid = np.empty((nl - 1, nm - 1), dtype=np.bool_)
    open_j = np.empty((nl - 1, nm - 2), dtype=np.bool_)
    open_i = np.empty((nl - 2, nm - 1), dtype=np.bool_)
    common = _fold_cells(p, mask, unit, solid, open_j, open_i)
    knife = _knife(p)
    if common and not knife.any():
        return mask
    # the side between the two cells at a knife point is not crossed
    open_i[:, 0] &= ~knife[1:-1, 0]
    open_i[:, -1] &= ~knife[1:-1, -1]
    open_j[0, :] &= ~knife[0, 1:-1]
    open_j[-1, :] &= ~knife[-1, 1:-1]
    # cells of zero area or sides of zero length: looked through, or not crossed
    mask = _reversed_across(unit, solid, open_j)
    mask |= _reversed_across(unit.transpose(0, 2, 1), solid.T, open_i.T).T
    return mask


# A boundary line of a grid that turns by more than this at a point runs back along
# itself there: the cosine of 179.99 degrees
KNIFE_COSINE = -1.0 + 1e-8


def knife_points(points: Any) -> np.ndarray:
    """The grid's knife points: the points of its four boundary lines (their corners
    apart) at which the line turns back along itself (by more than 179.99 degrees),
    as a side of a face does along a section collapsed to its chord (a wing's root or
    tip of zero thickness): there the surface closes on itself, and the cells on
    either side of the point meet back to back.

    Parameters
    ----------
    points : (nl, nm, 3) float, or a SurfaceGrid

    Returns
    -------
    (nl, nm) bool
        False everywhere but on the boundary lines.
    """
    return _knife(_validate.grid_array("points", _points_of(points), 3))


def _knife(p: np.ndarray) -> np.ndarray:
    """:func:`knife_points` of a validated grid."""
    knife = np.zeros(p.shape[:2], dtype=np.bool_)
    _knife_points(np.ascontiguousarray(p, dtype=np.float64), knife)
    return knife


def _knife_points_vectorized(p, knife):
    """:func:`_knife_points` with numpy (its operations, its bits)."""
    nl, nm = p.shape[:2]
    if max(nl, nm) < 3:
        return
    # the boundary as one line: j = 0, i = nl - 1, j = nm - 1 and i = 0 (the last two
    # reversed), each corner once; the turns at the corners are left out
    ring = np.concatenate([p[:, 0], p[-1, 1:], p[-2::-1, -1], p[0, -2:0:-1]])
    d = np.diff(ring, axis=0, append=ring[:1])
    a, b = np.roll(d, 1, axis=0), d  # into and out of each point
    dot = np.einsum("...k,...k->...", a, b)
    if not (dot < 0.0).any():  # the common case: the boundary turns by less than 90 degrees
        return
    size = np.sqrt(np.einsum("...k,...k->...", a, a) * np.einsum("...k,...k->...", b, b))
    turned = (size > 0) & (dot < KNIFE_COSINE * size)
    turned[[0, nl - 1, nl + nm - 2, 2 * nl + nm - 3]] = False  # the corners
    knife[:, 0] |= turned[:nl]
    knife[-1, :] |= turned[nl - 1 : nl + nm - 1]
    knife[::-1, -1] |= turned[nl + nm - 2 : 2 * nl + nm - 2]
    knife[0, :0:-1] |= turned[2 * nl + nm - 3 :]


@jit(work=lambda p, knife: 40 + (p.shape[0] + p.shape[1]) // 4, vectorized=_knife_points_vectorized)
def _knife_points(p, knife):
    """knife[l, m]: the grid's boundary line through the point (l, m) turns back along
    itself there (corners apart; ``knife`` False on entry). The sums of three products
    in numpy's order (``einsum`` over a last axis of three adds the first and the third
    first)."""
    nl, nm = p.shape[0], p.shape[1]
    for l in range(1, nl - 1):
        knife[l, 0] = _turns_back(p, l - 1, 0, l, 0, l + 1, 0)
        knife[l, nm - 1] = knife[l, nm - 1] or _turns_back(p, l - 1, nm - 1, l, nm - 1, l + 1, nm - 1)
    for m in range(1, nm - 1):
        knife[0, m] = knife[0, m] or _turns_back(p, 0, m - 1, 0, m, 0, m + 1)
        knife[nl - 1, m] = knife[nl - 1, m] or _turns_back(p, nl - 1, m - 1, nl - 1, m, nl - 1, m + 1)


@jit(inline="always")
def _turns_back(p, la, ma, l, m, lb, mb):
    """Kernel helper: whether the line through p[la, ma], p[l, m], p[lb, mb] turns
    back at p[l, m] (by more than the angle of KNIFE_COSINE)."""
    ax, ay, az = _diagonal(p, la, ma, l, m)
    bx, by, bz = _diagonal(p, l, m, lb, mb)
    dot = ax * bx + az * bz + ay * by
    size = np.sqrt((ax * ax + az * az + ay * ay) * (bx * bx + bz * bz + by * by))
    return size > 0.0 and dot < KNIFE_COSINE * size


def _fold_cells_vectorized(p, mask, unit, solid, open_j, open_i):
    """:func:`_fold_cells` with numpy (its operations, its bits)."""
    _, _, li, lj, tiny = _edges(p)
    d1, d2, normal = _diagonals(p)
    size = np.sqrt(np.einsum("k...,k...->...", normal, normal))
    reach = np.einsum("k...,k...->...", d1, d1) * np.einsum("k...,k...->...", d2, d2)
    solid[:] = size > FLAT_SINE * np.sqrt(reach)
    unit[:] = normal / np.where(solid, size, 1.0)
    unit[:, ~solid] = 0.0
    open_j[:] = li[:, 1:-1] > tiny
    open_i[:] = lj[1:-1, :] > tiny
    if not (solid.all() and open_j.all() and open_i.all()):
        return False
    # the common case: each cell against the next, along j and along i
    rev = np.einsum("k...,k...->...", unit[:, :, 1:], unit[:, :, :-1]) < FOLD_COSINE
    mask[:, 1:] |= rev
    mask[:, :-1] |= rev
    rev = np.einsum("k...,k...->...", unit[:, 1:], unit[:, :-1]) < FOLD_COSINE
    mask[1:] |= rev
    mask[:-1] |= rev
    return True


@jit(work=lambda p, mask, unit, solid, open_j, open_i: 300 + p.shape[0] * p.shape[1] // 4,
     vectorized=_fold_cells_vectorized)
def _fold_cells(p, mask, unit, solid, open_j, open_i):
    """The cells' unit normals (zero where a cell has no area), which have an area
    (``solid``), which sides between cells have a length (``open_j``: the i-edges at
    j = 1 .. nm - 2, ``open_i``: the j-edges at i = 1 .. nl - 2), and where all do (True
    is returned), ``mask``: the cells whose normal is reversed from a neighbour's.

    The sums of three products are in numpy's order: ``einsum`` over a leading axis adds
    them one after another; over a last axis of three (the edges' lengths) it adds the
    first and the third first.
    """
    nl, nm = p.shape[0], p.shape[1]
    scale = 0.0
    for c in range(3):  # the largest extent of a coordinate
        lo = p[0, 0, c]
        hi = lo
        for l in range(nl):
            for m in range(nm):
                x = p[l, m, c]
                lo = min(lo, x)
                hi = max(hi, x)
        scale = max(scale, hi - lo)
    tiny = 1e-12 * max(scale, 2.2250738585072014e-308)
    common = True
    for l in range(nl - 1):
        for m in range(nm - 1):
            d1x, d1y, d1z = _diagonal(p, l, m, l + 1, m + 1)
            d2x, d2y, d2z = _diagonal(p, l + 1, m, l, m + 1)
            n0, n1, n2 = _cross(d1x, d1y, d1z, d2x, d2y, d2z)
            size = np.sqrt(n0 * n0 + n1 * n1 + n2 * n2)
            reach = (d1x * d1x + d1y * d1y + d1z * d1z) * (d2x * d2x + d2y * d2y + d2z * d2z)
            if size > FLAT_SINE * np.sqrt(reach):
                solid[l, m] = True
                unit[0, l, m] = n0 / size
                unit[1, l, m] = n1 / size
                unit[2, l, m] = n2 / size
            else:
                solid[l, m] = False
                unit[0, l, m] = unit[1, l, m] = unit[2, l, m] = 0.0
                common = False
    for l in range(nl - 1):
        for m in range(1, nm - 1):
            ex = p[l + 1, m, 0] - p[l, m, 0]
            ey = p[l + 1, m, 1] - p[l, m, 1]
            ez = p[l + 1, m, 2] - p[l, m, 2]
            open_j[l, m - 1] = np.sqrt(ex * ex + ez * ez + ey * ey) > tiny
            common = common and open_j[l, m - 1]
    for l in range(1, nl - 1):
        for m in range(nm - 1):
            ex = p[l, m + 1, 0] - p[l, m, 0]
            ey = p[l, m + 1, 1] - p[l, m, 1]
            ez = p[l, m + 1, 2] - p[l, m, 2]
            open_i[l - 1, m] = np.sqrt(ex * ex + ez * ez + ey * ey) > tiny
            common = common and open_i[l - 1, m]
    if not common:
        return False
    for l in range(nl - 1):
        for m in range(nm - 1):
            if m + 1 < nm - 1:
                dot = unit[0, l, m + 1] * unit[0, l, m] + unit[1, l, m + 1] * unit[1, l, m] + unit[2, l, m + 1] * unit[2, l, m]
                if dot < FOLD_COSINE:
                    mask[l, m] = mask[l, m + 1] = True
            if l + 1 < nl - 1:
                dot = unit[0, l + 1, m] * unit[0, l, m] + unit[1, l + 1, m] * unit[1, l, m] + unit[2, l + 1, m] * unit[2, l, m]
                if dot < FOLD_COSINE:
                    mask[l, m] = mask[l + 1, m] = True
    return True


@jit(inline="always")
def _cell_normal(p, l, m):
    """Kernel helper: d1 x d2 of cell (l, m) of a grid (nl, nm, 3), its diagonals
    d1 = p[l+1, m+1] - p[l, m] and d2 = p[l, m+1] - p[l+1, m] (``np.cross``'s bits)."""
    d1x, d1y, d1z = _diagonal(p, l, m, l + 1, m + 1)
    d2x, d2y, d2z = _diagonal(p, l + 1, m, l, m + 1)
    return _cross(d1x, d1y, d1z, d2x, d2y, d2z)


@jit(inline="always")
def _cross(ax, ay, az, bx, by, bz):
    """Kernel helper: a x b, as three numbers."""
    return ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx


@jit(inline="always")
def _diagonal(p, la, ma, lb, mb):
    """Kernel helper: p[lb, mb] - p[la, ma], as three numbers."""
    return p[lb, mb, 0] - p[la, ma, 0], p[lb, mb, 1] - p[la, ma, 1], p[lb, mb, 2] - p[la, ma, 2]


def _cells_turned_vectorized(points, b, i, j, out):
    """:func:`cells_turned` with numpy (its operations, its bits): each background patch's
    normal once, each cell taking that of its patch."""
    cell = cross3(points[1:, 1:] - points[:-1, :-1], points[:-1, 1:] - points[1:, :-1])
    if out.size < (b.shape[0] - 1) * (b.shape[1] - 1):  # fewer cells than patches: cell by cell
        patch = cross3(b[i + 1, j + 1] - b[i, j], b[i, j + 1] - b[i + 1, j])
        dot = np.einsum("...k,...k->...", cell, patch)
        size = norm3(cell) * norm3(patch)
    else:
        patches = cross3(b[1:, 1:] - b[:-1, :-1], b[:-1, 1:] - b[1:, :-1])
        k = (i.astype(np.intp) * (b.shape[1] - 1) + j).ravel()
        dot = np.einsum("...k,...k->...", cell, patches.reshape(-1, 3)[k].reshape(cell.shape))
        size = norm3(cell) * norm3(patches).ravel()[k].reshape(dot.shape)
    out[:] = dot < -0.5 * size


@jit(work=lambda points, b, i, j, out: 200 + out.size // 8, vectorized=_cells_turned_vectorized)
def cells_turned(points, b, i, j, out):
    """out[l, m]: cell (l, m) of the grid ``points`` turns by more than 120 degrees from
    the background patch (i[l, m], j[l, m]): the angle between the normals of their
    diagonals (d1 x d2, d1 from the first corner to the third, d2 from the fourth to
    the second). The dot product in numpy's order (``einsum`` over a last axis of three
    adds the first and the third product first)."""
    for l in range(out.shape[0]):
        for m in range(out.shape[1]):
            c0, c1, c2 = _cell_normal(points, l, m)
            q0, q1, q2 = _cell_normal(b, i[l, m], j[l, m])
            dot = c0 * q0 + c2 * q2 + c1 * q1
            size = np.sqrt(c0 * c0 + c1 * c1 + c2 * c2) * np.sqrt(q0 * q0 + q1 * q1 + q2 * q2)
            out[l, m] = dot < -0.5 * size


def folded_cells(points: Any) -> int:
    """The ``folded`` count of :func:`quality` alone: ``fold_mask(points).sum()``.

    Parameters
    ----------
    points : (nl, nm, 3) float, or a SurfaceGrid

    Returns
    -------
    int
    """
    return int(np.count_nonzero(fold_mask(points)))


def _points_of(points: Any) -> Any:
    """The points of a SurfaceGrid (or anything with ``points``), else ``points``."""
    return points if isinstance(points, np.ndarray) else getattr(points, "points", points)


def _scaled(p: np.ndarray) -> np.ndarray:
    """``p`` times the power of two that brings its extent near 1: exact (no rounding),
    and squares and cross products of coordinates near 1e200 do not overflow."""
    extent = float(np.max(np.abs(p)))
    if extent == 0.0:
        return p
    _, exponent = np.frexp(extent)
    return np.ldexp(p, -int(exponent)) if abs(int(exponent)) > 64 else p


def _edges(p: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, float]:
    """Edges along i and j, their lengths, and the length below which a side is none."""
    di = np.diff(p, axis=0)  # (nl-1, nm, 3): edges along i
    dj = np.diff(p, axis=1)  # (nl, nm-1, 3): edges along j
    # the largest extent of a coordinate (np.ptp of the (n, 3) points along axis 0 is 15x slower)
    scale = max(float(np.max([p[..., c].max() - p[..., c].min() for c in range(3)])), np.finfo(float).tiny)
    return di, dj, _norm(di), _norm(dj), 1e-12 * scale


def _norm(v: np.ndarray) -> np.ndarray:
    """Lengths along the last axis (``np.linalg.norm(v, axis=-1)``, twice as fast)."""
    return np.sqrt(np.einsum("...k,...k->...", v, v))


# A cell whose diagonals make an angle whose sine is below this has no area: it is
# looked through. Rounding of coordinates gives sines of about 1e-16 * (coordinate /
# cell size); a real cell this thin would have an aspect ratio of 1e8.
FLAT_SINE = 1e-8


def _diagonals(p: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The cells' diagonals d1 = p[l+1, m+1] - p[l, m], d2 = p[l, m+1] - p[l+1, m] and
    their cross product d1 x d2 (``np.cross``'s bits), coordinates first: each
    (3, nl - 1, nm - 1), contiguous."""
    c = np.ascontiguousarray(np.moveaxis(p, -1, 0))
    d1 = c[:, 1:, 1:] - c[:, :-1, :-1]
    d2 = c[:, :-1, 1:] - c[:, 1:, :-1]
    normal = np.stack([
        d1[1] * d2[2] - d1[2] * d2[1],
        d1[2] * d2[0] - d1[0] * d2[2],
        d1[0] * d2[1] - d1[1] * d2[0],
    ])  # fmt: skip
    return d1, d2, normal


def _reversed_across(unit: np.ndarray, solid: np.ndarray, open_side: np.ndarray) -> np.ndarray:
    """Cells whose normal is reversed from that of the previous solid cell along axis 1,
    where every side crossed between the two has a length (both cells are marked).

    unit : (3, a, b) unit normals; solid : (a, b) cells with an area;
    open_side : (a, b - 1) whether the side between cells k and k + 1 has a length.
    """
    a, b = solid.shape
    if b < 2:
        return np.zeros((a, b), bool)
    if solid.all() and open_side.all():  # the common case: each cell against the next
        rev = np.einsum("k...,k...->...", unit[:, :, 1:], unit[:, :, :-1]) < FOLD_COSINE
        mask = np.zeros((a, b), bool)
        mask[:, 1:] |= rev
        mask[:, :-1] |= rev
        return mask
    k = np.broadcast_to(np.arange(b), (a, b))
    last = np.maximum.accumulate(np.where(solid, k, -1), axis=1)
    prev = np.full((a, b), -1)
    prev[:, 1:] = last[:, :-1]  # the last solid cell before cell k
    closed = np.zeros((a, b), np.int64)  # closed[:, k]: zero-length sides among the first k
    closed[:, 1:] = np.cumsum(~open_side, axis=1)
    before = np.maximum(prev, 0)
    pair = solid & (prev >= 0) & (closed == np.take_along_axis(closed, before, axis=1))
    other = np.take_along_axis(unit, np.broadcast_to(before, unit.shape), axis=2)
    rev = pair & (np.einsum("k...,k...->...", unit, other) < FOLD_COSINE)
    mask = rev.copy()
    rows, cols = np.nonzero(rev)
    mask[rows, prev[rows, cols]] = True
    return mask


def quality(points: Any, *, surface: Any = None) -> Quality:
    """Metrics of a structured surface grid.

    Parameters
    ----------
    points : (nl, nm, 3) float, or a SurfaceGrid
        The grid. For a SurfaceGrid whose surface has ``distance``, that surface is
        used when ``surface`` is not given (as :meth:`SurfaceGrid.quality` does).
    surface : object with ``distance(points) -> (...,)``, optional
        The true surface; gives ``distance_max`` and ``distance_mean``.

    Returns
    -------
    Quality
    """
    if surface is None and not isinstance(points, np.ndarray):
        own = getattr(points, "surface", None)
        surface = own if callable(getattr(own, "distance", None)) else None
    original = _validate.grid_array("points", _points_of(points), 3)
    p = _scaled(original)
    di, dj, li, lj, tiny = _edges(p)
    # the four sides of each cell, counter-clockwise: bottom, right, top (reversed), left (reversed)
    sides = [di[:, :-1], dj[1:, :], -di[:, 1:], -dj[:-1, :]]
    lengths = [li[:, :-1], lj[1:, :], li[:, 1:], lj[:-1, :]]
    degenerate = np.any([L <= tiny for L in lengths], axis=0)
    ok = ~degenerate

    angles = []
    for k in range(4):
        a = -sides[k - 1]  # from the corner back along the previous side
        b = sides[k]
        with np.errstate(invalid="ignore", divide="ignore"):
            cos = np.einsum("...k,...k->...", a, b) / (lengths[k - 1] * lengths[k])
        angles.append(np.degrees(np.arccos(np.clip(cos, -1.0, 1.0))))
    angles = np.stack(angles)
    skew = np.maximum((angles.max(axis=0) - 90.0) / 90.0, (90.0 - angles.min(axis=0)) / 90.0)
    skew = skew[ok]

    normal = np.cross(p[1:, 1:] - p[:-1, :-1], p[:-1, 1:] - p[1:, :-1])
    area = 0.5 * np.linalg.norm(normal, axis=-1)
    folded = int(np.count_nonzero(fold_mask(p)))

    def neighbour_ratio(L: np.ndarray, axis: int) -> float:
        a = np.moveaxis(L, axis, 0)
        x, y = a[:-1], a[1:]
        keep = (x > tiny) & (y > tiny)
        if not keep.any():
            return 1.0
        r = x[keep] / y[keep]
        return float(np.max(np.maximum(r, 1.0 / r)))

    mean_i = 0.5 * (lengths[0] + lengths[2])
    mean_j = 0.5 * (lengths[1] + lengths[3])
    aspect = np.maximum(mean_i / np.where(ok, mean_j, 1.0), mean_j / np.where(ok, mean_i, 1.0))[ok]
    area_ok = area[ok]

    dmax = dmean = None
    if surface is not None:
        d = np.asarray(surface.distance(original), dtype=np.float64)
        dmax, dmean = float(d.max()), float(d.mean())
    return Quality(
        skewness_max=float(skew.max()) if skew.size else 0.0,
        skewness_mean=float(skew.mean()) if skew.size else 0.0,
        length_ratio_i=neighbour_ratio(li, 0),
        length_ratio_j=neighbour_ratio(lj, 1),
        aspect_ratio=float(aspect.max()) if aspect.size else 1.0,
        area_ratio=float(area_ok.max() / area_ok.min()) if area_ok.size and area_ok.min() > 0 else float("inf"),
        folded=folded,
        degenerate=int(np.count_nonzero(degenerate)),
        distance_max=dmax,
        distance_mean=dmean,
    )
