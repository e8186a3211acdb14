"""A CAD face sampled into a structured background grid, and what a face is like.

:func:`sample_face` makes the :class:`~nurbsgrid.grid.BackgroundGrid` the method
starts from: the four sides of the face (see :mod:`nurbsgrid.occ.topology`) are
sampled by 3-D arc length along their edges (a sharp vertex inside a side is a
sample), the interior is filled by transfinite interpolation (linear Coons
blending) of the four sides' pcurves in the face's native (u, v), and every sample
is evaluated on the face's exact surface. The background therefore lies inside the
trim of a trimmed face, its boundary lines lie on the face's edges (on the surface
at the pcurves, so within each edge's tolerance of its 3-D curve), and
``points == surface.evaluate(uv)``.

The faces real files hold, and what each becomes:

- untrimmed faces (the wire is the natural boundary) and faces with no edges at all:
  the natural (u, v) bounds, their four iso-lines as sides;
- trimmed faces with four edges: the four edges as sides;
- 3-sided faces: a side collapsed to the vertex where the outline turns most
  sharply (a pole, as at a wing tip or a nose); 2-sided faces: poles at both
  vertices; degenerate edges: collapsed sides of their own;
- faces with a seam (a cylinder's side, a closed lofted wing): the seam edge's two
  occurrences are the lines ``i = 0`` and ``i = ni - 1``; the grid wraps around in i
  (``periodic=True``, ``points[-1] == points[0]``, while ``uv[-1]`` is ``uv[0]``
  shifted by the period, or on the other side of a closed surface's seam);
- faces with more than 4 edges: four corners chosen automatically, or ``corners=``;
- faces with holes, seams that do not split the outline, too few sides, or an
  outline too concave for one structured grid (the interpolation folds, or cuts
  across a notch): :class:`~nurbsgrid.errors.FaceError` naming the face and the
  reason.

A collapsed side is one whole grid line of equal points; the grid's (u, v) along it
follows the degenerate edge's pcurve (or stays at the vertex). The grid's normal,
d/di x d/dj, points along the face's outward normal (``TopAbs_REVERSED`` followed).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np
from OCP.BRep import BRep_Tool
from OCP.BRepAdaptor import BRepAdaptor_Surface
from OCP.GeomAbs import GeomAbs_BSplineSurface, GeomAbs_BezierSurface
from OCP.BRepTopAdaptor import BRepTopAdaptor_FClass2d
from OCP.gp import gp_Pnt2d
from OCP.TopAbs import TopAbs_EDGE, TopAbs_OUT, TopAbs_REVERSED, TopAbs_WIRE
from OCP.TopExp import TopExp_Explorer
from OCP.TopoDS import TopoDS

from .. import _validate
from .._jit import jit
from ..errors import FaceError, GridError, InputError
from ..grid import BackgroundGrid
from .surface import ABSURD, FaceSurface, as_topods_face
from .topology import SHARP, FaceLoop, GridLayout, face_label, face_loop, face_surface, grid_layout, split_loop

__all__ = ["sample_face", "face_layout", "sample_layout", "onto_edges", "even_shape", "square_cells", "describe_face", "FaceInfo"]

# A cell corner whose sine is below this (in (u, v)) is folded.
_FOLD = -1e-6
# The background describe_face tries.


def sample_face(
    face: Any,
    shape: tuple[int, int] = (101, 101),
    corners: Sequence[int] | None = None,
    *,
    name: str | None = None,
    surface: FaceSurface | None = None,
) -> BackgroundGrid:
    """Sample a CAD face into a structured background grid.

    Parameters
    ----------
    face : cadquery.Face or OCP TopoDS_Face
        The face.
    shape : (ni, nj) int
        Samples along i (the side from ``corners[0]`` to ``corners[1]``; around,
        for a face with a seam) and along j (along the seam, for a seam).
    corners : sequence of 4 int, optional
        Vertex indices along the outer wire (the order ``BRepTools_WireExplorer``
        gives, degenerate edges of zero parametric length left out) at the grid
        corners (0, 0), (ni-1, 0), (ni-1, nj-1), (0, nj-1); two equal consecutive
        entries collapse the side between them to that vertex. Chosen automatically
        by default (see :func:`nurbsgrid.occ.topology.grid_layout`). If the outer
        wire runs clockwise about the face's outward normal, j is reversed so that
        the normal points out.
    name : str, optional
        The grid's name, also used in error messages (default ``"face"``).
    surface : FaceSurface, optional
        The face's exact surface, where the caller has it already (e.g.
        ``FaceRecords.surface``); made from the face otherwise.

    Returns
    -------
    BackgroundGrid
        ``points (ni, nj, 3)``, native ``uv (ni, nj, 2)`` with
        ``points == surface.evaluate(uv)`` (to rounding; collapsed lines and the
        closing line of a periodic grid are made exactly equal), ``surface`` the
        face's :class:`~nurbsgrid.occ.surface.FaceSurface`, ``periodic`` True when
        the grid wraps around a seam in i.

    Raises
    ------
    FaceError
        If the face cannot be mapped to one structured grid; the message names the
        face and the reason.
    InputError
        If ``face``, ``shape`` or ``corners`` is malformed.
    """
    ni, nj = _validate.grid_shape("shape", shape)
    loop, layout = face_layout(face, corners, name=name, surface=surface)
    return _sample(loop, layout, (ni, nj), name=name or "face")


def face_layout(face: Any, corners: Sequence[int] | None = None, *, name: str | None = None,
                surface: FaceSurface | None = None) -> tuple[FaceLoop, GridLayout]:
    """The loop and layout :func:`sample_face` samples a face on (a cap bounded by
    one closed edge split in four); ``corners``, ``name`` and ``surface`` as there."""
    label = face_label(name)
    if surface is None:
        surface = face_surface(face, label)
    loop = _split_cap(face_loop(face, surface, name=label))
    return loop, grid_layout(loop, corners)


def onto_edges(loop: FaceLoop, layout: GridLayout, flipped: bool, points: np.ndarray,
               native_uv: np.ndarray, *, samples: int = 8) -> tuple[np.ndarray, np.ndarray]:
    """A grid on a face's background with its boundary points moved onto the face's
    edges: each to the nearest point of its side's pcurves, its corners kept.

    Between the background's boundary samples a grid's boundary follows their chords
    (in (u, v), and so on the surface), off the edges by the chords' sag. Here each
    boundary point takes the foot of its perpendicular on the side's edges: the
    nearest of ``samples`` points per grid interval along their pcurves (equal steps
    of 3-D arc length), looked for within two intervals of the point's own place
    along the side, then refined by a parabola through its neighbours.

    Parameters
    ----------
    loop, layout, flipped
        As :func:`sample_layout` used them for the background.
    points : (nl, nm, 3) float
    native_uv : (nl, nm, 2) float
        The grid, ``points == surface.evaluate(native_uv)``.

    Returns
    -------
    points, native_uv
        Copies, with ``points == surface.evaluate(native_uv)`` on the boundary too.
        Collapsed sides are left alone; a periodic grid's closing line is its first.
    """
    from ..conformal import grid_sides

    points, native_uv = points.copy(), native_uv.copy()
    surface = loop.surface
    lines = {"jmin": (slice(None), 0), "imax": (-1, slice(None)), "jmax": (slice(None), -1),
             "imin": (0, slice(None))}
    for name, (s, rev) in grid_sides(flipped).items():
        side = layout.sides[s]
        if layout.collapsed[s] or not side.edges or (layout.periodic and name == "imax"):
            continue
        p = points[lines[name]]
        n = len(p)
        edges = [loop.edges[k] for k in side.edges]
        total = float(np.array([e.length for e in edges]).sum())
        if n <= 2 or not total > 0.0:
            continue
        count = samples * (n - 1)
        arcs = np.linspace(0.0, total, count + 1)
        xyz = surface.evaluate(_along_side(edges, arcs))
        # each point's place along the side, in the loop's direction: its chord share
        chord = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(p, axis=0), axis=1))])
        place = chord / chord[-1] if chord[-1] > 0 else np.linspace(0.0, 1.0, n)
        if rev:
            place = 1.0 - place
        width = 2 * samples
        centre = np.rint(place[1:-1] * count).astype(np.int64)
        window = np.clip(centre[:, None] + np.arange(-width, width + 1)[None, :], 0, count)
        d2 = ((p[1:-1, None, :] - xyz[window]) ** 2).sum(axis=-1)
        best = np.argmin(d2, axis=1)
        rows = np.arange(best.size)
        k = window[rows, best]
        lo, hi = np.maximum(k - 1, 0), np.minimum(k + 1, count)
        f0 = ((p[1:-1] - xyz[lo]) ** 2).sum(axis=-1)
        f1 = d2[rows, best]
        f2 = ((p[1:-1] - xyz[hi]) ** 2).sum(axis=-1)
        # the parabola through the three squared distances (equal steps h): its
        # minimum at s_k + h (f0 - f2) / (2 (f0 - 2 f1 + f2)), within one step
        h = total / count
        curve = f0 - 2.0 * f1 + f2
        inside = (lo < k) & (k < hi) & (curve > 0.0)
        shift = np.where(inside, 0.5 * (f0 - f2) / np.where(inside, curve, 1.0), 0.0)
        foot = arcs[k] + np.clip(shift, -1.0, 1.0) * h
        uv = _along_side(edges, foot)
        native_uv[lines[name]][1:-1] = uv
        points[lines[name]][1:-1] = surface.evaluate(uv)
    if layout.periodic:
        points[-1], native_uv[-1] = points[0], native_uv[0]
    return points, native_uv


def even_shape(face: Any, points: int, *, name: str | None = None) -> tuple[int, int]:
    """The shape of a one-block grid of a face with about ``points`` points and
    about square cells, on the layout :func:`sample_face` chooses (at least 3 points
    each way).

    For a slender face (a thread's flank, 160 long and 0.6 wide), where the same
    shape for every face leaves too few points along it: with the points of a 21x21
    grid it gets 3x147.
    """
    if isinstance(points, bool) or not isinstance(points, (int, np.integer)) or points < 9:
        raise InputError(f"points must be an integer of at least 9, got {points!r}")
    loop, layout = face_layout(face, name=name)
    length = [sum(loop.edges[k].length for k in side.edges) for side in layout.sides]
    return square_cells((max(length[0], length[2]), max(length[1], length[3])), int(points))


def square_cells(lengths: tuple[float, float], points: int) -> tuple[int, int]:
    """(ni, nj) points, ni * nj about ``points``, whose intervals along two lengths
    are about equal: (a / h + 1)(b / h + 1) = points, at least 2 intervals each.

    >>> square_cells((160.0, 0.6), 441)
    (147, 3)
    >>> square_cells((1.0, 1.0), 441)
    (21, 21)
    """
    a, b = (float(x) for x in lengths)
    if a <= 0 or b <= 0:
        return (points // 3, 3) if a > b else (3, points // 3)
    # a b x^2 + (a + b) x + 1 - points = 0, x = 1 / h
    x = (-(a + b) + math.sqrt((a + b) ** 2 + 4.0 * a * b * (points - 1))) / (2.0 * a * b)
    n = [a * x, b * x]
    for k in (0, 1):
        if n[k] < 2:
            n[k], n[1 - k] = 2, max(2, points / 3 - 1)
    return int(round(n[0])) + 1, int(round(n[1])) + 1


def _split_cap(loop: FaceLoop) -> FaceLoop:
    """A cap bounded by one closed edge (a cylinder's end, a wing tip) split in four
    pieces of equal length, which become its four sides."""
    usable = [k for k, e in enumerate(loop.edges) if not e.degenerate]
    if len(usable) == 1 and not loop.edges[usable[0]].seam and loop.edges[usable[0]].length > 0:
        return split_loop(loop, {usable[0]: 4})
    return loop


def _sample(loop: FaceLoop, layout: GridLayout, shape: tuple[int, int], *, name: str) -> BackgroundGrid:
    return _sample_oriented(loop, layout, shape, name=name)[0]


def sample_layout(
    loop: FaceLoop, layout: GridLayout, shape: tuple[int, int], *, name: str
) -> tuple[BackgroundGrid, bool]:
    """The background of a face's loop with the given layout, and whether its j was
    reversed to make the normal point out (see :func:`_sample_oriented`)."""
    return _sample_oriented(loop, layout, shape, name=name)


def _sample_oriented(
    loop: FaceLoop, layout: GridLayout, shape: tuple[int, int], *, name: str
) -> tuple[BackgroundGrid, bool]:
    """The background and whether its j was reversed to make the normal point out.

    With ``flipped`` False the grid's line j = 0 is ``layout.sides[0]`` (i increasing)
    and i = ni - 1 is ``layout.sides[1]`` (j increasing); with ``flipped`` True, j = 0
    is ``layout.sides[2]`` and j runs the other way (see :mod:`nurbsgrid.occ.shell`).
    """
    ni, nj = shape
    counts = (ni, nj, ni, nj)
    sides = [_side_uv(loop, layout.sides[s], counts[s]) for s in range(4)]
    for s in range(4):
        # Each corner is where a side starts (a collapsed side stays one point).
        sides[s - 1][-1] = sides[s][0]
    bottom, right, top, left = sides[0], sides[1], sides[2][::-1], sides[3][::-1]
    uv = _coons(bottom, right, top, left)
    area = _signed_area(uv)
    _check_folds(uv, loop.name, layout, area)
    _check_inside(uv, loop, layout)
    surface = loop.surface
    with np.errstate(all="ignore"):  # checked just below
        points = surface.evaluate(uv)
    if not (np.isfinite(points).all() and np.abs(points).max() <= ABSURD):
        bad = int((~np.isfinite(points).all(axis=-1) | (np.abs(points) > ABSURD).any(axis=-1)).sum())
        raise FaceError(
            f"{loop.name}: {bad} of {uv.shape[0] * uv.shape[1]} background samples are non-finite or "
            f"beyond {ABSURD:g} on its surface: corrupt geometry"
        )
    # |a x b| of the cells' diagonals, a component at a time (np.cross and np.linalg.norm
    # of (..., 3) arrays, bit for bit, without their loops over 3 numbers)
    x, y, z = (np.ascontiguousarray(points[..., c]) for c in range(3))
    a = [q[1:, 1:] - q[:-1, :-1] for q in (x, y, z)]
    b = [q[:-1, 1:] - q[1:, :-1] for q in (x, y, z)]
    cx, cy, cz = a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]
    if 0.5 * np.sqrt(cx * cx + cy * cy + cz * cz).sum() <= 1e-9 * surface.size**2:
        raise FaceError(f"{loop.name}: has zero area (its surface collapses to a curve)")
    lines = ((slice(None), 0), (-1, slice(None)), (slice(None), -1), (0, slice(None)))
    for line, collapsed in zip(lines, layout.collapsed):
        if collapsed:
            points[line] = points[line].mean(axis=0)
    if layout.periodic:
        points[-1] = points[0]
    outward = -1.0 if surface.face.Orientation() == TopAbs_REVERSED else 1.0
    if area * outward < 0:
        # The wire runs clockwise about the outward normal: reverse j.
        uv, points = uv[:, ::-1], points[:, ::-1]
        flipped = True
    else:
        flipped = False
    return BackgroundGrid(points, uv, surface, name=name, periodic=layout.periodic), flipped


def _side_uv(loop: FaceLoop, side, n: int) -> np.ndarray:
    """(n, 2) native (u, v) along a side, equidistant in 3-D arc length.

    Where the side turns sharply at a vertex between two of its edges, that vertex
    is a sample, and each stretch between such vertices gets its share of the
    samples by length (equidistant within it), so that the background's boundary
    follows the outline's corners.
    """
    if not side.edges:
        return np.repeat(loop.edges[side.vertex].start[None], n, axis=0)
    edges = [loop.edges[k] for k in side.edges]
    lengths = np.array([e.length for e in edges])
    total = lengths.sum()
    if not np.isfinite(total):
        raise FaceError(f"{loop.name}: a side of its grid has a length of {total}: corrupt geometry")
    if total <= 0.0:
        # A collapsed side: uniform along the degenerate edges' parameters.
        f = np.linspace(0.0, len(edges), n)
        k = np.minimum(f.astype(int), len(edges) - 1)
        out = np.empty((n, 2))
        for m, e in enumerate(edges):
            sel = k == m
            out[sel] = e.at(f[sel] - m)
        return out
    s = _arc_positions(np.cumsum(lengths), [abs(loop.turning[k]) >= SHARP for k in side.edges[1:]], n)
    out = _along_side(edges, s)
    out[0] = edges[0].start
    out[-1] = edges[-1].end
    return out


def _along_side(edges: Sequence, arc: np.ndarray) -> np.ndarray:
    """(n, 2) native (u, v) at 3-D arc lengths ``arc`` along a side's edges (of
    nonzero total length), on their pcurves."""
    lengths = np.array([e.length for e in edges])
    ends = np.cumsum(lengths)
    k = np.minimum(np.searchsorted(ends, arc, side="left"), len(edges) - 1)
    out = np.empty((arc.size, 2))
    for m, e in enumerate(edges):
        sel = k == m
        if sel.any():
            out[sel] = e.at(arc[sel] - (ends[m] - lengths[m]))
    return out


def _arc_positions(ends: np.ndarray, sharp: Sequence[bool], n: int) -> np.ndarray:
    """n arc lengths from 0 to ends[-1], hitting ends[m] wherever sharp[m] holds."""
    if not any(sharp) and ends[-1] > 0:
        return np.linspace(0.0, float(ends[-1]), n)  # one stretch (what the shares below give)
    breaks = [0.0] + [float(ends[m]) for m, flag in enumerate(sharp) if flag] + [float(ends[-1])]
    pieces = np.diff(breaks)
    keep = pieces > 0
    breaks = [breaks[0]] + [b for b, k in zip(breaks[1:], keep) if k]
    pieces = pieces[keep]
    if len(pieces) > n - 1 or len(pieces) == 1:
        return np.linspace(0.0, float(ends[-1]), n)
    # Largest-remainder shares of the n - 1 intervals, at least one per stretch.
    share = pieces / pieces.sum() * (n - 1 - len(pieces))
    counts = 1 + np.floor(share).astype(int)
    rest = n - 1 - counts.sum()
    counts[np.argsort(-(share - np.floor(share)), kind="stable")[:rest]] += 1
    parts = [np.linspace(breaks[m], breaks[m + 1], counts[m] + 1)[:-1] for m in range(len(pieces))]
    return np.concatenate(parts + [[breaks[-1]]])


def _coons(bottom: np.ndarray, right: np.ndarray, top: np.ndarray, left: np.ndarray) -> np.ndarray:
    """Linear Coons patch of four boundary curves.

    Parameters
    ----------
    bottom, top : (ni, d) float
        The lines j = 0 and j = nj - 1, i increasing.
    left, right : (nj, d) float
        The lines i = 0 and i = ni - 1, j increasing.

    Returns
    -------
    (ni, nj, d) float
        The patch; its boundary lines are exactly the four curves.
    """
    ni, nj = len(bottom), len(left)
    grid = np.empty((ni, nj, bottom.shape[1]))
    _coons_fill(np.linspace(0.0, 1.0, ni), np.linspace(0.0, 1.0, nj), bottom, right, top, left, grid)
    grid[:, 0] = bottom
    grid[:, -1] = top
    grid[0, :] = left
    grid[-1, :] = right
    return grid


def _coons_fill_vectorized(s, t, bottom, right, top, left, grid):
    """:func:`_coons_fill` across the grid with numpy (its operations, its bits)."""
    si, tj = s[:, None], t[None, :]
    # a coordinate at a time (numpy is slow over a last axis of two), the terms left to
    # right into one buffer
    term = np.empty(grid.shape[:2])
    corner = np.empty(grid.shape[:2])
    for c in range(grid.shape[2]):
        c00, c10, c01, c11 = bottom[0, c], bottom[-1, c], top[0, c], top[-1, c]
        out = np.multiply(1 - tj, bottom[:, c, None])
        out += np.multiply(tj, top[:, c, None], out=term)
        out += np.multiply(1 - si, left[None, :, c], out=term)
        out += np.multiply(si, right[None, :, c], out=term)
        np.multiply((1 - si) * (1 - tj), c00, out=corner)
        corner += np.multiply(si * (1 - tj), c10, out=term)
        corner += np.multiply((1 - si) * tj, c01, out=term)
        corner += np.multiply(si * tj, c11, out=term)
        out -= corner
        grid[..., c] = out


@jit(work=lambda s, t, bottom, right, top, left, grid: 100 + grid.size // 20, vectorized=_coons_fill_vectorized)
def _coons_fill(s, t, bottom, right, top, left, grid):
    """grid[i, j] = the Coons blend at (s[i], t[j]), each term in the order of
    ``(1 - t) B + t T + (1 - s) L + s R - ((1 - s)(1 - t) c00 + s (1 - t) c10 + (1 - s) t c01 + s t c11)``."""
    ni, nj, d = grid.shape
    for c in range(d):
        c00 = bottom[0, c]
        c10 = bottom[ni - 1, c]
        c01 = top[0, c]
        c11 = top[ni - 1, c]
        for i in range(ni):
            si = s[i]
            for j in range(nj):
                tj = t[j]
                grid[i, j, c] = (
                    (1 - tj) * bottom[i, c] + tj * top[i, c] + (1 - si) * left[j, c] + si * right[j, c]
                ) - ((1 - si) * (1 - tj) * c00 + si * (1 - tj) * c10 + (1 - si) * tj * c01 + si * tj * c11)


def _signed_area(uv: np.ndarray) -> float:
    """Signed area enclosed by the grid's boundary, run (0,0) -> (ni-1,0) -> (ni-1,nj-1)."""
    ring = np.concatenate([uv[:-1, 0], uv[-1, :-1], uv[:0:-1, -1], uv[0, :0:-1]])
    x, y = ring[:, 0], ring[:, 1]
    return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


def _folded_cells(uv: np.ndarray, sign: float) -> np.ndarray:
    """(ni-1, nj-1) bool: the cells with a corner whose sine, ``sign`` times the sine of
    the angle there (the grid's orientation), is below ``_FOLD``; a corner with a side of
    length 0 has no angle and does not fold."""
    bad = np.empty((uv.shape[0] - 1, uv.shape[1] - 1), dtype=np.bool_)
    _fold_scan(np.ascontiguousarray(uv[..., 0]), np.ascontiguousarray(uv[..., 1]), sign, _FOLD, bad)
    return bad


@jit(inline="always")
def _corner_folds(e1u, e1v, s1, e2u, e2v, s2, norm, sign, limit):
    # the sine at a corner of sides e1, e2 (|e1| |e2| = norm), signed by the grid's orientation
    if not norm > 0:
        return False
    cross = (s1 * s2) * (e1u * e2v - e1v * e2u)
    return sign * (cross / norm) < limit


def _fold_scan_vectorized(u, v, sign, limit, bad):
    """:func:`_fold_scan` across the cells with numpy (its operations, its bits)."""
    abu = u[1:, :-1] - u[:-1, :-1]
    abv = v[1:, :-1] - v[:-1, :-1]
    dcu = u[1:, 1:] - u[:-1, 1:]
    dcv = v[1:, 1:] - v[:-1, 1:]
    adu = u[:-1, 1:] - u[:-1, :-1]
    adv = v[:-1, 1:] - v[:-1, :-1]
    bcu = u[1:, 1:] - u[1:, :-1]
    bcv = v[1:, 1:] - v[1:, :-1]
    lab = np.sqrt(abu * abu + abv * abv)
    ldc = np.sqrt(dcu * dcu + dcv * dcv)
    lad = np.sqrt(adu * adu + adv * adv)
    lbc = np.sqrt(bcu * bcu + bcv * bcv)

    def folds(e1u, e1v, s1, e2u, e2v, s2, norm):
        cross = (s1 * s2) * (e1u * e2v - e1v * e2u)
        with np.errstate(invalid="ignore", divide="ignore"):
            return (norm > 0) & (sign * (cross / norm) < limit)

    bad[:] = (
        folds(abu, abv, 1.0, adu, adv, 1.0, lab * lad)
        | folds(bcu, bcv, 1.0, abu, abv, -1.0, lbc * lab)
        | folds(dcu, dcv, -1.0, bcu, bcv, -1.0, ldc * lbc)
        | folds(adu, adv, -1.0, dcu, dcv, 1.0, lad * ldc)
    )


@jit(work=lambda u, v, sign, limit, bad: 200 + bad.size // 10, vectorized=_fold_scan_vectorized)
def _fold_scan(u, v, sign, limit, bad):
    """bad[i, j]: cell (i, j) of the grid (u, v) has a folded corner (a, b, c, d =
    (i, j), (i+1, j), (i+1, j+1), (i, j+1)); a side of length 0 has no angle."""
    for i in range(bad.shape[0]):
        for j in range(bad.shape[1]):
            abu = u[i + 1, j] - u[i, j]
            abv = v[i + 1, j] - v[i, j]
            dcu = u[i + 1, j + 1] - u[i, j + 1]
            dcv = v[i + 1, j + 1] - v[i, j + 1]
            adu = u[i, j + 1] - u[i, j]
            adv = v[i, j + 1] - v[i, j]
            bcu = u[i + 1, j + 1] - u[i + 1, j]
            bcv = v[i + 1, j + 1] - v[i + 1, j]
            lab = np.sqrt(abu * abu + abv * abv)
            ldc = np.sqrt(dcu * dcu + dcv * dcv)
            lad = np.sqrt(adu * adu + adv * adv)
            lbc = np.sqrt(bcu * bcu + bcv * bcv)
            # corners a, b, c, d: (e1, e2) with e1 = q - p, e2 = r - p as (a, b, d), (b, c, a), ...
            bad[i, j] = (
                _corner_folds(abu, abv, 1.0, adu, adv, 1.0, lab * lad, sign, limit)
                or _corner_folds(bcu, bcv, 1.0, abu, abv, -1.0, lbc * lab, sign, limit)
                or _corner_folds(dcu, dcv, -1.0, bcu, bcv, -1.0, ldc * lbc, sign, limit)
                or _corner_folds(adu, adv, -1.0, dcu, dcv, 1.0, lad * ldc, sign, limit)
            )


def _check_folds(uv: np.ndarray, label: str, layout: GridLayout, area: float) -> None:
    """Raise FaceError if a cell of the (u, v) grid folds (``area``: its signed area)."""
    bad = _folded_cells(uv, 1.0 if area >= 0 else -1.0)
    if bad.any():
        cells = np.argwhere(bad)
        i, j = cells[0]
        raise FaceError(
            f"{label}: the background folds in (u, v) ({len(cells)} of {bad.shape[0] * bad.shape[1]} "
            f"cells, first at i={i}, j={j}): the outline between corners {layout.corners} is too "
            "concave for transfinite interpolation; try other corners="
        )


def _check_inside(uv: np.ndarray, loop: FaceLoop, layout: GridLayout) -> None:
    """Raise FaceError if interior samples fall outside the loop in (u, v).

    An unfolded grid can still cut across a notch of the outline between two of its
    samples; this catches it (the loop's dense (u, v) tables are the polygon).
    """
    if loop.natural or uv.shape[0] < 3 or uv.shape[1] < 3:
        return
    polygon = np.concatenate([e.uv for e in loop.edges])
    inner = uv[1:-1, 1:-1].reshape(-1, 2)
    outside = ~_inside_polygon(polygon, inner)
    if not outside.any():
        return
    # the polygon's chords cut inside a curved edge: OpenCASCADE's classifier, which
    # uses the exact pcurves, decides about the few samples the polygon puts outside
    # (those within 1e-6 of the outline's (u, v) extent count as on it)
    span = float(np.ptp(polygon, axis=0).max())
    classifier = BRepTopAdaptor_FClass2d(loop.surface.face, 1e-6 * span)
    far = [classifier.Perform(gp_Pnt2d(float(u), float(v))) == TopAbs_OUT for u, v in inner[outside]]
    if any(far):
        raise FaceError(
            f"{loop.name}: {sum(far)} of {len(inner)} interior background samples fall "
            f"outside the face: the outline between corners {layout.corners} is too concave "
            "for transfinite interpolation; try other corners="
        )


def _inside_polygon(polygon: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Whether each point is inside the closed polygon, by the even-odd rule.

    Parameters
    ----------
    polygon : (n, 2) float
        The vertices in order; the last joins the first.
    points : (m, 2) float

    Returns
    -------
    (m,) bool

    Notes
    -----
    A ray from each point towards +x crosses the edges whose v-range holds the
    point's v (half open, ``lo <= v < hi``, as matplotlib's ``points_in_path``).
    With the points sorted by v, each edge's points are one run of that order: the
    work is the crossings, about m times the edges a horizontal line meets, not m
    times n.
    """
    a = np.ascontiguousarray(polygon, dtype=np.float64)
    b = np.roll(a, -1, axis=0)
    # any order of equal v will do: each edge's run holds the same points, and the
    # parity of a point's toggles does not depend on their order
    order = np.argsort(points[:, 1])
    inside = np.zeros(len(points), dtype=np.bool_)
    _crossings(a, b, np.ascontiguousarray(points, dtype=np.float64), order, points[order, 1], inside)
    return inside


def _crossings_vectorized(a, b, points, order, ys, inside):
    """:func:`_crossings` with numpy: every (edge, point) pair of the loop's runs at once,
    each point's crossings counted (the parity of toggles does not depend on their order)."""
    lo = np.minimum(a[:, 1], b[:, 1])
    hi = np.maximum(a[:, 1], b[:, 1])
    first = np.searchsorted(ys, lo)
    runs = np.searchsorted(ys, hi) - first
    edge = np.repeat(np.arange(len(a)), np.maximum(runs, 0))
    if edge.size == 0:
        return
    start = np.repeat(np.cumsum(np.maximum(runs, 0)) - np.maximum(runs, 0), np.maximum(runs, 0))
    p = order[first[edge] + np.arange(edge.size) - start]
    ax, ay, bx, by = a[edge, 0], a[edge, 1], b[edge, 0], b[edge, 1]
    x, y = points[p, 0], points[p, 1]
    right = x < ax + (y - ay) * (bx - ax) / (by - ay)
    inside ^= np.bincount(p[right], minlength=len(inside)) % 2 == 1


@jit(work=lambda a, b, points, order, ys, inside: 100 + len(a) // 5 + len(points) // 20,
     vectorized=_crossings_vectorized)
def _crossings(a, b, points, order, ys, inside):
    """inside[p] ^= each edge a -> b whose v-range holds point p's (lo <= v < hi) and
    that passes to the right of it (``ys``: the points' v in ``order``, increasing)."""
    for e in range(len(a)):
        ax, ay, bx, by = a[e, 0], a[e, 1], b[e, 0], b[e, 1]
        lo = min(ay, by)
        hi = max(ay, by)
        first = np.searchsorted(ys, lo)  # side="left"
        stop = np.searchsorted(ys, hi)
        for r in range(first, stop):  # none for horizontal and zero-length edges
            p = order[r]
            x, y = points[p, 0], points[p, 1]
            if x < ax + (y - ay) * (bx - ax) / (by - ay):
                inside[p] = not inside[p]


# -- face analysis ----------------------------------------------------------------------------


@dataclass(frozen=True)
class FaceInfo:
    """What a face is like, and whether it can be gridded (``nurbsgrid info``).

    Attributes
    ----------
    name : str
    surface : str
        The surface type: ``"plane"``, ``"cylinder"``, ``"cone"``, ``"sphere"``,
        ``"torus"``, ``"bezier"``, ``"bspline"``, ``"revolution"``, ``"extrusion"``,
        ``"offset"`` or ``"other"``.
    rational : bool
        A rational B-spline or Bezier surface.
    reversed : bool
        The face is ``TopAbs_REVERSED`` (its outward normal is -(S_u x S_v)).
    wires : int
        0 for a face without edges; more than 1 means holes.
    edges : int
        Edges of the outer wire, a seam counted twice (degenerate edges of zero
        parametric length left out); for a face without edges, 4 natural-boundary lines.
    degenerate : int
        Collapsed (degenerate) edges among them.
    seams : int
        Seam edges (each appears twice).
    sides : int
        Boundary edges that are not collapsed (``edges - degenerate``).
    corners : tuple of 4 int or None
        The outer-wire vertices chosen as the grid's corners.
    collapsed : int
        Grid sides collapsed to a point (poles).
    periodic : bool
        The grid wraps around a seam.
    uv_bounds : (4,) tuple of float
        ``(umin, umax, vmin, vmax)``.
    size : float
        Diagonal of the surface's bounding box over ``uv_bounds``.
    can_grid : bool
    reason : str or None
        Why not, when ``can_grid`` is False.
    """

    name: str
    surface: str
    rational: bool
    reversed: bool
    wires: int
    edges: int
    degenerate: int
    seams: int
    sides: int
    corners: tuple[int, int, int, int] | None
    collapsed: int
    periodic: bool
    uv_bounds: tuple[float, float, float, float] | None
    size: float
    can_grid: bool
    reason: str | None

    def __str__(self) -> str:
        kind = ("rational " if self.rational else "") + self.surface
        parts = [f"{self.edges} edges"]
        if self.degenerate:
            parts.append(f"{self.degenerate} degenerate")
        if self.seams:
            parts.append(f"{self.seams} seam{'s' if self.seams > 1 else ''}")
        if self.wires > 1:
            parts.append(f"{self.wires} wires")
        head = f"{self.name}: {kind}, {', '.join(parts)}, size {self.size:.4g}"
        if not self.can_grid:
            reason = self.reason or ""
            if reason.startswith(f"{self.name}: "):
                reason = reason[len(self.name) + 2:]
            return f"{head}; cannot grid: {reason}"
        extra = []
        if self.collapsed:
            extra.append(f"{self.collapsed} collapsed side{'s' if self.collapsed > 1 else ''}")
        if self.periodic:
            extra.append("wraps around its seam")
        tail = f" ({', '.join(extra)})" if extra else ""
        return f"{head}; grid corners {self.corners}{tail}"


_KINDS = {
    "GeomAbs_Plane": "plane",
    "GeomAbs_Cylinder": "cylinder",
    "GeomAbs_Cone": "cone",
    "GeomAbs_Sphere": "sphere",
    "GeomAbs_Torus": "torus",
    "GeomAbs_BezierSurface": "bezier",
    "GeomAbs_BSplineSurface": "bspline",
    "GeomAbs_SurfaceOfRevolution": "revolution",
    "GeomAbs_SurfaceOfExtrusion": "extrusion",
    "GeomAbs_OffsetSurface": "offset",
}


def describe_face(
    face: Any,
    corners: Sequence[int] | None = None,
    *,
    name: str | None = None,
    shape: tuple[int, int] = (101, 101),
) -> FaceInfo:
    """Analyse a face: its surface, boundary, and whether it can be gridded.

    Parameters
    ----------
    face : cadquery.Face or OCP TopoDS_Face
    corners : sequence of 4 int, optional
        As for :func:`sample_face`.
    name : str, optional
        The face's name (default ``"face"``).
    shape : (ni, nj) int
        The background the check samples: folds and samples outside a concave
        outline depend a little on the resolution, so give the one you will mesh
        with (the default is :func:`nurbsgrid.mesh_cad`'s).

    Returns
    -------
    FaceInfo
        ``can_grid`` is True when :func:`sample_face` succeeds on a background of
        ``shape``; otherwise ``reason`` holds its error message. A FaceInfo comes
        back whatever fails on the face (an OpenCASCADE exception, non-finite
        geometry): ``can_grid`` False and the reason.

    Raises
    ------
    InputError
        If ``face`` is not a face or ``shape`` is malformed.
    """
    label = face_label(name)
    topo = as_topods_face(face)
    grid_shape = _validate.grid_shape("shape", shape)
    kind, rational, wires = "other", False, 0
    reason = None
    loop = layout = None
    bounds, size = None, 0.0
    try:
        adaptor = BRepAdaptor_Surface(topo)
        gtype = adaptor.GetType()
        kind = _KINDS.get(str(gtype).split(".")[-1], "other")
        if gtype in (GeomAbs_BSplineSurface, GeomAbs_BezierSurface):
            rational = bool(adaptor.IsURational() or adaptor.IsVRational())
        wires = _count(topo, TopAbs_WIRE)
        surface = face_surface(topo, label)
        bounds, size = tuple(float(b) for b in surface.bounds), float(surface.size)
        loop = _split_cap(face_loop(topo, surface, name=label))
        layout = grid_layout(loop, corners)
        _sample(loop, layout, grid_shape, name=label)
    except GridError as exc:
        reason = str(exc)
    except Exception as exc:  # noqa: BLE001 - OpenCASCADE's failures, and any other: info lists every face
        reason = f"{label}: {_failure(exc)}"
    if loop is not None:
        edges = loop.n
        degenerate = sum(e.degenerate for e in loop.edges)
        seams = len(loop.seam_pairs())
    else:
        try:
            edges, degenerate, seams = _count_edges(topo)
        except Exception:  # noqa: BLE001 - a face too broken to count its edges
            edges, degenerate, seams = 0, 0, 0
    return FaceInfo(
        name=label,
        surface=kind,
        rational=rational,
        reversed=topo.Orientation() == TopAbs_REVERSED,
        wires=wires,
        edges=edges,
        degenerate=degenerate,
        seams=seams,
        sides=edges - degenerate,
        corners=layout.corners if layout is not None else None,
        collapsed=sum(layout.collapsed) if layout is not None else 0,
        periodic=layout.periodic if layout is not None else False,
        uv_bounds=bounds,  # type: ignore[arg-type]
        size=size,
        can_grid=reason is None,
        reason=reason,
    )


def _failure(exc: Exception) -> str:
    """What an exception that is not a GridError says about a face."""
    if type(exc).__module__.startswith("OCP"):
        return f"OpenCASCADE failed: {type(exc).__name__}: {exc}"
    return f"failed with {type(exc).__name__}: {exc}"


def _count_edges(topo) -> tuple[int, int, int]:
    """Edges, degenerate edges and seams of a face, counted without its loop."""
    edges, degenerate = _count(topo, TopAbs_EDGE), 0
    ex = TopExp_Explorer(topo, TopAbs_EDGE)
    seam_edges: list = []
    while ex.More():
        e = TopoDS.Edge_s(ex.Current())
        if BRep_Tool.Degenerated_s(e):
            degenerate += 1
        elif BRep_Tool.IsClosed_s(e, topo) and not any(e.IsSame(s) for s in seam_edges):
            seam_edges.append(e)
        ex.Next()
    return edges, degenerate, len(seam_edges)


def _count(shape, kind) -> int:
    n = 0
    ex = TopExp_Explorer(shape, kind)
    while ex.More():
        n += 1
        ex.Next()
    return n
