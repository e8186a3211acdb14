"""Sampling CAD faces into background grids: every kind of face real files hold."""

from __future__ import annotations

import re
import warnings

import cadquery as cq
import numpy as np
import pytest
from OCP.BRep import BRep_Builder, BRep_Tool
from OCP.BRepAdaptor import BRepAdaptor_Surface
from OCP.BRepBuilderAPI import BRepBuilderAPI_Copy
from OCP.gp import gp_Pnt
from OCP.TopAbs import TopAbs_EDGE
from OCP.TopExp import TopExp_Explorer
from OCP.TopoDS import TopoDS, TopoDS_Face

import nurbsgrid as ng
from nurbsgrid.errors import FaceError, InputError
from nurbsgrid.occ.sample import FaceInfo, describe_face, sample_face
from sample_helpers import (
    closed_wing,
    corpus_faces,
    edge_distance,
    edgeless_face,
    filleted_rectangle,
    interior_inside,
    max_edge_tolerance,
    natural_face,
    outward_fraction,
    points_out_of_solid,
    polygon,
    quad_face,
    triangle_face,
    wavy_surface,
)

ON_EDGE = 1e-9  # boundary samples on the edges, relative to the face's size


def boundary(points: np.ndarray) -> np.ndarray:
    """The grid's four boundary lines, (2 (ni + nj), 3)."""
    return np.concatenate([points[:, 0], points[-1], points[:, -1], points[0]])


def constant_lines(points: np.ndarray, tol: float = 0.0) -> list[str]:
    """Which boundary lines ("i0", "i1", "j0", "j1") are a single point."""
    lines = {"i0": points[0], "i1": points[-1], "j0": points[:, 0], "j1": points[:, -1]}
    return [k for k, p in lines.items() if np.ptp(p, axis=0).max() <= tol]


def half_disc() -> cq.Face:
    arc = cq.Edge.makeThreePointArc(cq.Vector(-1, 0, 0), cq.Vector(0, 1, 0), cq.Vector(1, 0, 0))
    line = cq.Edge.makeLine(cq.Vector(1, 0, 0), cq.Vector(-1, 0, 0))
    return cq.Face.makeFromWires(cq.Wire.assembleEdges([arc, line]))


def sphere_face() -> cq.Face:
    return cq.Solid.makeSphere(1.0, angleDegrees1=-90, angleDegrees2=90).Faces()[0]


def cone_side() -> cq.Face:
    return next(f for f in cq.Solid.makeCone(1.0, 0.0, 2.0).Faces() if f.geomType() == "CONE")


def cylinder_side() -> cq.Face:
    return next(f for f in cq.Solid.makeCylinder(1.0, 2.0).Faces() if f.geomType() == "CYLINDER")


FACES = {
    "natural": natural_face,
    "edgeless": edgeless_face,
    "quad": quad_face,
    "triangle": triangle_face,
    "half disc": half_disc,
    "filleted rectangle": filleted_rectangle,
    "closed wing": closed_wing,
    "sphere": sphere_face,
    "cone": cone_side,
    "cylinder": cylinder_side,
}


# -- every background ---------------------------------------------------------------------


@pytest.mark.parametrize("name", FACES)
def test_points_are_the_exact_surface_at_the_recorded_uv(name):
    face = FACES[name]()
    bg = sample_face(face, (17, 13), name=name)
    size = bg.surface.size
    assert bg.points.shape == (17, 13, 3) and bg.uv.shape == (17, 13, 2)
    assert bg.name == name
    np.testing.assert_allclose(bg.surface.evaluate(bg.uv), bg.points, rtol=0, atol=1e-12 * size)
    # ... and OpenCASCADE agrees with the vectorized evaluator at the same (u, v).
    adaptor = BRepAdaptor_Surface(getattr(face, "wrapped", face))
    for i, j in [(0, 0), (8, 6), (16, 12), (3, 11)]:
        p = adaptor.Value(*bg.uv[i, j])
        np.testing.assert_allclose(p.Coord(), bg.points[i, j], rtol=0, atol=1e-9 * size)


@pytest.mark.parametrize("name", FACES)
def test_grid_normal_points_along_the_face_normal(name):
    bg = sample_face(FACES[name](), (21, 21))
    assert outward_fraction(bg) == 1.0


def test_a_topods_face_and_a_cadquery_face_give_the_same_grid():
    face = quad_face()
    a = sample_face(face, (9, 7))
    b = sample_face(face.wrapped, (9, 7))
    np.testing.assert_array_equal(a.points, b.points)
    np.testing.assert_array_equal(a.uv, b.uv)


def test_sample_face_is_the_public_entry_point():
    bg = ng.sample_face(quad_face(), (5, 5))
    assert isinstance(bg, ng.BackgroundGrid)


# -- untrimmed faces --------------------------------------------------------------------------


def test_untrimmed_face_covers_its_natural_bounds_with_iso_lines_as_sides():
    face = natural_face()
    bg = sample_face(face, (21, 15))
    u0, u1, v0, v1 = bg.surface.bounds
    uv = bg.uv
    np.testing.assert_allclose(uv[..., 0].min(), u0, atol=1e-12)
    np.testing.assert_allclose(uv[..., 0].max(), u1, atol=1e-12)
    np.testing.assert_allclose(uv[..., 1].min(), v0, atol=1e-12)
    np.testing.assert_allclose(uv[..., 1].max(), v1, atol=1e-12)
    # Each boundary line is one iso-line of the surface.
    for line in (uv[:, 0], uv[-1], uv[:, -1], uv[0]):
        assert np.ptp(line, axis=0).min() < 1e-12
    assert edge_distance(boundary(bg.points), face).max() <= ON_EDGE * bg.surface.size


def test_face_without_edges_is_sampled_over_its_surface_bounds():
    face = edgeless_face()
    bg = sample_face(face, (11, 9))
    surface = BRep_Tool.Surface_s(face)
    u0, u1, v0, v1 = surface.Bounds()
    np.testing.assert_allclose(bg.uv[0, 0], (u0, v0), atol=1e-12)
    np.testing.assert_allclose(bg.uv[-1, -1], (u1, v1), atol=1e-12)
    # The same corners as the face bounded by its natural wire.
    natural = sample_face(natural_face(), (11, 9)).points
    corners = bg.points[[0, -1, -1, 0], [0, 0, -1, -1]]
    expected = natural[[0, -1, -1, 0], [0, 0, -1, -1]]
    assert np.abs(corners[:, None] - expected[None]).max(axis=-1).min(axis=1).max() < 1e-12


def test_openvsp_surface_without_edges_is_sampled_over_its_natural_bounds():
    face = corpus_faces("afem/simple_wing.stp")[5]
    bare = edgeless_face(BRep_Tool.Surface_s(face.wrapped))
    bg = sample_face(bare, (15, 15), name="bare")
    assert describe_face(bare).wires == 0
    np.testing.assert_allclose(
        [bg.uv[..., 0].min(), bg.uv[..., 0].max(), bg.uv[..., 1].min(), bg.uv[..., 1].max()],
        BRep_Tool.Surface_s(bare).Bounds(),
        atol=1e-12,
    )
    assert outward_fraction(bg) == 1.0


# -- trimmed 4-sided faces --------------------------------------------------------------------


def test_trimmed_quad_background_lies_inside_the_trim_with_its_boundary_on_the_edges():
    face = quad_face()
    bg = sample_face(face, (25, 19))
    size = bg.surface.size
    assert edge_distance(boundary(bg.points), face).max() <= ON_EDGE * size
    assert interior_inside(face, bg)
    # Never the untrimmed surface's full range [0, 1]^2.
    assert bg.uv[..., 0].min() > 0.05 and bg.uv[..., 0].max() < 0.95
    assert bg.uv[..., 1].min() > 0.0 and bg.uv[..., 1].max() < 1.0


def test_sides_are_sampled_equidistant_in_arc_length_along_the_edges():
    bg = sample_face(quad_face(), (41, 31))
    for line in (bg.points[:, 0], bg.points[-1], bg.points[:, -1], bg.points[0]):
        chords = np.linalg.norm(np.diff(line, axis=0), axis=1)
        assert chords.max() / chords.min() < 1.01


@pytest.mark.corpus
@pytest.mark.parametrize(
    "file, index",
    [
        ("afem/777-200LR_Onshape.step", 1),  # trimmed B-spline, 4 edges
        ("afem/777-200LR_Onshape.step", 33),
        ("occt/linkrods.step", 20),  # rational B-spline, 4 edges
        ("occt/linkrods.step", 23),
        ("tmr/ucrm_final_surface.igs", 0),  # IGES
    ],
)
def test_corpus_4_sided_face_background_lies_inside_with_boundary_on_edges(file, index):
    face = corpus_faces(file)[index]
    bg = sample_face(face, (15, 15), name=f"face {index}")
    size = bg.surface.size
    # The samples are on the surface at the pcurves; the 3-D edge curves agree with
    # them to the edges' tolerance.
    tol = max_edge_tolerance(face) + ON_EDGE * size
    assert edge_distance(boundary(bg.points), face).max() <= tol
    assert interior_inside(face, bg)
    assert outward_fraction(bg) == 1.0


# -- poles -----------------------------------------------------------------------------------


def test_triangle_collapses_one_side_at_its_sharpest_corner():
    face = triangle_face()
    bg = sample_face(face, (21, 17))
    (line,) = constant_lines(bg.points)
    pole = {"i0": bg.uv[0], "i1": bg.uv[-1], "j0": bg.uv[:, 0], "j1": bg.uv[:, -1]}[line]
    np.testing.assert_allclose(pole, np.broadcast_to([0.9, 0.5], pole.shape), atol=1e-9)
    assert interior_inside(face, bg)


def test_two_edge_face_collapses_both_vertices():
    bg = sample_face(half_disc(), (15, 11))
    assert sorted(constant_lines(bg.points)) in (["i0", "i1"], ["j0", "j1"])
    assert outward_fraction(bg) == 1.0


def test_degenerate_edges_are_collapsed_sides_along_their_pcurves():
    bg = sample_face(sphere_face(), (17, 13))
    # The two poles: whole lines of equal points whose (u, v) run along the pole.
    assert sorted(constant_lines(bg.points)) == ["j0", "j1"]
    assert np.ptp(bg.uv[:, 0, 0]) > 6.0 and np.ptp(bg.uv[:, -1, 0]) > 6.0
    np.testing.assert_allclose(np.abs(bg.points[0, [0, -1], 2]), 1.0, atol=1e-12)
    cone = sample_face(cone_side(), (9, 9))
    assert constant_lines(cone.points) == ["j1"] or constant_lines(cone.points) == ["j0"]


@pytest.mark.corpus
@pytest.mark.parametrize(
    "file, index, poles",
    [
        ("afem/777-200LR.stp", 0, 1),  # OpenVSP wing tip: one degenerate edge
        ("afem/777-200LR.stp", 17, 2),  # two degenerate edges
        ("afem/777-200LR_Onshape.step", 25, 1),
        ("build123d/M6-1x12-countersunk-screw.step", 5, 1),  # a 3-edge plane
        ("build123d/M6-1x12-countersunk-screw.step", 22, 1),  # a 3-edge B-spline
    ],
)
def test_corpus_faces_with_a_pole_have_collapsed_grid_lines(file, index, poles):
    face = corpus_faces(file)[index]
    bg = sample_face(face, (13, 13))
    assert len(constant_lines(bg.points)) == poles
    assert interior_inside(face, bg)
    assert outward_fraction(bg) == 1.0


# -- seams -------------------------------------------------------------------------------------


@pytest.mark.parametrize("make", [cylinder_side, closed_wing, sphere_face])
def test_face_with_a_seam_is_one_wrap_around_grid(make):
    face = make()
    bg = sample_face(face, (25, 9))
    assert bg.periodic
    np.testing.assert_array_equal(bg.points[-1], bg.points[0])
    # The (u, v) go once around: the last line is the first shifted by the period.
    period = bg.surface.periods[0]
    np.testing.assert_allclose(np.abs(bg.uv[-1, :, 0] - bg.uv[0, :, 0]), period, rtol=1e-12)
    # Consecutive lines around are distinct: no line is repeated inside the grid.
    steps = np.linalg.norm(np.diff(bg.points, axis=0), axis=-1).max(axis=1)
    assert np.all(steps > 0)
    assert outward_fraction(bg) == 1.0


@pytest.mark.corpus
@pytest.mark.parametrize(
    "file, index",
    [
        ("occt/linkrods.step", 10),  # a reversed cylinder face, 5 edges
        ("occt/linkrods.step", 0),  # a torus, wrapping around its axis
        ("afem/777-200LR_nosplit.stp", 1),  # a closed OpenVSP body with two poles
    ],
)
def test_corpus_face_with_a_seam_wraps_around(file, index):
    face = corpus_faces(file)[index]
    bg = sample_face(face, (21, 11))
    assert bg.periodic
    np.testing.assert_array_equal(bg.points[-1], bg.points[0])
    assert interior_inside(face, bg)
    assert outward_fraction(bg) == 1.0


# -- more than four sides ----------------------------------------------------------------------


def grid_corners(bg) -> np.ndarray:
    return bg.points[[0, -1, -1, 0], [0, 0, -1, -1]]


def test_corners_are_the_sharpest_vertices_of_a_five_sided_face():
    # A house: the roof's apex turns by 90 degrees, the eaves by 45.
    house = polygon([(0, 0), (4, 0), (4, 2), (2, 4), (0, 2)])
    bg = sample_face(house, (11, 11))
    corners = {tuple(np.round(p[:2], 9)) for p in grid_corners(bg)}
    assert corners == {(0, 0), (4, 0), (2, 4), (0, 2)} or corners == {(0, 0), (4, 0), (4, 2), (2, 4)}


def test_a_sharp_vertex_inside_a_side_is_a_boundary_sample():
    house = polygon([(0, 0), (4, 0), (4, 2), (2, 4), (0, 2)])
    info = describe_face(house)
    bg = sample_face(house, (12, 12))
    ring = boundary(bg.points)[:, :2]
    # The vertex that is not a corner still lies on the background's boundary.
    vertices = np.array([(0, 0), (4, 0), (4, 2), (2, 4), (0, 2)], dtype=float)
    inside = [v for k, v in enumerate(vertices) if k not in info.corners]
    assert len(inside) == 1
    assert np.linalg.norm(ring - inside[0], axis=1).min() < 1e-12


def test_a_vertex_inside_a_straight_side_is_not_a_corner():
    split = polygon([(0, 0), (1.5, 0), (3, 0), (3, 2), (0, 2)])
    info = describe_face(split)
    assert info.edges == 5
    bg = sample_face(split, (11, 11))
    corners = {tuple(np.round(p[:2], 9)) for p in grid_corners(bg)}
    assert corners == {(0, 0), (3, 0), (3, 2), (0, 2)}


def test_filleted_rectangle_puts_one_fillet_arc_in_each_side():
    face = filleted_rectangle(4.0, 2.0, 0.4)
    info = describe_face(face)
    assert info.edges == 8 and info.can_grid
    corners = info.corners
    gaps = [(corners[(s + 1) % 4] - corners[s]) % 8 for s in range(4)]
    assert gaps == [2, 2, 2, 2]
    bg = sample_face(face, (21, 11))
    assert outward_fraction(bg) == 1.0 and interior_inside(face, bg)


def test_corners_can_be_given():
    hexagon = polygon([(np.cos(a), np.sin(a)) for a in np.linspace(0, 2 * np.pi, 7)[:-1]])
    bg = sample_face(hexagon, (9, 9), corners=(1, 2, 4, 5))
    angles = np.degrees(np.arctan2(grid_corners(bg)[:, 1], grid_corners(bg)[:, 0])) % 360
    np.testing.assert_allclose(angles, [60, 120, 240, 300], atol=1e-9)
    # Two equal corners collapse the side between them to that vertex.
    pole = sample_face(hexagon, (9, 9), corners=(0, 2, 4, 4))
    assert len(constant_lines(pole.points)) == 1


@pytest.mark.parametrize(
    "corners, match",
    [
        ((0, 1, 2), "4 vertex indices"),
        ((0, 1, 2, 9), "vertex indices 0 to 5"),
        ((0, 2, 1, 3), "once around"),
        ((0, 0, 0, 3), "adjacent sides"),
        (("a", 1, 2, 3), "4 vertex indices"),
    ],
)
def test_bad_corners_are_an_input_error(corners, match):
    hexagon = polygon([(np.cos(a), np.sin(a)) for a in np.linspace(0, 2 * np.pi, 7)[:-1]])
    with pytest.raises(InputError, match=match):
        sample_face(hexagon, (5, 5), corners=corners, name="hexagon")


@pytest.mark.corpus
@pytest.mark.parametrize(
    "file, index",
    [
        ("afem/777-200LR_Onshape.step", 3),  # 6 edges
        ("afem/777-200LR_Onshape.step", 2),  # 5 edges
        ("afem/777-200LR_Onshape.step", 23),  # 8 edges, after dropping slivers
        ("occt/linkrods.step", 12),  # 6 edges, rational
        ("occt/linkrods.step", 27),  # a torus patch, 8 edges
    ],
)
def test_corpus_many_sided_faces_get_four_corners(file, index):
    face = corpus_faces(file)[index]
    info = describe_face(face, name=f"face {index}")
    assert info.can_grid and len(set(info.corners)) == 4
    bg = sample_face(face, (15, 15))
    assert interior_inside(face, bg)
    tol = max_edge_tolerance(face) + ON_EDGE * bg.surface.size
    assert edge_distance(boundary(bg.points), face).max() <= tol


# -- faces that cannot be mapped ------------------------------------------------------------------


def test_face_with_holes_names_the_face_and_counts_the_holes():
    outer = cq.Wire.makePolygon([cq.Vector(*p) for p in [(0, 0, 0), (4, 0, 0), (4, 2, 0), (0, 2, 0)]], close=True)
    holes = [cq.Wire.makeCircle(0.3, cq.Vector(x, 1, 0), cq.Vector(0, 0, 1)) for x in (1, 3)]
    face = cq.Face.makeFromWires(outer, holes)
    with pytest.raises(FaceError, match=r"^face 7: has 2 holes \(3 wires\); a structured grid needs one outer boundary$"):
        sample_face(face, name="face 7")


@pytest.mark.parametrize(
    "make, match",
    [
        (lambda: polygon([(0, 0), (3, 0), (3, 3), (2, 3), (2, 1), (1, 1), (1, 3), (0, 3)]), "folds in"),
        (lambda: polygon([(0, 0), (3, 0), (3, 1), (1, 1), (1, 3), (0, 3)]), "too concave"),
    ],
    ids=["U-shape", "L-shape"],
)
def test_faces_that_cannot_be_mapped_raise_a_specific_reason(make, match):
    with pytest.raises(FaceError, match=f"^face 3: .*{match}"):
        sample_face(make(), (21, 21), name="face 3")


@pytest.mark.corpus
@pytest.mark.parametrize(
    "file, index, match",
    [
        ("occt/linkrods.step", 1, r"has 1 hole \(2 wires\)"),
        ("occt/linkrods.step", 6, "its boundary crosses the seam 2 times"),
        ("afem/777-200LR.stp", 16, "its surface collapses to a point"),
        ("afem/777-200LR.stp", 20, "has zero area"),
    ],
)
def test_corpus_faces_that_cannot_be_mapped(file, index, match):
    face = corpus_faces(file)[index]
    with pytest.raises(FaceError, match=f"^face {index}: {match}"):
        sample_face(face, (11, 11), name=f"face {index}")
    info = describe_face(face, name=f"face {index}")
    assert not info.can_grid and info.reason.startswith(f"face {index}: ")


def test_bad_face_and_shape_are_input_errors():
    with pytest.raises(InputError, match="Face"):
        sample_face("not a face")
    with pytest.raises(InputError, match="shape"):
        sample_face(quad_face(), (1, 5))


# -- orientation ------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "solid",
    [cq.Solid.makeBox(2, 3, 4), cq.Solid.makeCylinder(1.0, 2.0), cq.Solid.makeCone(1.0, 0.5, 2.0)],
    ids=["box", "cylinder", "cone"],
)
def test_grid_normals_point_out_of_the_solid(solid):
    sampled = 0
    for k, face in enumerate(solid.Faces()):
        info = describe_face(face, name=f"face {k}")
        assert info.can_grid, info.reason  # the flat circular ends too, split in four
        bg = sample_face(face, (9, 9))
        assert points_out_of_solid(solid, bg), f"face {k} ({info.surface}) points inward"
        sampled += 1
    assert sampled == len(solid.Faces())


def test_reversed_faces_flip_the_grid():
    box = cq.Solid.makeBox(1, 1, 1)
    reversed_faces = [f for f in box.Faces() if describe_face(f).reversed]
    assert reversed_faces
    for face in reversed_faces:
        bg = sample_face(face, (5, 5))
        n = np.cross(bg.points[1, 0] - bg.points[0, 0], bg.points[0, 1] - bg.points[0, 0])
        assert np.dot(n, bg.surface.normal(bg.uv[0, 0])) > 0


# -- describe_face ------------------------------------------------------------------------------------


@pytest.mark.parametrize("name", FACES)
def test_describe_face_says_exactly_when_a_face_can_be_sampled(name):
    face = FACES[name]()
    info = describe_face(face, name=name)
    assert isinstance(info, FaceInfo) and info.can_grid and info.reason is None
    assert info.name == name and info.size > 0 and len(info.uv_bounds) == 4
    assert name in str(info)


def test_describe_face_counts_edges_seams_and_degenerate_edges():
    sphere = describe_face(sphere_face())
    assert (sphere.surface, sphere.edges, sphere.degenerate, sphere.seams) == ("sphere", 4, 2, 1)
    assert sphere.periodic and sphere.collapsed == 2 and sphere.sides == 2
    quad = describe_face(quad_face())
    assert (quad.surface, quad.wires, quad.edges, quad.corners) == ("bspline", 1, 4, (0, 1, 2, 3))
    assert describe_face(edgeless_face()).wires == 0
    disc = describe_face(cq.Face.makeFromWires(cq.Wire.makeCircle(1.0, cq.Vector(), cq.Vector(0, 0, 1))))
    assert disc.can_grid and disc.sides == 4
    holed = cq.Workplane().box(2, 2, 0.5).faces(">Z").workplane().hole(0.5).faces(">Z").val()
    plate = describe_face(holed)
    assert not plate.can_grid and "hole" in plate.reason and "cannot grid" in str(plate)


# -- corrupt geometry: errors with a reason, never a crash or a warning --------------------------------


def _huge_face() -> TopoDS_Face:
    """The wavy sheet scaled to 1e20 model units (as a fuzzed file's reals of 1e30 give)."""
    surface = wavy_surface()
    surface.Scale(gp_Pnt(0, 0, 0), 1e20)
    return edgeless_face(surface)


def _face_without_pcurve() -> TopoDS_Face:
    """A trimmed face whose first edge lost its pcurve (OpenCASCADE segfaults evaluating it)."""
    face = TopoDS.Face_s(BRepBuilderAPI_Copy(quad_face().wrapped).Shape())
    edge = TopoDS.Edge_s(TopExp_Explorer(face, TopAbs_EDGE).Current())
    BRep_Builder().UpdateEdge(edge, None, face, 1e-7)
    return face


@pytest.mark.parametrize(
    ("make", "reason"),
    [(_huge_face, r"spans 3\.\d+e\+20 model units .*corrupt geometry"),
     (_face_without_pcurve, "edge 0 of its wire has no usable pcurve .*no pcurve on the face")],
    ids=["huge", "no-pcurve"],
)  # fmt: skip
def test_corrupt_faces_are_face_errors_and_described_with_the_reason(make, reason):
    face = make()
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no numpy RuntimeWarning either
        with pytest.raises(FaceError, match=reason):
            sample_face(face, (21, 21), name="bad")
        info = describe_face(face, name="bad")
    assert isinstance(info, FaceInfo) and not info.can_grid
    assert re.search(reason, info.reason) and info.reason.startswith("bad: ")
    assert "cannot grid" in str(info)


def test_describe_face_lists_a_face_whatever_fails(monkeypatch):
    # an exception nurbsgrid does not expect, from deep inside the sampling
    import nurbsgrid.occ.sample as sample

    def broken(*args, **kwargs):
        raise IndexError("index 7 is out of bounds")

    monkeypatch.setattr(sample, "grid_layout", broken)
    info = describe_face(quad_face(), name="q")
    assert not info.can_grid and info.reason == "q: failed with IndexError: index 7 is out of bounds"
    assert (info.surface, info.edges) == ("bspline", 4)


# -- performance ---------------------------------------------------------------------------------------


def test_sampling_101_by_101_is_vectorized():
    """The surface is evaluated in one call (how fast is for a benchmark, not a test)."""
    bg = sample_face(quad_face(), (101, 101))
    assert bg.surface.vectorized and bg.points.shape == (101, 101, 3)


def test_a_disc_bounded_by_one_closed_edge_is_split_in_four_sides():
    disc = cq.Face.makeFromWires(cq.Wire.makeCircle(1.0, cq.Vector(), cq.Vector(0, 0, 1)))
    bg = sample_face(disc, (21, 21))
    ring = np.concatenate([bg.points[:, 0], bg.points[-1, :], bg.points[:, -1], bg.points[0, :]])
    np.testing.assert_allclose(np.hypot(ring[:, 0], ring[:, 1]), 1.0, atol=1e-9)
    inner = bg.points[1:-1, 1:-1].reshape(-1, 3)
    assert (np.hypot(inner[:, 0], inner[:, 1]) < 1.0).all()
    n = np.cross(bg.points[1, 0] - bg.points[0, 0], bg.points[0, 1] - bg.points[0, 0])
    assert np.dot(n, bg.surface.normal(bg.uv[0, 0])) > 0
    assert describe_face(disc).can_grid


# -- the polygon test of _check_inside --------------------------------------------------------


def test_inside_polygon_agrees_with_matplotlib_on_random_star_polygons():
    from matplotlib.path import Path as MplPath

    from nurbsgrid.occ.sample import _inside_polygon

    rng = np.random.default_rng(12)
    for trial in range(60):
        n = int(rng.integers(3, 300))
        t = np.sort(rng.uniform(0, 2 * np.pi, n))
        r = rng.uniform(0.2, 1.0, n)
        polygon = np.c_[r * np.cos(t), r * np.sin(t)]
        if trial % 2:  # closed explicitly, with repeated vertices (edge ends), as loops are
            polygon = np.repeat(np.concatenate([polygon, polygon[:1]]), 2, axis=0)
        points = rng.uniform(-1, 1, (4000, 2))
        expected = MplPath(polygon).contains_points(points)
        np.testing.assert_array_equal(_inside_polygon(polygon, points), expected)


def test_inside_polygon_of_an_l_shape():
    from nurbsgrid.occ.sample import _inside_polygon

    l_shape = np.array([[0, 0], [2, 0], [2, 1], [1, 1], [1, 2], [0, 2]], float)
    points = np.array([[0.5, 0.5], [1.5, 0.5], [0.5, 1.5], [1.5, 1.5], [-0.1, 0.5], [2.5, 0.5], [0.5, 2.5]])
    np.testing.assert_array_equal(_inside_polygon(l_shape, points), [True, True, True, False, False, False, False])
    assert not _inside_polygon(l_shape[:2], points).any()  # a polygon with no area holds nothing
