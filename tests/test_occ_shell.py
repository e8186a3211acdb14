"""Conformal multi-block grids of whole solids: shared edges point for point, watertight."""

from __future__ import annotations

import math

import cadquery as cq
import numpy as np
import pytest
import trimesh
from OCP.BRepGProp import BRepGProp
from OCP.GProp import GProp_GProps

import nurbsgrid as ng
from nurbsgrid.errors import InputError
from nurbsgrid.io.mesh import merged_quads
from nurbsgrid.io._base import as_blocks
from nurbsgrid.occ.read import read_cad
from nurbsgrid.conformal import edge_mismatch
from nurbsgrid.mesh import grid_shell
from occ_helpers import REPO, corpus_file


def _volume(shape) -> float:
    # The adaptive integration: the default one is wrong by 20% on the closed wing's
    # caps (planes bounded by a periodic spline).
    props = GProp_GProps()
    BRepGProp.VolumeProperties_s(getattr(shape, "wrapped", shape), props, 1e-6)
    return props.Mass()


def _diagonal(shape) -> float:
    return shape.BoundingBox().DiagonalLength


def _box():
    return cq.Workplane().box(2.0, 1.0, 0.5).val()


def _cylinder():
    return cq.Workplane().cylinder(2.0, 0.5).val()


def _filleted_box():
    return cq.Workplane().box(2.0, 1.0, 0.5).edges().fillet(0.1).val()


def _closed_wing():
    model = read_cad(REPO / "models" / "closed_wing.step")
    return model.shape.Solids()[0]


def _sphere():
    return cq.Solid.makeSphere(1.0)


def _cone():
    return cq.Solid.makeCone(1.0, 0.0, 2.0)


SOLIDS = {
    "box": (_box, 0.1),
    "sphere": (_sphere, 0.15),
    "cone": (_cone, 0.15),
    "cylinder": (_cylinder, 0.1),
    "filleted_box": (_filleted_box, 0.08),
    "closed_wing": (_closed_wing, 0.1),
}


def _check_watertight(shell, solid, tmp_path, ext="ply"):
    path = tmp_path / f"shell.{ext}"
    ng.write(path, shell.grids, merge=True)
    mesh = trimesh.load(path, force="mesh", process=True)
    assert mesh.is_watertight
    assert mesh.is_winding_consistent
    volume = _volume(solid)
    assert mesh.volume > 0  # normals out of the solid
    assert abs(mesh.volume / volume - 1.0) < 0.02
    return mesh


def _shared_edges_agree(shell) -> float:
    """Compare the two blocks on each shared edge directly, side point against side point."""
    worst = 0.0
    found = {}
    for b, (grid, sides) in enumerate(zip(shell.grids, shell.sides)):
        p = grid.points
        lines = {"imin": p[0, :], "imax": p[-1, :], "jmin": p[:, 0], "jmax": p[:, -1]}
        for name, runs in sides.items():
            for r in runs:
                if r.edge < 0:
                    continue
                x = lines[name][r.start:r.stop + 1]
                lo = min(r.first, r.last)
                x = x if r.first <= r.last else x[::-1]
                for other, lo2, y in found.get(r.edge, []):
                    a0, a1 = max(lo, lo2), min(lo + len(x), lo2 + len(y))
                    if a1 > a0:
                        worst = max(worst, float(np.abs(x[a0 - lo:a1 - lo] - y[a0 - lo2:a1 - lo2]).max()))
                found.setdefault(r.edge, []).append((b, lo, x))
    shared = sum(len({b for b, _, _ in v}) >= 2 or len(v) >= 2 for v in found.values())
    assert shared > 0
    return worst


@pytest.mark.parametrize("name", list(SOLIDS))
def test_solid_is_gridded_watertight_with_its_volume(name, tmp_path):
    make, spacing = SOLIDS[name]
    solid = make()
    shell = grid_shell(solid, spacing=spacing)
    assert sorted(set(shell.indices)) == list(range(len(solid.Faces())))  # no face skipped
    assert edge_mismatch(shell) == 0.0
    assert _shared_edges_agree(shell) <= 1e-12
    _check_watertight(shell, solid, tmp_path)


@pytest.mark.parametrize("ext", ["stl", "obj", "glb"])
def test_merged_triangle_formats_are_watertight(ext, tmp_path):
    shell = grid_shell(_cylinder(), spacing=0.15)
    _check_watertight(shell, _cylinder(), tmp_path, ext)


@pytest.mark.parametrize("ext", ["vtu", "msh"])
def test_merged_quads_share_points(ext, tmp_path):
    import meshio

    shell = grid_shell(_filleted_box(), spacing=0.1)
    ng.write(tmp_path / f"shell.{ext}", shell.grids, merge=True)
    mesh = meshio.read(tmp_path / f"shell.{ext}")
    points, quads, _, tris, _ = merged_quads(as_blocks(shell.grids))
    assert len(mesh.points) == len(points)
    assert sum(len(c.data) for c in mesh.cells) == len(quads) + len(tris)
    faces = np.concatenate([quads[:, [0, 1, 2]], quads[:, [0, 2, 3]], tris])
    assert trimesh.Trimesh(points, faces, process=False).is_watertight


def test_opposite_sides_of_every_block_have_equal_counts():
    shell = grid_shell(_filleted_box(), spacing=0.07)
    for grid, sides in zip(shell.grids, shell.sides):
        nl, nm = grid.shape
        assert sides["jmin"][-1].stop == sides["jmax"][-1].stop == nl - 1
        assert sides["imin"][-1].stop == sides["imax"][-1].stop == nm - 1


def test_cylinder_caps_are_butterflies_and_the_seam_closes():
    """A cap (one closed edge) is a butterfly of five blocks, not one block with four
    corners at 180 degrees; its edge gets an even count, the side closes its seam."""
    from nurbsgrid.metrics import quality

    shell = grid_shell(_cylinder(), spacing=0.1)
    faces = _cylinder().Faces()
    caps = [k for k, f in enumerate(faces) if f.geomType() == "PLANE"]
    assert len(caps) == 2
    for k in caps:
        blocks = [g for g, n in zip(shell.grids, shell.indices) if n == k]
        assert len(blocks) == 5
        assert max(quality(b.points).skewness_max for b in blocks) < 0.6
    (side,) = [g for g, n in zip(shell.grids, shell.indices) if n not in caps]
    assert np.array_equal(side.points[0], side.points[-1])
    for p in shell.edge_points:
        if np.array_equal(p[0], p[-1]) and np.ptp(p[:, 2]) == 0.0:
            assert (len(p) - 1) % 2 == 0


def test_spacing_sets_the_counts():
    coarse = grid_shell(_box(), spacing=0.25)
    fine = grid_shell(_box(), spacing=0.1)
    assert sorted(g.shape for g in coarse.grids)[0] == (3, 5)
    assert sorted(g.shape for g in fine.grids)[0] == (6, 11)
    for edge in fine.edge_points:
        d = np.linalg.norm(np.diff(edge, axis=0), axis=1)
        assert d.max() <= 0.1 + 1e-12


def test_cluster_toward_an_edge():
    solid = _box()
    plain = grid_shell(solid, spacing=0.1)
    lengths = [float(np.linalg.norm(np.diff(p, axis=0), axis=1).sum()) for p in plain.edge_points]
    target = int(np.argmax(lengths))
    shell = grid_shell(solid, spacing=0.1, cluster={target: 0.005})
    assert edge_mismatch(shell) == 0.0
    ends = {tuple(plain.edge_points[target][0]), tuple(plain.edge_points[target][-1])}
    clustered = 0
    for g, pts in enumerate(shell.edge_points):
        if g == target:
            continue
        d = np.linalg.norm(np.diff(pts, axis=0), axis=1)
        if tuple(pts[0]) in ends:
            assert d[0] == pytest.approx(0.005, rel=1e-4)
            clustered += 1
        if tuple(pts[-1]) in ends:
            assert d[-1] == pytest.approx(0.005, rel=1e-4)
            clustered += 1
    assert clustered == 4


def test_bad_spacing_is_refused():
    with pytest.raises(InputError, match="spacing"):
        grid_shell(_box(), spacing=0.0)


STEP_777 = "afem/777-200LR_Onshape.step"


def _solids_777():
    model = read_cad(corpus_file(STEP_777))
    return model.shape.Solids()


@pytest.mark.corpus
@pytest.mark.parametrize("k", range(6))
def test_777_components_are_watertight(k, tmp_path):
    solids = _solids_777()
    solid = solids[k]
    shell = grid_shell(solid, spacing=_diagonal(solid) / 60)
    assert len(shell.grids) == len(solid.Faces())
    assert edge_mismatch(shell) == 0.0
    assert _shared_edges_agree(shell) <= 1e-12 * _diagonal(solid)
    _check_watertight(shell, solid, tmp_path)


def test_mesh_cad_spacing_gives_the_conformal_shell():
    result = ng.mesh_cad(REPO / "models" / "closed_wing.step", spacing=0.1)
    # the wing's one block, and a butterfly of five blocks on each cap
    assert not result.skipped and [len(result.blocks_of(k)) for k in range(3)] == [1, 5, 5]
    assert result.shell is not None and edge_mismatch(result.shell) == 0.0
    assert result.indices == [0] + [1] * 5 + [2] * 5


def test_a_spacing_too_coarse_for_the_leading_edge_gives_that_face_twice_the_counts_and_keeps_the_shell_closed():
    """At 0.25 the wing's face gets a few cells around its thin leading edge, which turn
    by more than 120 degrees (ng.quality calls them folded). Its edges then get twice
    their counts, the shell's counts are solved again, and the wing, its tip and its
    root make one closed conformal shell."""
    from nurbsgrid.io.mesh import merged_triangles

    path = REPO / "models" / "closed_wing.step"
    result = ng.mesh_cad(path, spacing=0.25)
    assert result.skipped == [] and sorted(set(result.indices)) == [0, 1, 2]
    assert edge_mismatch(result.shell) == 0.0
    assert all(g.folded is None and ng.quality(g.points).folded == 0 for g in result.grids)
    # at least twice the counts of the spacing (each side's length over 0.25, up)
    wing = result.blocks_of(0)[0].points
    for side, intervals in ((wing[:, 0], wing.shape[0] - 1), (wing[0], wing.shape[1] - 1)):
        length = np.linalg.norm(np.diff(side, axis=0), axis=1).sum()
        assert intervals >= 2 * math.ceil(length / 0.25)
    points, tris = merged_triangles(as_blocks(result.grids))
    assert trimesh.Trimesh(points, tris, process=False).is_watertight


@pytest.mark.corpus
def test_faces_whose_grids_fold_at_a_thin_leading_edge_get_finer_counts_until_they_do_not():
    """777-200LR_nosplit.stp at 1/40 of its diagonal: the root faces 6 and 8 fold at
    the root's leading edge (a section of zero thickness) with the counts of the
    spacing, and with twice them; with four times them they do not. Face 10, whose
    root section collapses to its chord, needs eight times them (33 points round its
    leading edge are too few), and the two cells back to back where that section
    turns (a knife point) are no fold: every face is gridded, and the shell is open
    only where the CAD is after sewing. In shape mode at 129 x 81, the cell whose
    corner is that point is judged by the patch of its opposite corner (the point is
    on both sheets)."""
    from nurbsgrid.metrics import knife_points

    path = corpus_file("afem/777-200LR_nosplit.stp")  # skips without the corpus
    model = read_cad(path)
    result = ng.mesh_cad(path, spacing=model.shape.BoundingBox().DiagonalLength / 40)
    assert not result.skipped
    # nothing made in a milder space: the notes only say which blocks lie off the surface
    off = {k for g, k in zip(result.grids, result.indices) if g.off_surface}
    assert {k for k, _ in result.notes} == off and all(" off the face's surface " in n for _, n in result.notes)
    assert not any("made in the" in n for _, n in result.notes)
    assert {6, 8, 10} <= set(result.indices)
    shell = result.shell
    assert len(shell.open_edges) == shell.sewing.free_after == 26
    assert edge_mismatch(shell) == 0.0
    assert all(g.folded is None and ng.quality(g.points).folded == 0 for g in result.grids)
    (face,) = result.blocks_of(10)
    assert face.shape[0] == 65 and knife_points(face.points)[:, 0].any()
    shaped = ng.mesh_cad(path, (129, 81), faces=10)
    assert not shaped.skipped and shaped.grids[0].folded is None
    assert knife_points(shaped.grids[0].points)[64, 0]


@pytest.mark.corpus
def test_cells_beside_a_knife_point_are_judged_by_the_patch_across_from_it():
    """777-200LR_nosplit.stp at 1/30 of its diagonal: with eight times its counts, a
    cell of face 10 beside the knife point where its tip section turns has its first
    corner on the leading edge's line, which so close to the tip is as thin as a
    knife: that corner's patch may be the other sheet's. Each cell with a knife point
    for a corner is judged by the patch of the corner across from it: every face is
    gridded, and the shell is open only where the CAD is after sewing."""
    path = corpus_file("afem/777-200LR_nosplit.stp")  # skips without the corpus
    model = read_cad(path)
    result = ng.mesh_cad(path, spacing=model.shape.BoundingBox().DiagonalLength / 30)
    assert not result.skipped and 10 in result.indices
    assert len(result.shell.open_edges) == result.shell.sewing.free_after == 26
    assert all(g.folded is None and ng.quality(g.points).folded == 0 for g in result.grids)


@pytest.mark.corpus
def test_a_spiked_flank_is_cut_before_finer_counts_and_a_notch_over_a_step_is_cut_along_it():
    """The screw at 1/40 of its diagonal. Its thread flank 12 (a tip of 7.4 degrees
    beside a vertex of 343) folds as one block at the tip whatever its counts: it is cut
    into blocks at once, unfolded, instead of refined; no edge keeps three times the
    intervals of the spacing (refinements that did not help are undone with those they
    forced on the faces around: without the undoing, flank 12's neighbours keep 8 times).
    The run-out's face 3 has a notch whose reflex vertex lies straight above a step of
    its bottom edge: the lattice puts the two on one line (a node 0.1 beside the notch's
    vertex made a sliver block that folded at every count, and the face was skipped).
    The run-out's face 25, whose seam's two sides no lattice gives equal counts, is
    cut at a pole (see test_shell_decompose): no face is skipped."""
    path = corpus_file("build123d/M6-1x12-countersunk-screw.step")  # skips without the corpus
    model = read_cad(path)
    spacing = model.shape.BoundingBox().DiagonalLength / 40
    result = ng.mesh_cad(path, spacing=spacing)
    assert 12 not in dict(result.skipped) and len(result.blocks_of(12)) == 3
    assert 3 not in dict(result.skipped) and len(result.blocks_of(3)) == 6
    assert all(g.folded is None and ng.quality(g.points).folded == 0 for g in result.grids)
    assert max(ng.quality(g.points).skewness_max for g in result.blocks_of(3)) < 0.5
    for p in result.shell.edge_points:
        length = float(np.linalg.norm(np.diff(p, axis=0), axis=1).sum())
        if length > 2 * spacing:
            assert (len(p) - 1) * spacing / length < 3.0, (len(p), length)
    assert not result.skipped and result.shell.open_edges == []


@pytest.mark.corpus
def test_a_face_skipped_after_finer_counts_says_each_try_once_in_order():
    """777-200LR_nosplit.stp at 1/20 of its diagonal: face 10, whose root section
    collapses to its chord, folds at every count. Its reason leads with the round kept
    (8 times its edges' counts), then says each other try once, in the order tried, and
    which spaces were tried; with finer counts tried, it gives no hint of a finer grid."""
    path = corpus_file("afem/777-200LR_nosplit.stp")  # skips without the corpus
    model = read_cad(path)
    result = ng.mesh_cad(path, spacing=model.shape.BoundingBox().DiagonalLength / 20)
    why = dict(result.skipped)[10]
    assert why.startswith(f"{model.names[10]}: with 8 times its edges' counts: its ") and "grid folds" in why, why
    tries = ["; with the counts of the spacing: its ", "; with twice its edges' counts: its ",
             "; with 4 times its edges' counts: its ", "; as blocks: "]
    at = [why.find(t) for t in tries]
    assert all(why.count(t) == 1 for t in tries), why
    assert at == sorted(at) and why.count("8 times") == 1, why
    assert why.endswith("; tried in the arclength, centripetal and uniform spaces"), why
    assert "finer grid" not in why
    assert 10 not in result.indices and not any(n == 10 for n, _ in result.notes)


@pytest.mark.corpus
def test_a_face_whose_one_block_conflicts_and_whose_blocks_fail_gives_both_reasons():
    """777-200LR.stp at 1/40 of its diagonal: face 99, twelve edges after sewing, gets
    counts on its long and its short sides from its neighbours that its one block
    cannot make equal, and its outer loop (a reflex vertex of 200.3 degrees) cannot
    be cut into blocks: its reason says both. Every other face skipped is one the file
    holds twice or one of no area."""
    path = corpus_file("afem/777-200LR.stp")  # skips without the corpus
    model = read_cad(path)
    result = ng.mesh_cad(path, spacing=model.shape.BoundingBox().DiagonalLength / 40)
    why = dict(result.skipped)[99]
    assert why.startswith(f"{model.names[99]}: its opposite sides cannot get equal point counts with the faces "
                          "around it: the counts they force on edge "), why
    assert "; as blocks: cannot be decomposed: its outer loop (angles [" in why, why
    others = [r for n, r in result.skipped if n != 99]
    assert len(others) == 50
    assert all(any(s in r for s in ("collapses to a point", "has zero area", "the file holds it twice"))
               for r in others), others


def test_cli_spacing_writes_one_watertight_mesh(tmp_path, capsys):
    from nurbsgrid.cli import main

    wing, out = str(REPO / "models" / "closed_wing.step"), tmp_path / "wing.stl"
    assert main(["mesh", wing, "-o", str(out), "--spacing", "0.1"]) == 0
    assert trimesh.load(out).is_watertight
    assert main(["mesh", wing, "-o", str(out), "--cluster", "0:0.01"]) == 2
    assert "--cluster needs --spacing" in capsys.readouterr().err


def test_cgns_one_to_one_interfaces(tmp_path):
    import shutil
    import subprocess

    import h5py

    from nurbsgrid.io.connectivity import one_to_one

    shell = grid_shell(_cylinder(), spacing=0.25)
    path = tmp_path / "cylinder.cgns"
    ng.write(path, shell.grids, connectivity=True)
    interfaces = one_to_one([g.points for g in shell.grids])
    # both ways: the seam; per cap, its butterfly's 8 cuts and its 4 petals' arcs on
    # the side block
    assert len(interfaces) == 2 + 2 * (2 * 8 + 2 * 4)
    found = 0
    with h5py.File(path, "r") as f:
        base = f["Base"]
        zones = [n for n, z in base.items() if isinstance(z, h5py.Group) and z.attrs["label"] == b"Zone_t"]

        def xyz(zone, ij):
            c = base[zone]["GridCoordinates"]
            # stored as (nj, ni): Fortran (ni, nj) reversed
            return np.array([c[f"Coordinate{a}"][" data"][ij[1] - 1, ij[0] - 1] for a in "XYZ"])

        for name in zones:
            if "ZoneGridConnectivity" not in base[name]:
                continue
            for link in base[name]["ZoneGridConnectivity"].values():
                if not isinstance(link, h5py.Group):
                    continue
                donor = bytes(link[" data"][()]).decode()
                begin, end = link["PointRange"][" data"][()]
                dbegin, dend = link["PointRangeDonor"][" data"][()]
                transform = link["Transform"][" data"][()]
                assert link["Transform"].attrs["label"].decode() == '"int[IndexDimension]"'
                matrix = np.zeros((2, 2), int)
                for k, t in enumerate(transform):
                    matrix[abs(t) - 1, k] = np.sign(t)
                # the transform takes begin to begin and end to end, on equal points
                assert np.array_equal(matrix @ (end - begin) + dbegin, dend)
                assert np.array_equal(xyz(name, begin), xyz(donor, dbegin))
                assert np.array_equal(xyz(name, end), xyz(donor, dend))
                found += 1
    assert found == len(interfaces)
    if shutil.which("cgnscheck"):
        run = subprocess.run(["cgnscheck", str(path)], capture_output=True, text=True, timeout=60)
        assert run.returncode == 0 and "ERROR" not in run.stdout.upper()


def test_multiblock_plot3d_keeps_the_shared_points(tmp_path):
    shell = grid_shell(_filleted_box(), spacing=0.1)
    path = tmp_path / "shell.x"
    ng.write(path, shell.grids)
    blocks = ng.read_plot3d(path)
    assert len(blocks) == len(shell.grids)
    for block, grid in zip(blocks, shell.grids):
        assert np.array_equal(block, grid.points)  # (ni, nj, 3), bitwise: still conformal


def test_split_loop_makes_a_disc_four_sided():
    from nurbsgrid.occ.sample import sample_layout
    from nurbsgrid.occ.topology import face_loop, grid_layout, split_loop

    disc = cq.Face.makeFromWires(cq.Wire.makeCircle(1.0, cq.Vector(), cq.Vector(0, 0, 1)))
    loop = split_loop(face_loop(disc), {0: 4})
    assert loop.n == 4
    lengths = [e.length for e in loop.edges]
    assert lengths == pytest.approx([lengths[0]] * 4, rel=1e-12)
    assert lengths[0] == pytest.approx(math.pi / 2, rel=1e-3)  # the chords of the loop tables
    layout = grid_layout(loop)
    assert layout.corners == (0, 1, 2, 3) and not any(layout.collapsed)
    bg, _ = sample_layout(loop, layout, (21, 21), name="disc")
    assert np.linalg.norm(bg.points[[0, -1, -1, 0], [0, 0, -1, -1]], axis=1) == pytest.approx([1.0] * 4)


def test_cluster_that_cannot_fit_names_the_edge():
    with pytest.raises(InputError, match=r"cluster: edge \d+"):
        grid_shell(_box(), spacing=0.25, cluster={0: 1.5})


def test_edge_points_lie_on_the_true_curve_evenly_in_arc_length():
    """On the cylinder's circles (where the caps' butterflies put the nodes, evenly
    between them) and on a filleted box's arcs (evenly along each edge)."""
    shell = grid_shell(_cylinder(), spacing=0.1)
    circles = [p for p in shell.edge_points if np.ptp(p[:, 2]) == 0.0]
    assert len(circles) == 2
    for p in circles:
        assert np.abs(np.linalg.norm(p[:, :2], axis=1) - 0.5).max() < 1e-12
        assert np.array_equal(p[0], p[-1])  # a closed edge ends where it starts
        steps = np.abs(np.diff(np.unwrap(np.arctan2(p[:, 1], p[:, 0]))))
        assert np.ptp(steps) < 0.5 * steps.mean()  # between nodes, even steps
    shell = grid_shell(_filleted_box(), spacing=0.08)
    for p in shell.edge_points:
        steps = np.linalg.norm(np.diff(p, axis=0), axis=1)
        if len(steps) > 1 and steps.max() > 0:
            assert np.ptp(steps) < 1e-3 * steps.mean()  # chords of equal arcs


def test_wing_body_with_pole_sides_is_one_watertight_mesh(tmp_path):
    # the fuselage's two sides are poles (degenerate edges): its count around comes
    # from the length of its grid lines, not from its sides
    path = REPO / "models" / "hsct_wing_body.step"
    model = read_cad(path)
    result = ng.mesh_cad(path, spacing=_diagonal(model.shape) / 50)
    assert not result.skipped and len(result.grids) == len(model)
    assert min(min(g.shape) for g in result.grids) >= 3
    ng.write(tmp_path / "hsct.ply", result.grids, merge=True)
    assert trimesh.load(tmp_path / "hsct.ply", process=True).is_watertight
