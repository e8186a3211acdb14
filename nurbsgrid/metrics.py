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

__all__ = ["Quality", "quality", "folded_cells", "FOLD_COSINE"]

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
        neighbour across one of their sides: the grid folds there.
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


def folded_cells(points: np.ndarray) -> int:
    """The ``folded`` count of :func:`quality` alone, without the other metrics.

    Parameters
    ----------
    points : (nl, nm, 3) float

    Returns
    -------
    int
    """
    p = _validate.grid_array("points", points, 3)
    _, _, li, lj, tiny = _edges(p)
    ok = (li[:, :-1] > tiny) & (lj[1:, :] > tiny) & (li[:, 1:] > tiny) & (lj[:-1, :] > tiny)
    normal = np.cross(p[1:, 1:] - p[:-1, :-1], p[:-1, 1:] - p[1:, :-1])
    return _folds(normal, 0.5 * np.linalg.norm(normal, axis=-1), ok)


def _edges(p: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, float]:
    """Edges along i and j, their lengths, and the length below which a side is none."""
    di = np.diff(p, axis=0)  # (nl-1, nm, 3): edges along i
    dj = np.diff(p, axis=1)  # (nl, nm-1, 3): edges along j
    scale = max(float(np.ptp(p.reshape(-1, 3), axis=0).max()), np.finfo(float).tiny)
    return di, dj, np.linalg.norm(di, axis=-1), np.linalg.norm(dj, axis=-1), 1e-12 * scale


def _folds(normal: np.ndarray, area: np.ndarray, ok: np.ndarray) -> int:
    """Non-degenerate cells across a common side from a cell whose normal is turned by
    more than 120 degrees: a fold turns them by about 180, whereas a coarse grid on a
    round leading edge may turn them by 90 or a little more."""
    with np.errstate(invalid="ignore", divide="ignore"):
        unit = np.where(area[..., None] > 0, normal / (2.0 * area[..., None]), 0.0)
    flip = np.zeros(unit.shape[:2], bool)
    across_i = np.einsum("...k,...k->...", unit[1:], unit[:-1]) < FOLD_COSINE
    across_j = np.einsum("...k,...k->...", unit[:, 1:], unit[:, :-1]) < FOLD_COSINE
    flip[1:] |= across_i
    flip[:-1] |= across_i
    flip[:, 1:] |= across_j
    flip[:, :-1] |= across_j
    return int(np.count_nonzero(flip & ok))


def quality(points: np.ndarray, *, surface: Any = None) -> Quality:
    """Metrics of a structured surface grid.

    Parameters
    ----------
    points : (nl, nm, 3) float
        The grid.
    surface : object with ``distance(points) -> (...,)``, optional
        The true surface; gives ``distance_max`` and ``distance_mean``.

    Returns
    -------
    Quality
    """
    p = _validate.grid_array("points", points, 3)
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
    folded = _folds(normal, area, ok)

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
        d = np.asarray(surface.distance(p), dtype=np.float64)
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
