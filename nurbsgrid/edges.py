"""The four sides of a CFD grid, placed on the background's boundary lines.

By default the CFD grid covers the whole background: its side ``jmin`` (m = 0) lies on
the background line j = 0, ``jmax`` on j = nj-1, ``imin`` (l = 0) on i = 0 and
``imax`` on i = ni-1, each running from low to high index.

Side points are placed by a :class:`~nurbsgrid.distribution.Distribution` of either

- ``"arclength"``: physical arc length along the boundary line (for CFD), or
- ``"parameter"``: the side's own coordinate in the chosen parameter space (the
  paper's experiment: with it, the arc-length space reproduces a uniform grid),

then mapped to the parameter space by linear interpolation along the boundary line
(the same as locating them in the boundary patches).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Union

import numpy as np

from .distribution import Distribution, Uniform
from .errors import InputError
from .options import EDGE_MEASURES, EdgeMeasure, SIDE_NAMES as SIDES
from .parameter_space import segment_lengths

__all__ = ["SIDES", "EDGE_MEASURES", "side_distributions", "boundary_sides", "side_lengths"]

DistributionSpec = Union[None, Distribution, Mapping[str, Distribution]]


def side_distributions(distribution: DistributionSpec) -> dict[str, Distribution]:
    """One distribution per side from None, one for all, or a mapping by side name."""
    if distribution is None:
        return {side: Uniform() for side in SIDES}
    if isinstance(distribution, Distribution):
        return {side: distribution for side in SIDES}
    if isinstance(distribution, Mapping):
        unknown = set(distribution) - set(SIDES)
        if unknown:
            raise InputError(
                f"distribution names unknown sides {sorted(unknown)}; the sides are {list(SIDES)}"
            )
        out = {side: distribution.get(side) or Uniform() for side in SIDES}
        for side, d in out.items():
            if not isinstance(d, Distribution):
                raise InputError(f"distribution for side {side} is not a Distribution: {d!r}")
        return out
    raise InputError(
        "distribution must be None, a Distribution, or a mapping of side names "
        f"{list(SIDES)} to Distributions; got {type(distribution).__name__}"
    )


def _boundary_lines(a: np.ndarray) -> dict[str, np.ndarray]:
    return {"imin": a[0, :], "imax": a[-1, :], "jmin": a[:, 0], "jmax": a[:, -1]}


def _chord(line: np.ndarray) -> np.ndarray:
    """Cumulative chord length along a polyline (n, k), from 0."""
    out = np.zeros(line.shape[0])
    np.cumsum(segment_lengths(line), out=out[1:])
    return out


def side_lengths(points: np.ndarray) -> dict[str, float]:
    """Physical length of each boundary line of a background grid."""
    return {side: float(_chord(line)[-1]) for side, line in _boundary_lines(points).items()}


def boundary_sides(
    points: np.ndarray,
    U: np.ndarray,
    V: np.ndarray,
    shape: tuple[int, int],
    distribution: DistributionSpec = None,
    edge_measure: EdgeMeasure = "arclength",
) -> dict[str, np.ndarray]:
    """Parameter-space points of the four sides of a (nl, nm) grid.

    Parameters
    ----------
    points : (ni, nj, 3) float
        The background grid.
    U, V : (ni, nj) float
        Its parameter space.
    shape : (nl, nm)
        Points of the CFD grid: sides jmin/jmax have nl, imin/imax nm.
    distribution : None, Distribution or mapping of side name to Distribution
    edge_measure : {"arclength", "parameter"}

    Returns
    -------
    dict of side name to (n, 2) float64
        The sides in the parameter space, corners shared exactly.
    """
    nl, nm = shape
    dists = side_distributions(distribution)
    phys = _boundary_lines(points)
    # the boundary lines of the parameter space (the background's whole (U, V) is not needed)
    par = {side: np.stack([u, v], axis=-1) for (side, u), v in zip(_boundary_lines(U).items(), _boundary_lines(V).values())}
    count = {"imin": nm, "imax": nm, "jmin": nl, "jmax": nl}
    # the coordinate that runs along each side in the parameter space
    along = {"imin": 1, "imax": 1, "jmin": 0, "jmax": 0}
    sides = {}
    for side in SIDES:
        chord = _chord(phys[side])
        length = chord[-1]
        if edge_measure == "arclength":
            measure = chord
            if not length > 0:
                # a collapsed side (a pole): spread its points in the parameter space
                measure = par[side][:, along[side]].copy()
            else:
                measure /= length
        else:
            measure = par[side][:, along[side]].copy()
        t = dists[side](count[side], length if length > 0 else 1.0)
        sides[side] = _interpolate_polyline(measure, par[side], t)
    # corners belong to two sides: make them identical
    sides["imin"][0] = sides["jmin"][0] = par["imin"][0]
    sides["imin"][-1] = sides["jmax"][0] = par["imin"][-1]
    sides["imax"][0] = sides["jmin"][-1] = par["imax"][0]
    sides["imax"][-1] = sides["jmax"][-1] = par["imax"][-1]
    return sides


def _interpolate_polyline(measure: np.ndarray, line: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Points of a polyline (n, k) at the values t of a non-decreasing measure (n,)."""
    k = np.clip(np.searchsorted(measure, t, side="right") - 1, 0, measure.size - 2)
    span = measure[k + 1] - measure[k]
    with np.errstate(invalid="ignore", divide="ignore"):
        f = np.where(span > 0, (t - measure[k]) / span, 0.0)
    f = np.clip(f, 0.0, 1.0)[:, None]
    return (1.0 - f) * line[k] + f * line[k + 1]
