"""An annulus: a smooth outer loop around one smooth hole, cut into four ring sectors.

A washer, a flange face around a bolt hole, the end of a tube: neither the butterfly
of the outer loop (the hole is larger than its central block) nor a ring inside a
block fits. The O-grid does: four straight cuts in the plane, from four points at
quarters of the outer loop's length (the first at its first vertex) to the points of
the hole in the same directions from the hole's centre; each sector is a block whose
outer and inner sides have the same count. The loops' vertices inside a sector are
nodes (each stretch between them gets its share of the sector's count by length).
"""

from __future__ import annotations

from collections.abc import Hashable, Mapping

import numpy as np

from ..errors import FaceError
from . import _geometry as geo
from ._records import Block, Cut, Decomposition, FaceLoops, Piece

__all__ = ["annulus"]


class _Run:
    """A loop in its oriented order, by 3-D length: position sigma from 0 to length."""

    def __init__(self, face: FaceLoops, oriented):
        edges = face.edges
        self.oriented = oriented
        self.edges = [edges[e] for e, _ in oriented]
        self.lengths = np.array([e.length for e in self.edges])
        self.starts = np.concatenate([[0.0], np.cumsum(self.lengths)[:-1]])
        self.length = float(self.lengths.sum())
        pts, sig = [], []
        for e, (_, fwd), s0 in zip(self.edges, oriented, self.starts):
            p, t = (e.points, e.param) if fwd else (e.points[::-1], 1.0 - e.param[::-1])
            pts.append(p[:-1])
            sig.append(s0 + t[:-1] * e.length)
        self.poly = np.concatenate(pts)
        self.sigma = np.concatenate(sig)

    def point(self, sigma: float) -> np.ndarray:
        s = np.concatenate([self.sigma, [self.length]])
        p = np.vstack([self.poly, self.poly[:1]])
        x = float(sigma) % self.length
        return np.array([np.interp(x, s, p[:, 0]), np.interp(x, s, p[:, 1])])


def _ray_hit(run: _Run, centre: np.ndarray, direction: np.ndarray) -> float:
    """Sigma of the nearest crossing of the ray from ``centre`` with the loop."""
    sa = run.sigma
    sb = np.concatenate([run.sigma[1:], [run.length]])
    t, u = geo.crossings(centre, direction, np.vstack([run.poly, run.poly[:1]]))
    with np.errstate(invalid="ignore"):
        ok = (t > 0) & (u >= 0) & (u <= 1)
    if not ok.any():
        return float("nan")
    k = int(np.flatnonzero(ok)[np.argmin(t[ok])])
    return float(sa[k] + u[k] * (sb[k] - sa[k]))


def _snap(run: _Run, sigmas: list[float]) -> list[float]:
    """Each sigma, or the vertex within 1e-6 of the loop's length of it."""
    out = []
    for s in sigmas:
        d = np.abs(run.starts - s % run.length)
        d = np.minimum(d, run.length - d)
        out.append(float(run.starts[int(np.argmin(d))]) if d.min() <= 1e-6 * run.length else float(s) % run.length)
    return out


def _nodes(run: _Run, splits: list[float], count: int, name: str) -> tuple[list[np.ndarray], list[list[int]]]:
    """Node positions per oriented edge and, per sector, the node index range on each
    edge it covers. ``splits`` are 4 sigmas in loop order (cyclic); each sector from
    splits[q] to splits[q + 1] gets ``count`` intervals."""
    L = run.length
    splits = [float(s) for s in splits]
    breaks = sorted(set(splits + [float(x) for x in run.starts]))
    per_edge: list[list[float]] = [[] for _ in run.edges]
    # fragments between consecutive breaks, cyclic
    frags = [(breaks[i], breaks[(i + 1) % len(breaks)] + (L if i == len(breaks) - 1 else 0.0)) for i in range(len(breaks))]
    split_set = sorted(float(s) % L for s in splits)
    for q in range(4):
        a = split_set[q]
        b = split_set[(q + 1) % 4] + (L if q == 3 else 0.0)
        if q < 3:
            mine = [(x, y) for x, y in frags if x >= a - 1e-12 * L and y <= b + 1e-12 * L]
        else:  # the last sector wraps past sigma = 0
            mine = [(x, y) for x, y in frags if x >= a - 1e-12 * L]
            mine += [(x, y) for x, y in frags if y <= split_set[0] + 1e-12 * L]
        lengths = np.array([y - x for x, y in mine])
        if len(mine) > count:
            raise FaceError(f"face {name!r}: a ring sector has {len(mine)} stretches for {count} intervals")
        share = lengths / lengths.sum() * (count - len(mine))
        c = 1 + np.floor(share).astype(int)
        rest = count - int(c.sum())
        c[np.argsort(-(share - np.floor(share)), kind="stable")[:rest]] += 1
        for (x, y), n in zip(mine, c):
            sig = np.linspace(x, y, int(n) + 1)
            j = int(np.searchsorted(run.starts, (x + 1e-12 * L) % L, side="right") - 1)
            per_edge[j].extend(((sig - run.starts[j]) / run.lengths[j]).tolist())
    fractions = []
    for j in range(len(run.edges)):
        f = np.array(sorted(set(np.round(per_edge[j], 14)) | {0.0, 1.0}))
        f = np.clip(f, 0.0, 1.0)
        f = f[np.concatenate([[True], np.diff(f) > 1e-12])]
        f[-1] = 1.0
        fractions.append(f)
    return fractions, split_set


def annulus(face: FaceLoops, oriented_loops, t: np.ndarray, density: float, name: str,
            fixed: Mapping[Hashable, int] | None = None) -> Decomposition:
    """The four ring sectors of a face with one hole (see the module's notes).

    Parameters
    ----------
    face : FaceLoops
    oriented_loops : the outer loop and the hole as ``_oriented`` gives them
    t : (edges,) float
        Target counts of the face's edges (flat order).
    density : float
        Intervals per unit plane length, for the cuts.
    fixed : mapping of edge id to int, optional
        Counts of every edge, kept (a face of a conformal shell): the nodes are then
        equally spaced along each edge, the loops need equal totals, and the sectors
        start at the outer nodes nearest to the quarters, their counts (the same on
        the hole) the nodes between.
    """
    (outer_o, _), (hole_o, _) = oriented_loops
    outer, hole = _Run(face, outer_o), _Run(face, hole_o)
    n_around = sum(t[e] for e, _ in outer_o)
    count = max(2, int(round(n_around / 4.0)), len(outer.edges), len(hole.edges))
    centre = geo.centroid(hole.poly)
    if not geo.inside(outer.poly, centre[None])[0]:
        raise FaceError(f"face {name!r}: the hole's centre is outside the outer loop; no ring fits")
    p_sig = [q * outer.length / 4.0 for q in range(4)]
    p_pts = [outer.point(s) for s in p_sig]
    q_sig = []
    for p in p_pts:
        d = p - centre
        s = _ray_hit(hole, centre, d / max(np.linalg.norm(d), 1e-300))
        if not np.isfinite(s):
            raise FaceError(f"face {name!r}: no point of the hole faces the outer loop's point {p}")
        q_sig.append(s)
    if fixed is not None and all(e.id in fixed for e in face.edges):
        o_frac, h_frac, p_sig, q_sig, sector = _fixed_nodes(outer, hole, fixed, centre, name)
    else:
        # the hole runs the other way round: its sectors in its own order are reversed
        p_sig = _snap(outer, p_sig)
        q_sig = _snap(hole, q_sig)
        o_frac, o_split = _nodes(outer, p_sig, count, name)
        order = np.argsort(q_sig)
        h_frac, h_split = _nodes(hole, [q_sig[k] for k in order], count, name)
        sector = [count] * 4

    edges = face.edges
    counts, points, params = {}, {}, {}

    def record(run: _Run, fracs):
        out = []
        for j, ((e, fwd), f) in enumerate(zip(run.oriented, fracs)):
            edge = edges[e]
            par = f if fwd else (1.0 - f[::-1])
            counts[edge.id] = len(par) - 1
            params[edge.id] = par
            points[edge.id] = np.column_stack([np.interp(par, edge.param, edge.points[:, 0]),
                                               np.interp(par, edge.param, edge.points[:, 1])])
            out.append((edge.id, fwd, f))
        return out

    o_rec, h_rec = record(outer, o_frac), record(hole, h_frac)

    def pieces(run: _Run, rec, a: float, b: float) -> tuple[Piece, ...]:
        """Pieces from sigma a to b (b > a, may wrap) along the run."""
        L = run.length
        out = []
        x = a
        while x < b - 1e-12 * L:
            xm = x % L
            if xm > L - 1e-12 * L:
                xm = 0.0
            j = int(np.searchsorted(run.starts, xm + 1e-12 * L, side="right") - 1)
            end = min(b, x + (run.starts[j] + run.lengths[j] - xm))
            fa = (xm - run.starts[j]) / run.lengths[j]
            fb = fa + (end - x) / run.lengths[j]
            ident, fwd, f = rec[j]
            ia, ib = int(np.argmin(np.abs(f - fa))), int(np.argmin(np.abs(f - fb)))
            n = len(f) - 1
            out.append(Piece("edge", ident, ia, ib) if fwd else Piece("edge", ident, n - ia, n - ib))
            x = end
        return tuple(out)

    p_pts = [outer.point(x) for x in p_sig]
    m = max(2, int(round(density * float(np.mean([np.linalg.norm(p_pts[k] - hole.point(q_sig[k])) for k in range(4)])))))
    cuts = []
    for k in range(4):
        a, b = p_pts[k], hole.point(q_sig[k])
        # the cut's ends are the edges' nodes there, exactly
        cut = a + np.linspace(0.0, 1.0, m + 1)[:, None] * (b - a)
        for poly, closed in ((outer.poly, True), (hole.poly, True)):
            if geo.segment_crosses(a, b, poly, closed=closed, margin=1e-3):
                raise FaceError(f"face {name!r}: a ring cut from {a} to {b} crosses the face's boundary")
        cuts.append(Cut(k, _frozen(cut)))
    blocks = []
    L_o, L_h = outer.length, hole.length
    for k in range(4):
        k1 = (k + 1) % 4
        a, b = p_sig[k], p_sig[k1] if k1 else L_o
        side0 = pieces(outer, o_rec, a, b)
        qa, qb = q_sig[k1], q_sig[k]
        if qb <= qa:
            qb += L_h
        side2 = pieces(hole, h_rec, qa, qb)
        side1 = (Piece("cut", k1, 0, m),)
        side3 = (Piece("cut", k, m, 0),)
        blk = Block((side0, side1, side2, side3), "ring sector")
        n0, n2 = sum(p.count for p in side0), sum(p.count for p in side2)
        if n0 != sector[k] or n2 != sector[k]:
            raise FaceError(f"face {name!r}: internal error, ring sector {k} has {n0} and {n2} intervals, "
                            f"not {sector[k]}")
        blocks.append(blk)
    return Decomposition("annulus", tuple(blocks), tuple(cuts), counts,
                         {k: _frozen(v) for k, v in points.items()}, {k: _frozen(v) for k, v in params.items()}, ())


def _fixed_nodes(outer: _Run, hole: _Run, fixed: Mapping[Hashable, int], centre: np.ndarray, name: str):
    """Nodes equally spaced along each edge with its fixed count; the four sectors'
    splits on both loops (sigmas) and their counts."""
    def nodes(run: _Run) -> tuple[list[np.ndarray], np.ndarray]:
        fracs, sig = [], []
        for e, s0 in zip(run.edges, run.starts):
            f = np.linspace(0.0, 1.0, int(fixed[e.id]) + 1)
            fracs.append(f)
            sig.append(s0 + f[:-1] * e.length)
        return fracs, np.concatenate(sig)

    o_frac, so = nodes(outer)
    h_frac, sh = nodes(hole)
    n = len(so)
    if len(sh) != n or n < 4:
        raise FaceError(f"face {name!r}: its ring sectors need as many intervals on the hole as on the outer loop "
                        f"(and at least 4): {len(sh)} and {n}")  # fmt: skip
    L = outer.length
    index = [0]
    for q in range(1, 4):
        d = np.abs(so - q * L / 4.0)
        k = int(np.argmin(d))
        k = min(max(k, index[-1] + 1), n - (4 - q))
        index.append(k)
    sector = [index[k + 1] - index[k] for k in range(3)] + [n - index[3]]
    p_sig = [float(so[k]) for k in index]
    d = outer.point(p_sig[0]) - centre
    hit = _ray_hit(hole, centre, d / max(np.linalg.norm(d), 1e-300))
    if not np.isfinite(hit):
        raise FaceError(f"face {name!r}: no point of the hole faces the outer loop's first vertex")
    gap = np.abs(sh - hit)
    j = [int(np.argmin(np.minimum(gap, hole.length - gap)))]
    for k in range(3):
        j.append((j[-1] - sector[k]) % n)
    q_sig = [float(sh[x]) for x in j]
    return o_frac, h_frac, p_sig, q_sig, sector


def _frozen(a: np.ndarray) -> np.ndarray:
    a = np.array(a, dtype=np.float64)
    a.flags.writeable = False
    return a
