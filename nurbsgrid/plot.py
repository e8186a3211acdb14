"""Pictures of the method, as in the paper's figures: background, parameter space, CFD grid.

Every function takes arrays (or the grid objects holding them), draws on a given
matplotlib ``Axes`` or on a new figure, returns the :class:`matplotlib.figure.Figure`
and saves it when ``path`` is given (the format follows the extension; the file is
written atomically, see :func:`save`).

Figures are made with :class:`matplotlib.figure.Figure` directly, not through
``pyplot``: they need no display and no interactive backend (PNG is drawn by Agg),
and they are not kept in pyplot's list of open figures, so making many of them in a
loop does not leak. matplotlib itself is imported on the first call, not when
``nurbsgrid.plot`` is imported.

Grids are ij-indexed ``(ni, nj, 3)``: an *i-line* is ``points[:, j]`` (i varies), a
*j-line* is ``points[i, :]``.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any, Literal, Union

import numpy as np

from . import _validate
from .errors import InputError

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

__all__ = [
    "LABELS",
    "NAMES",
    "plot_background",
    "plot_parameter_space",
    "plot_grid",
    "figure_face",
    "plot_case",
    "plot_blocks",
    "save",
    "MAX_LINES",
    "BACKGROUND_LINES",
]

#: The paper's names of the four parameter spaces.
LABELS: dict[str, str] = {
    "uniform": "UPS",
    "arclength": "APS",
    "centripetal": "CPS",
    "foley": "FPS",
}

#: The four parameter spaces spelled out, with the paper's names.
NAMES: dict[str, str] = {
    "uniform": "uniform parameter space (UPS)",
    "arclength": "arc-length parameter space (APS)",
    "centripetal": "centripetal parameter space (CPS)",
    "foley": "Foley parameter space (FPS)",
}

View = Union[Literal["auto", "3d", "xy", "xz", "yz"], tuple[float, float]]
_PLANES = {"xy": (0, 1), "xz": (0, 2), "yz": (1, 2)}
_BACKGROUND_COLOR = "0.25"
_UNDER_GRID_COLOR = "0.65"  # a background's lines under a CFD grid: lighter, so both show
_GRID_COLOR = "tab:blue"
_DPI = 150
#: Default most lines drawn of each family of a CFD grid.
MAX_LINES = 100
#: Default most lines drawn of each family of a background: a background is sampled
#: densely (101 x 101 by default), and more lines than this run together in a panel.
BACKGROUND_LINES = 30


def plot_background(
    bg: Any,
    ax: Axes | None = None,
    *,
    view: View = "auto",
    max_lines: int | None = BACKGROUND_LINES,
    title: str | None = None,
    unit: str | None = None,
    path: str | os.PathLike | None = None,
) -> Figure:
    """Draw a background surface grid (the paper's Figs. 1a, 3a, 5a).

    Parameters
    ----------
    bg : BackgroundGrid or (ni, nj, 3) float
        The background grid.
    ax : matplotlib Axes, optional
        Where to draw; a 3-D axes for a 3-D view. A new figure when not given.
    view : {"auto", "3d", "xy", "xz", "yz"} or (elev, azim)
        ``"auto"`` draws a planar grid in the coordinate plane it lies in, and a
        curved one in 3-D seen from the side its mean normal points to, tilted by
        25 degrees (matplotlib's default view for a closed surface);
        ``"3d"`` is matplotlib's default 3-D view and ``(elev, azim)`` one in degrees;
        ``"xy"``, ``"xz"``, ``"yz"`` project onto a coordinate plane.
    max_lines : int or None
        Draw at most this many lines of each family (every k-th line, always with
        the last one), so that a dense grid stays readable; None draws them all.
        The title says when lines were left out.
    title : str, optional
    unit : str, optional
        The length unit of the coordinates (a CAD file's, e.g. ``"mm"``), shown on
        the axes: ``x (mm)``.
    path : path, optional
        Save the figure there.

    Returns
    -------
    matplotlib.figure.Figure
    """
    points = _points("bg", bg)
    return _draw_lines(points, ax, view, _BACKGROUND_COLOR, 0.6, max_lines, title, unit, path)


def plot_grid(
    grid: Any,
    ax: Axes | None = None,
    *,
    view: View = "auto",
    max_lines: int | None = MAX_LINES,
    title: str | None = None,
    unit: str | None = None,
    path: str | os.PathLike | None = None,
) -> Figure:
    """Draw a CFD surface grid (the paper's Figs. 1b-e, 3b-e, 5b-e).

    Parameters
    ----------
    grid : SurfaceGrid or (nl, nm, 3) float
        The CFD grid.
    ax, view, max_lines, title, unit, path
        As for :func:`plot_background` (``max_lines`` defaults to :data:`MAX_LINES`).

    Returns
    -------
    matplotlib.figure.Figure
    """
    points = _points("grid", grid)
    return _draw_lines(points, ax, view, _GRID_COLOR, 0.8, max_lines, title, unit, path)


def plot_parameter_space(
    U: np.ndarray,
    V: np.ndarray,
    ax: Axes | None = None,
    *,
    uv: np.ndarray | None = None,
    max_lines: int | None = BACKGROUND_LINES,
    title: str | None = None,
    path: str | os.PathLike | None = None,
) -> Figure:
    """Draw a parameter space: the background's lines in (U, V) (Figs. 2, 4, 6).

    Parameters
    ----------
    U, V : (ni, nj) float
        The background's parameter space, from :func:`nurbsgrid.parameterize`.
    ax : matplotlib Axes, optional
        A 2-D axes; a new figure when not given.
    uv : (nl, nm, 2) float, optional
        A CFD grid in the same space (``SurfaceGrid.uv``), drawn over it (at most
        :data:`MAX_LINES` lines of each family), with a legend telling the two apart.
    max_lines : int or None
        As for :func:`plot_background`, for the background's lines.
    title : str, optional
    path : path, optional
        Save the figure there.

    Returns
    -------
    matplotlib.figure.Figure
    """
    U = np.asarray(U, dtype=np.float64)
    V = np.asarray(V, dtype=np.float64)
    if U.ndim != 2 or U.shape != V.shape:
        raise InputError(f"U and V must be (ni, nj) arrays of one shape; got {U.shape} and {V.shape}")
    W = _validate.grid_array("U, V", np.stack([U, V], axis=-1), 2)
    fig, ax = _axes(ax, three_d=False)
    lines, thinned = _grid_lines(W, max_lines)
    color, width = (_UNDER_GRID_COLOR, 0.5) if uv is not None else (_BACKGROUND_COLOR, 0.6)
    background = _collection(lines, color, width)
    ax.add_collection(background)
    if uv is not None:
        w = _validate.grid_array("uv", uv, 2)
        grid_lines, grid_stride = _grid_lines(w, MAX_LINES)
        grid = _collection(grid_lines, _GRID_COLOR, 0.8)
        ax.add_collection(grid)
        background.set_label(_described("background grid", W.shape, thinned))
        grid.set_label(_described("CFD grid", w.shape, grid_stride))
        # below the square, so that it hides no line
        ax.legend(handles=[background, grid], loc="upper center", bbox_to_anchor=(0.5, -0.12),
                  ncol=1, frameon=False, fontsize="small")  # fmt: skip
        thinned = 1  # the legend says it
    lo = np.minimum(W.reshape(-1, 2).min(axis=0), 0.0)
    hi = np.maximum(W.reshape(-1, 2).max(axis=0), 1.0)
    pad = 0.02 * (hi - lo)
    ax.set_xlim(lo[0] - pad[0], hi[0] + pad[0])
    ax.set_ylim(lo[1] - pad[1], hi[1] + pad[1])
    ax.set_aspect("equal")
    ax.set_xlabel("U")
    ax.set_ylabel("V")
    _title(ax, title, thinned)
    return _finish(fig, path)


def _described(what: str, shape: tuple[int, ...], stride: int) -> str:
    """``"background grid, 101 x 101 (every 4th line)"``."""
    text = f"{what}, {shape[0]} \u00d7 {shape[1]}"
    return f"{text} ({_every(stride)})" if stride > 1 else text


def figure_face(
    bg: Any,
    space: str,
    grid: Any,
    path: str | os.PathLike | None = None,
    *,
    view: View = "auto",
    max_lines: int | None = MAX_LINES,
    background_lines: int | None = BACKGROUND_LINES,
    title: str | None = None,
    unit: str | None = None,
) -> Figure:
    """Background, parameter space and CFD grid side by side.

    Parameters
    ----------
    bg : BackgroundGrid or (ni, nj, 3) float
        The background grid.
    space : {"uniform", "arclength", "centripetal", "foley"}
        The parameter space the CFD grid was made in.
    grid : SurfaceGrid or (nl, nm, 3) float
        The CFD grid; when it has ``uv`` it is drawn in the parameter space too.
    path : path, optional
        Save the figure there.
    view : as for :func:`plot_background`
        The view of the background and the CFD grid.
    max_lines : int or None
        At most this many lines of each family of the CFD grid.
    background_lines : int or None
        At most this many lines of each family of the background, in its panel and
        under the CFD grid in the parameter space.
    title : str, optional
        A title over the three panels.
    unit : str, optional
        The length unit of the coordinates (a CAD file's, e.g. ``"mm"``), shown on
        the axes of the two 3-D (or planar) panels.

    Returns
    -------
    matplotlib.figure.Figure
    """
    from .parameter_space import SPACES, parameterize

    _validate.option("space", space, SPACES)
    points = _points("bg", bg)
    grid_points = _points("grid", grid)
    three_d = _is_3d(points, view)
    fig = _new_figure((15.0, 5.0))
    axes = [
        _add_axes(fig, (1, 3, 1), three_d),
        _add_axes(fig, (1, 3, 2), False),
        _add_axes(fig, (1, 3, 3), three_d),
    ]
    U, V = parameterize(points, space)
    plot_background(points, axes[0], view=view, max_lines=background_lines, unit=unit,
                    title=_described("background grid", points.shape, 1))  # fmt: skip
    plot_parameter_space(U, V, axes[1], uv=_uv(grid), max_lines=background_lines, title=NAMES[space])
    plot_grid(grid_points, axes[2], view=view, max_lines=max_lines, unit=unit,
              title=_described("CFD grid", grid_points.shape, 1) + f" in the {LABELS[space]}")  # fmt: skip
    if title:
        fig.suptitle(title, fontsize="large", fontweight="bold")
    return _finish(fig, path)


def plot_case(
    bg: Any,
    grids_by_space: Mapping[str, Any],
    path: str | os.PathLike | None = None,
    *,
    view: View = "auto",
    max_lines: int | None = MAX_LINES,
    background_lines: int | None = BACKGROUND_LINES,
    title: str | None = None,
    unit: str | None = None,
) -> Figure:
    """One test case on one page: the background, then each space above its CFD grid.

    The first column holds the background grid; each further column holds one
    parameter space (top) and the CFD grid made in it (bottom), the paper's Figs.
    1-2 (or 3-4, 5-6) together.

    Parameters
    ----------
    bg : BackgroundGrid or (ni, nj, 3) float
        The background grid.
    grids_by_space : mapping of space name to SurfaceGrid or (nl, nm, 3) float
        The CFD grids, keyed by ``"uniform"``, ``"arclength"``, ``"centripetal"``
        or ``"foley"``; drawn in the mapping's order.
    path : path, optional
        Save the figure there.
    view, max_lines, background_lines, title, unit
        As for :func:`figure_face`.

    Returns
    -------
    matplotlib.figure.Figure
    """
    from .parameter_space import SPACES, parameterize

    if not isinstance(grids_by_space, Mapping) or not grids_by_space:
        raise InputError("grids_by_space must be a non-empty mapping of space name to grid")
    for space in grids_by_space:
        _validate.option("space", space, SPACES)
    points = _points("bg", bg)
    three_d = _is_3d(points, view)
    n = len(grids_by_space)
    fig = _new_figure((4.0 * (n + 1), 8.0))
    spec = fig.add_gridspec(2, n + 1)
    plot_background(points, _add_axes(fig, spec[:, 0], three_d), view=view, max_lines=background_lines,
                    unit=unit, title=_described("background grid", points.shape, 1))  # fmt: skip
    for k, (space, grid) in enumerate(grids_by_space.items(), start=1):
        U, V = parameterize(points, space)
        # spelled out on two lines: the columns are narrow
        name = NAMES[space].replace(" parameter space", "\nparameter space")
        plot_parameter_space(U, V, _add_axes(fig, spec[0, k], False), max_lines=background_lines,
                             title=name)  # fmt: skip
        plot_grid(_points(f"grid {space!r}", grid), _add_axes(fig, spec[1, k], three_d), view=view,
                  max_lines=max_lines, unit=unit, title=f"CFD grid in the {LABELS[space]}")  # fmt: skip
    if title:
        fig.suptitle(title, fontsize="large", fontweight="bold")
    return _finish(fig, path)


# --------------------------------------------------------------------------- helpers


def _points(name: str, obj: Any) -> np.ndarray:
    """(n, m, 3) points of a grid object or an array."""
    points = getattr(obj, "points", obj)
    return _validate.grid_array(name, points, 3)


def _uv(grid: Any) -> np.ndarray | None:
    uv = getattr(grid, "uv", None)
    return None if uv is None else np.asarray(uv, dtype=np.float64)


def _new_figure(size: tuple[float, float] = (6.0, 5.0)) -> Figure:
    from matplotlib.figure import Figure

    return Figure(figsize=size, layout="constrained")


def _add_axes(fig: Figure, where: Any, three_d: bool) -> Axes:
    projection = "3d" if three_d else None
    if isinstance(where, tuple):
        return fig.add_subplot(*where, projection=projection)
    return fig.add_subplot(where, projection=projection)


def _axes(ax: Axes | None, three_d: bool) -> tuple[Figure, Axes]:
    """The figure and axes to draw on, checking that ``ax`` suits the view."""
    if ax is None:
        fig = _new_figure()
        return fig, _add_axes(fig, (1, 1, 1), three_d)
    is_3d = getattr(ax, "name", "") == "3d"
    if is_3d != three_d:
        want = "a 3-D axes (projection='3d')" if three_d else "a 2-D axes"
        raise InputError(f"this view needs {want}; got a {ax.name!r} axes")
    return ax.figure, ax


def _is_3d(points: np.ndarray, view: View) -> bool:
    if isinstance(view, tuple):
        if len(view) != 2:
            raise InputError(f"view=(elev, azim) needs two angles; got {view!r}")
        return True
    _validate.option("view", view, ("auto", "3d", *_PLANES))
    if view == "auto":
        return _flat_plane(points) is None
    return view == "3d"


def _flat_plane(points: np.ndarray) -> tuple[int, int] | None:
    """The coordinate plane of a grid flat along one axis, or None for a curved one."""
    extent = np.ptp(points.reshape(-1, 3), axis=0)
    thin = int(np.argmin(extent))
    if extent[thin] <= 1e-9 * max(float(extent.max()), np.finfo(float).tiny):
        return tuple(a for a in range(3) if a != thin)  # type: ignore[return-value]
    return None


def _stride(n: int, max_lines: int | None) -> int:
    if max_lines is None or n <= max_lines:
        return 1
    return -(-(n - 1) // max(max_lines - 1, 1))


def _grid_lines(a: np.ndarray, max_lines: int | None) -> tuple[list[np.ndarray], int]:
    """The i-lines and j-lines of an (n, m, k) grid, thinned to ``max_lines`` a family.

    Returns the polylines and the stride used (1: every line).
    """
    if max_lines is not None and (int(max_lines) != max_lines or max_lines < 2):
        raise InputError(f"max_lines must be None or an integer of at least 2; got {max_lines!r}")
    n, m = a.shape[:2]
    k = max(_stride(n, max_lines), _stride(m, max_lines))

    def keep(count: int) -> list[int]:
        idx = list(range(0, count, k))
        return idx if idx[-1] == count - 1 else idx + [count - 1]

    # every line is drawn through all its points: only whole lines are left out
    lines = [a[:, j] for j in keep(m)] + [a[i, :] for i in keep(n)]
    return lines, k


def _collection(lines: list[np.ndarray], color: str, width: float) -> Any:
    from matplotlib.collections import LineCollection

    return LineCollection(lines, colors=color, linewidths=width)


def _every(stride: int) -> str:
    return "every 2nd line" if stride == 2 else f"every {_ordinal(stride)} line"


def _title(ax: Axes, title: str | None, stride: int) -> None:
    # the note on a line of its own: a long title would run into its neighbours'
    if stride > 1:
        title = f"{title}\n({_every(stride)})" if title else _every(stride)
    if title:
        ax.set_title(title, fontsize="medium")


def _ordinal(k: int) -> str:
    if 10 <= k % 100 <= 20:
        return f"{k}th"
    return f"{k}{ {1: 'st', 2: 'nd', 3: 'rd'}.get(k % 10, 'th')}"


def _auto_view(points: np.ndarray) -> tuple[float, float] | None:
    """(elev, azim) looking at a surface from the side its mean normal points to.

    Tilted by 25 degrees so that the surface's relief shows. None (matplotlib's
    default view) when the normals cancel out, as on a closed or wrapped surface.
    """
    d1 = points[1:, 1:] - points[:-1, :-1]
    d2 = points[:-1, 1:] - points[1:, :-1]
    normals = np.cross(d1, d2)
    total = float(np.linalg.norm(normals, axis=-1).sum())
    mean = normals.reshape(-1, 3).sum(axis=0)
    if not total > 0 or np.linalg.norm(mean) < 0.3 * total:
        return None
    n = mean / np.linalg.norm(mean)
    elev = float(np.degrees(np.arcsin(np.clip(n[2], -1.0, 1.0))))
    horizontal = float(np.hypot(n[0], n[1]))
    azim = float(np.degrees(np.arctan2(n[1], n[0]))) if horizontal > 1e-6 else -90.0
    if abs(elev) > 45.0:  # seen from above or below: tilt towards the horizon
        elev -= np.sign(elev) * 25.0
        if horizontal <= 0.2:
            azim = -90.0  # x to the right, as in a plan view
    else:  # seen from the side: tilt upwards
        elev += 25.0
    return elev, azim


def _draw_lines(
    points: np.ndarray,
    ax: Axes | None,
    view: View,
    color: str,
    width: float,
    max_lines: int | None,
    title: str | None,
    unit: str | None,
    path: str | os.PathLike | None,
) -> Figure:
    if unit is not None and not isinstance(unit, str):
        raise InputError(f"unit must be a string such as 'mm'; got {unit!r}")
    label = (lambda axis: f"{axis} ({unit})") if unit else (lambda axis: axis)
    three_d = _is_3d(points, view)
    fig, ax = _axes(ax, three_d)
    if three_d:
        from mpl_toolkits.mplot3d.art3d import Line3DCollection

        lines, stride = _grid_lines(points, max_lines)
        ax.add_collection3d(Line3DCollection(lines, colors=color, linewidths=width))
        lo = points.reshape(-1, 3).min(axis=0)
        hi = points.reshape(-1, 3).max(axis=0)
        span = np.maximum(hi - lo, 1e-3 * float(np.max(hi - lo)) or 1.0)
        mid = 0.5 * (lo + hi)
        ax.set_xlim(mid[0] - span[0] / 2, mid[0] + span[0] / 2)
        ax.set_ylim(mid[1] - span[1] / 2, mid[1] + span[1] / 2)
        ax.set_zlim(mid[2] - span[2] / 2, mid[2] + span[2] / 2)
        ax.set_box_aspect(tuple(span))  # equal scale on the three axes
        angles = view if isinstance(view, tuple) else _auto_view(points) if view == "auto" else None
        if angles is not None:
            ax.view_init(elev=angles[0], azim=angles[1])
        _axes_3d(ax, span, label, unit)
    else:
        a, b = _PLANES[view] if view in _PLANES else (_flat_plane(points) or (0, 1))
        w = np.ascontiguousarray(points[..., [a, b]])
        lines, stride = _grid_lines(w, max_lines)
        ax.add_collection(_collection(lines, color, width))
        ax.autoscale_view()
        ax.set_aspect("equal")
        ax.set_xlabel(label("xyz"[a]))
        ax.set_ylabel(label("xyz"[b]))
    _title(ax, title, stride)
    return _finish(fig, path)


def _axes_3d(ax: Axes, span: np.ndarray, label: Any, unit: str | None) -> None:
    """Axes with units, ticks as many as each axis has room for, quiet panes.

    The axes are drawn to scale (equal units on the three), so a thin axis has no room
    for tick labels; an axis label sits off its axis along the other two, so it has
    room only when one of them is not thin. Where labels are left out, a note under
    the panel gives the unit.
    """
    from matplotlib.ticker import MaxNLocator

    room = span / float(np.max(span))
    unlabelled = []
    for k, axis in enumerate((ax.xaxis, ax.yaxis, ax.zaxis)):
        ticked = room[k] > 0.12
        if ticked:
            axis.set_major_locator(MaxNLocator(nbins=max(2, int(round(4 * room[k])))))
        else:
            axis.set_ticks([])
        axis.set_pane_color((1.0, 1.0, 1.0, 0.0))
        axis._axinfo["grid"]["linewidth"] = 0.3  # no public setter in matplotlib 3.11
        axis.set_tick_params(labelsize="x-small", pad=1)
        labelled = ticked and float(np.max(np.delete(room, k))) > 0.2
        axis.set_label_text(label("xyz"[k]) if labelled else "", fontsize="small")
        if ticked and not labelled:
            unlabelled.append("xyz"[k])
    if unlabelled:
        axes = " and ".join(unlabelled)
        ax.text2D(0.5, 0.02, f"ticks: {axes} in {unit}" if unit else f"ticks: {axes}",
                  transform=ax.transAxes, ha="center", fontsize="small")  # fmt: skip


def _finish(fig: Figure, path: str | os.PathLike | None) -> Figure:
    if path is not None:
        save(fig, path)
    return fig


def save(fig: Figure, path: str | os.PathLike, *, dpi: float = _DPI) -> None:
    """Save a figure, in the format of the path's extension, atomically.

    The picture is drawn into a temporary file beside ``path`` and renamed over it,
    so a failure leaves no partial file and an existing file as it was.

    Raises
    ------
    InputError
        The extension is not a picture format matplotlib writes.
    FormatError
        The file cannot be written.
    """
    import tempfile

    from .errors import FormatError

    path = os.fspath(path)
    ext = os.path.splitext(path)[1].lower().lstrip(".")
    supported = fig.canvas.get_supported_filetypes()
    if ext not in supported:
        raise InputError(
            f"cannot tell the picture format of {path!r}; use one of the extensions "
            + ", ".join(f".{e}" for e in sorted(supported))
        )
    directory = os.path.dirname(os.path.abspath(path))
    try:
        fd, tmp = tempfile.mkstemp(dir=directory, prefix=f".{os.path.basename(path)}.", suffix=".tmp")
    except OSError as exc:
        raise FormatError(f"cannot write {path!r}: {exc.strerror or exc}") from None
    os.close(fd)
    try:
        fig.savefig(tmp, format=ext, dpi=dpi)
        mask = os.umask(0)
        os.umask(mask)
        os.chmod(tmp, 0o666 & ~mask)
        os.replace(tmp, path)
    except OSError as exc:
        raise FormatError(f"cannot write {path!r}: {exc.strerror or exc}") from None
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


def plot_blocks(
    grids: Any,
    ax: Axes | None = None,
    *,
    view: View = "auto",
    max_lines: int | None = MAX_LINES,
    title: str | None = None,
    unit: str | None = None,
    path: str | os.PathLike | None = None,
) -> Figure:
    """Draw the blocks of a face (or any grids) together, each in its own colour.

    Parameters
    ----------
    grids : sequence of SurfaceGrid or (nl, nm, 3) float
        E.g. ``result.blocks_of(face)`` of a decomposed face.
    ax, view, max_lines, title, unit, path
        As for :func:`plot_grid`; the view is chosen once for all blocks.

    Returns
    -------
    matplotlib.figure.Figure
    """
    from matplotlib import colormaps

    blocks = [_points("grid", g) for g in grids]
    if not blocks:
        raise InputError("plot_blocks needs at least one grid")
    every = np.concatenate([b.reshape(-1, 1, 3) for b in blocks])
    if view == "auto":
        three_d = _is_3d(every, view)
        plane = None if three_d else _flat_plane(every)
        view = "3d" if three_d else next((k for k, v in _PLANES.items() if v == plane), "xy")
    colours = colormaps["tab10"].colors
    fig = None
    for k, b in enumerate(blocks):
        fig = _draw_lines(b, ax, view, colours[k % len(colours)], 0.8, max_lines, title, unit, None)
        ax = fig.axes[-1] if ax is None else ax
    if view == "3d" or isinstance(view, tuple):
        lo, hi = every.reshape(-1, 3).min(axis=0), every.reshape(-1, 3).max(axis=0)
        span = np.maximum(hi - lo, 1e-3 * float(np.max(hi - lo)) or 1.0)
        mid = 0.5 * (lo + hi)
        ax.set_xlim(mid[0] - span[0] / 2, mid[0] + span[0] / 2)
        ax.set_ylim(mid[1] - span[1] / 2, mid[1] + span[1] / 2)
        ax.set_zlim(mid[2] - span[2] / 2, mid[2] + span[2] / 2)
        ax.set_box_aspect(tuple(span))
    return _finish(fig, path)
