"""Submapping of an outer loop (Whiteley, Benzley & Blacker 1996).

With the vertex classes fixed and counts that close the loop, every vertex gets an
integer position in the block lattice (edge k runs ``count`` steps in one of the four
lattice directions). From each reflex vertex (a *corner*) a cut runs along a lattice
line into the face until it meets the boundary or an earlier cut; the lattice polygon
is then a set of rectangles, the blocks. Of the two lattice directions open at a
reflex vertex the cut takes the one that is shorter in the plane and crosses no hole.
In the plane a cut is straight between its two end points, its points at equal steps.
"""

from __future__ import annotations

import numpy as np

from ..errors import FaceError
from . import _geometry as geo
from ._graph import Graph, Run


class LatticeError(FaceError):
    """The submap's lattice, at the counts it was laid out with, does not close into
    blocks (a line from a reflex vertex meets no boundary, ends in a dead end, or a
    region overlaps itself): lines that coincide at those counts may not at finer ones."""


_DIRS = np.array([(1, 0), (0, 1), (-1, 0), (0, -1)])
# a vertex within this slope of a reflex vertex's lattice line in the plane is put on
# that line by the counts (see lattice_alignments)
_ALIGN_SLOPE = 0.1


def submap(g: Graph, outer: Run, classes: np.ndarray, density: float, obstacles: list[np.ndarray],
           name: str) -> None:
    """Cut a loop (already counted so that it closes) into lattice rectangles.

    ``outer`` runs once around it, one chain a vertex (``classes[j]`` is the class of
    the start of ``outer[j]``): the outer loop's edges, or what is left of them after
    cuts (see ``_spike``).
    """
    if np.any(classes == 4):
        raise FaceError(f"face {name!r}: a reversal vertex (360 degrees) cannot be submapped")
    run = list(outer)
    g.track(outer)  # the boundary's chains as the cuts below split them
    lat: dict[int, tuple[int, int]] = {}
    d = 0
    p = np.array([0, 0])
    dirs = []
    for j, piece in enumerate(run):
        if j > 0:
            d = (d + 2 - int(classes[j])) % 4
        dirs.append(d)
        lat[g.start(piece)] = (int(p[0]), int(p[1]))
        p = p + g.chains[piece[0]].count * _DIRS[d]
    if tuple(p) != (0, 0):
        raise FaceError(f"face {name!r}: the loop does not close in the block lattice (counts {p})")
    boundary = {c for c, _ in run}
    lattice_chains = list(boundary)
    vertex_dir = {g.start(piece): (dirs[j - 1], dirs[j]) for j, piece in enumerate(run)}

    def chain_ends(c):
        ch = g.chains[c]
        return np.array(lat[ch.a]), np.array(lat[ch.b])

    def cast(v, D):
        """First hit of the ray from node v along direction D: (t, node or None, chain, offset)."""
        P = np.array(lat[v])
        dv, pv = _DIRS[D], _DIRS[(D + 1) % 4]
        best = (np.inf, None, None, 0)
        for c in lattice_chains:
            A, B = chain_ends(c)
            tA, tB = int((A - P) @ dv), int((B - P) @ dv)
            oA, oB = int((A - P) @ pv), int((B - P) @ pv)
            ch = g.chains[c]
            if oA == oB:
                if oA != 0:
                    continue
                for t, node in ((tA, ch.a), (tB, ch.b)):
                    if 0 < t < best[0]:
                        best = (t, node, None, 0)
            elif tA == tB and tA > 0 and min(oA, oB) <= 0 <= max(oA, oB) and tA < best[0]:
                if oA == 0:
                    best = (tA, ch.a, None, 0)
                elif oB == 0:
                    best = (tA, ch.b, None, 0)
                else:
                    best = (tA, None, c, abs(oA))
        return best

    def hit_position(hit):
        t, node, c, off = hit
        if node is not None:
            return g.position(node)
        return g.chain_points(c)[off]

    for j, piece in enumerate(run):
        if classes[j] != 3:
            continue
        v = g.start(piece)
        if any(c not in boundary and v in (g.chains[c].a, g.chains[c].b) for c in lattice_chains):
            continue  # an earlier cut ended here and already split the reflex angle
        d_in, d_out = vertex_dir[v]
        options = []
        for D in (d_in, (d_out + 2) % 4):
            hit = cast(v, D)
            if not np.isfinite(hit[0]):
                continue
            pv, ph = g.position(v), hit_position(hit)
            crosses = any(geo.segment_crosses(pv, ph, ob, closed=True) for ob in obstacles)
            options.append((crosses, float(np.linalg.norm(ph - pv)), D, hit))
        if not options:
            raise LatticeError(f"face {name!r}: no lattice line from reflex vertex {j} meets the boundary")
        _, length, D, (t, node, c, off) = min(options, key=lambda o: (o[0], o[1]))
        if node is None:
            node = g.split(c, off)
            lat[node] = tuple(int(x) for x in np.array(lat[v]) + t * _DIRS[D])
            line = g.lines[g.chains[c].line].chains
            lattice_chains.append(line[line.index(c) + 1])
            if c in boundary:
                boundary.add(lattice_chains[-1])
        cut = g.add_cut(v, node, t)
        lattice_chains.append(cut)

    _blocks_from_lattice(g, lat, lattice_chains, boundary, outer, name)


def lattice_directions(classes: np.ndarray) -> list[int]:
    """The lattice direction (an index of ``_DIRS``) of each piece of a run whose
    vertex classes are ``classes``, the first along +i."""
    dirs, d = [], 0
    for j in range(len(classes)):
        if j > 0:
            d = (d + 2 - int(classes[j])) % 4
        dirs.append(d)
    return dirs


def lattice_alignments(polylines: list[np.ndarray], classes: np.ndarray, obstacles: list[np.ndarray],
                       slope: float = _ALIGN_SLOPE) -> list[dict[int, float]]:
    """Rows ``sum_k row[k] * count_k == 0`` that put a reflex vertex on the lattice line
    of the vertex its cut meets in the plane.

    From a reflex vertex each of its two lattice directions continues one of its
    edges. Where that line, straight on in the plane, first meets the boundary within
    ``slope`` (times its length) of another vertex, the lattice should put the two on
    one line, so that the cut runs between them; counts that miss it by a few
    intervals leave a sliver block and a node just beside the vertex. ``polylines[k]``
    is the run's piece k in the plane, along the run; ``obstacles`` are holes.
    """
    m = len(polylines)
    dirs = lattice_directions(classes)
    starts = np.array([poly[0] for poly in polylines])
    loop = np.vstack([np.concatenate([poly[:-1] for poly in polylines]), starts[:1]])
    walls = [loop] + [np.vstack([ob, ob[:1]]) for ob in obstacles]
    size = float(np.ptp(loop, axis=0).max())
    rows = []
    for j in range(m):
        if classes[j] != 3:
            continue
        ahead = ((dirs[j - 1], geo.tangent(polylines[j - 1], at_end=True)),
                 ((dirs[j] + 2) % 4, -geo.tangent(polylines[j])))
        for D, u in ahead:
            s = geo.ray_hit(starts[j], u, walls, margin=1e-9 * size)
            if not np.isfinite(s):
                continue
            gap = np.linalg.norm(starts - (starts[j] + s * u), axis=1)
            k = int(np.argmin(gap))
            if k == j or gap[k] > slope * s:
                continue
            across = _DIRS[(D + 1) % 4]
            row: dict[int, float] = {}
            i = j
            while i != k:
                row[i] = row.get(i, 0.0) + float(_DIRS[dirs[i]] @ across)
                i = (i + 1) % m
            row = {i: c for i, c in row.items() if c}
            if row:
                rows.append(row)
    return rows


def _blocks_from_lattice(g: Graph, lat, lattice_chains, boundary, outer_run, name) -> None:
    out: dict[int, dict[int, tuple[int, int, bool]]] = {}

    def add(u, v, c, fwd):
        d = np.sign(np.array(lat[v]) - np.array(lat[u]))
        D = int(np.flatnonzero((_DIRS == d).all(axis=1))[0])
        out.setdefault(u, {})[D] = (v, c, fwd)

    for c in lattice_chains:
        ch = g.chains[c]
        if c in boundary:
            continue  # boundary chains only with the face on their left, below
        add(ch.a, ch.b, c, True)
        add(ch.b, ch.a, c, False)
    for c, fwd in outer_run:
        add(g.start((c, fwd)), g.end((c, fwd)), c, fwd)

    used = set()
    for u0, outs in list(out.items()):
        for D0 in list(outs):
            if (u0, D0) in used:
                continue
            pieces, turns = [], []
            u, D = u0, D0
            while (u, D) not in used:
                used.add((u, D))
                v, c, fwd = out[u][D]
                pieces.append((c, fwd))
                for turn in (1, 0, -1):
                    if (D + turn) % 4 in out.get(v, {}):
                        break
                else:
                    raise LatticeError(f"face {name!r}: the submap lattice has a dead end")
                turns.append(turn)
                u, D = v, (D + turn) % 4
            if (u, D) != (u0, D0):
                raise LatticeError(f"face {name!r}: the submap lattice does not close into blocks")
            if turns.count(1) != 4 or -1 in turns:
                raise LatticeError(f"face {name!r}: a submap region has {turns.count(1)} corners and "
                                   f"{turns.count(-1)} reflex corners (the lattice polygon overlaps itself)")
            # corners are the nodes where the walk turns left: the end of piece i when turns[i] == 1
            corners = [i for i, t in enumerate(turns) if t == 1]
            # start side 0 along +i
            dirs = []
            for c, fwd in pieces:
                d = np.sign(np.array(lat[g.end((c, fwd))]) - np.array(lat[g.start((c, fwd))]))
                dirs.append(int(np.flatnonzero((_DIRS == d).all(axis=1))[0]))
            first = next(k for k in corners if dirs[(k + 1) % len(pieces)] == 0)
            order = pieces[first + 1 :] + pieces[: first + 1]
            kinks = [(k - first - 1) % len(pieces) for k in corners]
            sides, cur = [], []
            for i, p in enumerate(order):
                cur.append(p)
                if i in kinks:
                    sides.append(cur)
                    cur = []
            g.add_block(sides, "submap")

