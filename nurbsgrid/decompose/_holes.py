"""Holes: each in a block of its own, then an O-grid around it.

1. Every hole must lie inside one block of the outer loop's decomposition.
2. A block holding several holes is cut along a grid line of its own Coons patch,
   in the widest gap between the holes' extents, until each block holds one
   (``separate``).
3. Around a hole that is small in its block, lines of the block's patch cut off the
   rest so that the hole sits in a block reaching 20% of its extent beyond it on every
   side (``isolate``; the H of an H-O topology). Near the boundary that cut is left out.
4. The hole's block becomes an O-grid: four points on the hole, the hole's points
   nearest to the block's corners (so that the cuts from the corners meet the hole
   square to it; in the directions of the corners from the hole's centre where the
   nearest points do not keep the corners' order; the hole's own four corners when it
   has exactly four), an optional ring of four blocks at an offset ``ring`` times the
   clearance to the block's boundary (mitred at corners), and four blocks joining the
   ring (or the hole) to the block's sides by cuts from its corners (cubics leaving
   each corner along its bisector and meeting the ring along its normal).
"""

from __future__ import annotations

import numpy as np

from ..errors import FaceError
from . import _geometry as geo
from ._classify import closed_classes, deviation
from ._graph import Graph


_MARGIN = 0.2  # a hole's block reaches this fraction of its extent beyond it (a circle's: 1.8 times its perimeter)


class _Hole:
    def __init__(self, g: Graph, index: int, oriented, angles: np.ndarray):
        self.index = index
        self.oriented = oriented
        self.angles = angles
        self.poly = geo.loop_polygon(g.edges, oriented)
        self.centre = geo.centroid(self.poly)


def ring_holes(g: Graph, holes: list[_Hole], ring: float | None, density: float, name: str) -> None:
    groups: dict[int, list[_Hole]] = {}
    live = [b for b, blk in enumerate(g.blocks) if blk is not None]
    polys = {b: g.block_polygon(b) for b in live}
    for h in holes:
        for b in live:
            if geo.inside(polys[b], h.poly).all():
                groups.setdefault(b, []).append(h)
                break
        else:
            raise FaceError(f"face {name!r}: hole {h.index} is not inside one block of the outer loop's "
                            "decomposition (a cut from a reflex corner, or the boundary, crosses it)")
    for b, hs in groups.items():
        _separate(g, b, hs, ring, density, name)


def _extents(g: Graph, b: int, holes: list[_Hole]) -> tuple[np.ndarray, tuple[int, int]]:
    """(len(holes), 4) int: l0, l1, m0, m1 of each hole in block b's grid indices."""
    from scipy.spatial import cKDTree  # here: scipy.spatial costs about 1 s to import

    G = g.block_grid(b)
    tree = cKDTree(G.reshape(-1, 2))
    out = []
    for h in holes:
        _, k = tree.query(h.poly)
        li, mi = np.unravel_index(k, G.shape[:2])
        out.append((li.min(), li.max(), mi.min(), mi.max()))
    return np.array(out), (G.shape[0] - 1, G.shape[1] - 1)


def split_block(g: Graph, b: int, axis: int, k: int) -> tuple[int, int]:
    """Cut block b along its grid line l = k (axis 0) or m = k (axis 1); (low, high) blocks."""
    s = g.blocks[b]
    role = g.roles[b]
    if axis == 0:
        n0 = g.count(s[0])
        x = g.node_at(s[0], k)
        y = g.node_at(s[2], n0 - k)
        cut = g.add_cut(x, y, g.count(s[1]))
        s0a, s0b = g.split_side(b, 0, x)
        s2a, s2b = g.split_side(b, 2, y)
        low = [s0a, [(cut, True)], s2b, s[3]]
        high = [s0b, s[1], s2a, [(cut, False)]]
    else:
        n1 = g.count(s[1])
        x = g.node_at(s[1], k)
        y = g.node_at(s[3], n1 - k)
        cut = g.add_cut(x, y, g.count(s[0]))
        s1a, s1b = g.split_side(b, 1, x)
        s3a, s3b = g.split_side(b, 3, y)
        low = [s[0], s1a, [(cut, True)], s3b]
        high = [[(cut, False)], s1b, s[2], s3a]
    g.remove_block(b)
    return g.add_block(low, role), g.add_block(high, role)


def _separate(g: Graph, b: int, holes: list[_Hole], ring, density, name) -> None:
    if len(holes) == 1:
        b = _isolate(g, b, holes[0])
        _ogrid(g, b, holes[0], ring, density, name)
        return
    ext, n = _extents(g, b, holes)
    best = None
    for axis in (0, 1):
        iv = sorted(range(len(holes)), key=lambda h: ext[h, 2 * axis])
        reach = ext[iv[0], 2 * axis + 1]
        for h in iv[1:]:
            lo = ext[h, 2 * axis]
            if lo - reach >= 2:
                score = (lo - reach) / n[axis]
                if best is None or score > best[0]:
                    best = (score, axis, int((reach + lo) // 2))
            reach = max(reach, ext[h, 2 * axis + 1])
    if best is None:
        raise FaceError(f"face {name!r}: holes {[h.index for h in holes]} overlap in both directions of their "
                        "block; no grid line separates them")
    _, axis, k = best
    low, high = split_block(g, b, axis, k)
    _separate(g, low, [h for i, h in enumerate(holes) if ext[i, 2 * axis + 1] < k], ring, density, name)
    _separate(g, high, [h for i, h in enumerate(holes) if ext[i, 2 * axis + 1] >= k], ring, density, name)


def _isolate(g: Graph, b: int, hole: _Hole) -> int:
    for axis in (0, 1):
        ext, n = _extents(g, b, [hole])
        l0, l1, m0, m1 = ext[0]
        margin = _MARGIN * max(l1 - l0, m1 - m0, 1)
        lo_h, hi_h = (l0, l1) if axis == 0 else (m0, m1)
        lo, hi = int(np.floor(lo_h - margin)), int(np.ceil(hi_h + margin))
        # no strip narrower than a quarter of the hole between the hole's block and the boundary
        keep = max(2.0, 0.25 * max(l1 - l0, m1 - m0))
        if hi <= n[axis] - keep:
            b, _ = split_block(g, b, axis, hi)
        if lo >= keep:
            _, b = split_block(g, b, axis, lo)
    return b


def _hole_nodes(g: Graph, b: int, hole: _Hole, name: str) -> list[int]:
    sides = g.blocks[b]
    corners = [g.start(s[0]) for s in sides]
    dirs = np.array([g.position(c) - hole.centre for c in corners])
    theta_c = np.arctan2(dirs[:, 1], dirs[:, 0])
    run = g.loop_run(hole.oriented)
    cls = closed_classes(hole.angles, -4)
    if cls is not None and np.count_nonzero(cls == 3) == 4 and np.all(cls != 4) and \
            deviation(hole.angles, cls)[cls == 3].max() < np.radians(35):
        firsts = []
        for e, fwd in hole.oriented:
            cs = g.lines[e].chains
            firsts.append(g.start((cs[0], True)) if fwd else g.start((cs[-1], False)))
        v = [firsts[j] for j in np.flatnonzero(cls == 3)]
        th = np.array([np.arctan2(*(g.position(n) - hole.centre)[::-1]) for n in v])
        best = min(range(4), key=lambda s: sum(abs(np.angle(np.exp(1j * (th[(s - k) % 4] - theta_c[k]))))
                                               for k in range(4)))
        return [v[(best - k) % 4] for k in range(4)]
    pts = g.run_points(run)[:-1]
    total = pts.shape[0]
    th = np.arctan2(pts[:, 1] - hole.centre[1], pts[:, 0] - hole.centre[0])
    vidx, acc = [], 0
    for c, fwd in run:
        vidx.append(acc)
        acc += g.chains[c].count
    # node k: the hole's point nearest to corner k (the cut from the corner meets the
    # hole square to it); by direction from the centre where that does not order them
    dist = np.linalg.norm(pts[None] - np.array([g.position(c) for c in corners])[:, None], axis=2)
    picks = [int(np.argmin(d)) for d in dist]
    order = [(i - picks[0]) % total for i in picks]
    if len(set(picks)) < 4 or not 0 < order[3] < order[2] < order[1]:
        picks = [int(np.argmin(np.abs(np.angle(np.exp(1j * (th - theta_c[k])))))) for k in range(4)]
    # vertices the nodes may snap to: the hole's real corners
    firsts = {g.start((g.lines[e].chains[0], True)) if fwd else g.start((g.lines[e].chains[-1], False)): a
              for (e, fwd), a in zip(hole.oriented, hole.angles)}
    real = [v for v, (c, fwd) in zip(vidx, run)
            if abs(firsts.get(g.start((c, fwd)), np.pi) - np.pi) > np.radians(20)]
    idx = []
    for k in range(4):
        i = picks[k]
        near = [v for v in real if min(abs(v - i), total - abs(v - i)) <= total / 20]
        if near:
            v = min(near, key=lambda v: min(abs(v - i), total - abs(v - i)))
            # snapped to a vertex unless that merges two nodes
            if all(v != p for p in picks[:k] + picks[k + 1:]) and v not in idx:
                i = v
        idx.append(i)
    # walking the hole (clockwise) from point 0 meets 3, 2, 1
    fwd = [(i - idx[0]) % total for i in idx]
    if len(set(idx)) < 4 or not (0 < fwd[3] < fwd[2] < fwd[1]):
        raise FaceError(f"face {name!r}: hole {hole.index} is too coarse or too irregular for an O-grid "
                        f"(points {idx} of {total})")
    nodes = []
    start = g.start(run[0])
    for i in idx:
        run = g.loop_run(hole.oriented)
        first = next(j for j, p in enumerate(run) if g.start(p) == start)
        nodes.append(g.node_at(run[first:] + run[:first], i))
    return nodes


def _ogrid(g: Graph, b: int, hole: _Hole, ring: float | None, density: float, name: str) -> None:
    hs = _hole_nodes(g, b, hole, name)
    sides = g.blocks[b]
    corners = [g.start(s[0]) for s in sides]
    run = g.loop_run(hole.oriented)
    arcs = [g.between(run, hs[(k + 1) % 4], hs[k]) for k in range(4)]
    inner, anchors = [[p for p in a] for a in arcs], list(hs)
    if ring:
        from scipy.spatial import cKDTree

        box = g.block_polygon(b)
        clearance = float(cKDTree(box).query(hole.poly)[0].min())
        d = ring * clearance
        normals = geo.offset_normals(hole.poly)
        rs = [g.add_free_node(lambda gg, h=h: gg.position(h) + d * normals(gg.position(h))[0]) for h in hs]
        radials = [g.add_cut(hs[k], rs[k], round(d * density)) for k in range(4)]

        def off(base, pa, pb, count):
            p = geo.resample_index(base, count)
            return p + d * normals(p)

        ring_arcs = [g.add_cut(rs[(k + 1) % 4], rs[k], g.count(arcs[k]), base=arcs[k], fn=off) for k in range(4)]
        for k in range(4):
            g.add_block([arcs[k], [(radials[k], True)], [(ring_arcs[k], False)], [(radials[(k + 1) % 4], False)]],
                        "hole ring")
        inner, anchors = [[(ring_arcs[k], True)] for k in range(4)], rs
    anchor_normal = normals if ring else geo.offset_normals(hole.poly)
    joins = [g.add_cut(corners[k], anchors[k],
                       round(density * np.linalg.norm(g.position(corners[k]) - g.position(anchors[k]))),
                       fn=_join(g, sides[k], sides[k - 1], hs[k], anchor_normal))
             for k in range(4)]
    for k in range(4):
        g.add_block([sides[k], [(joins[(k + 1) % 4], True)], inner[k], [(joins[k], False)]], "hole join")
    g.remove_block(b)


def _join(g: Graph, after: list, before: list, foot: int, normals):
    """A cut from a block's corner to a ring point: a cubic leaving the corner along
    the bisector of the block's angle there and meeting the ring along its normal, so
    that neither end makes a sharp angle (the normal is the hole's at ``foot``)."""

    def fn(base, pa, pb, count):
        u1 = g.run_points(after)[1] - pa
        u2 = g.run_points(before)[-2] - pa
        bis = u1 / np.linalg.norm(u1) + u2 / np.linalg.norm(u2)
        nb = np.linalg.norm(bis)
        bis = bis / nb if nb > 1e-12 else np.array([-u1[1], u1[0]]) / np.linalg.norm(u1)
        n = normals(g.position(foot))[0]
        n = n / np.linalg.norm(n)
        L = np.linalg.norm(pb - pa) / 3.0
        p1, p2 = pa + L * bis, pb + L * n
        t = np.linspace(0.0, 1.0, count + 1)[:, None]
        return (1 - t) ** 3 * pa + 3 * (1 - t) ** 2 * t * p1 + 3 * (1 - t) * t**2 * p2 + t**3 * pb

    return fn
