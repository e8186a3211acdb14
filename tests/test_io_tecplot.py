"""Tecplot ASCII ordered zones: read back by VTK's vtkTecplotReader.

VTK's reader keeps 4-byte floats, so it checks the points to 1e-6; the digits in the
file are checked to 1e-12 by parsing the zones directly.
"""

from __future__ import annotations

import re

import numpy as np
import pytest

import nurbsgrid as ng
from nurbsgrid.grid import SurfaceGrid
from io_helpers import DOUBLE, SINGLE, curved_grid, two_blocks, vtk_order


@pytest.fixture
def blocks():
    return two_blocks()


def vtk_zones(path):
    vtk = pytest.importorskip("vtk")
    from vtk.util.numpy_support import vtk_to_numpy

    reader = vtk.vtkTecplotReader()
    reader.SetFileName(str(path))
    reader.Update()
    output = reader.GetOutput()
    zones = []
    for k in range(output.GetNumberOfBlocks()):
        grid = output.GetBlock(k)
        assert grid.IsA("vtkStructuredGrid")
        dims = [0, 0, 0]
        grid.GetDimensions(dims)
        name = output.GetMetaData(k).Get(vtk.vtkCompositeDataSet.NAME())
        zones.append((name, dims, vtk_to_numpy(grid.GetPoints().GetData())))
    return zones


def parse_zones(path):
    """[(title, I, J, (I*J, 3) points)] of an ordered-zone Tecplot ASCII file."""
    text = path.read_text()
    parts = re.split(r"^ZONE (.*)$", text, flags=re.M)
    zones = []
    for header, body in zip(parts[1::2], parts[2::2]):
        title = re.search(r'T="([^"]*)"', header).group(1)
        ni = int(re.search(r"\bI=(\d+)", header).group(1))
        nj = int(re.search(r"\bJ=(\d+)", header).group(1))
        values = np.array(body.split(), dtype=float)
        if "DATAPACKING=BLOCK" in header:
            points = values.reshape(3, -1).T
        else:
            points = values.reshape(-1, 3)
        zones.append((title, ni, nj, points))
    return zones


@pytest.mark.parametrize("datapacking", ["point", "block"])
def test_vtk_reads_each_block_as_an_ordered_zone(tmp_path, blocks, datapacking):
    path = tmp_path / "grid.dat"
    ng.write(path, blocks, datapacking=datapacking)
    zones = vtk_zones(path)
    assert [z[0] for z in zones] == ["wing", "flap"]
    for (_, dims, points), block in zip(zones, blocks):
        assert dims == [*block.shape, 1]
        np.testing.assert_allclose(points, vtk_order(block.points), rtol=0, atol=SINGLE)


@pytest.mark.parametrize("precision, atol", [("double", DOUBLE), ("single", SINGLE)])
@pytest.mark.parametrize("datapacking", ["point", "block"])
def test_file_holds_the_points_to_the_precision_asked(tmp_path, blocks, datapacking,
                                                      precision, atol):
    path = tmp_path / "grid.tec"
    ng.write(path, blocks, datapacking=datapacking, precision=precision)
    for (title, ni, nj, points), block in zip(parse_zones(path), blocks):
        assert (title, ni, nj) == (block.name, *block.shape)
        np.testing.assert_allclose(points, vtk_order(block.points), rtol=0, atol=atol)


def test_quotes_in_names_do_not_end_the_zone_title(tmp_path):
    path = tmp_path / "grid.dat"
    ng.write(path, [SurfaceGrid(curved_grid(3, 4), name='the "upper"\nside')])
    assert vtk_zones(path)[0][0] == "the 'upper' side"


def test_bad_datapacking_is_an_option_error(tmp_path, blocks):
    with pytest.raises(ng.OptionError, match="datapacking='feblock'"):
        ng.write(tmp_path / "grid.dat", blocks, datapacking="feblock")
