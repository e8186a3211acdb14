"""The pipeline: background grid -> parameter space -> TFI -> backward mapping.

See :func:`generate`.
"""

from __future__ import annotations

import numpy as np

from . import _validate
from .edges import EDGE_MEASURES, DistributionSpec, EdgeMeasure, boundary_sides, side_distributions
from .errors import InputError, OffSurfaceError
from .grid import BackgroundGrid, SurfaceGrid
from .locate import Location, locate
from .parameter_space import SPACES, Space, check_unfolded, parameterize
from .patches import DERIVATIVES, INTERPOLATIONS, SCALES, Derivatives, Interpolation, Scale
from .patches import evaluate, hermite_data
from .tfi import tfi

__all__ = ["generate", "Mapper"]


class Mapper:
    """Backward mapping of one background: parameter-space points to physical space.

    Built once per background (it holds the parameter space and, for bicubic
    patches, the corner derivatives); :meth:`map` locates and evaluates.

    Parameters
    ----------
    bg : BackgroundGrid
    space, interpolation, derivatives, scale, exact
        As for :func:`generate`.
    """

    def __init__(
        self,
        bg: BackgroundGrid,
        *,
        space: Space = "arclength",
        interpolation: Interpolation = "bicubic",
        derivatives: Derivatives = "cubic",
        scale: Scale = "average",
        exact: bool = False,
    ) -> None:
        if exact and (bg.surface is None or bg.uv is None):
            raise InputError(
                f"exact=True needs a background with native uv and a surface; "
                f"background {bg.name!r} has {'no surface' if bg.surface is None else 'no uv'}"
            )
        self.bg = bg
        self.interpolation = interpolation
        self.exact = exact
        self.U, self.V = parameterize(bg.points, space)
        self.reflex = check_unfolded(self.U, self.V)
        if interpolation == "bicubic" and exact:
            # native (u, v) by monotone patches: see nurbsgrid.patches, "pchip"
            self.data = hermite_data(bg.uv, bg.points, "pchip", "average", periodic=bg.periodic)
        elif interpolation == "bicubic":
            self.data = hermite_data(bg.points, bg.points, derivatives, scale, periodic=bg.periodic)
        else:
            self.data = bg.uv if exact else bg.points

    def locate(self, w: np.ndarray) -> Location:
        """Locate (n, 2) or (nl, nm, 2) parameter-space points; raise if any is off."""
        loc = locate(self.U, self.V, w, self.reflex)
        if not loc.found.all():
            bad = np.argwhere(~loc.found)
            first = tuple(int(x) for x in bad[0])
            raise OffSurfaceError(
                f"{len(bad)} grid points of {loc.found.size} lie outside every patch of "
                f"background {self.bg.name!r} (off the surface), the first at index {first}, "
                f"(u, v) = {tuple(float(x) for x in np.asarray(w)[first])}"
            )
        return loc

    def evaluate(self, loc: Location) -> tuple[np.ndarray, np.ndarray | None]:
        """Physical points (and native uv, where the background has them) at loc."""
        args = (loc.i, loc.j, loc.s, loc.t, self.interpolation)
        if self.exact:
            native = evaluate(self.data, *args)
            return np.asarray(self.bg.surface.evaluate(native), dtype=np.float64), native
        xyz = evaluate(self.data, *args)
        native = None
        if self.bg.uv is not None:
            native = evaluate(self.bg.uv, loc.i, loc.j, loc.s, loc.t, "bilinear")
        return xyz, native


def generate(
    bg: BackgroundGrid,
    shape: tuple[int, int] = (41, 41),
    *,
    space: Space = "arclength",
    edge_measure: EdgeMeasure = "arclength",
    distribution: DistributionSpec = None,
    interpolation: Interpolation = "bicubic",
    derivatives: Derivatives = "cubic",
    derivative_scale: Scale = "average",
    exact: bool = False,
) -> SurfaceGrid:
    """Make a structured CFD grid on a background grid, in a parameter space.

    Parameters
    ----------
    bg : BackgroundGrid
        The background surface grid (points, and native uv + surface for ``exact``).
    shape : (nl, nm)
        Points of the CFD grid along i and j.
    space : {"arclength", "uniform", "centripetal", "foley"}
        The parameter space the grid is made in (eqs. 1-6).
    edge_measure : {"arclength", "parameter"}
        Side points placed by physical arc length along the background's boundary,
        or in the parameter space (the paper's experiment).
    distribution : None, Distribution, or mapping of side name to Distribution
        Point distribution along the sides ``imin``, ``imax``, ``jmin``, ``jmax``
        (uniform by default).
    interpolation : {"bicubic", "bilinear"}
        Patches of the backward mapping (eq. 14 or eq. 13).
    derivatives : {"cubic", "akima", "central"}
        Corner derivatives of the bicubic patches (eqs. 15-17).
    derivative_scale : {"average", "spline"}
        dR/dE to dR/di by the mean spacing (eq. 17) or by a spline of E (eq. 18).
    exact : bool
        Evaluate the true surface at the native (u, v) interpolated in the patches
        (bilinear, or with bicubic patches monotone PCHIP ones, which cannot fold).

    Returns
    -------
    SurfaceGrid
        ``points`` (nl, nm, 3), ``uv`` (nl, nm, 2) in the parameter space, ``stats``.

    Raises
    ------
    InputError, OptionError
        Bad shape or option.
    FoldedParameterSpaceError
        The background's parameter space folds.
    OffSurfaceError
        A grid point lies outside the background.
    """
    if not isinstance(bg, BackgroundGrid):
        raise InputError(f"generate needs a BackgroundGrid; got {type(bg).__name__}")
    nl, nm = _validate.grid_shape("shape", shape)
    _validate.option("space", space, SPACES)
    _validate.option("edge_measure", edge_measure, EDGE_MEASURES)
    _validate.option("interpolation", interpolation, INTERPOLATIONS)
    _validate.option("derivatives", derivatives, DERIVATIVES)
    _validate.option("derivative_scale", derivative_scale, SCALES)
    if not isinstance(exact, (bool, np.bool_)):
        raise InputError(f"exact must be True or False; got {exact!r}")
    side_distributions(distribution)  # validates before any work

    mapper = Mapper(
        bg,
        space=space,
        interpolation=interpolation,
        derivatives=derivatives,
        scale=derivative_scale,
        exact=bool(exact),
    )
    sides = boundary_sides(bg.points, mapper.U, mapper.V, (nl, nm), distribution, edge_measure)
    # g and h of Soni's blending: normalized physical arc length of the sides
    arc = {}
    for side, w in sides.items():
        xyz, _ = mapper.evaluate(mapper.locate(w))
        arc[side] = _normalized_chord(xyz, w)
    w = tfi(
        sides["imin"], sides["imax"], sides["jmin"], sides["jmax"],
        arc["jmin"], arc["jmax"], arc["imin"], arc["imax"],
    )  # fmt: skip
    loc = mapper.locate(w)
    xyz, native = mapper.evaluate(loc)
    return SurfaceGrid(
        points=xyz,
        uv=w,
        name=bg.name,
        stats=loc.stats(),
        native_uv=native,
        surface=bg.surface,
    )


def _normalized_chord(xyz: np.ndarray, w: np.ndarray) -> np.ndarray:
    """Cumulative chord through a side's points, 0 to 1 (in w where the side collapses)."""
    for line in (xyz, w):
        d = np.zeros(line.shape[0])
        np.cumsum(np.linalg.norm(np.diff(line, axis=0), axis=-1), out=d[1:])
        if d[-1] > 0:
            return d / d[-1]
    return np.linspace(0.0, 1.0, xyz.shape[0])
