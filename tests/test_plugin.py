"""The cadquery plugin: Workplane.surfaceGrid on selected faces, shells and solids."""

from __future__ import annotations

import cadquery as cq
import numpy as np
import pytest

import nurbsgrid as ng
import nurbsgrid.plugin  # noqa: F401  (registers Workplane.surfaceGrid)
from nurbsgrid.errors import FaceError, InputError, OptionError
from nurbsgrid.occ.surface import FaceSurface

SMALL = dict(background=(21, 21))


def test_import_registers_the_method():
    assert cq.Workplane.surfaceGrid is nurbsgrid.plugin.surfaceGrid


def test_readme_example_grids_the_top_face():
    grids = cq.Workplane().box(2, 1, 1).faces(">Z").surfaceGrid(shape=(21, 11))
    (grid,) = grids
    assert isinstance(grid, ng.SurfaceGrid)
    assert grid.shape == (21, 11)
    assert np.allclose(grid.points[..., 2], 0.5)
    assert grid.points[..., 0].min() == pytest.approx(-1) and grid.points[..., 0].max() == pytest.approx(1)


def test_a_solid_grids_all_its_faces():
    box = cq.Workplane().box(2, 1, 1)
    grids = box.surfaceGrid((5, 5), **SMALL)
    assert [g.name for g in grids] == [f"face{k}" for k in range(6)]
    assert sum(g.quality().folded for g in grids) == 0


def test_grids_follow_the_stack_order():
    wp = cq.Workplane().box(2, 1, 1)
    top, bottom = wp.faces(">Z").val(), wp.faces("<Z").val()
    grids = cq.Workplane().add([bottom, top]).surfaceGrid((3, 3), **SMALL)
    assert [g.points[..., 2].mean() for g in grids] == pytest.approx([-0.5, 0.5])


def test_a_face_selected_twice_is_gridded_once():
    wp = cq.Workplane().box(2, 1, 1)
    top = wp.faces(">Z").val()
    assert len(cq.Workplane().add([top, top]).surfaceGrid((3, 3), **SMALL)) == 1
    assert len(wp.add(top).surfaceGrid((3, 3), **SMALL)) == 6


def test_shells_grid_their_faces():
    shell = cq.Workplane().box(2, 1, 1).shells().val()
    assert len(cq.Workplane().add(shell).surfaceGrid((3, 3), **SMALL)) == 6


def test_grids_lie_on_curved_faces_and_follow_their_orientation():
    sphere = cq.Workplane().sphere(2)
    (grid,) = sphere.surfaceGrid((17, 9), exact=True, background=(41, 41))
    assert np.linalg.norm(grid.points, axis=-1) == pytest.approx(2.0, abs=1e-9)
    # d/di x d/dj points out of the solid
    di = np.gradient(grid.points, axis=0)
    dj = np.gradient(grid.points, axis=1)
    n = np.cross(di, dj)[2:-2, 2:-2]
    assert (np.einsum("ijk,ijk->ij", n, grid.points[2:-2, 2:-2]) > 0).all()


def test_options_are_passed_to_generate():
    top = cq.Workplane().box(2, 1, 1).faces(">Z")
    clustered = top.surfaceGrid((9, 9), distribution=ng.Geometric(1.3), **SMALL)[0]
    uniform = top.surfaceGrid((9, 9), **SMALL)[0]
    assert not np.allclose(clustered.points, uniform.points)


def test_a_face_with_a_hole_is_gridded_in_blocks():
    plate = cq.Workplane().box(2, 2, 0.5).faces(">Z").workplane().hole(0.5)
    grids = plate.surfaceGrid((5, 5), **SMALL)
    top = FaceSurface(plate.faces(">Z").val())
    blocks = [g for g in grids if top.distance(g.points).max() < 1e-9 * top.size]
    assert len(blocks) > 4 and all(g.name.startswith(blocks[0].name.split(".")[0] + ".") for g in blocks)
    surface = FaceSurface(plate.faces("%CYLINDER").val())
    wall = [g for g in grids if surface.distance(g.points).max() < 1e-9 * surface.size]
    assert len(wall) == 1


def test_a_face_that_cannot_be_gridded_raises_unless_skipped():
    # a blind hole in a ball: its flat bottom neither makes one block nor decomposes
    ball = cq.Workplane().add(
        cq.Solid.makeSphere(1.0).cut(cq.Solid.makeCylinder(0.3, 2, cq.Vector(0.5, 0, 0), cq.Vector(1, 0, 0)))
    ).faces()
    with pytest.raises(FaceError, match=r"face\d: the background folds in \(u, v\).*; as blocks: cannot be decomposed"):
        ball.surfaceGrid((5, 5), **SMALL)
    grids = ball.surfaceGrid((5, 5), skip=True, **SMALL)
    # four faces: two in one block, the cap of two corners in four, the half of the
    # sphere with its pole and the hole's bite in three
    assert len(grids) == 9


def test_edges_are_not_faces():
    with pytest.raises(InputError, match="the stack holds a Edge"):
        cq.Workplane().box(1, 1, 1).edges().surfaceGrid((3, 3))


def test_nothing_selected():
    with pytest.raises(InputError, match="no faces selected"):
        cq.Workplane().surfaceGrid((3, 3))


def test_bad_option_is_an_option_error():
    with pytest.raises(OptionError, match="space='nope'"):
        cq.Workplane().box(1, 1, 1).faces(">Z").surfaceGrid((3, 3), space="nope")
