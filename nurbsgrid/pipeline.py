"""The pipeline: background grid -> parameter space -> TFI -> backward mapping.

See :func:`generate`.
"""

from __future__ import annotations

import warnings

import numpy as np

from . import _validate
from .edges import DistributionSpec, boundary_sides
from .errors import FoldedGridError, InputError, LimitError, OffSurfaceError, OptionError, SmoothingWarning
from .grid import BackgroundGrid, SurfaceGrid
from .locate import Location, locate_in
from .metrics import cells_turned, fold_mask, knife_points
from .options import Derivatives, EdgeMeasure, Folds, GridOptions, Interpolation, Scale, Smoothing, Space
from .parameter_space import check_unfolded, parameterize_lengths, segment_lengths
from .patches import evaluate, hermite_data
from .tfi import tfi

__all__ = [
    "generate", "make_grid", "build_grid", "smoothing_shortfall", "check_size", "check_folds", "grid_folds", "Mapper",
]  # fmt: skip


class Mapper:
    """Backward mapping of one background: parameter-space points to physical space.

    Built once per background (it holds the parameter space and, for bicubic
    patches, the corner derivatives); :meth:`map` locates and evaluates.

    Parameters
    ----------
    bg : BackgroundGrid
    options : GridOptions, optional
        ``space``, ``interpolation``, ``derivatives``, ``derivative_scale`` and
        ``exact`` are used (see :func:`generate`).
    """

    def __init__(self, bg: BackgroundGrid, options: GridOptions | None = None) -> None:
        options = options if options is not None else GridOptions()
        space, interpolation, exact = options.space, options.interpolation, options.exact
        derivatives, scale = options.derivatives, options.derivative_scale
        if exact and (bg.surface is None or bg.uv is None):
            raise InputError(
                f"exact=True needs a background with native uv and a surface; "
                f"background {bg.name!r} has {'no surface' if bg.surface is None else 'no uv'}"
            )
        self.bg = bg
        self.interpolation = interpolation
        self.exact = exact
        self.U, self.V, lengths = parameterize_lengths(bg.points, space)
        self.reflex = check_unfolded(self.U, self.V)
        self.W = np.stack([self.U, self.V], axis=-1)  # located in five times and more
        if interpolation == "bicubic" and exact:
            # native (u, v) by monotone patches: see nurbsgrid.patches, "pchip"
            self.data = hermite_data(bg.uv, bg.points, "pchip", "average", periodic=bg.periodic, lengths=lengths)
        elif interpolation == "bicubic":
            self.data = hermite_data(bg.points, bg.points, derivatives, scale, periodic=bg.periodic, lengths=lengths)
        else:
            self.data = bg.uv if exact else bg.points

    def locate(self, w: np.ndarray) -> Location:
        """Locate (n, 2) or (nl, nm, 2) parameter-space points; raise if any is off."""
        loc = locate_in(self.W, w, self.reflex)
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
    smoothing: Smoothing | bool | None = None,
    folds: Folds = "raise",
    max_points: int | None = None,
    **unknown: object,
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
    derivatives : {"cubic", "akima", "central", "pchip"}
        Corner derivatives of the bicubic patches (eqs. 15-17).
    derivative_scale : {"average", "spline"}
        dR/dE to dR/di by the mean spacing (eq. 17) or by a spline of E (eq. 18).
    exact : bool
        Evaluate the true surface at the native (u, v) interpolated in the patches
        (bilinear, or with bicubic patches monotone PCHIP ones, which cannot fold).
    smoothing : Smoothing, True or None
        Elliptic smoothing of the grid in the parameter space after the TFI, boundary
        points fixed (see :class:`nurbsgrid.Smoothing`).
    folds : {"raise", "mark"}
        A grid with folded cells raises :class:`~nurbsgrid.errors.FoldedGridError`,
        or is returned with ``SurfaceGrid.folded`` marking them.
    max_points : int, optional
        The most points (grid and background) allowed (default
        :data:`nurbsgrid.options.MAX_POINTS`).
    **unknown
        Any other keyword raises :class:`~nurbsgrid.errors.OptionError` naming the
        allowed ones.

    Returns
    -------
    SurfaceGrid
        ``points`` (nl, nm, 3), ``uv`` (nl, nm, 2) in the parameter space, ``stats``.

    Raises
    ------
    InputError, OptionError
        Bad shape or option, or a request larger than ``max_points``.
    FoldedParameterSpaceError
        The background's parameter space folds.
    OffSurfaceError
        A grid point lies outside the background.
    FoldedGridError
        The grid has folded cells (with ``folds="raise"``).

    Warns
    -----
    SmoothingWarning
        With ``smoothing``: it stopped short of its tolerance (the background named;
        the grid is its last unfolded iterate, ``SurfaceGrid.smoothing`` says why).

    See Also
    --------
    make_grid : the same with the options as one :class:`~nurbsgrid.GridOptions`.
    """
    given = dict(
        space=space, edge_measure=edge_measure, distribution=distribution,
        interpolation=interpolation, derivatives=derivatives,
        derivative_scale=derivative_scale, exact=exact, smoothing=smoothing, folds=folds,
    )  # fmt: skip
    if max_points is not None:
        given["max_points"] = max_points
    given.update(unknown)
    options = GridOptions.from_keywords(given)
    return _warned(build_grid(bg, shape, options), options)


def make_grid(bg: BackgroundGrid, shape: tuple[int, int], options: GridOptions) -> SurfaceGrid:
    """:func:`generate` with its options as one value (checked when it was made).

    Parameters
    ----------
    bg : BackgroundGrid
    shape : (nl, nm) int
    options : GridOptions

    Returns
    -------
    SurfaceGrid

    Warns
    -----
    SmoothingWarning
        The smoothing stopped short of its tolerance (the background named; the grid
        is still its last unfolded iterate).
    """
    return _warned(build_grid(bg, shape, options), options)


def _warned(grid: SurfaceGrid, options: GridOptions) -> SurfaceGrid:
    """``grid``, after warning of its smoothing's shortfall (at the line that called
    the caller: :func:`generate`'s or :func:`make_grid`'s)."""
    why = smoothing_shortfall(grid, options)
    if why is not None:
        warnings.warn(why, SmoothingWarning, stacklevel=3)
    return grid


def smoothing_shortfall(grid: SurfaceGrid, options: GridOptions) -> str | None:
    """What stopped a grid's smoothing short of its tolerance, naming the grid; None
    where it was not smoothed or converged."""
    if grid.smoothing is None or options.smoothing is None:
        return None
    why = grid.smoothing.shortfall(options.smoothing.tolerance)
    return None if why is None else f"{grid.name}: {why}"


def build_grid(bg: BackgroundGrid, shape: tuple[int, int], options: GridOptions) -> SurfaceGrid:
    """:func:`make_grid` without its warning: a caller that reports a smoothing
    shortfall itself (:func:`smoothing_shortfall`) as the face gridding of ``mesh_cad``
    does, in the face's note."""
    if not isinstance(bg, BackgroundGrid):
        raise InputError(f"generate needs a BackgroundGrid; got {type(bg).__name__}")
    if not isinstance(options, GridOptions):
        raise OptionError(f"options must be a GridOptions; got {type(options).__name__}")
    nl, nm = _validate.grid_shape("shape", shape)
    check_size(nl * nm, bg.shape[0] * bg.shape[1], options.max_points, what=f"the {nl}x{nm} grid")

    mapper = Mapper(bg, options)
    sides = boundary_sides(bg.points, mapper.U, mapper.V, (nl, nm), options.distribution, options.edge_measure)
    # g and h of Soni's blending: normalized physical arc length of the sides
    arc = {}
    for side, w in sides.items():
        xyz, _ = mapper.evaluate(mapper.locate(w))
        arc[side] = _normalized_chord(xyz, w)
    w = tfi(
        sides["imin"], sides["imax"], sides["jmin"], sides["jmax"],
        arc["jmin"], arc["jmax"], arc["imin"], arc["imax"],
    )  # fmt: skip
    record = None
    if options.smoothing is not None:
        from .smooth import smooth_grid

        w, record = smooth_grid(mapper, w, options.smoothing)
    loc = mapper.locate(w)
    xyz, native = mapper.evaluate(loc)
    folded = grid_folds(bg.points, w, xyz, loc)
    grid = SurfaceGrid(
        points=xyz,
        uv=w,
        name=bg.name,
        stats=loc.stats(),
        native_uv=native,
        surface=bg.surface,
        folded=folded if folded.any() else None,
        smoothing=record,
    )
    return check_folds(grid, options.folds)


def grid_folds(background: np.ndarray, w: np.ndarray, points: np.ndarray, loc: Location) -> np.ndarray:
    """Which cells of a grid made on a background fold.

    A cell folds where its orientation is reversed: in the parameter space (the TFI
    or smoothed grid ``w`` turns over there), or on the surface (its normal turns by
    more than 120 degrees from the normal of the background patch its first corner
    lies in, or for a cell at a knife point the corner across from it: a patch that
    overshoots), or where it lies on background patches that fold themselves
    (:func:`nurbsgrid.metrics.fold_mask`: the surface doubles back, a bow tie); and
    wherever :func:`nurbsgrid.metrics.fold_mask` of the grid itself finds a cell
    turned by more than 120 degrees from a neighbour, which also refuses
    grids too coarse for their surface (a few cells around a thin leading edge, a
    thread), as :func:`nurbsgrid.quality` reports them. Cells collapsed at a pole
    are not folds, nor are the two cells back to back at a knife point (a section
    collapsed to its chord, :func:`nurbsgrid.metrics.knife_points`).

    Parameters
    ----------
    background : (ni, nj, 3) float
    w : (nl, nm, 2) float
        The grid in the parameter space.
    points : (nl, nm, 3) float
        The grid on the surface.
    loc : Location
        Where each grid point lies in the background.

    Returns
    -------
    (nl - 1, nm - 1) bool
    """
    u, v = w[..., 0], w[..., 1]  # a coordinate at a time: numpy is slow over a last axis of two
    a = (u[1:, 1:] - u[:-1, :-1]) * (v[:-1, 1:] - v[1:, :-1]) - (v[1:, 1:] - v[:-1, :-1]) * (u[:-1, 1:] - u[1:, :-1])
    scale = float(np.abs(a).max()) if a.size else 0.0
    sign = 1.0 if a.sum() >= 0 else -1.0
    reversed_uv = sign * a < -1e-12 * scale
    b = np.ascontiguousarray(background, dtype=np.float64)
    i = np.array(loc.i[:-1, :-1], order="C")  # copies: changed below at knife points
    j = np.array(loc.j[:-1, :-1], order="C")
    knife = knife_points(points)
    if knife.any():
        # a cell with a knife point for a corner is judged by the patch of the corner
        # across from it: the knife point is on both sheets, and the corners beside it
        # on a leading edge as thin, either of whose patches they may have been put in
        nl, nm = knife.shape
        for dl in (0, 1):
            for dm in (0, 1):
                at = knife[dl : nl - 1 + dl, dm : nm - 1 + dm]  # cells whose corner (l + dl, m + dm) it is
                i[at] = loc.i[1 - dl : nl - dl, 1 - dm : nm - dm][at]
                j[at] = loc.j[1 - dl : nl - dl, 1 - dm : nm - dm][at]
    turned = np.empty(a.shape, dtype=np.bool_)
    cells_turned(np.ascontiguousarray(points, dtype=np.float64), b, i, j, turned)
    doubled = fold_mask(background)[i, j]
    return reversed_uv | turned | doubled | fold_mask(points)


def check_size(points: int, background: int, limit: int, *, what: str) -> None:
    """Refuse a request of more than ``limit`` points before anything is allocated.

    Parameters
    ----------
    points : int
        Grid points the request makes.
    background : int
        Background points it samples (or holds).
    limit : int
        The most allowed (``GridOptions.max_points``).
    what : str
        The request, for the message.

    Raises
    ------
    LimitError
        Naming the estimate and the limit.
    """
    total = int(points) + int(background)
    if total > limit:
        raise LimitError(
            f"{what} asks for about {total:,} points ({int(points):,} grid, {int(background):,} "
            f"background), more than the limit of {int(limit):,} (max_points=)"
        )


def check_folds(grid: SurfaceGrid, folds: Folds = "raise") -> SurfaceGrid:
    """Return ``grid`` if none of its cells folds (``grid.folded``, see
    :func:`grid_folds`); else raise, or return it with the folded cells marked.

    Parameters
    ----------
    grid : SurfaceGrid
    folds : {"raise", "mark"}

    Returns
    -------
    SurfaceGrid

    Raises
    ------
    FoldedGridError
        With ``folds="raise"``, naming the folded cells.
    """
    mask = grid.folded
    if mask is None or not mask.any():
        return grid
    marked = grid
    if folds == "mark":
        return marked
    cells = [(int(a), int(b)) for a, b in np.argwhere(mask)]
    listed = ", ".join(f"({a}, {b})" for a, b in cells[:5]) + (", ..." if len(cells) > 5 else "")
    raise FoldedGridError(
        f"the {grid.shape[0]}x{grid.shape[1]} grid of {grid.name!r} folds: {len(cells)} of "
        f"{mask.size} cells turn over, cells (l, m) {listed} (folds=\"mark\" returns it with "
        "them marked)",
        cells,
        marked,
    )


def _normalized_chord(xyz: np.ndarray, w: np.ndarray) -> np.ndarray:
    """Cumulative chord through a side's points, 0 to 1 (in w where the side collapses)."""
    for line in (xyz, w):
        d = np.zeros(line.shape[0])
        np.cumsum(segment_lengths(line), out=d[1:])
        if d[-1] > 0:
            return d / d[-1]
    return np.linspace(0.0, 1.0, xyz.shape[0])
