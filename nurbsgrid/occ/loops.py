"""A CAD face as the records of :mod:`nurbsgrid.decompose`, and its blocks' backgrounds.

:func:`face_records` reads every wire of a face (the outer one and the holes) into
loops of edges: each edge keeps its pcurve in the face's native (u, v), shifted by
whole periods so that each loop is continuous and the holes lie in the outer loop's
period, with a table of 3-D arc length along it (a
:class:`nurbsgrid.occ.topology.LoopEdge`, whose ``at(s)`` lies exactly on the
pcurve). Each vertex gets its interior angle measured on the surface, on the face's
side (between the 3-D tangents of the edges, about the surface normal).

The plane. The decomposition works in a plane that is the native (u, v) scaled per
face, ``p = (uv - origin) * scale`` with ``scale = (mean |S_u|, mean |S_v|)`` over the
samples of the face's edges: an affine map (so a straight cut in the plane is a
straight line in (u, v), and a block's Coons patch in the plane is its Coons patch in
(u, v)) that makes lengths in the plane about 3-D lengths where the surface is not
much distorted (a cylinder's u in radians becomes u times its radius). It does not
undo the distortion inside a face; each block's own arc-length parameter space (the
paper's method) does that.

:func:`block_backgrounds` turns a :class:`~nurbsgrid.decompose.Decomposition` into
one background per block and the points of its four sides: the points of every edge
are computed once on its pcurve at the decomposition's ``edge_params`` (fractions of
3-D arc length) and evaluated on the exact surface; the points of every cut are
mapped from the plane to (u, v) and evaluated once; the ends of every piece are then
made bitwise the same as the point they meet (an edge's point first, else an earlier
cut's), and a seam's second occurrence takes the first's points. A block's background
is the linear Coons patch of its four sides in (u, v) (sampled finer than the grid:
each interval split in ``refine`` along pcurves and straight in (u, v) along cuts),
evaluated on the face's exact surface.
"""

from __future__ import annotations

import math
from collections.abc import Hashable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from OCP.BRep import BRep_Tool
from OCP.BRepAdaptor import BRepAdaptor_Curve2d
from OCP.BRepTools import BRepTools, BRepTools_WireExplorer
from OCP.TopAbs import TopAbs_EDGE, TopAbs_REVERSED, TopAbs_WIRE
from OCP.TopExp import TopExp_Explorer
from OCP.TopoDS import TopoDS

from .. import decompose as dc
from ..errors import FaceError, GridError
from ..grid import BackgroundGrid
from .surface import ABSURD, FaceSurface
from .topology import LoopEdge as OccEdge
from .topology import arc_tables, pcurve_values

__all__ = ["FaceRecords", "BlockBackground", "face_records", "wire_counts", "block_backgrounds", "plan_decomposition",
           "describe_decomposition", "spacing_for_shape", "surface_fold", "cusp"]

# Relative size below which a length counts as zero.
_ZERO = 1e-9
# Points along an edge compared with those along it backwards (whether it doubles back).
_DOUBLE = 33
# A degenerate edge spanning less than this fraction of the loop's (u, v) extent is a
# sliver left by an exporter at a vertex: it is dropped (as occ.topology does).
_SLIVER = 1e-4
# Two piece ends closer than this fraction of the plane's extent are one node.
_NODE = 1e-6
# Interior angles are kept inside (0, 2 pi) by this margin (a cusp is nearly 0).
_ANGLE_MARGIN = 1e-3
# Below this interior angle (and above 2 pi minus it) a vertex is a real corner.
_REAL_CORNER = math.radians(160.0)


@dataclass(frozen=True, eq=False)
class FaceRecords:
    """A face's loops in the decomposition plane, and the edges behind them.

    Attributes
    ----------
    name : str
    surface : FaceSurface
    loops : nurbsgrid.decompose.FaceLoops
        The outer loop first, then the holes; edge ids are integers, indices into
        ``edges``.
    edges : tuple of nurbsgrid.occ.topology.LoopEdge
        Each record edge's pcurve and arc-length table (in loop direction).
    origin, scale : (2,) float
        The plane: ``p = (uv - origin) * scale``.
    seams : tuple of (int, int)
        Edge ids of the two occurrences of each seam edge of the outer loop.
    reseamed : bool
        Whether the seam is a new one (the face's own crossed a slot or notch).
    """

    name: str
    surface: FaceSurface
    loops: dc.FaceLoops
    edges: tuple[OccEdge, ...]
    origin: np.ndarray
    scale: np.ndarray
    seams: tuple[tuple[int, int], ...]
    reseamed: bool = False

    def to_plane(self, uv: np.ndarray) -> np.ndarray:
        return (np.asarray(uv, dtype=np.float64) - self.origin) * self.scale

    def to_uv(self, p: np.ndarray) -> np.ndarray:
        return np.asarray(p, dtype=np.float64) / self.scale + self.origin

    @property
    def holes(self) -> int:
        return len(self.loops.loops) - 1

    @property
    def perimeter(self) -> float:
        """3-D length of the outer loop."""
        return float(sum(e.length for e in self.loops.loops[0].edges))

    def three_sided(self) -> bool:
        """Whether the face is a triangle for the ``three_sided`` option: no hole, no
        seam, three vertices of its outer loop below 160 degrees and none above 200."""
        a = self.loops.loops[0].angles
        return not self.holes and not self.seams and int(np.sum(a < _REAL_CORNER)) == 3 and \
            bool(np.all(a <= 2 * math.pi - _REAL_CORNER))

    def real_corners(self) -> int:
        """Vertices of the outer loop that are real corners (interior angle below 160
        or above 200 degrees)."""
        a = self.loops.loops[0].angles
        return int(np.sum((a < _REAL_CORNER) | (a > 2 * math.pi - _REAL_CORNER)))


def wire_counts(face: Any) -> tuple[int, int]:
    """(wires, edges of the outer wire) of a face, without building anything (to
    decide cheaply whether its records are needed)."""
    from .surface import as_topods_face

    topo = as_topods_face(face)
    wires = 0
    ex = TopExp_Explorer(topo, TopAbs_WIRE)
    while ex.More():
        wires += 1
        ex.Next()
    outer = BRepTools.OuterWire_s(topo)
    edges = 0
    if not outer.IsNull():
        ex = TopExp_Explorer(outer, TopAbs_EDGE)
        while ex.More():
            edges += 1
            ex.Next()
    return wires, edges


def face_records(face: Any, *, name: str | None = None, surface: FaceSurface | None = None,
                 reseam: bool = True) -> FaceRecords:
    """The loops of a face (outer wire and holes) as decomposition records.

    Parameters
    ----------
    face : cadquery.Face or OCP TopoDS_Face
    name : str, optional
        The face's name, for messages (default ``"face"``).
    surface : FaceSurface, optional
    reseam : bool
        A face whose seam more than its rims touch (a slot across it) is cut along a
        new seam clear of them (see ``_reseam``; ``FaceRecords.reseamed`` says whether
        it was); False keeps the face's own seam.

    Returns
    -------
    FaceRecords

    Raises
    ------
    FaceError
        The face has no wire, a collapsed (degenerate) edge, an edge without a
        usable pcurve, a loop that does not close in (u, v), or a surface that
        collapses to a point.
    """
    label = name or "face"
    if surface is None:
        try:
            surface = FaceSurface(face)
        except FaceError as exc:
            raise FaceError(f"{label}: {exc}") from None
    topo = surface.face
    if surface.size <= 10.0 * BRep_Tool.Tolerance_s(topo):
        raise FaceError(f"{label}: its surface collapses to a point (size {surface.size:.3g})")
    outer = BRepTools.OuterWire_s(topo)
    wires = [outer] if not outer.IsNull() else []
    ex = TopExp_Explorer(topo, TopAbs_WIRE)
    while ex.More():
        w = TopoDS.Wire_s(ex.Current())
        if not any(w.IsSame(x) for x in wires):
            wires.append(w)
        ex.Next()
    if not wires:
        raise FaceError(f"{label}: has no wire (its natural bounds are one block)")
    raw = [_wire_edges(w, topo, surface, label, k) for k, w in enumerate(wires)]
    raw[0] = _join(raw[0], surface, label, None)
    seams = _seam_pairs(raw[0])
    moved = _reseam(raw[0], raw[1:], surface) if seams and reseam else None
    if moved is not None:
        raw, seams = moved
    box = np.concatenate([e.uv for e in raw[0]])
    lo, hi = box.min(axis=0), box.max(axis=0)
    for k in range(1, len(raw)):
        raw[k] = _join(raw[k], surface, label, (lo, hi))
    every = [e for loop in raw for e in loop]
    d = surface.derivatives(np.concatenate([e.uv for e in every]), order=1)
    scale = np.array([np.linalg.norm(d[:, 1, 0], axis=-1).mean(), np.linalg.norm(d[:, 0, 1], axis=-1).mean()])
    if not np.all(np.isfinite(scale)) or np.any(scale <= 0):
        raise FaceError(f"{label}: its surface has no (u, v) metric along its edges")
    origin = lo.copy()
    # the surface's first fundamental form in the plane's coordinates, at every point
    jac = np.stack([d[:, 1, 0] / scale[0], d[:, 0, 1] / scale[1]], axis=-1)  # (n, 3, 2)
    forms = np.split(np.einsum("nki,nkj->nij", jac, jac), np.cumsum([len(e.uv) for e in every])[:-1])
    form_of = {id(e): f for e, f in zip(every, forms)}
    edges: list[OccEdge] = []
    loops = []
    for k, loop in enumerate(raw):
        angles = _interior_angles(loop, surface, scale, outer=k == 0)
        recs = []
        for e in loop:
            ident = len(edges)
            edges.append(e)
            # a collapsed edge's points go by its pcurve's parameter (it has no length)
            along = (e.t - e.t[0]) / (e.t[-1] - e.t[0]) if e.degenerate else e.s / e.length
            keep = _increasing(along)
            par = along[keep]
            par[0], par[-1] = 0.0, 1.0
            pts = (e.uv[keep] - origin) * scale
            if recs:
                pts[0] = recs[-1].points[-1]  # pcurves meet within tolerance: one vertex
            if e is loop[-1]:
                pts[-1] = recs[0].points[0] if recs else pts[0]  # the loop closes
            recs.append(dc.LoopEdge(ident, 0.0 if e.degenerate else e.length, pts, par, form_of[id(e)][keep],
                                    collapsed=e.degenerate))
        try:
            loops.append(dc.Loop(tuple(recs), angles))
        except GridError as exc:
            raise FaceError(f"{label}: wire {k}: {exc}") from None
    return FaceRecords(label, surface, dc.FaceLoops(tuple(loops), label), tuple(edges), origin, scale, tuple(seams),
                       moved is not None)


def _seam_pairs(loop: list[OccEdge]) -> list[tuple[int, int]]:
    """Indices (a, b), a < b, of the two occurrences of each seam edge in a loop."""
    out = []
    for a in range(len(loop)):
        for b in range(a + 1, len(loop)):
            ea, eb = loop[a], loop[b]
            if ea.seam and eb.seam and ea.edge is not None and eb.edge is not None and ea.edge.IsSame(eb.edge):
                out.append((a, b))
    return out


def _increasing(param: np.ndarray) -> list[int]:
    """Indices of a strictly increasing subsequence from the first to the last point."""
    tiny = 1e-12 * max(float(param[-1]), 1e-300)
    if np.all(param[1:] - param[:-1] > tiny):
        return list(range(len(param)))  # each point advances on its predecessor: all kept
    keep = [0]
    for i in range(1, len(param)):
        if param[i] - param[keep[-1]] > tiny:
            keep.append(i)
    if keep[-1] != len(param) - 1:
        keep[-1] = len(param) - 1
    return keep


def _wire_edges(wire, topo, surface: FaceSurface, label: str, index: int) -> list[OccEdge]:
    """A wire's edges in order, each with its pcurve and 3-D arc-length table."""
    ordered = []
    wex = BRepTools_WireExplorer(wire, topo)
    while wex.More():
        ordered.append(wex.Current())
        wex.Next()
    count = 0
    ex = TopExp_Explorer(wire, TopAbs_EDGE)
    while ex.More():
        count += 1
        ex.Next()
    if len(ordered) != count or not ordered:
        raise FaceError(f"{label}: its wire {index} cannot be walked in order ({len(ordered)} of {count} edges)")

    def unusable(k: int, exc: Exception) -> GridError:
        if isinstance(exc, GridError):
            return exc
        # OpenCASCADE's Standard_Failure, as Python sees it
        return FaceError(f"{label}: edge {k} of wire {index} has no usable pcurve ({exc})")

    curves, failure = [], None
    for k, edge in enumerate(ordered):
        try:
            c2d = BRepAdaptor_Curve2d(edge, topo)
            if c2d.Curve() is None:
                # OpenCASCADE dereferences the null curve (SIGSEGV) on evaluation
                raise FaceError(f"{label}: edge {k} of wire {index} has no pcurve on the face")
            t0, t1 = c2d.FirstParameter(), c2d.LastParameter()
            if not (abs(t0) <= ABSURD and abs(t1) <= ABSURD):
                raise FaceError(f"{label}: edge {k} of wire {index} has parameters ({t0:g}, {t1:g}) "
                                f"beyond {ABSURD:g}: corrupt geometry")  # fmt: skip
            if edge.Orientation() == TopAbs_REVERSED:
                t0, t1 = t1, t0
            curves.append((pcurve_values(c2d), t0, t1))
        except Exception as exc:
            failure = unusable(k, exc)
            break
    # every edge's table in one pass over the wire; the checks edge by edge in order,
    # then the first edge that failed: as edge by edge (an edge's error before a later one's)
    tables, failed = arc_tables(curves, surface)
    if failed is not None:
        failure = unusable(*failed)
    out = []
    for k, ((curve, _, _), table) in enumerate(zip(curves, tables)):
        edge = ordered[k]
        t, uv, s = _checked(table)
        degenerate = bool(BRep_Tool.Degenerated_s(edge)) or s[-1] <= _ZERO * surface.size
        if degenerate:
            out.append(OccEdge(edge, curve, t, uv, np.zeros_like(s), np.zeros(2), True, False))
            continue
        seam = bool(BRep_Tool.IsClosed_s(edge, topo))
        out.append(OccEdge(edge, curve, t, uv, s, np.zeros(2), False, seam))
    if failure is not None:
        raise failure from None
    span = np.ptp(np.concatenate([e.uv for e in out]), axis=0).max()
    kept = [e for e in out if not (e.degenerate and np.ptp(e.uv, axis=0).max() <= _SLIVER * span)]
    k = _doubling_back(kept, surface)
    if k is not None:
        raise FaceError(f"{label}: edge {k} of wire {index} runs along a line and back onto itself (a "
                        "section collapsed to its chord: the surface closes on itself there, and no block "
                        "can have that edge for a side)")
    return kept


def _doubling_back(edges: list[OccEdge], surface: FaceSurface) -> int | None:
    """The first of the edges that returns along its own way, or None: its point at arc
    length s is the one at length - s, within 1e-4 of its length (a closed edge that is
    no loop).

    Every edge's points are evaluated on the surface in one call (each point's result is
    its own; a call costs more than a point); where that raises, edge by edge, so that
    an edge's exception is raised as it would be alone, after the earlier edges' checks.
    """
    used = [k for k, e in enumerate(edges) if e.length > 0.0]

    def ends(k: int) -> list[np.ndarray]:
        e = edges[k]
        s = np.linspace(0.0, e.length, _DOUBLE)
        return [e.at(s), e.at(e.length - s)]

    def returns(k: int, a: np.ndarray, b: np.ndarray) -> bool:
        return float(np.linalg.norm(a - b, axis=-1).max()) <= 1e-4 * edges[k].length

    try:
        uv = [p for k in used for p in ends(k)]
        points = surface.evaluate(np.concatenate(uv)) if uv else np.empty((0, 3))
    except Exception:
        return next((k for k in used if returns(k, *(surface.evaluate(p) for p in ends(k)))), None)
    pairs = points.reshape(len(used), 2, _DOUBLE, 3)
    return next((k for k, (a, b) in zip(used, pairs) if returns(k, a, b)), None)


def _arc_table(curve, t0: float, t1: float, surface: FaceSurface):
    """(t, uv, s): the arc-length table of one curve (:func:`~nurbsgrid.occ.topology.arc_tables`),
    checked; the curve's or the surface's exception raised as it is."""
    tables, failed = arc_tables([(curve, t0, t1)], surface)
    if failed is not None:
        raise failed[1]
    return _checked(tables[0])


def _checked(table):
    """An arc-length table, refused where its (u, v) or length is not finite."""
    t, uv, s = table
    if not (np.isfinite(uv).all() and np.isfinite(s[-1])):
        raise FaceError("a pcurve has non-finite points: corrupt geometry")
    return t, uv, s


def _cumulative(points: np.ndarray) -> np.ndarray:
    d = np.linalg.norm(np.diff(points, axis=0), axis=1)
    return np.concatenate([[0.0], np.cumsum(d)])


def _period_gap(gap: np.ndarray, surface: FaceSurface) -> np.ndarray:
    gap = np.array(gap, dtype=np.float64)
    for axis, period in enumerate(surface.periods):
        if period:
            gap[axis] -= period * np.round(gap[axis] / period)
    return gap


def _join(edges: list[OccEdge], surface: FaceSurface, label: str, box) -> list[OccEdge]:
    """Shift pcurves by whole periods so that each edge starts where the last ended;
    a hole (``box``: the outer loop's (u, v) bounds) is moved into the outer loop's
    period. Gaps larger than 1e-3 of the loop's extent are a broken wire."""
    out = [edges[0]]
    for e in edges[1:]:
        gap = out[-1].end - e.start
        out.append(e.shifted(gap - _period_gap(gap, surface)) if any(surface.periods) else e)
    span = np.ptp(np.concatenate([e.uv for e in out]), axis=0).max()
    for k in range(len(out)):
        gap = float(np.linalg.norm(_period_gap(out[k - 1].end - out[k].start, surface)))
        if gap > 1e-3 * span:
            raise FaceError(f"{label}: a wire is not connected in (u, v) (a gap of {gap:.3g} before edge {k})")
    closure = out[-1].end - out[0].start
    if np.any(np.abs(closure - _period_gap(closure, surface)) > 1e-9 * max(span, 1.0)):
        if box is None or len(out) > 1:
            raise FaceError(f"{label}: a wire does not close in (u, v) (it winds around a periodic direction)")
    if box is not None and any(surface.periods):
        lo, hi = box
        centre = np.concatenate([e.uv for e in out]).mean(axis=0)
        mid = 0.5 * (lo + hi)
        shift = (centre - mid) - _period_gap(centre - mid, surface)
        if np.any(shift != 0.0):
            out = [e.shifted(-shift) for e in out]
    return out


# A rim's vertex where the tangent turns by more than this is a corner the new seam keeps away from.
_KINK = math.radians(20.0)


def _reseam(outer: list[OccEdge], holes: list[list[OccEdge]], surface: FaceSurface):
    """The loops of a face that wraps around a periodic direction, cut again along an
    iso-line of it that only the face's two rims cross; None when the face is no such
    band, or when its seam is one edge that nothing but the rims touches (it stays).

    Dropping the seam's occurrences from the outer loop leaves runs of real edges.
    Joined end to start modulo the period P, they close into loops on the surface: two
    rims that wind around it (once each way) and any loops that do not (a slot or
    notch across the old seam: holes now). The new seam is the iso-line x = c of the
    periodic coordinate x in the widest stretch of x free of the holes and of the
    rims' corners (at a vertex of the rims near its middle, else at its middle),
    where each rim crosses it once; the rims are split there (between edges, or inside
    one), and the outer loop becomes the rim that runs towards +x, the seam's side at
    c + P, the other rim and the seam's side at c: a seam the decomposition can keep
    alike on both sides, the old seam a line inside the face.

    Returns
    -------
    (loops, seams) or None
        The outer loop then the holes (the face's own and the new ones, not moved into
        the outer loop's period yet), and [(a, b)]: the indices in the outer loop of
        the new seam's two sides.
    """
    pairs = _seam_pairs(outer)
    a, b = pairs[0]
    gap = outer[a].uv.mean(axis=0) - outer[b].uv.mean(axis=0)
    ax = int(np.argmax(np.abs(gap)))
    period = surface.periods[ax]
    if not period:
        return None
    seam = {i for pair in pairs for i in pair}
    runs, cur = [], []
    for k in range(1, len(outer) + 1):
        i = (min(seam) + k) % len(outer)
        if i in seam:
            if cur:
                runs.append(cur)
            cur = []
        else:
            cur.append(outer[i])
    span = max(float(np.ptp(np.concatenate([e.uv for e in outer]), axis=0).max()), 1e-300)

    def whole_periods(d: np.ndarray) -> float | None:
        """The multiple of P along x that d is (None when it is none)."""
        k = round(float(d[ax]) / period)
        if abs(d[1 - ax]) > 1e-4 * span or abs(d[ax] - k * period) > 1e-4 * span:
            return None
        return k * period

    loops, left = [], list(range(len(runs)))
    while left:
        loop = list(runs[left.pop(0)])
        while whole_periods(loop[-1].end - loop[0].start) is None:
            nxt = [j for j in left if whole_periods(loop[-1].end - runs[j][0].start) is not None]
            if not nxt:
                return None
            j = nxt[0]
            shift = np.zeros(2)
            shift[ax] = whole_periods(loop[-1].end - runs[j][0].start)
            loop += [e.shifted(shift) for e in runs[j]]
            left.remove(j)
        loops.append((loop, round(float(loop[-1].end[ax] - loop[0].start[ax]) / period)))
    rims = {w: lp for lp, w in loops if w != 0}
    if len(loops) - len([1 for _, w in loops if w == 0]) != 2 or set(rims) != {-1, 1}:
        return None
    new_holes = [lp for lp, w in loops if w == 0]
    features = [np.concatenate([e.uv[:, ax] for e in lp]) for lp in new_holes + list(holes)]
    for rim in rims.values():
        kinks = _turns(rim, surface) > _KINK
        features.append(np.array([e.start[ax] for e, k in zip(rim, kinks) if k]))
    xs = np.sort(np.concatenate(features + [np.zeros(0)]) % period)
    if xs.size == 0:
        return None
    if len(pairs) == 1:
        x_old = float(np.mean(outer[a].uv[:, ax])) % period
        if np.abs((xs - x_old + 0.5 * period) % period - 0.5 * period).min() > 1e-6 * period:
            return None  # only the rims touch the seam there: it stays
    gaps = np.diff(np.concatenate([xs, [xs[0] + period]]))
    for g in np.argsort(-gaps, kind="stable"):
        lo, width = xs[g], gaps[g]
        mid = lo + 0.5 * width
        verts = [e.start[ax] for rim in rims.values() for e in rim]
        near = sorted({float(lo + (v - lo) % period) for v in verts if abs((v - lo) % period - 0.5 * width) <= 0.25 * width},
                      key=lambda v: (-sum(abs(((u - v + 0.5 * period) % period) - 0.5 * period) <= 1e-9 * period
                                          for u in verts), abs(v - mid)))
        for c in near + [mid] + [lo + f * width for f in (0.35, 0.65, 0.2, 0.8)]:
            split = {w: _cut_rim(rim, ax, c, period, surface) for w, rim in rims.items()}
            if any(r is None for r in split.values()):
                continue
            plus, minus = split[1], split[-1]
            p0, p1 = plus[-1].end, minus[0].start
            if np.linalg.norm(p1 - p0) <= 1e-6 * span:
                continue
            up = _line_edge(p0, p1, surface)
            down = _line_edge(minus[-1].end, plus[0].start, surface)
            new = plus + [up] + minus + [down]
            return [new] + new_holes + list(holes), [(len(plus), len(new) - 1)]
    return None


def _turns(loop: list[OccEdge], surface: FaceSurface) -> np.ndarray:
    """(n,) float: the angle between the 3-D tangents meeting at the start of each
    edge (the previous edge's end tangent and this one's start tangent), radians."""
    t_in, t_out = np.empty((len(loop), 3)), np.empty((len(loop), 3))
    for k, e in enumerate(loop):
        t0, t1 = e.t[0], e.t[-1]
        h = 1e-5 * (t1 - t0)
        p = surface.evaluate(e.curve(np.array([t0, t0 + h, t1 - h, t1])) + e.shift)
        t_out[k], t_in[k] = p[1] - p[0], p[3] - p[2]
    prev = np.roll(t_in, 1, axis=0)
    cos = np.einsum("ij,ij->i", prev, t_out) / np.maximum(
        np.linalg.norm(prev, axis=1) * np.linalg.norm(t_out, axis=1), 1e-300)
    return np.arccos(np.clip(cos, -1.0, 1.0))


def _cut_rim(rim: list[OccEdge], ax: int, c: float, period: float, surface: FaceSurface) -> list[OccEdge] | None:
    """The rim opened where it crosses x = c (mod P), split there, and shifted to start
    at x = c (running towards +x) or at c + P (towards -x); None unless it crosses
    that line exactly once."""
    x = np.concatenate([e.uv[:-1, ax] for e in rim] + [rim[-1].uv[-1:, ax]])
    owner = np.concatenate([np.full(len(e.uv) - 1, k) for k, e in enumerate(rim)] + [[len(rim) - 1]])
    local = np.concatenate([np.arange(len(e.uv) - 1) for e in rim] + [[len(rim[-1].uv) - 1]])
    hits = []
    for k in range(math.floor((x.min() - c) / period), math.ceil((x.max() - c) / period) + 1):
        f = x - (c + k * period) >= 0
        hits += [(i, k) for i in np.flatnonzero(f[1:] != f[:-1])]
    if len(hits) != 1:
        return None
    i, k = hits[0]
    line = c + k * period
    e_at, j = int(owner[i]), int(local[i])
    e = rim[e_at]
    tol = 1e-9 * period
    if abs(e.uv[j + 1, ax] - line) <= tol and j + 1 == len(e.uv) - 1:
        first, pieces = e_at + 1, []  # at the vertex after edge e_at
    elif abs(e.uv[j, ax] - line) <= tol and j == 0:
        first, pieces = e_at, []  # at the vertex before it
    else:
        from scipy.optimize import brentq

        g = lambda t: float(e.curve(np.array([t]))[0, ax] + e.shift[ax] - line)  # noqa: E731
        ta, tb = float(e.t[j]), float(e.t[j + 1])
        t_star = ta if g(ta) == 0.0 else (tb if g(tb) == 0.0 else brentq(g, ta, tb, xtol=1e-14 * abs(tb - ta) + 1e-300))
        head = _arc_table(e.curve, float(e.t[0]), t_star, surface)
        tail = _arc_table(e.curve, t_star, float(e.t[-1]), surface)
        if e.degenerate:
            # a collapsed rim (a cone's apex) is split where the line crosses it in
            # (u, v): both pieces collapsed, no length
            pieces = [OccEdge(e.edge, e.curve, t, uv + e.shift, np.zeros_like(s), e.shift, True, False)
                      for t, uv, s in (head, tail)]
            first = e_at
        elif head[2][-1] <= _ZERO * surface.size:
            first, pieces = e_at, []
        elif tail[2][-1] <= _ZERO * surface.size:
            first, pieces = e_at + 1, []
        else:
            pieces = [OccEdge(e.edge, e.curve, t, uv + e.shift, s, e.shift, False, False) for t, uv, s in (head, tail)]
            first = e_at
    if pieces:
        out = [pieces[1]] + rim[first + 1:] + rim[:first] + [pieces[0]]
        wrap = first + 1
    else:
        out = rim[first:] + rim[:first]
        wrap = first
    # the edges that were before the cut come after it, one period on
    winding = round(float(rim[-1].end[ax] - rim[0].start[ax]) / period)
    shift = np.zeros(2)
    shift[ax] = winding * period
    n_after = len(rim) - wrap + (1 if pieces else 0)
    out = out[:n_after] + [e.shifted(shift) for e in out[n_after:]]
    start = np.zeros(2)
    start[ax] = (c if winding > 0 else c + period) - out[0].start[ax]
    start[ax] = period * round(start[ax] / period)
    return [e.shifted(start) for e in out] if start[ax] else out


def _line_edge(p0: np.ndarray, p1: np.ndarray, surface: FaceSurface) -> OccEdge:
    """A straight line in (u, v) from p0 to p1 as a loop edge of no CAD edge (a seam's side)."""
    p0, p1 = np.array(p0, dtype=np.float64), np.array(p1, dtype=np.float64)

    def curve(t: np.ndarray) -> np.ndarray:
        return p0 + np.asarray(t, dtype=np.float64)[:, None] * (p1 - p0)

    t, uv, s = _arc_table(curve, 0.0, 1.0, surface)
    return OccEdge(None, curve, t, uv, s, np.zeros(2), False, True)


def _interior_angles(loop: list[OccEdge], surface: FaceSurface, scale: np.ndarray, *, outer: bool) -> np.ndarray:
    """Interior angle at the start of each edge, on the face's side, on the surface.

    The face lies inside the outer loop's (u, v) polygon and outside each hole's: it
    is on the left of a loop's direction in (u, v) when the outer loop runs
    counter-clockwise there or a hole clockwise. The turning between the 3-D tangents
    about S_u x S_v, taken to the face's side, gives the interior angle pi - turning.
    At either end of a collapsed edge (a pole, where the surface has no tangent plane)
    the angle is the decomposition plane's (``uv * scale``): that of the blocks'
    corners there, in the parameter space where they are gridded.
    """
    uv = np.concatenate([e.uv[:-1] for e in loop])
    x, y = uv[:, 0], uv[:, 1]
    area = 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))
    left = (area > 0) == outer
    n = len(loop)
    # each edge's (u, v) at its ends and a step in from them
    ends = np.stack([e.curve(np.array([e.t[0], e.t[0] + 1e-5 * (e.t[-1] - e.t[0]),
                                       e.t[-1] - 1e-5 * (e.t[-1] - e.t[0]), e.t[-1]])) + e.shift for e in loop])
    p = surface.evaluate(ends.reshape(-1, 2)).reshape(n, 4, 3)
    t_out, t_in = p[:, 1] - p[:, 0], p[:, 3] - p[:, 2]
    prev = np.roll(t_in, 1, axis=0)
    d = surface.derivatives(np.array([e.start for e in loop]), order=1)
    normal = np.cross(d[:, 1, 0], d[:, 0, 1])
    sin = np.einsum("ij,ij->i", np.cross(prev, t_out), normal) / np.maximum(np.linalg.norm(normal, axis=1), 1e-300)
    cos = np.einsum("ij,ij->i", prev, t_out)
    turning = np.arctan2(sin, cos)
    pole = np.array([e.degenerate for e in loop])
    pole = pole | np.roll(pole, 1)  # the vertices at either end of a collapsed edge
    if pole.any():
        q = ends * scale
        out_p, prev_p = q[:, 1] - q[:, 0], np.roll(q[:, 3] - q[:, 2], 1, axis=0)
        plane = np.arctan2(prev_p[:, 0] * out_p[:, 1] - prev_p[:, 1] * out_p[:, 0],
                           np.einsum("ij,ij->i", prev_p, out_p))
        turning = np.where(pole, plane, turning)  # a turn in (u, v) turns about S_u x S_v alike
    if not left:
        turning = -turning
    if n == 1 and np.linalg.norm(prev[0]) > 0:
        turning[:] = 0.0  # one closed edge: smooth where it closes (a circle)
    return np.clip(math.pi - turning, _ANGLE_MARGIN, 2 * math.pi - _ANGLE_MARGIN)


# -- the plan and the blocks ---------------------------------------------------------------


def spacing_for_shape(records: FaceRecords, shape: tuple[int, int]) -> float:
    """The spacing a ``shape`` asks of a decomposed face: the outer loop's 3-D length
    over ``2 * ((nl - 1) + (nm - 1))``, the intervals around a one-block grid of that
    shape, so that the face's boundary gets about the same number of points."""
    nl, nm = shape
    return records.perimeter / (2.0 * ((nl - 1) + (nm - 1)))


def plan_decomposition(records: FaceRecords, shape: tuple[int, int] | None, *, ring: float | None = 0.35,
                       method: str = "auto", spacing: float | None = None,
                       fixed: Mapping[int, int] | None = None) -> dc.Decomposition:
    """The face's decomposition for a grid ``shape`` (see :func:`spacing_for_shape`),
    or for a ``spacing`` with the counts of some edges ``fixed`` (a face of a
    conformal shell: its edges' counts are the shell's); ``ring`` and ``method`` as
    for :func:`nurbsgrid.decompose.decompose`.

    Raises
    ------
    FaceError
        The loops cannot be decomposed, or a seam's two occurrences got different
        points.
    """
    try:
        if spacing is None:
            spacing = spacing_for_shape(records, shape)
        dec = dc.decompose(records.loops, spacing=spacing, ring=ring, method=method, fixed=fixed,
                           equal=records.seams)
    except FaceError as exc:
        why = " ".join(str(exc).split())  # one line (numpy prints arrays over several)
        prefix = f"face {records.loops.name!r}: "
        why = why[len(prefix):] if why.startswith(prefix) else why
        raise FaceError(f"{records.name}: cannot be decomposed: {why}") from None
    for a, b in records.seams:
        pa, pb = dec.edge_params[a], dec.edge_params[b]
        if len(pa) != len(pb):
            raise FaceError(f"{records.name}: its decomposition ({dec.method}) gives the two sides of its seam "
                            f"{len(pa) - 1} and {len(pb) - 1} intervals: going round the surface, the steps of its "
                            "boundary (a thread's run-out) do not cancel, so no block lattice closes around it")
        if np.abs(pa - (1.0 - pb[::-1])).max() > 1e-9:
            raise FaceError(f"{records.name}: its decomposition ({dec.method}) puts different points on the two "
                            "sides of its seam")
    return dec


def cusp(records: FaceRecords, below: float = math.radians(10.0)) -> str | None:
    """The sharpest vertex of a face's outer loop, said in a few words, when its
    interior angle is below ``below`` (a thread's run-out tapering to a point: no
    4-sided block's corner fits it); None otherwise."""
    a = records.loops.loops[0].angles
    k = int(np.argmin(a))
    if a[k] >= below:
        return None
    return f"its outer loop narrows to a cusp of {math.degrees(a[k]):.1f} degrees at vertex {k}"


def surface_fold(records: FaceRecords, samples: int = 81) -> str | None:
    """Where a face's surface turns over on itself, said in a few words; None if it
    does not.

    The surface's unit normal S_u x S_v is sampled on a ``samples`` x ``samples``
    lattice of the face's (u, v) box; two neighbouring samples inside the face whose
    normals point more than 120 degrees apart straddle a fold of the surface itself
    (it runs back over itself there), which grids that cross it cannot avoid.
    """
    outer = records.to_uv(records.loops.loops[0].polyline())
    lo, hi = outer.min(axis=0), outer.max(axis=0)
    u, v = np.meshgrid(np.linspace(lo[0], hi[0], samples), np.linspace(lo[1], hi[1], samples), indexing="ij")
    uv = np.stack([u, v], axis=-1).reshape(-1, 2)
    inside = dc.inside_face(records.loops, records.to_plane(uv)).reshape(samples, samples)
    d = records.surface.derivatives(uv, order=1)
    n = np.cross(d[:, 1, 0], d[:, 0, 1])
    size = np.linalg.norm(n, axis=1)
    # near a pole (S_u x S_v about 0) the normal's direction is not the surface's
    inside &= (size > 1e-2 * np.median(size[inside.reshape(-1)] if inside.any() else size)).reshape(samples, samples)
    n = (n / np.maximum(size[:, None], 1e-300)).reshape(samples, samples, 3)
    turned = np.zeros((samples, samples), dtype=bool)
    for axis in (0, 1):
        a = [slice(None)] * 2
        b = [slice(None)] * 2
        a[axis], b[axis] = slice(1, None), slice(None, -1)
        dot = np.einsum("ijk,ijk->ij", n[tuple(a)], n[tuple(b)])
        both = inside[tuple(a)] & inside[tuple(b)]
        hit = both & (dot < -0.5)
        turned[tuple(a)] |= hit
        turned[tuple(b)] |= hit
    if not turned.any():
        return None
    where = uv.reshape(samples, samples, 2)[turned]
    return (f"its surface turns over on itself inside the face (its normal reverses across a fold near "
            f"(u, v) = ({where[:, 0].mean():.4g}, {where[:, 1].mean():.4g})): grids that cross it fold")


@dataclass(frozen=True, eq=False)
class BlockBackground:
    """One block of a decomposed face: its background and its sides' shared points.

    The sides run around the block as :class:`nurbsgrid.mesh.BlockSides` and a
    background's boundary do: ``lines[0]`` along j = 0 (i increasing), ``lines[1]``
    along i = ni - 1 (j increasing), ``lines[2]`` back along j = nj - 1, ``lines[3]``
    back along i = 0; ``positions`` their normalized arc-length positions along the
    background's boundary lines; ``pieces`` the decomposition's pieces (edges and
    cuts) each line runs over, in the line's direction.
    """

    background: BackgroundGrid
    lines: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]
    positions: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]
    pieces: tuple[tuple[dc.Piece, ...], ...] = ()


def block_backgrounds(records: FaceRecords, dec: dc.Decomposition, *, name: str | None = None,
                      samples: int = 33,
                      shared: Mapping[int, tuple[np.ndarray, np.ndarray]] | None = None) -> list[BlockBackground]:
    """The background and shared side points of each block of ``dec``.

    Parameters
    ----------
    records : FaceRecords
    dec : Decomposition
        Of ``records.loops``.
    name : str, optional
        Block names are ``f"{name}.{b}"`` (default the face's name).
    samples : int
        A block's background has at least this many samples a direction (each grid
        interval split alike, at least in two).
    shared : mapping of edge id to ((count + 1, 3) float, (count + 1,) float), optional
        Points of edges, in loop direction, and their fractions of the edge's 3-D arc
        length, taken instead of the decomposition's (the points a conformal shell
        shares with the faces beside them). The cuts that end on those edges are
        moved with their feet, by a shift that fades linearly along the cut.

    Returns
    -------
    list of BlockBackground
        In the order of ``dec.blocks``; a block's grid normal d/di x d/dj points along
        the face's outward normal.
    """
    label = name or records.name
    surface = records.surface
    # every point computed once: (uv, xyz) per edge and per cut
    edge_uv = {e_id: _edge_uv(records.edges[e_id], f) for e_id, f in dec.edge_params.items()}
    cut_points = _cuts_on_nodes(records, dec, edge_uv)
    if shared:
        edge_uv, cut_points = _move_to_shared(records, dec, shared, label, cut_points, edge_uv)
    params = {e_id: np.asarray(shared[e_id][1], dtype=np.float64) if e_id in (shared or {}) else f
              for e_id, f in dec.edge_params.items()}
    uv_of: dict[tuple[str, Hashable], np.ndarray] = {}
    # the shared points are final: first, so that the ends of the face's own lines
    # (a new seam's) take theirs, not the other way round
    for e_id in sorted(params, key=lambda e: e not in (shared or {})):
        uv_of[("edge", e_id)] = edge_uv[e_id]
    for cut in dec.cuts:
        uv_of[("cut", cut.id)] = records.to_uv(cut_points[cut.id])
    for k, pole in enumerate(dec.poles):
        uv_of[("pole", k)] = records.to_uv(pole)
    xyz_of = {key: surface.evaluate(uv) for key, uv in uv_of.items()}
    for e_id, (xyz, _) in (shared or {}).items():
        xyz_of[("edge", e_id)] = np.array(xyz, dtype=np.float64)
    for a, b in records.seams:
        xyz_of[("edge", b)] = xyz_of[("edge", a)][::-1].copy()
    _unify_ends(records, uv_of, xyz_of)
    for k in range(len(dec.poles)):
        # a collapsed side is one point: the vertex its ends met, bitwise
        uv_of[("pole", k)][:] = uv_of[("pole", k)][0]
        xyz_of[("pole", k)][:] = xyz_of[("pole", k)][0]
    near = 1e-9 * surface.size
    for e_id in params:
        if records.edges[e_id].degenerate:
            # a collapsed edge is one point too (its (u, v) runs along its pcurve), and
            # so is every end that meets it
            pole = xyz_of[("edge", e_id)][0].copy()
            for x in xyz_of.values():
                for end in (0, -1):
                    if np.linalg.norm(x[end] - pole) <= near:
                        x[end] = pole
            xyz_of[("edge", e_id)][:] = pole

    out = []
    outward = -1.0 if surface.reversed else 1.0
    for k, blk in enumerate(dec.blocks):
        ni, nj = blk.counts
        ri = max(2, math.ceil((samples - 1) / ni))
        rj = max(2, math.ceil((samples - 1) / nj))
        runs_uv, runs_xyz, fine = [], [], []
        for s, side in enumerate(blk.sides):
            r = ri if s % 2 == 0 else rj
            uvs, xyzs, fines = [], [], []
            for p in side:
                uvs.append(_piece(uv_of, p))
                xyzs.append(_piece(xyz_of, p))
                fines.append(_fine_piece(records, params, p, uv_of, r))
            runs_uv.append(_concat(uvs))
            runs_xyz.append(_concat(xyzs))
            fine.append(_concat(fines))
        # the block's corners are its first side's ends (bitwise, from the unified ends)
        bottom, right, top, left = fine[0], fine[1], fine[2][::-1], fine[3][::-1]
        uv = dc.coons(left, right, bottom, top)
        points = surface.evaluate(uv)
        lines = list(runs_xyz)
        pieces = [tuple(side) for side in blk.sides]
        # the background's boundary at the grid points is the shared points themselves
        rs = (ri, rj, ri, rj)
        views = (points[:, 0], points[-1, :], points[::-1, -1], points[0, ::-1])
        for s in range(4):
            views[s][:: rs[s]] = lines[s]
        if _area_sign(uv) * outward < 0:
            # the face's outward normal is -(S_u x S_v): reverse j
            uv, points = uv[:, ::-1].copy(), points[:, ::-1].copy()
            lines = [lines[2][::-1], lines[1][::-1], lines[0][::-1], lines[3][::-1]]
            back = [tuple(dc.Piece(p.kind, p.id, p.stop, p.start) for p in reversed(side)) for side in pieces]
            pieces = [back[2], back[1], back[0], back[3]]
            rs = (ri, rj, ri, rj)
        bg = BackgroundGrid(points, uv, surface, name=f"{label}.{k}")
        positions = []
        bviews = (points[:, 0], points[-1, :], points[::-1, -1], points[0, ::-1])
        for s in range(4):
            arc = _cumulative(bviews[s])
            if arc[-1] <= 0:
                positions.append(np.linspace(0.0, 1.0, len(lines[s])))
            else:
                t = arc[:: rs[s]] / arc[-1]
                t[0], t[-1] = 0.0, 1.0
                positions.append(t)
        out.append(BlockBackground(bg, tuple(lines), tuple(positions), tuple(pieces)))
    return out


def _fade(pts: np.ndarray, start: np.ndarray, end: np.ndarray) -> np.ndarray:
    """A cut's points with its ends moved by ``start`` and ``end``, the shift fading
    linearly along it by chord length (so that each end's move leaves the other)."""
    chord = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(pts, axis=0), axis=1))])
    w = chord / (chord[-1] if chord[-1] > 0 else 1.0)
    return pts + (1.0 - w)[:, None] * start + w[:, None] * end


def _cuts_on_nodes(records: FaceRecords, dec: dc.Decomposition,
                   edge_uv: Mapping[Hashable, np.ndarray]) -> dict[int, np.ndarray]:
    """The cuts' points, each end that meets an edge's node put on that node where
    the pcurve has it. The decomposition puts a node inside an edge (a polar spoke's
    foot, a bend) on the edge's polyline in the plane, which leaves a curved pcurve
    by up to its chords' sagitta: 3e-4 in 3-D on the Onshape skin's face 26, enough
    for the cut's end and the edge's node to be two points. An end is taken to meet
    a node within 2% of the node's shorter interval. ``edge_uv``: the (u, v) of each
    edge's nodes."""
    nodes, reach = [], []
    for e_id in dec.edge_params:
        q = records.to_plane(edge_uv[e_id])
        gaps = np.linalg.norm(np.diff(q, axis=0), axis=1)
        nodes.append(q)
        reach.append(0.02 * np.minimum(np.concatenate([[np.inf], gaps]), np.concatenate([gaps, [np.inf]])))
    nodes_all, reach_all = np.concatenate(nodes), np.concatenate(reach)
    out = {}
    for cut in dec.cuts:
        pts = np.array(cut.points, dtype=np.float64)
        moves = []
        for end in (0, -1):
            d = np.linalg.norm(nodes_all - pts[end], axis=1)
            k = int(np.argmin(d))
            moves.append(nodes_all[k] - pts[end] if d[k] <= reach_all[k] else np.zeros(2))
        out[cut.id] = _fade(pts, *moves)
    return out


def _move_to_shared(records: FaceRecords, dec: dc.Decomposition, shared, label: str,
                    cut_points: Mapping[int, np.ndarray], edge_uv: Mapping[Hashable, np.ndarray]):
    """The (u, v) of every edge's points (``edge_uv``: the decomposition's), those of
    the shared points instead, and the cuts (``cut_points``) with their feet moved
    from the decomposition's nodes to those points (the shift fading linearly along
    the cut, by chord length, so the cut's other end stays)."""
    moved_uv = dict(edge_uv)
    moves = []  # (old node, new node) in the plane
    for e_id, (xyz, fractions) in shared.items():
        old = dec.edge_params[e_id]
        if len(fractions) != len(old):
            raise FaceError(f"{label}: edge {e_id} has {len(fractions)} shared points, its decomposition {len(old)}")
        moved_uv[e_id] = _edge_uv(records.edges[e_id], np.asarray(fractions, dtype=np.float64))
        moves.append((records.to_plane(edge_uv[e_id]), records.to_plane(moved_uv[e_id])))
    old_nodes = np.concatenate([m[0] for m in moves]) if moves else np.empty((0, 2))
    new_nodes = np.concatenate([m[1] for m in moves]) if moves else np.empty((0, 2))
    extent = max(float(np.ptp(np.concatenate([e.points for e in records.loops.edges]), axis=0).max()), 1e-300)
    moved = {}
    for cut in dec.cuts:
        pts = np.array(cut_points[cut.id], dtype=np.float64)
        ends = []
        for end in (0, -1):
            shift = np.zeros(2)
            if len(old_nodes):
                d = np.linalg.norm(old_nodes - pts[end], axis=1)
                k = int(np.argmin(d))
                if d[k] <= _NODE * extent:
                    shift = new_nodes[k] - old_nodes[k]
            ends.append(shift)
        moved[cut.id] = _fade(pts, *ends)
    return moved_uv, moved


def _edge_uv(e: OccEdge, fractions: np.ndarray) -> np.ndarray:
    """(n, 2): (u, v) on the pcurve at fractions of the edge's 3-D length.

    Unlike ``LoopEdge.at``, a stretch of the pcurve where the 3-D arc length stands
    still (a collapsed trailing edge at a section's end) is read at its first
    parameter, and the ends at the pcurve's own ends, so that the edge's first and
    last points are its vertices in (u, v) too. A collapsed edge (no length) is read
    at those fractions of its pcurve's parameter range, as its record's points are.
    """
    f = np.asarray(fractions, dtype=np.float64)
    if e.degenerate:
        return e.curve(e.t[0] + f * (e.t[-1] - e.t[0])) + e.shift
    keep = _increasing(e.s)
    t = np.interp(f * e.length, e.s[keep], e.t[keep])
    return e.curve(t) + e.shift


def _piece(arrays, p: dc.Piece) -> np.ndarray:
    pts = arrays[(p.kind, p.id)]
    if p.stop >= p.start:
        return pts[p.start : p.stop + 1]
    return pts[p.stop : p.start + 1][::-1]


def _fine_piece(records: FaceRecords, params: Mapping[Hashable, np.ndarray], p: dc.Piece, uv_of, r: int) -> np.ndarray:
    """(count * r + 1, 2): the piece's (u, v) with each interval split in r, along the
    pcurve (equal steps of arc length) for an edge, straight in (u, v) for a cut; the
    grid points themselves are every r-th sample, the shared (u, v) exactly."""
    nodes = _piece(uv_of, p)
    f = np.arange(1, r) / r
    if p.kind == "edge":
        e = records.edges[p.id]
        par = params[p.id]
        par = par[p.start : p.stop + 1] if p.stop >= p.start else par[p.stop : p.start + 1][::-1]
        mid = par[:-1, None] + f[None] * np.diff(par)[:, None]
        inner = _edge_uv(e, mid.reshape(-1)).reshape(len(par) - 1, r - 1, 2)
    else:
        inner = nodes[:-1, None] + f[None, :, None] * np.diff(nodes, axis=0)[:, None]
    out = np.concatenate([nodes[:-1, None], inner], axis=1).reshape(-1, 2)
    return np.concatenate([out, nodes[-1:]])


def _concat(runs: list[np.ndarray]) -> np.ndarray:
    return np.concatenate([runs[0]] + [q[1:] for q in runs[1:]])


def _area_sign(uv: np.ndarray) -> float:
    ring = np.concatenate([uv[:-1, 0], uv[-1, :-1], uv[:0:-1, -1], uv[0, :0:-1]])
    x, y = ring[:, 0], ring[:, 1]
    return float(np.sign(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y)))


def _unify_ends(records: FaceRecords, uv_of: dict, xyz_of: dict) -> None:
    """Make the ends of every edge and cut the same point as the one they meet: a
    vertex (the earlier edge's end), a cut's end on an edge's or another cut's point,
    a seam's vertex on both sides of the seam.

    Arrays are taken in order, edges first; an end takes the 3-D point of the first
    point within 1e-9 of the surface's size (or at its (u, v)) that is final already:
    any point of an earlier array, or an inner point (never changed) of a later one
    (a collapsed array's, a pole's, are all its one point: ends, changed too);
    and its (u, v) too where the two are the same in the plane (not across a seam).
    """
    keys = list(uv_of)
    plane = [records.to_plane(uv_of[k]) for k in keys]
    allp = np.concatenate(plane)
    allx = np.concatenate([xyz_of[k] for k in keys])
    tol = _NODE * max(float(np.ptp(allp, axis=0).max()), 1e-300)
    collapsed = [k for k in keys if k[0] == "pole" or (k[0] == "edge" and records.edges[k[1]].degenerate)]
    tol3 = 1e-9 * records.surface.size + 1e-3 * float(
        min(np.linalg.norm(np.diff(xyz_of[k], axis=0), axis=1).min() for k in keys if k not in collapsed))
    which = np.concatenate([np.full(len(p), n) for n, p in enumerate(plane)])
    index = np.concatenate([np.arange(len(p)) for p in plane])
    last = np.concatenate([np.full(len(p), len(p) - 1) for p in plane])
    # a collapsed array's inner points are its one point, an end like the others
    flat = np.concatenate([np.full(len(p), keys[n] in collapsed) for n, p in enumerate(plane)])
    is_end = (index == 0) | (index == last) | flat
    for n, key in enumerate(keys):
        x = xyz_of[key]
        if np.linalg.norm(x[-1] - x[0]) <= tol3 and np.linalg.norm(plane[n][-1] - plane[n][0]) <= tol:
            x[-1] = x[0]  # a closed edge
            uv_of[key][-1] = uv_of[key][0]
        for end in (0, len(plane[n]) - 1):
            d = np.linalg.norm(allx - x[end], axis=1)
            # the same 3-D point, or the same (u, v): a cut's foot on an edge's node,
            # whose shared point lies off the surface by up to the edge's tolerance
            same = (d <= tol3) | (np.linalg.norm(allp - plane[n][end], axis=1) <= tol)
            ok = same & (which != n) & ((which < n) | ~is_end)
            hit = np.flatnonzero(ok)
            if hit.size:
                m = int(hit[0])
                k2, i2 = keys[which[m]], int(index[m])
                x[end] = xyz_of[k2][i2]
                if np.linalg.norm(plane[n][end] - allp[m]) <= tol:
                    uv_of[key][end] = uv_of[k2][i2]
            allx[np.flatnonzero((which == n) & (index == end))] = x[end]


def describe_decomposition(face: Any, shape: tuple[int, int] = (41, 41), *, name: str | None = None) -> str:
    """One line on how shape mode would cut a face into blocks for a grid ``shape``
    (for ``nurbsgrid info``).

    Faces with holes and caps are decomposed at once; other faces are gridded as one
    block first and decomposed as said when that fails (or, with more than four real
    corners or as a cap of two corners, when the blocks are less skewed). E.g.
    ``"decomposed (2 holes): submap+holes,
    22 blocks (7x33, 13x14, ...), 37 cuts"``, ``"one block; else submap, 2 blocks
    (41x21, 21x21), 1 cut"``, or ``"one block; not decomposable: <reason>"``.
    """
    try:
        records = face_records(face, name=name)
    except GridError as exc:
        return f"one block; not decomposable: {exc}"
    holes = records.holes
    outer = records.loops.loops[0]
    if holes:
        when = f"decomposed ({holes} hole{'s' if holes > 1 else ''})"
    elif len(outer.edges) <= 3 and records.real_corners() == 0 and not records.seams:
        when = "decomposed (a cap)"
    elif records.real_corners() > 4 or (len(outer.edges) <= 3 and records.real_corners() == 2
                                        and not records.seams):
        when = "one block, or if less skewed (or it fails)"
    else:
        when = "one block; else"
    try:
        dec = plan_decomposition(records, shape)
    except GridError as exc:
        if when.startswith("one block"):
            return f"one block; not decomposable: {exc}"
        return f"{when}, but not decomposable: {exc}"
    sizes = ", ".join(f"{a}x{b}" for a, b in (blk.shape for blk in dec.blocks[:6]))
    more = ", ..." if len(dec.blocks) > 6 else ""
    n, c = len(dec.blocks), len(dec.cuts)
    sep = " " if when.endswith(("else", "fails)")) else ": "
    return (f"{when}{sep}{dec.method}, {n} block{'s' if n != 1 else ''} ({sizes}{more}), "
            f"{c} cut{'s' if c != 1 else ''}")
