"""Sewing makes faces that touch without sharing their edges one conformal, watertight shell."""

from __future__ import annotations

import cadquery as cq
import numpy as np
import pytest
import trimesh
from OCP.BRepBuilderAPI import BRepBuilderAPI_Transform
from OCP.gp import gp_Trsf, gp_Vec
from OCP.BRepGProp import BRepGProp
from OCP.GProp import GProp_GProps
from OCP.TopoDS import TopoDS

import nurbsgrid as ng
from nurbsgrid.io._base import as_blocks
from nurbsgrid.io.mesh import merged_triangles
from nurbsgrid.occ.sew import free_edges, sew_faces


def _loose(solid: cq.Shape, gap: float = 1e-6) -> list:
    """The solid's faces, each copied on its own and moved by up to ``gap``: neighbours
    no longer share an edge and their copies of it coincide only within a tolerance,
    as in a file of bare surfaces."""
    rng = np.random.default_rng(7)
    out = []
    for f in solid.Faces():
        trsf = gp_Trsf()
        trsf.SetTranslation(gp_Vec(*rng.uniform(-gap, gap, 3)))
        out.append(TopoDS.Face_s(BRepBuilderAPI_Transform(f.wrapped, trsf, True).Shape()))
    return out


def _mesh(shell):
    points, tris = merged_triangles(as_blocks(shell.grids))
    return trimesh.Trimesh(points, tris, process=False)


@pytest.mark.parametrize("make, spacing", [
    (lambda: cq.Workplane().box(2.0, 1.0, 0.5).val(), 0.1),
    (lambda: cq.Workplane().cylinder(1.0, 0.5).val(), 0.1),
    (lambda: cq.Workplane().box(2.0, 1.0, 0.5).edges("|Z").fillet(0.2).val(), 0.08),
])  # fmt: skip
def test_loose_faces_are_sewn_into_a_watertight_shell(make, spacing):
    solid = make()
    faces = _loose(solid)
    free, multiple = free_edges(faces)
    assert free > 0 and multiple == 0  # every edge is its own copy
    loose = ng.grid_shell(faces, spacing=spacing, sew=False)
    assert not _mesh(loose).is_watertight and loose.open_edges
    shell = ng.grid_shell(faces, spacing=spacing)
    assert shell.sewing.free_before == free and shell.sewing.free_after == 0
    assert shell.sewing.joined > 0 and shell.open_edges == []
    mesh = _mesh(shell)
    assert mesh.is_watertight
    props = GProp_GProps()
    BRepGProp.VolumeProperties_s(solid.wrapped, props)
    assert abs(mesh.volume) == pytest.approx(props.Mass(), rel=2e-2)


def test_the_merged_grid_is_open_exactly_along_the_free_edges_left_after_sewing():
    """A box without its top: sewing joins the four walls and the bottom; the grid is
    open along the four top edges, as the CAD is."""
    solid = cq.Workplane().box(1.0, 1.0, 1.0).val()
    faces = [f for f in _loose(solid) if not np.isclose(cq.Face(f).Center().z, 0.5)]
    shell = ng.grid_shell(faces, spacing=0.1)
    assert shell.sewing.free_after == 4 and len(shell.open_edges) == 4
    mesh = _mesh(shell)
    edges, counts = np.unique(np.sort(mesh.edges, axis=1), axis=0, return_counts=True)
    rim = mesh.vertices[np.unique(edges[counts == 1])]
    assert np.allclose(rim[:, 2], 0.5)  # every open mesh edge lies on the top rim
    # the rim is one closed loop through the points of the four open edges (10 or 11
    # intervals each: their lengths are 1 give or take the faces' offsets of 1e-6)
    intervals = [len(shell.edge_points[g]) - 1 for g in shell.open_edges]
    assert set(intervals) <= {10, 11} and len(rim) == sum(intervals)


@pytest.mark.parametrize("sew", [True, False])
def test_a_face_the_file_holds_twice_is_gridded_once(sew):
    """A cylinder's faces with a copy of its side and of its top (unsewn, as an export
    repeats a surface): the copies are skipped, each naming the face it repeats, and
    the shell is watertight; without ``skip`` the first copy is the error."""
    solid = cq.Workplane().cylinder(1.0, 0.5).val()
    faces = [f.wrapped for f in solid.Faces()]
    top = max(range(len(faces)), key=lambda k: solid.Faces()[k].Center().z)
    copies = [TopoDS.Face_s(BRepBuilderAPI_Transform(faces[k], gp_Trsf(), True).Shape()) for k in (0, top)]
    names = [f"f{k}" for k in range(len(faces))] + ["side again", "top again"]
    shell = ng.grid_shell(faces + copies, names=names, spacing=0.1, sew=sew, skip=True)
    assert [k for k, _ in shell.skipped] == [len(faces), len(faces) + 1]
    assert shell.skipped[0][1].startswith("side again: the same surface as f0 (face 0), on the same vertices")
    assert shell.skipped[1][1].startswith(f"top again: the same surface as f{top} (face {top})")
    assert shell.open_edges == [] and shell.nonmanifold_edges == [] and _mesh(shell).is_watertight
    with pytest.raises(ng.FaceError, match="side again: the same surface as f0"):
        ng.grid_shell(faces + copies, names=names, spacing=0.1, sew=sew, skip=False)


def test_the_wall_two_touching_solids_share_is_no_repeat():
    """Two boxes touching on a whole wall: each solid holds the wall, and both copies
    are gridded (a shell of both is non-manifold along the wall's edges, as asked)."""
    a = cq.Workplane().box(1.0, 1.0, 1.0).val()
    b = cq.Workplane().box(1.0, 1.0, 1.0).translate((1.0, 0.0, 0.0)).val()
    shell = ng.grid_shell(cq.Compound.makeCompound([a, b]), spacing=0.25, skip=True)
    assert not shell.skipped and len(shell.grids) == 12
    assert len(shell.nonmanifold_edges) == 8


def test_a_bad_sewing_tolerance_is_refused():
    faces = _loose(cq.Workplane().box(1.0, 1.0, 1.0).val())
    with pytest.raises(ng.InputError, match="sewing tolerance"):
        sew_faces(faces, -1.0)


def _segments(mesh: trimesh.Trimesh, uses) -> np.ndarray:
    edges, counts = np.unique(np.sort(mesh.edges, axis=1), axis=0, return_counts=True)
    edges = edges[uses(counts) & (edges[:, 0] != edges[:, 1])]
    return mesh.vertices[edges]  # (n, 2, 3)


def _on_edges(segments: np.ndarray, shell, edges: list[int]) -> bool:
    """Every end of every segment is one of the shared points of those shell edges."""
    from scipy.spatial import cKDTree

    if len(segments) == 0:
        return True
    if not edges:
        return False
    rim = np.concatenate([shell.edge_points[g] for g in edges])
    return float(cKDTree(rim).query(segments.reshape(-1, 3))[0].max()) == 0.0


@pytest.mark.slow
@pytest.mark.corpus
@pytest.mark.parametrize("key", ["tmr/ucrm_final_surface.igs", "afem/777-200LR_Onshape.step", "afem/supersonic.stp",
                                 "afem/simple_wing.stp"])  # fmt: skip
def test_a_corpus_shell_is_open_only_along_the_edges_sewing_left_free_or_beside_skipped_faces(key):
    """...and non-manifold only along the edges that sewing left shared by more than two
    faces or left as two copies (the CAD's own: a bare-surface wing's reference plane
    meets its skins at the leading and trailing edges). supersonic.stp holds two
    faces twice (faces 34 and 35 repeat 14 and 13): the repeats are skipped, named,
    and the mesh is not non-manifold along them."""
    from occ_helpers import corpus_file

    path = corpus_file(key)
    model = ng.read_cad(path)
    result = ng.mesh_cad(path, spacing=model.shape.BoundingBox().DiagonalLength / 40)
    shell = result.shell
    # faces without area, and repeats, leave no edge of their own open; a face with
    # area that fails (supersonic.stp's thin strips, gridded since with twice their
    # counts) would
    gridless = ("collapses to a point", "has zero area", "the file holds it twice")
    if all(any(w in reason for w in gridless) for _, reason in result.skipped):
        assert len(shell.open_edges) == shell.sewing.free_after
    if "supersonic" in key:
        assert len(shell.open_edges) == shell.sewing.free_after == 36
    mesh = _mesh(shell)
    assert _on_edges(_segments(mesh, lambda c: c == 1), shell, shell.open_edges)
    assert _on_edges(_segments(mesh, lambda c: c > 2), shell, shell.nonmanifold_edges)
    repeats = {k: reason for k, reason in result.skipped if "the file holds it twice" in reason}
    assert sorted(repeats) == ([34, 35] if "supersonic" in key else [])
    if repeats:
        assert "the same surface as face14 (face 14)" in repeats[34]


@pytest.mark.corpus
def test_a_bare_surface_wing_is_closed_after_sewing_and_its_points_are_shared_exactly():
    """simple_wing.stp (OpenVSP: upper and lower skins, tip caps, zero-area trailing-edge
    faces and a reference plane inside): the manifold pass leaves 6 free edges; the
    non-manifold pass joins the plane's edges with the skins' leading and trailing edges.
    The merged grid has no open edge, is non-manifold exactly along the 4 edges three
    faces share, and no two of its points are closer than 1e-9 of the diagonal without
    being one (tips and collapsed trailing edges included)."""
    from scipy.spatial import cKDTree

    from occ_helpers import corpus_file

    path = corpus_file("afem/simple_wing.stp")
    model = ng.read_cad(path)
    diag = model.shape.BoundingBox().DiagonalLength
    shell = ng.mesh_cad(path, spacing=diag / 40).shell
    assert shell.sewing.passes == 2 and shell.sewing.free_after == 0 and shell.sewing.nonmanifold == 4
    assert shell.open_edges == [] and len(shell.nonmanifold_edges) == 4
    mesh = _mesh(shell)
    assert len(_segments(mesh, lambda c: c == 1)) == 0
    assert _on_edges(_segments(mesh, lambda c: c > 2), shell, shell.nonmanifold_edges)
    assert not cKDTree(mesh.vertices).query_pairs(1e-9 * diag)


def _edge_uses(mesh: trimesh.Trimesh) -> np.ndarray:
    return np.unique(np.sort(mesh.edges, axis=1), axis=0, return_counts=True)[1]


def test_touching_solids_each_get_their_own_watertight_shell(tmp_path):
    """Two boxes side by side, as one STEP file of two solids: one shell of all faces
    makes their common wall non-manifold when merged; solids="each" gives each box its
    own closed shell."""
    a = cq.Workplane().box(1.0, 1.0, 1.0).val()
    b = cq.Workplane().box(1.0, 1.0, 1.0).translate((1.0, 0.0, 0.0)).val()
    path = tmp_path / "two.step"
    cq.Compound.makeCompound([a, b]).exportStep(str(path))
    together = ng.mesh_cad(path, spacing=0.25)
    assert (_edge_uses(_mesh(together.shell)) > 2).any()
    each = ng.mesh_cad(path, spacing=0.25, solids="each")
    assert sorted(set(each.solids)) == [0, 1] and len(each.shells) == 2
    for s, grids in each.by_solid().items():
        assert len(grids) == 6
        points, tris = merged_triangles(as_blocks(grids))
        mesh = trimesh.Trimesh(points, tris, process=False)
        assert mesh.is_watertight and abs(mesh.volume) == pytest.approx(1.0, rel=1e-9)
    with pytest.raises(ng.OptionError, match="solids='both'"):
        ng.mesh_cad(path, spacing=0.25, solids="both")


@pytest.mark.corpus
def test_sewing_never_gives_a_face_an_edge_that_does_not_lie_on_it():
    """On the OpenVSP 777 (one surface per component), sewing at the default tolerance
    would give six faces a neighbour's edge that meets them only at its ends (edge
    tolerance 2.5 ft after sewing): those faces keep their own edges, and every sewn
    face's edges lie on it within twice the tolerance."""
    from OCP.BRep import BRep_Tool
    from OCP.TopAbs import TopAbs_EDGE
    from OCP.TopExp import TopExp_Explorer

    from nurbsgrid.occ.surface import as_topods_face
    from occ_helpers import corpus_file

    model = ng.read_cad(corpus_file("afem/777-200LR_nosplit.stp"))
    faces = [as_topods_face(f) for f in model]
    sewn, report = sew_faces(faces)
    assert report.undone and report.joined > 0
    for n, face in enumerate(sewn):
        explorer = TopExp_Explorer(face, TopAbs_EDGE)
        while explorer.More():
            assert BRep_Tool.Tolerance_s(TopoDS.Edge_s(explorer.Current())) <= 2 * report.tolerance, n
            explorer.Next()
        if n in report.undone:
            assert face.IsSame(faces[n])


@pytest.mark.parametrize("offset, faces", [((1.0, 0.0, 0.0), 6), ((0.0, 0.0, -1.0), 6)])
def test_the_outer_skin_of_touching_solids_is_one_watertight_shell_without_their_common_wall(tmp_path, offset, faces):
    """Two unit boxes touching on a whole wall (their union is one 2x1x1 box):
    solids="skin" grids the union's boundary (the faces the fuse split merged again),
    watertight, with the union's volume, and each skin face names the file face it is
    part of. (Touching on part of a wall leaves L-shaped skin faces, which conformal
    shells do not decompose yet: they are skipped with their reason.)"""
    a = cq.Workplane().box(1.0, 1.0, 1.0).val()
    b = cq.Workplane().box(1.0, 1.0, 1.0).translate(offset).val()
    path = tmp_path / "two.step"
    cq.Compound.makeCompound([a, b]).exportStep(str(path))
    skin = ng.mesh_cad(path, spacing=0.125, solids="skin")
    assert len(skin.grids) == faces and not skin.skipped
    assert set(skin.indices) <= set(range(12)) and skin.shell.nonmanifold_edges == []
    mesh = _mesh(skin.shell)
    assert mesh.is_watertight and abs(mesh.volume) == pytest.approx(2.0, rel=1e-9)
    assert np.allclose(np.ptp(mesh.vertices, axis=0), np.abs(offset) + 1.0)
    with pytest.raises(ng.InputError, match="solids='skin'"):
        ng.mesh_cad(path, faces=[0], spacing=0.125, solids="skin")


def _gapped_square(gap: float):
    """A 10 x 10 square face whose first edge's pcurve is moved by ``gap`` in u and v:
    its pcurves leave gaps of gap * sqrt(2) at both ends of that edge (the edge's
    tolerance covering it), as in files whose wires close only within tolerance."""
    from OCP.BRep import BRep_Builder, BRep_Tool
    from OCP.gp import gp_Vec2d
    from OCP.TopAbs import TopAbs_EDGE
    from OCP.TopExp import TopExp_Explorer

    face = cq.Face.makePlane(10.0, 10.0).wrapped
    edge = TopoDS.Edge_s(TopExp_Explorer(face, TopAbs_EDGE).Current())
    pcurve = BRep_Tool.CurveOnSurface_s(edge, face, 0.0, 0.0)
    BRep_Builder().UpdateEdge(edge, pcurve.Translated(gp_Vec2d(gap, gap)), face, 2.0 * gap)
    return face


def test_a_wire_whose_pcurves_leave_a_small_gap_is_joined_and_a_large_one_named(tmp_path):
    from OCP.BRepTools import BRepTools

    small = tmp_path / "small.brep"
    BRepTools.Write_s(_gapped_square(5e-5), str(small))  # 7.1e-5 on a 10 mm face
    result = ng.mesh_cad(small, shape=(11, 11))
    assert not result.skipped
    (grid,) = result.grids
    corners = grid.points[[0, 0, -1, -1], [0, -1, 0, -1]]
    assert np.abs(grid.points[..., 2]).max() == 0.0
    assert np.abs(np.abs(corners[:, :2]) - 5.0).max() <= 1e-4  # the vertices, within the gap
    shell = ng.grid_shell([_gapped_square(5e-5)], spacing=1.0)  # conformal: its edges' own curves
    assert not shell.skipped and len(shell.open_edges) == 4
    large = tmp_path / "large.brep"
    BRepTools.Write_s(_gapped_square(0.05), str(large))
    (skip,) = ng.mesh_cad(large, shape=(11, 11)).skipped
    assert "is not connected in (u, v) (a gap of 0.0707 before edge 0)" in skip[1]
