"""ng.write: the extension registry, options, input checks and atomic writes."""

from __future__ import annotations

import os
import stat
import subprocess
import sys

import numpy as np
import pytest

import nurbsgrid as ng
from nurbsgrid.grid import SurfaceGrid
from nurbsgrid.io import _base, formats, plot3d
from io_helpers import DOUBLE, curved_grid, two_blocks

EXTENSIONS = {
    ".x": "plot3d", ".xyz": "plot3d", ".p3d": "plot3d", ".g": "plot3d",
    ".cgns": "cgns", ".vts": "vts", ".vtm": "vtm", ".dat": "tecplot", ".tec": "tecplot",
    ".stl": "stl", ".obj": "obj", ".ply": "ply", ".glb": "glb", ".off": "off",
    ".vtu": "vtu", ".msh": "gmsh", ".su2": "su2",
}


@pytest.fixture
def blocks():
    return two_blocks()


def test_every_extension_of_the_design_is_registered():
    registered = {ext: fmt.name for ext, fmt in _base.FORMATS.items()}
    assert registered == EXTENSIONS
    assert set(formats()) == set(EXTENSIONS.values())


@pytest.mark.parametrize("ext", sorted(EXTENSIONS))
def test_every_format_writes_a_nonempty_file_and_no_leftovers(tmp_path, blocks, ext):
    grids = blocks[:1] if ext == ".vts" else blocks
    path = tmp_path / f"grid{ext}"
    ng.write(path, grids)
    assert path.stat().st_size > 0
    leftovers = [p.name for p in tmp_path.iterdir() if p.name.startswith(".")]
    assert leftovers == []


@pytest.mark.parametrize("ext", [".X", ".Cgns", ".STL"])
def test_extensions_are_case_insensitive(tmp_path, blocks, ext):
    ng.write(tmp_path / f"grid{ext}", blocks)


def test_format_argument_overrides_the_extension(tmp_path, blocks):
    path = tmp_path / "grid.bin"
    ng.write(path, blocks, format="plot3d", encoding="binary")
    assert plot3d.probe(path).encoding == "binary"
    ng.write(tmp_path / "grid.out", blocks, format=".x")
    ng.write(tmp_path / "grid.out2", blocks, format="xyz")


def test_unknown_extension_lists_the_known_ones(tmp_path, blocks):
    with pytest.raises(ng.FormatError) as info:
        ng.write(tmp_path / "grid.iges", blocks)
    message = str(info.value)
    assert "'.iges'" in message
    for ext in EXTENSIONS:
        assert ext in message
    assert not list(tmp_path.iterdir())


def test_missing_extension_is_a_format_error(tmp_path, blocks):
    with pytest.raises(ng.FormatError, match="no extension"):
        ng.write(tmp_path / "grid", blocks)


def test_unknown_format_name_lists_the_known_ones(tmp_path, blocks):
    with pytest.raises(ng.FormatError, match="unknown format 'fluent'.*plot3d"):
        ng.write(tmp_path / "grid.x", blocks, format="fluent")


def test_unknown_option_names_itself_and_the_allowed_ones(tmp_path, blocks):
    with pytest.raises(ng.OptionError) as info:
        ng.write(tmp_path / "grid.x", blocks, endian="big")
    message = str(info.value)
    assert "'endian'" in message
    for name in ("encoding", "precision", "byteorder", "iblank"):
        assert name in message
    assert not list(tmp_path.iterdir())


def test_format_without_options_says_so(tmp_path, blocks):
    with pytest.raises(ng.OptionError, match="su2 takes no option 'precision'; its options: none"):
        ng.write(tmp_path / "grid.su2", blocks, precision="single")


# --------------------------------------------------------------------------- input


def test_empty_list_is_an_input_error(tmp_path):
    with pytest.raises(ng.InputError, match="empty"):
        ng.write(tmp_path / "grid.x", [])
    assert not list(tmp_path.iterdir())


@pytest.mark.parametrize(
    "bad, words",
    [(np.zeros((4, 5)), "shape"), (np.zeros((4, 5, 2)), "shape"),
     (np.zeros((1, 5, 3)), "at least 2"), ([[1, 2], [3]], "not an array")],
    ids=["2d", "two-components", "one-line", "ragged"],
)
def test_malformed_block_is_an_input_error_naming_it(tmp_path, bad, words):
    with pytest.raises(ng.InputError, match=f"block 2 \\('block2'\\).*{words}"):
        ng.write(tmp_path / "grid.x", [curved_grid(3, 3), bad])
    assert not list(tmp_path.iterdir())


def test_nan_is_an_input_error_naming_the_block_and_point(tmp_path, blocks):
    points = curved_grid(4, 9)
    points[2, 6, 1] = np.nan
    grids = [blocks[0].points, blocks[0].points, points]
    with pytest.raises(ng.InputError, match=r"block 3 \('block3'\).*\(i, j\) = \(2, 6\)"):
        ng.write(tmp_path / "grid.cgns", grids)
    assert not list(tmp_path.iterdir())


def test_inf_is_an_input_error_too(tmp_path):
    points = curved_grid(4, 9)
    points[0, 1, 2] = np.inf
    with pytest.raises(ng.InputError, match=r"block 2 \('block2'\).*\(i, j\) = \(0, 1\)"):
        ng.write(tmp_path / "grid.stl", [curved_grid(3, 3), points])


def test_grids_of_another_type_are_an_input_error(tmp_path):
    with pytest.raises(ng.InputError, match="SurfaceGrid"):
        ng.write(tmp_path / "grid.x", {"wing": curved_grid(3, 3)})


def test_one_array_or_one_grid_writes_one_block(tmp_path):
    ng.write(tmp_path / "a.x", curved_grid(7, 5))
    ng.write(tmp_path / "b.x", SurfaceGrid(curved_grid(7, 5)))
    for name in ("a.x", "b.x"):
        (read,) = ng.read_plot3d(tmp_path / name)
        np.testing.assert_allclose(read, curved_grid(7, 5), rtol=0, atol=DOUBLE)


def test_arrays_are_named_by_position_and_names_made_unique():
    blocks = _base.as_blocks([curved_grid(3, 3), SurfaceGrid(curved_grid(3, 3), name="block1"),
                              SurfaceGrid(curved_grid(3, 3), name="block1")])
    assert [b.name for b in blocks] == ["block1", "block1_2", "block1_3"]


def test_blocks_are_float64_and_c_contiguous():
    (block,) = _base.as_blocks([np.asfortranarray(curved_grid(4, 3).astype(np.float32))])
    assert block.points.dtype == np.float64 and block.points.flags.c_contiguous


# --------------------------------------------------------------------------- atomic


@pytest.fixture
def failing_writer(monkeypatch):
    """Make the PLOT3D writer write part of its file, then fail."""

    def writer(path, blocks, **options):
        with open(path, "wb") as f:
            f.write(b"partial")
        raise OSError(28, "No space left on device")

    fmt = _base.FORMATS[".x"]
    monkeypatch.setitem(_base.FORMATS, ".x", _base.Format(fmt.name, fmt.extensions, writer, ()))


def test_failed_write_leaves_no_file(tmp_path, blocks, failing_writer):
    with pytest.raises(ng.FormatError, match="No space left on device"):
        ng.write(tmp_path / "grid.x", blocks)
    assert not list(tmp_path.iterdir())


def test_failed_write_keeps_the_existing_file(tmp_path, blocks, failing_writer):
    path = tmp_path / "grid.x"
    path.write_bytes(b"the previous grid")
    with pytest.raises(ng.FormatError):
        ng.write(path, blocks)
    assert path.read_bytes() == b"the previous grid"
    assert [p.name for p in tmp_path.iterdir()] == ["grid.x"]


def test_bad_option_value_keeps_the_existing_file(tmp_path, blocks):
    path = tmp_path / "grid.x"
    ng.write(path, blocks)
    before = path.read_bytes()
    with pytest.raises(ng.OptionError):
        ng.write(path, blocks, precision="half")
    assert path.read_bytes() == before
    assert [p.name for p in tmp_path.iterdir()] == ["grid.x"]


def test_interrupted_write_leaves_no_temporary_file(tmp_path, blocks, monkeypatch):
    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    fmt = _base.FORMATS[".cgns"]
    monkeypatch.setitem(_base.FORMATS, ".cgns",
                        _base.Format(fmt.name, fmt.extensions, interrupted, ()))
    with pytest.raises(KeyboardInterrupt):
        ng.write(tmp_path / "grid.cgns", blocks)
    assert not list(tmp_path.iterdir())


def test_overwrite_replaces_the_file(tmp_path, blocks):
    path = tmp_path / "grid.x"
    ng.write(path, blocks)
    ng.write(path, curved_grid(3, 3))
    assert len(ng.read_plot3d(path)) == 1


def test_new_file_gets_the_usual_permissions(tmp_path, blocks):
    umask = os.umask(0o022)
    try:
        ng.write(tmp_path / "grid.x", blocks)
    finally:
        os.umask(umask)
    assert stat.S_IMODE((tmp_path / "grid.x").stat().st_mode) == 0o644


def test_overwritten_file_keeps_its_permissions(tmp_path, blocks):
    path = tmp_path / "grid.x"
    path.write_bytes(b"old")
    path.chmod(0o600)
    ng.write(path, blocks)
    assert stat.S_IMODE(path.stat().st_mode) == 0o600


def test_missing_directory_is_a_format_error(tmp_path, blocks):
    with pytest.raises(ng.FormatError, match="cannot write.*No such file or directory"):
        ng.write(tmp_path / "missing" / "grid.x", blocks)


@pytest.mark.parametrize("ext, module", [(".stl", "trimesh"), (".msh", "meshio"),
                                         (".cgns", "h5py")])
def test_missing_optional_library_is_a_format_error_naming_it(tmp_path, blocks, monkeypatch,
                                                             ext, module):
    monkeypatch.setitem(sys.modules, module, None)  # makes "import module" fail
    with pytest.raises(ng.FormatError, match=f"needs the {module} package"):
        ng.write(tmp_path / f"grid{ext}", blocks)
    assert not list(tmp_path.iterdir())


def test_import_nurbsgrid_does_not_import_the_format_libraries():
    code = (
        "import sys, nurbsgrid; "
        "print(sorted(m for m in ('h5py', 'trimesh', 'meshio', 'vtk') if m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout
    assert out.strip() == "[]"
