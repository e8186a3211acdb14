"""The decomposition of one face: classes, topology, counts, geometry."""

from __future__ import annotations

from collections.abc import Hashable, Mapping, Sequence
from typing import Literal

import numpy as np

from ..errors import FaceError, InputError, OptionError
from . import _geometry as geo
from ._classify import CLASS_NAMES, closed_classes, deviation
from ._counts import solve_counts
from ._graph import Graph
from ._annulus import annulus
from ._holes import _Hole, ring_holes
from ._polar import butterfly, half_butterfly, polar
from ._records import Block, CountSystem, Cut, Decomposition, FaceLoops, Piece
from ._bends import bend_run, bends, turning_beside
from ._spike import cut_runout, cut_spikes, runout_steps, spikes
from ._submap import LatticeError, lattice_alignments, submap

Method = Literal["auto", "submap", "polar", "butterfly", "half", "annulus", "spike", "bends", "runout"]
_METHODS = ("auto", "submap", "polar", "butterfly", "half", "annulus", "spike", "bends", "runout")
_REAL_CORNER = np.radians(160.0)  # below this a vertex is a real corner for polar / butterfly
_TOPOLOGY_INTERVALS = 240
# what is left of a face with its spikes cut off (or its bends made vertices) is
# submapped within this of its classes
_REST_DEVIATION = np.radians(45.0)
# relative weights of the deviations from target counts: an edge's total (shared with
# other faces, set by the user's spacing), a piece of an edge (1), a cut (most cut
# counts follow from the edges'; the weight decides the free ones, across rings: at 0.1
# the short arcs at the ends of an elongated hole kept one interval, and the blocks
# beside them too)
_EDGE_WEIGHT, _CUT_WEIGHT = 4.0, 0.3
# the weight of a reflex vertex's lattice line missing the vertex it meets in the
# plane, an interval of offset (see lattice_alignments): dearer than most changes
# of one count, so that the lattice follows the outline's own alignments
_ALIGN_WEIGHT = 1.0


def _targets(face: FaceLoops, spacing, targets) -> np.ndarray:
    edges = face.edges
    if (spacing is None) == (targets is None):
        raise OptionError(f"face {face.name!r}: give exactly one of spacing= and targets=")
    if spacing is not None:
        if not (np.isfinite(spacing) and spacing > 0):
            raise OptionError(f"spacing must be > 0, got {spacing!r}")
        t = np.array([e.length / spacing for e in edges])
    else:
        missing = [e.id for e in edges if e.id not in targets]
        if missing:
            raise InputError(f"face {face.name!r}: no target count for edges {missing}")
        t = np.array([float(targets[e.id]) for e in edges])
        if np.any(~np.isfinite(t)) or np.any(t <= 0):
            raise InputError(f"face {face.name!r}: target counts must be > 0, got {t}")
    return np.maximum(t, 1.0)


def _oriented(face: FaceLoops):
    """Per loop: [(flat edge index, forward)], angles in that order; outer CCW, holes CW."""
    out, e0 = [], 0
    for i, loop in enumerate(face.loops):
        m = len(loop.edges)
        area = geo.signed_area(loop.polyline())
        want_ccw = i == 0
        if (area > 0) == want_ccw:
            ori = [(e0 + k, True) for k in range(m)]
            ang = np.array(loop.angles)
        else:
            ori = [(e0 + k, False) for k in reversed(range(m))]
            ang = np.array([loop.angles[(k + 1) % m] for k in reversed(range(m))])
        out.append((ori, ang))
        e0 += m
    return out


def _loop_terms(oriented, classes, nvar_of_edge):
    """Lattice closure of a loop: sum of counts along +i equals along -i, and for j."""
    rows = [{}, {}]
    d = 0
    for j, (e, _) in enumerate(oriented):
        if j > 0:
            d = (d + 2 - int(classes[j])) % 4
        sign = 1.0 if d < 2 else -1.0
        row = rows[d % 2]
        row[nvar_of_edge[e]] = row.get(nvar_of_edge[e], 0.0) + sign
    return rows


def _smooth_annulus(loops) -> bool:
    """One hole, and no vertex of either loop a real corner: the annulus's case."""
    return len(loops) == 2 and all(np.all(np.abs(a - np.pi) < np.pi - _REAL_CORNER) for _, a in loops)


def assign_intervals(
    face: FaceLoops,
    targets: Mapping[Hashable, float],
    *,
    fixed: Mapping[Hashable, int] | None = None,
) -> dict[Hashable, int]:
    """Integer counts of a face's edges that close every loop in the submap lattice.

    For every loop whose vertices can be classified (:func:`classify_vertices` with
    ``loop="outer"`` or ``"hole"``), the counts along +i equal those along -i and
    likewise for j. Counts are >= 1 and minimize ``sum |n - t| / t``.

    Parameters
    ----------
    face : FaceLoops
    targets : mapping edge id -> float
        Wanted counts (length / spacing).
    fixed : mapping edge id -> int, optional
        Counts that must be kept (edges already counted in a shell).

    Returns
    -------
    dict edge id -> int

    Raises
    ------
    FaceError
        When the fixed counts leave no solution.
    """
    t = _targets(face, None, targets)
    fixed = dict(fixed or {})
    edges = face.edges
    ids = {e.id: k for k, e in enumerate(edges)}
    unknown = set(fixed) - set(ids)
    if unknown:
        raise InputError(f"face {face.name!r}: fixed counts for edges not on it: {sorted(map(str, unknown))}")
    eqs = []
    for i, (ori, ang) in enumerate(_oriented(face)):
        cls = closed_classes(ang, 4 if i == 0 else -4)
        if cls is not None:
            eqs += _loop_terms(ori, cls, list(range(len(edges))))
    terms = [({k: 1.0}, t[k], 1.0 / t[k]) for k, e in enumerate(edges) if e.id not in fixed and not e.collapsed]
    fx = [({ids[i]: 1.0}, int(n)) for i, n in fixed.items()]
    x = solve_counts(len(edges), terms, eqs, fx, name=face.name)
    return {e.id: int(x[k]) for k, e in enumerate(edges)}


def decompose(
    face: FaceLoops,
    *,
    spacing: float | None = None,
    targets: Mapping[Hashable, float] | None = None,
    fixed: Mapping[Hashable, int] | None = None,
    equal: Sequence[tuple[Hashable, Hashable]] = (),
    method: Method = "auto",
    ring: float | None = 0.35,
    max_deviation: float = np.radians(45.0),
) -> Decomposition:
    """Cut a face into 4-sided blocks with matching counts.

    Parameters
    ----------
    face : FaceLoops
        The outer loop first, then the holes.
    spacing : float, optional
        Wanted 3-D spacing: an edge's target count is its length / spacing.
    targets : mapping edge id -> float, optional
        Target counts per edge instead of ``spacing``.
    fixed : mapping edge id -> int, optional
        Counts that must be kept exactly (edges shared with faces already counted).
    equal : sequence of (edge id, edge id)
        Edges that must get equal counts: one curve met twice by the loop (the two
        sides of a seam).
    method : {"auto", "submap", "polar", "butterfly", "half", "annulus", "spike", "bends", "runout"}
        How the outer loop is cut (``"half"``: a cap of two real corners, a half disc,
        in four blocks standing on its shorter side). ``"annulus"``: a face of one hole whose loops
        have no real corner (all vertices within 20 degrees of straight), cut into
        four ring sectors (the first thing ``"auto"`` tries on such a face).
        ``"spike"``: each tip sharper than 30 degrees beside a vertex of more than 300
        (a sliver wedge) is cut off as a block with a pole at the tip, and the rest
        submapped (see ``_spike``). ``"bends"``: the loop turns away from the face by
        quarter turns along its edges between its corners (a slot with a rounded
        end); new corners are put where it does, and the loop submapped with them
        (see ``_bends``). ``"runout"``: a loop that closes a lattice but for its
        seams (``equal``), its other edges across the strip all one way (the steps of
        a thread's run-out round a shank): the steps cut off by a block with a pole at
        a seam's end, the rest submapped (see ``_spike.cut_runout``).
        ``"auto"``: submapping (a run-out's cut, where its seams keep the lattice
        from closing) when its vertices close a
        lattice with no vertex more than ``max_deviation`` away from its class angle;
        else the polar split of a face with three or more real corners (below 160
        degrees) and none reflex (when submapping closes too, the one of the two whose
        blocks' Coons patches are the less skewed); else, with two real corners and
        none reflex, the half disc; else the butterfly of a cap; else, with spikes,
        ``"spike"``; else, with bends, ``"bends"``. A loop whose edges bend away from
        the face is not split from a centre (polar, half disc, butterfly): such a bend
        folds those blocks, or leaves cells with three points on one edge (the Onshape
        skin's faces 24 and 26, whose bends close no lattice, skewness 0.98).
    ring : float or None
        Each hole gets a ring of blocks at this fraction of its clearance to the
        surrounding block's boundary; None: the joining blocks reach the hole itself.
    max_deviation : float
        Radians; see ``method``.

    Returns
    -------
    Decomposition

    Raises
    ------
    FaceError
        When the face cannot be decomposed; the message says why.
    """
    if method not in _METHODS:
        raise OptionError(f"method must be one of {_METHODS}, got {method!r}")
    if ring is not None and not (0 < ring < 1):
        raise OptionError(f"ring must be in (0, 1) or None, got {ring!r}")
    name = face.name
    loops = _oriented(face)
    job = _job(face, loops, _targets(face, spacing, targets), dict(fixed or {}), ring, equal)
    t, fixed, density, angles, corners, convex = (job[k] for k in ("t", "fixed", "density", "angles", "corners",
                                                                    "convex"))
    holes, classes = job["holes"], job["classes"]
    submappable = classes is not None and not np.any(classes == 4)
    smooth = _smooth_annulus(loops)
    if method == "annulus" or (method == "auto" and smooth):
        if len(holes) != 1:
            raise FaceError(f"face {name!r}: the annulus needs exactly one hole, the face has {len(holes)}")
        try:
            return _keeping(annulus(face, loops, t, density, name, fixed), fixed, name)
        except FaceError:
            if method == "annulus":
                raise
    if method == "auto":
        # a loop whose edges bend away from the face (a slot's rounded end) is not
        # split from a centre (see above)
        plain = convex and not job["bent"]
        if submappable and deviation(angles, classes).max() <= max_deviation:
            method = "runout" if runout_steps(classes, _seam_pieces(job["outer"], job["ids"], equal)) else "submap"
        elif len(corners) >= 3 and plain:
            if not submappable:
                method = "polar"
            else:
                # both close: keep the one whose blocks are the less skewed
                tries, why = [], []
                for m in ("submap", "polar"):
                    try:
                        tries.append(_build(face, m, **job))
                    except FaceError as err:
                        why.append(err)
                if not tries:
                    raise why[0]
                return _keeping(min(tries, key=_skewness), fixed, name)
        elif len(corners) == 2 and plain:
            method = "half"
        elif len(corners) <= 1 and plain:
            method = "butterfly"
        elif spikes(angles):
            method = "spike"
        elif job["bent"]:
            method = "bends"
        else:
            raise FaceError(f"face {name!r}: its outer loop (angles {np.round(np.degrees(angles), 1)} degrees) "
                            "is neither submappable, nor convex with three or more corners, nor a cap")
    return _keeping(_build(face, method, **job), fixed, name)


def _job(face: FaceLoops, loops, t: np.ndarray, fixed: dict, ring: float | None,
         equal: Sequence[tuple[Hashable, Hashable]]) -> dict:
    """What building a decomposition needs to know of the face, computed once."""
    edges = face.edges
    ids = {e.id: k for k, e in enumerate(edges)}
    unknown = set(fixed) - set(ids)
    if unknown:
        raise InputError(f"face {face.name!r}: fixed counts for edges not on it: {sorted(map(str, unknown))}")
    strangers = {e for pair in equal for e in pair} - set(ids)
    if strangers:
        raise InputError(f"face {face.name!r}: equal counts for edges not on it: {sorted(map(str, strangers))}")
    (outer, angles), holes = loops[0], loops[1:]
    plane_len = np.array([np.linalg.norm(np.diff(e.points, axis=0), axis=1).sum() for e in edges])
    real = np.array([not e.collapsed for e in edges])
    density = float(t[real].sum() / plane_len[real].sum())  # intervals per unit plane length, for cuts
    # a collapsed edge has no 3-D length to count: like a cut, it wants the face's
    # density over its length in the plane, weakly (the blocks it bounds set it)
    t = np.where(real, t, np.maximum(1.0, density * plane_len))
    scale = max(1.0, _TOPOLOGY_INTERVALS / sum(t[e] for e, _ in outer))
    bent = bends(edges, outer, angles)
    return dict(t=t, fixed=fixed, ids=ids, equal=tuple(equal), ring=ring, classes=closed_classes(angles, 4),
                angles=angles, corners=[k for k in range(len(angles)) if angles[k] < _REAL_CORNER],
                convex=bool(np.all(angles < np.pi + np.radians(20))), outer=outer, holes=holes, density=density,
                bent=bent, scale=scale, prov=_provisional(t, scale))


def _provisional(t: np.ndarray, scale: float) -> np.ndarray:
    """The counts a layout is made at: the targets at the topology resolution, at least 2."""
    return np.maximum(2, np.rint(t * scale)).astype(int)


def _keeping(dec: Decomposition, fixed: Mapping[Hashable, int], name: str) -> Decomposition:
    """The decomposition, if it kept the fixed counts (an annulus cannot: its ring
    sectors take the hole's count from the outer loop's)."""
    wrong = {e: (n, dec.edge_counts[e]) for e, n in fixed.items() if dec.edge_counts[e] != n}
    if wrong:
        e, (want, got) = next(iter(wrong.items()))
        raise FaceError(f"face {name!r}: its {dec.method} cannot keep the fixed counts "
                        f"(edge {e}: {got} intervals, fixed {want})")
    return dec


def _skewness(dec: Decomposition) -> float:
    return max(geo.skewness(geo.coons(*dec.block_sides(k))) for k in range(len(dec.blocks)))


def _build(face, method, **job) -> Decomposition:
    g, method, used = _laid_out(face, method, job)
    _final_counts(g, job["t"], job["density"], job["fixed"], job["ids"], job["equal"], face.name)
    return _assemble(g, method, used)


def _laid_out(face, method, job: dict) -> tuple[Graph, str, tuple[str, ...]]:
    """:func:`_topology` at the topology resolution, or at twice it where the submap
    lattice does not close there: lattice lines that coincide at the coarser counts (a
    dead end where a cut from a reflex vertex meets another's line) may not at the
    finer. The one layout of both :func:`decompose` and :func:`count_system`."""
    try:
        return _topology(face, method, **job)
    except LatticeError:
        finer = 2.0 * job["scale"]
        return _topology(face, method, **dict(job, scale=finer, prov=_provisional(job["t"], finer)))


def _topology(face, method, *, t, fixed, ids, equal, ring, classes, angles, corners, convex, outer, holes, density,
              bent, scale, prov) -> tuple[Graph, str, tuple[str, ...]]:
    """The blocks and cuts of a face (at the topology resolution's provisional counts),
    the method's name and the outer loop's vertex classes."""
    name = face.name
    prov = prov.copy()
    if method == "submap" and classes is None:
        raise FaceError(f"face {name!r}: the outer loop's vertex angles cannot close a submap lattice")
    if method in ("polar", "butterfly", "half") and not convex:
        raise FaceError(f"face {name!r}: the {method} split needs an outer loop without reflex vertices "
                        f"(angles {np.round(np.degrees(angles), 1)} degrees)")

    if method == "submap":
        # provisional counts that close the lattice, at the topology resolution
        order = [e for e, _ in outer]
        eqs = _loop_terms(outer, classes, {e: i for i, e in enumerate(order)})
        terms = [({i: 1.0}, t[e] * scale, (_CUT_WEIGHT if face.edges[e].collapsed else 1.0) / (t[e] * scale))
                 for i, e in enumerate(order)]
        polys = [face.edges[e].points if fwd else face.edges[e].points[::-1] for e, fwd in outer]
        walls = [geo.loop_polygon(face.edges, ori) for ori, _ in holes]
        terms += [(row, 0.0, _ALIGN_WEIGHT) for row in lattice_alignments(polys, classes, walls)]
        x = solve_counts(len(order), terms, eqs, name=name)
        for i, e in enumerate(order):
            prov[e] = x[i]
    g = Graph(face, prov)
    obstacles = [_Hole(g, i + 1, ori, ang).poly for i, (ori, ang) in enumerate(holes)]
    if method == "submap":
        submap(g, g.loop_run(outer), classes, density * scale, obstacles, name)
        used = tuple(CLASS_NAMES[c - 1] for c in classes)
    elif method in ("spike", "bends"):
        if method == "spike":
            run, rest, vertices = cut_spikes(g, outer, angles, density * scale, name)
            what = "with its spikes cut off"
        else:
            if not bent:
                raise FaceError(f"face {name!r}: its outer loop turns by no quarter turn along its edges "
                                "between its corners")
            run, rest, vertices = bend_run(g, outer, angles, bent)
            what = "with vertices where its edges bend"
        left = closed_classes(rest, 4)
        if left is None or np.any(left == 4) or deviation(rest, left).max() > _REST_DEVIATION:
            # a vertex beside curved edges (a corner where a rounded edge begins)
            # classed by its angle less half their turning: the loop's turning along
            # its edges shared by their ends
            shared = rest - turning_beside(g, run)
            left = closed_classes(shared, 4)
            if left is None or np.any(left == 4) or deviation(shared, left).max() > _REST_DEVIATION:
                raise FaceError(f"face {name!r}: {what}, its outer loop (angles "
                                f"{np.round(np.degrees(rest), 1)} degrees) is not submappable")
        # provisional counts of what is left that close its lattice
        want = np.array(_chain_targets(g, t, density)) * scale
        eqs = _loop_terms(run, left, {c: i for i, (c, _) in enumerate(run)})
        terms = [({i: 1.0}, want[c], (_CUT_WEIGHT if _collapsed(g, c) else 1.0) / want[c])
                 for i, (c, _) in enumerate(run)]
        polys = [g.chain_points(c) if fwd else g.chain_points(c)[::-1] for c, fwd in run]
        terms += [(row, 0.0, _ALIGN_WEIGHT) for row in lattice_alignments(polys, left, obstacles)]
        x = solve_counts(len(run), terms, eqs, name=name)
        counts = np.array([ch.count for ch in g.chains])
        counts[[c for c, _ in run]] = x
        for pole in g.poles:
            counts[pole] = counts[g.opposite(pole)].sum()
        g.set_counts(counts)  # and forgets the points drawn at the old ones
        submap(g, run, left, density * scale, obstacles, name)
        of_vertex = {v: CLASS_NAMES[c - 1] for v, c in zip(vertices, left) if v >= 0}
        used = tuple(of_vertex.get(k, "end") for k in range(len(angles)))  # a tip: its block's pole, an end
    elif method == "runout":
        if classes is None:
            raise FaceError(f"face {name!r}: the outer loop's vertex angles cannot close a submap lattice")
        seams = _seam_pieces(outer, ids, equal)
        regions = cut_runout(g, outer, angles, classes, seams, density * scale, name)
        # provisional counts of the two loops and the pole block that close their lattices
        # and give the seams' sides equal counts
        want = np.array(_chain_targets(g, t, density)) * scale
        chains = sorted({c for loop, _ in regions for c, _ in loop} | {c for blk in g.blocks if blk is not None
                                                                      for side in blk for c, _ in side})
        index = {c: i for i, c in enumerate(chains)}
        eqs = [row for loop, cls in regions for row in _loop_terms(loop, cls, index)]
        eqs += _difference_rows(_block_rows(g), index)
        run = g.loop_run(outer)
        eqs += [{index[run[a][0]]: 1.0, index[run[b][0]]: -1.0} for a, b in seams]
        terms = [({i: 1.0}, want[c], (1.0 if g.chains[c].line < len(g.edges) else _CUT_WEIGHT) / want[c])
                 for i, c in enumerate(chains)]
        x = solve_counts(len(chains), terms, eqs, name=name)
        counts = np.array([ch.count for ch in g.chains])
        counts[chains] = x
        g.set_counts(counts)
        for loop, cls in regions:
            submap(g, loop, cls, density * scale, obstacles, name)
        used = tuple(CLASS_NAMES[c - 1] for c in classes)
    elif method == "polar":
        if len(corners) < 3:
            raise FaceError(f"face {name!r}: the polar split needs 3 or more corners, the loop has {len(corners)}")
        polar(g, outer, corners, density * scale, name)
        used = tuple("end" if k in corners else "side" for k in range(len(angles)))
    elif method == "half":
        if len(corners) != 2:
            raise FaceError(f"face {name!r}: the half-disc split needs 2 corners, the loop has {len(corners)}")
        half_butterfly(g, outer, corners, density * scale, name)
        used = tuple("end" if k in corners else "side" for k in range(len(angles)))
    else:
        butterfly(g, outer, angles, density * scale, name)
        used = ()
    if holes:
        ring_holes(g, [_Hole(g, i + 1, ori, ang) for i, (ori, ang) in enumerate(holes)], ring, density * scale, name)
        method = method + "+holes"
    _mirror_seams(g, ids, equal)
    return g, method, used


def _seam_pieces(outer, ids, equal) -> list[tuple[int, int]]:
    """The seams whose two sides are both on the outer loop, as pairs of its pieces'
    indices."""
    at = {e: i for i, (e, _) in enumerate(outer)}
    return [(at[ids[a]], at[ids[b]]) for a, b in equal if ids[a] in at and ids[b] in at]


def _mirror_seams(g: Graph, ids, equal) -> None:
    """Give the two sides of each seam the same nodes: where a cut meets one side
    (a hole's ring reaching across the seam), the other is split at the mirrored
    fraction (the sides run opposite ways along one curve), so that chain by chain
    their counts, and so their points, can be the same."""
    for a, b in equal:
        la, lb = g.lines[ids[a]], g.lines[ids[b]]
        for src, dst in ((la, lb), (lb, la)):
            for f in [g.chains[c].fb for c in src.chains[:-1]]:
                want = 1.0 - f
                for c in list(dst.chains):
                    ch = g.chains[c]
                    if min(ch.fa, ch.fb) + 1e-12 < want < max(ch.fa, ch.fb) - 1e-12:
                        k = int(round((want - ch.fa) / (ch.fb - ch.fa) * ch.count))
                        if 0 < k < ch.count:
                            g.split(c, k, want)
                        break


def _final_counts(g: Graph, t, density, fixed, ids, equal, name) -> None:
    terms, fx = [], []
    for e, ln in enumerate(g.lines[: len(g.edges)]):
        coef = {c: 1.0 for c in ln.chains}
        eid = g.edges[e].id
        if eid in fixed:
            fx.append((coef, int(fixed[eid])))
        else:
            terms.append((coef, t[e], (_CUT_WEIGHT if g.edges[e].collapsed else _EDGE_WEIGHT) / t[e]))
    want = _chain_targets(g, t, density)
    for e, ln in enumerate(g.lines[: len(g.edges)]):
        if g.edges[e].id in fixed and not g.edges[e].collapsed:
            # an edge whose count the shell fixed, above or below its target: its
            # pieces take their shares of that count (past a fifth off its target a
            # piece's deviation is priced alike however it is shared, and a cap's
            # circle at twice its target went 11, 24, 11, 24 round its butterfly)
            scale = int(fixed[g.edges[e].id]) / max(sum(want[c] for c in ln.chains), 1e-300)
            for c in ln.chains:
                want[c] = max(1.0, want[c] * scale)
    for c, tc in enumerate(want):
        if g.lines[g.chains[c].line].base:
            continue  # its count is its base's
        real = g.chains[c].line < len(g.edges) and not _collapsed(g, c)
        terms.append(({c: 1.0}, tc, (1.0 if real else _CUT_WEIGHT) / tc))
    seam_rows = _equal_rows(g, ids, equal)
    eqs = _difference_rows(_block_rows(g) + seam_rows)
    try:
        x = solve_counts(len(g.chains), terms, eqs, fx, name=name)
    except FaceError as first:
        if not equal:
            raise
        try:
            solve_counts(len(g.chains), terms, eqs[: len(eqs) - len(seam_rows)], fx, name=name)
        except FaceError:
            raise first from None
        pairs = ", ".join(f"{a} and {b}" for a, b in equal)
        raise FaceError(f"face {name!r}: its blocks cannot give the two sides of its seam (edges {pairs}) equal "
                        "counts: going round the surface, the steps of its boundary (a thread's run-out) do not "
                        "cancel, so no block lattice closes around it") from None
    g.set_counts(x)


def _difference_rows(pairs, index: Mapping[int, int] | None = None) -> list[dict[int, float]]:
    """Per pair of chain runs, the row ``sum(plus) - sum(minus)`` (over the variables
    ``index`` gives the chains; the chains themselves without it)."""
    rows = []
    for plus, minus in pairs:
        row: dict[int, float] = {}
        for sign, run in ((1.0, plus), (-1.0, minus)):
            for c in run:
                k = c if index is None else index[c]
                row[k] = row.get(k, 0.0) + sign
        rows.append(row)
    return rows


def _collapsed(g: Graph, c: int) -> bool:
    """Whether chain ``c`` lies on a collapsed edge (its target is weak, a cut's)."""
    line = g.chains[c].line
    return line < len(g.edges) and g.edges[line].collapsed


def _chain_targets(g: Graph, t, density) -> list[float]:
    """The wanted count of every chain: its share of its edge's, or a cut's length at
    the face's density (at least 1)."""
    out = []
    for c, ch in enumerate(g.chains):
        if ch.line < len(g.edges):
            tc = t[ch.line] * (ch.fb - ch.fa)
        else:
            tc = density * float(np.linalg.norm(np.diff(g.chain_points(c), axis=0), axis=1).sum())
        out.append(max(float(tc), 1.0))
    for pole in g.poles:
        out[pole] = sum(out[c] for c in g.opposite(pole))  # a collapsed side takes the count across from it
    return out


def _block_rows(g: Graph) -> list[tuple[tuple[int, ...], tuple[int, ...]]]:
    """Per block, its two pairs of opposite sides as the chains along each."""
    return [(tuple(c for c, _ in blk[a]), tuple(c for c, _ in blk[b]))
            for blk in g.blocks if blk is not None for a, b in ((0, 2), (1, 3))]


def _equal_rows(g: Graph, ids, equal) -> list[tuple[tuple[int, ...], tuple[int, ...]]]:
    """The chains of each pair of edges that must get equal counts: chain by chain
    where the two have the same nodes (a seam's sides, see ``_mirror_seams``; the
    second runs the other way), else their sums."""
    rows = []
    for a, b in equal:
        ca, cb = g.lines[ids[a]].chains, g.lines[ids[b]].chains
        if len(ca) == len(cb):
            rows += [((x,), (y,)) for x, y in zip(ca, reversed(cb))]
        else:
            rows.append((tuple(ca), tuple(cb)))
    return rows


def count_system(
    face: FaceLoops,
    *,
    spacing: float | None = None,
    targets: Mapping[Hashable, float] | None = None,
    equal: Sequence[tuple[Hashable, Hashable]] = (),
    method: Method = "auto",
    ring: float | None = 0.35,
) -> CountSystem:
    """The linear conditions a face's decomposition puts on its counts, for a solver
    that counts the face together with others (a conformal shell).

    The decomposition is the one :func:`decompose` makes with these arguments
    (``"auto"`` makes it once, to know the method it chooses); its
    blocks and cuts do not depend on the final counts, so any counts that meet these
    conditions (and keep every chain at least 1) can be given back to
    :func:`decompose` as ``fixed``, with ``method=CountSystem.method``.

    Returns
    -------
    CountSystem
    """
    if method not in _METHODS:
        raise OptionError(f"method must be one of {_METHODS}, got {method!r}")
    if method == "auto":
        method = decompose(face, spacing=spacing, targets=targets, equal=equal, ring=ring).method.split("+")[0]
    t = _targets(face, spacing, targets)
    edges = face.edges
    loops = _oriented(face)
    if method == "annulus":
        # any counts with the outer loop's total equal to the hole's
        (outer, _), ((hole, _),) = loops[0], loops[1:]
        return CountSystem("annulus", tuple(float(x) for x in t), {e.id: (k,) for k, e in enumerate(edges)},
                           ((tuple(k for k, _ in outer), tuple(k for k, _ in hole)),))
    job = _job(face, loops, t, {}, ring, equal)
    g, _, _ = _laid_out(face, method, job)
    return CountSystem(
        method,
        tuple(_chain_targets(g, job["t"], job["density"])),
        {g.edges[e].id: tuple(ln.chains) for e, ln in enumerate(g.lines[: len(g.edges)])},
        tuple(_block_rows(g) + _equal_rows(g, job["ids"], job["equal"])),
    )


def _assemble(g: Graph, method: str, classes) -> Decomposition:
    n_edges = len(g.edges)
    cut_of: dict[int, int] = {}
    pole_of: dict[int, int] = {}
    cuts, poles = [], []
    for c, ch in enumerate(g.chains):
        if c in g.poles:
            pole_of[c] = len(poles)
            poles.append(_frozen(g.chain_points(c)))
        elif ch.line >= n_edges:
            cut_of[c] = len(cuts)
            cuts.append(Cut(len(cuts), _frozen(g.chain_points(c))))

    def piece(c, fwd):
        ch = g.chains[c]
        if ch.line < n_edges:
            i = g.chain_start_index(c)
            a, b = i, i + ch.count
            return Piece("edge", g.edges[ch.line].id, a if fwd else b, b if fwd else a)
        kind, ident = ("pole", pole_of[c]) if c in pole_of else ("cut", cut_of[c])
        return Piece(kind, ident, 0 if fwd else ch.count, ch.count if fwd else 0)

    blocks = []
    for blk, role in zip(g.blocks, g.roles):
        if blk is None:
            continue
        sides = tuple(tuple(piece(c, f) for c, f in s) for s in blk)
        b = Block(sides, role)
        if any(not s for s in sides) or sum(p.count for p in sides[0]) != sum(p.count for p in sides[2]) or \
                sum(p.count for p in sides[1]) != sum(p.count for p in sides[3]):
            raise FaceError(f"face {g.face.name!r}: internal error, block {len(blocks)} has sides {sides}")
        blocks.append(b)
    counts = {g.edges[e].id: sum(g.chains[c].count for c in g.lines[e].chains) for e in range(n_edges)}
    points = {g.edges[e].id: _frozen(g.line_points(e)) for e in range(n_edges)}
    params = {g.edges[e].id: _frozen(g.line_params(e)) for e in range(n_edges)}
    return Decomposition(method, tuple(blocks), tuple(cuts), counts, points, params, tuple(classes), tuple(poles))


def _frozen(a: np.ndarray) -> np.ndarray:
    a = np.array(a, dtype=np.float64)
    a.flags.writeable = False
    return a
