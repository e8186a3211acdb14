"""Faces that submapping cannot close: n-sided faces and caps.

*Polar* (midpoint subdivision): a face of n >= 3 real corners and no reflex one is
cut from a centre point to the middle of each side into n blocks, one per corner (a
triangle into three, a pentagon into five). Block k has the corner's angle, two right
angles at the side midpoints and 360/n degrees at the centre.

*Butterfly* (O-H): a cap (one closed edge, or a loop with fewer than three real
corners) is cut at four points of its boundary into four arcs; a central block sits
inside and four blocks join it to the arcs. The central block's sides are the arcs
scaled towards the centre by ``alpha`` and blended with the straight chord (weight
``beta`` on the scaled arc): on a disc its corners have 90 + 90 beta degrees and the
outer blocks 135 - 45 beta, so beta = 1/3 balances them at 120 degrees.

*Half butterfly*: a cap of two real corners (a half disc) gets a central block on the
middle third of its shorter side and three blocks around it.
"""

from __future__ import annotations

import numpy as np

from ..errors import FaceError
from . import _geometry as geo
from ._graph import Graph


def polar(g: Graph, oriented, corners: list[int], density: float, name: str) -> None:
    """Midpoint subdivision of the outer loop at the given vertex indices (loop order)."""
    run = g.loop_run(oriented)
    vnodes = [g.start(run[k]) for k in corners]
    n = len(vnodes)
    sides = [g.between(run, vnodes[k], vnodes[(k + 1) % n]) for k in range(n)]
    mids = []
    for k in range(n):
        cnt = g.count(sides[k])
        if cnt < 2:
            raise FaceError(f"face {name!r}: side {k} has {cnt} interval; the midpoint split needs 2")
        mids.append(g.node_at(sides[k], cnt // 2))
    centre = g.add_free_node(lambda gg: np.mean([gg.position(m) for m in mids], axis=0))
    c0 = np.mean([g.position(m) for m in mids], axis=0)
    spokes = [g.add_cut(m, centre, round(density * np.linalg.norm(g.position(m) - c0))) for m in mids]
    run = g.loop_run(oriented)
    for k in range(n):
        first = g.between(run, vnodes[k], mids[k])
        second = g.between(run, mids[k - 1], vnodes[k])
        g.add_block([first, [(spokes[k], True)], [(spokes[k - 1], False)], second], "polar")


def butterfly(g: Graph, oriented, angles: np.ndarray, density: float, name: str,
              *, alpha: float = 0.5, beta: float = 1.0 / 3.0) -> None:
    """The O-H (butterfly) topology of a cap."""
    run = g.loop_run(oriented)
    total = g.count(run)
    if total < 4:
        raise FaceError(f"face {name!r}: a cap needs at least 4 intervals around, got {total}")
    # start at the sharpest vertex; the other three at quarters of the count, snapped to vertices near them
    vertex_nodes = [g.start(p) for p in run]
    start = int(np.argmin(angles))
    order = run[start:] + run[:start]
    idx, acc = {}, 0
    for p in order:
        idx[g.start(p)] = acc
        acc += g.chains[p[0]].count
    vidx = {v: idx[v] for v in vertex_nodes}
    picks = [0]
    for q in (1, 2, 3):
        want = q * total / 4
        near = [k for k in vidx.values() if abs(k - want) <= total / 16 and k > picks[-1]]
        k = min(near, key=lambda k: abs(k - want)) if near else int(round(want))
        picks.append(max(k, picks[-1] + 1))
    if picks[-1] >= total:
        raise FaceError(f"face {name!r}: cannot place four butterfly points on {total} intervals")
    ps = []
    for k in picks:
        ps.append(g.node_at(order, k))
        run = g.loop_run(oriented)  # splits change the run; indices from ps[0] stay
        first = next(i for i, p in enumerate(run) if g.start(p) == ps[0])
        order = run[first:] + run[:first]
    c = geo.centroid(g.run_points(order)[:-1])
    qs = [g.add_free_node(lambda gg, p=p: c + alpha * (gg.position(p) - c)) for p in ps]
    run = g.loop_run(oriented)
    arcs = [g.between(run, ps[k], ps[(k + 1) % 4]) for k in range(4)]

    def inner(base, pa, pb, count):
        scaled = c + alpha * (geo.resample_index(base, count) - c)
        t = np.linspace(0.0, 1.0, count + 1)[:, None]
        return (1 - beta) * ((1 - t) * pa + t * pb) + beta * scaled

    spokes = [g.add_cut(ps[k], qs[k], round(density * (1 - alpha) * np.linalg.norm(g.position(ps[k]) - c)))
              for k in range(4)]
    sides = [g.add_cut(qs[k], qs[(k + 1) % 4], g.count(arcs[k]), base=arcs[k], fn=inner) for k in range(4)]
    for k in range(4):
        g.add_block([arcs[k], [(spokes[(k + 1) % 4], True)], [(sides[k], False)], [(spokes[k], False)]], "cap")
    g.add_block([[(sides[k], True)] for k in range(4)], "cap centre")


def half_butterfly(g: Graph, oriented, corners: list[int], density: float, name: str, *, alpha: float = 0.5) -> None:
    """A cap of two real corners (a half disc: an arc on its diameter) in four blocks:
    half a butterfly.

    The corners A and B split the loop into the base (the shorter run, the diameter)
    and the arc. The arc is cut at a quarter and three quarters of its count (q2 near B,
    q1 near A), the central block's far corners c_k are ``alpha`` of the way from the
    base's middle O to q_k, and its near corners p_k are cut from the base below them
    (at 0.325 and 0.675 of its count, where they stand on a half disc); one block sits
    at each corner (A, p1, c1, q1 and p2, B, q2, c2) and one between the central block
    and the middle of the arc. On a half disc its corners have 90 and 135 degrees,
    where one block would have two of 180 on the arc.
    """
    run = g.loop_run(oriented)
    a, b = (g.start(run[k]) for k in corners)
    s1, s2 = g.between(run, a, b), g.between(run, b, a)
    if np.linalg.norm(np.diff(g.run_points(s2), axis=0), axis=1).sum() < \
            np.linalg.norm(np.diff(g.run_points(s1), axis=0), axis=1).sum():
        a, b = b, a  # the base (the shorter run) runs from a to b
    base = g.between(run, a, b)
    n, m = g.count(base), g.count(g.between(run, b, a))
    if n < 3 or m < 4:
        raise FaceError(f"face {name!r}: a half disc needs 3 intervals on its base and 4 on its arc, got {n} and {m}")
    k1 = min(max(1, round(0.325 * n)), n // 2)
    p1 = g.node_at(base, k1)
    base = g.between(g.loop_run(oriented), a, b)
    p2 = g.node_at(base, n - k1)
    arc = g.between(g.loop_run(oriented), b, a)
    q2 = g.node_at(arc, m // 4)
    arc = g.between(g.loop_run(oriented), b, a)
    q1 = g.node_at(arc, m - m // 4)

    def o(gg):
        return 0.5 * (gg.position(a) + gg.position(b))

    c1 = g.add_free_node(lambda gg: o(gg) + alpha * (gg.position(q1) - o(gg)))
    c2 = g.add_free_node(lambda gg: o(gg) + alpha * (gg.position(q2) - o(gg)))

    def cut(x, y):
        return g.add_cut(x, y, round(density * float(np.linalg.norm(g.position(y) - g.position(x)))))

    p1c1, p2c2, c1c2, c1q1, c2q2 = cut(p1, c1), cut(p2, c2), cut(c1, c2), cut(c1, q1), cut(c2, q2)
    run = g.loop_run(oriented)
    g.add_block([g.between(run, a, p1), [(p1c1, True)], [(c1q1, True)], g.between(run, q1, a)], "half cap")
    g.add_block([g.between(run, p1, p2), [(p2c2, True)], [(c1c2, False)], [(p1c1, False)]], "half cap centre")
    g.add_block([g.between(run, p2, b), g.between(run, b, q2), [(c2q2, False)], [(p2c2, False)]], "half cap")
    g.add_block([[(c1c2, True)], [(c2q2, True)], g.between(run, q2, q1), [(c1q1, False)]], "half cap")
