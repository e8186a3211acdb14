"""mesh_cad: whole files to named grids, faces selected or skipped with a reason, on the true surface."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import cadquery as cq
import numpy as np
import pytest
from OCP.BRep import BRep_Tool
from OCP.GeomAPI import GeomAPI_ProjectPointOnSurf
from OCP.gp import gp_Pnt

import nurbsgrid as ng
from nurbsgrid.errors import CADError, InputError, OptionError
from nurbsgrid.mesh import MeshResult, mesh_cad
from nurbsgrid.occ.loops import describe_decomposition
from nurbsgrid.occ.read import read_cad
from nurbsgrid.occ.surface import FaceSurface
from occ_helpers import REPO, corpus_file

MODELS = REPO / "models"
SMALL = dict(background=(21, 21))


def model(name: str) -> Path:
    path = MODELS / name
    if not path.is_file():
        pytest.skip(f"{path} missing: run examples/make_models.py")
    return path


@pytest.fixture(scope="module")
def box_step(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("cad") / "box.step"
    cq.Solid.makeBox(2, 3, 4).exportStep(str(path))
    return path


@pytest.fixture(scope="module")
def holed_step(tmp_path_factory) -> Path:
    """A plate with a hole: its top and bottom faces have two wires."""
    path = tmp_path_factory.mktemp("cad") / "holed.step"
    cq.Workplane().box(2, 2, 0.5).faces(">Z").workplane().hole(0.5).val().exportStep(str(path))
    return path


def test_public_name_is_mesh_cad():
    assert ng.mesh_cad is mesh_cad


def test_one_named_grid_per_face(box_step):
    result = mesh_cad(box_step, (7, 5), **SMALL)
    assert isinstance(result, MeshResult)
    assert len(result.grids) == 6 and result.skipped == []
    assert [g.name for g in result.grids] == read_cad(box_step).names
    assert result.indices == list(range(6))
    assert all(g.shape == (7, 5) for g in result.grids)
    assert result.unit == "mm"


def test_result_is_frozen(box_step):
    result = mesh_cad(box_step, (3, 3), faces=[0], **SMALL)
    with pytest.raises(dataclasses.FrozenInstanceError):
        result.unit = "m"  # type: ignore[misc]


def test_grids_lie_on_their_faces(box_step):
    faces = read_cad(box_step)
    result = mesh_cad(box_step, (9, 9), **SMALL)
    for k, grid in zip(result.indices, result.grids):
        surface = FaceSurface(faces[k])
        assert surface.distance(grid.points).max() < 1e-12 * surface.size


@pytest.mark.parametrize("faces, indices", [([0, 2], [0, 2]), ([5, 1], [5, 1]), (3, [3]), (range(2), [0, 1])])
def test_faces_selects_by_index(faces, indices, box_step):
    result = mesh_cad(box_step, (3, 3), faces=faces, **SMALL)
    assert result.indices == indices
    assert [g.name for g in result.grids] == [f"face{k}" for k in indices]


@pytest.mark.parametrize("faces", [[6], [0, 7], [-1]])
def test_face_index_out_of_range_names_it_and_the_count(faces, box_step):
    bad = next(k for k in faces if not 0 <= k < 6)
    with pytest.raises(InputError, match=rf"face index {bad} out of range: the file has 6 faces \(0 to 5\)"):
        mesh_cad(box_step, (3, 3), faces=faces, **SMALL)


@pytest.mark.parametrize(
    "faces, match",
    [([1, 1], "listed twice"), (["a"], "not an integer"), ([1.5], "not an integer"), (object(), "faces must be")],
)
def test_bad_face_lists(faces, match, box_step):
    with pytest.raises(InputError, match=match):
        mesh_cad(box_step, (3, 3), faces=faces, **SMALL)


def test_faces_with_holes_are_gridded_as_blocks_named_after_the_face(holed_step):
    # the plate's top and bottom have a hole each: decomposed into 4-sided blocks
    result = mesh_cad(holed_step, (5, 5), **SMALL)
    assert result.skipped == [] and sorted(set(result.indices)) == list(range(7))
    names = read_cad(holed_step).names
    holed = [k for k in range(7) if len(result.blocks_of(k)) > 1]
    assert len(holed) == 2
    for k in holed:
        blocks = result.blocks_of(k)
        assert [g.name for g in blocks] == [f"{names[k]}.{b}" for b in range(len(blocks))]
        assert all(g.folded is None and g.quality().folded == 0 for g in blocks)
    assert result.indices == sorted(result.indices)


def test_faces_that_cannot_be_gridded_are_skipped_with_the_reason(tmp_path):
    # a blind hole in a ball: its flat bottom's outline (two reflex vertices, two
    # sharp ones) neither makes one block nor decomposes
    path = tmp_path / "ball.step"
    ball = cq.Solid.makeSphere(1.0).cut(cq.Solid.makeCylinder(0.3, 2, cq.Vector(0.5, 0, 0), cq.Vector(1, 0, 0)))
    ball.exportStep(str(path))
    result = mesh_cad(path, (5, 5), **SMALL)
    assert len(set(result.indices)) + len(result.skipped) == 5 and len(result.skipped) == 1
    assert sorted(set(result.indices) | {k for k, _ in result.skipped}) == list(range(5))
    for k, reason in result.skipped:
        assert reason.startswith(f"face{k}: the background folds in (u, v)")
        assert "; as blocks: cannot be decomposed: " in reason


def test_a_sphere_with_a_pole_and_a_bite_is_cut_where_its_loop_bends(tmp_path):
    """A blind hole in a ball: the half of the sphere the hole cuts has a collapsed
    edge (its pole) and a bite whose rim turns right along its edges (smooth
    vertices). It is cut into blocks at two new corners on the rim (``"bends"``), the
    pole a collapsed side of a block: bitwise one point wherever it is."""
    path = tmp_path / "ball.step"
    ball = cq.Solid.makeSphere(1.0).cut(cq.Solid.makeCylinder(0.3, 2, cq.Vector(0.5, 0, 0), cq.Vector(1, 0, 0)))
    ball.exportStep(str(path))
    result = mesh_cad(path, (5, 5), faces=[0], **SMALL)
    assert result.skipped == [] and "bends, 3 blocks" in describe_decomposition(read_cad(path).occ_faces[0], (5, 5))
    blocks = result.blocks_of(0)
    assert len(blocks) == 3 and all(g.folded is None and g.quality().folded == 0 for g in blocks)
    poles = []
    for g in blocks:
        for line in (g.points[:, 0], g.points[:, -1], g.points[0, :], g.points[-1, :]):
            if np.ptp(line, axis=0).max() <= 1e-9:
                assert (line == line[0]).all()
                poles.append(line[0])
    assert len(poles) == 3 and all((p == poles[0]).all() for p in poles)


def test_a_cylinder_grids_with_butterfly_caps(tmp_path):
    # each cap (one closed edge) is a central block and four around it, not one
    # block whose corners are at 180 degrees
    path = tmp_path / "cylinder.step"
    cq.Solid.makeCylinder(1, 2).exportStep(str(path))
    result = mesh_cad(path, (9, 9), **SMALL)
    assert result.skipped == [] and sorted(set(result.indices)) == [0, 1, 2]
    counts = sorted(len(result.blocks_of(k)) for k in range(3))
    assert counts == [1, 5, 5]
    for grid in result.grids:
        assert grid.quality().folded == 0
    for k in range(3):
        if len(result.blocks_of(k)) == 5:
            assert max(g.quality().skewness_max for g in result.blocks_of(k)) <= 0.6


@pytest.mark.parametrize(
    "options, error, match",
    [
        (dict(space="nope"), OptionError, "space='nope' is not one of"),
        (dict(interpolation="cubic"), OptionError, "interpolation="),
        (dict(speed=3), OptionError, "unknown grid option 'speed'"),
        (dict(exact="yes"), InputError, "exact must be True or False"),
        (dict(distribution=3), InputError, "distribution must be"),
        (dict(background=(1, 5)), InputError, "background"),
    ],
)
def test_bad_options_fail_before_reading_the_file(options, error, match, tmp_path):
    # the file does not exist: the options are checked first
    with pytest.raises(error, match=match):
        mesh_cad(tmp_path / "missing.step", (5, 5), **options)


def test_bad_shape(box_step):
    with pytest.raises(InputError, match="shape"):
        mesh_cad(box_step, (1, 5))


def test_unreadable_file_is_a_cad_error(tmp_path):
    path = tmp_path / "text.step"
    path.write_text("not step\n")
    with pytest.raises(CADError, match="not a readable STEP file"):
        mesh_cad(path, (5, 5))


def test_progress_is_called_after_each_face(box_step):
    calls = []
    mesh_cad(box_step, (3, 3), faces=[1, 3, 4], progress=lambda done, total: calls.append((done, total)), **SMALL)
    assert calls == [(1, 3), (2, 3), (3, 3)]


def test_generate_options_are_passed_on(box_step):
    uniform = mesh_cad(box_step, (9, 9), faces=[0], interpolation="bilinear", distribution=ng.Geometric(1.2), **SMALL)
    default = mesh_cad(box_step, (9, 9), faces=[0], **SMALL)
    assert not np.allclose(uniform.grids[0].points, default.grids[0].points)


# -- the demo models ------------------------------------------------------------------


@pytest.mark.parametrize(
    "name, shape",
    [
        ("hsct_wing_body.step", (17, 13)),
        ("wing.step", (17, 13)),
        ("distorted_patch.step", (17, 13)),
        # around the section: fewer points leave a crease sharper than a right angle
        # between the cells on either side of the thin trailing edge
        ("closed_wing.step", (129, 9)),
    ],
)
def test_models_grid_without_folds(name, shape):
    result = mesh_cad(model(name), shape, background=(41, 41))
    assert result.grids
    for grid in result.grids:
        q = grid.quality()
        assert q.folded == 0, (name, grid.name)
    # every face is gridded, the closed wing's one-edge caps too (split in four)
    assert result.skipped == []


def test_hsct_blocks_are_named_after_the_components():
    result = mesh_cad(model("hsct_wing_body.step"), (5, 5), background=(21, 21))
    names = [g.name for g in result.grids]
    assert names[0] == "fuselage"
    assert {"wing_upper_left_inboard", "wing_lower_right_outboard", "wing_tip_left"} <= set(names)
    assert len(set(names)) == len(names) == 11


def test_hsct_is_in_metres():
    result = mesh_cad(model("hsct_wing_body.step"), (5, 5), faces=[0], background=(21, 21))
    assert result.unit == "m"
    x = result.grids[0].points[..., 0]
    assert x.max() - x.min() == pytest.approx(90.0, rel=1e-6)


def test_closed_wing_side_is_one_wrap_around_grid():
    result = mesh_cad(model("closed_wing.step"), (33, 9), faces=[0], background=(65, 21))
    (grid,) = result.grids
    assert np.abs(grid.points[0] - grid.points[-1]).max() < 1e-9


@pytest.mark.parametrize("name", ["wing.step", "hsct_wing_body.step"])
def test_exact_points_lie_on_the_surface_within_1e_9_of_its_size(name):
    path = model(name)
    faces = read_cad(path)
    result = mesh_cad(path, (41, 31), exact=True, background=(61, 61))
    for k, grid in zip(result.indices, result.grids):
        surface = FaceSurface(faces[k])
        assert surface.distance(grid.points, uv_guess=grid.native_uv).max() <= 1e-9 * surface.size
        # and by OpenCASCADE's own projection, on a sample of the points
        geom = BRep_Tool.Surface_s(faces[k].wrapped)
        for p in grid.points.reshape(-1, 3)[::97]:
            proj = GeomAPI_ProjectPointOnSurf(gp_Pnt(*p), geom)
            if proj.NbPoints():
                assert proj.LowerDistance() <= 1e-9 * surface.size, (name, k)


@pytest.mark.parametrize("name", ["wing.step", "distorted_patch.step"])
def test_bicubic_is_far_closer_to_the_surface_than_bilinear(name):
    path = model(name)
    surface = FaceSurface(read_cad(path)[0])
    distances = {}
    for interpolation in ("bilinear", "bicubic"):
        (grid,) = mesh_cad(path, (81, 41), interpolation=interpolation, background=(101, 101)).grids
        distances[interpolation] = surface.distance(grid.points)
    assert distances["bicubic"].max() < distances["bilinear"].max() / 10
    assert distances["bicubic"].mean() < distances["bilinear"].mean() / 30


# -- the method's point: a face whose native (u, v) is far from arc length -------------------


def _quads(points: np.ndarray) -> np.ndarray:
    return np.stack([points[:-1, :-1], points[1:, :-1], points[1:, 1:], points[:-1, 1:]], axis=2).reshape(-1, 4, 3)


def _area_ratio_and_skewness(quads: np.ndarray) -> tuple[float, float]:
    """Cell-area ratio (max / min) and maximum equiangle skewness of (n, 4, 3) quads."""
    before = np.roll(quads, 1, axis=1) - quads
    after = np.roll(quads, -1, axis=1) - quads
    cos = (before * after).sum(-1) / np.linalg.norm(before, axis=-1) / np.linalg.norm(after, axis=-1)
    angle = np.degrees(np.arccos(np.clip(cos, -1, 1)))
    skew = np.maximum((angle.max(1) - 90) / 90, (90 - angle.min(1)) / 90)
    area = 0.5 * np.linalg.norm(np.cross(quads[:, 2] - quads[:, 0], quads[:, 3] - quads[:, 1]), axis=-1)
    return float(area.max() / area.min()), float(skew.max())


def _gmsh_transfinite_quads(path: Path, n: int) -> np.ndarray:
    gmsh = pytest.importorskip("gmsh")
    gmsh.initialize(["", "-v", "0"])
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.model.occ.importShapes(str(path))
        gmsh.model.occ.synchronize()
        for _, c in gmsh.model.getEntities(1):
            gmsh.model.mesh.setTransfiniteCurve(c, n)
        for _, s in gmsh.model.getEntities(2):
            gmsh.model.mesh.setTransfiniteSurface(s)
            gmsh.model.mesh.setRecombine(2, s)
        gmsh.model.mesh.generate(2)
        tags, coords, _ = gmsh.model.mesh.getNodes()
        xyz = coords.reshape(-1, 3)
        index = {t: i for i, t in enumerate(tags)}
        _, _, nodes = gmsh.model.mesh.getElements(2)
        quads = np.array([index[t] for t in nodes[0]]).reshape(-1, 4)
        assert len(tags) == n * n
        return xyz[quads]
    finally:
        gmsh.finalize()


def test_a_grid_off_its_surface_says_how_far_and_exact_puts_it_on(tmp_path, capsys):
    # an 11 x 11 background is too coarse for the wing's leading edge: its patches
    # leave the surface between their samples
    import warnings

    from nurbsgrid.cli import main

    wing = model("wing.step")
    coarse = mesh_cad(wing, (21, 21), background=(11, 11))
    grid = coarse.grids[0]
    geom = BRep_Tool.Surface_s(read_cad(wing).occ_faces[0])
    farthest = max(GeomAPI_ProjectPointOnSurf(gp_Pnt(*p), geom).LowerDistance() for p in grid.points.reshape(-1, 3))
    size = grid.surface.size
    assert farthest > 1e-3 * size and grid.off_surface == pytest.approx(farthest, rel=1e-9)
    ((k, note),) = coarse.notes
    assert k == 0 and note.startswith(f"{grid.name}: lies up to {farthest:.3g} off the face's surface")
    assert "exact=True" in note
    # the same in a job of several files, and from the command line
    (many,) = ng.mesh_many([wing], (21, 21), background=(11, 11))
    assert many.notes == coarse.notes
    assert main(["mesh", str(wing), "-o", str(tmp_path / "w.x"), "--shape", "21x21", "--background", "11x11"]) == 0
    assert f"face 0: {note}" in capsys.readouterr().err
    # on the default background it lies within 1e-4 of its size; exact grids are not checked
    fine = mesh_cad(wing, (21, 21))
    assert fine.grids[0].off_surface == 0.0 and not fine.notes
    exact = mesh_cad(wing, (21, 21), background=(11, 11), exact=True)
    assert exact.grids[0].off_surface is None and not exact.notes
    # the cadquery plugin warns
    import nurbsgrid.plugin  # noqa: F401  (registers Workplane.surfaceGrid)

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        cq.importers.importStep(str(wing)).surfaceGrid((21, 21), background=(11, 11))
    assert [type(w.message) for w in caught] == [ng.OffSurfaceWarning]
    assert str(caught[0].message).startswith("face0: lies up to")


def test_arclength_space_is_near_uniform_where_native_parameterization_and_gmsh_are_not():
    path = model("distorted_patch.step")
    n = 41
    ours = {
        space: _area_ratio_and_skewness(_quads(mesh_cad(path, (n, n), space=space, exact=True).grids[0].points))
        for space in ("arclength", "uniform")
    }
    gmsh = _area_ratio_and_skewness(_gmsh_transfinite_quads(path, n))
    # arc length: near-uniform cells, near-right angles
    assert ours["arclength"][0] < 1.2 and ours["arclength"][1] < 0.1
    # the face's own (u, v) (the uniform space of a natural-bounds background) and Gmsh
    for area, skew in (ours["uniform"], gmsh):
        assert area > 1.5 and skew > 0.2
    print(f"\narea ratio / max skewness, {n}x{n}: arclength {ours['arclength']}, "
          f"native {ours['uniform']}, gmsh {gmsh}")  # fmt: skip


# -- the corpus ---------------------------------------------------------------------------


@pytest.mark.corpus
@pytest.mark.slow
def test_openvsp_777_in_feet_grids_or_says_why():
    path = corpus_file("afem/777-200LR.stp")
    result = mesh_cad(path, (9, 9), background=(31, 31))
    assert result.unit == "foot"
    assert len(result.grids) + len(result.skipped) == 113
    assert len(result.grids) > 50
    names = read_cad(path).names
    for k, reason in result.skipped:
        assert reason.startswith(names[k] + ":") and len(reason) > len(names[k]) + 10
    for grid in result.grids:
        assert grid.quality().folded == 0, grid.name


def test_every_hsct_face_grids_on_the_default_101_background():
    # the wing tips are thin planar lenses: a polygon of their curved edges cuts inside
    # them, and only the exact classifier tells that fine samples are still inside
    result = mesh_cad(model("hsct_wing_body.step"), (21, 21))
    assert result.skipped == [] and len(result.grids) == 11


def test_on_the_true_surface_a_grid_s_boundary_is_on_the_true_edges():
    """A plane bounded by two arcs and two lines, on a coarse background (11 x 11):
    between the background's boundary samples a grid follows their chords, off the
    arcs by their sag. With ``exact=True`` every boundary point is moved onto its
    side's edges (the nearest point of their pcurves): on them to rounding, the
    corners kept, every point still on the surface, nothing folded."""
    from nurbsgrid.mesh import grid_face
    from sample_helpers import edge_distance

    face = (cq.Workplane().moveTo(0, 0).threePointArc((1, 0.3), (2, 0)).lineTo(2, 2)
            .threePointArc((1, 1.7), (0, 2)).close().extrude(1).faces("<Z").val())  # fmt: skip
    off = {}
    for exact in (False, True):
        grid = grid_face(face, "f", ng.GridOptions(exact=exact), shape=(21, 21), background=(11, 11)).grid
        p = grid.points
        ring = np.concatenate([p[:, 0], p[-1], p[:, -1], p[0]])
        off[exact] = edge_distance(ring, face).max()
        if exact:
            np.testing.assert_allclose(grid.surface.evaluate(grid.native_uv), p, rtol=0, atol=1e-14)
            corners = np.array([p[0, 0], p[-1, 0], p[-1, -1], p[0, -1]])
            assert np.abs(np.sort(corners, axis=0) - np.sort([[0, 0, 0], [2, 0, 0], [2, 2, 0], [0, 2, 0]],
                                                               axis=0)).max() < 1e-12
            assert grid.folded is None and ng.quality(p).folded == 0
    assert off[False] > 1e-6  # the chords' sag: what the check below would catch
    assert off[True] < 1e-12


@pytest.mark.corpus
def test_a_face_whose_arc_length_space_folds_is_made_in_the_centripetal_space_and_says_so():
    """Face 24 of the Onshape 777's outer skin (a tip of 11.6 degrees beside a hooked
    edge) on a 40 x 40 background: its arc-length parameter space folds and its loop
    closes no block lattice, so in that space it cannot be gridded. It is made, every
    way again, in the milder centripetal space: unfolded, bitwise the grid asked in that
    space, with a note (the plugin: a SpaceFallbackWarning) that says the asked space's
    reason. ``space_fallback=False`` refuses it with that reason."""
    import warnings

    import nurbsgrid.plugin  # noqa: F401
    from nurbsgrid.errors import FaceError, SpaceFallbackWarning
    from nurbsgrid.mesh import grid_shaped
    from nurbsgrid.occ.sew import outer_skin

    path = corpus_file("afem/777-200LR_Onshape.step")  # skips without the corpus
    cad = read_cad(path)
    skin, origin = outer_skin(cad.occ_shape, cad.occ_faces)
    face = skin[origin.index(24)]
    with pytest.raises(FaceError) as refused:
        grid_shaped(face, "tip", ng.GridOptions(space_fallback=False), (21, 21), (40, 40))
    why = str(refused.value)
    assert why.startswith("tip: the parameter space folds: ") and "; as blocks: cannot be decomposed: " in why
    made = grid_shaped(face, "tip", ng.GridOptions(), (21, 21), (40, 40))
    assert made.note == f"tip: made in the centripetal parameter space; in the arclength space: {why[5:]}"
    assert made.grid.folded is None and ng.quality(made.grid.points).folded == 0
    # the same grid as asked in the centripetal space directly, bitwise
    direct = grid_shaped(face, "tip", ng.GridOptions(space="centripetal"), (21, 21), (40, 40))
    assert direct.note is None and np.array_equal(direct.grid.points, made.grid.points)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        grids = cq.Workplane().add(cq.Face(face)).surfaceGrid(shape=(21, 21), background=(40, 40))
    assert len(grids) == 1 and np.array_equal(grids[0].points, made.grid.points)
    # on its 40 x 40 background the tip's grid also lies off the surface: said too
    assert [w.category for w in caught] == [SpaceFallbackWarning, ng.OffSurfaceWarning]
    assert str(caught[0].message).startswith("face0: made in the centripetal parameter space; in the arclength space")
    assert str(caught[1].message).startswith(f"face0: lies up to {grids[0].off_surface:.3g} off the face's surface")
