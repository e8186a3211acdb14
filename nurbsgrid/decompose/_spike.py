"""Blocks with a pole: sliver spikes (a sharp tip beside a near-reversal) and run-outs
(the steps of a thread's end round a seam), each cut off as a block with a pole.

Where a boolean's intersection curve meets an edge of the face at a shallow angle (a
wing's root cut by the fuselage), the outline gets a tip of 5 to 15 degrees next to
a vertex of 340 to 350: a thin wedge of the face between the tip's two edges. No
lattice closes on those angles (the pair is a step whose walls are 75 degrees off
their lattice directions), and a 4-sided block with the tip for a corner is a sliver.

The wedge is cut off along the perpendicular from the reflex vertex to the tip's
other edge: a triangle with the tip, the reflex vertex and the foot of the cut,
gridded as one block whose side at the tip is collapsed (a pole; its rays fan out
from the tip), and the rest of the face, where the reflex vertex is now near 270
degrees and the foot near 90: a corner and an end of a submap lattice. Where the
wedge is about as long as the tip's other edge (the foot would fall at its end, or
the rest is nearer a lattice so), the cut goes to that edge's far vertex instead, and
the reflex vertex becomes a side of the rest.

A run-out (see :func:`cut_runout`) has no sharp tip: its pole is at a seam's end,
where the helix meets the seam, and takes the intervals of the steps that keep the
lattice from closing round the surface.
"""

from __future__ import annotations

import numpy as np

from ..errors import FaceError
from . import _geometry as geo
from ._classify import closed_classes, deviation
from ._graph import Graph, Run
from ._submap import lattice_directions

# A tip sharper than this beside a vertex of more than _REVERSAL is a spike.
_TIP = np.radians(30.0)
_REVERSAL = np.radians(300.0)


def spikes(angles: np.ndarray) -> list[tuple[int, int]]:
    """(tip, reflex) vertex pairs of a loop's interior angles (in loop order), each
    vertex in one pair at most."""
    a = np.asarray(angles, dtype=np.float64)
    m, used, out = len(a), set(), []
    for j in range(m):
        if a[j] >= _TIP or j in used:
            continue
        for r in ((j + 1) % m, (j - 1) % m):
            if a[r] > _REVERSAL and r not in used:
                out.append((j, r))
                used |= {j, r}
                break
    return out


def cut_spikes(g: Graph, outer: list[tuple[int, bool]], angles: np.ndarray, density: float,
               name: str) -> tuple[Run, np.ndarray, list[int]]:
    """Cut the spikes of the outer loop off as pole blocks (added to ``g``).

    A spike's cut runs from its reflex vertex to the tip's other edge: to the foot of
    the perpendicular on it, or to that edge's far vertex, whichever leaves the rest
    of the loop nearer a lattice (the least largest deviation of its vertices from
    their classes); on a tie the foot, whose block has no sharp corner but the tip.
    The far vertex is a choice only where the foot lies beyond the middle of that
    edge: closer to the tip, the wedge up to the far vertex is a sliver whose two
    sides along the tip's edges, opposite in its block, differ many times in length.

    Parameters
    ----------
    g : Graph
        Fresh (one chain an edge), at provisional counts.
    outer : list of (edge, forward)
        The outer loop, counter-clockwise; ``angles[j]`` is the interior angle at the
        start of ``outer[j]``.
    density : float
        Intervals per unit length in the plane, for the cuts' provisional counts.

    Returns
    -------
    run : Run
        The rest of the loop, one chain a vertex.
    angles : (m',) float
        Its interior angles (where a cut changed them, measured on the surface with
        the edges' metric; see ``_rest_angles``).
    vertices : list of int
        Per vertex of ``run``, the outer loop's vertex it is, or -1 (a cut's foot).

    Raises
    ------
    FaceError
        No spike, two spikes on one edge, or a cut that leaves the face.
    """
    run = g.loop_run(outer)
    m = len(run)
    pairs = spikes(angles)
    if not pairs:
        raise FaceError(f"face {name!r}: its outer loop has no spike (a tip beside a near-reversal)")
    # per slot (a vertex of the rest): its piece, angle and vertex; None once removed
    slots: list[list | None] = [[run[j], float(angles[j]), j] for j in range(m)]
    polygon = geo.loop_polygon(g.edges, outer)
    for t, r in pairs:
        ahead = r == (t + 1) % m  # the loop runs tip -> reflex along the edge between them
        before, after = (t - 1) % m, (t + 1) % m
        tip_piece, other = (run[t], run[before]) if ahead else (run[before], run[t])
        if any(slots[k] is None or slots[k][0] != run[k] for k in (before, t, after)):
            raise FaceError(f"face {name!r}: two spikes share an edge")
        r_node = g.start(run[r])
        p_r = g.position(r_node)
        far = g.start(other) if ahead else g.end(other)  # the other edge's vertex away from the tip
        foot_i, foot = _foot(g, other, p_r, tip_at_end=ahead)
        tip = g.position(g.start(tip_piece) if ahead else g.end(tip_piece))
        options = []
        for to_vertex in (False, True):
            q = g.position(far) if to_vertex else foot
            if q is None or _crosses(p_r, q, polygon):
                continue
            if to_vertex and options and np.linalg.norm(foot - tip) < 0.5 * np.linalg.norm(q - tip):
                continue  # the foot's wedge is short: to the far vertex, a sliver the edge long
            k = (before if ahead else after) if to_vertex else t
            at_r, at_k = _rest_angles(g, run, angles, t, r, ahead, q, to_vertex, foot_i)
            if not (0 < at_r < 2 * np.pi and 0 < at_k < 2 * np.pi):
                continue  # the cut leaves along an edge (a degenerate direction)
            rest = [None if x is None else x[1] for x in slots]
            rest[r], rest[k] = at_r, at_k
            if to_vertex:
                rest[t] = None
            left = np.array([x for x in rest if x is not None])
            classes = closed_classes(left, 4)
            worst = np.inf if classes is None else float(deviation(left, classes).max())
            options.append((worst, to_vertex, q, k, at_r, at_k))
        if not options:
            raise FaceError(f"face {name!r}: the cut off the spike at vertex {t} leaves the face")
        _, to_vertex, q, k, at_r, at_k = min(options, key=lambda o: o[0])
        count = max(1, int(round(density * np.linalg.norm(q - p_r))))
        if to_vertex:
            cut = g.add_cut(r_node, far, count)
            head = tail = other
        else:
            c_node, head, tail = g.split_piece(other, *foot_i)
            cut = g.add_cut(r_node, c_node, count)
        pole = g.add_pole(g.start(tip_piece) if ahead else g.end(tip_piece), g.chains[cut].count)
        if ahead:
            # (foot or far) -> tip along the other edge, tip -> r, r -> back along the cut
            along = tail
            g.add_block([[tip_piece], [(cut, True)], [along], [(pole, True)]], "pole")
            slots[before][0] = (cut, False) if to_vertex else head
            if not to_vertex:
                slots[t][0] = (cut, False)
        else:
            # r -> tip, tip -> (foot or far) along the other edge, back to r along the cut
            along = head
            g.add_block([[along], [(cut, False)], [tip_piece], [(pole, True)]], "pole")
            slots[before][0] = (cut, True)
            if not to_vertex:
                slots[t][0] = tail
        slots[r][1], slots[k][1] = at_r, at_k
        if to_vertex:
            slots[t] = None
        else:
            slots[t][2] = -1
        # the pole block's sides along the edges: equal provisional counts
        n = max(g.chains[tip_piece[0]].count, g.chains[along[0]].count)
        g.chains[tip_piece[0]].count = g.chains[along[0]].count = n
        g.chains[pole].count = g.chains[cut].count
    kept = [x for x in slots if x is not None]
    return [x[0] for x in kept], np.array([x[1] for x in kept]), [x[2] for x in kept]


def _foot(g: Graph, piece: tuple[int, bool], p: np.ndarray, *,
          tip_at_end: bool) -> tuple[tuple[int, float], np.ndarray | None]:
    """Where the perpendicular from ``p`` meets a chain of an edge (on the edge's own
    polyline): the intervals from the chain's start (its node a) nearest to it at the
    provisional counts, the fraction of the line there, and the point; None for the
    point when it is at an end, or within one interval of the far end (the cut to the
    far vertex is that cut). Within one interval of the tip (the chain's end when
    ``tip_at_end``, else its start) the foot keeps one interval to the tip: a short
    wedge, where the far vertex would cut a sliver the whole edge long."""
    c, _ = piece
    ch = g.chains[c]
    f, near = _nearest(g.edges[g.lines[ch.line].edge], p)
    i = int(round((f - ch.fa) / (ch.fb - ch.fa) * ch.count))
    if not min(ch.fa, ch.fb) < f < max(ch.fa, ch.fb):
        return (i, f), None
    if ch.count >= 2:
        i = min(i, ch.count - 1) if tip_at_end else max(i, 1)
    if not 0 < i < ch.count:
        return (i, f), None
    return (i, f), near


def _rest_angles(g: Graph, run: Run, angles: np.ndarray, t: int, r: int, ahead: bool, q: np.ndarray,
                 to_vertex: bool, foot_i: tuple[int, float]) -> tuple[float, float]:
    """The interior angles the rest of the loop has at the reflex vertex and at the
    cut's other end, once the wedge up to ``q`` is cut off.

    Measured on the surface (with the edges' metric, where the records have it) and,
    at a vertex, as its share of the vertex's own angle; at the foot of a
    perpendicular the edge runs straight on (180 degrees).
    """
    m = len(run)
    r_node = g.start(run[r])
    p_r = g.position(r_node)
    at_r = _share(g, run, r, angles, q, keep_first=ahead)
    if not to_vertex:
        c, fwd = run[(t - 1) % m] if ahead else run[t]
        ch = g.chains[c]
        f = foot_i[1]
        e = g.edges[g.lines[ch.line].edge]
        metric = _metric(e, f)
        # along the loop: back toward where the other edge comes from, on toward where it goes
        back, on = _beyond(e, f, up=not fwd), _beyond(e, f, up=fwd)
        at_k = _ccw(q, p_r, back, metric) if ahead else _ccw(q, on, p_r, metric)
        return at_r, at_k
    k = (t - 1) % m if ahead else (t + 1) % m
    return at_r, _share(g, run, k, angles, p_r, keep_first=not ahead)


def _share(g: Graph, run: Run, k: int, angles: np.ndarray, q: np.ndarray, *, keep_first: bool) -> float:
    """The part of vertex ``k``'s angle on one side of the line from it to ``q``: from
    its outgoing edge to that line (``keep_first``), or from the line to its
    incoming edge, as a share of the whole angle measured alike."""
    m = len(run)
    node = g.start(run[k])
    p = g.position(node)
    on = _along(g, run[k], from_start=True)
    back = _along(g, run[(k - 1) % m], from_start=False)
    line, f = g.nodes[node][1], g.nodes[node][2]
    metric = _metric(g.edges[g.lines[line].edge], f) if g.lines[line].kind == "edge" else None
    whole = _ccw(p, on, back, metric)
    part = _ccw(p, on, q, metric) if keep_first else _ccw(p, q, back, metric)
    return float(angles[k]) * part / whole if part < whole else float("nan")


def _along(g: Graph, piece: tuple[int, bool], *, from_start: bool) -> np.ndarray:
    """A point just along a piece from its start (or back from its end): the edge's
    next polyline point, or a cut's next point."""
    c, fwd = piece
    ch = g.chains[c]
    ln = g.lines[ch.line]
    if ln.kind != "edge":
        pts = g.run_points([piece])
        return pts[1] if from_start else pts[-2]
    if from_start:
        f, up = (ch.fa, True) if fwd else (ch.fb, False)
    else:
        f, up = (ch.fb, False) if fwd else (ch.fa, True)
    return _beyond(g.edges[ln.edge], f, up=up)


def _beyond(e, f: float, *, up: bool) -> np.ndarray:
    """The edge's first polyline point past the fraction ``f`` of it, going up (or
    down) its parameter."""
    n = len(e.param)
    i = int(np.searchsorted(e.param, f, side="right")) if up else int(np.searchsorted(e.param, f, side="left")) - 1
    return e.points[min(max(i, 0), n - 1)]


def _metric(e, f: float) -> np.ndarray | None:
    """The edge's metric at the fraction ``f`` of it (interpolated), or None."""
    if e.metric is None:
        return None
    return np.array([[np.interp(f, e.param, e.metric[:, i, j]) for j in range(2)] for i in range(2)])


def _ccw(at: np.ndarray, p: np.ndarray, q: np.ndarray, metric: np.ndarray | None = None) -> float:
    """The angle at ``at`` turning counter-clockwise from ``p`` to ``q``, in (0, 2 pi],
    measured with ``metric`` (a 2x2 first fundamental form; None: the plane's)."""
    u, v = p - at, q - at
    if not (np.any(u) and np.any(v)):
        return float("nan")  # no direction
    if metric is not None:
        try:
            root = np.linalg.cholesky(metric).T  # |root x|^2 = x^T metric x; keeps orientation
            u, v = root @ u, root @ v
        except np.linalg.LinAlgError:
            pass  # a degenerate metric (a pole): the plane's angles
    a = float(np.arctan2(u[0] * v[1] - u[1] * v[0], np.dot(u, v)))
    return a if a > 0 else a + 2.0 * np.pi


def _crosses(p: np.ndarray, q: np.ndarray, polygon: np.ndarray) -> bool:
    from ._geometry import segment_crosses

    return segment_crosses(p, q, polygon, closed=True)


def runout_steps(classes: np.ndarray, seams: list[tuple[int, int]]) -> tuple[int, list[int]] | None:
    """The lattice direction (an index of the submap's four) and the pieces of a loop
    that keep it from closing once each seam's two sides get equal counts: the steps
    of a thread's run-out, all one way across the strip, where going round the surface
    the boundary's own rise (a helix, straight on in the lattice) makes up for them;
    None when the loop can close. ``seams`` pairs indices of the loop's pieces."""
    dirs = lattice_directions(classes)
    sides = {k for pair in seams for k in pair}
    for axis in (0, 1):
        coef = np.array([0 if d % 2 != axis else (1 if d < 2 else -1) for d in dirs])
        if any(coef[a] + coef[b] != 0 for a, b in seams):
            continue  # a seam's sides run the same way: not a seam of this lattice
        steps = [k for k in range(len(dirs)) if coef[k] and k not in sides]
        if steps and len({int(coef[k]) for k in steps}) == 1:
            return dirs[steps[0]], steps
    return None


def cut_runout(g: Graph, outer: list[tuple[int, bool]], angles: np.ndarray, classes: np.ndarray,
               seams: list[tuple[int, int]], density: float, name: str) -> list[tuple[Run, np.ndarray]]:
    """Cut off a run-out's steps with a block that has a pole at a seam's end (added to
    ``g``); the two loops left, each with its vertex classes, to submap.

    Round a periodic face whose boundary steps one way across the strip (a thread's
    run-out: the helix drops by a step where the thread ends) the lattice cannot close
    with its seam's two sides equal: the helix's rise, which makes up for the steps on
    the surface, is straight on in the lattice. A straight cut from the seam's end to
    the first step's start leaves the seam a loop that closes; the piece cut off, the
    steps and the helix below them, is a block whose side at the seam's end is a pole,
    taking the steps' intervals (its side across: the first step, and a cut from that
    step's end straight on to the helix), and what is left of it (the rest of the
    steps, above the helix), submapped.

    Raises
    ------
    FaceError
        The loop's steps do not make a run-out, or no such cut stays in the face.
    """
    run = g.loop_run(outer)
    m = len(run)
    found = runout_steps(classes, seams)
    if found is None:
        raise FaceError(f"face {name!r}: its loop closes in the lattice with its seams' sides equal: no run-out")
    step_dir, steps = found
    dirs = lattice_directions(classes)
    sides = {k for pair in seams for k in pair}
    polygon = geo.loop_polygon(g.edges, outer)
    options = []
    for k in sorted(sides):
        for back in (True, False):  # the steps before the seam side's start, or after its end
            stretch, j = [], (k - 1) % m if back else (k + 1) % m
            while j not in sides and not set(steps) <= set(stretch):
                stretch.append(j)
                j = (j - 1) % m if back else (j + 1) % m
            if not set(steps) <= set(stretch):
                continue
            if back:
                stretch.reverse()
            tip = stretch[-1] if back else stretch[0]  # the piece at the seam's end: the helix
            if tip in steps or dirs[tip] % 2 == step_dir % 2:
                continue
            s = g.start(run[k]) if back else g.end(run[k])
            w = g.start(run[stretch[0]]) if back else g.end(run[stretch[-1]])
            ps, pw = g.position(s), g.position(w)
            if _crosses(pw, ps, polygon) or not geo.inside(polygon, (0.5 * (pw + ps))[None])[0]:
                continue
            options.append((float(np.linalg.norm(ps - pw)), k, back, stretch, tip, s, w))
    if not options:
        raise FaceError(f"face {name!r}: its run-out's steps (edges {steps}) cannot be cut off from a seam's end "
                        "by a straight cut inside the face")
    _, k, back, stretch, tip, s, w = min(options, key=lambda o: o[0])
    ps, pw = g.position(s), g.position(w)
    # the side across from the pole: the steps' pieces from w on (from the far end
    # back), then a cut from their end straight on to the helix
    group = []
    for j in (stretch if back else stretch[::-1]):
        if dirs[j] != step_dir:
            break
        group.append(j)
    if not back:
        group.reverse()
    r = g.end(run[group[-1]]) if back else g.start(run[group[0]])
    pr = g.position(r)
    way = _heading(g, run[group[-1]], at_end=True) if back else -_heading(g, run[group[0]], at_end=False)
    e_tip = g.edges[g.lines[g.chains[run[tip][0]].line].edge]
    margin = 1e-9 * float(np.ptp(polygon, axis=0).max())
    reach = geo.ray_hit(pr, way, [e_tip.points], margin=margin)
    first = geo.ray_hit(pr, way, [np.vstack([polygon, polygon[:1]])], margin=margin)
    if not np.isfinite(reach) or reach > first * (1 + 1e-9):
        raise FaceError(f"face {name!r}: the line on from its run-out's first step meets the boundary before "
                        "the helix")
    foot = pr + reach * way
    f, _ = _nearest(e_tip, foot)
    ch = g.chains[run[tip][0]]
    if ch.count < 2:
        counts = np.array([c.count for c in g.chains])
        counts[run[tip][0]] = 2
        g.set_counts(counts)
    if not min(ch.fa, ch.fb) < f < max(ch.fa, ch.fb):
        raise FaceError(f"face {name!r}: the line on from its run-out's first step meets the helix at its end")
    i = int(round((f - ch.fa) / (ch.fb - ch.fa) * ch.count))
    i = min(max(i, 1), ch.count - 1)
    foot_node, head, tail = g.split_piece(run[tip], i, f)
    main = g.add_cut(w, s, max(1, int(round(density * np.linalg.norm(ps - pw)))))
    across = g.add_cut(r, foot_node, max(1, int(round(density * np.linalg.norm(foot - pr)))))
    near = [run[j] for j in group]
    pole = g.add_pole(s, sum(g.chains[c].count for c, _ in near) + g.chains[across].count)
    rest = [j for j in stretch if j not in group and j != tip]
    on, before = _beyond(e_tip, f, up=run[tip][1]), _beyond(e_tip, f, up=not run[tip][1])
    metric = _metric(e_tip, f)
    if back:
        g.add_block([[tail], [(pole, True)], [(main, False)], near + [(across, True)]], "pole")
        left = [run[j] for j in rest] + [head, (across, False)]
        at_left = [_share(g, run, rest[0] if rest else tip, angles, foot, keep_first=True)]
        at_left += [float(angles[j]) for j in rest[1:]] + ([float(angles[tip])] if rest else [])
        at_left += [_ccw(foot, pr, before, metric)]
        ring = list(range(k, m)) + list(range(k))
        upper = [j for j in ring if j not in stretch]
        top = [run[j] for j in upper] + [(main, True)]
        at_top = [_share(g, run, k, angles, pw, keep_first=True)] + [float(angles[j]) for j in upper[1:]]
        at_top += [_share(g, run, stretch[0], angles, ps, keep_first=False)]
    else:
        g.add_block([[(pole, True)], [head], [(across, False)] + near, [(main, True)]], "pole")
        left = [tail] + [run[j] for j in rest] + [(across, True)]
        at_left = [_ccw(foot, on, pr, metric)] + [float(angles[j]) for j in rest]
        at_left += [_share(g, run, group[0], angles, foot, keep_first=False)]
        after = (stretch[-1] + 1) % m
        ring = list(range(after, m)) + list(range(after))
        upper = [j for j in ring if j not in stretch]
        top = [run[j] for j in upper] + [(main, False)]
        at_top = [_share(g, run, after, angles, ps, keep_first=True)] + [float(angles[j]) for j in upper[1:]]
        at_top += [_share(g, run, tip, angles, pw, keep_first=False)]
    regions = []
    for loop, at in [*_split_across(g, top, np.array(at_top), density), (left, np.array(at_left))]:
        cls = closed_classes(at, 4) if np.all(np.isfinite(at)) else None
        if cls is None or np.any(cls == 4):
            raise FaceError(f"face {name!r}: with its run-out's steps cut off, a loop left (angles "
                            f"{np.round(np.degrees(at), 1)} degrees) is not submappable")
        regions.append((g.track(loop), cls))
    return regions


def _split_across(g: Graph, loop: Run, at: np.ndarray, density: float,
                  slope: float = 0.1) -> list[tuple[Run, np.ndarray]]:
    """The loop, cut straight across between two of its side vertices (near 180
    degrees) that face each other (the line into the face square to the loop at one
    meets the other within ``slope`` of its length): the cut keeps the points of the
    two sides in step there (the run-out's band, whose helix and circle are cut at one
    angle round the surface). Recursively; the loop itself when no such pair."""
    n = len(loop)
    ends = [g.start(p) for p in loop]
    pts = np.array([g.position(v) for v in ends])
    poly = g.run_points(loop)[:-1]
    side = np.abs(at - np.pi) < np.radians(20.0)
    for i in np.flatnonzero(side):
        t = geo.tangent(g.run_points([loop[i]]))
        inward = np.array([-t[1], t[0]])
        rel = pts - pts[i]
        dist = rel @ inward
        off = np.abs(rel @ t)
        for j in np.flatnonzero(side & (dist > 0) & (off <= slope * np.maximum(dist, 1e-300))):
            if abs(int(j) - int(i)) in (1, n - 1) or _crosses(pts[i], pts[j], poly):
                continue
            if not geo.inside(poly, (0.5 * (pts[i] + pts[j]))[None])[0]:
                continue
            a, b = sorted((int(i), int(j)))
            cut = g.add_cut(ends[a], ends[b], max(1, int(round(density * float(np.linalg.norm(pts[b] - pts[a]))))))
            share = []
            for k, other in ((a, pts[b]), (b, pts[a])):
                prev = g.run_points([loop[k - 1]])
                nxt = g.run_points([loop[k]])
                whole = _ccw(pts[k], nxt[1], prev[-2])
                share.append(_ccw(pts[k], nxt[1], other) / whole)
            one = loop[a:b] + [(cut, False)]
            two = loop[b:] + loop[:a] + [(cut, True)]
            at_one = np.concatenate([[at[a] * share[0]], at[a + 1 : b], [at[b] * (1 - share[1])]])
            at_two = np.concatenate([[at[b] * share[1]], at[b + 1 :], at[:a], [at[a] * (1 - share[0])]])
            return _split_across(g, one, at_one, density, slope) + _split_across(g, two, at_two, density, slope)
    return [(loop, at)]


def _heading(g: Graph, piece: tuple[int, bool], *, at_end: bool) -> np.ndarray:
    """The unit direction in the plane of a piece of a whole edge, along the piece,
    leaving its start (or arriving at its end)."""
    c, fwd = piece
    pts = g.edges[g.lines[g.chains[c].line].edge].points
    return geo.tangent(pts if fwd else pts[::-1], at_end=at_end)


def _nearest(e, p: np.ndarray) -> tuple[float, np.ndarray]:
    """The point of an edge's polyline nearest to ``p`` (the foot of the perpendicular
    where there is one) and the edge's fraction there (its ``param``, as its nodes are)."""
    a, b = e.points[:-1], e.points[1:]
    d = b - a
    s = np.clip(np.einsum("ij,ij->i", p - a, d) / np.maximum(np.einsum("ij,ij->i", d, d), 1e-300), 0.0, 1.0)
    near = a + s[:, None] * d
    k = int(np.argmin(np.linalg.norm(near - p, axis=1)))
    return float(e.param[k] + s[k] * (e.param[k + 1] - e.param[k])), near[k]
