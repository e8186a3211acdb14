"""Plain records of a face's loops (input) and of its decomposition (output).

Everything lives in a 2-D plane chosen by the caller: the face's native (u, v), or
better an arc-length parameter space. Loops run with the face on their left: the outer
loop counter-clockwise, holes clockwise (:func:`~nurbsgrid.decompose.decompose`
reorients loops given the other way round).
"""

from __future__ import annotations

from collections.abc import Hashable, Mapping
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from ..errors import InputError

__all__ = ["LoopEdge", "Loop", "FaceLoops", "Piece", "Block", "Cut", "Decomposition"]


@dataclass(frozen=True, eq=False)
class LoopEdge:
    """One edge of a loop.

    Attributes
    ----------
    id : hashable
        The caller's name for the edge (shared between the faces of a shell).
    length : float
        Its 3-D arc length (> 0; 0 for a collapsed edge).
    points : (n, 2) float
        Its polyline in the plane, n >= 2, in the direction of the loop. A closed edge
        (a circle) starts and ends at the same point.
    param : (n,) float or None
        Normalized 3-D arc length (0 to 1, increasing) at each polyline point. Grid
        points of the edge are placed at equal steps of it. None: the polyline's own
        chord length in the plane.
    metric : (n, 2, 2) float or None
        The surface's first fundamental form in the plane's coordinates at each
        polyline point (``G = J^T J``, J the surface's derivatives along the plane's
        axes): angles between directions in the plane are measured on the surface
        with it. None: the plane's own (the identity).
    collapsed : bool
        The edge is one point of the surface however long it is in the plane (a
        pole: the nose of a fuselage, the apex of a cone). Its count's only target
        is a weak one, a cut's (the face's density over its length in the plane):
        the blocks it bounds set it, from the side across from it; its grid points
        are that one point.
    """

    id: Hashable
    length: float
    points: np.ndarray
    param: np.ndarray | None = None
    metric: np.ndarray | None = None
    collapsed: bool = False

    def __post_init__(self) -> None:
        p = np.array(self.points, dtype=np.float64)
        if p.ndim != 2 or p.shape[1] != 2 or p.shape[0] < 2 or not np.isfinite(p).all():
            raise InputError(f"edge {self.id!r}: points must be a finite (n, 2) array, n >= 2; got shape {p.shape}")
        if not (np.isfinite(self.length) and (self.length > 0 or (self.collapsed and self.length == 0))):
            raise InputError(f"edge {self.id!r}: length must be > 0{' (or 0, collapsed)' if self.collapsed else ''}, "
                             f"got {self.length!r}")
        if self.param is None:
            s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(p, axis=0), axis=1))])
            if s[-1] <= 0:
                raise InputError(f"edge {self.id!r}: its polyline has zero length in the plane")
            s = s / s[-1]
        else:
            s = np.array(self.param, dtype=np.float64)
            if s.shape != (p.shape[0],) or abs(s[0]) > 1e-12 or abs(s[-1] - 1) > 1e-12 or np.any(np.diff(s) <= 0):
                raise InputError(f"edge {self.id!r}: param must increase from 0 to 1 at each of its {p.shape[0]} points")
        if self.metric is not None:
            g = np.array(self.metric, dtype=np.float64)
            if g.shape != (p.shape[0], 2, 2) or not np.isfinite(g).all():
                raise InputError(f"edge {self.id!r}: metric must be a finite ({p.shape[0]}, 2, 2) array; "
                                 f"got shape {g.shape}")
            g.flags.writeable = False
            object.__setattr__(self, "metric", g)
        p.flags.writeable = False
        s.flags.writeable = False
        object.__setattr__(self, "points", p)
        object.__setattr__(self, "param", s)

    @property
    def closed(self) -> bool:
        """Whether the edge starts where it ends (a whole loop on its own)."""
        return bool(np.allclose(self.points[0], self.points[-1], rtol=0, atol=1e-12 * _scale(self.points)))


@dataclass(frozen=True, eq=False)
class Loop:
    """A closed loop of edges; edge k runs from vertex k to vertex k+1.

    Attributes
    ----------
    edges : tuple of LoopEdge
        In loop order; each ends where the next starts.
    angles : (m,) float
        Interior angle at each vertex (radians, measured on the surface, on the face's
        side): ``angles[k]`` is between ``edges[k-1]`` and ``edges[k]``, at
        ``edges[k].points[0]``.
    """

    edges: tuple[LoopEdge, ...]
    angles: np.ndarray

    def __post_init__(self) -> None:
        edges = tuple(self.edges)
        a = np.array(self.angles, dtype=np.float64).reshape(-1)
        if not edges:
            raise InputError("a loop needs at least one edge")
        if a.shape != (len(edges),) or not np.isfinite(a).all() or np.any(a <= 0) or np.any(a >= 2 * np.pi + 1e-9):
            raise InputError(f"a loop of {len(edges)} edges needs {len(edges)} interior angles in (0, 2 pi); got {a}")
        scale = max(_scale(e.points) for e in edges)
        for k, e in enumerate(edges):
            nxt = edges[(k + 1) % len(edges)]
            if np.linalg.norm(e.points[-1] - nxt.points[0]) > 1e-6 * scale:
                raise InputError(f"edge {e.id!r} ends at {e.points[-1]} but the next edge {nxt.id!r} starts at {nxt.points[0]}")
        a.flags.writeable = False
        object.__setattr__(self, "edges", edges)
        object.__setattr__(self, "angles", a)

    @property
    def vertices(self) -> np.ndarray:
        """(m, 2) float: the vertices' positions."""
        return np.array([e.points[0] for e in self.edges])

    def polyline(self) -> np.ndarray:
        """(n, 2) float: the whole loop as one closed polyline (first point not repeated)."""
        return np.concatenate([e.points[:-1] for e in self.edges])


@dataclass(frozen=True, eq=False)
class FaceLoops:
    """A face as its loops: the outer loop first, then the holes."""

    loops: tuple[Loop, ...]
    name: str = ""

    def __post_init__(self) -> None:
        loops = tuple(self.loops)
        if not loops:
            raise InputError(f"face {self.name!r}: no loops")
        ids = [e.id for lp in loops for e in lp.edges]
        if len(set(ids)) != len(ids):
            raise InputError(f"face {self.name!r}: an edge id appears twice in its loops: {ids}")
        object.__setattr__(self, "loops", loops)

    @property
    def edges(self) -> tuple[LoopEdge, ...]:
        return tuple(e for lp in self.loops for e in lp.edges)


@dataclass(frozen=True)
class Piece:
    """A run along one edge, one cut or one pole, from interval index ``start`` to ``stop``.

    Indices count intervals along the edge's polyline as given (0 to the edge's
    count) or along the cut's points; ``stop < start`` runs against that direction. A
    pole is a block's collapsed side: all its points are one point (a sharp tip of the
    face, see :attr:`Decomposition.poles`).
    """

    kind: Literal["edge", "cut", "pole"]
    id: Hashable
    start: int
    stop: int

    @property
    def count(self) -> int:
        return abs(self.stop - self.start)


@dataclass(frozen=True)
class Block:
    """A 4-sided block: four sides, counter-clockwise, each a run of pieces.

    ``sides[0]`` runs from corner 0 to corner 1 (the block's ``jmin`` side, along i),
    ``sides[1]`` from corner 1 to 2 (``imax``, along j), ``sides[2]`` from corner 2 to
    3 (``jmax`` backwards) and ``sides[3]`` from corner 3 to 0 (``imin`` backwards).
    Opposite sides have equal counts.
    """

    sides: tuple[tuple[Piece, ...], tuple[Piece, ...], tuple[Piece, ...], tuple[Piece, ...]]
    role: str = ""

    @property
    def counts(self) -> tuple[int, int]:
        """Intervals (ni, nj) along i and j."""
        return sum(p.count for p in self.sides[0]), sum(p.count for p in self.sides[1])

    @property
    def shape(self) -> tuple[int, int]:
        """Grid points (ni + 1, nj + 1)."""
        ni, nj = self.counts
        return ni + 1, nj + 1


@dataclass(frozen=True, eq=False)
class Cut:
    """An interior line shared by the two blocks beside it.

    Attributes
    ----------
    id : int
    points : (count + 1, 2) float
        Its grid points in the plane. The caller evaluates them on the surface once
        and gives the same points to both blocks.
    """

    id: int
    points: np.ndarray

    @property
    def count(self) -> int:
        return int(self.points.shape[0]) - 1


@dataclass(frozen=True, eq=False)
class CountSystem:
    """The conditions a decomposition's blocks put on its counts (see
    :func:`nurbsgrid.decompose.count_system`).

    The unknowns are the decomposition's chains: the pieces of its edges between the
    nodes where cuts meet them, and its cuts.

    Attributes
    ----------
    method : str
        The method that made the decomposition (``"submap"``, ``"polar"``, ...): the
        one to ask :func:`~nurbsgrid.decompose.decompose` for with counts fixed.
    targets : tuple of float
        Per chain, its wanted count (its share of its edge's length, or a cut's
        length, over the spacing), at least 1; on a collapsed edge, like a cut, the
        face's density over its length in the plane.
    edges : mapping of edge id to tuple of int
        Per edge of the face, its chains: their counts sum to the edge's.
    rows : tuple of (tuple of int, tuple of int)
        Chains whose counts must have equal sums (the opposite sides of a block, the
        edges asked to be equal; for an annulus, the outer loop's edges and the
        hole's). A chain may appear more
        than once, and on both sides.
    """

    method: str
    targets: tuple[float, ...]
    edges: Mapping[Hashable, tuple[int, ...]]
    rows: tuple[tuple[tuple[int, ...], tuple[int, ...]], ...]


@dataclass(frozen=True, eq=False)
class Decomposition:
    """A face cut into 4-sided blocks.

    Attributes
    ----------
    method : str
        How the outer loop was cut: ``"submap"``, ``"spike"`` (its sharp wedges cut off as
        blocks with a pole, the rest submapped), ``"bends"`` (corners where its edges
        turn, then submapped), ``"runout"`` (a run-out's steps cut off by a block
        with a pole at a seam's end, the rest submapped), ``"polar"`` (an n-sided face from
        its centre to the middle of each side), ``"butterfly"`` (a cap), ``"half"`` (a
        cap of two corners: a half disc) or
        ``"annulus"`` (a smooth loop around one smooth hole, four ring sectors); ``"+holes"``
        is appended when holes were ringed.
    blocks : tuple of Block
    cuts : tuple of Cut
    edge_counts : mapping of edge id to int
        Intervals on every edge.
    edge_points : mapping of edge id to (count + 1, 2) float
        The edges' grid points in the plane.
    edge_params : mapping of edge id to (count + 1,) float
        Where those points are along each edge, in ``LoopEdge.param`` (normalized 3-D
        arc length): the caller places the edge's points on the true curve there. The
        steps are equal between the nodes where cuts meet the edge; the nodes keep the
        place the decomposition chose for them, so the steps may differ from one
        piece of the edge to the next.
    classes : tuple of str
        The outer loop's vertex classes (``"end"``, ``"side"``, ``"corner"``,
        ``"reversal"``) as the decomposition used them.
    poles : tuple of (count + 1, 2) float
        The collapsed sides of blocks (``"spike"``: the tip of a cut-off wedge;
        ``"runout"``: the seam's end), each its one point repeated; a block's side
        across from its pole ends in a cut.
    """

    method: str
    blocks: tuple[Block, ...]
    cuts: tuple[Cut, ...]
    edge_counts: Mapping[Hashable, int]
    edge_points: Mapping[Hashable, np.ndarray] = field(repr=False)
    edge_params: Mapping[Hashable, np.ndarray] = field(repr=False)
    classes: tuple[str, ...] = ()
    poles: tuple[np.ndarray, ...] = field(default=(), repr=False)

    def piece_points(self, piece: Piece) -> np.ndarray:
        """(count + 1, 2) float: the points of one piece, in its direction."""
        if piece.kind == "edge":
            pts = self.edge_points[piece.id]
        else:
            pts = self.cuts[piece.id].points if piece.kind == "cut" else self.poles[piece.id]
        if piece.stop >= piece.start:
            return pts[piece.start : piece.stop + 1]
        return pts[piece.stop : piece.start + 1][::-1]

    def block_sides(self, k: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The four sides of block ``k`` as point arrays, in :func:`nurbsgrid.tfi.tfi` order.

        Returns
        -------
        imin, imax : (nj + 1, 2) float
            The sides l = 0 and l = ni, running along j.
        jmin, jmax : (ni + 1, 2) float
            The sides m = 0 and m = nj, running along i.
        """
        runs = []
        for side in self.blocks[k].sides:
            pts = [self.piece_points(p) for p in side]
            runs.append(np.concatenate([pts[0]] + [q[1:] for q in pts[1:]]))
        jmin, imax, jmax_rev, imin_rev = runs
        return imin_rev[::-1].copy(), imax, jmin, jmax_rev[::-1].copy()


def _scale(p: np.ndarray) -> float:
    return max(float(np.ptp(p, axis=0).max()), 1.0)
