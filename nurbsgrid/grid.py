"""The two grids of the method: the background grid and the CFD surface grid.

Both are ij-indexed: axis 0 is i (the first parameter direction), axis 1 is j.
Points are ``(ni, nj, 3) float64`` everywhere in nurbsgrid.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Protocol, runtime_checkable

import numpy as np

from . import _validate

if TYPE_CHECKING:
    from .metrics import Quality

__all__ = ["Surface", "BackgroundGrid", "SearchStats", "SurfaceGrid"]


@runtime_checkable
class Surface(Protocol):
    """An exact surface, evaluated at native parameters.

    ``evaluate(uv)`` takes ``(..., 2)`` native (u, v) and returns ``(..., 3)`` points.
    An evaluator may also have ``distance(points) -> (...,)``, the distance of each
    point to the surface, which :func:`nurbsgrid.quality` uses when given.
    """

    def evaluate(self, uv: np.ndarray) -> np.ndarray: ...


@dataclass(frozen=True, eq=False)
class BackgroundGrid:
    """A structured grid of points sampled on a surface.

    Parameters
    ----------
    points : (ni, nj, 3) float
        The background surface grid.
    uv : (ni, nj, 2) float, optional
        The native surface parameters of each sample (needed for ``exact=True``).
    surface : Surface, optional
        The exact surface, evaluated at native parameters.
    name : str
        A name for the grid, carried to the CFD grid made on it.
    periodic : bool
        True when the grid closes on itself along i: ``points[-1] == points[0]``
        (a face closed by a seam; its ``uv[-1]`` is ``uv[0]`` shifted by a period).
    """

    points: np.ndarray
    uv: np.ndarray | None = None
    surface: Surface | None = None
    name: str = "block"
    periodic: bool = False

    def __post_init__(self) -> None:
        points = _validate.grid_array("points", self.points, 3)
        object.__setattr__(self, "points", points)
        if self.uv is not None:
            uv = _validate.grid_array("uv", self.uv, 2)
            if uv.shape[:2] != points.shape[:2]:
                raise _validate.InputError(
                    f"uv has shape {uv.shape[:2]} but points have {points.shape[:2]}"
                )
            object.__setattr__(self, "uv", uv)
        _check_spread(points, self.name)
        if self.surface is not None and not callable(getattr(self.surface, "evaluate", None)):
            raise _validate.InputError(
                f"surface must have an evaluate(uv) method; got {type(self.surface).__name__}"
            )

    @property
    def shape(self) -> tuple[int, int]:
        """(ni, nj)."""
        return self.points.shape[0], self.points.shape[1]

    def __repr__(self) -> str:
        extra = ", uv" * (self.uv is not None) + ", surface" * (self.surface is not None)
        return f"BackgroundGrid({self.name!r}, {self.shape[0]}x{self.shape[1]}{extra}{', periodic' * self.periodic})"


# Coordinates beyond this (or a spread below its inverse) overflow (underflow) float64
# in the squares and cross products the method takes of them.
MAX_COORDINATE = 1e150

# A background whose cells' diagonals make angles with sines below this on average has
# no area. Rounding gives about 1e-16 * (coordinate / cell size); a real grid this flat
# would be a strip 1e8 times longer than wide.
FLAT_SINE = 1e-8


def _check_spread(points: np.ndarray, name: str) -> None:
    """Refuse a background that cannot be gridded in float64 or has no area.

    A pole (a grid line whose points coincide) or a collapsed side is fine: only a grid
    whose points all coincide, or whose every cell has zero area (all points on a line),
    is refused, as are coordinates whose squares overflow.
    """
    flat = points.reshape(-1, 3)
    big = float(max(-points.min(), points.max()))
    if big > MAX_COORDINATE:
        raise _validate.InputError(
            f"background {name!r} has a coordinate of magnitude {big:.3g}, above "
            f"{MAX_COORDINATE:.0e}: its squares overflow float64 (scale the model)"
        )
    spread = max(float(np.ptp(points[..., k])) for k in range(3))  # (n, 3).min(axis=0) is slow
    if spread <= 8.0 * np.finfo(np.float64).eps * big or spread == 0.0:
        raise _validate.InputError(
            f"background {name!r}: all {flat.shape[0]} points coincide at "
            f"({flat[0, 0]:.6g}, {flat[0, 1]:.6g}, {flat[0, 2]:.6g})"
        )
    if spread < 1.0 / MAX_COORDINATE:
        raise _validate.InputError(
            f"background {name!r} spans only {spread:.3g}, below {1.0 / MAX_COORDINATE:.0e}: "
            f"its squares underflow float64 (scale the model)"
        )
    # a grid with area shows it on a coarse subgrid already; only a flat-looking one is
    # looked at whole (its area may be between the subgrid's lines)
    ni, nj = points.shape[:2]
    coarse = points[:: max(1, (ni - 1) // 32), :: max(1, (nj - 1) // 32)]
    if not (_has_area(coarse, flat[0], spread) or _has_area(points, flat[0], spread)):
        raise _validate.InputError(
            f"background {name!r} has no area: its {flat.shape[0]} points lie on a line "
            f"(or a curve), spanning {spread:.6g}"
        )


def _has_area(points: np.ndarray, origin: np.ndarray, spread: float) -> bool:
    """Whether the cells' diagonals make angles with sines above FLAT_SINE on average."""
    p = np.moveaxis((points - origin) / spread, -1, 0)  # (3, ni, nj), near 1 in size
    d1 = p[:, 1:, 1:] - p[:, :-1, :-1]
    d2 = p[:, :-1, 1:] - p[:, 1:, :-1]
    cross = (d1[1] * d2[2] - d1[2] * d2[1]) ** 2
    cross += (d1[2] * d2[0] - d1[0] * d2[2]) ** 2
    cross += (d1[0] * d2[1] - d1[1] * d2[0]) ** 2
    area = float(np.sqrt(cross).sum())
    sizes = float(np.sqrt(np.einsum("k...,k...->...", d1, d1) * np.einsum("k...,k...->...", d2, d2)).sum())
    return area > FLAT_SINE * sizes


@dataclass(frozen=True)
class SearchStats:
    """How hard the backward mapping worked, per grid point.

    Attributes
    ----------
    patches : float
        Mean number of background patches tested per grid point.
    newton : float
        Mean Newton-Raphson iterations per grid point.
    failures : int
        Grid points that no patch contains (off the surface).
    points : int
        Grid points located.
    """

    patches: float
    newton: float
    failures: int
    points: int

    def __str__(self) -> str:
        return (
            f"{self.points} points: {self.patches:.2f} patches searched and "
            f"{self.newton:.2f} Newton iterations per point, {self.failures} failures"
        )


@dataclass(frozen=True, eq=False)
class SurfaceGrid:
    """A structured CFD surface grid.

    Attributes
    ----------
    points : (nl, nm, 3) float
        The grid points in physical space.
    uv : (nl, nm, 2) float
        The grid in the parameter space it was made in.
    name : str
        The block name (written to multi-block formats).
    stats : SearchStats
        The backward mapping's work.
    native_uv : (nl, nm, 2) float or None
        Native surface parameters of each point, where the background had them:
        those the exact surface was evaluated at with ``exact=True``, otherwise
        interpolated bilinearly in the located patches (an estimate).
    surface : Surface or None
        The exact surface the grid lies on, where known.
    folded : (nl - 1, nm - 1) bool or None
        The folded cells, for a grid returned with ``folds="mark"`` although some of
        its cells fold (see :class:`nurbsgrid.GridOptions`); None when none fold.
    smoothing : Any
        The elliptic smoother's record (residual history, iterations) when the grid
        was smoothed (see :mod:`nurbsgrid.smooth`); None for an algebraic grid.
    off_surface : float or None
        For a grid of a CAD face made without ``exact`` by ``mesh_cad``,
        ``grid_shell``, ``mesh_many``, the plugin or the command: the largest distance
        of its points from the face's exact surface where some lie farther than
        :data:`nurbsgrid.mesh.OFF_SURFACE` of the face's size, else 0.0 (the patches
        of the background interpolate the surface between its samples). None where it
        was not checked: ``exact=True`` grids lie on the surface, and :func:`generate`
        leaves the check to its caller (``FaceSurface.distance_beyond``).
    """

    points: np.ndarray
    uv: np.ndarray | None = None
    name: str = "block"
    stats: SearchStats | None = None
    native_uv: np.ndarray | None = None
    surface: Any = field(default=None, repr=False)
    folded: np.ndarray | None = field(default=None, repr=False)
    smoothing: Any = field(default=None, repr=False)
    off_surface: float | None = field(default=None, repr=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "points", _validate.grid_array("points", self.points, 3))

    @property
    def shape(self) -> tuple[int, int]:
        """(nl, nm)."""
        return self.points.shape[0], self.points.shape[1]

    def __repr__(self) -> str:
        stats = f"; {self.stats}" if self.stats is not None else ""
        return f"SurfaceGrid({self.name!r}, {self.shape[0]}x{self.shape[1]}{stats})"

    def quality(self) -> Quality:
        """Grid metrics; the distance to the surface is included when it is known."""
        from .metrics import quality

        surface = self.surface if callable(getattr(self.surface, "distance", None)) else None
        return quality(self.points, surface=surface)
