"""Conformal shells as pure combinatorics: interval counts, their propagation, welding.

A shell is a set of blocks (one per face, or more where a face is decomposed) whose
sides run over shared edges. Every edge is cut into ``segments`` (a cap's closed
edge into four), every segment gets one interval count, and every block's opposite
sides must carry equal totals. This module finds those counts and says which
blocks make them impossible; it works on plain records and never touches
OpenCASCADE (:mod:`nurbsgrid.occ.shell` builds the records from a CAD model,
:mod:`nurbsgrid.mesh` grids the blocks on the points that follow).

1. **Counts.** Each segment starts from ``ceil(length / spacing)`` intervals (none
   on poles and slivers); opposite sides of every block must have equal totals, so
   the smaller side's coarsest segment is raised until nothing changes (a fixed
   point: the least counts that satisfy every block). Sides collapsed to a vertex
   impose nothing. Where that runs away, the least total that satisfies every
   block is found as an integer program (``scipy.optimize.milp``).
2. **Layouts.** A block may offer other corner choices; where the counts conflict,
   they are tried one block at a time.
3. **Welding.** The two ends of an edge left without intervals (a sliver) are one
   point.

Block sides follow :func:`nurbsgrid.generate`: a :class:`Layout`'s sides run around
its loop (0 along j = 0, 1 along i = ni - 1, 2 back along j = nj - 1, 3 back along
i = 0).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .errors import FaceError, InputError, LimitError
from .options import SIDE_NAMES

__all__ = [
    "Edge",
    "Run",
    "Layout",
    "Block",
    "Constraint",
    "CountConflict",
    "Counts",
    "SideRun",
    "ShellGrid",
    "GRID_SIDES",
    "initial_counts",
    "constraints",
    "propagate",
    "solve_counts",
    "assign_counts",
    "estimate_points",
    "weld",
    "grid_sides",
    "side_line",
    "edge_mismatch",
]

#: The four sides of a block, in the names of :func:`nurbsgrid.generate`.
GRID_SIDES: tuple[str, ...] = SIDE_NAMES
# Fewest intervals on a closed edge that is not split.
CLOSED_MIN = 4
# Fixed-point sweeps of the count propagation before the integer program takes over.
MAX_SWEEPS = 10000
# The propagation gives up on its fixed point when the counts grow by this factor.
MAX_GROWTH = 100
# The price of raising an edge's count, per interval, by how far it is raised: one
# band per interval for the first 12, then bands of half, one and more times its count
# from the spacing. Strictly rising, so that two edges raised alike cost less than one
# raised by their sum (exactly so for raises up to 12 intervals).
_RAISE_UNITS = 12
_RAISE_BANDS = np.array([0.5, 1.0, np.inf])  # after the units, as fractions of the count
_RAISE_PRICES = 1.25 ** np.arange(_RAISE_UNITS + len(_RAISE_BANDS))
# The price of an inner count on a piece of a shell edge away from its share of the
# edge's count, per interval: dearer than its own target, cheaper than any raise.
_SHARE_PRICE = 5e-4

#: Interval counts: per edge, one count per segment.
Counts = list[list[int]]


# -- records ----------------------------------------------------------------------------


@dataclass(frozen=True)
class Edge:
    """An edge of the shell, as the counts see it.

    Attributes
    ----------
    length : float
        3-D arc length (0 for a degenerate edge).
    first, last : int
        Its end vertices (indices into the shell's vertices).
    degenerate : bool
        A collapsed edge (a pole): no intervals.
    closed : bool
        Its two ends are one vertex.
    tiny : bool
        A sliver, shorter than the model's tolerance: no interval unless a block side
        is only that edge.
    segments : int
        Pieces of equal arc length it is cut into (4 for a cap's closed edge).
    inner : bool
        No edge of the shell but a count inside a decomposed face (a piece of one of
        its edges between the nodes where cuts meet it, or a cut): counted with the
        edges, from one interval up, near its length over the spacing where the edges
        leave it free; ``first`` and ``last`` are -1.
    least : int
        The fewest intervals of each segment (raised on the edges of a face whose
        grid folded with fewer).
    of : int
        For an inner count on a piece of a shell edge (a new seam cuts the edge in
        a decomposed face): that edge; -1 otherwise.
    share : float
        The fraction of that edge's intervals it should take (its share of its
        length): the edge's points spread evenly over its pieces.
    """

    length: float
    first: int
    last: int
    degenerate: bool = False
    closed: bool = False
    tiny: bool = False
    segments: int = 1
    inner: bool = False
    least: int = 1
    of: int = -1
    share: float = 0.0

    @property
    def zero(self) -> bool:
        """The edge has no length that counts (a pole, a sliver)."""
        return self.degenerate or self.tiny or self.length <= 0.0


@dataclass(frozen=True)
class Run:
    """One edge segment along a block side: ``(edge, segment, forward)``."""

    edge: int
    segment: int
    forward: bool


@dataclass(frozen=True)
class Layout:
    """One way of making a block's four sides from its loop's edge segments.

    Attributes
    ----------
    sides : tuple of 4 tuple of Run
        The segments of each side in loop order (empty for a side collapsed to a
        vertex).
    least : (2,) tuple of int
        The fewest intervals across the side pairs (0, 2) and (1, 3): 1, except where
        both sides of a pair have no length (the poles of a sphere, which the grid
        wraps between), where the count comes from the grid lines between them.
    """

    sides: tuple[tuple[Run, ...], tuple[Run, ...], tuple[Run, ...], tuple[Run, ...]]
    least: tuple[int, int] = (1, 1)


@dataclass(frozen=True)
class Block:
    """A block to be gridded: its name and the layouts it can take, best first."""

    name: str
    layouts: tuple[Layout, ...]


@dataclass(frozen=True)
class Constraint:
    """Side ``a`` of a block must have the total of side ``c`` (None: any), and at least ``least``."""

    block: int
    a: tuple[tuple[int, int], ...]
    c: tuple[tuple[int, int], ...] | None
    least: int


class CountConflict(FaceError):
    """The counts other blocks force on a block's opposite sides cannot be made equal."""


# -- counts -----------------------------------------------------------------------------


def initial_counts(edges: Sequence[Edge], spacing: float) -> Counts:
    """Each segment's count from the spacing; none on poles and slivers.

    Parameters
    ----------
    edges : sequence of Edge
    spacing : float
        Target interval length, in model units.

    Returns
    -------
    Counts
    """
    out = []
    for e in edges:
        if e.degenerate or e.tiny:
            n = 0
        elif e.inner:
            n = max(1, round(e.length / spacing))  # its target; it may go down to one
        else:
            n = max(e.least, math.ceil(e.length / e.segments / spacing))
        if e.closed and e.segments == 1 and not e.degenerate:
            n = max(n, CLOSED_MIN)
        out.append([n] * e.segments)
    return out


def constraints(blocks: Sequence[Block], choice: Sequence[int], edges: Sequence[Edge]) -> list[Constraint]:
    """The equal-count constraints of every block, with its chosen layout.

    Parameters
    ----------
    blocks : sequence of Block
    choice : sequence of int
        The layout of each block (an index into ``Block.layouts``).
    edges : sequence of Edge

    Returns
    -------
    list of Constraint
    """
    out = []
    for b, (block, k) in enumerate(zip(blocks, choice, strict=True)):
        layout = block.layouts[k]
        segs = [tuple((r.edge, r.segment) for r in side) for side in layout.sides]
        for pair, (a, c) in enumerate(((0, 2), (1, 3))):
            if not segs[a] and not segs[c]:
                continue
            least = 1
            if all(edges[g].zero for g, _ in segs[a] + segs[c]):
                least = layout.least[pair]
            if segs[a] and segs[c]:
                out.append(Constraint(b, segs[a], segs[c], least))
            else:
                out.append(Constraint(b, segs[a] or segs[c], None, least))
    return out


def estimate_points(blocks: Sequence[Block], choice: Sequence[int], counts: Counts) -> int:
    """Grid points the blocks would have with these counts (the larger of each side pair)."""
    total = 0
    for block, k in zip(blocks, choice, strict=True):
        sides = block.layouts[k].sides
        n = [sum(counts[r.edge][r.segment] for r in side) for side in sides]
        total += (max(n[0], n[2]) + 1) * (max(n[1], n[3]) + 1)
    return total


def propagate(
    cons: Sequence[Constraint], edges: Sequence[Edge], counts: Counts, *, max_sweeps: int = MAX_SWEEPS
) -> Counts:
    """Raise segment counts until opposite sides of every block have equal totals.

    A greedy fixed point first (the smaller side's coarsest segments are raised); if
    it grows the counts by more than :data:`MAX_GROWTH` times or does not settle in
    ``max_sweeps`` sweeps, the least total that satisfies every constraint, as an
    integer program (:func:`solve_counts`).

    Parameters
    ----------
    cons : sequence of Constraint
    edges : sequence of Edge
    counts : Counts
        The starting counts (not changed).
    max_sweeps : int

    Returns
    -------
    Counts

    Raises
    ------
    CountConflict
        No counts satisfy every constraint; ``face`` is the block of the last
        constraint the greedy sweep had to change, named in the message.
    """
    if any(edges[g].inner for con in cons for g, _ in con.a):
        # a greedy raise would split a decomposed face's edges among its pieces
        # blindly, and raise the edges where a better split keeps them
        solved = solve_counts(cons, edges, counts)
        if solved is not None:
            return solved
        # none: the greedy sweep names a block to leave out
    work = [list(c) for c in counts]
    start_total = max(1, sum(map(sum, counts)))

    def total(segs) -> int:
        return sum(work[g][p] for g, p in segs)

    changed = None
    for _ in range(max_sweeps):
        changed = None
        for con in cons:
            na = total(con.a)
            nc = total(con.c) if con.c is not None else 0
            target = max(na, nc, con.least)
            if na == target and (con.c is None or nc == target):
                continue
            _raise_to(work, edges, con.a, target)
            if con.c is not None:
                _raise_to(work, edges, con.c, target)
            changed = con
        if changed is None:
            return work
        if sum(map(sum, work)) > MAX_GROWTH * start_total:
            break
    solved = solve_counts(cons, edges, counts)
    if solved is not None:
        return solved
    raise CountConflict(
        f"block {changed.block}: its opposite sides cannot get equal point counts",
        face=changed.block,
    )


def _raise_to(work: Counts, edges: Sequence[Edge], segs, target: int) -> None:
    """Add intervals to ``segs`` until their total is ``target``, each to the segment
    whose intervals are longest after one more (in bulk, proportional to length,
    when many are missing)."""
    missing = target - sum(work[g][p] for g, p in segs)
    if missing <= 0:
        return
    if missing > 4 * len(segs):
        lengths = np.array([edges[g].length / edges[g].segments for g, _ in segs])
        share = lengths / lengths.sum() if lengths.sum() > 0 else np.full(len(segs), 1.0 / len(segs))
        bulk = np.floor(share * (missing - len(segs))).astype(np.int64)
        for (g, p), k in zip(segs, bulk.tolist()):
            work[g][p] += k
        missing -= int(bulk.sum())
    for _ in range(missing):
        g, p = max(segs, key=lambda gp: edges[gp[0]].length / edges[gp[0]].segments / (work[gp[0]][gp[1]] + 1))
        work[g][p] += 1


def solve_counts(cons: Sequence[Constraint], edges: Sequence[Edge], counts: Counts) -> Counts | None:
    """The least counts >= ``counts`` meeting every constraint, or None if there are none.

    Short edges weigh more in the objective, so that the counts are raised where the
    intervals are longest, and each interval added to an edge costs more the more it
    has been raised already, so that the raises spread over the edges.
    """
    from scipy.optimize import Bounds, LinearConstraint, milp
    from scipy.sparse import csr_matrix, hstack, lil_matrix

    index = {}
    for g, e in enumerate(edges):
        for p in range(e.segments):
            index[(g, p)] = len(index)
    if not index:
        return [list(c) for c in counts]
    equal = [c for c in cons if c.c is not None]
    a = lil_matrix((max(len(equal), 1), len(index)))
    for row, con in enumerate(equal):
        for gp in con.a:
            a[row, index[gp]] += 1.0
        for gp in con.c:
            a[row, index[gp]] -= 1.0
    m = lil_matrix((max(len(cons), 1), len(index)))
    least = np.zeros(max(len(cons), 1))
    for row, con in enumerate(cons):
        least[row] = con.least
        for gp in con.a:
            m[row, index[gp]] += 1.0
    start = np.array([counts[g][p] for (g, p) in index], dtype=float)
    # a count inside a decomposed face is held by the edges around it: from one up,
    # its distance from its target costing less than any edge's raise
    inner = np.array([edges[g].inner for (g, p) in index])
    low = np.where(inner, 1.0, start)
    high = np.where(inner, np.inf, low * MAX_GROWTH + 100)
    weight = np.array([1.0 / max(edges[g].length, 1e-300) for (g, p) in index])
    weight = weight / weight.max() + 1e-3
    # an edge's increase x - low in pieces of rising price (a convex cost), so that
    # the raises spread over the edges instead of all going to the cheapest one
    raised, free = np.flatnonzero(~inner), np.flatnonzero(inner)
    n, r, q = len(index), len(raised), len(free)
    pieces = len(_RAISE_PRICES)
    # pieces of shell edges: (inner count, the edge's segments, share)
    shares = [(k, [index[(edges[g].of, s)] for s in range(edges[edges[g].of].segments)], edges[g].share)
              for (g, p), k in index.items() if edges[g].inner and edges[g].of >= 0]
    h = len(shares)
    # the raises' pieces, then each inner count's deviations above and below, then
    # each piece's deviations from its share
    extra = pieces * r + 2 * q + 2 * h
    cost = np.concatenate([np.zeros(n), np.repeat(weight[raised], pieces) * np.tile(_RAISE_PRICES, r),
                           np.repeat(1e-4 / start[free], 2), np.full(2 * h, _SHARE_PRICE)])
    bands = np.concatenate([np.ones(_RAISE_UNITS)[None].repeat(r, 0),
                            np.maximum(_RAISE_BANDS[None] * np.maximum(low[raised], 1.0)[:, None], 1.0)], axis=1)
    caps = np.concatenate([bands.reshape(-1), np.full(2 * q + 2 * h, np.inf)])
    split = lil_matrix((max(r + q + h, 1), n + extra))
    for row, k in enumerate(raised):  # x = low + the raise's pieces
        split[row, k] = 1.0
        for j in range(pieces):
            split[row, n + pieces * row + j] = -1.0
    for row, k in enumerate(free):  # x = target + above - below
        split[r + row, k] = 1.0
        split[r + row, n + pieces * r + 2 * row] = -1.0
        split[r + row, n + pieces * r + 2 * row + 1] = 1.0
    for row, (k, whole, share) in enumerate(shares):  # x = share * the edge's count + above - below
        at = n + pieces * r + 2 * q + 2 * row
        split[r + q + row, k] = 1.0
        for j in whole:
            split[r + q + row, j] -= share
        split[r + q + row, at] = -1.0
        split[r + q + row, at + 1] = 1.0
    rhs = np.concatenate([low[raised], start[free], np.zeros(h)]) if r + q + h else 0.0
    pad = lambda mat: hstack([mat, csr_matrix((mat.shape[0], extra))]).tocsr()  # noqa: E731
    res = milp(
        cost,
        constraints=[LinearConstraint(pad(a.tocsr()), 0.0, 0.0), LinearConstraint(pad(m.tocsr()), least, np.inf),
                     LinearConstraint(split.tocsr(), rhs, rhs)],
        integrality=np.concatenate([np.ones(n), np.zeros(extra)]),
        bounds=Bounds(np.concatenate([low, np.zeros(extra)]), np.concatenate([high, caps])),
        options={"time_limit": 60.0},
    )
    if res.x is None:
        return None
    out = [list(c) for c in counts]
    for (g, p), k in index.items():
        out[g][p] = int(round(res.x[k]))
    return out


@dataclass(frozen=True)
class Assignment:
    """Counts for a shell, the layout each block takes, and the blocks left out.

    Attributes
    ----------
    counts : Counts
    choice : list of int
        The layout of each block (index into ``Block.layouts``).
    dropped : list of (int, str)
        Blocks whose opposite sides could not get equal counts with the others, with
        the reason; the rest are conformal among themselves.
    """

    counts: Counts
    choice: list[int]
    dropped: list[tuple[int, str]] = field(default_factory=list)


def assign_counts(
    edges: Sequence[Edge],
    blocks: Sequence[Block],
    spacing: float,
    *,
    max_points: int,
    skip: bool = True,
) -> Assignment:
    """Interval counts for every edge segment so that every block's opposite sides agree.

    Parameters
    ----------
    edges : sequence of Edge
    blocks : sequence of Block
    spacing : float
        Target interval length.
    max_points : int
        The most grid points the blocks may have; checked before the propagation and
        after it.
    skip : bool
        Where the counts cannot agree even with other layouts, leave out the block
        named by the conflict (in ``dropped``) and try again, instead of raising.

    Returns
    -------
    Assignment

    Raises
    ------
    LimitError
        The spacing asks for more than ``max_points`` points.
    CountConflict
        The counts cannot agree (with ``skip=False``).
    """
    if not (isinstance(spacing, (int, float)) and math.isfinite(spacing) and spacing > 0):
        raise InputError(f"spacing must be a positive length; got {spacing!r}")
    start = initial_counts(edges, spacing)
    choice = [0] * len(blocks)
    active = list(range(len(blocks)))
    dropped: list[tuple[int, str]] = []
    _check_estimate(blocks, choice, start, active, spacing, max_points)
    for _ in range(len(blocks) + 1):
        sub = [blocks[b] for b in active]
        sub_choice = [choice[b] for b in active]
        try:
            counts, sub_choice = _with_layouts(sub, sub_choice, edges, start)
        except CountConflict as exc:
            culprit = active[exc.face]
            if not skip:
                raise CountConflict(_conflict(blocks, culprit, edges), face=culprit, name=blocks[culprit].name) from None
            dropped.append((culprit, _conflict(blocks, culprit, edges)))
            active.remove(culprit)
            continue
        for b, k in zip(active, sub_choice):
            choice[b] = k
        _check_estimate(blocks, choice, counts, active, spacing, max_points)
        return Assignment(counts, choice, sorted(dropped))
    raise CountConflict("no block of the shell can get equal counts on its opposite sides")


def _with_layouts(blocks, choice, edges, start) -> tuple[Counts, list[int]]:
    """Counts with the default layouts, else with other near-best corners one block at a time."""
    try:
        return propagate(constraints(blocks, choice, edges), edges, start), list(choice)
    except CountConflict as error:
        first = error
    for b, block in enumerate(blocks):
        for k in range(1, len(block.layouts)):
            trial = list(choice)
            trial[b] = k
            try:
                return propagate(constraints(blocks, trial, edges), edges, start), trial
            except CountConflict:
                continue
    raise first


def _check_estimate(blocks, choice, counts, active, spacing, max_points) -> None:
    points = estimate_points([blocks[b] for b in active], [choice[b] for b in active], counts)
    if points > max_points:
        raise LimitError(
            f"spacing {spacing:g} asks for about {points:,} grid points on {len(active)} blocks, "
            f"more than the limit of {max_points:,} (max_points=)"
        )


def _conflict(blocks: Sequence[Block], b: int, edges: Sequence[Edge]) -> str:
    layout = blocks[b].layouts[0]
    parts = []
    for s in (0, 1):
        names = sorted({r.edge for r in layout.sides[s] + layout.sides[s + 2]})
        desc = ", ".join(f"edge {g} (length {edges[g].length:.4g})" for g in names)
        parts.append(desc or "none")
    return (
        f"{blocks[b].name}: its opposite sides cannot get equal point counts with the faces "
        f"around it: the counts they force on {parts[0]} and on {parts[1]} conflict"
    )


def weld(edges: Sequence[Edge], counts: Counts, vertices: int) -> list[int]:
    """The vertex each vertex stands for: the two ends of an edge without intervals are one.

    Parameters
    ----------
    edges : sequence of Edge
    counts : Counts
    vertices : int
        Number of vertices of the shell.

    Returns
    -------
    list of int
        A representative vertex per vertex.
    """
    parent = list(range(vertices))

    def find(a: int) -> int:
        while parent[a] != a:
            parent[a] = parent[parent[a]]
            a = parent[a]
        return a

    for e, c in zip(edges, counts, strict=True):
        if sum(c) == 0:
            parent[find(e.last)] = find(e.first)
    return [find(v) for v in range(vertices)]


# -- block sides on the shared points -----------------------------------------------------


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


def grid_sides(flipped: bool) -> dict[str, tuple[int, bool]]:
    """For each block side: the layout side it is and whether it runs against it.

    A layout's sides run around its loop: 0 along j = 0 (i increasing), 1 along
    i = ni - 1 (j increasing), 2 back along j = nj - 1, 3 back along i = 0; a flipped
    background (j reversed to make the normal point out) swaps sides 0 and 2.
    """
    if not flipped:
        return {"jmin": (0, False), "imax": (1, False), "jmax": (2, True), "imin": (3, True)}
    return {"jmin": (2, True), "imax": (1, True), "jmax": (0, False), "imin": (3, False)}


def side_line(
    side: Sequence[Run], counts: Counts, points: Sequence[np.ndarray], arcs: Sequence[np.ndarray], name: str
) -> tuple[np.ndarray, np.ndarray, list[SideRun]] | None:
    """The shared points of a layout side, in loop direction.

    Parameters
    ----------
    side : sequence of Run
    counts : Counts
    points : sequence of (n_e, 3) float
        Each edge's shared points, in the edge's direction.
    arcs : sequence of (n_e,) float
        Their arc-length positions along the edge.
    name : str
        The block's name, for messages.

    Returns
    -------
    (n, 3) float, (n,) float, list of SideRun, or None
        Points, normalized arc positions (0 to 1; uniform on a side without length)
        and runs; None for a side collapsed to a vertex.

    Raises
    ------
    FaceError
        The side mixes collapsed and open edges so that its positions do not increase.
    """
    if not side:
        return None
    xs, ss, runs = [], [], []
    offset, index = 0.0, 0
    for run in side:
        g = run.edge
        bounds = np.concatenate([[0], np.cumsum(counts[g])])
        a, b = int(bounds[run.segment]), int(bounds[run.segment + 1])
        x, s = points[g][a:b + 1], arcs[g][a:b + 1]
        if run.forward:
            pos = s - s[0]
            first, last = a, b
        else:
            x, pos = x[::-1], s[-1] - s[::-1]
            first, last = b, a
        start = index if xs else 0
        if xs:
            x, pos = x[1:], pos[1:]
        xs.append(x)
        ss.append(pos + offset)
        offset += float(s[-1] - s[0])
        index = start + (b - a)
        runs.append(SideRun(g, run.forward, start, index, first, last))
    x, t = np.concatenate(xs), np.concatenate(ss)
    if offset > 0:
        t = t / offset
        if not np.all(np.diff(t) > 0):
            raise FaceError(f"{name}: a side mixes collapsed and open edges; it cannot be distributed")
    else:
        t = np.linspace(0.0, 1.0, len(x))
    return x, t, runs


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
    sewing : SewReport or None
        What sewing the faces joined and left free (see
        :func:`nurbsgrid.occ.sew.sew_faces`); None when they were not sewn.
    notes : list of (int, str)
        Faces (position in the input) gridded only in a milder parameter space than
        the one asked for (``GridOptions.space_fallback``), and why; and faces whose
        blocks' smoothing stopped short of its tolerance (the blocks named, and what
        stopped them).
    """

    grids: list
    sides: list[dict[str, tuple[SideRun, ...]]]
    edge_points: list[np.ndarray]
    edge_faces: list[tuple[int, ...]]
    boundary_shift: float
    indices: list[int]
    skipped: list[tuple[int, str]]
    sewing: Any = None
    notes: list[tuple[int, str]] = field(default_factory=list)

    @property
    def open_edges(self) -> list[int]:
        """Edges along which the blocks leave the shell open: edges of some length that
        bound one block side only (a free edge of the CAD, or one beside a skipped
        face); a collapsed edge (a pole) leaves nothing open."""
        return [
            g for g, (f, p) in enumerate(zip(self.edge_faces, self.edge_points))
            if len(f) == 1 and np.ptp(p, axis=0).max() > 0
        ]  # fmt: skip

    @property
    def nonmanifold_edges(self) -> list[int]:
        """Edges along which a merged mesh of the blocks is non-manifold: edges bounding
        more than two block sides (the CAD's own non-manifold edges, where three or more
        faces meet after sewing), and edges of some length whose points are those of
        another edge (two copies of one curve, each with its own faces, that sewing did
        not join)."""
        copies: dict[bytes, list[int]] = {}
        for g, p in enumerate(self.edge_points):
            if len(p) > 1 and self.edge_faces[g] and np.ptp(p, axis=0).max() > 0:
                first = p if tuple(p[0]) <= tuple(p[-1]) else p[::-1]
                copies.setdefault(np.ascontiguousarray(first).tobytes(), []).append(g)
        twins = {g for group in copies.values() if len(group) > 1 for g in group}
        return [g for g, f in enumerate(self.edge_faces) if len(f) > 2 or g in twins]

    @property
    def points(self) -> int:
        """Total grid points of all blocks."""
        return int(sum(g.points.shape[0] * g.points.shape[1] for g in self.grids))

    def __repr__(self) -> str:
        return (
            f"ShellGrid({len(self.grids)} blocks, {self.points} points, {len(self.edge_points)} edges, "
            f"{len(self.open_edges)} open, {len(self.nonmanifold_edges)} non-manifold, {len(self.skipped)} skipped, boundary shift {self.boundary_shift:.3g})"
        )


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
