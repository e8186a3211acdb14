"""The OpenCASCADE side of conformal shells: shared edges, their curves and points.

:func:`shell_topology` turns a set of faces into the plain records of
:mod:`nurbsgrid.conformal` (edges with lengths and end vertices, blocks with the
layouts their loops can take), keeping the OCP handles and the loops beside them;
:func:`edge_points` places each edge's shared points once, on its true 3-D curve,
when the counts are known. :func:`nurbsgrid.mesh.grid_shell` drives the job.

1. **Topology.** Each face's outer loop is split into the four sides of a grid as
   :func:`~nurbsgrid.occ.sample.sample_face` does (corners, poles, seams); a cap
   bounded by one closed edge (a cylinder's end, a wing tip) has that edge split into
   four pieces of equal arc length, its four sides. Edges are identified across faces
   with ``IsSame`` (an indexed map of the faces' edges); an edge split for one face
   is split the same way for all (its *segments*).
2. **Points.** Each segment's points are placed by 3-D arc length along the edge
   curve (a B-spline conversion of it, evaluated vectorized), uniform or clustered by a
   :class:`~nurbsgrid.distribution.Tanh` toward chosen vertices; the ends are the
   edge's vertices (``BRep_Tool.Pnt``), shared exactly by the edges meeting there;
   a degenerate edge is its vertex repeated.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Hashable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
from OCP.BRep import BRep_Tool
from OCP.BRepAdaptor import BRepAdaptor_Curve
from OCP.gp import gp_TrsfForm
from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE, TopAbs_FORWARD, TopAbs_REVERSED, TopAbs_SOLID, TopAbs_VERTEX
from OCP.TopExp import TopExp
from OCP.TopoDS import TopoDS, TopoDS_Face, TopoDS_Shape
from OCP.TopTools import TopTools_IndexedMapOfShape

from ..conformal import CLOSED_MIN, Block, Counts, Edge, Layout, Run
from ..distribution import Tanh, Uniform
from ..errors import FaceError, GridError, InputError
from .sample import sample_layout
from .surface import as_topods_face, curve_evaluator
from .. import decompose as dc
from .loops import face_records, plan_decomposition, wire_counts
from .topology import FaceLoop, GridLayout, alternative_layouts, face_loop, grid_layout, split_loop

__all__ = [
    "DecomposedFace", "ShellTopology", "shell_topology", "duplicate_faces", "block_loop", "block_layouts",
    "edge_points", "faces_of", "shape_solids", "solid_groups",
]

# Dense parameters per edge for its 3-D arc-length table.
_TABLE = 1025
# An edge shorter than this fraction of the longest is a sliver: it may get no interval.
_TINY = 1e-6
# Fewest intervals across the sides of a block whose two opposite sides have no length.
_ACROSS_MIN = 2


@dataclass
class _Curve:
    """An edge's OCP handle and its 3-D curve as an arc-length table."""

    edge: Any  # TopoDS_Edge, FORWARD
    first: np.ndarray  # (3,) start vertex
    last: np.ndarray  # (3,) end vertex
    params: np.ndarray | None = None  # arc-length table: curve parameters
    arcs: np.ndarray | None = None  # cumulative 3-D arc length at params
    curve: Callable[[np.ndarray], np.ndarray] | None = None  # (n,) params -> (n, 3)


@dataclass(frozen=True, eq=False)
class DecomposedFace:
    """A face of the shell that is cut into 4-sided blocks once its edges are counted
    (holes, more than four real corners, or a loop no one block can take).

    Attributes
    ----------
    face : int
        Its position in the input.
    records : FaceRecords
        Its loops (:func:`nurbsgrid.occ.loops.face_records`).
    edges : dict of int to (int, bool)
        Per record edge id, the shell edge and whether the loop runs along it (none for
        the lines a decomposition adds inside the face, such as a new seam).
    method : str
        The decomposition's method (:attr:`nurbsgrid.decompose.CountSystem.method`),
        kept when it is made again with the counts fixed.
    chains : dict of int to tuple of int
        Per record edge id, the counts (indices after the shell's edges, into
        ``ShellTopology.inner``) whose sum is its count.
    blocks : tuple of int
        Its count conditions among ``ShellTopology.blocks`` (no grids of their own):
        its blocks' opposite sides equal (:func:`nurbsgrid.decompose.count_system`),
        each record edge's chains summing to its shell edge's count, a new seam's two
        sides equal, and a cap edge's two halves equal.
    pieces : dict of int to (float, float)
        Record edges that are pieces of one shell edge (a new seam splits a rim
        inside an edge): where each lies along it, as fractions of its arc length in
        its direction (``fa < fb``). Their counts together make the edge's.
    poles : dict of int to int
        Record edges that are collapsed shell edges (a pole), each with its shell
        edge: its points are the edge's one point, its count is its blocks' (the
        shell edge has no intervals to tie it to).
    """

    face: int
    records: Any
    edges: dict[int, tuple[int, bool]]
    method: str
    chains: dict[int, tuple[int, ...]]
    blocks: tuple[int, ...]
    pieces: dict[int, tuple[float, float]] = field(default_factory=dict)
    poles: dict[int, int] = field(default_factory=dict)


@dataclass(frozen=True, eq=False)
class ShellTopology:
    """The faces of a shell as records, with what OpenCASCADE gave for them.

    Attributes
    ----------
    edges : list of conformal.Edge
        The shell's edges (``TopExp.MapShapes`` order over the faces).
    blocks : list of conformal.Block
        One per face kept as one block, its layouts best first; then the lattice
        constraints of the decomposed faces.
    faces : list of int
        The face (position in the input) of each block.
    loops : list of FaceLoop or None
        The loop of each block (caps split in four); None for a decomposed face's
        constraints.
    layouts : list of list of GridLayout or None
        Per block, the GridLayout of each of its layouts.
    vertices : (nv, 3) float
        The shell's vertices.
    skipped : list of (int, str)
        Faces whose loop or layout could not be made, with the reason.
    curves : list
        Per edge, its OCP handle and arc-length table (internal).
    decomposed : list of DecomposedFace
        The faces cut into blocks once the counts are known.
    inner : list of conformal.Edge
        The counts inside the decomposed faces (``Edge.inner``): counted after
        ``edges``, with them (:func:`nurbsgrid.conformal.assign_counts` on
        ``edges + inner``).
    spiked : frozenset of int
        Faces of more than four edges kept as one block whose blocks would cut a
        spike off (a tip of a few degrees beside a near-reversal): where that block
        fails, finer counts do not help it (its side turns back at the tip), its
        blocks may.
    """

    edges: list[Edge]
    blocks: list[Block]
    faces: list[int]
    loops: list[FaceLoop]
    layouts: list[list[GridLayout]]
    vertices: np.ndarray
    skipped: list[tuple[int, str]]
    curves: list[_Curve]
    decomposed: list[DecomposedFace] = field(default_factory=list)
    inner: list[Edge] = field(default_factory=list)
    spiked: frozenset[int] = frozenset()


def shell_topology(
    faces: Sequence[Any], names: Sequence[str], *, spacing: float, skip: bool = True,
    decompose: Mapping[int, str | None] | None = None,
    repeats: Mapping[int, int] | None = None,
    memo: dict | None = None,
) -> ShellTopology:
    """The edges and blocks of a set of faces, shared edges found with ``IsSame``.

    Parameters
    ----------
    faces : sequence of cadquery.Face or TopoDS_Face, or a shape
        The faces, or a cadquery Shape / OCP TopoDS_Shape whose faces are taken
        (``TopExp.MapShapes`` order).
    names : sequence of str
        A block name per face.
    spacing : float
        The target spacing (for the counts across sides without length).
    skip : bool
        Leave out faces that can be gridded neither as one block (their loop or
        layout cannot be made) nor as blocks (in ``skipped``) instead of raising.
    decompose : mapping of int to str or None, optional
        Faces to cut into blocks even where one block could take them (faces whose
        one block's opposite sides cannot get equal counts with their neighbours, or
        whose one block folded), each with its one block's reason (None: none): a
        face whose blocks cannot be made either is skipped with both.
    repeats : mapping of int to int, optional
        Faces that repeat another, to skip (default :func:`duplicate_faces` of these
        faces; a caller that sews finds them before sewing, so that the neighbours
        are sewn to the copy kept).
    memo : dict, optional
        Filled with what depends on the faces alone (edges, loops, layouts, records),
        and taken from it in later calls on the same faces, names and spacing (the
        rounds of a shell that decomposes more faces).

    Returns
    -------
    ShellTopology

    Raises
    ------
    FaceError
        A face can be neither one block nor blocks (without ``skip``): both reasons.
    """
    decompose = {} if decompose is None else decompose
    memo = {} if memo is None else memo

    def remember(key: Hashable, work: Callable[[], Any]) -> Any:
        if key not in memo:
            try:
                memo[key] = (work(), None)
            except GridError as exc:
                memo[key] = (None, exc)
        value, error = memo[key]
        if error is not None:
            raise error
        return value

    topo = [as_topods_face(f) for f in faces_of(faces)]
    emap = TopTools_IndexedMapOfShape()
    vmap = TopTools_IndexedMapOfShape()
    for f in topo:
        TopExp.MapShapes_s(f, TopAbs_EDGE, emap)
        TopExp.MapShapes_s(f, TopAbs_VERTEX, vmap)
    vertices = np.array([_pnt(vmap.FindKey(k)) for k in range(1, vmap.Extent() + 1)]).reshape(-1, 3)
    def make_edges() -> tuple[list[_Curve], list[Edge]]:
        made = [_make_edge(emap.FindKey(k), lambda v: vmap.FindIndex(v) - 1) for k in range(1, emap.Extent() + 1)]
        return [c for c, _ in made], [e for _, e in made]

    def records_of(n: int) -> Any:
        return remember(("records", n), lambda: face_records(topo[n], name=names[n]))

    curves, edges = (list(x) for x in remember("edges", make_edges))
    size = max((e.length for e in edges), default=0.0)
    edges = [
        e if e.degenerate else _replace(e, tiny=e.length <= max(_TINY * size, 10.0 * BRep_Tool.Tolerance_s(c.edge)))
        for e, c in zip(edges, curves)
    ]

    # loops; caps (decomposed) split in two
    loops, own, kept, skipped = [], [], [], []
    split: dict[int, int] = {}
    later: list[tuple[int, str | None]] = []  # faces to decompose, with the one block's reason
    spiked: set[int] = set()
    twins = duplicate_faces(topo) if repeats is None else dict(repeats)
    for n, (f, name) in enumerate(zip(topo, names, strict=True)):
        if n in twins:
            why = (f"{name}: the same surface as {names[twins[n]]} (face {twins[n]}), on the same vertices: the "
                   "file holds it twice; it is gridded once")  # fmt: skip
            if not skip:
                raise FaceError(why, face=n, name=name)
            skipped.append((n, why))
            continue
        wires, outer = wire_counts(f)
        if wires > 1 or n in decompose:
            later.append((n, decompose.get(n)))
            continue
        method = remember(("method", n), lambda: _own_method(lambda: records_of(n), spacing)) if outer > 4 else None
        if method is not None and not method.startswith("spike"):
            later.append((n, None))  # more than four real corners, and blocks that fit them
            continue
        if method is not None:
            spiked.add(n)
        try:
            loop, cap = remember(("loop", n), lambda: block_loop(f, name))
        except GridError as exc:
            later.append((n, str(exc)))  # as blocks, then (with neither) skipped or raised with both reasons
            continue
        mine: set[int] = set()
        if cap is not None:
            # a cap is a butterfly: its edge in two halves of equal counts (an even total)
            split[emap.FindIndex(cap) - 1] = 2
            later.append((n, None))
            continue
        kept.append(n)
        loops.append(loop)
        own.append(mine)
    edges = [_replace(e, segments=split.get(g, 1)) for g, e in enumerate(edges)]

    # layouts
    blocks, faces_kept, loops_kept, layouts = [], [], [], []
    for n, loop, mine in zip(kept, loops, own):
        try:
            grid_layouts = remember(("layouts", n), lambda: block_layouts(loop))
            runs = _face_runs(loop, emap, edges, mine)
            records = tuple(_layout_record(loop, gl, runs, edges, spacing) for gl in grid_layouts)
        except GridError as exc:
            later.append((n, str(exc)))  # as blocks, as above
            continue
        blocks.append(Block(loop.name, records))
        faces_kept.append(n)
        loops_kept.append(loop)
        layouts.append(grid_layouts)

    # faces cut into blocks: the conditions of their blocks join the counts
    decomposed, inner = [], []
    for n, why in sorted(later):
        try:
            d = _decomposed_face(n, records_of(n), names[n], emap, curves, edges, len(blocks), spacing, inner)
        except GridError as exc:
            reason = str(exc) if why is None else f"{why}; as blocks: {_unlabel(names[n], str(exc))}"
            if not skip:
                raise FaceError(reason, face=n, name=names[n]) from None
            skipped.append((n, reason))
            continue
        for b, (plus, minus) in enumerate(d[1]):
            blocks.append(Block(f"{names[n]} (condition {b})", (Layout((plus, (), minus, ())),)))
            faces_kept.append(n)
            loops_kept.append(None)
            layouts.append(None)
        decomposed.append(d[0])
        inner.extend(d[2])
    return ShellTopology(edges, blocks, faces_kept, loops_kept, layouts, vertices, sorted(skipped), curves,
                         decomposed, inner, frozenset(spiked.intersection(faces_kept)))


def duplicate_faces(faces: Sequence[Any], groups: Sequence[int] | None = None) -> dict[int, int]:
    """Faces that repeat an earlier one, each mapped to the first of its kind.

    A file may hold one surface twice (two copies of a wing's root fairing, sewn or
    not); in a shell their blocks would meet along every edge, three or four sides to
    an edge. Of two copies the one whose edges more other faces share is kept (sewing
    may have joined the neighbours to either), the first of the file on a tie. Two
    faces are one when their vertices are the same points, their areas agree to 1e-9
    of the area (not zero) and their centroids to 1e-9 of the model's size
    (``BRepGProp``, computed only for faces whose vertices match).

    Parameters
    ----------
    faces : sequence of TopoDS_Face
    groups : sequence of int, optional
        A group per face (its solid): only faces of one group can be copies (the
        wall two touching solids share is in both, and is no repeat).

    Returns
    -------
    dict of int to int
        Each repeat to the face kept.
    """
    from OCP.BRepGProp import BRepGProp
    from OCP.GProp import GProp_GProps

    corners = []
    for f in faces:
        vmap = TopTools_IndexedMapOfShape()
        TopExp.MapShapes_s(f, TopAbs_VERTEX, vmap)
        pts = np.array([_pnt(vmap.FindKey(k)) for k in range(1, vmap.Extent() + 1)]).reshape(-1, 3)
        corners.append(pts[np.lexsort(pts.T[::-1])] if len(pts) else pts)
    every = np.concatenate(corners) if corners else np.zeros((0, 3))
    size = float(np.ptp(every, axis=0).max()) if len(every) else 0.0
    if size <= 0:
        return {}
    similar: dict[tuple, list[int]] = {}
    for n, pts in enumerate(corners):
        key = (-1 if groups is None else int(groups[n]), *np.round(pts / (1e-7 * size)).astype(np.int64).ravel())
        similar.setdefault(key, []).append(n)
    out: dict[int, int] = {}
    if all(len(group) < 2 for group in similar.values()):
        return out
    # of two copies, the one sewing joined to more neighbours is kept
    emap = TopTools_IndexedMapOfShape()
    for f in faces:
        TopExp.MapShapes_s(f, TopAbs_EDGE, emap)
    own = []
    for f in faces:
        fmap = TopTools_IndexedMapOfShape()
        TopExp.MapShapes_s(f, TopAbs_EDGE, fmap)
        own.append({emap.FindIndex(fmap.FindKey(k)) for k in range(1, fmap.Extent() + 1)})
    uses = np.zeros(emap.Extent() + 1, dtype=np.int64)
    for edges in own:
        uses[list(edges)] += 1
    for group in similar.values():
        if len(group) < 2:
            continue
        group = sorted(group, key=lambda n: (-int(sum(uses[e] - 1 for e in own[n])), n))
        props = {}
        for n in group:
            p = GProp_GProps()
            BRepGProp.SurfaceProperties_s(faces[n], p)
            props[n] = (p.Mass(), _xyz(p.CentreOfMass()))
        for k, n in enumerate(group):
            for m in group[:k]:
                (a1, c1), (a2, c2) = props[m], props[n]
                if m not in out and a1 > 1e-12 * size**2 and abs(a1 - a2) <= 1e-9 * a1 and \
                        np.linalg.norm(c1 - c2) <= 1e-9 * size:
                    out[n] = m
                    break
    return out


def _unlabel(name: str, message: str) -> str:
    return message[len(name) + 2:] if message.startswith(f"{name}: ") else message


def _own_method(records_of: Callable[[], Any], spacing: float) -> str | None:
    """The method of a face's decomposition (with counts of its own choosing) where it
    has more than four real corners and can be cut into blocks; None for others, which
    are one block (their corners chosen among the real ones). ``records_of()`` gives
    its records (:func:`nurbsgrid.occ.loops.face_records`). A face whose decomposition
    cuts spikes off is one block first all the same (its blocks change the counts of
    its neighbours: it is cut only where that block fails)."""
    try:
        records = records_of()
        if records.real_corners() <= 4:
            return None
        return plan_decomposition(records, None, spacing=spacing).method
    except GridError:
        return None


def _decomposed_face(n: int, records: Any, name: str, emap, curves: list[_Curve], edges: list[Edge], first_block: int,
                     spacing: float, inner: list[Edge]) -> tuple[DecomposedFace, list[tuple[tuple[Run, ...], ...]],
                                                               list[Edge]]:
    """A face to decompose: its records, its record edges on the shell's edges, the
    conditions its blocks put on the counts (equal sums, as the two sides of a
    conformal Layout each), and the counts inside it (numbered after the shell's
    edges and the ``inner`` counts before it); ``records`` are the face's
    (:func:`nurbsgrid.occ.loops.face_records`)."""
    surface = records.surface
    on: dict[int, tuple[int, bool]] = {}
    poles: dict[int, int] = {}
    for rid, e in enumerate(records.edges):
        if e.edge is None:
            continue  # a line the decomposition added inside the face (a new seam): a cut of its own
        g = emap.FindIndex(e.edge) - 1
        if g < 0:
            raise FaceError(f"{name}: its edge {rid} is not one of the shell's", name=name)
        c = curves[g]
        if e.degenerate or c.curve is None:
            if not (e.degenerate and edges[g].degenerate):
                raise FaceError(f"{name}: its edge {rid} is collapsed in the face but not in the shell (or the "
                                "other way round)", name=name)
            poles[rid] = g
            continue
        # the loop's direction along the edge, on the 3-D points a quarter of the way in
        # from each end (a closed edge's ends are one vertex)
        quarter = surface.evaluate(e.at(np.array([0.25 * e.length])))[0]
        ahead, behind = c.curve(np.interp(np.array([0.25, 0.75]) * c.arcs[-1], c.arcs, c.params))
        forward = bool(np.linalg.norm(quarter - ahead) <= np.linalg.norm(quarter - behind))
        on[rid] = (g, forward)
    # record edges that are pieces of one shell edge (a new seam splits a rim inside
    # an edge): where along it each lies
    seams = {r for pair in records.seams for r in pair}
    by_edge: dict[int, list[int]] = {}
    for rid, (g, _) in on.items():
        if rid not in seams:
            by_edge.setdefault(g, []).append(rid)
    pieces = {}
    for g, rids in by_edge.items():
        if len(rids) > 1:
            for rid in rids:
                fa, fb, forward = _piece_range(records.edges[rid], surface, curves[g])
                pieces[rid] = (fa, fb)
                on[rid] = (g, forward)
    method = plan_decomposition(records, None, spacing=spacing).method.split("+")[0]
    system = dc.count_system(records.loops, spacing=spacing, equal=records.seams, method=method)
    start = len(edges) + len(inner)
    mine = [Edge(t * spacing, -1, -1, inner=True) for t in system.targets]
    for rid, (fa, fb) in pieces.items():  # a piece's counts: their share of the edge's, by length
        cs = system.edges[rid]
        total = sum(system.targets[c] for c in cs)
        for c in cs:
            mine[c] = replace(mine[c], of=on[rid][0], share=(fb - fa) * system.targets[c] / total)
    chain = lambda cs: tuple(Run(start + c, 0, True) for c in cs)  # noqa: E731
    whole = lambda g: tuple(Run(g, p, True) for p in range(edges[g].segments))  # noqa: E731
    sides = [(chain(plus), chain(minus)) for plus, minus in system.rows]
    for rid, (g, _) in on.items():
        if rid not in pieces:
            sides.append((chain(system.edges[rid]), whole(g)))
    for g, rids in by_edge.items():
        if len(rids) > 1:  # its pieces together make the edge
            sides.append((chain([c for rid in rids for c in system.edges[rid]]), whole(g)))
    for g in sorted({g for g, _ in on.values() if edges[g].segments == 2}):
        sides.append(((Run(g, 0, True),), (Run(g, 1, True),)))  # a cap's edge: its two halves
    chains = {rid: tuple(start + c for c in cs) for rid, cs in system.edges.items()}
    face_record = DecomposedFace(n, records, on, method, chains, tuple(range(first_block, first_block + len(sides))),
                                 pieces, poles)
    return face_record, sides, mine


def _piece_range(e: Any, surface: Any, c: _Curve) -> tuple[float, float, bool]:
    """Where a record edge that is a piece of shell edge ``c`` lies along it: (fa, fb,
    forward), fractions of its arc length in its own direction (fa < fb), and whether
    the record runs that way (from where its ends and its middle lie along it)."""
    ends = surface.evaluate(e.at(np.array([0.0, 0.5, 1.0]) * e.length))
    table = c.curve(c.params)
    f0, fm, f1 = (float(c.arcs[int(np.argmin(np.linalg.norm(table - p, axis=1)))] / c.arcs[-1]) for p in ends)
    closed = bool(np.linalg.norm(c.first - c.last) <= 1e-12 * max(c.arcs[-1], 1e-300))
    at_vertex = [closed and min(f, 1.0 - f) <= 1e-6 for f in (f0, f1)]
    forward = f0 < fm if not at_vertex[0] else fm < f1
    if forward:
        return (0.0 if at_vertex[0] else f0), (1.0 if at_vertex[1] else f1), True
    return (0.0 if at_vertex[1] else f1), (1.0 if at_vertex[0] else f0), False


def block_loop(face: Any, name: str) -> tuple[FaceLoop, Any]:
    """A face's loop as a shell block sees it, and the cap edge split in four (or None).

    A cap bounded by one closed edge (a cylinder's end, a wing tip) has that edge
    split into four pieces of equal arc length, its four sides. The same face gives
    the same loop wherever this runs (a worker process rebuilds a block with it).
    """
    loop = face_loop(face, name=name)
    usable = [k for k, e in enumerate(loop.edges) if not e.degenerate]
    if len(usable) == 1 and not loop.edges[usable[0]].seam and loop.edges[usable[0]].edge is not None:
        k = usable[0]
        return split_loop(loop, {k: 4}), loop.edges[k].edge
    return loop, None


def block_layouts(loop: FaceLoop) -> list[GridLayout]:
    """The layouts a block's loop can take: the best first, then near-best others."""
    return [grid_layout(loop), *alternative_layouts(loop)]


def _replace(e: Edge, **changes: Any) -> Edge:
    from dataclasses import replace

    return replace(e, **changes)


def _face_runs(loop: FaceLoop, emap, edges: list[Edge], pieces: set[int]) -> list[tuple[int, list[int], bool]]:
    """Per loop edge its shell edge, the segments it covers (loop order), direction.

    ``pieces``: the edges this loop holds split (one loop edge a segment).
    """
    runs = []
    seen_piece: dict[int, int] = {}
    for le in loop.edges:
        if le.edge is None:
            raise FaceError(f"{loop.name}: a face without edges cannot join a shell", name=loop.name)
        g = emap.FindIndex(le.edge) - 1
        forward = le.edge.Orientation() != TopAbs_REVERSED
        k = edges[g].segments
        if g in pieces:
            q = seen_piece.get(g, 0)
            seen_piece[g] = q + 1
            runs.append((g, [q if forward else k - 1 - q], forward))
        else:
            order = list(range(k)) if forward else list(range(k - 1, -1, -1))
            runs.append((g, order, forward))
    return runs


def _layout_record(loop: FaceLoop, layout: GridLayout, runs, edges: list[Edge], spacing: float) -> Layout:
    sides = tuple(
        tuple(Run(runs[k][0], p, runs[k][2]) for k in layout.sides[s].edges for p in runs[k][1])
        for s in range(4)
    )
    least = [1, 1]
    for pair, (a, c) in enumerate(((0, 2), (1, 3))):
        both = sides[a] + sides[c]
        if both and all(edges[r.edge].zero for r in both):
            least[pair] = _across(loop, layout, pair, spacing)
    return Layout(sides, (least[0], least[1]))


def _across(loop: FaceLoop, layout: GridLayout, pair: int, spacing: float) -> int:
    """Intervals across a side pair without length (the poles of a sphere or a fuselage,
    which the grid wraps between): from the longest grid line between them."""
    try:
        bg, _ = sample_layout(loop, layout, (21, 21), name=loop.name)
    except GridError:
        # the face cannot be sampled: it fails (or is skipped) when its block is made
        return 1
    axis = 0 if pair == 0 else 1  # sides 0 and 2 run along i
    lengths = np.linalg.norm(np.diff(bg.points, axis=axis), axis=-1).sum(axis=axis)
    n = max(_ACROSS_MIN, math.ceil(float(lengths.max()) / spacing))
    return max(n, CLOSED_MIN) if layout.periodic and pair == 0 else n


def _make_edge(edge, vertex_index: Callable[[Any], int]) -> tuple[_Curve, Edge]:
    fwd = TopoDS.Edge_s(TopoDS.Edge_s(edge).Oriented(TopAbs_FORWARD))
    v0, v1 = TopExp.FirstVertex_s(fwd), TopExp.LastVertex_s(fwd)
    first, last = _pnt(v0), _pnt(v1)
    ends = dict(first=vertex_index(v0), last=vertex_index(v1), closed=bool(v0.IsSame(v1)))
    if BRep_Tool.Degenerated_s(fwd):
        return _Curve(fwd, first, last), Edge(0.0, degenerate=True, **ends)
    curve, t0, t1 = _curve_evaluator(fwd)
    params = np.linspace(t0, t1, _TABLE)
    pts = curve(params)
    arcs = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(pts, axis=0), axis=1))])
    if arcs[-1] > 0:
        # refine once: parameters equidistant in the first pass's arc length
        extra = np.interp(np.linspace(0.0, arcs[-1], _TABLE)[1:-1], arcs, params)
        params = np.unique(np.concatenate([params, extra]))
        pts = curve(params)
        arcs = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(pts, axis=0), axis=1))])
    if not np.isfinite(arcs[-1]):
        raise FaceError(f"edge {vertex_index(v0)}-{vertex_index(v1)}: its curve has non-finite points")
    return _Curve(fwd, first, last, params, arcs, curve), Edge(float(arcs[-1]), **ends)


def _curve_evaluator(fwd) -> tuple[Callable[[np.ndarray], np.ndarray], float, float]:
    """The edge's 3-D curve as a vectorized function of its own parameter, and the
    edge's range of it: :func:`nurbsgrid.occ.surface.curve_evaluator` on its curve,
    placed by the edge's location. Where that fails, OCP's ``BRepAdaptor_Curve.Value``
    is called per point.
    """
    adaptor = BRepAdaptor_Curve(fwd)
    t0, t1 = adaptor.FirstParameter(), adaptor.LastParameter()
    try:
        geom = adaptor.Curve().Curve()
        trsf = adaptor.Trsf()
        if trsf.Form() != gp_TrsfForm.gp_Identity:
            geom = geom.Transformed(trsf)  # a rigid or similar map keeps the parameterization
        curve = curve_evaluator(geom)
    except Exception as exc:  # OpenCASCADE's Standard_Failure on an odd curve: per point
        if not (type(exc).__module__.startswith("OCP") or isinstance(exc, ValueError)):
            raise

        def slow(params: np.ndarray) -> np.ndarray:
            return np.array([_xyz(adaptor.Value(t)) for t in np.asarray(params).tolist()]).reshape(-1, 3)

        return slow, t0, t1

    def evaluate(params: np.ndarray) -> np.ndarray:
        return curve.derivs(np.clip(np.asarray(params, dtype=np.float64), t0, t1), 0)[:, 0]

    return evaluate, t0, t1


def _xyz(p) -> np.ndarray:
    return np.array([p.X(), p.Y(), p.Z()])


def _pnt(vertex) -> np.ndarray:
    return _xyz(BRep_Tool.Pnt_s(TopoDS.Vertex_s(vertex)))


def edge_points(
    shell: ShellTopology,
    counts: Counts,
    welded: Sequence[int],
    cluster: Mapping[int, float] | None = None,
    fractions: Mapping[int, np.ndarray] | None = None,
) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """Each edge's shared points and their arc-length positions, computed once.

    Parameters
    ----------
    shell : ShellTopology
    counts : Counts
        Intervals per edge segment (see :func:`nurbsgrid.conformal.assign_counts`).
    welded : sequence of int
        The vertex each vertex stands for (:func:`nurbsgrid.conformal.weld`).
    cluster : mapping of int to float, optional
        Edge index -> first spacing: the edges meeting that edge's vertices are
        clustered toward them (tanh).
    fractions : mapping of int to (n_e,) float, optional
        Edge index -> where its points go, as increasing fractions (0 to 1) of its
        arc length in its direction, one per point (a decomposed face's nodes and
        steps), instead of the counts' uniform or clustered steps.

    Returns
    -------
    points : list of (n_e, 3) float
        In the edge's direction; the ends are the (welded) vertices exactly.
    arcs : list of (n_e,) float
        Arc length of each point from the edge's start.

    Raises
    ------
    InputError
        A cluster spacing that does not fit its edge, naming it.
    """
    cluster = dict(cluster or {})
    for g, h in cluster.items():
        if not (0 <= int(g) < len(shell.edges)) or not h > 0:
            raise InputError(f"cluster edge {g!r} (spacing {h!r}): edges are 0 to {len(shell.edges) - 1}")
    points, arcs = [], []
    for g, (e, c) in enumerate(zip(shell.edges, shell.curves)):
        if fractions and g in fractions and not e.zero:
            s = np.asarray(fractions[g], dtype=np.float64) * e.length
            x = c.curve(np.interp(s, c.arcs, c.params))
            x[0], x[-1] = shell.vertices[welded[e.first]], shell.vertices[welded[e.last]]
            points.append(x)
            arcs.append(s)
            continue
        pts, pos = [], []
        for p in range(e.segments):
            dist = _cluster_dist(g, p, shell, counts, cluster)
            try:
                x, s = _segment_points(e, c, p, counts[g][p], dist, shell.vertices[welded[e.first]])
            except InputError as exc:
                raise InputError(f"cluster: edge {g} (length {e.length:.4g}, {counts[g][p]} intervals): {exc}") from None
            pts.append(x if p == 0 else x[1:])
            pos.append(s if p == 0 else s[1:])
        x, s = np.concatenate(pts), np.concatenate(pos)
        x[0], x[-1] = shell.vertices[welded[e.first]], shell.vertices[welded[e.last]]
        points.append(x)
        arcs.append(s)
    return points, arcs


def _segment_points(e: Edge, c: _Curve, p: int, n: int, dist, start: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Points (n+1, 3) and their arc positions (n+1,) of segment p with n intervals;
    ``start`` is the edge's (welded) first vertex, all of a degenerate edge."""
    a = e.length * p / e.segments
    b = e.length * (p + 1) / e.segments
    if e.degenerate or e.length <= 0.0:
        return np.repeat(start[None], n + 1, axis=0), np.zeros(n + 1)
    if n == 0:
        return start[None].copy(), np.array([a])
    s = a + (b - a) * dist(n + 1, b - a)
    pts = c.curve(np.interp(s, c.arcs, c.params))
    return pts, s


def _cluster_dist(g: int, p: int, shell: ShellTopology, counts: Counts, cluster: dict[int, float]):
    """Tanh toward an end of segment p that is a vertex of a clustered edge, else uniform."""
    e = shell.edges[g]
    if not cluster or e.degenerate or g in cluster or min(counts[g]) < 2:
        return Uniform()
    start = end = None
    for k, h in cluster.items():
        ends = (shell.edges[k].first, shell.edges[k].last)
        if p == 0 and e.first in ends:
            start = h if start is None else min(start, h)
        if p == e.segments - 1 and e.last in ends:
            end = h if end is None else min(end, h)
    if start is None and end is None:
        return Uniform()
    return Tanh(start=start, end=end)


def faces_of(faces: Any) -> list:
    """The faces of a shape (``TopExp.MapShapes`` order), or the sequence given."""
    shape = getattr(faces, "wrapped", faces)
    if isinstance(shape, TopoDS_Shape) and not isinstance(shape, TopoDS_Face):
        fmap = TopTools_IndexedMapOfShape()
        TopExp.MapShapes_s(shape, TopAbs_FACE, fmap)
        return [TopoDS.Face_s(fmap.FindKey(k)) for k in range(1, fmap.Extent() + 1)]
    return list(faces)


def shape_solids(faces: Any) -> list[int] | None:
    """The solid of each face of a shape (:func:`solid_groups` of its faces in
    :func:`faces_of` order), or None when ``faces`` is a sequence of faces."""
    shape = getattr(faces, "wrapped", faces)
    if isinstance(shape, TopoDS_Shape) and not isinstance(shape, TopoDS_Face):
        return solid_groups(shape, faces_of(shape))
    return None


def solid_groups(shape: Any, faces: Sequence[Any]) -> list[int]:
    """The solid of each face: its index among the shape's solids (``TopExp`` order),
    or one more than the last for faces in no solid."""
    shape = getattr(shape, "wrapped", shape)
    solids = TopTools_IndexedMapOfShape()
    TopExp.MapShapes_s(shape, TopAbs_SOLID, solids)
    owner = TopTools_IndexedMapOfShape()
    where: list[int] = []
    for s in range(1, solids.Extent() + 1):
        fmap = TopTools_IndexedMapOfShape()
        TopExp.MapShapes_s(solids.FindKey(s), TopAbs_FACE, fmap)
        for k in range(1, fmap.Extent() + 1):
            if owner.Add(fmap.FindKey(k)) > len(where):
                where.append(s - 1)
    out = []
    for f in faces:
        k = owner.FindIndex(as_topods_face(f))
        out.append(where[k - 1] if k > 0 else solids.Extent())
    return out
