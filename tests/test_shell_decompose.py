"""Decomposed faces in conformal shells: holes, many-cornered outlines, annuli and caps
are cut into 4-sided blocks whose counts the shell solves with every other face."""

from __future__ import annotations

import cadquery as cq
import numpy as np
import pytest
import trimesh
from OCP.BRepGProp import BRepGProp
from OCP.GProp import GProp_GProps
from scipy.spatial import cKDTree

import nurbsgrid as ng
from nurbsgrid.conformal import edge_mismatch
from nurbsgrid.io._base import as_blocks
from nurbsgrid.io.connectivity import one_to_one
from nurbsgrid.io.mesh import merged_triangles
from nurbsgrid.metrics import quality
from occ_helpers import corpus_file

SOLIDS = {
    # name: (solid, spacing, faces decomposed, largest equiangle skewness)
    "through hole": (lambda: cq.Workplane().box(4, 3, 1).faces(">Z").workplane().hole(1.0).val(), 0.1, 2, 0.6),
    "two through holes": (lambda: cq.Workplane().box(6, 3, 1).faces(">Z").workplane()
                          .pushPoints([(-1.5, 0), (1.5, 0)]).hole(1.0).val(), 0.1, 2, 0.6),
    "L extrusion": (lambda: cq.Workplane().polyline([(0, 0), (3, 0), (3, 1), (1, 1), (1, 2.5), (0, 2.5)])
                    .close().extrude(1.0).val(), 0.1, 2, 0.05),
    "T extrusion": (lambda: cq.Workplane().polyline([(0, 0), (3, 0), (3, 1), (2, 1), (2, 2.5), (1, 2.5), (1, 1),
                                                     (0, 1)]).close().extrude(0.5).val(), 0.1, 2, 0.05),
    # the outline of models/spike_plate.step: a sliver notch leaves a tip of 26.6 degrees
    # beside 338; the shell cuts the top's and the bottom's spike off when their one block
    # fails, each a pole block and two more
    "spike extrusion": (lambda: cq.Workplane().polyline([(0, 0), (30, 0), (42, 1), (40, 0), (60, 0), (60, 20),
                                                         (0, 20)]).close().extrude(5.0).val(), 1.0, 2, 0.3),
    "tube": (lambda: cq.Workplane().circle(1.0).circle(0.4).extrude(1.0).val(), 0.1, 2, 0.1),
    "cylinder": (lambda: cq.Workplane().cylinder(1.0, 0.5).val(), 0.05, 2, 0.4),
    # a cross bore through the side and its seam: the side is cut along a new seam that
    # splits its rims inside their one edge; the caps' sectors twist to the side's rim nodes
    "cross-drilled cylinder": (lambda: cq.Workplane().cylinder(3.0, 1.0).cut(
        cq.Workplane("YZ").circle(0.3).extrude(2.0, both=True)).val(), 0.1, 3, 0.9),
    # a square hole through a cone's side and across its seam: the side is cut along a
    # new seam that splits its apex (a collapsed edge) in two, and ringed round the
    # hole (12 blocks); measured: volume 1.7e-3, skewness 0.915
    "cone with a hole": (lambda: cq.Solid.makeCone(10, 0, 20).cut(cq.Solid.makeBox(4, 4, 4, pnt=cq.Vector(4, -2, 4))),
                         1.0, 2, 0.95),
}  # fmt: skip


def _volume(solid) -> float:
    props = GProp_GProps()
    BRepGProp.VolumeProperties_s(solid.wrapped, props)
    return props.Mass()


@pytest.mark.parametrize("name", list(SOLIDS))
def test_a_solid_with_decomposed_faces_is_one_watertight_conformal_shell(name):
    make, spacing, decomposed, worst = SOLIDS[name]
    solid = make()
    shell = ng.grid_shell(solid, spacing=spacing)
    faces = solid.Faces()
    assert sorted(set(shell.indices)) == list(range(len(faces))) and not shell.skipped
    per_face = [shell.indices.count(k) for k in range(len(faces))]
    assert sum(n > 1 for n in per_face) == decomposed
    assert edge_mismatch(shell) == 0.0 and shell.open_edges == [] and shell.nonmanifold_edges == []
    points, tris = merged_triangles(as_blocks(shell.grids))
    mesh = trimesh.Trimesh(points, tris, process=False)
    assert mesh.is_watertight
    # flat faces exactly; curved ones as polygons of the spacing
    assert abs(mesh.volume) == pytest.approx(_volume(solid), rel=1e-9 if name.endswith("extrusion") else 5e-3)
    assert max(quality(g.points).skewness_max for g in shell.grids) <= worst
    assert all(quality(g.points).folded == 0 for g in shell.grids)


def test_cuts_are_one_to_one_interfaces_like_edges(tmp_path):
    """The cuts inside a holed face join its blocks point for point, as its edges join
    it to the walls: every block side of some length is an interface (the box's outer
    faces have no free side), and the CGNS file records them all."""
    import h5py

    solid = SOLIDS["through hole"][0]()
    shell = ng.grid_shell(solid, spacing=0.1)
    interfaces = one_to_one([g.points for g in shell.grids])
    covered = {}
    for itf in interfaces:
        (i0, j0), (i1, j1) = itf.point_range
        side = ("i", i0) if i0 == i1 else ("j", j0)
        covered.setdefault((itf.block, side), 0)
        covered[(itf.block, side)] += max(abs(i1 - i0), abs(j1 - j0))
    for b, g in enumerate(shell.grids):
        ni, nj = g.points.shape[:2]
        for side, n in ((("i", 1), nj - 1), (("i", ni), nj - 1), (("j", 1), ni - 1), (("j", nj), ni - 1)):
            assert covered.get((b, side), 0) == n, (g.name, side)
    path = tmp_path / "plate.cgns"
    ng.write(path, shell.grids, connectivity=True)
    with h5py.File(path, "r") as f:
        links = sum(len([k for k, v in z["ZoneGridConnectivity"].items() if isinstance(v, h5py.Group)])
                    for z in f["Base"].values() if isinstance(z, h5py.Group) and "ZoneGridConnectivity" in z)
    assert links == len(interfaces)


def test_the_outer_skin_of_boxes_touching_on_part_of_a_wall_is_watertight(tmp_path):
    """Two unit boxes offset so that they share half a wall: the skin's faces there are
    L-shaped (six corners) and a wall with a rectangular notch; they are decomposed in
    the shell, which is watertight with the union's volume."""
    a = cq.Workplane().box(1.0, 1.0, 1.0).val()
    b = cq.Workplane().box(1.0, 1.0, 1.0).translate((1.0, 0.5, 0.0)).val()
    path = tmp_path / "step.step"
    cq.Compound.makeCompound([a, b]).exportStep(str(path))
    skin = ng.mesh_cad(path, spacing=0.125, solids="skin")
    assert not skin.skipped
    points, tris = merged_triangles(as_blocks(skin.grids))
    mesh = trimesh.Trimesh(points, tris, process=False)
    assert mesh.is_watertight and abs(mesh.volume) == pytest.approx(2.0, rel=1e-9)
    assert len(skin.grids) > len(set(skin.indices))  # some skin faces are several blocks


@pytest.mark.corpus
def test_linkrods_is_watertight_solid_by_solid_its_seam_crossing_cylinders_included():
    """``linkrods.step``: its two cylinders with a hole across their seam are cut along
    a new seam, with a ring around the hole; every block of theirs joins the shell's
    counts, so no face is skipped and the merged mesh is closed, with the solid's
    volume to the polygons' error at this spacing."""
    path = corpus_file("occt/linkrods.step")
    model = ng.read_cad(path)
    result = ng.mesh_cad(path, spacing=model.shape.BoundingBox().DiagonalLength / 40, solids="each")
    assert not result.skipped and sorted(set(result.indices)) == list(range(len(model)))
    assert sum(len(result.blocks_of(k)) > 1 for k in range(len(model))) >= 6  # 2 cylinders, 4 annuli
    (shell,) = result.shells
    assert edge_mismatch(shell) == 0.0 and shell.open_edges == [] and shell.nonmanifold_edges == []
    points, tris = merged_triangles(as_blocks(result.grids))
    mesh = trimesh.Trimesh(points, tris, process=False)
    assert mesh.is_watertight
    assert abs(mesh.volume) == pytest.approx(_volume(model.shape), rel=2e-2)
    assert all(quality(g.points).folded == 0 for g in result.grids)


@pytest.mark.corpus
@pytest.mark.parametrize("division", [20, 40, 80])
def test_the_screw_is_watertight_its_run_out_cut_off_at_a_pole(division):
    """build123d's M6 screw: its thread's run-out (face 25) is a strip round the shank
    between a circle and the helix, whose steps keep any lattice from giving its
    seam's two sides equal counts. Its steps are cut off by a block with a pole at the
    seam's end, the band above cut where the circle's and the helix's vertices face
    each other, and the helix's and the circle's points spread over their pieces by
    length (so the end cap's butterfly, on the same circle, stays square): no face is
    skipped and the merged mesh is closed at every spacing. Its volume, measured
    against OpenCASCADE's: 0.30% off at 1/20, 5.7% at 1/40 and 4.5% at 1/80, where the
    thread's flanks are two intervals wide and sheared (skewness 0.97 to 0.998: the
    counts the helix forces on them are uneven along one side)."""
    path = corpus_file("build123d/M6-1x12-countersunk-screw.step")  # skips without the corpus
    model = ng.read_cad(path)
    result = ng.mesh_cad(path, spacing=model.shape.BoundingBox().DiagonalLength / division)
    assert not result.skipped and result.shell.open_edges == [] and result.shell.nonmanifold_edges == []
    assert edge_mismatch(result.shell) == 0.0
    run_out = result.blocks_of(25)
    assert len(run_out) == 4 and all(quality(g.points).folded == 0 for g in result.grids)
    points, tris = merged_triangles(as_blocks(result.grids))
    mesh = trimesh.Trimesh(points, tris, process=False)
    assert mesh.is_watertight and mesh.is_winding_consistent
    assert abs(mesh.volume) == pytest.approx(_volume(model.shape), rel=0.06)
    cap = result.blocks_of(27)  # the shank's end: a butterfly on the run-out's circle
    assert max(quality(g.points).skewness_max for g in cap) < 0.5


@pytest.mark.corpus
def test_a_face_whose_one_block_folds_in_a_shell_is_cut_into_blocks_and_the_counts_solved_again():
    """The outer skin of the Onshape 777 (its touching solids' union): the fuselage
    panels 25 and 30, where the wing's root cuts a slot with a rounded end into them,
    have a collapsed edge at the nose, and their one block folds in (u, v). Each is cut
    into blocks where its slot bends (``"bends"``), the nose a collapsed side of a
    block, and the shell's counts solved again with their conditions: the blocks meet
    the shell's points, and every face kept is unfolded. The merged mesh is open only
    on the shell's open edges (beside the faces skipped)."""
    path = corpus_file("afem/777-200LR_Onshape.step")  # skips without the corpus
    model = ng.read_cad(path)
    diagonal = cq.Compound.makeCompound(list(model)).BoundingBox().DiagonalLength
    skin = ng.mesh_cad(path, spacing=diagonal / 40, solids="skin")
    for k in (25, 30):
        assert len(skin.blocks_of(k)) == 3 and k not in [n for n, _ in skin.skipped]
        assert sum(quality(g.points).degenerate > 0 for g in skin.blocks_of(k)) == 1  # the nose
    assert edge_mismatch(skin.shell) == 0.0
    assert all(g.folded is None and quality(g.points).folded == 0 for g in skin.grids)
    # faces 23 and 27, where the fuselage cuts the wing's root at a shallow angle, have
    # a sliver spike (tips of 13.5 degrees beside 342.8): cut off as a block whose side
    # at the tip is collapsed (its cells fan out from one point), and the rest
    for k in (23, 27):
        blocks = skin.blocks_of(k)
        assert len(blocks) == 3 and k not in [n for n, _ in skin.skipped]
        assert sum(quality(g.points).degenerate > 0 for g in blocks) == 1
    # faces whose every way fails in the arc-length space are made in the milder
    # centripetal one, and say so: 24 and 26 (a tip beside a hooked edge: the space
    # folds, and the bends close no lattice), 49 (a sliver beside 25: its space folds at
    # the counts 25's blocks give their shared edge, as one block and as blocks) and 50
    # (a spike whose rest has a corner of 162 degrees where a rounded edge begins: its
    # blocks' space folds)
    # (beside what the blocks that lie off the surface say of themselves: dropped here)
    notes = {k: "; ".join(part for part in note.split("; ") if " off the face's surface (" not in part)
             for k, note in skin.notes}  # fmt: skip
    notes = {k: note for k, note in notes.items() if note}
    assert sorted(notes) == [24, 26, 49, 50]
    for k in (24, 26, 49, 50):
        assert notes[k].startswith(f"{model.names[k]}: made in the centripetal parameter space; in the "
                                   "arclength space: "), notes[k]
        assert "space folds" in notes[k] and skin.blocks_of(k)
    assert len(skin.blocks_of(50)) == 3
    # no face skipped: the shell is open only along the CAD's free edges after sewing
    assert not skin.skipped
    assert len(skin.shell.open_edges) == skin.shell.sewing.free_after == 6
    points, tris = merged_triangles(as_blocks(skin.grids))
    edges = np.sort(np.concatenate([tris[:, [0, 1]], tris[:, [1, 2]], tris[:, [2, 0]]]), axis=1)
    edges = edges[edges[:, 0] != edges[:, 1]]  # the collapsed cells' sides
    unique, uses = np.unique(edges, axis=0, return_counts=True)
    assert uses.max() == 2
    rim = np.concatenate([skin.shell.edge_points[g] for g in skin.shell.open_edges])
    ends = points[unique[uses == 1]].reshape(-1, 3)
    assert cKDTree(rim).query(ends)[0].max() == 0.0
    # without the fallback they are skipped, with the arc-length space's reasons, each
    # said once
    strict = ng.mesh_cad(path, spacing=diagonal / 40, solids="skin", space_fallback=False)
    assert sorted(k for k, _ in strict.skipped) == [24, 26, 49, 50]
    assert all(" off the face's surface (" in note and "made in the" not in note for _, note in strict.notes)
    for k, reason in strict.skipped:
        assert reason.startswith(f"{model.names[k]}: ") and "; as blocks: " in reason, reason
        assert "centripetal" not in reason and "tried in" not in reason, reason
        first = reason.split(": ", 1)[1].split("; as blocks: ")[0]
        assert reason.count(first) == 1, reason
    assert [(k, notes[k].split("; in the arclength space: ", 1)[1]) for k in (24, 26, 49, 50)] == [
        (k, r.split(": ", 1)[1]) for k, r in strict.skipped]


@pytest.mark.corpus
def test_refinements_that_did_not_help_are_undone_with_the_ones_they_caused():
    """The Onshape 777's skin at 1/80 of its diagonal: a face whose blocks fold gets
    finer counts, three times, that do not help it; faces around it fold at the counts
    those raise and are refined in turn (the strip fuselage panel 25's blocks put round
    its notch folds at 5 x 107; at its own counts, 5 x 26, it does not). Once the first
    refinement is given up, those made since go too: panel 25 is three blocks, every
    grid unfolded, no face skipped, and the shell open only along the CAD's 6 free
    edges after sewing (before: panel 25 skipped, 15 open edges)."""
    path = corpus_file("afem/777-200LR_Onshape.step")  # skips without the corpus
    model = ng.read_cad(path)
    diagonal = cq.Compound.makeCompound(list(model)).BoundingBox().DiagonalLength
    skin = ng.mesh_cad(path, spacing=diagonal / 80, solids="skin")
    assert not skin.skipped
    assert len(skin.blocks_of(25)) == 3
    assert all(g.folded is None and quality(g.points).folded == 0 for g in skin.grids)
    assert len(skin.shell.open_edges) == skin.shell.sewing.free_after == 6


def test_a_slotted_cone_is_watertight_its_apex_one_point_of_every_block(tmp_path):
    """A slot through a cone: its side is a face with two holes (the slot's windows)
    and a collapsed edge (the apex, long in (u, v)). The side is cut into blocks whose
    sides along the apex take their counts from the sides across them, all their
    points the apex itself (bitwise), so that the shell is watertight; its volume
    converges on OpenCASCADE's at second order."""
    solid = cq.Solid.makeCone(1, 0, 2).cut(cq.Solid.makeBox(0.4, 3, 0.6, pnt=cq.Vector(-0.2, -1.5, 0.6)))
    path = tmp_path / "slotted_cone.step"
    solid.exportStep(str(path))
    errors = []
    for spacing in (0.1, 0.05):
        result = ng.mesh_cad(path, spacing=spacing)
        assert result.skipped == [] and len(result.blocks_of(0)) > 10
        assert edge_mismatch(result.shell) == 0.0 and result.shell.open_edges == []
        assert all(quality(g.points).folded == 0 for g in result.grids)
        apex = [p for g in result.blocks_of(0) for p in g.points.reshape(-1, 3) if np.linalg.norm(p - (0, 0, 2)) < 1e-6]
        assert len(apex) > 10 and all((p == apex[0]).all() for p in apex)
        points, tris = merged_triangles(as_blocks(result.grids))
        mesh = trimesh.Trimesh(points, tris, process=False)
        assert mesh.is_watertight
        errors.append(abs(mesh.volume / _volume(solid) - 1.0))
    assert errors[0] < 5e-3 and errors[1] < errors[0] / 3  # measured 4.4e-3, 1.3e-3
