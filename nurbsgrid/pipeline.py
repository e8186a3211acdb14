"""The pipeline: background grid -> parameter space -> TFI -> backward mapping.

See :func:`generate`.
"""

from __future__ import annotations

import numpy as np

from . import _validate
from ._jit import jit
from .edges import DistributionSpec, boundary_sides
from .errors import FoldedGridError, InputError, LimitError, OffSurfaceError, OptionError
from .grid import BackgroundGrid, SurfaceGrid
from .locate import Location, locate_in
from .options import Derivatives, EdgeMeasure, Folds, GridOptions, Interpolation, Scale, Smoothing, Space
from .parameter_space import _parameterize, check_unfolded
from .patches import evaluate, hermite_data
from .tfi import tfi

__all__ = ["generate", "make_grid", "check_size", "check_folds", "grid_folds", "Mapper"]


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
        self.U, self.V, lengths = _parameterize(bg.points, space)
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
    return make_grid(bg, shape, GridOptions.from_keywords(given))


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
    """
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
    lies in: a patch that overshoots), or where it lies on background patches that
    fold themselves (:func:`nurbsgrid.metrics.fold_mask`: the surface doubles back, a
    bow tie); and wherever :func:`nurbsgrid.metrics.fold_mask` of the grid itself
    finds a cell turned by more than 120 degrees from a neighbour, which also refuses
    grids too coarse for their surface (a few cells around a thin leading edge, a
    thread), as :func:`nurbsgrid.quality` reports them. Cells collapsed at a pole
    are not folds.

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
    from .metrics import fold_mask

    u, v = w[..., 0], w[..., 1]  # a coordinate at a time: numpy is slow over a last axis of two
    a = (u[1:, 1:] - u[:-1, :-1]) * (v[:-1, 1:] - v[1:, :-1]) - (v[1:, 1:] - v[:-1, :-1]) * (u[:-1, 1:] - u[1:, :-1])
    scale = float(np.abs(a).max()) if a.size else 0.0
    sign = 1.0 if a.sum() >= 0 else -1.0
    reversed_uv = sign * a < -1e-12 * scale
    b = np.ascontiguousarray(background, dtype=np.float64)
    i = np.ascontiguousarray(loc.i[:-1, :-1])
    j = np.ascontiguousarray(loc.j[:-1, :-1])
    turned = np.empty(a.shape, dtype=np.bool_)
    _turned(np.ascontiguousarray(points, dtype=np.float64), b, i, j, turned)
    doubled = fold_mask(background)[i, j]
    return reversed_uv | turned | doubled | fold_mask(points)


def _turned_vectorized(points, b, i, j, out):
    """:func:`_turned` with numpy (its operations, its bits): each background patch's
    normal once, each cell taking that of its patch."""
    cell = _cross3(points[1:, 1:] - points[:-1, :-1], points[:-1, 1:] - points[1:, :-1])
    if out.size < (b.shape[0] - 1) * (b.shape[1] - 1):  # fewer cells than patches: cell by cell
        patch = _cross3(b[i + 1, j + 1] - b[i, j], b[i, j + 1] - b[i + 1, j])
        dot = np.einsum("...k,...k->...", cell, patch)
        size = _norm3(cell) * _norm3(patch)
    else:
        patches = _cross3(b[1:, 1:] - b[:-1, :-1], b[:-1, 1:] - b[1:, :-1])
        k = (i.astype(np.intp) * (b.shape[1] - 1) + j).ravel()
        dot = np.einsum("...k,...k->...", cell, patches.reshape(-1, 3)[k].reshape(cell.shape))
        size = _norm3(cell) * _norm3(patches).ravel()[k].reshape(dot.shape)
    out[:] = dot < -0.5 * size


@jit(work=lambda points, b, i, j, out: 200 + out.size // 8, vectorized=_turned_vectorized)
def _turned(points, b, i, j, out):
    """out[l, m]: cell (l, m) of the grid ``points`` turns by more than 120 degrees from
    the background patch (i[l, m], j[l, m]): the angle between the normals of their
    diagonals (d1 x d2, d1 from the first corner to the third, d2 from the fourth to
    the second). The dot product in numpy's order (``einsum`` over a last axis of three
    adds the first and the third product first)."""
    for l in range(out.shape[0]):
        for m in range(out.shape[1]):
            d1x = points[l + 1, m + 1, 0] - points[l, m, 0]
            d1y = points[l + 1, m + 1, 1] - points[l, m, 1]
            d1z = points[l + 1, m + 1, 2] - points[l, m, 2]
            d2x = points[l, m + 1, 0] - points[l + 1, m, 0]
            d2y = points[l, m + 1, 1] - points[l + 1, m, 1]
            d2z = points[l, m + 1, 2] - points[l + 1, m, 2]
            c0 = d1y * d2z - d1z * d2y
            c1 = d1z * d2x - d1x * d2z
            c2 = d1x * d2y - d1y * d2x
            pi, pj = i[l, m], j[l, m]
            e1x = b[pi + 1, pj + 1, 0] - b[pi, pj, 0]
            e1y = b[pi + 1, pj + 1, 1] - b[pi, pj, 1]
            e1z = b[pi + 1, pj + 1, 2] - b[pi, pj, 2]
            e2x = b[pi, pj + 1, 0] - b[pi + 1, pj, 0]
            e2y = b[pi, pj + 1, 1] - b[pi + 1, pj, 1]
            e2z = b[pi, pj + 1, 2] - b[pi + 1, pj, 2]
            q0 = e1y * e2z - e1z * e2y
            q1 = e1z * e2x - e1x * e2z
            q2 = e1x * e2y - e1y * e2x
            dot = c0 * q0 + c2 * q2 + c1 * q1
            size = np.sqrt(c0 * c0 + c1 * c1 + c2 * c2) * np.sqrt(q0 * q0 + q1 * q1 + q2 * q2)
            out[l, m] = dot < -0.5 * size


def _cross3(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``np.cross`` of (..., 3) arrays, bit for bit, a coordinate at a time."""
    out = np.empty(np.broadcast_shapes(a.shape, b.shape))
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    out[..., 0] = a1 * b2 - a2 * b1
    out[..., 1] = a2 * b0 - a0 * b2
    out[..., 2] = a0 * b1 - a1 * b0
    return out


def _norm3(v: np.ndarray) -> np.ndarray:
    """``np.linalg.norm(v, axis=-1)`` of a (..., 3) array, bit for bit (the squares summed
    in its order), a coordinate at a time."""
    x, y, z = v[..., 0], v[..., 1], v[..., 2]
    return np.sqrt(x * x + y * y + z * z)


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
        np.cumsum(np.linalg.norm(np.diff(line, axis=0), axis=-1), out=d[1:])
        if d[-1] > 0:
            return d / d[-1]
    return np.linspace(0.0, 1.0, xyz.shape[0])
