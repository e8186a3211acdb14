"""Block decomposition of a face's loops, in the plane (no CAD)."""

from __future__ import annotations

import numpy as np
import pytest

from nurbsgrid.decompose import (
    FaceLoops,
    Loop,
    LoopEdge,
    assign_intervals,
    classify_vertices,
    coons,
    count_system,
    decompose,
)
from nurbsgrid.errors import FaceError, InputError, OptionError
from nurbsgrid.metrics import quality


# ---------------------------------------------------------------- faces in the plane
def polygon_loop(verts, prefix: str, n: int = 2) -> Loop:
    """A loop of straight edges through ``verts``; interior angles on the left."""
    v = np.asarray(verts, dtype=float)
    m = len(v)
    edges, angles = [], []
    for k in range(m):
        a, b = v[k], v[(k + 1) % m]
        edges.append(LoopEdge(f"{prefix}{k}", float(np.linalg.norm(b - a)), a + np.linspace(0, 1, n)[:, None] * (b - a)))
        d1, d2 = v[k - 1] - v[k], b - a
        angles.append((np.arctan2(d1[1], d1[0]) - np.arctan2(d2[1], d2[0])) % (2 * np.pi))
    return Loop(tuple(edges), np.array(angles))


def circle_loop(c, r, prefix: str, *, hole: bool = False, pieces: int = 1, n: int = 64) -> Loop:
    edges = []
    for k in range(pieces):
        th = np.linspace(2 * np.pi * k / pieces, 2 * np.pi * (k + 1) / pieces, n // pieces + 1)
        th = -th if hole else th
        pts = np.column_stack([c[0] + r * np.cos(th), c[1] + r * np.sin(th)])
        edges.append(LoopEdge(f"{prefix}{k}", 2 * np.pi * r / pieces, pts))
    return Loop(tuple(edges), np.full(pieces, np.pi))


PLATE = [(0, 0), (3, 0), (3, 2), (0, 2)]
OUTLINES = {
    "rectangle": [(0, 0), (2, 0), (2, 1), (0, 1)],
    "L": [(0, 0), (2, 0), (2, 1), (1, 1), (1, 2), (0, 2)],
    "T": [(0, 0), (1, 0), (1, 1), (2, 1), (2, 2), (-1, 2), (-1, 1), (0, 1)],
    "U": [(0, 0), (3, 0), (3, 2), (2, 2), (2, 1), (1, 1), (1, 2), (0, 2)],
    "two reflex steps": [(0, 0), (3, 0), (3, 1), (2, 1), (2, 2), (1, 2), (1, 3), (0, 3)],
    "pentagon": [(np.cos(a), np.sin(a)) for a in np.linspace(0, 2 * np.pi, 6)[:-1] + np.pi / 2],
    "fillet pentagon": [(0, 0), (2, 0), (2, 1), (1.5, 1.6), (0, 2)],
    "triangle": [(0, 0), (1, 0), (0.5, 0.9)],
    # a wedge between a tip of 18 degrees and a vertex of 346 (a boolean's cut at a
    # shallow angle): cut off as a block with a pole
    "spike": [(0, 0), (1.6, 0), (2.3, 0.05), (2.15, 0), (3, 0), (3, 0.6), (0, 0.6)],
    # a step in the bottom edge right below a notch's reflex vertex (the screw's
    # run-out, face 3): one cut joins the two
    "notch above a step": [(0, 0), (6.4, 0), (6.4, -1), (9, -1), (9, 4), (6.2, 4), (6.4, 2), (3, 2), (3, 4),
                           (0, 4)],
}


def half_disc_loop(r: float = 1.0, n: int = 64) -> Loop:
    """An arc of radius r on its diameter: two edges, two corners of 90 degrees."""
    th = np.linspace(0.0, np.pi, n + 1)
    arc = LoopEdge("arc", np.pi * r, np.column_stack([r * np.cos(th), r * np.sin(th)]))
    diameter = LoopEdge("diameter", 2 * r, np.column_stack([np.linspace(-r, r, 9), np.zeros(9)]))
    return Loop((diameter, arc), np.full(2, np.pi / 2))


# a fuselage's nose panel notched by a wing root, its edge at the nose one point of
# the surface (a collapsed edge: no length, any count)
NOSE_PANEL = [(0, 0), (1.4, 0), (1.4, 0.8), (1.7, 0.8), (1.7, 0), (3, 0), (3, 1), (0, 1)]


def collapsed_loop(verts, prefix: str, collapsed: int) -> Loop:
    """``polygon_loop`` with edge ``collapsed`` of length 0 (a pole in the plane)."""
    loop = polygon_loop(verts, prefix)
    e = loop.edges[collapsed]
    edges = list(loop.edges)
    edges[collapsed] = LoopEdge(e.id, 0.0, e.points, collapsed=True)
    return Loop(tuple(edges), loop.angles)


def rounded_slot_loop() -> Loop:
    """A 3 x 1 plate with a slot up from its bottom edge whose end is a half circle:
    the circle's ends are smooth vertices (180 degrees), the loop turns by -180
    degrees along it."""
    th = np.linspace(np.pi, 0.0, 33)
    arc = np.column_stack([1.5 + 0.2 * np.cos(th), 0.6 + 0.2 * np.sin(th)])
    pts = [np.array([[0, 0], [1.3, 0]]), np.array([[1.3, 0], [1.3, 0.6]]), arc, np.array([[1.7, 0.6], [1.7, 0]]),
           np.array([[1.7, 0], [3, 0]]), np.array([[3, 0], [3, 1]]), np.array([[3, 1], [0, 1]]),
           np.array([[0, 1], [0, 0]])]
    edges = tuple(LoopEdge(f"e{k}", float(np.linalg.norm(np.diff(q, axis=0), axis=1).sum()), np.asarray(q, float))
                  for k, q in enumerate(pts))
    return Loop(edges, np.radians([90, 90, 180, 180, 90, 90, 90, 90]))


def bitten_disc_loop() -> Loop:
    """A unit disc with a square bite out of its right side: one arc of 315 degrees
    between corners of 67.5 beside two reflex corners of 270."""
    y = np.sin(np.radians(22.5))
    x0 = np.cos(np.radians(22.5))
    th = np.linspace(np.radians(22.5), np.radians(337.5), 129)
    arc = np.column_stack([np.cos(th), np.sin(th)])
    pts = [arc, np.array([[x0, -y], [x0 - 0.4, -y]]), np.array([[x0 - 0.4, -y], [x0 - 0.4, y]]),
           np.array([[x0 - 0.4, y], [x0, y]])]
    edges = tuple(LoopEdge(f"e{k}", float(np.linalg.norm(np.diff(q, axis=0), axis=1).sum()), np.asarray(q, float))
                  for k, q in enumerate(pts))
    return Loop(edges, np.radians([67.5, 67.5, 270, 270]))


def _face(name: str) -> FaceLoops:
    if name == "nose panel":
        return FaceLoops((collapsed_loop(NOSE_PANEL, "e", 7),), name)
    if name == "rounded slot":
        return FaceLoops((rounded_slot_loop(),), name)
    if name == "bitten disc":
        return FaceLoops((bitten_disc_loop(),), name)
    if name == "half disc":
        return FaceLoops((half_disc_loop(),), name)
    if name == "washer":
        return FaceLoops((circle_loop((0, 0), 1.0, "c"), circle_loop((0, 0), 0.4, "h", hole=True)), name)
    if name == "washer of two edges, hole off centre":
        return FaceLoops((circle_loop((0, 0), 1.0, "c", pieces=2), circle_loop((0.2, 0.1), 0.35, "h", hole=True)), name)
    if name in OUTLINES:
        return FaceLoops((polygon_loop(OUTLINES[name], "e"),), name)
    plate = polygon_loop(PLATE, "e")
    holes = {
        "disc": [],
        "disc of two edges": [],
        "1 hole": [circle_loop((1.5, 1.0), 0.35, "h", hole=True)],
        "2 holes": [circle_loop((0.8, 1.0), 0.35, "h", hole=True), circle_loop((2.2, 1.0), 0.35, "g", hole=True)],
        "5 holes": [circle_loop(c, 0.2, f"h{i}_", hole=True)
                    for i, c in enumerate([(0.6, 0.5), (0.6, 1.5), (1.5, 1.0), (2.4, 0.5), (2.4, 1.5)])],
        "hole near the boundary": [circle_loop((1.5, 0.4), 0.3, "h", hole=True)],
        "square hole": [polygon_loop([(1, 0.6), (1, 1.4), (2, 1.4), (2, 0.6)], "h")],
    }[name]
    if name == "disc":
        return FaceLoops((circle_loop((0, 0), 1.0, "c"),), name)
    if name == "disc of two edges":
        return FaceLoops((circle_loop((0, 0), 1.0, "c", pieces=2),), name)
    return FaceLoops((plate, *holes), name)


def _l_with_hole() -> FaceLoops:
    return FaceLoops((polygon_loop([(0, 0), (3, 0), (3, 1), (1, 1), (1, 3), (0, 3)], "e"),
                      circle_loop((2.0, 0.5), 0.25, "h", hole=True)), "L with a hole")


# (face, method, blocks, largest equiangle skewness allowed)
CASES = {
    "rectangle": ("submap", 1, 1e-9),
    "L": ("submap", 2, 1e-9),
    "T": ("submap", 3, 1e-9),
    "U": ("submap", 3, 1e-9),
    "two reflex steps": ("submap", 3, 1e-9),
    "notch above a step": ("submap", 3, 0.08),
    "pentagon": ("polar", 5, 0.25),
    "fillet pentagon": ("submap", 1, 0.6),  # one block skews less than five
    "triangle": ("polar", 3, 0.4),
    "spike": ("spike", 3, 0.5),
    # its cuts' feet on the top edge are nodes of the topology's provisional counts,
    # a fraction of an interval off vertical: 0.063, as with a real edge at the nose
    "nose panel": ("submap", 3, 0.08),
    # vertices where the loop turns by quarter turns along its edges
    "rounded slot": ("bends", 3, 0.6),
    "disc": ("butterfly", 5, 0.4),
    "disc of two edges": ("butterfly", 5, 0.4),
    "half disc": ("half", 4, 0.55),  # 135 degrees where three blocks meet: 0.51
    "1 hole": ("submap+holes", None, 0.6),
    "2 holes": ("submap+holes", None, 0.6),
    "5 holes": ("submap+holes", None, 0.6),
    "hole near the boundary": ("submap+holes", None, 0.6),
    "square hole": ("submap+holes", None, 0.65),
    "L with a hole": ("submap+holes", None, 0.6),
    "washer": ("annulus", 4, 0.05),
    "washer of two edges, hole off centre": ("annulus", 4, 0.35),
}


def face_of(name: str) -> FaceLoops:
    return _l_with_hole() if name == "L with a hole" else _face(name)


@pytest.fixture(scope="module", params=sorted(CASES))
def case(request):
    face = face_of(request.param)
    return request.param, face, decompose(face, spacing=0.05)


def _grids(dec):
    return [coons(*dec.block_sides(k)) for k in range(len(dec.blocks))]


def _cell_areas(G: np.ndarray) -> np.ndarray:
    a = G[1:, 1:] - G[:-1, :-1]
    b = G[:-1, 1:] - G[1:, :-1]
    return 0.5 * (a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0])


# ---------------------------------------------------------------- vertex classes
def test_nearest_classes_split_at_135_225_315_degrees():
    deg = np.radians([90, 134, 136, 180, 224, 226, 270, 314, 316, 359])
    assert classify_vertices(deg) == ("end", "end", "side", "side", "side", "corner", "corner",
                                      "corner", "reversal", "reversal")


def test_closed_classes_make_one_side_of_a_regular_pentagon():
    cls = classify_vertices(np.full(5, np.radians(108.0)), loop="outer")
    assert sorted(cls) == ["end"] * 4 + ["side"]


def test_closed_classes_of_an_l_have_five_ends_and_one_corner():
    loop = polygon_loop(OUTLINES["L"], "e")
    assert classify_vertices(loop.angles, loop="outer") == ("end", "end", "end", "corner", "end", "end")


def test_a_rectangular_hole_has_four_corners():
    loop = polygon_loop([(1, 0.6), (1, 1.4), (2, 1.4), (2, 0.6)], "h")  # clockwise: face outside
    assert classify_vertices(loop.angles, loop="hole") == ("corner",) * 4


def test_an_ambiguous_angle_goes_where_the_loop_closes():
    # a quadrilateral with one 150-degree vertex: the nearest class is a side, but four ends close it
    cls = classify_vertices(np.radians([90, 60, 150, 60]), loop="outer")
    assert cls == ("end",) * 4


def test_a_triangle_cannot_close_a_lattice():
    with pytest.raises(InputError, match="cannot close"):
        classify_vertices(np.radians([60, 60, 60]), loop="outer")


# ---------------------------------------------------------------- interval assignment
def _lattice_sums(face, counts):
    loop = face.loops[0]
    cls = classify_vertices(loop.angles, loop="outer")
    turn = {"end": 1, "side": 0, "corner": -1, "reversal": -2}
    d, sums = 0, np.zeros(4)
    for k, e in enumerate(loop.edges):
        if k:
            d = (d + turn[cls[k]]) % 4
        sums[d] += counts[e.id]
    return sums


@pytest.mark.parametrize("name", ["L", "T", "U", "two reflex steps"])
def test_assigned_intervals_close_the_loop_in_the_lattice(name):
    face = face_of(name)
    rng = np.random.default_rng(3)
    targets = {e.id: e.length / 0.07 * rng.uniform(0.8, 1.25) for e in face.edges}
    counts = assign_intervals(face, targets)
    s = _lattice_sums(face, counts)
    assert s[0] == s[2] and s[1] == s[3]
    assert min(counts.values()) >= 1


def test_assigned_intervals_keep_fixed_counts():
    face = face_of("L")
    targets = {e.id: e.length / 0.1 for e in face.edges}
    counts = assign_intervals(face, targets, fixed={"e0": 31, "e2": 7})
    assert counts["e0"] == 31 and counts["e2"] == 7
    s = _lattice_sums(face, counts)
    assert s[0] == s[2] and s[1] == s[3]


def test_contradictory_fixed_counts_are_refused():
    face = face_of("rectangle")
    with pytest.raises(FaceError, match="no integer counts"):
        assign_intervals(face, {e.id: 10.0 for e in face.edges}, fixed={"e0": 10, "e2": 11})


def test_a_count_problem_solved_before_is_not_solved_again_and_gives_the_same_counts(monkeypatch):
    """A shell plans its decomposed faces again each round with the same counts: the
    solution of the same problem is kept, and a problem refused before is refused
    again in the words of the face that asks it."""
    import dataclasses

    import scipy.optimize

    calls = []
    milp = scipy.optimize.milp
    monkeypatch.setattr(scipy.optimize, "milp", lambda *a, **k: calls.append(1) or milp(*a, **k))
    face = face_of("L")
    targets = {e.id: e.length / 0.0913 for e in face.edges}  # a spacing no other test asks
    first = assign_intervals(face, targets)
    again = assign_intervals(face, dict(targets))
    assert first == again and len(calls) == 1
    assign_intervals(face, {**targets, "e0": targets["e0"] + 1.0})
    assert len(calls) == 2  # another target, another problem
    box = face_of("rectangle")
    bad = {e.id: 10.37 for e in box.edges}
    for name in ("first", "second"):
        with pytest.raises(FaceError, match=f"face '{name}': no integer counts"):
            assign_intervals(dataclasses.replace(box, name=name), bad, fixed={"e0": 10, "e2": 11})
    assert len(calls) == 3


# ---------------------------------------------------------------- decompositions
def test_method_and_block_count(case):
    name, _, dec = case
    method, blocks, _ = CASES[name]
    assert dec.method == method
    if blocks is not None:
        assert len(dec.blocks) == blocks
    else:
        # an O-grid of 4 ring and 4 joining blocks per hole, plus the blocks that separate them
        n_holes = len(face_of(name).loops) - 1
        assert len(dec.blocks) >= 8 * n_holes


def test_opposite_sides_have_equal_counts(case):
    _, _, dec = case
    for k, b in enumerate(dec.blocks):
        c = [sum(p.count for p in s) for s in b.sides]
        assert c[0] == c[2] >= 1 and c[1] == c[3] >= 1, (k, c)
        imin, imax, jmin, jmax = dec.block_sides(k)
        assert imin.shape == imax.shape == (c[1] + 1, 2) and jmin.shape == jmax.shape == (c[0] + 1, 2)


def test_sides_meet_at_the_corners(case):
    _, _, dec = case
    for k in range(len(dec.blocks)):
        imin, imax, jmin, jmax = dec.block_sides(k)
        for p, q in ((imin[0], jmin[0]), (jmin[-1], imax[0]), (imax[-1], jmax[-1]), (jmax[0], imin[-1])):
            np.testing.assert_allclose(p, q, atol=1e-12)


def test_every_block_is_unfolded(case):
    name, _, dec = case
    for k, G in enumerate(_grids(dec)):
        assert _cell_areas(G).min() > 0, (name, k)


def test_skewness_within_target(case):
    name, _, dec = case
    worst = max(quality(np.concatenate([G, np.zeros(G.shape[:2] + (1,))], axis=2)).skewness_max for G in _grids(dec))
    assert worst <= CASES[name][2], (name, worst)


def test_every_edge_interval_is_covered_once(case):
    _, face, dec = case
    cover = {e.id: np.zeros(dec.edge_counts[e.id], int) for e in face.edges}
    for b in dec.blocks:
        for side in b.sides:
            for p in side:
                if p.kind == "edge":
                    lo, hi = sorted((p.start, p.stop))
                    cover[p.id][lo:hi] += 1
    for eid, c in cover.items():
        assert np.all(c == 1), (eid, c)


def test_every_cut_is_used_twice_in_opposite_directions(case):
    _, _, dec = case
    uses = {c.id: [] for c in dec.cuts}
    for b in dec.blocks:
        for side in b.sides:
            for p in side:
                if p.kind == "cut":
                    assert p.count == dec.cuts[p.id].count
                    uses[p.id].append(p.stop > p.start)
    for cid, u in uses.items():
        assert sorted(u) == [False, True], (cid, u)


def test_grid_points_lie_in_the_face(case):
    _, face, dec = case
    from matplotlib.path import Path

    outer = Path(face.loops[0].polyline())
    holes = [Path(lp.polyline()) for lp in face.loops[1:]]
    pts = np.concatenate([G[1:-1, 1:-1].reshape(-1, 2) for G in _grids(dec) if min(G.shape[:2]) > 2])
    assert outer.contains_points(pts).all()
    for h in holes:
        assert not h.contains_points(pts).any()


def test_edge_points_are_at_their_params(case):
    _, face, dec = case
    for e in face.edges:
        s = dec.edge_params[e.id]
        assert s[0] == 0 and s[-1] == 1 and np.all(np.diff(s) > 0)
        want = np.column_stack([np.interp(s, e.param, e.points[:, k]) for k in range(2)])
        np.testing.assert_allclose(dec.edge_points[e.id], want, atol=1e-12)


def test_an_annulus_has_the_same_count_on_its_outer_loop_and_its_hole():
    face = face_of("washer")
    dec = decompose(face, spacing=0.05)
    outer = sum(dec.edge_counts[e.id] for e in face.loops[0].edges)
    hole = sum(dec.edge_counts[e.id] for e in face.loops[1].edges)
    assert outer == hole == 4 * round(2 * np.pi / 0.05 / 4)
    # the ring's radial count follows the gap (0.6) at the spacing
    assert all(c.count == round(0.6 / 0.05) for c in dec.cuts)


def test_an_annulus_is_refused_for_a_face_of_two_holes():
    face = face_of("washer")
    two = FaceLoops(face.loops + (circle_loop((0.7, 0.0), 0.1, "g", hole=True),), "two holes")
    with pytest.raises(FaceError, match="needs exactly one hole"):
        decompose(two, spacing=0.05, method="annulus")


def test_counts_follow_the_spacing():
    face = face_of("L")
    dec = decompose(face, spacing=0.05)
    for e in face.edges:
        assert dec.edge_counts[e.id] == round(e.length / 0.05)


def test_fixed_counts_are_kept_on_a_holed_plate():
    face = face_of("1 hole")
    dec = decompose(face, spacing=0.05, fixed={"e0": 50, "h0": 60})
    assert dec.edge_counts["e0"] == 50 and dec.edge_counts["h0"] == 60
    assert all(_cell_areas(G).min() > 0 for G in _grids(dec))


def _system_counts(system, low: dict[int, int] | None = None,
                   totals: dict | None = None) -> np.ndarray | None:
    """Chain counts >= ``low`` (and >= 1) meeting the system's rows, with the edges of
    ``totals`` at those totals, fewest in all; None when there are none."""
    from scipy.optimize import Bounds, LinearConstraint, milp

    n = len(system.targets)
    rows, rhs = [], []
    for plus, minus in system.rows:
        r = np.zeros(n)
        np.add.at(r, list(plus), 1.0)
        np.add.at(r, list(minus), -1.0)
        rows.append(r)
        rhs.append(0.0)
    for e, total in (totals or {}).items():
        r = np.zeros(n)
        r[list(system.edges[e])] = 1.0
        rows.append(r)
        rhs.append(float(total))
    bounds = Bounds(np.array([max(1, (low or {}).get(c, 1)) for c in range(n)], dtype=float), np.inf)
    res = milp(np.ones(n), constraints=[LinearConstraint(np.array(rows), rhs, rhs)], integrality=np.ones(n),
               bounds=bounds)
    return None if res.x is None else np.rint(res.x).astype(int)


@pytest.mark.parametrize("name", sorted(CASES))
def test_counts_meeting_the_count_system_are_kept_by_the_decomposition(name):
    """Counts of the system's own choosing, far from the spacing's (each chain at least
    twice or three times its target), given back as fixed edge counts, are kept by a
    decomposition of the system's method: the system holds every condition of its
    blocks."""
    face = face_of(name)
    system = count_system(face, spacing=0.05)
    low = {c: int(np.ceil(t * (2 + c % 2))) for c, t in enumerate(system.targets)}
    x = _system_counts(system, low)
    assert x is not None
    fixed = {e: int(x[list(cs)].sum()) for e, cs in system.edges.items()}
    dec = decompose(face, spacing=0.05, fixed=fixed, method=system.method)
    assert dict(dec.edge_counts) == fixed
    assert dec.method.split("+")[0] == system.method == CASES[name][0].split("+")[0]
    assert all(_cell_areas(G).min() > 0 for G in _grids(dec))


@pytest.mark.parametrize("name", ["L", "T", "1 hole", "washer"])
def test_edge_counts_the_count_system_refuses_no_decomposition_takes(name):
    """One edge's count one more than the system allows with the others as it chose
    them: the system has no chain counts for it, and the decomposition refuses it."""
    face = face_of(name)
    system = count_system(face, spacing=0.05)
    x = _system_counts(system)
    fixed = {e: int(x[list(cs)].sum()) for e, cs in system.edges.items()}
    fixed[face.edges[0].id] += 1
    assert _system_counts(system, totals=fixed) is None
    with pytest.raises(FaceError):
        decompose(face, spacing=0.05, fixed=fixed, method=system.method)


def test_a_clockwise_outer_loop_is_reoriented():
    v = OUTLINES["L"][::-1]
    loop = polygon_loop(v, "e")
    # the polygon helper measures angles on the left: on a clockwise loop that is outside; give the inside
    loop = Loop(loop.edges, 2 * np.pi - loop.angles)
    dec = decompose(FaceLoops((loop,)), spacing=0.05)
    assert len(dec.blocks) == 2
    assert all(_cell_areas(G).min() > 0 for G in _grids(dec))
    # pieces of edges taken against their polyline run backwards
    assert any(p.kind == "edge" and p.stop < p.start for b in dec.blocks for s in b.sides for p in s)


def test_a_curved_edge_with_its_own_arc_length():
    # an L whose long bottom edge bulges and whose 3-D arc length is not the plane's
    loop = polygon_loop(OUTLINES["L"], "e")
    x = np.linspace(0, 2, 41)
    bottom = np.column_stack([x, -0.15 * np.sin(np.pi * x / 2)])
    param = np.linspace(0, 1, 41) ** 1.3
    edges = (LoopEdge("e0", 2.3, bottom, param),) + loop.edges[1:]
    face = FaceLoops((Loop(edges, loop.angles),))
    dec = decompose(face, spacing=0.05)
    # the lattice ties e0 to e2 + e4 (20 + 20): its target of 46 is met half-way at most
    assert 40 <= dec.edge_counts["e0"] <= 46
    s = _lattice_sums(face, dec.edge_counts)
    assert s[0] == s[2] and s[1] == s[3]
    assert all(_cell_areas(G).min() > 0 for G in _grids(dec))
    # the bottom's points are at equal steps of its 3-D arc length, not of the plane's
    pts = dec.edge_points["e0"]
    np.testing.assert_allclose(np.interp(dec.edge_params["e0"], param, x), pts[:, 0], atol=1e-12)


def test_bad_options_are_refused():
    face = face_of("rectangle")
    with pytest.raises(OptionError, match="method"):
        decompose(face, spacing=0.1, method="paving")
    with pytest.raises(OptionError, match="exactly one"):
        decompose(face, spacing=0.1, targets={e.id: 3 for e in face.edges})
    with pytest.raises(OptionError, match="ring"):
        decompose(face, spacing=0.1, ring=1.5)


def test_auto_keeps_the_less_skewed_of_submap_and_polar():
    face = face_of("fillet pentagon")
    worst = {}
    for method in ("submap", "polar"):
        dec = decompose(face, spacing=0.05, method=method)
        worst[method] = max(quality(np.concatenate([G, np.zeros(G.shape[:2] + (1,))], axis=2)).skewness_max
                            for G in _grids(dec))
    auto = decompose(face, spacing=0.05)
    assert auto.method == min(worst, key=worst.get)


def test_a_reflex_face_cannot_be_split_polar():
    with pytest.raises(FaceError, match="without reflex vertices"):
        decompose(face_of("L"), spacing=0.05, method="polar")


def _ring_area(dec, k: int) -> float:
    imin, imax, jmin, jmax = dec.block_sides(k)
    ring = np.concatenate([jmin[:-1], imax[:-1], jmax[::-1][:-1], imin[::-1][:-1]])
    x, y = ring[:, 0], ring[:, 1]
    return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


@pytest.mark.parametrize("spacing", [0.05, 0.3, 0.5])
def test_a_reflex_vertex_is_cut_to_the_vertex_its_line_meets(spacing):
    """The notch's reflex vertex (6.4, 2) lies straight above the step's (6.4, 0), but
    the edges between them differ in length (the bottom's 2.6 against the top's 2.8
    and the notch's slanted side): counts taken edge by edge put the two a lattice
    interval or more apart, and the cuts from each land 0.2 beside the other, a sliver
    block between them. The lattice is made to put them on one line: one cut joins
    them, and the face is three blocks."""
    dec = decompose(face_of("notch above a step"), spacing=spacing)
    ends = [{tuple(np.round(c.points[0], 12)), tuple(np.round(c.points[-1], 12))} for c in dec.cuts]
    assert {(6.4, 0.0), (6.4, 2.0)} in ends, ends
    assert len(dec.blocks) == 3


def test_a_spike_is_cut_off_as_a_block_with_a_pole_at_its_tip():
    """The wedge between the tip (18 degrees) and the reflex vertex (346) is one block
    whose side at the tip is collapsed, across from the cut off it; the rest is
    submapped with the reflex vertex as a corner, and the blocks cover the face."""
    face = face_of("spike")
    dec = decompose(face, spacing=0.05)
    assert dec.method == "spike" and dec.classes[2:4] == ("corner", "end")
    (k,) = [k for k, b in enumerate(dec.blocks) if b.role == "pole"]
    sides = dec.blocks[k].sides
    (s,) = [s for s in range(4) if any(p.kind == "pole" for p in sides[s])]
    assert [p.kind for p in sides[s]] == ["pole"] and [p.kind for p in sides[(s + 2) % 4]] == ["cut"]
    tip = np.array(OUTLINES["spike"][3], dtype=float)
    np.testing.assert_array_equal(dec.piece_points(sides[s][0]), np.tile(tip, (sides[s][0].count + 1, 1)))
    assert sides[s][0].count == sides[(s + 2) % 4][0].count >= 1
    # the other two sides run along the tip's two edges, equal counts
    assert {p.id for q in (1, 3) for p in sides[(s + q) % 4]} == {"e2", "e3"}
    outline = np.asarray(OUTLINES["spike"], dtype=float)
    area = 0.5 * float(np.sum(outline[:, 0] * np.roll(outline[:, 1], -1) - np.roll(outline[:, 0], -1) * outline[:, 1]))
    assert sum(_ring_area(dec, b) for b in range(len(dec.blocks))) == pytest.approx(area, rel=1e-12)
    assert all(_ring_area(dec, b) > 0 for b in range(len(dec.blocks)))


def test_a_spike_whose_rest_closes_no_lattice_is_refused_with_its_angles():
    """The tip's other edge ends before the foot of the perpendicular: the cut goes to
    that edge's far vertex, and what is left (319 and 45 degrees there) is no lattice."""
    v = [(0, 0), (1.6, 0), (2.3, 0.05), (2.15, 0), (2.25, 0), (3, 0), (3, 0.6), (0, 0.6)]
    with pytest.raises(FaceError, match=r"with its spikes cut off, its outer loop \(angles \[ 90\. +175\.9 319\.1"):
        decompose(FaceLoops((polygon_loop(v, "e"),), "x"), spacing=0.05)


def test_a_vertex_beside_a_rounded_edge_is_classed_with_the_edge_s_turning():
    """A plate whose right side is an arc turning 60 degrees that ends at a vertex of
    149 (the skin's face 50 has 162 beside 58): with its spike cut off, no lattice
    closes on the vertices' angles (149 is 59 degrees off a corner). Each vertex is
    then classed by its angle less half the turning of the edges beside it (149 - 30):
    the vertex is a corner of the submap, and the blocks cover the plate unfolded."""
    r, phi = 5.0, np.radians(np.linspace(0.0, 60.0, 33))
    arc = np.column_stack([11.0 - r + r * np.cos(phi), r * np.sin(phi)])
    top = arc[-1]
    pts = [np.array([[0, 0], [11, 0]]), arc, np.array([top, [1.4, top[1]]]), np.array([[1.4, top[1]], [8.0, 2.8]]),
           np.array([[8.0, 2.8], [0, 2.66]]), np.array([[0, 2.66], [0, 0]])]
    edges = tuple(LoopEdge(f"e{k}", float(np.linalg.norm(np.diff(q, axis=0), axis=1).sum()), np.asarray(q, float))
                  for k, q in enumerate(pts))
    turn = [np.arctan2(*(pts[k][1] - pts[k][0])[::-1]) - np.arctan2(*(pts[k - 1][-1] - pts[k - 1][-2])[::-1])
            for k in range(len(pts))]
    angles = np.pi - (np.asarray(turn) + np.pi) % (2 * np.pi) + np.pi
    np.testing.assert_allclose(np.degrees(angles), [90.0, 89.1, 149.1, 13.1, 345.9, 91.0], atol=0.05)
    dec = decompose(FaceLoops((Loop(edges, angles),), "x"), spacing=0.1)
    assert dec.method == "spike" and len(dec.blocks) == 3
    assert dec.classes[2] == "end"  # the vertex beside the arc: a corner of 90 in the lattice
    outline = np.concatenate([q[:-1] for q in pts])
    area = 0.5 * float(np.sum(outline[:, 0] * np.roll(outline[:, 1], -1) - np.roll(outline[:, 0], -1) * outline[:, 1]))
    # the blocks' points on the arc are on its polyline, fewer: their chords cut it
    assert sum(_ring_area(dec, b) for b in range(len(dec.blocks))) == pytest.approx(area, rel=1e-4)
    assert all(_cell_areas(g).min() > 0 for g in _grids(dec))


def test_a_spike_on_a_stretched_surface_is_cut_with_the_surface_s_angles():
    """The notched outline on a surface that stretches the plane's x by 4 (metric
    diag(16, 1)): its tip is 4.8 degrees on the surface (18.4 in the plane), and the
    spike is cut off all the same, its rest a lattice of the surface's angles. A metric
    of the wrong shape is refused."""
    v = np.asarray(OUTLINES["spike"], dtype=float)
    plane = polygon_loop(v, "e")
    stretch = np.diag([16.0, 1.0])
    edges, angles = [], []
    m = len(v)
    for k, e in enumerate(plane.edges):
        edges.append(LoopEdge(e.id, 4.0 * e.length, e.points, metric=np.broadcast_to(stretch, (len(e.points), 2, 2))))
        d1, d2 = (v[k - 1] - v[k]) * [4.0, 1.0], (v[(k + 1) % m] - v[k]) * [4.0, 1.0]
        angles.append((np.arctan2(d1[1], d1[0]) - np.arctan2(d2[1], d2[0])) % (2 * np.pi))
    face = FaceLoops((Loop(tuple(edges), np.array(angles)),), "stretched")
    assert np.degrees(angles[3]) == pytest.approx(4.76, abs=0.01) and np.degrees(plane.angles[3]) > 18
    dec = decompose(face, spacing=0.2)
    assert dec.method == "spike" and dec.classes[2:4] == ("corner", "end")
    assert all(_cell_areas(G).min() > 0 for G in _grids(dec))
    with pytest.raises(InputError, match="metric"):
        LoopEdge("e", 1.0, np.array([[0.0, 0.0], [1.0, 0.0]]), metric=np.eye(2))


# ---------------------------------------------------------------- collapsed edges and bends
def test_a_collapsed_edge_takes_its_count_from_the_side_across_its_block():
    """The nose panel's edge at the nose has no length: no target pulls its count, the
    side across its block (the slot's wall and the cut above it) sets it, and its
    points run along it in the plane (the blocks are gridded there)."""
    face = face_of("nose panel")
    for spacing in (0.05, 0.1):
        dec = decompose(face, spacing=spacing)
        (k,) = [k for k, b in enumerate(dec.blocks) if any(p.id == "e7" for s in b.sides for p in s)]
        sides = dec.blocks[k].sides
        (s,) = [s for s in range(4) if [p.id for p in sides[s]] == ["e7"]]
        across = sum(p.count for p in sides[(s + 2) % 4])
        assert dec.edge_counts["e7"] == across == round(1.0 / spacing)
        np.testing.assert_allclose(dec.edge_points["e7"][:, 1], np.linspace(1.0, 0.0, across + 1), atol=1e-12)


def test_a_zero_length_is_an_edge_s_only_if_it_is_collapsed():
    pts = np.array([[0.0, 0.0], [0.0, 1.0]])
    with pytest.raises(InputError, match="length must be > 0"):
        LoopEdge("a", 0.0, pts)
    assert LoopEdge("a", 0.0, pts, collapsed=True).param.tolist() == [0.0, 1.0]
    with pytest.raises(InputError, match="length must be > 0"):
        LoopEdge("a", -1.0, pts, collapsed=True)


def test_edge_turning_is_measured_with_the_metric():
    """A polyline turning from (1, 0) to (1, 1): 45 degrees in the plane, atan(1/2) on
    a surface that stretches x by 2 (metric diag(4, 1)), the plane's where the metric
    is degenerate (a pole); a half circle of 64 chords turns by pi less one chord's
    share."""
    from nurbsgrid.decompose._bends import edge_turning

    pts = np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 1.0]])
    assert edge_turning(pts, None)[-1] == pytest.approx(np.pi / 4, abs=1e-15)
    stretched = np.broadcast_to(np.diag([4.0, 1.0]), (3, 2, 2))
    assert edge_turning(pts, stretched)[-1] == pytest.approx(np.arctan(0.5), abs=1e-15)
    assert edge_turning(pts, np.zeros((3, 2, 2)))[-1] == pytest.approx(np.pi / 4, abs=1e-15)
    assert edge_turning(pts[::-1], None)[-1] == pytest.approx(-np.pi / 4, abs=1e-15)
    th = np.linspace(0.0, np.pi, 65)
    assert edge_turning(np.column_stack([np.cos(th), np.sin(th)]), None)[-1] == pytest.approx(np.pi * 63 / 64)


def test_a_slot_with_a_rounded_end_gets_corners_where_its_end_turns():
    """The rounded slot's loop turns by 180 degrees along its half circle, whose ends
    are smooth: two corners of 270 are put on the circle where its turning reaches 45
    and 135 degrees, and the cuts of the submap leave from them."""
    face = face_of("rounded slot")
    dec = decompose(face, spacing=0.05)
    assert dec.method == "bends" and len(dec.blocks) == 3
    on_arc = np.array([[1.5 + 0.2 * np.cos(a), 0.6 + 0.2 * np.sin(a)] for a in np.radians([135.0, 45.0])])
    starts = np.array([c.points[0] for c in dec.cuts] + [c.points[-1] for c in dec.cuts])
    near = np.linalg.norm(starts[:, None] - on_arc[None], axis=2).min(axis=0)
    assert near.max() <= 0.2 * np.pi / 64 + 1e-9  # one chord of the circle's polyline


def test_a_bitten_disc_is_not_cut_at_smooth_points_of_its_arc():
    """The disc's arc turns left by 315 degrees between the bite's corners: vertices
    there would be blocks' corners of 180 degrees, so none is made, and no lattice
    closes on the bite's corners alone."""
    with pytest.raises(FaceError, match="is neither submappable, nor convex"):
        decompose(face_of("bitten disc"), spacing=0.05)


def test_a_hole_beside_one_side_of_a_seam_leaves_both_sides_the_same_points():
    """A band cut along its seam (edges e1 and e3, the same curve met twice) with a
    hole near e1: the cuts joining the hole's ring to the outer loop meet e1 only,
    and e3 is split where they meet it, so that the two sides get the same points."""
    band = polygon_loop([(0, 0), (6, 0), (6, 3), (0, 3)], "e")
    face = FaceLoops((band, circle_loop((5.7, 1.5), 0.15, "h", hole=True)), "band")
    dec = decompose(face, spacing=0.05, equal=[("e1", "e3")])
    a, b = dec.edge_params["e1"], dec.edge_params["e3"]
    assert len(a) == len(b) and np.abs(a - (1.0 - b[::-1])).max() <= 1e-12  # 0.05 before
    # four cuts meet e1 inside it (not only at its ends): e3 needed those nodes
    ends = np.array([c.points[k] for c in dec.cuts for k in (0, -1)])
    assert np.sum((np.abs(ends[:, 0] - 6.0) < 1e-9) & (ends[:, 1] > 1e-9) & (ends[:, 1] < 3 - 1e-9)) == 4


def test_the_pieces_of_a_collapsed_edge_share_its_count_by_their_length_in_the_plane():
    """A cone's apex split in two by its seam: two collapsed edges across the block
    from its base. Their counts sum to the base's (80), shared as their lengths in
    the plane are (1 to 3), not all on one (as with no target at all)."""
    verts = [(0, 0), (4, 0), (4, 1), (1, 1), (0, 1)]
    loop = polygon_loop(verts, "e")
    edges = list(loop.edges)
    for k in (2, 3):
        edges[k] = LoopEdge(edges[k].id, 0.0, edges[k].points, collapsed=True)
    dec = decompose(FaceLoops((Loop(tuple(edges), loop.angles),), "apex"), spacing=0.05)
    assert len(dec.blocks) == 1 and dec.edge_counts["e2"] + dec.edge_counts["e3"] == dec.edge_counts["e0"] == 80
    assert abs(dec.edge_counts["e2"] - 60) <= 1 and abs(dec.edge_counts["e3"] - 20) <= 1


# the screw's run-out (build123d's M6 screw, face 25) unrolled: a strip round a
# cylinder between a circle (top) and the thread's helix, cut along a seam (e6 and
# e9, the same curve), where the helix drops by two steps (e2, e4) as the thread ends
RUNOUT = [(0, 0.62), (5.868, 1.0), (9.581, 0.928), (9.581, 0.803), (5.868, 0.251), (5.868, 0), (15.449, 0.62),
          (15.449, 1.126), (5.868, 1.126), (0, 1.126)]


def _runout(mirrored: bool):
    """The run-out face and its seam's edge ids; mirrored: x -> -x (the loop turned
    round to stay counter-clockwise), the steps after the seam instead of before."""
    verts = [(-x, y) for x, y in reversed(RUNOUT)] if mirrored else RUNOUT
    loop = polygon_loop(verts, "e")
    seam = [e.id for e in loop.edges if abs(e.points[0, 0] - e.points[-1, 0]) < 1e-12
            and abs(abs(e.points[0, 0]) - 7.7245) > 7 and e.length > 0.5]
    return FaceLoops((loop,), "run-out"), tuple(seam)


@pytest.mark.parametrize("mirrored", [False, True])
@pytest.mark.parametrize("spacing", [0.05, 0.2, 0.47])
def test_a_run_out_s_steps_are_cut_off_by_a_block_with_a_pole_at_the_seam(spacing, mirrored):
    """Going round the strip the helix drops by its steps (0.125 and 0.251) and rises
    as much along its slope, which the lattice sees straight on: with the seam's two
    sides equal, no lattice closes (each side is the other plus the steps). A cut from
    the seam's lower end to the first step's start leaves a band that closes; the
    steps and the helix below are a block whose side at the seam's end is a pole
    taking the steps' intervals, and the pocket under the tongue. The band is cut
    where its circle and helix have vertices one above the other. The seam's sides
    get the same points, and the blocks cover the face, unfolded."""
    face, seam = _runout(mirrored)
    assert len(seam) == 2
    dec = decompose(face, spacing=spacing, equal=[seam])
    assert dec.method == "runout" and len(dec.blocks) == 4
    a, b = dec.edge_params[seam[0]], dec.edge_params[seam[1]]
    assert len(a) == len(b) and np.abs(a - (1.0 - b[::-1])).max() <= 1e-12
    (pole,) = dec.poles
    tip = np.array([-15.449 if mirrored else 15.449, 0.62])
    assert (pole == pole[0]).all() and np.abs(pole[0] - tip).max() <= 1e-12
    (k,) = [k for k, blk in enumerate(dec.blocks) if blk.role == "pole"]
    sides = dec.blocks[k].sides
    (s,) = [s for s in range(4) if sides[s][0].kind == "pole"]
    steps = {"e2", "e4"} if not mirrored else {"e4", "e6"}
    across = [p for p in sides[(s + 2) % 4]]
    assert [p.kind for p in across].count("cut") == 1 and {p.id for p in across if p.kind == "edge"} <= steps
    outline = np.asarray(face.loops[0].polyline())
    area = 0.5 * float(np.sum(outline[:, 0] * np.roll(outline[:, 1], -1) - np.roll(outline[:, 0], -1) * outline[:, 1]))
    assert sum(_ring_area(dec, b) for b in range(len(dec.blocks))) == pytest.approx(area, rel=1e-12)
    for G in _grids(dec):
        areas = _cell_areas(G)
        assert areas.min() > -1e-15 and areas.sum() > 0  # the pole's cells: triangles, none turned


def test_without_the_seam_s_equality_a_run_out_is_submapped():
    """The same strip whose two vertical sides are different curves: the lattice
    closes with the right side longer by the steps, and no pole is needed."""
    face, _ = _runout(False)
    dec = decompose(face, spacing=0.2)
    assert dec.method == "submap" and not dec.poles


def test_a_fixed_count_far_above_its_target_is_shared_by_length():
    """A disc whose circle the shell fixed at 70 intervals (its target at the spacing
    is 32): the butterfly's four arcs take 17 or 18 each, as their lengths share it
    (past a fifth off their targets any split was priced alike: 11, 24, 11, 24)."""
    face = face_of("disc")
    spacing = 2 * np.pi / 32
    dec = decompose(face, spacing=spacing, fixed={"c0": 70})
    arcs = [p.count for b in dec.blocks for s in b.sides for p in s if p.kind == "edge"]
    assert sum(arcs) == 70 and len(arcs) == 4 and max(arcs) - min(arcs) <= 1, arcs


def test_run_outs_jittered_are_cut_or_refused_with_a_face_error():
    """Forty run-outs moved at random: the tongue's tip and the step along the strip
    (up to 2.5, each step's two ends together), the vertices across it (up to 0.04
    each, the steps no longer square to it). Each is cut into blocks that cover it,
    with its seam's sides the same points, or refused with a FaceError; never
    another exception."""
    rng = np.random.default_rng(7)
    made = 0
    for _ in range(40):
        verts = np.array(RUNOUT, dtype=float)
        verts[[2, 3], 0] += rng.uniform(-2.5, 2.5)
        verts[[4, 5], 0] += rng.uniform(-2.5, 2.5)
        verts[1:6, 1] += rng.uniform(-0.04, 0.04, 5)
        face = FaceLoops((polygon_loop(verts, "e"),), "jittered run-out")
        try:
            dec = decompose(face, spacing=0.2, equal=[("e6", "e9")])
        except FaceError:
            continue
        made += 1
        assert dec.method == "runout" and len(dec.poles) == 1
        a, b = dec.edge_params["e6"], dec.edge_params["e9"]
        assert len(a) == len(b) and np.abs(a - (1.0 - b[::-1])).max() <= 1e-12
        outline = np.asarray(face.loops[0].polyline())
        area = 0.5 * float(np.sum(outline[:, 0] * np.roll(outline[:, 1], -1) - np.roll(outline[:, 0], -1) * outline[:, 1]))
        assert all(_ring_area(dec, k) > 0 for k in range(len(dec.blocks)))
        assert sum(_ring_area(dec, k) for k in range(len(dec.blocks))) == pytest.approx(area, rel=1e-12)
    assert made >= 30  # measured: 37; the rest, a tongue past the step, meet the boundary first
