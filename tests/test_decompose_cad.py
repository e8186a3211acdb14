"""Faces one block cannot grid well, decomposed into 4-sided blocks on CAD (shape mode).

Models: ``examples/make_decomposition_models.py`` (plates with holes, a fuselage panel
trimmed by a wing root, L, T and U flanges, a curved 5-sided patch, a disc cap, a plate
with a sliver spike) and
the corpus' ``occt/linkrods.step``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from scipy.spatial import cKDTree

from nurbsgrid.mesh import mesh_cad
from nurbsgrid.metrics import quality
from nurbsgrid.occ.read import read_cad
from occ_helpers import REPO, corpus_file
from sample_helpers import edge_distance, max_edge_tolerance

MODELS = REPO / "models"
SHAPE = (21, 21)

# file -> (method of its decomposition, least blocks, largest equiangle skewness allowed)
# measured: 0.336 disc, 0.545 / 0.548 / 0.542 plates, 0.0 L and T, 0.049 U, 0.203
# pentagon, 0.600 fuselage panel (0.955 with the ring's corners in the directions of the
# block's corners: join blocks at the elongated root's tips), 0.841 the tube's slot
# (a join block where the slot comes within 0.4 of its width of the tube's ends), 0.510
# the half disc (its one block had two corners of 180 degrees on the arc)
CASES = {
    "disc_cap.step": ("butterfly", 5, 0.4),
    "plate_1_hole.step": ("submap+holes", 5, 0.6),
    "plate_2_holes.step": ("submap+holes", 9, 0.6),
    "plate_5_holes.step": ("submap+holes", 25, 0.6),
    "l_outline.step": ("submap", 2, 0.05),
    "t_outline.step": ("submap", 3, 0.05),
    "u_outline.step": ("submap", 3, 0.1),
    "fillet_pentagon.step": ("polar", 5, 0.3),
    "fuselage_wing_root.step": ("submap+holes", 9, 0.61),
    "tube_seam_slot.step": ("submap+holes", 9, 0.85),
    "half_disc.step": ("half", 4, 0.55),
    "spike_plate.step": ("spike", 3, 0.1),  # 0.035 (the pole block's collapsed cell aside)
    # two corners where the slot's rounded end turns, cuts from them to the far edge
    "slot_plate.step": ("bends", 3, 0.45),
    # one cut from the step's reflex corner to the notch's right above it (four blocks,
    # one a sliver 2 wide, when the counts put the two an interval apart): 0.085, the
    # notch's slanted side
    "notch_step_plate.step": ("submap", 3, 0.1),
}


def model(name: str) -> Path:
    path = MODELS / name
    if not path.is_file():
        pytest.skip(f"{path} missing: run examples/make_decomposition_models.py")
    return path


@pytest.fixture(scope="module")
def results():
    out = {}

    def get(name: str):
        if name not in out:
            out[name] = mesh_cad(model(name), SHAPE, exact=True)
        return out[name]

    return get


def shared_boundaries(blocks) -> tuple[int, int]:
    """(boundary points of a block that another block's boundary also holds, of those
    not bitwise equal): the points where blocks meet on cuts, seen from both sides."""
    rings = []
    for g in blocks:
        p = g.points
        rings.append(np.concatenate([p[:, 0], p[-1, :], p[:, -1], p[0, :]]))
    size = max(float(np.ptp(np.concatenate(rings), axis=0).max()), 1e-300)
    shared = unequal = 0
    for a, ra in enumerate(rings):
        others = np.concatenate([r for b, r in enumerate(rings) if b != a])
        d, k = cKDTree(others).query(ra)
        near = d <= 1e-6 * size
        shared += int(near.sum())
        unequal += int(np.sum(near & np.any(ra != others[k], axis=1)))
    return shared, unequal


@pytest.mark.parametrize("name", sorted(CASES))
def test_a_decomposed_face_has_blocks_of_its_method_named_after_it(name, results):
    method, least, _ = CASES[name]
    from nurbsgrid.occ.loops import face_records, plan_decomposition

    result = results(name)
    assert result.skipped == []
    blocks = result.blocks_of(0)
    assert len(blocks) >= least and result.indices == [0] * len(blocks)
    assert [g.name for g in blocks] == [f"{read_cad(model(name)).names[0]}.{b}" for b in range(len(blocks))]
    face = read_cad(model(name))[0]
    assert plan_decomposition(face_records(face), SHAPE).method == method


@pytest.mark.parametrize("name", sorted(CASES))
def test_every_block_is_unfolded_and_within_its_skewness(name, results):
    limit = CASES[name][2]
    blocks = results(name).blocks_of(0)
    for g in blocks:
        q = quality(g.points)
        assert g.folded is None and q.folded == 0, g.name
        assert q.skewness_max <= limit, (g.name, q.skewness_max)


@pytest.mark.parametrize("name", sorted(CASES))
def test_blocks_meet_bitwise_on_their_cuts(name, results):
    blocks = results(name).blocks_of(0)
    shared, unequal = shared_boundaries(blocks)
    assert shared > 0 and unequal == 0


@pytest.mark.parametrize("name", sorted(CASES))
def test_block_points_lie_on_the_surface_and_their_outer_sides_on_the_edges(name, results):
    face = read_cad(model(name))[0]
    blocks = results(name).blocks_of(0)
    surface = blocks[0].surface
    size = surface.size
    tol = max_edge_tolerance(face) + 1e-9 * size
    on_edges = 0
    for g in blocks:
        inner = np.abs(surface.evaluate(g.native_uv) - g.points)[1:-1, 1:-1]
        assert inner.size == 0 or inner.max() <= 1e-9 * size
        assert surface.distance(g.points.reshape(-1, 3)).max() <= 1e-6 * size
        ring = np.concatenate([g.points[:, 0], g.points[-1, :], g.points[:, -1], g.points[0, :]])
        on_edges += int(np.sum(edge_distance(ring, face) <= tol))
    assert on_edges > 0


def test_a_block_normal_points_out_of_the_face(results):
    from sample_helpers import outward_fraction

    for name in ("plate_1_hole.step", "fuselage_wing_root.step", "disc_cap.step"):
        for g in results(name).blocks_of(0):
            uv = g.native_uv
            mid = 0.25 * (uv[1:, 1:] + uv[:-1, :-1] + uv[1:, :-1] + uv[:-1, 1:])
            d1, d2 = g.points[1:, 1:] - g.points[:-1, :-1], g.points[:-1, 1:] - g.points[1:, :-1]
            n = np.cross(d1, d2)
            out = g.surface.normal(mid)
            assert np.all(np.einsum("ijk,ijk->ij", n, out) > 0), g.name
            assert outward_fraction  # the helper the samplers' test uses for backgrounds


def test_the_edges_of_a_holed_plate_get_about_the_shape_s_spacing(results):
    """The spacing is the outer loop's length over the intervals around a one-block
    grid of the shape: 200 mm over 80 intervals on the 60 x 40 plate."""
    blocks = results("plate_1_hole.step").blocks_of(0)
    steps = []
    for g in blocks:
        for line in (g.points[:, 0], g.points[-1, :], g.points[:, -1], g.points[0, :]):
            steps.append(np.linalg.norm(np.diff(line, axis=0), axis=1))
    steps = np.concatenate(steps)
    assert 0.5 * 2.5 <= np.median(steps) <= 2.0 * 2.5


def test_the_one_block_of_a_four_sided_face_is_kept(tmp_path):
    import cadquery as cq

    path = tmp_path / "box.step"
    cq.Solid.makeBox(2, 3, 4).exportStep(str(path))
    result = mesh_cad(path, (7, 5), background=(21, 21))
    assert result.indices == list(range(6)) and all(g.shape == (7, 5) for g in result.grids)


def test_linkrods_faces_with_holes_are_gridded_as_blocks():
    path = corpus_file("occt/linkrods.step")  # skips without the corpus
    model = read_cad(path)
    result = mesh_cad(path, SHAPE, background=(41, 41), exact=True)
    gridded = sorted(set(result.indices))
    assert len(gridded) + len(result.skipped) == len(model) == 37
    # before: 31 gridded; the four annuli (a bolt hole in a round boss) are 4 ring
    # sectors; the slotted cylinder (face 1) gets its ring (10 blocks; its corners on the
    # slot nearest the block's corners: 0.592, against 0.868 without a ring before);
    # face 6, whose slot crosses its seam, is cut along a new seam clear of the slot
    assert len(gridded) == 37 and result.skipped == []
    assert len(result.blocks_of(1)) == 10 and len(result.blocks_of(6)) >= 5
    assert max(quality(g.points).skewness_max for g in result.blocks_of(1)) <= 0.6
    assert shared_boundaries(result.blocks_of(6))[1] == 0
    for k in (2, 4, 7, 9):
        blocks = result.blocks_of(k)
        assert len(blocks) == 4, k
        assert shared_boundaries(blocks)[1] == 0
        assert max(quality(g.points).skewness_max for g in blocks) <= 0.1
    for g in result.grids:
        assert g.folded is None and quality(g.points).folded == 0, g.name


@pytest.mark.parametrize(
    "lengths, points, shape",
    [((1.0, 1.0), 441, (21, 21)), ((2.0, 1.0), 441, (29, 15)), ((160.0, 0.6), 441, (147, 3)),
     ((0.6, 160.0), 441, (3, 147)), ((0.0, 5.0), 90, (3, 30)), ((1.0, 1.0), 9, (3, 3))],
)
def test_square_cells_spread_a_budget_of_points_evenly(lengths, points, shape):
    from nurbsgrid.occ.sample import square_cells

    assert square_cells(lengths, points) == shape
    ni, nj = shape
    if min(lengths) > 0 and min(shape) > 3:
        assert (lengths[0] / (ni - 1)) / (lengths[1] / (nj - 1)) == pytest.approx(1.0, rel=0.1)
    assert abs(ni * nj - points) <= max(ni, nj)


def test_a_slender_thread_flank_is_one_block_of_square_cells():
    """The screw's face 8 is a thread's flank: 163 long along eight turns, 0.6 wide,
    narrowing to a cusp of 2.2 degrees. A 21x21 block puts 2.6 points on a turn and
    folds; its decomposition's one block folds at the cusp. It gets one block with
    the 441 points of the shape spread over square cells, 3x147."""
    from nurbsgrid.occ.sample import even_shape

    path = corpus_file("build123d/M6-1x12-countersunk-screw.step")  # skips without the corpus
    face = read_cad(path)[8]
    assert even_shape(face, 441) == (3, 147)
    result = mesh_cad(path, SHAPE, faces=[8], background=(41, 41), exact=True)
    assert result.skipped == [] and result.indices == [8]
    (grid,) = result.grids
    assert grid.points.shape == (3, 147, 3)
    assert grid.folded is None and quality(grid.points).folded == 0
    np.testing.assert_allclose(grid.surface.evaluate(grid.native_uv), grid.points, rtol=0, atol=1e-9)
    # its sides on the edges: to their tolerance where one edge is the side, to
    # 1.2e-4 of the face's size where a side runs over vertices (chords of the
    # background's samples cut the vertex, as on every one block)
    tol = max_edge_tolerance(face) + 1e-9
    for side in (grid.points[:, 0], grid.points[-1], grid.points[:, -1]):
        assert edge_distance(side, face).max() <= tol
    assert edge_distance(grid.points[0], face).max() <= 2e-4 * grid.surface.size
    # about square: the steps along the flank and across it within a factor 3
    along = np.linalg.norm(np.diff(grid.points[1], axis=0), axis=1).mean()
    across = np.linalg.norm(np.diff(grid.points[:, 70], axis=0), axis=1).mean()
    assert 1 / 3 < along / across < 3


def test_a_thread_flank_with_a_spike_is_a_short_wedge_with_a_pole_and_the_rest():
    """The screw's face 12, a thread's flank, narrows to a tip of 7.4 degrees beside a
    vertex of 343: no block lattice closes on it, and its one block and its square
    cells fold. The wedge at the tip is cut off along the perpendicular from the
    reflex vertex (not to the far end of the tip's 13.5 mm edge, a sliver whose sides
    along the tip would differ 36 times in length) as a block whose side there is
    collapsed (one point, bitwise); the rest, its reflex vertex now a corner, is two
    blocks. All unfolded, on the surface, their outer sides on the face's edges."""
    path = corpus_file("build123d/M6-1x12-countersunk-screw.step")  # skips without the corpus
    face = read_cad(path)[12]
    result = mesh_cad(path, SHAPE, faces=[12], exact=True)
    assert result.skipped == []
    blocks = result.blocks_of(12)
    assert len(blocks) == 3
    sides = lambda g: (g.points[:, 0], g.points[-1], g.points[:, -1], g.points[0])  # noqa: E731
    collapsed = [[bool((s == s[0]).all()) for s in sides(g)] for g in blocks]
    assert sorted(sum(c) for c in collapsed) == [0, 0, 1]  # the pole block's one side
    for g in blocks:
        assert g.folded is None and quality(g.points).folded == 0
        np.testing.assert_allclose(g.surface.evaluate(g.native_uv), g.points, rtol=0, atol=1e-9)
    # the pole block: its sides along the tip's edges on them and of about one length,
    # the side across from its pole the cut, whose points the rest has bitwise; every
    # other point of the rest's boundary on the edges
    tol = max_edge_tolerance(face) + 1e-9
    (p,) = [k for k, c in enumerate(collapsed) if any(c)]
    pole, rest = blocks[p], [g for k, g in enumerate(blocks) if k != p]
    s = collapsed[p].index(True)
    cut = sides(pole)[(s + 2) % 4]
    length = lambda line: float(np.linalg.norm(np.diff(line, axis=0), axis=1).sum())  # noqa: E731
    along = [sides(pole)[(s + q) % 4] for q in (1, 3)]
    for line in along:
        assert edge_distance(line, face).max() <= tol
    assert 0.5 < length(along[0]) / length(along[1]) < 2.0
    rim = np.concatenate([line for g in rest for line in sides(g)])
    shared = (rim[:, None, :] == cut[None, :, :]).all(axis=2)
    assert shared.any(axis=0).all()  # every point of the cut, bitwise
    assert length(cut) < 0.25 * min(map(length, along))  # across the wedge, near its tip
    # the rest's two blocks share their cut bitwise; their other boundary points lie on the edges
    inner = (rim[:, None, :] == rim[None, :, :]).all(axis=2).sum(axis=1) > 1  # points on two sides
    off = ~shared.any(axis=1) & ~inner
    assert edge_distance(rim[off], face).max() <= tol


def test_a_slot_across_the_seam_is_a_hole_of_a_face_cut_along_a_new_seam():
    """The tube's side holds its seam twice (the slot cuts it in two); its records are
    the band cut along the iso-line opposite the slot (a vertex of both rims there):
    one outer loop of six edges whose two straight sides are the new seam, the slot's
    halves joined into one hole, and the blocks' points on the two sides of the seam
    the same points (bitwise)."""
    from nurbsgrid.occ.loops import face_records

    face = read_cad(model("tube_seam_slot.step"))[0]
    records = face_records(face)
    outer, hole = records.loops.loops
    assert records.seams == ((2, 5),) and len(outer.edges) == 6 and len(hole.edges) == 6
    period = 2 * np.pi * records.scale[0]
    x = [e.points[:, 0] for e in outer.edges]
    assert np.ptp(x[2]) == 0 and np.ptp(x[5]) == 0 and x[2][0] - x[5][0] == pytest.approx(period, rel=1e-12)
    slot = np.concatenate([e.points for e in hole.edges])
    assert x[5][0] < slot[:, 0].min() < slot[:, 0].max() < x[2][0]
    # the slot sits half a turn from the new seam
    assert np.mean(slot[:, 0]) - x[5][0] == pytest.approx(0.5 * period, rel=1e-3)
    blocks = mesh_cad(model("tube_seam_slot.step"), SHAPE, exact=True).blocks_of(0)
    rings = [np.concatenate([g.points[:, 0], g.points[-1], g.points[:, -1], g.points[0]]) for g in blocks]
    on_seam = [r[np.abs(np.abs(np.arctan2(r[:, 1], r[:, 0])) - np.pi) < 1e-9] for r in rings]
    sides = [k for k, r in enumerate(on_seam) if len(r) > 2]
    assert len(sides) >= 2  # blocks on both sides of the seam
    assert shared_boundaries(blocks)[1] == 0  # and their points there bitwise the same


@pytest.mark.parametrize(
    "name, expected",
    [
        ("plate_2_holes.step", r"decomposed \(2 holes\): submap\+holes, \d+ blocks \(\d+x\d+, .*\), \d+ cuts"),
        ("disc_cap.step", r"decomposed \(a cap\): butterfly, 5 blocks \((\d+x\d+, ){4}\d+x\d+\), 8 cuts"),
        ("l_outline.step", r"one block, or if less skewed \(or it fails\) submap, 2 blocks \(41x21, 21x21\), 1 cut$"),
    ],
)
def test_the_planned_decomposition_is_described_in_one_line(name, expected):
    import re

    from nurbsgrid.occ.loops import describe_decomposition

    line = describe_decomposition(read_cad(model(name))[0], (41, 41), name="face0")
    assert re.fullmatch(expected, line), line


def test_a_face_that_cannot_be_decomposed_says_why():
    import cadquery as cq

    from nurbsgrid.occ.loops import describe_decomposition

    # a blind hole's flat bottom in a ball: a disc bitten by the sphere, its arc
    # turning left by 290 degrees between two sharp corners beside two reflex ones
    ball = cq.Solid.makeSphere(1.0).cut(cq.Solid.makeCylinder(0.3, 2, cq.Vector(0.5, 0, 0), cq.Vector(1, 0, 0)))
    line = describe_decomposition(ball.Faces()[2], name="bottom")
    assert line == "one block; not decomposable: bottom: cannot be decomposed: its outer loop (angles [ 72.5 72.5 " \
                   "270. 270. ] degrees) is neither submappable, nor convex with three or more corners, nor a cap"
    # a sphere's collapsed edges at its poles are sides of its one block
    line = describe_decomposition(cq.Solid.makeSphere(1.0).Faces()[0], name="ball")
    assert line.startswith("one block; else submap, 1 block (")


def test_plot_blocks_draws_each_block_in_its_own_colour(results, tmp_path):
    import matplotlib

    matplotlib.use("Agg")
    from nurbsgrid.plot import plot_blocks

    blocks = results("plate_1_hole.step").blocks_of(0)
    path = tmp_path / "blocks.png"
    fig = plot_blocks(blocks, title="plate", unit="mm", path=path)
    assert path.stat().st_size > 0
    colours = {tuple(np.round(c.get_colors()[0], 3)) for c in fig.axes[0].collections}
    assert len(fig.axes[0].collections) == len(blocks) and len(colours) == min(len(blocks), 10)


def test_decomposed_faces_in_worker_processes_are_the_serial_blocks_bitwise(tmp_path):
    import cadquery as cq

    path = tmp_path / "holed.step"
    cq.Workplane().box(2, 2, 0.5).faces(">Z").workplane().hole(0.5).val().exportStep(str(path))
    serial = mesh_cad(path, (9, 9), background=(21, 21))
    parallel = mesh_cad(path, (9, 9), background=(21, 21), jobs=2)
    assert sum(len(serial.blocks_of(k)) > 1 for k in set(serial.indices)) == 2
    assert parallel.indices == serial.indices and parallel.skipped == serial.skipped == []
    assert [g.name for g in parallel.grids] == [g.name for g in serial.grids]
    for a, b in zip(serial.grids, parallel.grids):
        assert np.array_equal(a.points, b.points)
        # the surface left in the worker: one made on first use, the same
        assert np.array_equal(b.surface.evaluate(b.native_uv), a.surface.evaluate(a.native_uv))


def test_the_models_are_the_script_s_output_byte_for_byte(tmp_path):
    import importlib.util

    spec = importlib.util.spec_from_file_location("make_decomposition_models",
                                                  REPO / "examples" / "make_decomposition_models.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    assert module.main(["-o", str(tmp_path)]) == 0
    for name in CASES:
        assert (tmp_path / name).read_bytes() == model(name).read_bytes(), name


@pytest.fixture(scope="module")
def triangle(tmp_path_factory):
    """A curved triangle of three real edges (OpenCASCADE's filling surface through an
    arc, a line and a spline)."""
    import cadquery as cq

    path = tmp_path_factory.mktemp("tri") / "triangle.step"
    pts = [cq.Vector(30, 0, 0), cq.Vector(0, 30, 0), cq.Vector(0, 30, 40)]
    edges = [cq.Edge.makeThreePointArc(pts[0], cq.Vector(30 * 0.7071067811865476, 30 * 0.7071067811865476, 0), pts[1]),
             cq.Edge.makeLine(pts[1], pts[2]),
             cq.Edge.makeSpline([pts[2], cq.Vector(30 * 0.7071067811865476, 30 * 0.7071067811865476, 20), pts[0]])]
    face = cq.Face.makeNSidedSurface(edges, [])
    face.exportStep(str(path))
    return path


def test_three_sided_faces_split_into_three_blocks_on_request(triangle):
    from nurbsgrid.errors import OptionError

    pole = mesh_cad(triangle, SHAPE, exact=True)
    split = mesh_cad(triangle, SHAPE, exact=True, three_sided="split")
    assert len(pole.grids) == 1 and pole.grids[0].shape == SHAPE
    blocks = split.blocks_of(0)
    assert len(blocks) == 3 and split.skipped == []
    assert [g.name for g in blocks] == [f"{pole.grids[0].name}.{b}" for b in range(3)]
    for g in blocks:
        assert g.folded is None and quality(g.points).folded == 0
    assert shared_boundaries(blocks)[1] == 0
    # the pole's row of collapsed cells is gone: every cell has four sides of nonzero length
    assert quality(pole.grids[0].points).degenerate > 0
    for g in blocks:
        p = g.points
        assert quality(p).degenerate == 0
        assert np.linalg.norm(np.diff(p, axis=0), axis=2).min() > 0
        assert np.linalg.norm(np.diff(p, axis=1), axis=2).min() > 0
    with pytest.raises(OptionError, match="three_sided='midpoint' is not one of 'pole', 'split'"):
        mesh_cad(triangle, SHAPE, three_sided="midpoint")


def test_a_triangle_whose_edge_is_collapsed_keeps_its_pole():
    import cadquery as cq

    # a sphere's octant: its loop has a collapsed edge at the pole
    octant = [f for f in cq.Solid.makeSphere(10.0, angleDegrees1=0, angleDegrees2=90, angleDegrees3=90).Faces()
              if f.geomType() == "SPHERE"][0]
    from nurbsgrid.mesh import grid_shaped
    from nurbsgrid.options import GridOptions

    out = grid_shaped(octant, "octant", GridOptions(three_sided="split"), (9, 9), (21, 21))
    assert not isinstance(out, tuple) and out.grid.shape == (9, 9)


def test_the_command_line_splits_three_sided_faces(triangle, tmp_path, capsys):
    from nurbsgrid import cli
    from nurbsgrid.io import read_plot3d

    out = tmp_path / "tri.x"
    assert cli.main(["mesh", str(triangle), "-o", str(out), "--shape", "9x9", "--three-sided", "split"]) == 0
    assert len(read_plot3d(out)) == 3
    assert cli.main(["mesh", str(triangle), "-o", str(out), "--three-sided", "centre"]) == 2
    assert "--three-sided" in capsys.readouterr().err


@pytest.mark.corpus
def test_cuts_follow_their_feet_to_the_shared_points_on_curved_pcurves():
    """The Onshape 777's skin, faces 24, 26 and 49 split from a centre: each spoke
    ends on a node of a B-spline pcurve, which the decomposition puts on the edge's
    polyline in the plane (off the pcurve by its chords' sagitta). Given the edges'
    points a third of an interval on (as a shell's neighbour may place them), every
    cut follows its feet there, and each block's sides meet at its corners bitwise
    (0.30 to 1.13 apart when a foot was left where it was)."""
    import nurbsgrid as ng
    from nurbsgrid.occ.loops import block_backgrounds, face_records, plan_decomposition
    from nurbsgrid.occ.sew import outer_skin

    model = ng.read_cad(corpus_file("afem/777-200LR_Onshape.step"))  # skips without the corpus
    skin, origin = outer_skin(model.occ_shape, model.occ_faces)
    for k in (24, 26, 49):
        records = face_records(skin[origin.index(k)])
        dec = plan_decomposition(records, (21, 21), method="polar")
        shared = {}
        for e_id, f in dec.edge_params.items():
            g = f.copy()
            g[1:-1] += 0.3 * (f[2:] - f[1:-1])
            e = records.edges[e_id]
            shared[e_id] = (records.surface.evaluate(e.at(g * e.length)), g)
        for b in block_backgrounds(records, dec, shared=shared):
            for s in range(4):
                assert (b.lines[s][-1] == b.lines[(s + 1) % 4][0]).all()


@pytest.mark.corpus
def test_a_submap_lattice_with_a_dead_end_is_laid_out_again_at_twice_the_resolution():
    """The Onshape 777's skin at 1/20 of its diagonal: faces 25 and 30 (a notch's
    bends made vertices, then submapped) have lattice lines from two reflex vertices
    that meet in a dead end at the topology resolution's counts. Laid out again at
    twice them, they close into blocks; the count system a shell solves is that
    layout's too (its counts, given back, rebuild the same blocks)."""
    import nurbsgrid as ng
    from nurbsgrid.decompose import count_system, decompose
    from nurbsgrid.occ.loops import block_backgrounds, face_records, plan_decomposition
    from nurbsgrid.occ.sew import outer_skin

    model = ng.read_cad(corpus_file("afem/777-200LR_Onshape.step"))  # skips without the corpus
    spacing = model.shape.BoundingBox().DiagonalLength / 20
    skin, origin = outer_skin(model.occ_shape, model.occ_faces)
    for k in (25, 30):
        records = face_records(skin[origin.index(k)])
        dec = plan_decomposition(records, None, spacing=spacing)  # raised "the submap lattice has a dead end"
        assert dec.method.startswith("bends") and len(dec.blocks) >= 2
        assert len(block_backgrounds(records, dec)) == len(dec.blocks)
        system = count_system(records.loops, spacing=spacing, equal=records.seams, method="bends")
        again = decompose(records.loops, spacing=spacing, equal=records.seams, method="bends",
                          fixed=dec.edge_counts)  # fmt: skip
        assert len(again.blocks) == len(dec.blocks) and again.edge_counts == dec.edge_counts
        # laid out at the coarse counts it would raise the dead end too
        assert system.method == "bends" and set(system.edges) == set(dec.edge_counts) and system.rows
