"""Bends: corners that a loop turns along its edges instead of at its vertices.

Submapping classes a loop's vertices by their angles; the lattice closes on the
turning at the vertices. A slot whose end is one rounded edge (the notch a wing root
cuts into a fuselage panel) or a disc with a bite out of it turns by 180 or 330
degrees along edges whose vertices are smooth, and no vertex classes close a lattice
on it.

Here the loop is cut into runs between its vertices that are no side (more than 45
degrees off straight), and a run that turns right (away from the face), on the
surface, by k quarter turns (rounded, or one more or fewer where that closes the
lattice) gets k new vertices, where its turning reaches the middle of each quarter;
each new vertex is given the run's turning over k (a corner of 270 degrees at the end
of the slot). The rest is submapped with them: a cut leaves each new corner, so the
blocks there meet the smooth boundary at 90 degrees each. Runs that turn left get
none (a block's corner at a smooth point of the boundary would be 180 degrees: the
arc of a disc with a bite out of it is left to other methods).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ._classify import nearest_classes
from ._graph import Graph, Run
from ._records import LoopEdge

# A vertex more than this off straight delimits a run (its class is no side).
_SIDE = np.radians(45.0)
# A new vertex closer than this fraction of an edge's parameter to the edge's ends is
# not made (the run's vertex is taken instead).
_END = 0.02


def edge_turning(points: np.ndarray, metric: np.ndarray | None) -> np.ndarray:
    """(n,) float: cumulative turning along a polyline, radians, counter-clockwise
    positive, measured on the surface with ``metric`` (the first fundamental form at
    each point; None: the plane's): 0 at the first point, the total at the last.

    The signed angle between directions a and b under a 2x2 form G is
    ``atan2(sqrt(det G) (a x b), a . G b)``; where G is degenerate (a pole) the
    plane's own angle is taken.
    """
    p = np.asarray(points, dtype=np.float64)
    if len(p) < 3:
        return np.zeros(len(p))
    d = np.diff(p, axis=0)
    keep = np.linalg.norm(d, axis=1) > 0.0
    a, b = d[:-1], d[1:]
    if metric is None:
        g = np.broadcast_to(np.eye(2), (len(a), 2, 2))
    else:
        g = np.asarray(metric, dtype=np.float64)[1:-1]
    det = g[:, 0, 0] * g[:, 1, 1] - g[:, 0, 1] * g[:, 1, 0]
    bad = ~(det > 0.0)
    g = np.where(bad[:, None, None], np.eye(2)[None], g)
    root = np.sqrt(np.where(bad, 1.0, det))
    cross = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]
    dot = np.einsum("ni,nij,nj->n", a, g, b)
    turn = np.arctan2(root * cross, dot)
    turn[~(keep[:-1] & keep[1:])] = 0.0  # a repeated point: no direction there
    return np.concatenate([[0.0], np.cumsum(turn), [float(np.sum(turn))]])


def bends(edges: Sequence[LoopEdge], outer: list[tuple[int, bool]], angles: np.ndarray
          ) -> list[tuple[int, float, float]]:
    """Where the outer loop's runs turn away from the face (to the right of the loop,
    counter-clockwise) by whole quarter turns along their edges (``edges``: the
    face's, flat; ``outer``: the loop as (edge, forward)).

    Returns
    -------
    list of (j, fraction, angle)
        Per new vertex: the loop edge ``outer[j]`` it lies on, the fraction of that
        edge's line (its own parameter, as its chains' ``fa`` and ``fb`` are), and the
        interior angle it is given. A bend that falls on a smooth vertex of the run
        (or within 2% of an edge from one) is given to that vertex: ``j`` is then
        the vertex and ``fraction`` -1.
    """
    a = np.asarray(angles, dtype=np.float64)
    m = len(outer)
    ends = [k for k in range(m) if abs(a[k] - np.pi) > _SIDE]
    if not ends:
        return []
    turns, fracs = [], []  # per loop edge, in loop direction
    for e, fwd in outer:
        edge = edges[e]
        pts, par, metric = edge.points, edge.param, edge.metric
        if not fwd:
            pts, par = pts[::-1], par[::-1]
            metric = None if metric is None else metric[::-1]
        # a polyline's turning at a point stands for the curve's around it: reached
        # half way along the segment before, complete half way along the one after
        cum = edge_turning(pts, metric)
        par = np.asarray(par, dtype=np.float64)
        turns.append(np.concatenate([[0.0], cum[:-1], cum[-1:]]))
        fracs.append(np.concatenate([par[:1], 0.5 * (par[:-1] + par[1:]), par[-1:]]))
    runs = []
    for i, start in enumerate(ends):
        stop = ends[(i + 1) % len(ends)]
        span = [(start + k) % m for k in range(((stop - start) % m) or m)]  # its edges
        # the run as samples: each edge's points, a smooth vertex's turning a step
        # between the last point of one edge and the first of the next
        where, cum, acc = [], [], 0.0
        for q, j in enumerate(span):
            if q:
                acc += float(np.pi - a[j])
            where += [(j, x) for x in range(len(turns[j]))]
            cum.append(acc + turns[j])
            acc += float(turns[j][-1])
        runs.append((span, where, np.concatenate(cum), acc))
    # only right turns (a slot's end) get vertices: a cut leaves each, splitting the
    # smooth boundary's 180 degrees between two blocks; a left turn's vertex would be
    # a block's corner of 180 degrees (a disc's arc: no lattice of its own)
    runs = [r for r in runs if r[3] < 0.0]
    out = []
    for (span, where, cum, acc), k in zip(runs, _quarters([r[3] for r in runs], a[ends])):
        for n in range(1, k + 1):
            want = acc * (n - 0.5) / k
            hit = np.flatnonzero(cum * np.sign(acc) >= want * np.sign(acc))
            if not hit.size or hit[0] == 0:
                continue
            h = int(hit[0])
            (j0, x0), (j1, x1) = where[h - 1], where[h]
            angle = float(np.pi - acc / k)
            if j0 != j1:
                out.append((j1, -1.0, angle))  # at the smooth vertex between them
                continue
            w = (want - cum[h - 1]) / (cum[h] - cum[h - 1])
            f = float(fracs[j0][x0] + w * (fracs[j0][x1] - fracs[j0][x0]))
            first, last = fracs[j0][0], fracs[j0][-1]
            if abs(f - first) <= _END * abs(last - first):
                if j0 != span[0]:
                    out.append((j0, -1.0, angle))  # the smooth vertex at the edge's start
            elif abs(f - last) <= _END * abs(last - first):
                if j0 != span[-1]:
                    out.append((span[span.index(j0) + 1], -1.0, angle))
            else:
                out.append((j0, f, angle))
    return out


def _quarters(turning: list[float], corners: np.ndarray) -> list[int]:
    """Quarter turns per run, near each run's turning, such that with the corners'
    classes the loop closes its lattice where it can (a bend of a run turning left is
    an end, of one turning right a corner): the nearest counts, then raised or lowered
    one at a time where that costs the least turning."""
    tau = np.abs(np.asarray(turning, dtype=np.float64))
    sign = np.sign(turning)
    k = np.rint(tau / (0.5 * np.pi)).astype(int)
    need = 4 - int(np.sum(2 - nearest_classes(corners))) - int(np.sum(sign * k))
    for _ in range(len(k) + 4):
        if need == 0:
            break
        step = np.where(sign == np.sign(need), 1, -1)  # the change of k that moves need toward 0
        ok = (sign != 0) & (k + step >= 0)
        if not ok.any():
            break
        cost = np.abs((k + step) * 0.5 * np.pi - tau) - np.abs(k * 0.5 * np.pi - tau)
        r = int(np.argmin(np.where(ok, cost, np.inf)))
        k[r] += step[r]
        need -= int(sign[r] * step[r])
    return [int(x) for x in k]


def bend_run(g: Graph, outer: list[tuple[int, bool]], angles: np.ndarray, found: list[tuple[int, float, float]]
             ) -> tuple[Run, np.ndarray, list[int]]:
    """The outer loop as a run with the new vertices of ``found`` (see :func:`bends`):
    its chains split there (at the provisional counts' nearest inner node).

    Returns
    -------
    run : Run
        One chain a vertex of the new loop.
    angles : (m',) float
        Its interior angles: the loop's, and the bends'.
    vertices : list of int
        Per vertex of ``run``, the loop's vertex it is, or -1 (a new one).
    """
    a = np.array(angles, dtype=np.float64)
    at_vertex = {j: ang for j, f, ang in found if f < 0}
    for j, ang in at_vertex.items():
        a[j] = ang
    # per loop edge, the fractions to split at (in loop direction)
    cuts: dict[int, list[tuple[float, float]]] = {}
    for j, f, ang in found:
        if f >= 0:
            cuts.setdefault(j, []).append((f, ang))
    run: Run = []
    out_angles: list[float] = []
    vertices: list[int] = []
    for j, (e, fwd) in enumerate(outer):
        (c,) = g.lines[e].chains
        pieces = [(c, fwd)]
        new_angles = []
        for f, ang in sorted(cuts.get(j, []), key=lambda x: x[0] if fwd else -x[0]):
            ch = g.chains[pieces[-1][0]]
            k = int(round((f - ch.fa) / (ch.fb - ch.fa) * ch.count))
            if not 0 < k < ch.count:
                continue  # within an interval of the piece's end at the provisional counts
            _, before, after = g.split_piece(pieces[-1], k, f)
            pieces[-1:] = [before, after]
            new_angles.append(ang)
        for q, piece in enumerate(pieces):
            run.append(piece)
            out_angles.append(float(a[j]) if q == 0 else new_angles[q - 1])
            vertices.append(j if q == 0 else -1)
    return run, np.array(out_angles), vertices


def turning_beside(g: Graph, run: Run) -> np.ndarray:
    """(m,) float: per vertex of a loop given as a run (the start of ``run[j]``), half
    the turning along each of the two pieces that meet there, radians,
    counter-clockwise positive, on the surface (the edges' metric): a loop's turning
    along its edges shared by their ends. A cut is straight (0)."""
    turn = np.zeros(len(run))
    for j, (c, fwd) in enumerate(run):
        ch = g.chains[c]
        ln = g.lines[ch.line]
        if ln.kind != "edge":
            continue
        e = g.edges[ln.edge]
        lo, hi = min(ch.fa, ch.fb), max(ch.fa, ch.fb)
        inside = (e.param > lo) & (e.param < hi)
        ends = [np.array([np.interp(f, e.param, e.points[:, k]) for k in range(2)]) for f in (lo, hi)]
        pts = np.concatenate([ends[0][None], e.points[inside], ends[1][None]])
        metric = None
        if e.metric is not None:
            forms = [np.array([[np.interp(f, e.param, e.metric[:, a, b]) for b in range(2)] for a in range(2)])
                     for f in (lo, hi)]
            metric = np.concatenate([forms[0][None], e.metric[inside], forms[1][None]])
        if (ch.fb < ch.fa) == fwd:  # the piece runs down the edge's parameter
            pts = pts[::-1]
            metric = None if metric is None else metric[::-1]
        turn[j] = edge_turning(pts, metric)[-1]
    return 0.5 * (turn + np.roll(turn, 1))
