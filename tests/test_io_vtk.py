"""VTK XML .vts / .vtm: read back by VTK's XML readers and by pyvista."""

from __future__ import annotations

import numpy as np
import pytest

import nurbsgrid as ng
from nurbsgrid.grid import SurfaceGrid
from nurbsgrid.io import vtk as vtk_format
from io_helpers import DOUBLE, SINGLE, curved_grid, two_blocks, vtk_order

vtk = pytest.importorskip("vtk")
from vtk.util.numpy_support import vtk_to_numpy  # noqa: E402

ENCODINGS = ["raw", "base64", "ascii"]
PRECISIONS = [("double", DOUBLE, np.float64), ("single", SINGLE, np.float32)]


@pytest.fixture
def blocks():
    return two_blocks()


def structured(grid):
    dims = [0, 0, 0]
    grid.GetDimensions(dims)
    return dims, vtk_to_numpy(grid.GetPoints().GetData())


@pytest.mark.parametrize("precision, atol, dtype", PRECISIONS, ids=["double", "single"])
@pytest.mark.parametrize("encoding", ENCODINGS)
def test_vtk_reads_vts_points_and_extent(tmp_path, blocks, encoding, precision, atol, dtype):
    path = tmp_path / "wing.vts"
    ng.write(path, blocks[0], encoding=encoding, precision=precision)
    reader = vtk.vtkXMLStructuredGridReader()
    reader.SetFileName(str(path))
    reader.Update()
    assert reader.GetErrorCode() == 0
    dims, points = structured(reader.GetOutput())
    assert dims == [7, 5, 1]
    assert points.dtype == dtype
    np.testing.assert_allclose(points, vtk_order(blocks[0].points), rtol=0, atol=atol)


@pytest.mark.parametrize("precision, atol, dtype", PRECISIONS, ids=["double", "single"])
@pytest.mark.parametrize("encoding", ENCODINGS)
def test_vtk_reads_vtm_blocks_with_their_names(tmp_path, blocks, encoding, precision, atol, dtype):
    path = tmp_path / "case.vtm"
    ng.write(path, blocks, encoding=encoding, precision=precision)
    reader = vtk.vtkXMLMultiBlockDataReader()
    reader.SetFileName(str(path))
    reader.Update()
    output = reader.GetOutput()
    assert output.GetNumberOfBlocks() == 2
    for k, block in enumerate(blocks):
        assert output.GetMetaData(k).Get(vtk.vtkCompositeDataSet.NAME()) == block.name
        dims, points = structured(output.GetBlock(k))
        assert dims == [*block.shape, 1]
        np.testing.assert_allclose(points, vtk_order(block.points), rtol=0, atol=atol)


def test_pyvista_reads_vts_and_vtm(tmp_path, blocks):
    pv = pytest.importorskip("pyvista")
    ng.write(tmp_path / "wing.vts", blocks[0])
    grid = pv.read(tmp_path / "wing.vts")
    assert tuple(grid.dimensions) == (7, 5, 1)
    np.testing.assert_allclose(grid.points, vtk_order(blocks[0].points), rtol=0, atol=DOUBLE)
    ng.write(tmp_path / "case.vtm", blocks)
    multi = pv.read(tmp_path / "case.vtm")
    assert list(multi.keys()) == ["wing", "flap"]
    for block in blocks:
        np.testing.assert_allclose(multi[block.name].points, vtk_order(block.points),
                                   rtol=0, atol=DOUBLE)


def test_names_with_xml_characters_survive(tmp_path):
    name = 'wing <upper> & "lower"'
    ng.write(tmp_path / "case.vtm", [SurfaceGrid(curved_grid(3, 4), name=name)])
    reader = vtk.vtkXMLMultiBlockDataReader()
    reader.SetFileName(str(tmp_path / "case.vtm"))
    reader.Update()
    assert reader.GetOutput().GetMetaData(0).Get(vtk.vtkCompositeDataSet.NAME()) == name


def test_vts_with_several_blocks_is_refused(tmp_path, blocks):
    with pytest.raises(ng.FormatError, match="vtm"):
        ng.write(tmp_path / "both.vts", blocks)
    assert not list(tmp_path.iterdir())


def test_vtm_pieces_go_to_a_folder_named_after_the_file(tmp_path, blocks):
    ng.write(tmp_path / "case.vtm", blocks)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["case", "case.vtm"]
    assert sorted(p.name for p in (tmp_path / "case").iterdir()) == ["case_0.vts", "case_1.vts"]


def test_rewriting_a_vtm_replaces_its_old_pieces(tmp_path, blocks):
    path = tmp_path / "case.vtm"
    ng.write(path, blocks + [SurfaceGrid(curved_grid(3, 3), name="tip")])
    ng.write(path, blocks[:1])
    assert sorted(p.name for p in (tmp_path / "case").iterdir()) == ["case_0.vts"]
    reader = vtk.vtkXMLMultiBlockDataReader()
    reader.SetFileName(str(path))
    reader.Update()
    assert reader.GetOutput().GetNumberOfBlocks() == 1
    assert sorted(p.name for p in tmp_path.iterdir()) == ["case", "case.vtm"]


def test_vtm_never_replaces_a_folder_holding_other_files(tmp_path, blocks):
    folder = tmp_path / "case"
    folder.mkdir()
    (folder / "notes.txt").write_text("keep me")
    with pytest.raises(ng.FormatError, match="holds other files"):
        ng.write(tmp_path / "case.vtm", blocks)
    assert (folder / "notes.txt").read_text() == "keep me"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["case"]


def test_failed_vtm_write_keeps_the_previous_output(tmp_path, blocks, monkeypatch):
    path = tmp_path / "case.vtm"
    ng.write(path, blocks)
    before = path.read_bytes(), (tmp_path / "case" / "case_1.vts").read_bytes()
    calls = []

    def failing(points, encoding, precision):
        calls.append(1)
        if len(calls) == 2:
            raise OSError(28, "No space left on device")
        return original(points, encoding, precision)

    original = vtk_format._structured_grid
    monkeypatch.setattr(vtk_format, "_structured_grid", failing)
    with pytest.raises(ng.FormatError, match="No space left"):
        ng.write(path, [b.points * 2 for b in blocks])
    assert (path.read_bytes(), (tmp_path / "case" / "case_1.vts").read_bytes()) == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["case", "case.vtm"]
