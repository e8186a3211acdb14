"""VTK XML .vts / .vtm: read back by VTK's XML readers and by pyvista."""

from __future__ import annotations

import re
import shutil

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


def piece_folders(directory, stem="case"):
    return sorted(p.name for p in directory.iterdir() if p.is_dir() and p.name.startswith(stem))


def referenced(path):
    """The piece files a .vtm names, read by VTK's own reader's rules (relative paths)."""
    import re

    return re.findall(r'file="([^"]*)"', path.read_text())


def test_vtm_pieces_go_to_a_folder_named_after_the_file(tmp_path, blocks):
    ng.write(tmp_path / "case.vtm", blocks)
    (folder,) = piece_folders(tmp_path)
    assert re.fullmatch(r"case_[0-9a-f]{8}", folder)
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([folder, "case.vtm"])
    assert sorted(p.name for p in (tmp_path / folder).iterdir()) == ["case_0.vts", "case_1.vts"]
    assert referenced(tmp_path / "case.vtm") == [f"{folder}/case_0.vts", f"{folder}/case_1.vts"]


def test_rewriting_a_vtm_replaces_its_old_pieces(tmp_path, blocks):
    path = tmp_path / "case.vtm"
    ng.write(path, blocks + [SurfaceGrid(curved_grid(3, 3), name="tip")])
    (first,) = piece_folders(tmp_path)
    ng.write(path, blocks[:1])
    (folder,) = piece_folders(tmp_path)
    assert folder != first
    assert sorted(p.name for p in (tmp_path / folder).iterdir()) == ["case_0.vts"]
    reader = vtk.vtkXMLMultiBlockDataReader()
    reader.SetFileName(str(path))
    reader.Update()
    assert reader.GetOutput().GetNumberOfBlocks() == 1
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([folder, "case.vtm"])


def test_vtm_never_touches_a_folder_holding_other_files(tmp_path, blocks):
    # A folder named like the pieces' folder of another writer (or of an earlier
    # nurbsgrid, "case/") that holds other files is left as it is.
    for name in ("case", "case_0123abcd"):
        (tmp_path / name).mkdir()
        (tmp_path / name / "notes.txt").write_text("keep me")
    path = tmp_path / "case.vtm"
    ng.write(path, blocks)
    ng.write(path, blocks)
    for name in ("case", "case_0123abcd"):
        assert (tmp_path / name / "notes.txt").read_text() == "keep me"
    assert len(piece_folders(tmp_path)) == 3


def test_vtm_of_the_earlier_layout_is_replaced_with_its_folder(tmp_path, blocks):
    # Earlier versions wrote case/case_0.vts ...: that folder goes once a new
    # case.vtm no longer names it.
    ng.write(tmp_path / "case.vtm", blocks)
    (folder,) = piece_folders(tmp_path)
    (tmp_path / folder).rename(tmp_path / "case")
    text = (tmp_path / "case.vtm").read_text().replace(f'"{folder}/', '"case/')
    (tmp_path / "case.vtm").write_text(text)
    ng.write(tmp_path / "case.vtm", blocks[:1])
    (folder,) = piece_folders(tmp_path)
    assert folder != "case"
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([folder, "case.vtm"])


def test_failed_vtm_write_keeps_the_previous_output(tmp_path, blocks, monkeypatch):
    path = tmp_path / "case.vtm"
    ng.write(path, blocks)
    (folder,) = piece_folders(tmp_path)
    before = path.read_bytes(), (tmp_path / folder / "case_1.vts").read_bytes()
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
    assert (path.read_bytes(), (tmp_path / folder / "case_1.vts").read_bytes()) == before
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([folder, "case.vtm"])


def test_vtm_failing_at_its_last_rename_keeps_the_previous_output(tmp_path, blocks, monkeypatch):
    path = tmp_path / "case.vtm"
    ng.write(path, blocks)
    (folder,) = piece_folders(tmp_path)
    before = {p: p.read_bytes() for p in [path, *(tmp_path / folder).iterdir()]}
    real_replace = vtk_format.os.replace

    def failing(src, dst):
        raise OSError(5, "Input/output error")

    monkeypatch.setattr(vtk_format.os, "replace", failing)
    with pytest.raises(ng.FormatError, match="Input/output error"):
        ng.write(path, [b.points * 2 for b in blocks])
    monkeypatch.setattr(vtk_format.os, "replace", real_replace)
    assert {p: p.read_bytes() for p in before} == before
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([folder, "case.vtm"])


def test_orphan_folders_of_killed_vtm_writes_go_with_the_next_write(tmp_path, blocks):
    # What a write killed between its two renames leaves: a complete piece folder
    # that no .vtm names.
    path = tmp_path / "case.vtm"
    ng.write(path, blocks)
    (folder,) = piece_folders(tmp_path)
    shutil.copytree(tmp_path / folder, tmp_path / "case_00ff00ff")
    ng.write(path, blocks)
    (new,) = piece_folders(tmp_path)
    assert referenced(path) == [f"{new}/case_0.vts", f"{new}/case_1.vts"]
