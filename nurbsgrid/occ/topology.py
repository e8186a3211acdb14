"""The boundary of a CAD face as the sampler sees it.

A face's outer wire becomes one loop of edges in the face's native (u, v): each edge
keeps its pcurve, shifted by whole periods where the surface is periodic so that the
loop is continuous, and a table of 3-D arc length along it. The loop's vertices get a
signed turning angle (positive where the outline turns left about the face's normal,
as at the corners of a convex face), and the four sides of a structured grid are
chosen on it: corners at sharp vertices, collapsed sides (poles) at degenerate edges
or at vertices where the outline turns by about 180 degrees (2- and 3-edge outlines,
cusps), and the two occurrences of a seam edge as opposite sides of a wrap-around
grid.

A vertex ``k`` of a loop is the start of its edge ``k``; a side from corner ``a`` to
corner ``b`` is the chain of edges ``a, a + 1, ..., b - 1`` (cyclically). Two equal
consecutive corners make an empty side: a side collapsed to the vertex (a pole).
Degenerate edges of zero parametric length (left by some exporters between two
edges) are dropped before vertices are counted.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from typing import Any, Callable, Sequence

import numpy as np
from OCP.BRep import BRep_Tool
from OCP.BRepAdaptor import BRepAdaptor_Curve2d
from OCP.BRepTools import BRepTools_WireExplorer
from OCP.TopAbs import TopAbs_EDGE, TopAbs_REVERSED, TopAbs_WIRE
from OCP.TopExp import TopExp_Explorer
from OCP.TopoDS import TopoDS

from ..errors import FaceError, InputError
from ..parameter_space import cross3, norm3, segment_lengths
from .surface import ABSURD, FaceSurface, curve_evaluator

__all__ = [
    "LoopEdge", "Side", "FaceLoop", "GridLayout", "face_loop", "split_loop", "grid_layout",
    "alternative_layouts", "corner_angles", "face_label", "face_surface", "arc_tables", "pcurve_values", "SHARP",
]

# Dense samples per edge for its arc-length table (twice this after refinement).
_TABLE = 65
# Relative size below which a length, an area or a parametric span counts as zero.
_ZERO = 1e-9
# A degenerate edge spanning less than this fraction of the loop's (u, v) extent is a
# sliver left by an exporter at a vertex, not a collapsed side: it is dropped.
_SLIVER = 1e-4
# A gap between consecutive pcurves larger than this fraction of the loop's extent
# is a broken wire.
_GAP = 1e-3
# Penalty for a corner choice that hides a collapsed edge inside a longer side.
_HIDDEN_POLE = 100.0
# Weight of the balance of opposite sides' lengths against the turning terms.
_BALANCE = 0.05
#: A vertex turning by at least this much is a sharp corner.
SHARP = math.radians(30.0)
# A vertex turning by at least this much is a cusp, where a side may collapse.
_CUSP = math.radians(160.0)
# Above this many vertices, only the sharpest ones are tried as corners.
_CANDIDATES = 14


def face_label(name: str | None) -> str:
    """The name messages give a face: its own, or ``"face"``."""
    return name if name else "face"


# -- one edge ------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class LoopEdge:
    """One edge of a face's outer loop, in loop order.

    Attributes
    ----------
    edge : OCP TopoDS_Edge or None
        The edge as it appears in the wire (its orientation is the loop's direction);
        None for a side of the natural boundary of a face without edges.
    curve : callable
        ``curve(t (n,) float) -> (n, 2) float``: the unshifted pcurve (native u, v).
    t : (k,) float
        Curve parameters of the arc-length table, in loop direction.
    uv : (k, 2) float
        Native (u, v) at ``t``, shifted by ``shift``.
    s : (k,) float
        Cumulative 3-D arc length at ``t``, from 0 to ``length``.
    shift : (2,) float
        Whole periods added to the pcurve to join the loop.
    degenerate : bool
        A collapsed edge (``BRep_Tool.Degenerated_s``, or a natural boundary line of
        zero length): one point in space, a segment in (u, v).
    seam : bool
        A seam edge (``BRep_Tool.IsClosed_s(edge, face)``): it appears twice in the
        loop, once on each side of the seam.
    """

    edge: Any
    curve: Callable[[np.ndarray], np.ndarray]
    t: np.ndarray
    uv: np.ndarray
    s: np.ndarray
    shift: np.ndarray
    degenerate: bool
    seam: bool

    @property
    def length(self) -> float:
        """3-D length (0 for a degenerate edge)."""
        return float(self.s[-1])

    @property
    def start(self) -> np.ndarray:
        """(2,) float: (u, v) where the edge starts, in loop direction."""
        return self.uv[0]

    @property
    def end(self) -> np.ndarray:
        """(2,) float: (u, v) where the edge ends, in loop direction."""
        return self.uv[-1]

    def at(self, s: np.ndarray) -> np.ndarray:
        """(u, v) at arc lengths ``s`` (n,) from the edge's start: (n, 2) float.

        The points lie exactly on the pcurve; on a degenerate edge, ``s`` is read as
        a fraction of the parameter range (there is no arc length).
        """
        s = np.asarray(s, dtype=np.float64)
        if self.degenerate or self.length <= 0.0:
            t = self.t[0] + np.clip(s, 0.0, 1.0) * (self.t[-1] - self.t[0])
        else:
            t = np.interp(s, self.s, self.t)
        return self.curve(t) + self.shift

    def shifted(self, shift: np.ndarray) -> LoopEdge:
        """The same edge with ``shift`` added to its (u, v)."""
        shift = np.asarray(shift, dtype=np.float64)
        return LoopEdge(
            self.edge, self.curve, self.t, self.uv + shift, self.s, self.shift + shift,
            self.degenerate, self.seam,
        )


def _pcurve(edge, face) -> tuple[Callable[[np.ndarray], np.ndarray], float, float]:
    """The edge's pcurve on the face as a function of arrays, and its loop-direction range."""
    c2d = BRepAdaptor_Curve2d(edge, face)
    if c2d.Curve() is None:
        # OpenCASCADE dereferences the null curve (SIGSEGV) on evaluation
        raise ValueError("the edge has no pcurve on the face")
    first, last = c2d.FirstParameter(), c2d.LastParameter()
    curve = pcurve_values(c2d)
    if edge.Orientation() == TopAbs_REVERSED:
        first, last = last, first
    return curve, first, last


def pcurve_values(c2d) -> Callable[[np.ndarray], np.ndarray]:
    """(u, v) of a ``BRepAdaptor_Curve2d`` at an array of parameters, (n,) -> (n, 2).

    The pcurve is evaluated at once by :func:`~nurbsgrid.occ.surface.curve_evaluator`:
    lines and conics with OpenCASCADE's bits (ElCLib's formulas), B-splines and Bezier
    curves to rounding (``c2d.Value`` point by point cost 1.5 to 3 us a point, some 190
    thousand of them over the corpus); curves of other types point by point.
    """
    evaluator = curve_evaluator(c2d.Curve())

    def values(t: np.ndarray) -> np.ndarray:
        return evaluator.derivs(np.asarray(t, dtype=np.float64), 0)[:, 0]

    return values


def arc_tables(curves: Sequence[tuple[Callable, float, float]], surface: FaceSurface):
    """Parameters, (u, v) and cumulative 3-D arc length along curves on the surface:
    the arc-length tables of a face's edges, for its loop here and for its records
    (:func:`nurbsgrid.occ.loops.face_records`).

    Each table is refined once by placing a second set of parameters equidistant in
    the first pass's arc length, so that clustered parameterizations are resolved.

    Parameters
    ----------
    curves : sequence of (curve, t0, t1)

    Returns
    -------
    tables : list of (t, uv, s)
        Of the curves before the first whose evaluation raised (all of them if none).
    failure : (int, Exception) or None
        That curve's position and its exception.

    Notes
    -----
    The curves' points are evaluated on the surface together, in one call per pass
    (each point is its own parameter's, whatever else is evaluated with it; a call costs
    more than a point); a pass that raises is evaluated again curve by curve, to find
    whose. What the tables and the failure are does not depend on it: the same as
    making the tables one by one and stopping at the first that raises.
    """
    failure = None

    def each(items, work):
        # work(item) in order, up to the first that raises (which is then the failure:
        # the earliest curve, since the later ones were dropped)
        nonlocal failure
        done = []
        for k, item in enumerate(items):
            try:
                done.append(work(item))
            except Exception as exc:
                failure = (k, exc)
                break
        return done

    def evaluate(uvs):
        # the surface at every curve's (u, v) at once; curve by curve where that raises
        try:
            points = surface.evaluate(np.concatenate(uvs)) if uvs else np.empty((0, 3))
        except Exception:
            return each(uvs, surface.evaluate)
        return np.split(points, np.cumsum([len(uv) for uv in uvs])[:-1])

    def cumulative(lines):
        # the segment lengths of all lines at once (those across two lines dropped)
        if not lines:
            return []
        with np.errstate(all="ignore"):  # corrupt geometry overflows: callers check for it
            d = segment_lengths(np.concatenate(lines))
            sizes = [len(p) for p in lines]
            ends = np.cumsum(sizes)
            return [np.concatenate([[0.0], np.cumsum(d[b - n : b - 1])]) for n, b in zip(sizes, ends)]

    def first(item):
        curve, t0, t1 = item
        t = np.linspace(t0, t1, _TABLE)
        return t, curve(t)

    passes = each(curves, first)
    points = evaluate([uv for _, uv in passes])
    passes = passes[: len(points)]
    lengths = cumulative(points)
    def second(k):
        # a curve's second pass (all its parameters, its new (u, v), the order that
        # keeps each parameter once), or None where its first is kept
        (curve, t0, t1), (t, uv), s = curves[k], passes[k], lengths[k]
        if not (np.isfinite(s[-1]) and np.isfinite(uv).all()):
            return None  # the caller refuses it
        if not (s[-1] > 0.0 and t1 != t0):
            return None
        extra = np.interp(np.linspace(0.0, s[-1], _TABLE)[1:-1], s, t)
        both = np.concatenate([t, extra])
        key = (both - t0) / (t1 - t0)
        order = np.argsort(key, kind="stable")
        keep = np.concatenate([[True], np.diff(key[order]) > 0.0])
        # only the new parameters are evaluated
        return both, curve(extra), order[keep]

    refine = each(range(len(passes)), second)  # per curve: its second pass, or None
    more = [r for r in refine if r is not None]
    points_extra = evaluate([uv_extra for _, uv_extra, _ in more])
    # the curves up to the first whose extra points could not be evaluated
    if len(points_extra) < len(more):
        last = [k for k, r in enumerate(refine) if r is not None][len(points_extra)]
        failure = (last, failure[1])
        refine = refine[:last]
    lines, tables = [], []
    for k, r in enumerate(refine):
        if r is not None:
            lines.append(np.concatenate([points[k], points_extra[len(lines)]])[r[2]])
    refined = iter(cumulative(lines))
    for k, r in enumerate(refine):
        t, uv = passes[k]
        if r is None:
            tables.append((t, uv, lengths[k]))
        else:
            both, uv_extra, picked = r
            tables.append((both[picked], np.concatenate([uv, uv_extra])[picked], next(refined)))
    return tables, failure


def _iso_curve(uv0: np.ndarray, uv1: np.ndarray) -> Callable[[np.ndarray], np.ndarray]:
    def curve(t: np.ndarray) -> np.ndarray:
        t = np.asarray(t, dtype=np.float64)[:, None]
        return (1.0 - t) * uv0 + t * uv1

    return curve


# -- the loop -------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class FaceLoop:
    """A face's outer boundary as one loop of edges in native (u, v).

    Attributes
    ----------
    name : str
        The face's name, for messages.
    surface : FaceSurface
        The face's exact surface.
    edges : tuple of LoopEdge
        The loop, in the wire's order (for a face without edges: the four lines of
        its natural (u, v) bounds).
    natural : bool
        True for a face without edges, bounded by its surface's natural bounds.
    orientation : int
        +1 when the loop runs counter-clockwise in (u, v), -1 when clockwise.
    turning : (n,) float
        Signed turning angle at each vertex (radians, positive to the left about the
        normal the loop runs counter-clockwise around); NaN next to a degenerate edge.
    edge_turning : (n,) float
        Signed turning along each edge (geodesic, radians); 0 on degenerate edges.
    wires : int
        The number of wires of the face.
    dropped : int
        Degenerate edges of zero parametric length left out of the loop.
    """

    name: str
    surface: FaceSurface
    edges: tuple[LoopEdge, ...]
    natural: bool
    orientation: int
    turning: np.ndarray
    edge_turning: np.ndarray
    wires: int
    dropped: int

    @property
    def n(self) -> int:
        """Number of edges (and of vertices) of the loop."""
        return len(self.edges)

    def seam_pairs(self) -> list[tuple[int, int]]:
        """Loop positions ``(a, b)``, ``a < b``, of the two occurrences of each seam edge."""
        if self.natural:
            # The lines u = u1 and u = u0 (edges 1 and 3), or v = v0 and v = v1.
            return [(k, k + 2) for k in (1, 0) if self.edges[k].seam]
        pairs = []
        for a, b in itertools.combinations(range(self.n), 2):
            ea, eb = self.edges[a], self.edges[b]
            if ea.edge is None or eb.edge is None or ea.degenerate or eb.degenerate:
                continue
            if ea.seam and eb.seam and ea.edge.IsSame(eb.edge):
                pairs.append((a, b))
        return pairs


def face_loop(face: Any, surface: FaceSurface | None = None, *, name: str | None = None) -> FaceLoop:
    """Analyse a face's boundary.

    Parameters
    ----------
    face : cadquery.Face or OCP TopoDS_Face
    surface : FaceSurface, optional
        The face's exact surface, if already built.
    name : str, optional
        The face's name, used in messages (default ``"face"``).

    Returns
    -------
    FaceLoop

    Raises
    ------
    FaceError
        If the face has holes (more than one wire), collapses to a point, has
        unbounded (u, v), or a boundary that does not close in (u, v).
    """
    label = face_label(name)
    if surface is None:
        surface = face_surface(face, label)
    topo = surface.face
    wires = []
    ex = TopExp_Explorer(topo, TopAbs_WIRE)
    while ex.More():
        wires.append(TopoDS.Wire_s(ex.Current()))
        ex.Next()
    if len(wires) > 1:
        holes = len(wires) - 1
        raise FaceError(
            f"{label}: has {holes} hole{'s' if holes > 1 else ''} ({len(wires)} wires); "
            "a structured grid needs one outer boundary"
        )
    tolerance = BRep_Tool.Tolerance_s(topo)
    if surface.size <= 10.0 * tolerance:
        raise FaceError(
            f"{label}: its surface collapses to a point (size {surface.size:.3g}, within "
            f"its tolerance {tolerance:.3g})"
        )
    if wires:
        edges, dropped = _wire_loop(wires[0], topo, surface, label)
        if not edges:
            raise FaceError(f"{label}: its wire has no edges")
        natural = False
    else:
        edges, dropped = _natural_loop(surface, label), 0
        natural = True
    orientation = _orientation(edges)
    turning, edge_turning = _turning(edges, surface, orientation)
    return FaceLoop(
        label, surface, tuple(edges), natural, orientation, turning, edge_turning,
        len(wires), dropped,
    )


def split_loop(loop: FaceLoop, pieces: dict[int, int]) -> FaceLoop:
    """The loop with some edges split into pieces of equal 3-D arc length.

    A cap bounded by one closed edge (a cylinder's end, a wing tip) has no corners:
    split into 4 pieces, its edge makes the four sides of a grid. The pieces keep
    their edge (``piece.edge`` is the edge split), in loop direction; on an edge
    that the loop runs reversed, loop piece ``q`` is piece ``k - 1 - q`` of ``k``
    counted along the edge's own direction. Equal pieces are the same set either way.

    Parameters
    ----------
    loop : FaceLoop
    pieces : dict of int to int
        Loop position of an edge -> the number of pieces (>= 1) to split it into.

    Returns
    -------
    FaceLoop

    Raises
    ------
    FaceError
        If a degenerate or seam edge is to be split.
    """
    edges: list[LoopEdge] = []
    for k, e in enumerate(loop.edges):
        count = int(pieces.get(k, 1))
        if count <= 1:
            edges.append(e)
            continue
        if e.degenerate or e.seam or e.length <= 0.0:
            raise FaceError(f"{loop.name}: edge {k} is collapsed or a seam and cannot be split")
        bounds = np.linspace(0.0, e.length, count + 1)
        for a, b in zip(bounds[:-1], bounds[1:]):
            inside = (e.s > a) & (e.s < b)
            s = np.concatenate([[a], e.s[inside], [b]])
            t = np.interp(s, e.s, e.t)
            uv = e.curve(t) + e.shift
            edges.append(LoopEdge(e.edge, e.curve, t, uv, s - a, e.shift, False, False))
    orientation = _orientation(edges)
    turning, edge_turning = _turning(edges, loop.surface, orientation)
    return FaceLoop(
        loop.name, loop.surface, tuple(edges), loop.natural, orientation, turning,
        edge_turning, loop.wires, loop.dropped,
    )


def face_surface(face: Any, label: str) -> FaceSurface:
    """The face's :class:`~nurbsgrid.occ.surface.FaceSurface`; its errors name
    ``label``."""
    try:
        return FaceSurface(face)
    except FaceError as exc:
        raise FaceError(f"{label}: {exc}") from None


def _wire_loop(wire, topo, surface: FaceSurface, label: str) -> tuple[list[LoopEdge], int]:
    """The wire's edges in order, with arc-length tables, joined across periods."""
    ordered = []
    wex = BRepTools_WireExplorer(wire, topo)
    while wex.More():
        ordered.append(wex.Current())
        wex.Next()
    every = []
    ex = TopExp_Explorer(wire, TopAbs_EDGE)
    while ex.More():
        every.append(TopoDS.Edge_s(ex.Current()))
        ex.Next()

    def unusable(k: int, exc: Exception) -> FaceError:
        if isinstance(exc, FaceError):
            return exc
        # OpenCASCADE's Standard_Failure, as Python sees it
        return FaceError(f"{label}: edge {k} of its wire has no usable pcurve ({exc})")

    chosen = ordered if len(ordered) == len(every) else every
    curves, failure = [], None
    for k, edge in enumerate(chosen):
        try:
            curve, t0, t1 = _pcurve(edge, topo)
        except Exception as exc:
            failure = unusable(k, exc)
            break
        if not (abs(t0) <= ABSURD and abs(t1) <= ABSURD):
            # OpenCASCADE may crash evaluating such a curve: never call it
            failure = FaceError(
                f"{label}: edge {k} of its wire has parameters [{t0:.3g}, {t1:.3g}] beyond "
                f"{ABSURD:g}: corrupt geometry"
            )
            break
        curves.append((curve, t0, t1))
    # the edges' tables, their checks in order, then the first edge that failed: as
    # edge by edge (an edge's error before any of a later one's)
    tables, failed = arc_tables(curves, surface)
    if failed is not None:
        failure = unusable(*failed)
    raw = []
    for k, ((curve, _, _), (t, uv, s)) in enumerate(zip(curves, tables)):
        edge = chosen[k]
        if not (np.isfinite(uv).all() and np.isfinite(s).all() and np.abs(uv).max() <= ABSURD):
            raise FaceError(
                f"{label}: edge {k} of its wire has non-finite or absurd (u, v) or length "
                "(corrupt geometry)"
            )
        degenerate = bool(BRep_Tool.Degenerated_s(edge))
        if degenerate and s[-1] <= max(_ZERO * surface.size, 10.0 * BRep_Tool.Tolerance_s(edge)):
            s = np.zeros_like(s)
        else:
            # Some files flag an edge degenerate where the surface does not collapse:
            # it is a side of the face all the same.
            degenerate = False
        seam = bool(BRep_Tool.IsClosed_s(edge, topo)) and not degenerate
        raw.append(LoopEdge(edge, curve, t, uv, s, np.zeros(2), degenerate, seam))
    if failure is not None:
        raise failure from None
    if len(ordered) != len(every):
        # BRepTools_WireExplorer gives up on some wires (e.g. all edges degenerate):
        # chain the edges by their (u, v) end points instead.
        raw = _chain(raw, surface)
    span = np.ptp(np.concatenate([e.uv for e in raw]), axis=0).max()
    edges = [e for e in raw if not (e.degenerate and np.ptp(e.uv, axis=0).max() <= _SLIVER * span)]
    edges = _join(edges, surface, label)
    for k in range(len(edges)):
        gap = float(np.linalg.norm(edges[k - 1].end - edges[k].start))
        if gap > _GAP * span:
            raise FaceError(
                f"{label}: its outer wire is not connected in (u, v) (a gap of {gap:.3g} "
                f"before edge {k})"
            )
    return edges, len(raw) - len(edges)


def _chain(edges: list[LoopEdge], surface: FaceSurface) -> list[LoopEdge]:
    rest = list(edges[1:])
    out = [edges[0]]
    while rest:
        end = out[-1].end
        gaps = [np.linalg.norm(_period_gap(end - e.start, surface)) for e in rest]
        out.append(rest.pop(int(np.argmin(gaps))))
    return out


def _period_gap(gap: np.ndarray, surface: FaceSurface) -> np.ndarray:
    """``gap`` reduced by whole periods in periodic directions."""
    gap = np.array(gap, dtype=np.float64)
    for axis, period in enumerate(surface.periods):
        if period:
            gap[axis] -= period * np.round(gap[axis] / period)
    return gap


def _join(edges: list[LoopEdge], surface: FaceSurface, label: str) -> list[LoopEdge]:
    """Shift pcurves by whole periods so that each edge starts where the last ended."""
    if not edges or not any(surface.periods):
        return edges
    out = [edges[0]]
    for e in edges[1:]:
        gap = out[-1].end - e.start
        out.append(e.shifted(gap - _period_gap(gap, surface)))
    closure = out[-1].end - out[0].start
    jump = closure - _period_gap(closure, surface)
    if np.any(jump != 0.0):
        raise FaceError(
            f"{label}: its boundary does not close in (u, v) (it winds around a periodic "
            "direction without a seam edge)"
        )
    # Put the loop where the face's (u, v) bounds are.
    lo = np.min(np.concatenate([e.uv for e in out]), axis=0)
    bounds_lo = np.array([surface.bounds[0], surface.bounds[2]])
    shift = (lo - bounds_lo) - _period_gap(lo - bounds_lo, surface)
    if np.any(shift != 0.0):
        out = [e.shifted(-shift) for e in out]
    return out


def _natural_loop(surface: FaceSurface, label: str = "face") -> list[LoopEdge]:
    """The four lines of a face's natural (u, v) bounds, counter-clockwise."""
    u0, u1, v0, v1 = surface.bounds
    corners = np.array([[u0, v0], [u1, v0], [u1, v1], [u0, v1]])
    curves = [(_iso_curve(corners[k], corners[(k + 1) % 4]), 0.0, 1.0) for k in range(4)]
    tables, failure = arc_tables(curves, surface)
    edges = []
    for k, ((curve, _, _), (t, uv, s)) in enumerate(zip(curves, tables)):
        if not np.isfinite(s).all():
            raise FaceError(f"{label}: its surface has non-finite points along its natural bound {k} (corrupt geometry)")
        degenerate = s[-1] <= _ZERO * surface.size
        if degenerate:
            s = np.zeros_like(s)
        edges.append(LoopEdge(None, curve, t, uv, s, np.zeros(2), bool(degenerate), False))
    if failure is not None:
        raise failure[1]
    # A side whose points equal the opposite side's (reversed) closes the surface: a seam.
    for k in range(2):
        a, c = edges[k + 1], edges[(k + 3) % 4]
        if a.degenerate or c.degenerate:
            continue
        pa = surface.evaluate(a.at(np.linspace(0, a.length, 9)))
        pc = surface.evaluate(c.at(np.linspace(0, c.length, 9)[::-1]))
        if np.abs(pa - pc).max() <= _ZERO * surface.size:
            edges[k + 1] = _as_seam(a)
            edges[(k + 3) % 4] = _as_seam(c)
    return edges


def _as_seam(e: LoopEdge) -> LoopEdge:
    return LoopEdge(e.edge, e.curve, e.t, e.uv, e.s, e.shift, e.degenerate, True)


def _orientation(edges: Sequence[LoopEdge]) -> int:
    uv = np.concatenate([e.uv for e in edges])
    x, y = uv[:, 0], uv[:, 1]
    area = 0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y)
    return 1 if area >= 0.0 else -1


def _turning(edges: Sequence[LoopEdge], surface: FaceSurface, orientation: int):
    """Signed turning at the vertices and along the edges, about the loop's normal."""
    n = len(edges)
    every = np.concatenate([e.uv for e in edges])
    centre = every.mean(axis=0)
    span = np.ptp(every, axis=0).max()

    def normals(uv: np.ndarray) -> np.ndarray:
        d = surface.derivatives(uv, order=1)
        su, sv = d[..., 1, 0, :], d[..., 0, 1, :]
        nrm = cross3(su, sv)
        weak = norm3(nrm) <= 1e-8 * np.maximum(norm3(su) * norm3(sv), 1e-300)
        if weak.any():
            # At a pole S_u x S_v vanishes: take the normal a little inside the loop.
            inner = uv[weak] + 1e-4 * span * _unit2(centre - uv[weak])
            d2 = surface.derivatives(inner, order=1)
            nrm[weak] = cross3(d2[..., 1, 0, :], d2[..., 0, 1, :])
        return orientation * nrm

    tangents_in = np.full((n, 3), np.nan)
    tangents_out = np.full((n, 3), np.nan)
    edge_turning = np.zeros(n)
    starts = np.array([e.start for e in edges])
    # every edge's points in one evaluation, every normal in one (each point's result
    # does not depend on the others evaluated with it; a call costs more than a point),
    # and the edges' tangents and chords across all of them at once
    used = [k for k, e in enumerate(edges) if not (e.degenerate or e.length <= 0.0)]
    mids = starts[:0]
    if used:
        near = []
        for k in used:
            e = edges[k]
            t0, t1 = e.t[0], e.t[-1]
            near.append(e.curve(np.array([t0, t0 + 1e-5 * (t1 - t0), t1 - 1e-5 * (t1 - t0), t1])) + e.shift)
        lines = [edges[k].uv for k in used]
        m = len(used)
        pts = surface.evaluate(np.concatenate(near + lines))
        ends = pts[: 4 * m].reshape(m, 4, 3)
        tangents_out[used] = _unit3(ends[:, 1] - ends[:, 0])
        tangents_in[used] = _unit3(ends[:, 3] - ends[:, 2])
        # the chords of all edges' tables, those across two edges left out
        line = pts[4 * m :]
        chords = line[1:] - line[:-1]
        owner = np.repeat(np.arange(m), [len(u) for u in lines])
        ok = np.flatnonzero((owner[1:] == owner[:-1]) & (norm3(chords) > 0.0))
        # consecutive chords of one edge, and the point between them
        pair = owner[ok[1:]] == owner[ok[:-1]]
        a, b = ok[:-1][pair], ok[1:][pair]
        mids = np.concatenate(lines)[a + 1]
    with np.errstate(invalid="ignore"):
        nrm = normals(np.concatenate([mids, starts]))
    n_mid = len(mids)
    if n_mid:
        # every edge's chord angles in one call (each angle is its own three vectors'),
        # summed edge by edge
        angles = _signed_angle(chords[a], chords[b], nrm[:n_mid])
        counts = np.bincount(owner[a], minlength=m)
        for k, piece in zip(used, np.split(angles, np.cumsum(counts)[:-1])):
            if len(piece):
                edge_turning[k] = np.sum(piece)
    prev = np.roll(tangents_in, 1, axis=0)
    with np.errstate(invalid="ignore"):
        turning = _signed_angle(prev, tangents_out, nrm[n_mid:])
    turning[np.isnan(prev).any(axis=1) | np.isnan(tangents_out).any(axis=1)] = np.nan
    return turning, edge_turning


def _unit2(v: np.ndarray) -> np.ndarray:
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    return np.where(n > 0, v / np.where(n > 0, n, 1.0), 0.0)


def _unit3(v: np.ndarray) -> np.ndarray:
    """(n, 3) vectors over their lengths; NaN where a length is 0."""
    n = norm3(v)[:, None]
    with np.errstate(invalid="ignore"):
        return np.where(n > 0, v / np.where(n > 0, n, 1.0), np.nan)


def _signed_angle(a: np.ndarray, b: np.ndarray, normal: np.ndarray) -> np.ndarray:
    """Angle from a to b (each (n, 3)) measured about ``normal`` (n, 3), in (-pi, pi]."""
    cross = cross3(a, b)
    nn = norm3(normal)
    sin = np.einsum("ij,ij->i", cross, normal) / np.where(nn > 0, nn, 1.0)
    cos = np.einsum("ij,ij->i", a, b)
    return np.arctan2(sin, cos)


# -- the four sides ---------------------------------------------------------------------


@dataclass(frozen=True)
class Side:
    """One side of a structured grid on a face.

    Attributes
    ----------
    edges : tuple of int
        Loop positions of the side's edges, in loop order; empty for a side collapsed
        to a vertex.
    vertex : int
        The loop vertex where the side starts.
    """

    edges: tuple[int, ...]
    vertex: int


@dataclass(frozen=True)
class GridLayout:
    """How a face's loop maps to the four sides of a structured grid.

    The sides run around the loop: ``sides[0]`` is the grid's line ``j = 0`` (i
    increasing), ``sides[1]`` is ``i = ni - 1`` (j increasing), ``sides[2]`` runs
    back along ``j = nj - 1`` and ``sides[3]`` back along ``i = 0``.

    Attributes
    ----------
    sides : tuple of 4 Side
    corners : tuple of 4 int
        Loop vertices at the grid corners (0, 0), (ni-1, 0), (ni-1, nj-1), (0, nj-1)
        — before any reversal for orientation.
    collapsed : tuple of 4 bool
        Which sides are one point in space (a vertex or a degenerate edge).
    periodic : bool
        True when sides 1 and 3 are the two occurrences of a seam edge: the grid
        wraps around in i (its first and last i-lines, ``i = 0`` and ``i = ni - 1``,
        are the seam).
    """

    sides: tuple[Side, Side, Side, Side]
    corners: tuple[int, int, int, int]
    collapsed: tuple[bool, bool, bool, bool]
    periodic: bool


def grid_layout(loop: FaceLoop, corners: Sequence[int] | None = None) -> GridLayout:
    """Choose the four sides of a structured grid on a face's loop.

    Parameters
    ----------
    loop : FaceLoop
    corners : sequence of 4 int, optional
        Loop vertices at the grid's corners, in loop order (cyclically
        non-decreasing); two equal consecutive entries collapse the side between them
        to that vertex. By default they are chosen: the two occurrences of a seam
        edge become opposite sides; four edges are the four sides; otherwise the
        corners are the vertices that best split the outline into four sides that
        turn little, meeting at corners that turn by about 90 degrees, with each
        degenerate edge a side of its own (see :func:`corner_angles`). On 2- and
        3-edge outlines, and at cusps (a vertex turning by 160 degrees or more) of
        longer ones, a side may collapse to a vertex that turns by about 180 degrees.

    Returns
    -------
    GridLayout

    Raises
    ------
    FaceError
        If the face cannot be split into four sides (fewer than 2 usable sides, a
        seam that does not split the outline in two, several seams in one direction).
    InputError
        If ``corners`` is malformed.
    """
    n = loop.n
    label = loop.name
    usable = sum(not e.degenerate for e in loop.edges)
    if corners is not None:
        return _layout(loop, _check_corners(corners, n, label), explicit=True)
    pairs = loop.seam_pairs()
    if pairs:
        return _seam_layout(loop, pairs)
    if usable < 2:
        what = "a single edge" if usable == 1 else "no edges that are not collapsed"
        raise FaceError(
            f"{label}: its boundary has {what} ({usable} usable side"
            f"{'' if usable == 1 else 's'}); a structured grid needs at least 2"
        )
    if n == 4:
        # Four edges are the four sides (for a natural boundary, the surface's own
        # parameter rectangle), however sharp or flat their vertices.
        return _layout(loop, (0, 1, 2, 3), explicit=False)
    phi = corner_angles(loop)
    best, best_cost = None, math.inf
    costs = _costs(loop, phi)
    for cand in _candidates(loop, phi):
        cost = costs(cand)
        if cost < best_cost - 1e-12:
            best, best_cost = cand, cost
    if best is None:
        raise FaceError(f"{label}: no choice of four corners makes a valid structured grid")
    layout = _layout(loop, best, explicit=False)
    hidden = [k for s in layout.sides if len(s.edges) > 1 for k in s.edges if loop.edges[k].degenerate]
    if hidden:
        poles = sum(e.degenerate for e in loop.edges)
        raise FaceError(
            f"{label}: has {poles} collapsed (degenerate) edges that cannot all be "
            "sides of one structured grid (at most two opposite sides can collapse)"
        )
    return layout


def alternative_layouts(loop: FaceLoop, slack: float = 0.5, limit: int = 8) -> list[GridLayout]:
    """Other corner choices nearly as good as :func:`grid_layout`'s, best first.

    Where a face's corners are a close call (an L-shaped face has five convex
    vertices for four corners), neighbouring faces may need another choice for their
    point counts to agree; these are the choices to try.

    Parameters
    ----------
    loop : FaceLoop
    slack : float
        Largest extra cost (squared radians, see :func:`grid_layout`) over the best.
    limit : int
        At most this many layouts.

    Returns
    -------
    list of GridLayout
        Not including the default one; empty for faces whose sides are fixed (four
        edges, a seam).
    """
    if loop.n <= 4 or loop.seam_pairs():
        return []
    phi = corner_angles(loop)
    costs = _costs(loop, phi)
    scored = sorted(
        ((costs(cand), cand) for cand in _candidates(loop, phi)),
        key=lambda x: x[0],
    )
    if not scored or not math.isfinite(scored[0][0]):
        return []
    best = scored[0][0]
    out = []
    for cost, cand in scored[1:]:
        if cost > best + slack or len(out) >= limit:
            break
        try:
            layout = _layout(loop, cand, explicit=False)
        except (FaceError, InputError):
            continue
        if any(len(sd.edges) > 1 and any(loop.edges[k].degenerate for k in sd.edges) for sd in layout.sides):
            continue
        out.append(layout)
    return out


def _check_corners(corners: Sequence[int], n: int, label: str) -> tuple[int, int, int, int]:
    try:
        ks = tuple(int(k) for k in corners)
        ok = len(ks) == 4 and all(float(a) == int(a) for a in corners)
    except (TypeError, ValueError):
        ok = False
    if not ok:
        raise InputError(f"{label}: corners must be 4 vertex indices; got {corners!r}")
    if any(k < 0 or k >= n for k in ks):
        raise InputError(f"{label}: corners {ks} must be vertex indices 0 to {n - 1}")
    gaps = [(ks[(s + 1) % 4] - ks[s]) % n for s in range(4)]
    if sum(gaps) != n:
        raise InputError(
            f"{label}: corners {ks} must run once around the outer wire in its order "
            "(cyclically non-decreasing)"
        )
    if sum(g > 0 for g in gaps) < 2:
        raise InputError(f"{label}: corners {ks} leave fewer than 2 sides that are not collapsed")
    return ks  # type: ignore[return-value]


def _sides(n: int, corners: tuple[int, int, int, int]) -> tuple[Side, Side, Side, Side]:
    """The four sides between ``corners``; ValueError unless they run once around."""
    if sum((corners[(s + 1) % 4] - corners[s]) % n for s in range(4)) != n:
        raise ValueError(f"corners {corners} do not run once around a loop of {n} edges")
    return tuple(Side(run, corners[s]) for s, run in enumerate(_runs(n, corners)))  # type: ignore[return-value]


def _runs(n: int, corners: tuple[int, int, int, int]) -> list[tuple[int, ...]]:
    """The loop positions of the edges of the four sides between ``corners`` (which run
    once around): what :func:`_sides` makes its sides of."""
    return [_run(n, corners[s], (corners[(s + 1) % 4] - corners[s]) % n) for s in range(4)]


def _run(n: int, start: int, count: int) -> tuple[int, ...]:
    """The loop positions of ``count`` edges from vertex ``start`` on."""
    return tuple((start + k) % n for k in range(count))


def _collapsed(loop: FaceLoop, side: Side) -> bool:
    return all(loop.edges[k].degenerate for k in side.edges)


def _layout(loop: FaceLoop, corners: tuple[int, int, int, int], *, explicit: bool) -> GridLayout:
    sides = _sides(loop.n, corners)
    collapsed = tuple(_collapsed(loop, s) for s in sides)
    for s in range(4):
        if collapsed[s] and collapsed[(s + 1) % 4]:
            error = InputError if explicit else FaceError
            raise error(
                f"{loop.name}: corners {corners} collapse two adjacent sides; "
                "only opposite sides can collapse"
            )
    periodic = False
    for a, b in ((1, 3), (0, 2)):
        ea, eb = sides[a].edges, sides[b].edges
        if len(ea) == 1 and len(eb) == 1:
            x, y = loop.edges[ea[0]], loop.edges[eb[0]]
            if x.seam and y.seam and (x.edge is None or x.edge.IsSame(y.edge)):
                if (a, b) == (0, 2):
                    # The seam must be sides 1 and 3 (the grid wraps around in i).
                    corners = corners[3:] + corners[:3]
                    sides = sides[3:] + sides[:3]
                    collapsed = collapsed[3:] + collapsed[:3]
                periodic = True
                break
    return GridLayout(sides, corners, collapsed, periodic)  # type: ignore[arg-type]


def _seam_layout(loop: FaceLoop, pairs: list[tuple[int, int]]) -> GridLayout:
    label = loop.name
    if len(pairs) > 1:
        directions = {_seam_direction(loop.edges[a]) for a, _ in pairs}
        if len(pairs) > 2 or len(directions) < len(pairs):
            raise FaceError(
                f"{label}: its boundary crosses the seam {len(pairs)} times (a face that "
                "wraps around with a hole or notch); it cannot be one structured grid"
            )
    a, b = pairs[0]
    n = loop.n
    if (b - a) % n < 2 or (a - b) % n < 2:
        raise FaceError(
            f"{label}: its seam edge does not split the boundary into two sides"
        )
    return _layout(loop, ((b + 1) % n, a, (a + 1) % n, b), explicit=False)


def _seam_direction(e: LoopEdge) -> int:
    d = np.abs(e.end - e.start)
    return int(d[1] > d[0])


def corner_angles(loop: FaceLoop) -> np.ndarray:
    """The turning angle each vertex brings to a corner choice, (n,) float radians.

    The vertex's own turning where the outline has at least three sharp vertices
    (turning by 30 degrees or more); on a tangent-continuous outline (a filleted
    rectangle) each vertex also gets half the turning of the edges on either side
    (each edge's share limited to 90 degrees), so that the turning of the fillet arcs
    counts at their vertices. NaN next to a degenerate edge.
    """
    theta = loop.turning
    if np.sum(np.nan_to_num(theta) >= SHARP) >= 3:
        return theta.copy()
    half = 0.5 * np.clip(loop.edge_turning, -math.pi, math.pi)
    return theta + half + np.roll(half, 1)


def _candidates(loop: FaceLoop, phi: np.ndarray):
    """Corner tuples to try: cyclically sorted, two equal entries for a pole."""
    n = loop.n
    forced = set()
    for k, e in enumerate(loop.edges):
        if e.degenerate:
            forced.update((k, (k + 1) % n))
    if n > _CANDIDATES:
        score = np.nan_to_num(phi, nan=-np.inf)
        top = sorted(range(n), key=lambda k: -score[k])[:_CANDIDATES]
        pool = sorted(set(top) | forced)
    else:
        pool = list(range(n))
    # Sides collapse at vertices only on 2- and 3-edge outlines, or at cusps.
    cusps = set(range(n)) if n < 4 else {k for k in range(n) if phi[k] >= _CUSP}
    for cand in itertools.combinations_with_replacement(pool, 4):
        gaps = [(cand[(s + 1) % 4] - cand[s]) % n for s in range(4)]
        if sum(gaps) != n or sum(g > 0 for g in gaps) < 2:
            continue
        if all(g > 0 or cand[s] in cusps for s, g in enumerate(gaps)):
            yield cand


def _costs(loop: FaceLoop, phi: np.ndarray) -> Callable[[tuple[int, int, int, int]], float]:
    """``cost(corners)``: how badly ``corners`` split the outline into four sides (0 for
    a rectangle).

    The corners should turn by 90 degrees and a side collapsed to a vertex by 180;
    the vertices inside a side should add up to no turning; opposite sides should
    have similar lengths (a weak tie-break); a degenerate edge must be a side alone.
    The loop's angles, lengths and degenerate edges are read once, for all the corner
    choices tried (as Python floats: the same sums, without numpy's scalars).
    """
    n = loop.n
    angle = [float(x) for x in phi]
    degenerate = [e.degenerate for e in loop.edges]
    length = [e.length for e in loop.edges]
    sides: dict[tuple[int, int], tuple[bool, bool, float, bool, float]] = {}

    def side(start: int, count: int) -> tuple[bool, bool, float, bool, float]:
        # a side's terms, once for all the corner choices that share it (thousands of
        # choices on a long loop, from n * n sides): whether it has edges, whether it
        # is collapsed, its own cost (inner turning squared, a hidden pole), its length
        got = sides.get((start, count))
        if got is None:
            run = _run(n, start, count)
            turn = sum(0.0 if math.isnan(angle[k]) else angle[k] for k in run[1:])
            hidden = len(run) > 1 and any(degenerate[k] for k in run)
            got = sides[start, count] = (bool(run), all(degenerate[k] for k in run), turn * turn, hidden,
                                         sum(length[k] for k in run))
        return got

    def cost(corners: tuple[int, int, int, int]) -> float:
        # the candidates run once around
        runs = [side(corners[s], (corners[(s + 1) % 4] - corners[s]) % n) for s in range(4)]
        for s in range(4):
            if runs[s][1] and runs[(s + 1) % 4][1]:
                return math.inf
        total = 0.0
        for s in range(4):
            if not runs[s][0]:
                total += _sq(angle[corners[s]] - math.pi)
            elif runs[(s + 1) % 4][0]:
                total += _sq(angle[corners[(s + 1) % 4]] - math.pi / 2)
        for _, _, turn2, hidden, _ in runs:
            total += turn2
            if hidden:
                total += _HIDDEN_POLE
        for a, b in ((0, 2), (1, 3)):
            la, lb = runs[a][4], runs[b][4]
            if la > 0 and lb > 0:
                total += _BALANCE * math.log(la / lb) ** 2
        return total

    return cost


def _sq(x: float) -> float:
    return 0.0 if math.isnan(x) else float(x) * float(x)
