"""The job: CAD faces to grids, through one face path with one skip policy.

Data flows one way: a file is read into faces (:mod:`nurbsgrid.occ.read`); each face
is planned either by a fixed ``shape`` or, for conformal shells, by the shared points
of its sides (counts from :mod:`nurbsgrid.conformal`, points from
:mod:`nurbsgrid.occ.shell`); :func:`grid_face` samples it (:mod:`nurbsgrid.occ.sample`)
and grids it (:func:`nurbsgrid.pipeline.build_grid`). Every mode — ``mesh_cad`` with
``shape=`` or ``spacing=``, :func:`grid_shell`, the cadquery plugin and the command
line — goes through :func:`grid_face`, and a face that cannot be gridded is skipped
the same way in all of them (:func:`attempt`): a reason naming the face, never an
exception raised through, never a folded grid.

Faces and files can be spread over a :class:`concurrent.futures.Executor`
(``executor=``, or ``jobs=N`` worker processes): processes on one machine, or a Dask
``Client.get_executor()`` for a cluster. Workers read the file themselves (once per
process) or get the faces as cadquery shapes, which travel as OpenCASCADE's binary
BRep; a conformal shell's edges and counts are made first, in the caller, and its
blocks then in parallel. Results are the same, bitwise, as a serial run, in the same
order, and a face that fails in a worker is a skip with its reason.
"""

from __future__ import annotations

import itertools
import math
import os
import threading
import weakref
from collections import OrderedDict
from collections.abc import Callable, Iterable, Mapping, Sequence
from concurrent.futures import Executor
from dataclasses import dataclass, field, replace
from typing import Any, Literal, TypeVar

import numpy as np

from . import _validate
from .conformal import SideRun, ShellGrid, assign_counts, grid_sides, initial_counts, side_line, weld
from .distribution import Explicit
from .errors import (
    CADError, FaceError, FoldedGridError, FoldedParameterSpaceError, GridError, InputError, LimitError, OptionError,
)
from .grid import BackgroundGrid, SurfaceGrid
from .options import GridOptions, milder_space
from .pipeline import build_grid, check_folds, check_size, smoothing_shortfall

__all__ = [
    "MeshResult", "mesh_cad", "mesh_many", "grid_faces", "grid_shell", "grid_face", "grid_shaped", "grid_decomposed",
    "attempt", "grid_options", "with_grid_notes", "off_surface_note", "OFF_SURFACE",
]

#: progress(done, total), called after each face.
Progress = Callable[[int, int], Any]
T = TypeVar("T")

# Default background of a face in shape mode.
BACKGROUND = (101, 101)
#: A grid made without ``exact`` whose points lie farther than this fraction of its
#: face's size (``FaceSurface.size``) from the face's exact surface says so in its
#: face's note (:attr:`SurfaceGrid.off_surface`, :func:`off_surface_note`).
OFF_SURFACE = 1e-4
# Rounds of a conformal shell: faces whose grid folds get finer counts (doubled at
# most _DOUBLINGS times), or are cut into blocks, and the counts are solved again, at
# most this many times in all.
_SHELL_ROUNDS = 5
_DOUBLINGS = 3
# Rounds for the faces a shell still skips, in each milder parameter space after the
# asked one (``GridOptions.space_fallback``).
_MILDER_ROUNDS = 3


@dataclass(frozen=True)
class MeshResult:
    """The grids of a CAD file, one block per face that could be gridded.

    Attributes
    ----------
    grids : list of SurfaceGrid
        One grid per gridded face, named after it (see :attr:`CADModel.names`), or
        the blocks of a decomposed face, named ``f"{name}.{b}"``, one after the other.
    skipped : list of (int, str)
        Face index (0-based, the order of :func:`read_cad`) and the reason, for each
        face that could not be gridded.
    unit : str or None
        The length unit of the grids' coordinates (the file's; None for BREP).
    indices : list of int
        The face index of each grid, parallel to ``grids`` (repeated for the blocks
        of a decomposed face).
    shell : ShellGrid or None
        With ``spacing=``: the conformal shell (edges, block sides on them); None
        otherwise, and with ``solids="each"`` (see ``shells``).
    shells : list of ShellGrid
        With ``spacing=``: one shell per solid with ``solids="each"``, else the one.
    solids : list of int or None
        With ``solids="each"``: the solid of each grid (the order of the file's
        solids; faces in no solid come last, as one more group).
    unread : int or None
        Faces of the file that OpenCASCADE's reader left out (see
        :attr:`CADModel.unread`).
    lost : tuple of str
        Entities of the file that failed to load (see :attr:`CADModel.lost`).
    notes : list of (int, str)
        Face index and how it was made where that is not quite as asked: gridded only
        in a milder parameter space than the one asked for
        (``GridOptions.space_fallback``), with what the asked space gave; smoothed
        short of the tolerance (the blocks named, and what stopped them).
    """

    grids: list[SurfaceGrid]
    skipped: list[tuple[int, str]]
    unit: str | None
    indices: list[int] = field(default_factory=list)
    shell: ShellGrid | None = field(default=None, repr=False)
    shells: list[ShellGrid] = field(default_factory=list, repr=False)
    solids: list[int] | None = None
    unread: int | None = None
    lost: tuple[str, ...] = ()
    notes: list[tuple[int, str]] = field(default_factory=list)

    def by_solid(self) -> dict[int, list[SurfaceGrid]]:
        """The grids of each solid (with ``solids="each"``; else all under 0)."""
        out: dict[int, list[SurfaceGrid]] = {}
        for g, s in zip(self.grids, self.solids or [0] * len(self.grids)):
            out.setdefault(s, []).append(g)
        return out

    def blocks_of(self, face: int) -> list[SurfaceGrid]:
        """The blocks made from face ``face`` (its index in the file)."""
        return [g for g, k in zip(self.grids, self.indices) if k == face]


def grid_options(options: GridOptions | None, keywords: Mapping[str, Any]) -> GridOptions:
    """One :class:`GridOptions` from an options value and/or keyword options.

    Raises
    ------
    OptionError
        An unknown keyword (naming the allowed ones) or a bad value.
    """
    if options is not None and not isinstance(options, GridOptions):
        raise InputError(f"options must be a GridOptions; got {type(options).__name__}")
    if not keywords:
        return options if options is not None else GridOptions()
    return GridOptions.from_keywords(keywords, base=options)


# -- one face ---------------------------------------------------------------------------


@dataclass(frozen=True)
class BlockSides:
    """The shared points of a block's four sides, by layout side (loop direction).

    Attributes
    ----------
    lines : tuple of 4 (n, 3) float
    positions : tuple of 4 (n,) float
        Normalized arc-length positions, 0 to 1.
    runs : tuple of 4 list of SideRun
    """

    lines: tuple[np.ndarray, ...]
    positions: tuple[np.ndarray, ...]
    runs: tuple[list[SideRun], ...]


@dataclass(frozen=True)
class FaceGrid:
    """A face's grid, and for a shell block the edge stretches of its sides; ``note``
    says how it was made where that is not as asked (in a milder parameter space)."""

    grid: SurfaceGrid
    sides: dict[str, tuple[SideRun, ...]] | None = None
    shift: float = 0.0
    note: str | None = None


def grid_face(
    face: Any,
    name: str,
    options: GridOptions,
    *,
    shape: tuple[int, int] | None = None,
    background: tuple[int, int] | None = None,
    loop: Any = None,
    layout: Any = None,
    sides: BlockSides | None = None,
    background_grid: BackgroundGrid | None = None,
    surface: Any = None,
) -> FaceGrid:
    """Grid one face: from a shape, or on the shared points of its sides.

    Parameters
    ----------
    face : cadquery.Face or TopoDS_Face
        The face (with ``shape``).
    name : str
        Its block name.
    options : GridOptions
    shape : (nl, nm) int, optional
        The grid's points: the face is sampled by
        :func:`~nurbsgrid.occ.sample.sample_face` on ``background``.
    background : (ni, nj) int, optional
        Background samples (default 101 x 101 with ``shape``; about twice the
        block's points with ``sides``).
    loop, layout, sides : optional
        Instead of ``shape``: the face's loop and layout
        (:mod:`nurbsgrid.occ.topology`) and the points its sides must take; the grid
        is made with those points' arc-length positions as its distributions and
        its boundary lines are then those points exactly.
    background_grid : BackgroundGrid, optional
        With ``sides``, instead of ``loop`` and ``layout``: the block's background,
        ready (a block of a decomposed face, :mod:`nurbsgrid.occ.loops`); ``sides``
        then run around its boundary (line j = 0 with i increasing, i = ni - 1, back
        along j = nj - 1, back along i = 0).

    Returns
    -------
    FaceGrid

    Raises
    ------
    GridError
        The face cannot be gridded (its sampling, parameter space or grid fails, or
        the grid folds).
    """
    from .occ.sample import face_layout, onto_edges, sample_face, sample_layout

    if sides is None:
        if shape is None:
            raise InputError("grid_face needs shape= or sides=")
        if not options.exact:
            bg = sample_face(face, background or BACKGROUND, name=name, surface=surface)
            return FaceGrid(_off_surface(build_grid(bg, shape, options)))
        # on the true surface, the boundary on the true edges too (not the chords of
        # the background's samples); the cells it moves are checked again for folds
        loop, layout = face_layout(face, name=name, surface=surface)
        bg, flipped = sample_layout(loop, layout, background or BACKGROUND, name=name)
        grid = build_grid(bg, shape, replace(options, folds="mark"))
        pts, uv = onto_edges(loop, layout, flipped, grid.points, grid.native_uv)
        folded = _rim_folds(pts) if grid.folded is None else grid.folded | _rim_folds(pts)
        grid = replace(grid, points=pts, native_uv=uv, folded=folded if folded.any() else None)
        return FaceGrid(check_folds(grid, options.folds))

    lines, positions, runs = list(sides.lines), list(sides.positions), list(sides.runs)
    n_i, n_j = len(lines[0]), len(lines[1])
    if background_grid is not None:
        # the sides run around the background: the unflipped layout's mapping
        bg, around = background_grid, grid_sides(False)
        check_size(n_i * n_j, bg.shape[0] * bg.shape[1], options.max_points, what=f"block {name!r}")
    else:
        if background is None:
            background = block_background((n_i, n_j))
        check_size(n_i * n_j, background[0] * background[1], options.max_points, what=f"block {name!r}")
        bg, flipped = sample_layout(loop, layout, background, name=name)
        around = grid_sides(flipped)
    dist, target, side_runs = {}, {}, {}
    for side, (s, rev) in around.items():
        x, t, r = lines[s], positions[s], runs[s]
        if rev:
            x, t = x[::-1], 1.0 - t[::-1]
            m = len(x) - 1
            r = [SideRun(q.edge, not q.forward, m - q.stop, m - q.start, q.last, q.first) for q in r][::-1]
        target[side], dist[side], side_runs[side] = x, Explicit(tuple(t.tolist())), tuple(r)
    nl, nm = len(target["jmin"]), len(target["imin"])
    grid = build_grid(bg, (nl, nm), replace(options, distribution=dist, folds="mark"))
    pts = grid.points.copy()
    views = {"imin": pts[0, :], "imax": pts[-1, :], "jmin": pts[:, 0], "jmax": pts[:, -1]}
    moved = 0.0
    for side, view in views.items():
        moved = max(moved, float(np.abs(view - target[side]).max()))
        view[...] = target[side]
    # the boundary moved by ``moved`` only (edge tolerance): the folds stand
    grid = check_folds(replace(grid, points=pts), options.folds)
    return FaceGrid(grid if options.exact else _off_surface(grid), side_runs, moved)


def _off_surface(grid: SurfaceGrid) -> SurfaceGrid:
    """``grid`` (made without ``exact``) with its :attr:`~SurfaceGrid.off_surface`: how
    far beyond :data:`OFF_SURFACE` of its face's size it lies from the exact surface."""
    surface = grid.surface
    if grid.native_uv is None or not callable(getattr(surface, "distance_beyond", None)) or not surface.size > 0:
        return grid
    found = surface.distance_beyond(grid.points, grid.native_uv, OFF_SURFACE * surface.size)
    return replace(grid, off_surface=found)


def off_surface_note(grid: SurfaceGrid) -> str | None:
    """What a grid that lies off its face's surface says (its name, the distance and its
    fraction of the face's size); None for a grid within :data:`OFF_SURFACE` of it, or
    not checked."""
    if not grid.off_surface:
        return None
    size = grid.surface.size
    return (
        f"{grid.name}: lies up to {grid.off_surface:.3g} off the face's surface ({grid.off_surface / size:.1e} "
        f"of its size {size:.3g}), between the background's samples (exact=True, --exact, puts it on the surface)"
    )


def _rim_folds(points: np.ndarray, depth: int = 3) -> np.ndarray:
    """:func:`nurbsgrid.metrics.fold_mask` of the cells a grid's boundary lines
    touch, and of their neighbours: of the strips ``depth`` cells deep along its
    sides (the whole grid when they would cover it); False elsewhere."""
    from .metrics import fold_mask

    nl, nm = points.shape[:2]
    if min(nl, nm) <= 2 * (depth + 1):
        return fold_mask(points)
    mask = np.zeros((nl - 1, nm - 1), dtype=bool)
    mask[:depth] |= fold_mask(points[: depth + 1])
    mask[-depth:] |= fold_mask(points[-depth - 1 :])
    mask[:, :depth] |= fold_mask(points[:, : depth + 1])
    mask[:, -depth:] |= fold_mask(points[:, -depth - 1 :])
    return mask


def block_background(shape: tuple[int, int]) -> tuple[int, int]:
    """The background samples for a block of ``shape`` points: about twice as many
    along each direction, 41 to 301."""
    return tuple(int(min(max(2 * n + 1, 41), 301)) for n in shape)


# -- shape mode: one block, or the blocks of a decomposition ---------------------------------


def grid_shaped(
    face: Any, name: str, options: GridOptions, shape: tuple[int, int], background: tuple[int, int] | None = None
) -> FaceGrid | tuple[FaceGrid, ...]:
    """Grid a face by ``shape``: one block, or the 4-sided blocks of its decomposition.

    Decided by the face's loops (:func:`nurbsgrid.occ.loops.face_records`): a face
    with holes (inner wires) and a cap (an outer loop of at most three smooth edges,
    no real corner) are decomposed at once; any other face is first gridded as one
    block (:func:`grid_face`), and decomposed when that fails (its background folds
    in (u, v) or leaves the face, its seam does not split it, its grid folds); a face
    whose one block folds and whose blocks fail is last gridded as one block of about
    as many points over square cells (:func:`nurbsgrid.occ.sample.even_shape`: a
    slender face, a thread's flank, gets more points along it). A face
    of more than four real corners, or of at most three edges and two real corners (a
    half disc), gridded as one block is decomposed too, and the blocks kept
    when their largest equiangle skewness is below the one block's, or at most 0.6
    where the one block has a pole (collapsed cells, which its skewness leaves out). With
    ``options.three_sided == "split"``, a face of three real corners and no hole
    (:meth:`~nurbsgrid.occ.loops.FaceRecords.three_sided`) is three blocks of its
    midpoint decomposition (``"polar"``) instead of one block with a pole.

    A face that cannot be gridded so in ``options.space`` is tried, all of it again,
    in the milder spaces (``options.space_fallback``, see
    :func:`nurbsgrid.options.milder_space`); its blocks then say so in their ``note``.

    Blocks are named ``f"{name}.{b}"`` (a decomposition of one block, as a face of
    four corners whose one block folds may get, keeps ``name``); their counts follow
    from ``shape`` (see
    :func:`nurbsgrid.occ.loops.spacing_for_shape`), and their backgrounds from the
    blocks' own points (``background`` is the one block's).

    Returns
    -------
    FaceGrid, or tuple of FaceGrid (the blocks)

    Raises
    ------
    GridError
        The face cannot be gridded any way: the one block's reason, then the
        decomposition's and the square cells', then each milder space's.
    """
    first = None
    tried: list[str] = []
    opts: GridOptions | None = options
    while opts is not None:
        try:
            made = _grid_shaped_in(face, name, opts, shape, background)
        except LimitError:
            raise
        except GridError as exc:
            if first is None:
                first = exc
            else:
                tried.append(f"in the {opts.space} space: {_reason(name, exc)}")
            opts = _milder(opts) if _in_space(exc) else None
            continue
        if first is None:
            return made
        note = _milder_note(name, opts.space, options.space, "; ".join([_reason(name, first)] + tried))
        return replace(made, note=note) if isinstance(made, FaceGrid) else tuple(replace(b, note=note) for b in made)
    if not tried:
        raise first
    raise FaceError(_label(name, "; ".join([_reason(name, first)] + tried)), face=getattr(first, "face", None),
                    name=name, in_space=True) from None


def _in_space(exc: BaseException) -> bool:
    """Whether a face's failure may depend on the parameter space: the space folds, or
    the grid made in it does (a surface that collapses, a background that folds in
    (u, v) or a loop no lattice closes on fail alike in every space)."""
    return isinstance(exc, (FoldedParameterSpaceError, FoldedGridError)) or getattr(exc, "in_space", False)


def with_grid_notes(
    notes: list[tuple[int, str]], grids: list[SurfaceGrid], indices: list[int], options: GridOptions
) -> list[tuple[int, str]]:
    """``notes`` (face, what it says) with what the faces' blocks say of themselves:
    smoothing that stopped short of its tolerance
    (:func:`nurbsgrid.pipeline.smoothing_shortfall`) and points off the surface
    (:func:`off_surface_note`), each block named, after the face's own note; by face.
    ``grids`` and ``indices`` are parallel (a decomposed face's blocks repeat its index)."""
    said = {n: [text] for n, text in notes}
    for grid, n in zip(grids, indices):
        for why in (smoothing_shortfall(grid, options), off_surface_note(grid)):
            if why is not None:
                said.setdefault(n, []).append(why)
    return [(n, "; ".join(said[n])) for n in sorted(said)]


def _milder_note(name: str, space: str, asked: str, why: str) -> str:
    """What a face made in a milder space says: that space, and what the asked one gave."""
    return _label(name, f"made in the {space} parameter space; in the {asked} space: {why}")


def _milder(options: GridOptions) -> GridOptions | None:
    """The options in the next milder parameter space; None where there is none, or
    where ``options.space_fallback`` is off."""
    space = milder_space(options.space) if options.space_fallback else None
    return None if space is None else options.replace(space=space)


def _grid_shaped_in(face: Any, name: str, options: GridOptions, shape: tuple[int, int],
                    background: tuple[int, int] | None) -> FaceGrid | tuple[FaceGrid, ...]:
    """:func:`grid_shaped` in ``options.space`` alone."""
    from .occ.loops import cusp, face_records, surface_fold, wire_counts
    from .occ.sample import even_shape

    unreadable: list[GridError] = []
    spaced: list[GridError] = []  # the blocks' and square cells' errors (see _in_space)

    def records_of(surface: Any = None) -> Any:
        try:
            return face_records(face, name=name, surface=surface)
        except LimitError:
            raise
        except GridError as exc:
            unreadable.append(exc)  # not decomposable: said after the one block's reason
            return None

    try:
        wires, edges = wire_counts(face)
    except GridError:
        wires, edges = 1, 4  # not a face the loops can read: the one block says why
    split = options.three_sided == "split"
    records = records_of() if wires > 1 or edges <= 3 or split else None  # built only where needed
    if records is not None and (records.holes or _is_cap(records)):
        return grid_decomposed(records, name, options, shape)
    if split and records is not None and records.three_sided():
        return grid_decomposed(records, name, options, shape, method="polar")
    try:
        one = grid_face(face, name, options, shape=shape, background=background,
                        surface=None if records is None else records.surface)
    except LimitError:
        raise
    except GridError as exc:
        records = records or records_of()
        # both reasons: the one block's first (its kind), then the blocks'
        first = _label(name, _reason(name, exc))
        if records is None and not unreadable:
            raise
        if records is None:
            reasons = [_unlabel(name, str(unreadable[-1]))]
        else:
            try:
                return grid_decomposed(records, name, options, shape)
            except LimitError:
                raise
            except GridError as why:
                reasons = [_reason(name, why)]
                spaced.append(why)
        if isinstance(exc, FoldedGridError):
            # a slender face (a thread's flank, 160 long and 0.6 wide) whose one block
            # folds for too few points along it: its points spread evenly
            try:
                even = even_shape(face, shape[0] * shape[1], name=name)
                return grid_face(face, name, options, shape=even, background=block_background(even))
            except LimitError:
                raise
            except GridError as why:
                reasons.append(f"as one block of square cells: {_reason(name, why)}")
                spaced.append(why)
        if records is not None:
            # what in the face's geometry stands in the way, where that can be said
            reasons += [n for n in (surface_fold(records), cusp(records)) if n]
        raise FaceError(f"{first}; as blocks: {'; '.join(reasons)}", face=getattr(exc, "face", None), name=name,
                        in_space=any(_in_space(e) for e in [exc, *spaced])) from None
    if edges > 4:
        records = records or records_of(one.grid.surface)
    if records is not None and (records.real_corners() > 4 or _is_corner_cap(records)):
        try:
            blocks = grid_decomposed(records, name, options, shape)
        except GridError:
            return one
        from .metrics import quality

        # a one block with a pole (collapsed cells, left out of its skewness) gives way
        # to blocks within the skewness wanted of caps
        single = quality(one.grid.points)
        worst = max(quality(b.grid.points).skewness_max for b in blocks)
        if worst < single.skewness_max or (single.degenerate and worst <= _CAP_SKEWNESS):
            return blocks
    return one


def grid_decomposed(records: Any, name: str, options: GridOptions, shape: tuple[int, int] | None,
                    method: str = "auto", *, shell: ShellFace | None = None) -> tuple[FaceGrid, ...]:
    """The blocks of a face's decomposition (``method`` as for
    :func:`nurbsgrid.decompose.decompose`), each by :func:`grid_face` on its ready
    background, its sides the points shared with its neighbours.

    The counts follow from ``shape`` (see :func:`nurbsgrid.occ.loops.spacing_for_shape`),
    or, for a face of a conformal shell, from ``shell``: the face's edges keep the
    shell's counts and points, and the blocks' sides say which shell edges they run
    over.

    Where a face with holes gets a block that cannot be gridded (one that folds
    where the O-grid's joins meet a slender hole), its holes are ringed again without
    a ring of their own and then with a thinner one (``ring=None``, ``0.2``); the
    first reason is the one raised when none works. A face cut along a new seam
    (``records.reseamed``) is tried on its own seam too when no ring gives blocks.
    """
    first = None
    for ring in (0.35, None, 0.2) if records.holes else (0.35,):
        try:
            return _grid_blocks(records, name, options, shape, ring, method, shell)
        except LimitError:
            raise
        except GridError as exc:
            first = first or exc
    if records.reseamed and shell is None:
        # the face's own seam, where the new one gives no blocks (not in a shell: the
        # shell counted the new seam's blocks)
        from .occ.loops import face_records

        try:
            return grid_decomposed(face_records(records.surface.face, name=records.name, surface=records.surface,
                                                reseam=False), name, options, shape, method)
        except LimitError:
            raise
        except GridError:
            pass
    raise first


@dataclass(frozen=True, eq=False)
class ShellFace:
    """What a conformal shell fixes of a decomposed face: the spacing, and per record
    edge id its count, its shared points and their fractions of the edge's length (in
    loop direction), and its shell edge with whether the loop runs along it and the
    index there of the record edge's first point."""

    spacing: float
    counts: Mapping[int, int]
    points: Mapping[int, tuple[np.ndarray, np.ndarray]]
    edges: Mapping[int, tuple[int, bool, int]]


def _grid_blocks(records: Any, name: str, options: GridOptions, shape: tuple[int, int] | None,
                 ring: float | None, method: str, shell: ShellFace | None) -> tuple[FaceGrid, ...]:
    from .occ.loops import block_backgrounds, plan_decomposition

    if shell is None:
        dec = plan_decomposition(records, shape, ring=ring, method=method)
        blocks = block_backgrounds(records, dec, name=name)
    else:
        dec = plan_decomposition(records, None, ring=ring, method=method, spacing=shell.spacing,
                                 fixed=shell.counts)
        blocks = block_backgrounds(records, dec, name=name, shared=shell.points)
    out = []
    for b in blocks:
        runs = ([], [], [], []) if shell is None else tuple(_piece_runs(side, shell.edges) for side in b.pieces)
        sides = BlockSides(b.lines, b.positions, runs)
        label = b.background.name if len(blocks) > 1 else name  # one block keeps the face's name
        bg = b.background if len(blocks) > 1 else replace(b.background, name=name)
        out.append(grid_face(None, label, options, sides=sides, background_grid=bg))
    return tuple(out)


def _piece_runs(pieces: Any, edges: Mapping[int, tuple[int, bool, int]]) -> list[SideRun]:
    """The shell-edge stretches of a decomposed block's side (its cuts, and lines the
    decomposition added inside the face, are no edges of the shell)."""
    runs, index = [], 0
    for p in pieces:
        if p.kind == "edge" and p.id in edges:
            g, forward, origin = edges[p.id]
            a, b = (origin + p.start, origin + p.stop) if forward else (origin - p.start, origin - p.stop)
            runs.append(SideRun(g, b >= a, index, index + p.count, a, b))
        index += p.count
    return runs


def _is_cap(records: Any) -> bool:
    outer = records.loops.loops[0]
    return len(outer.edges) <= 3 and records.real_corners() == 0 and not records.seams


# Blocks of at most this equiangle skewness replace a one-block grid that has a pole.
_CAP_SKEWNESS = 0.6


def _is_corner_cap(records: Any) -> bool:
    outer = records.loops.loops[0]
    return len(outer.edges) <= 3 and records.real_corners() == 2 and not records.seams


def _unlabel(name: str, message: str) -> str:
    return message[len(name) + 2:] if message.startswith(f"{name}: ") else message


def attempt(index: int, name: str, work: Callable[[], T]) -> T | FaceError:
    """Run ``work`` for face ``index``; a face that cannot be gridded becomes a FaceError.

    The one skip policy of every mode: errors nurbsgrid raises on purpose
    (:class:`~nurbsgrid.errors.GridError`) and OpenCASCADE's exceptions on one odd
    face become a :class:`~nurbsgrid.errors.FaceError` with the face's index, name
    and reason (a folded grid says whether its background folds too); anything else
    is a bug and is raised.

    Returns
    -------
    The result of ``work``, or the FaceError.
    """
    try:
        return work()
    except FoldedGridError as exc:
        return FaceError(_label(name, _fold_reason(exc)), face=index, name=name, folded=True)
    except LimitError:
        raise  # a request too large is the caller's, not the face's
    except GridError as exc:
        return FaceError(_label(name, str(exc)), face=index, name=name, in_space=_in_space(exc))
    except Exception as exc:
        # OpenCASCADE's exceptions (Standard_Failure and kin) on one odd face
        if not type(exc).__module__.startswith("OCP"):
            raise
        return FaceError(_label(name, f"OpenCASCADE failed: {type(exc).__name__}: {exc}"), face=index, name=name)


def _reason(name: str, exc: GridError) -> str:
    """Why a face could not be gridded, without its name in front."""
    return _unlabel(name, _fold_reason(exc) if isinstance(exc, FoldedGridError) else str(exc))


def _fold_reason(exc: FoldedGridError) -> str:
    grid = exc.grid
    if grid is None:
        return str(exc)
    mask = grid.folded
    cells = mask.size
    return (
        f"its {grid.shape[0]}x{grid.shape[1]} grid folds: {int(mask.sum())} of {cells} cells turn "
        f"over, the first at (l, m) = {exc.cells[0]}{_FINER_HINT}"
    )


def _label(name: str, message: str) -> str:
    return message if message.startswith(f"{name}:") or message.startswith(f"{name} ") else f"{name}: {message}"


# -- tasks, serial or on an executor ---------------------------------------------------------

# Models read in this process, by file identity (path, modification time, size): every
# model still held anywhere in the process (weakly: a job's own models, which its tasks,
# and workers forked from it, find here instead of reading the file again), and the last
# ones read (strongly, up to _RECENT_BYTES of their files: a worker reads a file once for
# all the tasks it gets of it, and again only after many other files). A model takes
# about its file's size in memory.
_HELD: weakref.WeakValueDictionary = weakref.WeakValueDictionary()
_RECENT: OrderedDict[tuple[str, int, int], Any] = OrderedDict()
_RECENT_BYTES = 256 * 2**20
_MODELS_LOCK = threading.Lock()


def _read_model(path: str, strict: bool = False) -> Any:
    from .occ.read import read_cad

    try:
        st = os.stat(path)
    except OSError:
        return read_cad(path)  # which says what is wrong with the path
    key = (os.path.abspath(path), st.st_mtime_ns, st.st_size)
    with _MODELS_LOCK:
        model = _HELD.get(key)
    # a model read leniently that lost entities is not what a strict read gives
    if model is None or (strict and model.lost):
        model = read_cad(path, strict=strict)
    with _MODELS_LOCK:
        _HELD[key] = model
        _RECENT[key] = model
        _RECENT.move_to_end(key)
        while len(_RECENT) > 1 and sum(k[2] for k in _RECENT) > _RECENT_BYTES:
            _RECENT.popitem(last=False)
    return model


class _LazySurface:
    """A face's exact surface, made on first use (for grids made in other processes,
    whose own surface object stayed there)."""

    def __init__(self, face: Any) -> None:
        self._face = face
        self._surface = None

    def __getattr__(self, name: str) -> Any:
        if name.startswith("__"):
            raise AttributeError(name)
        if self.__dict__["_surface"] is None:
            from .occ.surface import FaceSurface

            self.__dict__["_surface"] = FaceSurface(self.__dict__["_face"])
        return getattr(self.__dict__["_surface"], name)

    def __repr__(self) -> str:
        return "FaceSurface(made on first use)"


@dataclass(frozen=True)
class _Task:
    """Faces for one call of :func:`_run_task`: from a file (``path``, read by the
    worker) or given (``faces``: cadquery Faces, which pickle as binary BRep).

    ``items``: (key, face index, name, layout index or -1, BlockSides or None).
    """

    path: str | None
    faces: tuple[Any, ...] | None
    items: tuple[tuple[int, int, str, int, BlockSides | None], ...]
    shape: tuple[int, int] | None
    background: tuple[int, int] | None
    options: GridOptions


def _run_task(
    task: _Task,
    local: bool = False,
    plans: Mapping[int, Any] | None = None,
    each: Callable[[tuple[int, Any]], Any] | None = None,
) -> list[tuple[int, FaceGrid | FaceError]]:
    """Grid a task's faces; in another process (``local`` False) the grids leave their
    surface behind (the caller gives them one made on first use). ``plans``: the
    caller's (loop, layout) of shell blocks, by key; elsewhere they are rebuilt from
    the face, the same. ``each(item)`` is called after each face (in this process)."""
    from .occ.shell import block_layouts, block_loop

    # the file's OpenCASCADE faces: cadquery is not needed to grid them
    faces = _read_model(task.path).occ_faces if task.path is not None else task.faces
    out = []
    for key, k, name, layout, sides in task.items:
        face = faces[k]

        def work(key=key, face=face, name=name, layout=layout, sides=sides) -> FaceGrid:
            if sides is None:
                return grid_shaped(face, name, task.options, task.shape, task.background)
            if plans is not None and key in plans:
                loop, chosen = plans[key]
            else:
                loop, _ = block_loop(face, name)
                chosen = block_layouts(loop)[layout]
            return grid_face(None, name, task.options, background=task.background, loop=loop,
                             layout=chosen, sides=sides)  # fmt: skip

        result = attempt(key, name, work)
        if not local and isinstance(result, FaceGrid):
            result = replace(result, grid=replace(result.grid, surface=None))
        elif not local and isinstance(result, tuple):
            result = tuple(replace(r, grid=replace(r.grid, surface=None)) for r in result)
        out.append((key, result))
        if each is not None:
            each(out[-1])
    return out


def _run(
    tasks: list[_Task],
    faces: Sequence[Any],
    executor: Executor | None,
    jobs: int | None,
    progress: Progress | None,
    plans: Mapping[int, Any] | None = None,
) -> dict[int, FaceGrid | FaceError]:
    """Run tasks serially, on ``executor``, or on ``jobs`` forked worker processes;
    ``faces[key]`` is the face of each item (for the surface of grids made elsewhere)."""
    total = sum(len(t.items) for t in tasks)
    done = 0
    results: dict[int, FaceGrid | FaceError] = {}

    def collect_one(item) -> None:
        nonlocal done
        results[item[0]] = item[1]
        done += 1
        if progress is not None:
            progress(done, total)

    def collect(out) -> None:
        for item in out:
            collect_one(item)

    owned = None
    if executor is None and jobs is not None and jobs > 1 and total > 1:
        # the first face here: the kernels are compiled (or loaded) once, before the fork
        from ._jit import compiled

        first = tasks[0]
        with compiled():
            _run_task(replace(first, items=first.items[:1]), local=True, plans=plans, each=collect_one)
        tasks = [replace(first, items=first.items[1:])] * (len(first.items) > 1) + tasks[1:]
        import multiprocessing
        from concurrent.futures import ProcessPoolExecutor

        owned = executor = ProcessPoolExecutor(jobs, mp_context=multiprocessing.get_context("fork"))
    try:
        if executor is None:
            for task in tasks:
                _run_task(task, local=True, plans=plans, each=collect_one)
        else:
            from concurrent.futures import as_completed

            futures = [executor.submit(_run_task, task) for task in tasks]
            for future in as_completed(futures):
                collect(future.result())
    finally:
        if owned is not None:
            owned.shutdown(cancel_futures=True)
    for key, result in results.items():
        if isinstance(result, FaceGrid) and result.grid.surface is None and result.grid.native_uv is not None:
            results[key] = replace(result, grid=replace(result.grid, surface=_LazySurface(faces[key])))
        elif isinstance(result, tuple) and any(r.grid.surface is None for r in result):
            surface = _LazySurface(faces[key])  # one per face, for all its blocks
            results[key] = tuple(replace(r, grid=replace(r.grid, surface=surface)) if r.grid.surface is None
                                 and r.grid.native_uv is not None else r for r in result)  # fmt: skip
    return results


def _chunks(items: list, executor: Executor | None, jobs: int | None) -> list[list]:
    """Items in chunks: a few per worker, so that the work stays balanced."""
    if executor is None and (jobs is None or jobs <= 1):
        return [items] if items else []
    workers = jobs or getattr(executor, "_max_workers", None) or 2
    size = max(1, math.ceil(len(items) / (8 * workers)))
    return [items[k:k + size] for k in range(0, len(items), size)]


def _check_parallel(executor: Any, jobs: Any) -> int | None:
    if executor is not None and not isinstance(executor, Executor):
        raise InputError(f"executor must be a concurrent.futures.Executor; got {type(executor).__name__}")
    if jobs is None:
        return None
    if isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 1:
        raise InputError(f"jobs must be a whole number of at least 1; got {jobs!r}")
    if executor is not None and jobs > 1:
        raise InputError("give executor= or jobs=, not both")
    return jobs


def _transportable(faces: Sequence[Any]) -> tuple[Any, ...]:
    """Faces as cadquery Faces, which pickle as OpenCASCADE's binary BRep (exact)."""
    import cadquery as cq

    return tuple(f if isinstance(f, cq.Face) else cq.Face(f) for f in faces)


# -- faces by shape ---------------------------------------------------------------------


def grid_faces(
    faces: Sequence[Any],
    names: Sequence[str],
    shape: tuple[int, int],
    options: GridOptions,
    *,
    background: tuple[int, int] = BACKGROUND,
    progress: Progress | None = None,
    executor: Executor | None = None,
    jobs: int | None = None,
    path: str | os.PathLike | None = None,
    indices: Sequence[int] | None = None,
) -> tuple[list[SurfaceGrid], list[FaceError], list[int], list[tuple[int, str]]]:
    """Grid each face by shape; faces that cannot be gridded are skipped with the reason.

    Parameters
    ----------
    faces : sequence of cadquery.Face or TopoDS_Face
    names : sequence of str
        A block name per face.
    shape : (nl, nm) int
    options : GridOptions
    background : (ni, nj) int
    progress : callable, optional
        ``progress(done, total)`` after each face (or chunk of faces).
    executor : concurrent.futures.Executor, optional
        Grid the faces there (processes, or a Dask client's executor).
    jobs : int, optional
        Without ``executor``: grid on this many forked worker processes.
    path, indices : optional
        The file the faces were read from and their indices in it: workers then read
        the file themselves instead of receiving the faces.

    Returns
    -------
    grids : list of SurfaceGrid
    skipped : list of FaceError
        ``face`` is the position in ``faces``.
    indices : list of int
        Position in ``faces`` of each grid.
    notes : list of (int, str)
        Position in ``faces`` and how it was made, for each face gridded in a milder
        parameter space than ``options.space`` (see :func:`grid_shaped`).
    """
    shape = _validate.grid_shape("shape", shape)
    background = _validate.grid_shape("background", background)
    jobs = _check_parallel(executor, jobs)
    per_face = shape[0] * shape[1]
    check_size(per_face * len(faces), background[0] * background[1] * len(faces), options.max_points,
               what=f"{len(faces)} faces of {shape[0]}x{shape[1]}")  # fmt: skip
    if path is not None:
        where = list(indices) if indices is not None else list(range(len(faces)))
        source = dict(path=os.fspath(path), faces=None)
    else:
        where = list(range(len(faces)))
        parallel = executor is not None or (jobs or 1) > 1
        source = dict(path=None, faces=_transportable(faces) if parallel else tuple(faces))
    items = [(n, where[n], name, -1, None) for n, name in enumerate(names)]
    tasks = [_Task(items=tuple(c), shape=shape, background=background, options=options, **source)
             for c in _chunks(items, executor, jobs)]  # fmt: skip
    results = _run(tasks, faces, executor, jobs, progress)
    grids, skipped, kept, notes = _gathered(results, range(len(faces)))
    return grids, [e for _, e in skipped], kept, notes


def _gathered(results: Mapping[int, Any], keys: Sequence[int]):
    """The faces ``keys`` of :func:`_run`'s results, in order: their grids (a decomposed
    face's blocks in turn), the (position in ``keys``, FaceError) of those skipped, the
    position of each grid's face, and (position, note) of those whose grid has a note."""
    grids, skipped, kept, notes = [], [], [], []
    for n, key in enumerate(keys):
        out = results[key]
        if isinstance(out, FaceError):
            skipped.append((n, out))
            continue
        blocks = out if isinstance(out, tuple) else (out,)
        if blocks[0].note is not None:
            notes.append((n, blocks[0].note))
        for block in blocks:
            grids.append(block.grid)
            kept.append(n)
    return grids, skipped, kept, notes


# -- conformal shells -------------------------------------------------------------------


def grid_shell(
    faces: Sequence[Any],
    names: Sequence[str] | None = None,
    *,
    spacing: float,
    cluster: Mapping[int, float] | None = None,
    background: tuple[int, int] | None = None,
    skip: bool = False,
    options: GridOptions | None = None,
    progress: Progress | None = None,
    executor: Executor | None = None,
    jobs: int | None = None,
    path: str | os.PathLike | None = None,
    indices: Sequence[int] | None = None,
    sew: bool | float = True,
    solid_of: Sequence[int] | None = None,
    **generate_options: Any,
) -> ShellGrid:
    """Grid faces conformally: one block per face, identical points on shared edges.

    Every edge of the faces gets one interval count and one set of points, computed
    once on its true 3-D curve and used by every face it bounds, so neighbouring
    blocks meet point for point (bitwise) and a triangulation of all blocks is
    watertight. Counts: :mod:`nurbsgrid.conformal`; edges and points:
    :mod:`nurbsgrid.occ.shell`; each block is made by :func:`grid_face` with its
    sides' distributions set to the shared points' arc-length positions
    (``Explicit``), its four boundary lines then those points themselves.

    A face whose grid folds with the counts its edges got (one interval across a
    thin strip, a thin leading edge) asks twice those counts of its edges (three
    times at most; an edge's count is raised to at most eight times the spacing's),
    and a face whose one block still fails is cut into blocks
    (:mod:`nurbsgrid.decompose`); a face with a spike whose one block fails (see
    :attr:`nurbsgrid.occ.shell.ShellTopology.spiked`) is cut at once, not refined.
    The counts are then solved again, at most five rounds in all (faces whose blocks
    and edges' points are those of an earlier round are not gridded again). A face
    whose finer counts did not help it loses them, and so do the faces
    refined since (its finer counts may have folded them). The round that skips
    fewest faces is returned (of those, the one of fewest points). Faces
    still skipped are then tried every way again in the next milder parameter space
    (``options.space_fallback``: centripetal, then uniform), at most three rounds each,
    the other faces as they were; :attr:`ShellGrid.notes` names the faces made so (and
    the blocks whose smoothing stopped short of its tolerance). A
    face skipped says what each try gave it (the counts of the spacing, twice, four
    and eight times them, as blocks, in each space).

    Parameters
    ----------
    faces : sequence of cadquery.Face or TopoDS_Face, or a shape
        The faces (e.g. of a solid or a whole file), or a cadquery Shape / OCP
        TopoDS_Shape whose faces are taken (``TopExp.MapShapes`` order).
    names : sequence of str, optional
        Block names (default ``face0``, ``face1``, ...).
    spacing : float
        Target point spacing along the edges, in model units: each edge segment gets
        ``ceil(length / spacing)`` intervals, raised where a block's opposite sides
        need equal counts.
    cluster : mapping of int to float, optional
        Edge index (the order of :attr:`ShellGrid.edge_points`) -> first spacing: the
        edges that meet the chosen edge's vertices are clustered toward them by a
        :class:`~nurbsgrid.distribution.Tanh` with that first interval.
    background : (ni, nj) int, optional
        Background samples per face (default: about twice the block's points, 41 to
        301 a direction).
    skip : bool
        Leave out faces that cannot be gridded (listed in :attr:`ShellGrid.skipped`)
        instead of raising; the other blocks stay conformal with each other.
    options : GridOptions, optional
    progress : callable, optional
        ``progress(done, total)`` after each block (or chunk of blocks).
    executor : concurrent.futures.Executor, optional
        Grid the blocks there once the edges and counts are made (processes, or a
        Dask client's executor); the result is the same, bitwise.
    jobs : int, optional
        Without ``executor``: grid the blocks on this many forked worker processes.
    path, indices : optional
        The file the faces were read from and their indices in it: workers then read
        the file themselves instead of receiving the faces.
    sew : bool or float
        Sew the faces first (:func:`nurbsgrid.occ.sew.sew_faces`), so that edges
        coinciding within the tolerance (a float, in model units; True: from the
        model's size and edge tolerances) become one edge with one set of points;
        False takes the faces' edges as they are.
    solid_of : sequence of int, optional
        The solid of each face (:func:`nurbsgrid.occ.shell.solid_groups`; found
        here when ``faces`` is a shape). A face that repeats an earlier one of the
        same solid, or of none (bare surfaces), is skipped; faces of two solids are
        never copies of each other (the wall two touching solids share is in both).
    **generate_options
        Options of :func:`nurbsgrid.generate` (``space``, ``interpolation``,
        ``exact``, ...); ``distribution`` is set here.

    Returns
    -------
    ShellGrid

    Raises
    ------
    FaceError
        A face cannot be gridded (without ``skip``; ``face`` and ``name`` say which).
    InputError
        A bad spacing, cluster or option, or more points than ``max_points``.
    """
    from .occ.loops import plan_decomposition
    from .occ.shell import duplicate_faces, edge_points, faces_of, shape_solids, shell_topology
    from .occ.surface import as_topods_face

    if not (isinstance(spacing, (int, float)) and not isinstance(spacing, bool)
            and math.isfinite(spacing) and spacing > 0):  # fmt: skip
        raise InputError(f"spacing must be a positive length; got {spacing!r}")
    opts = grid_options(options, generate_options)
    if opts.distribution is not None:
        raise InputError("grid_shell sets the distributions itself; do not pass distribution=")
    if background is not None:
        background = _validate.grid_shape("background", background)
    jobs = _check_parallel(executor, jobs)
    if solid_of is None:
        solid_of = shape_solids(faces)
    faces = faces_of(faces)
    if solid_of is not None and len(solid_of) != len(faces):
        raise InputError(f"solid_of gives {len(solid_of)} solids for {len(faces)} faces")
    names = list(names) if names is not None else [f"face{k}" for k in range(len(faces))]
    source_index = list(indices) if path is not None and indices is not None else list(range(len(faces)))
    sewing = None
    faces = [as_topods_face(f) for f in faces]
    repeats = duplicate_faces(faces, solid_of)  # before sewing: the neighbours are sewn to the copy kept
    if sew is not False:
        from .occ.sew import sew_faces

        kept = [n for n in range(len(faces)) if n not in repeats]
        sewn, sewing = sew_faces([faces[n] for n in kept], None if sew is True else sew)
        for n, f in zip(kept, sewn):
            faces[n] = f
        # workers get the sewn faces themselves: the file holds them unsewn
        path = None
        source_index = list(range(len(faces)))

    # what every round shares: what the faces give alone (edges, loops, layouts,
    # records), and per one-block face the digest of its inputs and its grid
    memo: dict = {}
    made_before: dict[int, tuple[bytes, Any]] = {}
    # faces that every way failed in ``opts.space``: the milder space each is tried in
    # now (``GridOptions.space_fallback``), and what the asked space gave it
    spaces: dict[int, GridOptions] = {}
    milder_why: dict[int, str] = {}

    def options_of(n: int) -> GridOptions:
        return spaces.get(n, opts)

    def topology(decompose: Mapping[int, str | None], least: Mapping[int, int]) -> Any:
        topo = shell_topology(faces, names, spacing=float(spacing), skip=skip, decompose=decompose, repeats=repeats,
                              memo=memo)
        if not least:
            return topo
        # at most 2 ** _DOUBLINGS times the spacing's count: a face refined from counts
        # its neighbours' refinement already raised does not compound them
        top = [2 ** _DOUBLINGS * max([1, *c]) for c in initial_counts(topo.edges, float(spacing))]
        return replace(topo, edges=[replace(e, least=min(least.get(g, 1), top[g])) for g, e in enumerate(topo.edges)])

    def shell_round(decompose: dict[int, str | None], least: Mapping[int, int]) -> tuple[ShellGrid, dict]:
        """The shell with the faces of ``decompose`` cut into blocks and the edges of
        ``least`` given at least those counts, and the faces that could not be
        gridded (see ``failed``). Faces whose one block's counts conflict with their
        neighbours' are added to ``decompose``."""
        topo = topology(decompose, least)
        plan = assign_counts(topo.edges + topo.inner, topo.blocks, float(spacing), max_points=opts.max_points, skip=skip)
        condition_of = {b: d for d in topo.decomposed for b in d.blocks}
        conflicts = {topo.faces[b]: reason for b, reason in plan.dropped if b not in condition_of}
        if conflicts:
            # faces whose one block's counts conflict with their neighbours': as blocks
            # (the conflict is their one block's reason, should the blocks fail too)
            decompose.update(conflicts)
            topo = topology(decompose, least)
            plan = assign_counts(topo.edges + topo.inner, topo.blocks, float(spacing), max_points=opts.max_points,
                                 skip=skip)
            condition_of = {b: d for d in topo.decomposed for b in d.blocks}
        skipped = [FaceError(_label(names[n], r), face=n, name=names[n]) for n, r in topo.skipped]
        dropped = {b for b, _ in plan.dropped}
        for b, reason in plan.dropped:
            n = topo.faces[b]
            if b in condition_of and any(e.face == n for e in skipped):
                continue  # another of its conditions said it
            if b in condition_of:
                reason = (f"{names[n]}: the counts the faces around it force on its edges cannot be met by the "
                          "blocks of its decomposition (opposite sides of a block cannot get equal sums)")  # fmt: skip
            skipped.append(FaceError(reason, face=n, name=names[n]))
        counts_of = plan.counts[: len(topo.edges)]
        welded = weld(topo.edges, counts_of, len(topo.vertices))

        # decomposed faces are planned with their edges' counts fixed (those inside the
        # face, such as a new seam's, as the shell solved them too); the points of an edge
        # go where the first of them to reach it put its nodes
        planned: dict[int, Any] = {}
        fractions: dict[int, np.ndarray] = {}
        # faces whose new seam splits an edge first: that edge needs a node where it does
        for d in sorted(topo.decomposed, key=lambda d: not d.pieces):
            if dropped.intersection(d.blocks):
                continue
            counts = {rid: int(sum(sum(plan.counts[k]) for k in ks)) for rid, ks in d.chains.items()}
            dec = attempt(d.face, names[d.face], lambda: plan_decomposition(d.records, None, spacing=float(spacing),
                                                                              fixed=counts, method=d.method))  # fmt: skip
            if isinstance(dec, FaceError):
                skipped.append(dec)
                continue
            planned[d.face] = counts
            along: dict[int, list[tuple[float, float, np.ndarray]]] = {}
            for rid, (g, forward) in d.edges.items():
                t = np.asarray(dec.edge_params[rid], dtype=np.float64)
                t = t if forward else 1.0 - t[::-1]
                if rid in d.pieces:
                    fa, fb = d.pieces[rid]
                    along.setdefault(g, []).append((fa, fb, fa + t * (fb - fa)))
                elif g not in along:
                    along[g] = [(0.0, 1.0, t)]  # a whole edge (a seam's: its first side)
            joined = attempt(d.face, names[d.face], lambda: {g: _joined(sorted(runs, key=lambda r: r[0]), names[d.face])
                                                             for g, runs in along.items() if g not in fractions})
            if isinstance(joined, FaceError):
                skipped.append(joined)
                del planned[d.face]
                continue
            fractions.update(joined)
        points, arcs = edge_points(topo, counts_of, welded, cluster, fractions)

        todo = [b for b in range(len(topo.blocks)) if b not in dropped and b not in condition_of]
        items, plans, marks, reused = [], {}, {}, {}
        for b in todo:
            block, k, n = topo.blocks[b], plan.choice[b], topo.faces[b]
            sides = attempt(n, block.name, lambda: _block_sides(block.layouts[k], counts_of, points, arcs,
                                                                block.name, spacing))  # fmt: skip
            if isinstance(sides, FaceError):
                skipped.append(sides)
                continue
            mark = _fingerprint(k, sides) + options_of(n).space.encode()
            if n in made_before and made_before[n][0] == mark:
                reused[n] = made_before[n][1]  # the same block as in an earlier round
                continue
            marks[n] = mark
            items.append((n, source_index[n], block.name, k, sides))
            plans[n] = (topo.loops[b], topo.layouts[b][k])
        if path is not None:
            source = dict(path=os.fspath(path), faces=None)
        else:
            parallel = executor is not None or (jobs or 1) > 1
            source = dict(path=None, faces=_transportable(faces) if parallel else tuple(faces))
        # one task a chunk of faces of the same options (faces in a milder space apart)
        groups: dict[GridOptions, list] = {}
        for item in items:
            groups.setdefault(options_of(item[0]), []).append(item)
        tasks = [_Task(items=tuple(c), shape=None, background=background, options=o, **source)
                 for o, group in groups.items() for c in _chunks(group, executor, jobs)]  # fmt: skip
        results = _run(tasks, faces, executor, jobs, progress, plans)
        made_before.update({n: (marks[n], results[n]) for n in marks if n in results})
        results.update(reused)

        # decomposed faces: cut with their edges' counts and points fixed (here, serially)
        made: dict[int, list[FaceGrid] | FaceError] = {}
        for d in topo.decomposed:
            if d.face not in planned:
                continue  # skipped above
            spans = attempt(d.face, names[d.face], lambda: _piece_spans(d, planned[d.face], arcs, names[d.face]))
            if isinstance(spans, FaceError):
                made[d.face] = spans
                continue
            shared = {rid: _shared(points[g][a : b + 1], arcs[g][a : b + 1] - arcs[g][a], forward)
                      for rid, (g, forward, a, b) in spans.items()}  # fmt: skip
            for rid, g in d.poles.items():  # a collapsed edge: its one point, as many times as its blocks ask
                k = planned[d.face][rid]
                shared[rid] = (np.repeat(points[g][:1], k + 1, axis=0), np.linspace(0.0, 1.0, k + 1))
            fixed = ShellFace(float(spacing), planned[d.face], shared,
                              {rid: (g, forward, a if forward else b) for rid, (g, forward, a, b) in spans.items()})
            out = attempt(d.face, names[d.face],
                          lambda: list(grid_decomposed(d.records, names[d.face], options_of(d.face), None, d.method,
                                                       shell=fixed)))
            if isinstance(out, FaceError) and decompose.get(d.face):
                # a face cut because its one block failed: both reasons
                why = f"{decompose[d.face]}; as blocks: {_unlabel(names[d.face], str(out))}"
                out = FaceError(why, face=d.face, name=names[d.face], folded=out.folded, in_space=out.in_space)
            made[d.face] = out
        for n, out in made.items():
            results[n] = out

        grids, all_sides, indices = [], [], []
        shift = 0.0
        edge_faces: list[list[int]] = [[] for _ in topo.edges]
        by_face = {topo.faces[b]: b for b in todo}
        by_face.update({d.face: None for d in topo.decomposed if d.face in made})
        # faces that could not be gridded: the error, whether as one block (and as one
        # block with a spike, see ``ShellTopology.spiked``), and the counts their edges got
        failed: dict[int, tuple[FaceError, bool, bool, dict[int, int]]] = {}
        for n in sorted(by_face):
            if n not in results:
                continue  # its sides could not be made: skipped above
            out = results[n]
            if isinstance(out, FaceError):
                skipped.append(out)
                b = by_face[n]
                if b is None:
                    d = next(d for d in topo.decomposed if d.face == n)
                    on = {g for g, _ in d.edges.values()}
                else:
                    on = {r.edge for side in topo.blocks[b].layouts[plan.choice[b]].sides for r in side}
                failed[n] = (out, b is not None, b is not None and n in topo.spiked,
                             {g: max(counts_of[g]) for g in on if max(counts_of[g]) > 0})
                continue
            b = by_face[n]
            if b is None:
                # once per occurrence of the edge in the face's loops, the first block on it
                d = next(d for d in topo.decomposed if d.face == n)
                first: dict[int, int] = {}
                for k, fg in enumerate(out):
                    for runs in fg.sides.values():
                        for r in runs:
                            first.setdefault(r.edge, len(grids) + k)
                pieced = {d.edges[rid][0] for rid in d.pieces}
                for rid, (g, _) in d.edges.items():
                    if rid not in d.pieces:
                        edge_faces[g].append(first[g])
                for g in sorted(pieced):
                    edge_faces[g].append(first[g])  # its pieces, once: they make one occurrence of it
                blocks = out
            else:
                for side in topo.blocks[b].layouts[plan.choice[b]].sides:
                    # once per loop edge: a seam's face twice, a cap's split edge four times
                    previous = None
                    for r in side:
                        if r.edge != previous:
                            edge_faces[r.edge].append(len(grids))
                        previous = r.edge
                blocks = [out]
            for fg in blocks:
                grids.append(fg.grid)
                all_sides.append(fg.sides)
                indices.append(n)
                shift = max(shift, fg.shift)
        reasons = sorted((e.face, str(e)) for e in skipped)
        notes = [(n, _milder_note(names[n], spaces[n].space, opts.space, _unlabel(names[n], milder_why[n])))
                 for n in sorted(set(indices)) if n in spaces]  # fmt: skip
        notes = with_grid_notes(notes, grids, indices, opts)
        shell = ShellGrid(grids, all_sides, points, [tuple(f) for f in edge_faces], shift, indices, reasons, sewing,
                          notes)  # fmt: skip
        return shell, failed

    # a face whose grid folds with the counts its edges got (one interval across a
    # strip) gets twice those counts, and a face whose one block still fails (or
    # fails otherwise: its background folds) is cut into blocks; the counts are then
    # solved again (new counts may fold a face that did not before: the round that
    # skips fewest faces is kept, the one of fewest points of them)
    decompose: dict[int, str | None] = {}
    finer: dict[int, dict[int, int]] = {}  # per face refined, its edges' counts asked
    doubled: dict[int, int] = {}
    # per face skipped in a round: how it was tried then (its counts' doublings, cut
    # into blocks or not, its space) -> the reason, so that the reason kept says the
    # other tries
    tries: dict[int, dict[tuple[int, bool, str], str]] = {}
    best, best_tries = None, {}
    spaced: set[int] = set()  # faces a try of which failed in a way the space may decide
    began: dict[int, int] = {}  # per face refined, the round its refinement began in
    round_no = itertools.count()

    def rounds(budget: int) -> None:
        nonlocal best, best_tries
        for _ in range(budget):
            now = next(round_no)
            least: dict[int, int] = {}
            for counts in finer.values():
                for g, c in counts.items():
                    least[g] = max(least.get(g, 1), c)
            shell, failed = shell_round(decompose, least)
            level = {n: (doubled.get(n, 0) if finer.get(n) else 0, n in decompose, options_of(n).space)
                     for n, _ in shell.skipped}  # fmt: skip
            for n, reason in shell.skipped:
                tries.setdefault(n, {}).setdefault(level[n], reason)
            if best is None or (len(shell.skipped), shell.points) < (len(best.skipped), best.points):
                best, best_tries = shell, level
            spaced.update(n for n, (error, _, _, _) in failed.items() if error.in_space)
            # a face whose grid folded may get finer counts, up to _DOUBLINGS times
            refine = {n for n, (error, _, _, _) in failed.items() if error.folded and doubled.get(n, 0) < _DOUBLINGS}
            # faces whose finer counts did not help them: their neighbours keep their
            # counts, and so do the faces refined since, which those finer counts may
            # have folded (through the strips between, they raise the counts all around)
            given_up = [n for n, (_, _, spike, _) in failed.items() if finer.get(n) and not spike and n not in refine]
            undone = {m for m, c in finer.items() if c and any(m == n or began[m] > began[n] for n in given_up)}
            for m in undone:
                finer[m] = {}
            again = bool(undone)
            for n, (error, alone, spike, counts) in failed.items():
                if spike and n not in decompose:
                    decompose[n] = str(error)  # its blocks before finer counts, which keep its fold at the tip
                    again = True
                    continue
                if n in undone and n not in given_up:
                    continue  # folded with counts now undone: tried again without them
                if n in refine:
                    doubled[n] = doubled.get(n, 0) + 1
                    if not finer.get(n):
                        began[n] = now
                    finer[n] = {g: 2 * c for g, c in counts.items()}
                    again = True
                    continue
                if alone and n not in decompose:
                    decompose[n] = str(error)
                    again = True
            if not again:
                break

    rounds(_SHELL_ROUNDS)
    # faces still skipped: every way again in the next milder space, with its own rounds
    while best.skipped:
        moved = {n: _milder(options_of(n)) for n, _ in best.skipped if n in spaced}
        moved = {n: o for n, o in moved.items() if o is not None}
        if not moved:
            break
        for n, o in moved.items():
            if n not in milder_why:  # what the asked space gave it, every try
                reason = dict(best.skipped)[n]
                asked = {key: why for key, why in tries[n].items() if key[2] == opts.space}
                milder_why[n] = _with_tries(names[n], reason, best_tries[n], asked, opts.space)
            spaces[n] = o
            decompose.pop(n, None)  # one block first again; its doublings stay spent
        rounds(_MILDER_ROUNDS)
    shell = replace(best, skipped=[(n, _with_tries(names[n], reason, best_tries[n], tries[n], opts.space))
                                   for n, reason in best.skipped])
    if shell.skipped and not skip:
        n, reason = shell.skipped[0]
        raise FaceError(reason, face=n, name=names[n])
    return shell


_FINER_HINT = "; a finer grid or background may help"


def _with_tries(name: str, reason: str, tried: tuple[int, bool, str],
                tries: Mapping[tuple[int, bool, str], str], asked: str) -> str:
    """A shell face's skip reason, with what the face gave when it was tried otherwise in
    other rounds (``tried`` and the keys of ``tries``, in the order tried: its edges'
    counts doubled that many times, whether it was cut into blocks, and the
    parameter space, ``asked`` or a milder one): ``"...; with twice its edges'
    counts: ...; as blocks: ...; in the centripetal space, as blocks: ..."``. A reason
    is said once, however many tries gave it; the spaces tried are listed last. Once
    finer counts were tried, the hint that a finer grid may help is left out."""
    def times(level: int) -> str:
        return {0: "", 1: "twice its edges' counts"}.get(level, f"{2 ** level} times its edges' counts")

    def where(space: str) -> str:
        return "" if space == asked else f"in the {space} space, "

    seen = {_unlabel(name, reason)}
    seen.update(_unlabel(name, reason).split("; as blocks: ", 1))  # the one block's and the blocks' it says
    head = _unlabel(name, reason) if not tried[0] else f"with {times(tried[0])}: {_unlabel(name, reason)}"
    parts = [_label(name, where(tried[2]) + head)]
    for key, why in tries.items():
        level, cut, space = key
        why = _unlabel(name, why)
        blocks = cut and "; as blocks: " in why
        said = why.split("; as blocks: ", 1)[1] if blocks else why  # what this try adds
        if key == tried or why in seen or said in seen:
            continue
        seen.update((why, said))
        what = times(level)
        if blocks:
            parts.append(f"{where(space)}as blocks{f' ({what})' if what else ''}: {said}")
        else:
            parts.append(f"{where(space)}with {what or 'the counts of the spacing'}: {why}")
    spaces = list(dict.fromkeys(space for _, _, space in tries))
    if len(spaces) > 1:
        parts.append(f"tried in the {', '.join(spaces[:-1])} and {spaces[-1]} spaces")
    text = "; ".join(parts)
    return text.replace(_FINER_HINT, "") if any(level for level, _, _ in tries) else text


def _fingerprint(layout: int, sides: BlockSides) -> bytes:
    """A digest of what a shell block is made from (besides its face and the options,
    the same in every round): its layout and its sides' points, positions and runs."""
    import hashlib

    h = hashlib.blake2b(repr((layout, sides.runs)).encode())
    for a in (*sides.lines, *sides.positions):
        h.update(np.ascontiguousarray(a, dtype=np.float64).tobytes())
    return h.digest()


def _joined(runs: list[tuple[float, float, np.ndarray]], name: str) -> np.ndarray:
    """The fractions along an edge of its pieces' points, pieces in order (their
    ranges meeting end to start), each joint once."""
    out = [runs[0][2]]
    for (_, fb, _), (fa, _, t) in zip(runs, runs[1:]):
        if abs(fa - fb) > 1e-6:
            raise FaceError(f"{name}: the pieces its new seam cuts an edge into leave a gap between fractions "
                            f"{fb:.6g} and {fa:.6g} of it")
        out.append(t[1:])
    return np.concatenate(out)


def _piece_spans(d: Any, counts: Mapping[int, int], arcs: Sequence[np.ndarray],
                 name: str) -> dict[int, tuple[int, bool, int, int]]:
    """Per record edge of a decomposed face on a shell edge: (edge, forward, first,
    last), the range of the edge's shared points it runs over (all of them, or, for a
    piece of the edge, those between the nodes where its range begins and ends)."""
    out = {}
    for rid, (g, forward) in d.edges.items():
        if rid not in d.pieces:
            out[rid] = (g, forward, 0, len(arcs[g]) - 1)
            continue
        frac = arcs[g] / arcs[g][-1]
        a, b = (int(np.argmin(np.abs(frac - f))) for f in d.pieces[rid])
        if max(abs(frac[a] - d.pieces[rid][0]), abs(frac[b] - d.pieces[rid][1])) > 1e-6 or b - a != counts[rid]:
            raise FaceError(f"{name}: its new seam meets edge {g} between the points the shell put on it (a face "
                            "before it placed them)")
        out[rid] = (g, forward, a, b)
    return out


def _shared(points: np.ndarray, arcs: np.ndarray, forward: bool) -> tuple[np.ndarray, np.ndarray]:
    """An edge's shared points and their fractions of its length, in a loop's direction."""
    t = arcs / arcs[-1] if arcs[-1] > 0 else np.linspace(0.0, 1.0, len(arcs))
    return (points, t) if forward else (points[::-1], 1.0 - t[::-1])


def _block_sides(layout, counts, points, arcs, name: str, spacing: float) -> BlockSides:
    """The four layout sides' shared points; collapsed sides take the opposite side's
    count (or, both collapsed, the width between the open sides) and the corner point."""
    made = [side_line(layout.sides[s], counts, points, arcs, name) for s in range(4)]
    lines = [m[0] if m else None for m in made]
    positions = [m[1] if m else None for m in made]
    runs = [m[2] if m else None for m in made]
    for s in range(4):
        if lines[s] is not None:
            continue
        if lines[(s + 2) % 4] is not None:
            n = len(lines[(s + 2) % 4])
        else:
            a, b = lines[(s + 1) % 4], lines[(s + 3) % 4]
            width = float(np.linalg.norm(a[len(a) // 2] - b[len(b) // 2]))
            n = max(3, math.ceil(width / spacing) + 1)
        corner = lines[(s - 1) % 4][-1]
        lines[s] = np.repeat(corner[None], n, axis=0)
        positions[s] = np.linspace(0.0, 1.0, n)
        runs[s] = [SideRun(-1, True, 0, n - 1, 0, 0)]
    return BlockSides(tuple(lines), tuple(positions), tuple(runs))


# -- whole files ------------------------------------------------------------------------


def mesh_cad(
    path: str | os.PathLike,
    shape: tuple[int, int] = (41, 41),
    faces: int | Iterable[int] | None = None,
    *,
    background: tuple[int, int] | None = None,
    spacing: float | None = None,
    cluster: Mapping[int, float] | None = None,
    options: GridOptions | None = None,
    progress: Progress | None = None,
    executor: Executor | None = None,
    jobs: int | None = None,
    sew: bool | float = True,
    solids: Literal["together", "each", "skin"] = "together",
    strict: bool = False,
    **generate_options: Any,
) -> MeshResult:
    """Grid the faces of a STEP, IGES or BREP file.

    Parameters
    ----------
    path : str or path-like
        The CAD file (see :func:`~nurbsgrid.occ.read.read_cad`).
    shape : (nl, nm) int
        Points of each CFD grid along i and j.
    faces : int, iterable of int, or None
        Face indices to grid (0-based, the order of :func:`read_cad`); None for all.
    background : (ni, nj) int, optional
        Samples of each face's background grid (default 101 x 101; with ``spacing``,
        about twice the block's points).
    spacing : float, optional
        Conformal, watertight blocks instead of a fixed ``shape``: each edge gets
        ``ceil(length / spacing)`` intervals (model units), shared by the faces it
        bounds, and opposite sides of each block equal counts (see
        :func:`grid_shell`); ``shape`` is then not used.
    cluster : mapping of int to float, optional
        With ``spacing``: edge index -> first spacing, clustering the edges that meet
        that edge toward it (tanh).
    options : GridOptions, optional
        The grid options as one value; keyword options override its fields.
    progress : callable, optional
        ``progress(done, total)``, called as faces are done.
    executor : concurrent.futures.Executor, optional
        Spread the faces over it (e.g. a ``ProcessPoolExecutor``, or a Dask
        ``Client.get_executor()``); its workers read the file themselves. The result
        is the same, bitwise, as a serial run.
    jobs : int, optional
        Without ``executor``: spread the faces over this many worker processes,
        forked from this one (which reads the file once).
    sew : bool or float
        With ``spacing``: sew the faces first (see :func:`grid_shell`).
    strict : bool
        Refuse a file in which some entities fail to load (see :func:`read_cad`);
        by default its other faces are gridded and ``result.lost`` names them.
    solids : {"together", "each", "skin"}
        With ``spacing``: one shell of all faces (solids that touch then share the
        points of their common walls, which a merged mesh makes non-manifold), one
        shell per solid (each closed solid watertight on its own; see
        :meth:`MeshResult.by_solid`), or one shell of the solids' outer skin (their
        union's boundary, without the walls they share: see
        :func:`nurbsgrid.occ.sew.outer_skin`; ``indices`` then gives the file face each
        skin face is, or is a part of).
    **generate_options
        Keyword options of :func:`nurbsgrid.generate` (``space``, ``edge_measure``,
        ``distribution``, ``interpolation``, ``derivatives``, ``derivative_scale``,
        ``exact``, ``smoothing``, ``folds``, ``max_points``).

    Returns
    -------
    MeshResult

    Raises
    ------
    CADError
        The file cannot be read.
    InputError, OptionError
        A bad shape, background or option, a face index out of range, or a request
        over ``max_points``; checked before any face is gridded.

    Notes
    -----
    With ``shape``, a face one block cannot grid well is decomposed into 4-sided
    blocks (see :func:`grid_shaped`): holes, caps, concave or many-cornered outlines,
    backgrounds that fold; its blocks are named ``f"{name}.{b}"``, ``indices`` repeats
    the face's index for each and :meth:`MeshResult.blocks_of` gives them. With
    ``spacing``, faces are not decomposed yet (a face with holes is skipped).

    A face that cannot be gridded (too few sides, a parameter space that folds, a
    grid point off the surface, a grid that folds, an OpenCASCADE failure on that
    face; holes with ``spacing``) does not stop the others: it is listed in
    ``skipped`` with the reason, in both modes and in worker processes alike.
    """
    opts = grid_options(options, generate_options)
    jobs = _check_parallel(executor, jobs)
    if spacing is not None:
        if not isinstance(spacing, (int, float)) or isinstance(spacing, bool) or not spacing > 0:
            raise InputError(f"spacing must be a positive length; got {spacing!r}")
        if opts.distribution is not None:
            raise InputError("spacing= sets the distributions; do not pass distribution= with it")
        if background is not None:
            background = _validate.grid_shape("background", background)
        if solids not in ("together", "each", "skin"):
            raise OptionError(f"solids={solids!r} is not one of 'together', 'each', 'skin'")
        if solids == "each" and cluster is not None:
            raise InputError("cluster= names edges of one shell; it cannot be used with solids='each'")
        if solids == "skin" and faces is not None:
            raise InputError("solids='skin' fuses whole solids; it cannot be used with faces=")
        model = _read_model(os.fspath(path), strict)
        selected = _select(faces, len(model), path)
        if solids == "skin":
            from .occ.sew import outer_skin

            try:
                skin, origin = outer_skin(model.occ_shape, model.occ_faces)
            except CADError as exc:
                raise CADError(f"{os.fspath(path)}: {exc}") from None
            names = [model.names[k] if origin.count(k) == 1 else f"{model.names[k]}.{origin[:n].count(k)}"
                     for n, k in enumerate(origin)]  # fmt: skip
            shell = grid_shell(
                skin, names, spacing=float(spacing), cluster=cluster, background=background, skip=True,
                options=opts, progress=progress, executor=executor, jobs=jobs, sew=sew,
            )  # fmt: skip
            return MeshResult(
                grids=shell.grids,
                skipped=sorted((origin[n], r) for n, r in shell.skipped),
                unit=model.unit,
                indices=[origin[n] for n in shell.indices],
                shell=shell,
                shells=[shell],
                unread=model.unread,
                lost=model.lost,
                notes=sorted((origin[n], r) for n, r in shell.notes),
            )
        from .occ.shell import solid_groups

        solid = dict(zip(selected, solid_groups(model.occ_shape, [model.occ_faces[k] for k in selected])))
        if solids == "each":
            groups = [[k for k in selected if solid[k] == g] for g in sorted(set(solid.values()))]
        else:
            groups = [selected]
        shells, grids, skipped, indices, solid_of, notes = [], [], [], [], [], []
        for s, group in enumerate(groups):
            shell = grid_shell(
                [model.occ_faces[k] for k in group], [model.names[k] for k in group],
                spacing=float(spacing), cluster=cluster, background=background, skip=True,
                options=opts, progress=progress, executor=executor, jobs=jobs,
                path=path, indices=group, sew=sew, solid_of=[solid[k] for k in group],
            )  # fmt: skip
            shells.append(shell)
            grids += shell.grids
            skipped += [(group[n], r) for n, r in shell.skipped]
            notes += [(group[n], r) for n, r in shell.notes]
            indices += [group[n] for n in shell.indices]
            solid_of += [s] * len(shell.grids)
        return MeshResult(
            grids=grids,
            skipped=sorted(skipped),
            unit=model.unit,
            indices=indices,
            shell=shells[0] if solids == "together" else None,
            shells=shells,
            solids=solid_of if solids == "each" else None,
            unread=model.unread,
            lost=model.lost,
            notes=sorted(notes),
        )
    if cluster is not None:
        raise InputError("cluster= needs spacing=")
    shape = _validate.grid_shape("shape", shape)
    background = _validate.grid_shape("background", background or BACKGROUND)
    check_size(shape[0] * shape[1], background[0] * background[1], opts.max_points,
               what=f"a {shape[0]}x{shape[1]} grid on a {background[0]}x{background[1]} background")  # fmt: skip
    model = _read_model(os.fspath(path), strict)
    selected = _select(faces, len(model), path)
    grids, skipped, indices, notes = grid_faces(
        [model.occ_faces[k] for k in selected], [model.names[k] for k in selected], shape, opts,
        background=background, progress=progress, executor=executor, jobs=jobs,
        path=path, indices=selected,
    )  # fmt: skip
    notes = with_grid_notes(notes, grids, indices, opts)
    return MeshResult(
        grids=grids,
        skipped=[(selected[e.face], str(e)) for e in skipped],
        unit=model.unit,
        indices=[selected[n] for n in indices],
        unread=model.unread,
        lost=model.lost,
        notes=[(selected[n], note) for n, note in notes],
    )


def mesh_many(
    paths: Sequence[str | os.PathLike],
    shape: tuple[int, int] = (41, 41),
    *,
    background: tuple[int, int] | None = None,
    options: GridOptions | None = None,
    progress: Progress | None = None,
    executor: Executor | None = None,
    jobs: int | None = None,
    **generate_options: Any,
) -> list[MeshResult]:
    """Grid every face of several CAD files as one job, spread over one executor.

    The faces of all files form one list of tasks (so that two workers stay busy
    across files of very different sizes) and one progress count.

    Parameters
    ----------
    paths : sequence of str or path-like
    shape, background, options, progress, executor, jobs, **generate_options
        As for :func:`mesh_cad` (``progress`` counts the faces of all files).

    Returns
    -------
    list of MeshResult
        One per file, in the order of ``paths``; each the same as
        ``mesh_cad(path, shape, ...)`` gives.

    Raises
    ------
    CADError
        A file cannot be read (checked before any face is gridded).
    """
    opts = grid_options(options, generate_options)
    jobs = _check_parallel(executor, jobs)
    shape = _validate.grid_shape("shape", shape)
    background = _validate.grid_shape("background", background or BACKGROUND)
    models = [_read_model(os.fspath(p)) for p in paths]
    total = sum(len(m) for m in models)
    check_size(shape[0] * shape[1] * total, background[0] * background[1] * total, opts.max_points,
               what=f"{total} faces of {shape[0]}x{shape[1]}")  # fmt: skip
    items, faces, offsets = [], [], []
    for p, model in zip(paths, models):
        offsets.append(len(faces))
        for k in range(len(model)):
            items.append((os.fspath(p), (len(faces), k, model.names[k], -1, None)))
            faces.append(model.occ_faces[k])
    tasks = []
    for chunk in _chunks(items, executor, jobs):
        # one file per task: a worker reads it once
        by_file: dict[str, list] = {}
        for p, item in chunk:
            by_file.setdefault(p, []).append(item)
        for p, its in by_file.items():
            tasks.append(_Task(p, None, tuple(its), shape, background, opts))
    results = _run(tasks, faces, executor, jobs, progress)
    out = []
    for model, start in zip(models, offsets):
        grids, skipped, indices, notes = _gathered(results, range(start, start + len(model)))
        out.append(MeshResult(grids=grids, skipped=[(k, str(e)) for k, e in skipped], unit=model.unit,
                              indices=indices, unread=model.unread, lost=model.lost,
                              notes=with_grid_notes(notes, grids, indices, opts)))  # fmt: skip
    return out


def _select(faces: int | Iterable[int] | None, count: int, path: Any) -> list[int]:
    if faces is None:
        return list(range(count))
    if isinstance(faces, int) and not isinstance(faces, bool):
        faces = [faces]
    try:
        selected = list(faces)  # type: ignore[arg-type]
    except TypeError:
        raise InputError(f"faces must be None, a face index or a list of them; got {faces!r}") from None
    plural = "face" if count == 1 else "faces"
    seen = set()
    for k in selected:
        if isinstance(k, bool) or not isinstance(k, int) and not hasattr(k, "__index__"):
            raise InputError(f"face index {k!r} is not an integer")
        if not 0 <= int(k) < count:
            raise InputError(
                f"{path}: face index {k} out of range: the file has {count} {plural}"
                + (f" (0 to {count - 1})" if count else "")
            )
        if int(k) in seen:
            raise InputError(f"face index {k} is listed twice")
        seen.add(int(k))
    return [int(k) for k in selected]
