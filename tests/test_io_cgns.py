"""CGNS/HDF5: read back by VTK's vtkCGNSReader and checked by the CGNS library's own
cgnscheck; the node layout follows the SIDS-to-HDF5 mapping."""

from __future__ import annotations

import shutil
import subprocess

import numpy as np
import pytest

import nurbsgrid as ng
from nurbsgrid.grid import SurfaceGrid
from io_helpers import DOUBLE, SINGLE, curved_grid, two_blocks, vtk_order

h5py = pytest.importorskip("h5py")


@pytest.fixture
def blocks():
    return two_blocks()


def vtk_zones(path):
    """{zone name: (dims, points)} as vtkCGNSReader reads them."""
    vtk = pytest.importorskip("vtk")
    from vtk.util.numpy_support import vtk_to_numpy

    reader = vtk.vtkCGNSReader()
    reader.SetFileName(str(path))
    reader.UpdateInformation()
    reader.EnableAllBases()
    reader.Update()
    zones = {}
    it = reader.GetOutput().NewIterator()
    it.InitTraversal()
    while not it.IsDoneWithTraversal():
        grid = it.GetCurrentDataObject()
        name = it.GetCurrentMetaData().Get(vtk.vtkCompositeDataSet.NAME())
        assert grid.IsA("vtkStructuredGrid")
        dims = [0, 0, 0]
        grid.GetDimensions(dims)
        zones[name] = (dims, vtk_to_numpy(grid.GetPoints().GetData()))
        it.GoToNextItem()
    return zones


@pytest.mark.parametrize("precision, atol", [("double", DOUBLE), ("single", SINGLE)])
def test_vtk_reads_each_block_as_a_zone_of_ni_by_nj_by_1(tmp_path, blocks, precision, atol):
    path = tmp_path / "grid.cgns"
    ng.write(path, blocks, precision=precision)
    zones = vtk_zones(path)
    assert sorted(zones) == ["flap", "wing"]
    for block in blocks:
        dims, points = zones[block.name]
        assert dims == [*block.shape, 1]
        np.testing.assert_allclose(points, vtk_order(block.points), rtol=0, atol=atol)


def test_cgnscheck_finds_no_error_or_warning(tmp_path, blocks):
    if shutil.which("cgnscheck") is None:
        pytest.skip("cgnscheck (Debian package cgns-convert) is not installed")
    path = tmp_path / "grid.cgns"
    ng.write(path, blocks)
    run = subprocess.run(["cgnscheck", "-v", str(path)], capture_output=True, text=True)
    assert run.returncode == 0, run.stdout + run.stderr
    report = run.stdout + run.stderr
    assert "ERROR" not in report and "WARNING" not in report, report
    assert "Cell Dimension=2" in report and "Physical Dimension=3" in report
    assert "Vertex Size=[7,5]" in report and "Vertex Size=[4,9]" in report


def string_attribute(obj, key):
    attr = obj.attrs.get_id(key)
    return attr.get_type().get_size(), obj.attrs[key].decode("ascii").rstrip("\0")


def test_nodes_carry_the_attributes_the_cgns_library_reads(tmp_path, blocks):
    path = tmp_path / "grid.cgns"
    ng.write(path, blocks)
    with h5py.File(path, "r") as f:
        assert string_attribute(f, "name") == (33, "HDF5 MotherNode")
        assert string_attribute(f, "label") == (33, "Root Node of HDF5 File")
        assert string_attribute(f, "type") == (3, "MT")
        assert bytes(f[" format"][()].astype(np.uint8)).rstrip(b"\0") == b"IEEE_LITTLE_32"
        assert bytes(f[" hdf5version"][()].astype(np.uint8)).startswith(b"HDF5 Version ")
        nodes = []
        f.visititems(lambda name, obj: nodes.append((name, obj)))
        for name, obj in nodes:
            if isinstance(obj, h5py.Dataset):
                continue
            assert string_attribute(obj, "name") == (33, name.split("/")[-1])
            assert string_attribute(obj, "label")[0] == 33
            assert string_attribute(obj, "type")[0] == 3
            np.testing.assert_array_equal(obj.attrs["flags"], [1])
        assert f["CGNSLibraryVersion/ data"].dtype == np.float32
        np.testing.assert_array_equal(f["Base/ data"][()], [2, 3])
        assert string_attribute(f["Base"], "label")[1] == "CGNSBase_t"
        wing = f["Base/wing"]
        assert string_attribute(wing, "label")[1] == "Zone_t"
        # Fortran (IndexDimension, 3) stored reversed: vertex, cell, boundary sizes.
        np.testing.assert_array_equal(wing[" data"][()], [[7, 5], [6, 4], [0, 0]])
        assert bytes(wing["ZoneType/ data"][()].astype(np.uint8)) == b"Structured"
        x = wing["GridCoordinates/CoordinateX"]
        assert string_attribute(x, "type")[1] == "R8"
        np.testing.assert_array_equal(x[" data"][()], blocks[0].points[:, :, 0].T)


def test_zones_are_in_block_order(tmp_path):
    path = tmp_path / "grid.cgns"
    names = ["zeta", "alpha", "mid"]
    ng.write(path, [SurfaceGrid(curved_grid(3, 4, k), name=n) for k, n in enumerate(names)])
    with h5py.File(path, "r") as f:
        base = f["Base"]
        zones = [k for k in base if not k.startswith(" ") and base[k].attrs["label"] == b"Zone_t"]
    assert zones == names


def test_zone_names_are_made_valid_and_unique(tmp_path):
    path = tmp_path / "grid.cgns"
    long = "a_very_long_block_name_for_a_wing_face_" * 2
    grids = [SurfaceGrid(curved_grid(3, 4), name=n) for n in ("up/per", long, long, "ünï")]
    ng.write(path, grids)
    zones = vtk_zones(path)
    assert len(zones) == 4
    assert "up_per" in zones
    assert all(len(name) <= 32 and name.isascii() for name in zones)


def test_bad_base_name_is_refused(tmp_path, blocks):
    with pytest.raises(ng.FormatError, match="base"):
        ng.write(tmp_path / "grid.cgns", blocks, base="a/b")
    assert not list(tmp_path.iterdir())


def test_bad_precision_is_an_option_error(tmp_path, blocks):
    with pytest.raises(ng.OptionError, match="precision='quad'"):
        ng.write(tmp_path / "grid.cgns", blocks, precision="quad")
