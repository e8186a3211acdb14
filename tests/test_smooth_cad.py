"""Elliptic smoothing through every mode: mesh_cad, conformal shells, the plugin, the command."""

from __future__ import annotations

import cadquery as cq
import numpy as np
import pytest
import trimesh

import nurbsgrid as ng
import nurbsgrid.plugin  # noqa: F401  (registers Workplane.surfaceGrid)
from nurbsgrid.conformal import edge_mismatch
from nurbsgrid.io._base import as_blocks
from nurbsgrid.io.mesh import merged_triangles
from occ_helpers import REPO


def _orthogonality(points: np.ndarray) -> float:
    """Largest deviation from 90 degrees between the j-lines and the side m = 0."""
    along = np.diff(points[:, 0], axis=0)
    out = points[1:-1, 1] - points[1:-1, 0]
    t = 0.5 * (along[1:] + along[:-1])
    c = np.einsum("ij,ij->i", t, out) / (np.linalg.norm(t, axis=1) * np.linalg.norm(out, axis=1))
    return float(np.degrees(np.abs(np.arcsin(np.clip(c, -1, 1)))).max())


def test_mesh_cad_smooths_each_face_and_keeps_it_on_the_surface():
    path = REPO / "models" / "distorted_patch.step"
    tfi = ng.mesh_cad(path, (31, 31), exact=True)
    smooth = ng.mesh_cad(path, (31, 31), exact=True,
                         smoothing=ng.Smoothing(orthogonal=("jmin",)))  # fmt: skip
    (a,), (b,) = tfi.grids, smooth.grids
    assert b.smoothing is not None and b.smoothing.converged
    assert np.array_equal(a.points[:, 0], b.points[:, 0]) and np.array_equal(a.points[0], b.points[0])
    size = float(np.ptp(a.points.reshape(-1, 3), axis=0).max())
    d = b.surface.distance(b.points.reshape(-1, 3))
    assert d.max() <= 1e-9 * size
    assert _orthogonality(b.points) < min(2.0, _orthogonality(a.points))  # TFI: 1.87 degrees here


def test_a_smoothed_conformal_shell_stays_conformal_and_watertight():
    solid = cq.Workplane().box(2.0, 1.0, 0.5).edges().fillet(0.1).val()
    shell = ng.grid_shell(solid, spacing=0.1, smoothing=True)
    assert all(g.smoothing is not None for g in shell.grids)
    assert edge_mismatch(shell) == 0.0
    points, tris = merged_triangles(as_blocks(shell.grids))
    assert trimesh.Trimesh(points, tris, process=False).is_watertight


def test_the_plugin_and_the_command_smooth_too(tmp_path):
    grids = cq.Workplane().box(2, 1, 1).faces(">Z").surfaceGrid(shape=(11, 9), smoothing=True)
    assert grids[0].smoothing is not None
    from nurbsgrid.cli import main

    out = tmp_path / "w.x"
    assert main(["mesh", str(REPO / "models" / "wing.step"), "-o", str(out), "--shape", "21x21",
                 "--smooth", "--orthogonal", "jmin"]) == 0  # fmt: skip
    (block,) = ng.read_plot3d(out)
    plain = ng.mesh_cad(REPO / "models" / "wing.step", (21, 21)).grids[0].points
    assert block.shape == (21, 21, 3) and not np.array_equal(block, plain)
    assert np.array_equal(block[:, 0], plain[:, 0])  # boundary points stay


def test_a_smoothing_stopped_short_is_a_note_naming_the_face_not_a_warning(tmp_path):
    """In mesh_cad (shape mode and conformal shells, decomposed faces too) a face whose
    smoothing stops short of its tolerance is said in ``notes``, by its name; no
    Python warning escapes (a command would print it with a source line, naming no
    face). generate and make_grid still warn, naming the background."""
    import warnings

    from nurbsgrid.pipeline import make_grid

    short = ng.Smoothing(max_iterations=2)
    path = REPO / "models" / "distorted_patch.step"
    plate = tmp_path / "plate.step"
    cq.Workplane().box(2.0, 2.0, 0.2).faces(">Z").workplane().hole(0.6).val().exportStep(str(plate))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        shaped = ng.mesh_cad(path, (21, 21), smoothing=short)
        holed = ng.mesh_cad(plate, (11, 11), smoothing=short)
        shell = ng.mesh_cad(plate, spacing=0.25, smoothing=short)
    (grid,) = shaped.grids
    assert not grid.smoothing.converged
    assert shaped.notes == [(0, f"{grid.name}: {grid.smoothing.shortfall(short.tolerance)}")]
    assert "stopped before its tolerance 1e-06: max_iterations after 2 iterations" in shaped.notes[0][1]
    # the plate's top and bottom faces have the hole: blocks, each named in its face's note
    for result in (holed, shell):
        noted = dict(result.notes)
        decomposed = {n for n in result.indices if len(result.blocks_of(n)) > 1}
        assert decomposed and decomposed <= set(noted)
        for n in decomposed:
            blocks = result.blocks_of(n)
            assert any(not g.smoothing.converged for g in blocks)  # the larger blocks, after 2 sweeps
            for g in blocks:  # a block is named where it stopped short, only there
                assert (f"{g.name}: elliptic smoothing" in noted[n]) == (not g.smoothing.converged)
    with pytest.warns(ng.SmoothingWarning, match=r"^face0: elliptic smoothing of a 21x21 grid stopped"):
        cq.importers.importStep(str(path)).surfaceGrid(shape=(21, 21), smoothing=short)
    bg = ng.sample_face(ng.read_cad(path)[0], shape=(41, 41), name="patch")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        ng.generate(bg, (21, 21), smoothing=short)
        make_grid(bg, (21, 21), ng.GridOptions(smoothing=short))
    assert [str(w.message).split(":")[0] for w in caught] == ["patch", "patch"]
    assert all(w.category is ng.SmoothingWarning and w.filename == __file__ for w in caught)
