"""Interval counts of conformal shells, as pure combinatorics (no CAD)."""


import pytest

from nurbsgrid.conformal import (
    Block,
    CountConflict,
    Edge,
    Layout,
    Run,
    assign_counts,
    constraints,
    estimate_points,
    initial_counts,
    propagate,
    weld,
)
from nurbsgrid.errors import LimitError


def _quad(name, south, east, north, west, least=(1, 1)):
    """A block whose four sides are one edge each (edge ids), run forward."""
    sides = tuple((Run(g, 0, True),) for g in (south, east, north, west))
    return Block(name, (Layout(sides, least),))


def _strip():
    """Two blocks side by side sharing edge 3: a long one (edges 0, 1, 2, 3) and a
    short one (3, 4, 5, 6); its opposite sides 0 and 2 differ in length."""
    lengths = [4.0, 1.0, 1.0, 1.0, 1.0, 1.0, 3.0]
    edges = [Edge(length, 0, 0) for length in lengths]
    blocks = [_quad("a", 0, 1, 2, 3), _quad("b", 4, 5, 6, 3)]
    return edges, blocks


def _totals(blocks, choice, counts):
    out = []
    for block, k in zip(blocks, choice):
        sides = block.layouts[k].sides
        out.append([sum(counts[r.edge][r.segment] for r in s) for s in sides])
    return out


def test_propagation_makes_opposite_sides_equal_with_the_least_counts():
    edges, blocks = _strip()
    start = initial_counts(edges, 0.5)
    assert start == [[8], [2], [2], [2], [2], [2], [6]]
    counts = propagate(constraints(blocks, [0, 0], edges), edges, start)
    for n in _totals(blocks, [0, 0], counts):
        assert n[0] == n[2] and n[1] == n[3]
    # the shorter side is raised to the longer, nothing more
    assert counts[2] == [8] and counts[0] == [8]
    assert counts[4] == [6] and counts[6] == [6]
    assert all(c >= s for cs, ss in zip(counts, start) for c, s in zip(cs, ss))


def test_an_edge_s_least_count_is_kept_and_the_counts_still_agree():
    """``Edge.least`` (the edges of a face whose grid folded): its count starts there,
    and the propagation raises the opposite side to it, not the edge down."""
    edges, blocks = _strip()
    edges[1] = Edge(edges[1].length, 0, 0, least=7)
    start = initial_counts(edges, 0.5)
    assert start[1] == [7] and start[0] == [8]
    counts = assign_counts(edges, blocks, 0.5, max_points=10**6).counts
    assert counts[1] == [7] and counts[3] == [7]  # block a's east side and its west side
    for n in _totals(blocks, [0, 0], counts):
        assert n[0] == n[2] and n[1] == n[3]


def test_a_pole_pair_takes_its_least_count():
    edges = [Edge(1.0, 0, 1), Edge(0.0, 1, 1, degenerate=True), Edge(1.0, 1, 0), Edge(0.0, 0, 0, degenerate=True)]
    blocks = [_quad("sphere", 1, 0, 3, 2, least=(7, 1))]
    counts = propagate(constraints(blocks, [0], edges), edges, initial_counts(edges, 0.25))
    # the grid wraps between the poles: their degenerate edges carry the count across
    assert counts[1] == [7] and counts[3] == [7]
    assert counts[0] == [4] and counts[2] == [4]
    c = constraints(blocks, [0], edges)
    assert [con.least for con in c] == [7, 1]


def test_a_tiny_spacing_is_refused_at_once_with_the_estimate():
    edges, blocks = _strip()
    with pytest.raises(LimitError, match=r"spacing 1e-09 asks for about [\d,]+ grid points .* limit of 50,000,000"):
        assign_counts(edges, blocks, 1e-9, max_points=50_000_000)


def test_counts_that_cannot_agree_drop_the_block_and_keep_the_rest_conformal():
    # block c forces edges 0 and 1 equal, block d forces edge 0 = 2 x edge 1 through
    # a shared pair: no counts satisfy both
    edges = [Edge(1.0, 0, 0), Edge(1.0, 0, 0), Edge(1.0, 0, 0), Edge(1.0, 0, 0)]
    c = _quad("c", 0, 2, 1, 3)
    d = Block("d", (Layout(((Run(0, 0, True),), (Run(2, 0, True),), (Run(1, 0, True), Run(1, 0, True)), (Run(3, 0, True),))),))
    with pytest.raises(CountConflict) as info:
        assign_counts(edges, [c, d], 0.25, max_points=10**6, skip=False)
    assert info.value.face in (0, 1) and info.value.name in ("c", "d")
    plan = assign_counts(edges, [c, d], 0.25, max_points=10**6, skip=True)
    assert len(plan.dropped) == 1
    kept = [b for b in (0, 1) if b != plan.dropped[0][0]]
    blocks = [c, d]
    (n,) = _totals([blocks[b] for b in kept], [0], plan.counts)
    assert n[0] == n[2] and n[1] == n[3]
    assert "cannot get equal point counts" in plan.dropped[0][1]


def test_estimate_counts_the_points_of_every_block():
    edges, blocks = _strip()
    counts = [[8], [2], [8], [2], [6], [2], [6]]
    assert estimate_points(blocks, [0, 0], counts) == 9 * 3 + 7 * 3


def test_weld_joins_the_ends_of_edges_without_intervals():
    edges = [Edge(1.0, 0, 1), Edge(1e-9, 1, 2, tiny=True), Edge(1.0, 2, 3)]
    counts = initial_counts(edges, 0.5)
    assert counts[1] == [0]
    rep = weld(edges, counts, 4)
    assert rep[1] == rep[2] and len(set(rep)) == 3
