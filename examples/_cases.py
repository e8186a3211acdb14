"""The paper's three test cases: their background grids and the run shared by the scripts.

Samareh-Abolhassani & Stewart (1994), section 6, grid one background in the four
parameter spaces (UPS, APS, CPS, FPS) with edges placed uniformly in the space
(``edge_measure="parameter"``), so that "in the ideal parametric transformation ...
a uniformly distributed CFD surface-grid should result":

1. :func:`hsct_wing` -- a curved surface with strongly clustered, skewed,
   non-uniform spacing (the paper uses an HSCT surface; this is the upper surface
   of an HSCT-like wing made here with numpy);
2. :func:`spacing_jumps` -- a planar Cartesian grid whose spacing jumps;
3. :func:`chevron` -- a planar grid whose lines kink (angle discontinuities).

:func:`run_case` grids a background in each space, writes the pictures and returns one
:class:`Row` of metrics per space; :func:`table` formats them. The scripts
``paper_case*.py`` are thin wrappers; the tests import this module and the scripts.

This module lives in ``examples/`` and not in the package: it is demonstration code
(it writes files), and ``nurbsgrid`` itself never prints or writes pictures unasked.
"""

from __future__ import annotations

import argparse
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

import nurbsgrid as ng
from nurbsgrid import plot

__all__ = [
    "SPACES",
    "hsct_wing",
    "spacing_jumps",
    "chevron",
    "Row",
    "run_case",
    "table",
    "parser",
]

#: The four spaces, in the paper's order.
SPACES = ("uniform", "arclength", "centripetal", "foley")


# --------------------------------------------------------------------------- backgrounds


def _tanh_cluster(s: np.ndarray, strength: float, at: float) -> np.ndarray:
    """A monotone map of [0, 1] onto itself clustering points around ``at``.

    The spacing at ``at`` is about ``1 / (1 + strength)`` of the mean spacing far
    from it (tanh stretching about an interior point, or at an end for 0 or 1).
    """
    g = np.tanh(strength * (s - at))
    g0, g1 = np.tanh(strength * (0.0 - at)), np.tanh(strength * (1.0 - at))
    f = (g - g0) / (g1 - g0)
    # blend with the identity so the spacing stays finite far from the cluster
    return 0.15 * s + 0.85 * f


def hsct_wing(ni: int = 81, nj: int = 41) -> ng.BackgroundGrid:
    """The upper surface of an HSCT-like cranked-arrow wing: curved, strongly non-uniform.

    A supersonic transport's wing: a highly swept inboard panel (about 76 degrees)
    cranked at mid-span to a less swept outboard panel (about 56 degrees), a thin
    NACA-like section (5 % thick at the root, 3 % at the tip) with a little dihedral.
    The background's spacing is what a CFD grid of such a wing has and what the
    paper's HSCT grid shows:

    - i (chordwise, leading to trailing edge): cosine clustering at both edges at
      the root, blending to a strong leading-edge clustering at the tip;
    - j (spanwise, root to tip): clustered around the crank near the leading edge,
      blending to root-and-tip clustering at the trailing edge -- so the lines of
      both families are skewed as well as unevenly spaced.

    Parameters
    ----------
    ni, nj : int
        Background points chordwise and spanwise.

    Returns
    -------
    BackgroundGrid
        ``points`` (ni, nj, 3), named ``"hsct_wing"``.
    """
    s = np.linspace(0.0, 1.0, ni)[:, None]  # chordwise index fraction
    t = np.linspace(0.0, 1.0, nj)[None, :]  # spanwise index fraction
    crank = _tanh_cluster(t, 8.0, 0.5)
    root_tip = 0.5 * (_tanh_cluster(t, 5.0, 0.0) + 1.0 - _tanh_cluster(1.0 - t, 5.0, 0.0))
    eta = (1.0 - 0.6 * s) * crank + 0.6 * s * root_tip  # (ni, nj) spanwise fraction
    both_edges = 0.5 * (1.0 - np.cos(np.pi * s))
    leading_edge = _tanh_cluster(s, 6.0, 0.0)
    xi = (1.0 - eta) * both_edges + eta * leading_edge  # chordwise fraction

    y = 0.5 + 4.0 * eta
    x_le = np.interp(eta, [0.0, 0.5, 1.0], [0.0, 2.8, 4.2])
    x_te = np.interp(eta, [0.0, 0.5, 1.0], [7.0, 6.6, 5.8])
    chord = x_te - x_le
    tau = 0.05 - 0.02 * eta
    half = 5.0 * tau * (0.2969 * np.sqrt(xi) - 0.1260 * xi - 0.3516 * xi**2
                        + 0.2843 * xi**3 - 0.1015 * xi**4)  # fmt: skip
    x = x_le + xi * chord
    z = chord * (half + 0.01 * np.sin(np.pi * xi)) + 0.04 * (y - 0.5)
    return ng.BackgroundGrid(np.stack([x, y, z], axis=-1), name="hsct_wing")


def spacing_jumps(ni: int = 41, nj: int = 31, *, width: float = 2.0, height: float = 1.0) -> ng.BackgroundGrid:
    """A planar Cartesian background whose spacing jumps (the paper's Fig. 3a).

    The x spacing runs fine, coarse (5x), medium (2x) over three bands of i; the y
    spacing coarse (4x) then fine over two bands of j. Lines are straight and
    orthogonal, so the arc-length space is the physical plane scaled.

    Parameters
    ----------
    ni, nj : int
        Background points along x and y (at least 4 and 3).
    width, height : float
        The domain ``[0, width] x [0, height]``.

    Returns
    -------
    BackgroundGrid
        ``points`` (ni, nj, 3) with z = 0, named ``"spacing_jumps"``.
    """
    if ni < 4 or nj < 3:
        raise ValueError(f"spacing_jumps needs ni >= 4 and nj >= 3; got {ni}, {nj}")
    x = _banded(ni - 1, (1.0, 5.0, 2.0), width)
    y = _banded(nj - 1, (4.0, 1.0), height)
    X, Y = np.meshgrid(x, y, indexing="ij")
    return ng.BackgroundGrid(np.stack([X, Y, np.zeros_like(X)], axis=-1), name="spacing_jumps")


def _banded(intervals: int, sizes: tuple[float, ...], total: float) -> np.ndarray:
    """Coordinates of ``intervals`` intervals in equal-count bands of relative size."""
    counts = np.full(len(sizes), intervals // len(sizes))
    counts[: intervals % len(sizes)] += 1
    d = np.repeat(np.asarray(sizes, dtype=np.float64), counts)
    return np.concatenate([[0.0], np.cumsum(d)]) * (total / d.sum())


def chevron(ni: int = 41, nj: int = 31, *, width: float = 1.0, height: float = 1.0,
            amplitude: float = 0.2) -> ng.BackgroundGrid:  # fmt: skip
    """A planar background whose i-lines zigzag: angle discontinuities (Fig. 5a).

    The domain is the rectangle ``[0, width] x [0, height]``. j-lines are straight
    and vertical at uniform x; each i-line is a zigzag (a triangle wave in x with
    four kinks, at grid points) whose amplitude grows from 0 on the bottom and top
    sides to ``amplitude * height`` in the middle. The slope of each zigzag has one
    magnitude all along it, so its arc length is proportional to x: the arc-length
    space is again the physical plane scaled, while the uniform space is not.

    Parameters
    ----------
    ni, nj : int
        Background points along x and y; ``ni - 1`` is rounded up to a multiple of 4
        so that the kinks fall on grid points.
    width, height : float
        The domain.
    amplitude : float
        Peak zigzag amplitude, as a fraction of the height (< 1 / pi keeps every
        cell convex).

    Returns
    -------
    BackgroundGrid
        ``points`` (ni', nj, 3) with z = 0, named ``"chevron"``.
    """
    ni = 4 * -(-(ni - 1) // 4) + 1
    if nj < 3:
        raise ValueError(f"chevron needs nj >= 3; got {nj}")
    s = np.linspace(0.0, 1.0, ni)
    tri = 1.0 - np.abs(((4.0 * s) % 2.0) - 1.0)  # 0 at x = 0, 1/2, 1; 1 at 1/4, 3/4
    t = np.linspace(0.0, 1.0, nj)
    amp = amplitude * height * np.sin(np.pi * t)
    X = np.repeat((width * s)[:, None], nj, axis=1)
    Y = height * t[None, :] + amp[None, :] * (tri[:, None] - 0.5)
    return ng.BackgroundGrid(np.stack([X, Y, np.zeros_like(X)], axis=-1), name="chevron")


# --------------------------------------------------------------------------- the run


@dataclass(frozen=True)
class Row:
    """The metrics of the CFD grid made in one space.

    Attributes
    ----------
    space : str
        ``"uniform"``, ``"arclength"``, ``"centripetal"`` or ``"foley"``.
    quality : nurbsgrid.Quality
        The grid's metrics.
    patches, newton : float
        Mean patches searched and Newton iterations per grid point.
    deviation : float or None
        For planar cases, the largest distance of a grid point from the uniform
        Cartesian grid of the domain, over the domain's larger side.
    """

    space: str
    quality: ng.Quality
    patches: float
    newton: float
    deviation: float | None = None

    @property
    def label(self) -> str:
        return plot.LABELS[self.space]


def uniform_cartesian(bg: ng.BackgroundGrid, shape: tuple[int, int]) -> np.ndarray:
    """The uniform (nl, nm, 3) grid of a planar background's bounding rectangle."""
    p = bg.points.reshape(-1, 3)
    lo, hi = p.min(axis=0), p.max(axis=0)
    a = np.linspace(0.0, 1.0, shape[0])[:, None, None]
    b = np.linspace(0.0, 1.0, shape[1])[None, :, None]
    ex = np.array([hi[0] - lo[0], 0.0, 0.0])
    ey = np.array([0.0, hi[1] - lo[1], 0.0])
    return lo + a * ex + b * ey


def run_case(
    bg: ng.BackgroundGrid,
    out: str | os.PathLike,
    prefix: str,
    shape: tuple[int, int],
    *,
    interpolation: str = "bicubic",
    edge_measure: str = "parameter",
    planar: bool = False,
    view: plot.View = "auto",
    pictures: bool = True,
) -> list[Row]:
    """Grid ``bg`` in the four spaces, write the pictures, return the metrics.

    Writes into ``out`` (made if missing): ``{prefix}_background.png``,
    ``{prefix}_space_{ups,aps,cps,fps}.png``, ``{prefix}_grid_{ups,...}.png`` and
    ``{prefix}_all.png`` (everything on one page).

    Parameters
    ----------
    bg : BackgroundGrid
    out : path
        The output directory.
    prefix : str
        File name prefix, e.g. ``"case1"``.
    shape : (nl, nm)
        The CFD grid's size.
    interpolation, edge_measure : str
        Passed to :func:`nurbsgrid.generate`.
    planar : bool
        Also measure the deviation from the uniform Cartesian grid.
    view : as for :func:`nurbsgrid.plot.plot_background`
    pictures : bool
        Write the pictures (False: only compute the metrics).

    Returns
    -------
    list of Row
        One per space, in the order of :data:`SPACES`.
    """
    out = Path(out)
    if pictures:
        out.mkdir(parents=True, exist_ok=True)
    grids: dict[str, ng.SurfaceGrid] = {}
    rows = []
    size = float(np.ptp(bg.points.reshape(-1, 3), axis=0).max())
    reference = uniform_cartesian(bg, shape) if planar else None
    for space in SPACES:
        grid = ng.generate(bg, shape, space=space, edge_measure=edge_measure,
                           interpolation=interpolation)  # fmt: skip
        grids[space] = grid
        deviation = None
        if reference is not None:
            deviation = float(np.linalg.norm(grid.points - reference, axis=-1).max()) / size
        rows.append(Row(space, grid.quality(), grid.stats.patches, grid.stats.newton, deviation))
    if pictures:
        _pictures(bg, grids, out, prefix, view)
    return rows


def _pictures(bg: ng.BackgroundGrid, grids: dict[str, ng.SurfaceGrid], out: Path,
              prefix: str, view: plot.View) -> None:  # fmt: skip
    name = bg.name.replace("_", " ")
    plot.plot_background(bg, view=view, title=f"{name}: background grid",
                         path=out / f"{prefix}_background.png")  # fmt: skip
    for space, grid in grids.items():
        label = plot.LABELS[space]
        U, V = ng.parameterize(bg.points, space)
        plot.plot_parameter_space(U, V, title=f"{name}: parameter space ({label})",
                                  path=out / f"{prefix}_space_{label.lower()}.png")  # fmt: skip
        plot.plot_grid(grid, view=view, title=f"{name}: CFD grid ({label})",
                       path=out / f"{prefix}_grid_{label.lower()}.png")  # fmt: skip
    plot.plot_case(bg, grids, out / f"{prefix}_all.png", view=view, title=name)


def table(rows: list[Row], title: str = "") -> str:
    """The metrics as a text table, one row per space."""
    planar = any(r.deviation is not None for r in rows)
    head = ["space", "skew max", "skew mean", "area ratio", "len ratio i", "len ratio j",
            "patches/pt", "newton/pt"]  # fmt: skip
    if planar:
        head.append("max dev / size")
    lines = [title] if title else []
    lines.append("  ".join(f"{h:>14}" if k else f"{h:<5}" for k, h in enumerate(head)))
    for r in rows:
        q = r.quality
        cells = [f"{r.label:<5}"] + [
            f"{v:>14.4f}"
            for v in (q.skewness_max, q.skewness_mean, q.area_ratio, q.length_ratio_i,
                      q.length_ratio_j, r.patches, r.newton)  # fmt: skip
        ]
        if planar:
            cells.append(f"{r.deviation:>14.3e}")
        lines.append("  ".join(cells))
    return "\n".join(lines)


def parse_table(text: str) -> dict[str, dict[str, float]]:
    """Read a table printed by :func:`table` back: label -> column -> value."""
    lines = [ln for ln in text.splitlines() if ln.strip()]
    k = next(i for i, ln in enumerate(lines) if ln.split()[:1] == ["space"])
    columns = [c.strip() for c in lines[k][5:].split("  ") if c.strip()]
    out = {}
    for ln in lines[k + 1 : k + 1 + len(SPACES)]:
        label, *values = ln.split()
        out[label] = dict(zip(columns, map(float, values)))
    return out


def parser(description: str, *, background: tuple[int, int], shape: tuple[int, int],
           interpolation: str) -> argparse.ArgumentParser:  # fmt: skip
    """The command line shared by the case scripts."""

    def size(text: str) -> tuple[int, int]:
        try:
            a, b = (int(v) for v in text.lower().split("x"))
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected NxM, e.g. 41x31; got {text!r}") from None
        if a < 2 or b < 2:
            raise argparse.ArgumentTypeError(f"each size must be at least 2; got {text!r}")
        return a, b

    p = argparse.ArgumentParser(description=description,
                                formatter_class=argparse.RawDescriptionHelpFormatter)  # fmt: skip
    p.add_argument("--out", default="out", help="output directory (default: ./out)")
    p.add_argument("--background", type=size, default=background, metavar="NIxNJ",
                   help="background grid size (default: %(default)s)")  # fmt: skip
    p.add_argument("--shape", type=size, default=shape, metavar="NLxNM",
                   help="CFD grid size (default: %(default)s)")  # fmt: skip
    p.add_argument("--interpolation", default=interpolation, choices=("bilinear", "bicubic"),
                   help="backward-mapping patches (default: %(default)s)")  # fmt: skip
    p.add_argument("--edge-measure", default="parameter", choices=("parameter", "arclength"),
                   help="where side points are placed evenly (default: %(default)s, as in the paper)")  # fmt: skip
    return p
