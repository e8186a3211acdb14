"""Watertight multi-block grids: one block per face, conformal on every shared edge.

Every edge of the faces gets one interval count and one set of points, computed once
on its true 3-D curve and used by every face it bounds, so neighbouring blocks meet
point for point (bitwise) and a triangulation of all blocks is watertight.

1. **Topology.** Each face's outer loop is split into the four sides of a grid as
   :func:`~nurbsgrid.occ.sample.sample_face` does (corners, poles, seams); a cap
   bounded by one closed edge (a cylinder's end, a wing tip) has that edge split into
   four pieces of equal arc length, its four sides. Edges are identified across faces
   with ``IsSame`` (an indexed map of the faces' edges); an edge split for one face
   is split the same way for all (its *segments*).
2. **Counts.** Each segment starts from ``ceil(length / spacing)`` intervals; opposite
   sides of every block must have equal totals, so the smaller side's coarsest
   segment is raised until nothing changes (a fixed point: the least counts that
   satisfy every block). Sides collapsed to a vertex impose nothing.
3. **Points.** Each segment's points are placed by 3-D arc length along the edge
   curve (a B-spline conversion of it, evaluated vectorized), uniform or clustered by a
   :class:`~nurbsgrid.distribution.Tanh` toward chosen vertices; the ends are the
   edge's vertices (``BRep_Tool.Pnt``), shared exactly by the edges meeting there;
   a degenerate edge is its vertex repeated.
4. **Blocks.** Each face's grid is generated with its sides' distributions set to
   the shared points' normalized arc-length positions (``Explicit``), then its four
   boundary lines are overwritten with the shared points themselves.

The block sides follow :func:`nurbsgrid.generate`: ``jmin`` is the line m = 0 (l
increasing), ``jmax`` m = nm - 1, ``imin`` the line l = 0 (m increasing), ``imax``
l = nl - 1.
"""

from __future__ import annotations

import inspect
import math
from dataclasses import dataclass, field, replace
from typing import Any, Callable, Mapping, Sequence

import numpy as np
from scipy.interpolate import BSpline
from OCP.BRep import BRep_Tool
from OCP.BRepAdaptor import BRepAdaptor_Curve
from OCP.Geom import Geom_TrimmedCurve
from OCP.GeomConvert import GeomConvert
from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE, TopAbs_FORWARD, TopAbs_REVERSED, TopAbs_VERTEX
from OCP.TopExp import TopExp
from OCP.TopTools import TopTools_IndexedMapOfShape
from OCP.TopoDS import TopoDS, TopoDS_Face, TopoDS_Shape

from ..distribution import Explicit, Tanh, Uniform
from ..errors import FaceError, GridError, InputError, OptionError
from ..grid import SurfaceGrid
from ..pipeline import generate
from .sample import _sample_oriented
from .surface import as_topods_face
from .topology import FaceLoop, GridLayout, alternative_layouts, face_loop, grid_layout, split_loop

__all__ = ["SideRun", "ShellGrid", "grid_shell", "edge_mismatch", "GRID_SIDES"]

#: The four sides of a block, in the names of :func:`nurbsgrid.generate`.
GRID_SIDES: tuple[str, ...] = ("imin", "imax", "jmin", "jmax")
# Dense parameters per edge for its 3-D arc-length table.
_TABLE = 1025
# Fixed-point sweeps of the count propagation before it is declared inconsistent.
_SWEEPS = 10000
# Fewest intervals on a closed edge that is not split.
_CLOSED_MIN = 4
# An edge shorter than this fraction of the longest is a sliver: it may get no interval.
_TINY = 1e-6


# -- results ---------------------------------------------------------------------------


@dataclass(frozen=True)
class SideRun:
    """A stretch of a block side that lies on one edge segment.

    Attributes
    ----------
    edge : int
        The edge (index into :attr:`ShellGrid.edge_points`); -1 for a side collapsed
        to a vertex.
    forward : bool
        The side runs along the edge's own direction.
    start, stop : int
        Point indices along the side (``stop`` inclusive) covered by this run.
    first, last : int
        Point indices along the edge (in the edge's direction) at ``start`` and
        ``stop``.
    """

    edge: int
    forward: bool
    start: int
    stop: int
    first: int
    last: int


@dataclass(frozen=True, eq=False)
class ShellGrid:
    """Conformal grids of a set of faces.

    Attributes
    ----------
    grids : list of SurfaceGrid
        One block per face, in the faces' order, named after them.
    sides : list of dict of str to tuple of SideRun
        Per block, for each side name (``imin``, ``imax``, ``jmin``, ``jmax``) the
        edge stretches it runs over.
    edge_points : list of (n_e, 3) float
        The shared points of each edge, in the edge's direction.
    edge_faces : list of tuple of int
        The blocks each edge bounds (a seam's face twice).
    boundary_shift : float
        Largest distance between a generated boundary point and the shared edge
        point that replaced it (how closely the per-face generation already agreed).
    indices : list of int
        The face (position in the input) of each block.
    skipped : list of (int, str)
        Faces left out with the reason (only with ``skip=True``).
    """

    grids: list[SurfaceGrid]
    sides: list[dict[str, tuple[SideRun, ...]]]
    edge_points: list[np.ndarray]
    edge_faces: list[tuple[int, ...]]
    boundary_shift: float
    indices: list[int]
    skipped: list[tuple[int, str]]

    @property
    def points(self) -> int:
        """Total grid points of all blocks."""
        return int(sum(g.points.shape[0] * g.points.shape[1] for g in self.grids))


# -- edges ------------------------------------------------------------------------------


@dataclass
class _Edge:
    """One edge of the shell: its curve, length, vertices and segments."""

    edge: Any  # TopoDS_Edge, FORWARD
    degenerate: bool
    closed: bool
    length: float
    first: np.ndarray  # (3,) start vertex
    last: np.ndarray  # (3,) end vertex
    params: np.ndarray | None = None  # arc-length table: curve parameters
    arcs: np.ndarray | None = None  # cumulative 3-D arc length at params
    curve: Callable[[np.ndarray], np.ndarray] | None = None  # (n,) params -> (n, 3)
    segments: int = 1
    counts: list[int] | None = None
    tiny: bool = False


def _curve_evaluator(fwd) -> tuple[Callable[[np.ndarray], np.ndarray], float, float]:
    """The edge's 3-D curve as a vectorized function, and its parameter range.

    The curve is converted to a (rational) B-spline (``GeomConvert``: exact for
    lines, conics and B-splines) and evaluated with ``scipy.interpolate.BSpline`` on
    homogeneous control points; its parameter may differ from the edge's own (a
    circle's angle), which does not matter: points are placed by arc length.
    Where the conversion fails, OCP's ``BRepAdaptor_Curve.Value`` is called per point.
    """
    adaptor = BRepAdaptor_Curve(fwd)
    t0, t1 = adaptor.FirstParameter(), adaptor.LastParameter()
    try:
        curve = GeomConvert.CurveToBSplineCurve_s(Geom_TrimmedCurve(adaptor.Curve().Curve(), t0, t1))
        curve.Transform(adaptor.Trsf())
        if curve.IsPeriodic():
            curve.SetNotPeriodic()
        poles = np.array([_xyz(curve.Pole(i)) for i in range(1, curve.NbPoles() + 1)])
        weights = np.array([curve.Weight(i) for i in range(1, curve.NbPoles() + 1)])
        seq = curve.KnotSequence()
        knots = np.array([seq.Value(i) for i in range(seq.Lower(), seq.Upper() + 1)])
        spline = BSpline(knots, np.column_stack([poles * weights[:, None], weights]), curve.Degree())
        b0, b1 = curve.FirstParameter(), curve.LastParameter()
    except Exception:  # OpenCASCADE's Standard_Failure on an odd curve: per point
        def slow(params: np.ndarray) -> np.ndarray:
            return np.array([_xyz(adaptor.Value(t)) for t in np.asarray(params).tolist()]).reshape(-1, 3)

        return slow, t0, t1

    def evaluate(params: np.ndarray) -> np.ndarray:
        h = spline(np.clip(params, b0, b1))
        return h[:, :3] / h[:, 3:]

    return evaluate, b0, b1


def _xyz(p) -> np.ndarray:
    return np.array([p.X(), p.Y(), p.Z()])


def _pnt(vertex) -> np.ndarray:
    return _xyz(BRep_Tool.Pnt_s(TopoDS.Vertex_s(vertex)))


def _make_edge(edge) -> _Edge:
    fwd = TopoDS.Edge_s(edge).Oriented(TopAbs_FORWARD)
    fwd = TopoDS.Edge_s(fwd)
    first = _pnt(TopExp.FirstVertex_s(fwd))
    last = _pnt(TopExp.LastVertex_s(fwd))
    closed = bool(TopExp.FirstVertex_s(fwd).IsSame(TopExp.LastVertex_s(fwd)))
    if BRep_Tool.Degenerated_s(fwd):
        return _Edge(fwd, True, closed, 0.0, first, last)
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
    return _Edge(fwd, False, closed, float(arcs[-1]), first, last, params, arcs, curve)


def _segment_points(e: _Edge, p: int, n: int, dist) -> tuple[np.ndarray, np.ndarray]:
    """Points (n+1, 3) and their arc positions (n+1,) of segment p with n intervals."""
    a = e.length * p / e.segments
    b = e.length * (p + 1) / e.segments
    if e.degenerate or e.length <= 0.0:
        return np.repeat(e.first[None], n + 1, axis=0), np.zeros(n + 1)
    if n == 0:
        return e.first[None].copy(), np.array([a])
    s = a + (b - a) * dist(n + 1, b - a)
    pts = e.curve(np.interp(s, e.arcs, e.params))
    return pts, s


# -- faces ------------------------------------------------------------------------------


@dataclass
class _Face:
    name: str
    loop: FaceLoop
    layout: GridLayout
    # per loop edge: (edge index, [segments in loop direction], forward)
    runs: list[tuple[int, list[int], bool]]
    # counts across sides without length, by (id(layout), pair): see _across
    across: dict = field(default_factory=dict)


def _face_runs(loop: FaceLoop, emap, edges: list[_Edge], pieces: set[int]) -> list:
    """Per loop edge its shell edge, the segments it covers (loop order), direction.

    ``pieces``: the edges this loop holds split (one loop edge a segment).
    """
    runs = []
    seen_piece: dict[int, int] = {}
    for le in loop.edges:
        if le.edge is None:
            raise FaceError(f"{loop.name}: a face without edges cannot join a shell")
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


def _grid_sides(layout: GridLayout, flipped: bool) -> dict[str, tuple[int, bool]]:
    """For each block side: the layout side it is and whether it runs against it.

    The layout's sides run around the loop: 0 along j = 0 (i increasing), 1 along
    i = ni - 1 (j increasing), 2 back along j = nj - 1, 3 back along i = 0; a flipped
    background has j reversed.
    """
    if not flipped:
        return {"jmin": (0, False), "imax": (1, False), "jmax": (2, True), "imin": (3, True)}
    return {"jmin": (2, True), "imax": (1, True), "jmax": (0, False), "imin": (3, False)}


def grid_shell(
    faces: Sequence[Any],
    names: Sequence[str] | None = None,
    *,
    spacing: float,
    cluster: Mapping[int, float] | None = None,
    background: tuple[int, int] | None = None,
    skip: bool = False,
    **generate_options: Any,
) -> ShellGrid:
    """Grid faces conformally: one block per face, identical points on shared edges.

    Parameters
    ----------
    faces : sequence of cadquery.Face or TopoDS_Face, or a shape
        The faces (e.g. of a solid or a whole file), or a cadquery Shape / OCP
        TopoDS_Shape whose faces are taken (``TopExp.MapShapes`` order); edges they
        share are found with ``IsSame``.
    names : sequence of str, optional
        Block names (default ``face0``, ``face1``, ...).
    spacing : float
        Target point spacing along the edges, in model units: each edge segment gets
        ``ceil(length / spacing)`` intervals, raised where a block's opposite sides
        need equal counts.
    cluster : mapping of int to float, optional
        Edge index (the order of :attr:`ShellGrid.edge_points`, i.e. the faces'
        edges as ``TopExp.MapShapes`` meets them) -> first spacing: the edges that
        meet the chosen edge's vertices are clustered toward them by a
        :class:`~nurbsgrid.distribution.Tanh` with that first interval.
    background : (ni, nj) int, optional
        Background samples per face (default: about twice the block's points, 41 to
        301 a direction).
    skip : bool
        Leave out faces that cannot be gridded (listed in :attr:`ShellGrid.skipped`)
        instead of raising; the other blocks stay conformal with each other.
    **generate_options
        Options of :func:`nurbsgrid.generate` (``space``, ``interpolation``,
        ``exact``, ...); ``distribution`` is set here.

    Returns
    -------
    ShellGrid

    Raises
    ------
    FaceError
        A face cannot be gridded (the message names it), or the counts cannot be
        made equal on opposite sides (naming the faces and edges).
    InputError
        A bad spacing, cluster or option.
    """
    if not (isinstance(spacing, (int, float)) and math.isfinite(spacing) and spacing > 0):
        raise InputError(f"spacing must be a positive length; got {spacing!r}")
    if "distribution" in generate_options:
        raise InputError("grid_shell sets the distributions itself; do not pass distribution=")
    allowed = [
        n for n, p in inspect.signature(generate).parameters.items()
        if p.kind is p.KEYWORD_ONLY and n != "distribution"
    ]
    for key in generate_options:
        if key not in allowed:
            raise OptionError(f"unknown grid option {key!r}; the options are {', '.join(allowed)}")
    topo = [as_topods_face(f) for f in _faces_of(faces)]
    names = list(names) if names is not None else [f"face{k}" for k in range(len(topo))]
    emap = TopTools_IndexedMapOfShape()
    for f in topo:
        TopExp.MapShapes_s(f, TopAbs_EDGE, emap)
    vmap = TopTools_IndexedMapOfShape()
    for f in topo:
        TopExp.MapShapes_s(f, TopAbs_VERTEX, vmap)
    vertex_points = np.array([_pnt(vmap.FindKey(k)) for k in range(1, vmap.Extent() + 1)]).reshape(-1, 3)
    edges = [_make_edge(emap.FindKey(k)) for k in range(1, emap.Extent() + 1)]
    size = max((e.length for e in edges), default=0.0)
    for e in edges:
        tol = 10.0 * BRep_Tool.Tolerance_s(e.edge)
        e.tiny = not e.degenerate and e.length <= max(_TINY * size, tol)

    def vertex_index(v) -> int:
        return vmap.FindIndex(v) - 1
    cluster = dict(cluster or {})
    for g, h in cluster.items():
        if not (0 <= int(g) < len(edges)) or not h > 0:
            raise InputError(f"cluster edge {g!r} (spacing {h!r}): edges are 0 to {len(edges) - 1}")

    # 1. loops, caps split in four, layouts
    loops = []
    split: dict[int, int] = {}
    own: list[set[int]] = []
    skipped: list[tuple[int, str]] = []
    kept: list[int] = []
    for n, (f, name) in enumerate(zip(topo, names, strict=True)):
        try:
            loop = face_loop(f, name=name)
        except GridError as exc:
            if not skip:
                raise
            skipped.append((n, str(exc)))
            continue
        kept.append(n)
        usable = [k for k, e in enumerate(loop.edges) if not e.degenerate]
        if len(usable) == 1 and not loop.edges[usable[0]].seam and loop.edges[usable[0]].edge is not None:
            k = usable[0]
            g = emap.FindIndex(loop.edges[k].edge) - 1
            split[g] = 4
            loop = split_loop(loop, {k: 4})
            own.append({g})
        else:
            own.append(set())
        loops.append(loop)
    for g, k in split.items():
        edges[g].segments = k
    blocks: list[_Face] = []
    for n, loop, mine in zip(list(kept), loops, own):
        try:
            layout = grid_layout(loop)
        except GridError as exc:
            if not skip:
                raise
            skipped.append((n, str(exc)))
            kept.remove(n)
            continue
        blocks.append(_Face(loop.name, loop, layout, _face_runs(loop, emap, edges, mine)))

    # 2. counts
    _initial_counts(edges, spacing, size)
    try:
        _propagate(_constraints(blocks, edges, spacing), edges, blocks)
    except FaceError as error:
        if not _other_layouts(blocks, edges, spacing, size):
            raise error from None
    _weld(edges, vertex_index, vertex_points)


    # 3. points
    points, arcs = [], []
    for g, e in enumerate(edges):
        pts, pos = [], []
        for p in range(e.segments):
            dist = _cluster_dist(g, p, e, edges, cluster)
            try:
                x, s = _segment_points(e, p, e.counts[p], dist)
            except InputError as exc:
                raise InputError(
                    f"cluster: edge {g} (length {e.length:.4g}, {e.counts[p]} intervals): {exc}"
                ) from None
            pts.append(x if p == 0 else x[1:])
            pos.append(s if p == 0 else s[1:])
        x, s = np.concatenate(pts), np.concatenate(pos)
        x[0], x[-1] = e.first, e.last
        points.append(x)
        arcs.append(s)

    # 4. blocks
    grids, all_sides, indices = [], [], []
    shift = 0.0
    edge_faces: list[list[int]] = [[] for _ in edges]
    for n, face in zip(kept, blocks):
        try:
            grid, sides, moved = _block(face, edges, points, arcs, spacing, background, generate_options)
        except GridError as exc:
            if not skip:
                raise
            skipped.append((n, str(exc)))
            continue
        for g, _, _ in face.runs:
            edge_faces[g].append(len(grids))
        grids.append(grid)
        all_sides.append(sides)
        indices.append(n)
        shift = max(shift, moved)
    return ShellGrid(
        grids, all_sides, points, [tuple(f) for f in edge_faces], shift, indices, sorted(skipped)
    )


def _initial_counts(edges: list[_Edge], spacing: float, size: float) -> None:
    """Each segment's count from the spacing; none on poles and slivers."""
    for e in edges:
        if e.degenerate or e.tiny:
            # a pole or a sliver edge: no interval unless a block side is only that
            n = 0
        else:
            n = max(1, math.ceil(e.length / e.segments / spacing))
        if e.closed and e.segments == 1 and not e.degenerate:
            n = max(n, _CLOSED_MIN)
        e.counts = [n] * e.segments

def _constraints(blocks: list[_Face], edges: list[_Edge], spacing: float) -> list:
    """(block, side segments, opposite side segments or None, least total) per block.

    Every side needs an interval; where both sides of a pair have no length (the
    poles of a sphere or a fuselage, which the grid wraps between), the count comes
    from the length of the grid lines between them instead.
    """
    out = []
    for b, face in enumerate(blocks):
        segs = [_side_segments(face, s) for s in range(4)]
        for a, c in ((0, 2), (1, 3)):
            if not segs[a] and not segs[c]:
                continue
            least = 1
            if all(_zero(edges[g]) for g, _ in segs[a] + segs[c]):
                least = _across(face, a, spacing)
            if segs[a] and segs[c]:
                out.append((b, segs[a], segs[c], least))
            else:
                out.append((b, segs[a] or segs[c], None, least))
    return out


def _zero(e: _Edge) -> bool:
    return e.degenerate or e.tiny or e.length <= 0.0


def _across(face: _Face, a: int, spacing: float) -> int:
    """Intervals for the lines running along sides a and a + 2 when those have no length."""
    key = (id(face.layout), a)
    if key not in face.across:
        try:
            bg, _ = _sample_oriented(face.loop, face.layout, (21, 21), name=face.name)
        except GridError:
            # the face cannot be sampled: it fails (or is skipped) when its block is made
            face.across[key] = 1
            return 1
        axis = 0 if a == 0 else 1  # sides 0 and 2 run along i
        lengths = np.linalg.norm(np.diff(bg.points, axis=axis), axis=-1).sum(axis=axis)
        n = max(2, math.ceil(float(lengths.max()) / spacing))
        face.across[key] = max(n, _CLOSED_MIN) if face.layout.periodic and a == 0 else n
    return face.across[key]


def _other_layouts(blocks: list[_Face], edges: list[_Edge], spacing: float, size: float) -> bool:
    """Try other near-best corners, one face at a time, until the counts can agree."""
    for face in blocks:
        keep = face.layout
        for layout in alternative_layouts(face.loop):
            face.layout = layout
            _initial_counts(edges, spacing, size)
            try:
                _propagate(_constraints(blocks, edges, spacing), edges, blocks)
            except FaceError:
                continue
            return True
        face.layout = keep
    _initial_counts(edges, spacing, size)
    return False


def _faces_of(faces: Any) -> list:
    shape = getattr(faces, "wrapped", faces)
    if isinstance(shape, TopoDS_Shape) and not isinstance(shape, TopoDS_Face):
        fmap = TopTools_IndexedMapOfShape()
        TopExp.MapShapes_s(shape, TopAbs_FACE, fmap)
        return [TopoDS.Face_s(fmap.FindKey(k)) for k in range(1, fmap.Extent() + 1)]
    return list(faces)


def _side_segments(face: _Face, s: int) -> list[tuple[int, int]]:
    return [(face.runs[k][0], p) for k in face.layout.sides[s].edges for p in face.runs[k][1]]


def _propagate(constraints, edges: list[_Edge], blocks: list[_Face]) -> None:
    """Raise segment counts until opposite sides of every block have equal totals.

    A greedy fixed point first (the smaller side's coarsest segment is raised); if it
    runs away, the least total count that satisfies every block, as an integer
    program (``scipy.optimize.milp``).
    """

    def total(segs):
        return sum(edges[g].counts[p] for g, p in segs)

    def raise_to(segs, target):
        for _ in range(target - total(segs)):
            # the segment whose intervals are longest after one more
            g, p = max(segs, key=lambda gp: _interval(edges[gp[0]], gp[1], 1))
            edges[g].counts[p] += 1

    start = [list(e.counts) for e in edges]
    changed = None
    for _ in range(_SWEEPS):
        changed = None
        for b, sa, sc, least in constraints:
            na, nc = total(sa), total(sc) if sc is not None else 0
            target = max(na, nc, least) if sc is not None else max(na, least)
            if na == target and (sc is None or nc == target):
                continue
            raise_to(sa, target)
            if sc is not None:
                raise_to(sc, target)
            changed = (b, sa, sc if sc is not None else [])
        if changed is None:
            return
        if sum(sum(e.counts) for e in edges) > 100 * max(1, sum(map(sum, start))):
            break
    for e, c in zip(edges, start):
        e.counts = list(c)
    if _solve_counts(constraints, edges):
        return
    b, sa, sc = changed

    def describe(segs) -> str:
        parts = []
        for g in sorted({g for g, _ in segs}):
            users = sorted({f.name for f in blocks for h, _, _ in f.runs if h == g})
            parts.append(f"edge {g} (length {edges[g].length:.4g}, faces {', '.join(users)})")
        return "; ".join(parts)

    raise FaceError(
        f"{blocks[b].name}: its opposite sides cannot get equal point counts: the counts "
        f"other faces force on {describe(sa)} conflict with those on {describe(sc)}"
    )


def _interval(e: _Edge, p: int, extra: int = 0) -> float:
    """Mean interval of segment p of an edge with ``extra`` more intervals."""
    return e.length / e.segments / (e.counts[p] + extra)


def _solve_counts(constraints, edges: list[_Edge]) -> bool:
    """Least counts >= the current ones meeting every constraint; False if there are none."""
    from scipy.optimize import Bounds, LinearConstraint, milp
    from scipy.sparse import lil_matrix

    index = {}
    for g, e in enumerate(edges):
        for p in range(e.segments):
            index[(g, p)] = len(index)
    equal = [(sa, sc) for _, sa, sc, _ in constraints if sc is not None]
    a = lil_matrix((len(equal), len(index)))
    for row, (sa, sc) in enumerate(equal):
        for gp in sa:
            a[row, index[gp]] += 1.0
        for gp in sc:
            a[row, index[gp]] -= 1.0
    m = lil_matrix((len(constraints), len(index)))
    least = np.array([c[3] for c in constraints], dtype=float)
    for row, (_, sa, _, _) in enumerate(constraints):
        for gp in sa:
            m[row, index[gp]] += 1.0
    low = np.array([edges[g].counts[p] for (g, p) in index], dtype=float)
    weight = np.array([1.0 / max(edges[g].length, 1e-300) for (g, p) in index])
    weight = weight / weight.max() + 1e-3
    res = milp(
        weight,
        constraints=[LinearConstraint(a.tocsr(), 0.0, 0.0), LinearConstraint(m.tocsr(), least, np.inf)],
        integrality=np.ones(len(index)),
        bounds=Bounds(low, low * 100 + 100),
    )
    if res.x is None:
        return False
    for (g, p), k in index.items():
        edges[g].counts[p] = int(round(res.x[k]))
    return True


def _weld(edges: list[_Edge], vertex_index, vertex_points: np.ndarray) -> None:
    """Vertex points of the edges; the two ends of an edge left without intervals are one."""
    parent = list(range(len(vertex_points)))

    def find(a: int) -> int:
        while parent[a] != a:
            parent[a] = parent[parent[a]]
            a = parent[a]
        return a

    ends = []
    for e in edges:
        a = vertex_index(TopExp.FirstVertex_s(e.edge))
        b = vertex_index(TopExp.LastVertex_s(e.edge))
        ends.append((a, b))
        if sum(e.counts) == 0:
            parent[find(b)] = find(a)
    for e, (a, b) in zip(edges, ends):
        e.first = vertex_points[find(a)]
        e.last = vertex_points[find(b)]


def _cluster_dist(g: int, p: int, e: _Edge, edges: list[_Edge], cluster: dict[int, float]):
    """Tanh toward an end of segment p that is a vertex of a clustered edge, else uniform."""
    if not cluster or e.degenerate or g in cluster or min(e.counts) < 2:
        return Uniform()
    start = end = None
    for c, h in cluster.items():
        ce = edges[c].edge
        vs = (TopExp.FirstVertex_s(ce), TopExp.LastVertex_s(ce))
        if p == 0 and any(TopExp.FirstVertex_s(e.edge).IsSame(v) for v in vs):
            start = h if start is None else min(start, h)
        if p == e.segments - 1 and any(TopExp.LastVertex_s(e.edge).IsSame(v) for v in vs):
            end = h if end is None else min(end, h)
    if start is None and end is None:
        return Uniform()
    return Tanh(start=start, end=end)


def _block(face: _Face, edges, points, arcs, spacing, background, options):
    """Generate one face's block on the shared edge points; return grid, side runs, shift."""
    layout = face.layout
    side_pts, side_pos, side_runs = [], [], []
    for s in range(4):
        side = layout.sides[s]
        x, t, runs = _layout_side(face, side, edges, points, arcs)
        side_pts.append(x)
        side_pos.append(t)
        side_runs.append(runs)
    # collapsed sides take the count of the opposite side and the corner's point
    for s in range(4):
        if side_pts[s] is None:
            if side_pts[(s + 2) % 4] is not None:
                n = len(side_pts[(s + 2) % 4])
            else:
                # both poles: as many points as the width between the open sides needs
                a, b = side_pts[(s + 1) % 4], side_pts[(s + 3) % 4]
                width = float(np.linalg.norm(a[len(a) // 2] - b[len(b) // 2]))
                n = max(3, math.ceil(width / spacing) + 1)
            corner = side_pts[(s - 1) % 4][-1]
            side_pts[s] = np.repeat(corner[None], n, axis=0)
            side_pos[s] = np.linspace(0.0, 1.0, n)
            side_runs[s] = [SideRun(-1, True, 0, n - 1, 0, 0)]
    n_i, n_j = len(side_pts[0]), len(side_pts[1])
    if background is None:
        bg_shape = tuple(int(min(max(2 * n + 1, 41), 301)) for n in (n_i, n_j))
    else:
        bg_shape = background
    bg, flipped = _sample_oriented(face.loop, layout, bg_shape, name=face.name)
    mapping = _grid_sides(layout, flipped)
    dist, lines, runs = {}, {}, {}
    for name, (s, rev) in mapping.items():
        x, t, r = side_pts[s], side_pos[s], side_runs[s]
        if rev:
            x, t = x[::-1], 1.0 - t[::-1]
            m = len(x) - 1
            r = [SideRun(q.edge, not q.forward, m - q.stop, m - q.start, q.last, q.first) for q in r][::-1]
        lines[name], dist[name], runs[name] = x, Explicit(tuple(t.tolist())), tuple(r)
    nl, nm = len(lines["jmin"]), len(lines["imin"])
    try:
        grid = generate(bg, (nl, nm), distribution=dist, **options)
    except GridError as exc:
        raise FaceError(f"{face.name}: {exc}") from None
    pts = grid.points.copy()
    views = {"imin": pts[0, :], "imax": pts[-1, :], "jmin": pts[:, 0], "jmax": pts[:, -1]}
    moved = 0.0
    for name, view in views.items():
        moved = max(moved, float(np.abs(view - lines[name]).max()))
        view[...] = lines[name]
    return replace(grid, points=pts), runs, moved


def _layout_side(face: _Face, side, edges, points, arcs):
    """Points (n, 3), normalized arc positions (n,) and runs of a layout side, loop direction."""
    if not side.edges:
        return None, None, None
    xs, ss, runs = [], [], []
    offset, index = 0.0, 0
    for k in side.edges:
        g, segs, forward = face.runs[k]
        e = edges[g]
        bounds = np.concatenate([[0], np.cumsum(e.counts)])
        for p in segs:
            a, b = int(bounds[p]), int(bounds[p + 1])
            x, s = points[g][a:b + 1], arcs[g][a:b + 1]
            if forward:
                pos = s - s[0]
                first, last = a, b
            else:
                x, pos = x[::-1], s[-1] - s[::-1]
                first, last = b, a
            start = index
            if xs:
                x, pos = x[1:], pos[1:]
            else:
                start = 0
            xs.append(x)
            ss.append(pos + offset)
            offset += float(s[-1] - s[0])
            index = start + (b - a)
            runs.append(SideRun(g, forward, start, index, first, last))
    x, t = np.concatenate(xs), np.concatenate(ss)
    if offset > 0:
        t = t / offset
        if not np.all(np.diff(t) > 0):
            raise FaceError(f"{face.name}: a side mixes collapsed and open edges; it cannot be distributed")
    else:
        t = np.linspace(0.0, 1.0, len(x))
    return x, t, runs


def edge_mismatch(shell: ShellGrid) -> float:
    """Largest distance between a block's side points and its edges' shared points.

    Every block side is compared with the points of the edges it runs over, so two
    blocks on one edge agree to at most twice this (0 when they are identical).

    Returns
    -------
    float
    """
    worst = 0.0
    for grid, sides in zip(shell.grids, shell.sides):
        p = grid.points
        lines = {"imin": p[0, :], "imax": p[-1, :], "jmin": p[:, 0], "jmax": p[:, -1]}
        for name, runs in sides.items():
            for r in runs:
                if r.edge < 0:
                    continue
                ref = shell.edge_points[r.edge]
                step = 1 if r.last >= r.first else -1
                want = ref[r.first:r.last + step if r.last + step >= 0 else None:step]
                got = lines[name][r.start:r.stop + 1]
                worst = max(worst, float(np.abs(got - want).max()))
    return worst
