"""PLOT3D: every variant read back by VTK (explicit settings), NASA's plot3d package and
Gmsh; read_plot3d on our files, on files others wrote, and on malformed files."""

from __future__ import annotations

import itertools
import os
import shutil
import subprocess
import sys
import tracemalloc

import numpy as np
import pytest

import nurbsgrid as ng
from nurbsgrid.io import plot3d
from io_helpers import DOUBLE, SINGLE, curved_grid, two_blocks, vtk_order

VARIANTS = [
    (encoding, precision, byteorder)
    for encoding, precision, byteorder in itertools.product(
        ("fortran", "binary", "ascii"), ("double", "single"), ("little", "big")
    )
    if not (encoding == "ascii" and byteorder == "big")
]
VARIANT_IDS = ["-".join(v) for v in VARIANTS]


def tolerance(precision: str) -> float:
    return DOUBLE if precision == "double" else SINGLE


def iblank_arrays() -> list[np.ndarray]:
    """Field (1), hole (0) and fringe (-1) points, different in each block."""
    return [np.arange(35).reshape(7, 5) % 3 - 1, (np.arange(36).reshape(4, 9) % 2)]


@pytest.fixture
def blocks():
    return two_blocks()


# --------------------------------------------------------------------------- VTK


def vtk_read(path, encoding, precision, byteorder, iblank):
    vtk = pytest.importorskip("vtk")
    from vtk.util.numpy_support import vtk_to_numpy

    reader = vtk.vtkMultiBlockPLOT3DReader()
    reader.SetXYZFileName(str(path))
    reader.AutoDetectFormatOff()
    reader.SetBinaryFile(encoding != "ascii")
    reader.SetMultiGrid(True)
    reader.SetHasByteCount(encoding == "fortran")
    reader.SetIBlanking(iblank)
    reader.SetTwoDimensionalGeometry(False)
    if byteorder == "big":
        reader.SetByteOrderToBigEndian()
    else:
        reader.SetByteOrderToLittleEndian()
    reader.SetDoublePrecision(precision == "double")
    # Not forced: VTK checks the file size against the header.
    reader.SetForceRead(False)
    reader.Update()
    output = reader.GetOutput()
    out = []
    for k in range(output.GetNumberOfBlocks()):
        block = output.GetBlock(k)
        dims = [0, 0, 0]
        block.GetDimensions(dims)
        points = vtk_to_numpy(block.GetPoints().GetData())
        array = block.GetPointData().GetArray("IBlank")
        out.append((dims, points, None if array is None else vtk_to_numpy(array)))
    return out


@pytest.mark.parametrize("iblank", [False, True], ids=["no-iblank", "iblank"])
@pytest.mark.parametrize("encoding, precision, byteorder", VARIANTS, ids=VARIANT_IDS)
def test_vtk_reads_every_variant_with_explicit_settings(
    tmp_path, blocks, encoding, precision, byteorder, iblank
):
    path = tmp_path / "grid.x"
    ng.write(path, blocks, encoding=encoding, precision=precision, byteorder=byteorder,
             iblank=iblank_arrays() if iblank else None)
    read = vtk_read(path, encoding, precision, byteorder, iblank)
    assert len(read) == 2
    for (dims, points, ib), block, expect in zip(read, blocks, iblank_arrays()):
        ni, nj = block.shape
        assert dims == [ni, nj, 1]
        np.testing.assert_allclose(points, vtk_order(block.points), rtol=0,
                                   atol=tolerance(precision))
        if iblank:
            np.testing.assert_array_equal(ib, expect.T.ravel())
        else:
            assert ib is None


def test_vtk_reads_all_ones_iblank_from_iblank_true(tmp_path, blocks):
    path = tmp_path / "grid.x"
    ng.write(path, blocks, iblank=True)
    for dims, _, ib in vtk_read(path, "fortran", "double", "little", True):
        np.testing.assert_array_equal(ib, np.ones(dims[0] * dims[1]))


# --------------------------------------------------------------------------- NASA plot3d


@pytest.mark.parametrize("encoding, precision, byteorder", VARIANTS, ids=VARIANT_IDS)
def test_nasa_plot3d_reads_every_variant(tmp_path, blocks, encoding, precision, byteorder):
    nasa = pytest.importorskip("plot3d")
    path = tmp_path / "grid.xyz"
    ng.write(path, blocks, encoding=encoding, precision=precision, byteorder=byteorder)
    read = nasa.read_plot3D(
        str(path),
        binary=encoding != "ascii",
        big_endian=byteorder == "big",
        read_double=precision == "double",
        fortran=encoding == "fortran",
    )
    assert len(read) == 2
    for got, block in zip(read, blocks):
        ni, nj = block.shape
        assert (got.IMAX, got.JMAX, got.KMAX) == (ni, nj, 1)
        xyz = np.stack([got.X[:, :, 0], got.Y[:, :, 0], got.Z[:, :, 0]], axis=-1)
        np.testing.assert_allclose(xyz, block.points, rtol=0, atol=tolerance(precision))


def test_nasa_plot3d_autodetects_our_default_file(tmp_path, blocks):
    nasa = pytest.importorskip("plot3d")
    path = tmp_path / "grid.xyz"
    ng.write(path, blocks)
    read = nasa.read_plot3D(str(path))
    for got, block in zip(read, blocks):
        np.testing.assert_allclose(got.X[:, :, 0], block.points[:, :, 0], rtol=0, atol=DOUBLE)


# --------------------------------------------------------------------------- Gmsh


def test_gmsh_reads_ascii_plot3d(tmp_path, blocks):
    gmsh = pytest.importorskip("gmsh")
    path = tmp_path / "grid.p3d"
    ng.write(path, blocks, encoding="ascii")
    gmsh.initialize(["", "-v", "0"])
    try:
        gmsh.open(str(path))
        surfaces = gmsh.model.getEntities(2)
        assert len(surfaces) == 2
        for (dim, tag), block in zip(surfaces, blocks):
            _, coords, _ = gmsh.model.mesh.getNodes(dim, tag, includeBoundary=True)
            np.testing.assert_allclose(coords.reshape(-1, 3), vtk_order(block.points),
                                       rtol=0, atol=DOUBLE)
            types, elements, _ = gmsh.model.mesh.getElements(dim, tag)
            ni, nj = block.shape
            assert sum(len(e) for e in elements) == (ni - 1) * (nj - 1)
    finally:
        gmsh.finalize()


# --------------------------------------------------------------------------- our reader


@pytest.mark.parametrize("iblank", [False, True], ids=["no-iblank", "iblank"])
@pytest.mark.parametrize("encoding, precision, byteorder", VARIANTS, ids=VARIANT_IDS)
def test_read_plot3d_detects_and_round_trips_every_variant(
    tmp_path, blocks, encoding, precision, byteorder, iblank
):
    path = tmp_path / "grid.g"
    ng.write(path, blocks, encoding=encoding, precision=precision, byteorder=byteorder,
             iblank=iblank_arrays() if iblank else None)
    layout = plot3d.probe(path)
    assert layout.encoding == encoding
    assert layout.iblank is iblank
    assert layout.multigrid and layout.ndim == 3
    assert layout.dims == [(7, 5, 1), (4, 9, 1)]
    if encoding != "ascii":
        assert (layout.precision, layout.byteorder) == (precision, byteorder)
    read, iblanks = ng.read_plot3d(path, return_iblank=True)
    for got, block in zip(read, blocks):
        assert got.shape == block.points.shape and got.dtype == np.float64
        np.testing.assert_allclose(got, block.points, rtol=0, atol=tolerance(precision))
    if iblank:
        for got, expect in zip(iblanks, iblank_arrays()):
            np.testing.assert_array_equal(got, expect)
    else:
        assert iblanks is None


def test_read_plot3d_returns_arrays_without_return_iblank(tmp_path, blocks):
    path = tmp_path / "grid.x"
    ng.write(path, blocks, iblank=True)
    read = ng.read_plot3d(path)
    assert isinstance(read, list) and all(isinstance(b, np.ndarray) for b in read)


def test_single_block_iblank_may_be_one_array(tmp_path):
    path = tmp_path / "grid.x"
    mask = np.ones((7, 5), dtype=int)
    mask[2:4, 1:3] = 0
    ng.write(path, curved_grid(7, 5), iblank=mask)
    _, iblanks = ng.read_plot3d(path, return_iblank=True)
    np.testing.assert_array_equal(iblanks[0], mask)


@pytest.mark.parametrize(
    "binary, fortran, big_endian, double",
    [
        (True, True, False, True),
        (True, True, True, False),
        (True, False, False, True),
        (True, False, True, True),
        (True, False, False, False),
        (False, False, False, True),
    ],
    ids=["fortran-double", "fortran-single-big", "binary-double", "binary-double-big",
         "binary-single", "ascii"],
)
def test_read_plot3d_reads_files_written_by_nasa_plot3d(
    tmp_path, blocks, binary, fortran, big_endian, double
):
    nasa = pytest.importorskip("plot3d")
    path = tmp_path / "nasa.xyz"
    nasa_blocks = [nasa.Block(*(b.points[:, :, a][:, :, None] for a in range(3))) for b in blocks]
    nasa.write_plot3D(str(path), nasa_blocks, binary=binary, big_endian=big_endian,
                      double_precision=double, fortran=fortran)
    read = ng.read_plot3d(path)
    # NASA's ASCII writer keeps 15 decimals; its binary writer keeps every bit.
    atol = DOUBLE if double and binary else (1e-14 if double else SINGLE)
    for got, block in zip(read, blocks):
        np.testing.assert_allclose(got, block.points, rtol=0, atol=max(atol, 1e-14))


@pytest.mark.parametrize(
    "options, encoding, precision",
    [("", "binary", "single"), ("-u", "fortran", "single"), ("-d", "binary", "double"),
     ("-u -d", "fortran", "double"), ("-f", "ascii", "double")],
    ids=["binary-single", "fortran-single", "binary-double", "fortran-double", "ascii"],
)
def test_read_plot3d_reads_files_written_by_the_cgns_tools(
    tmp_path, blocks, options, encoding, precision
):
    # plot3d_to_cgns reads our file (a third reader), cgns_to_plot3d writes one back.
    if not (shutil.which("plot3d_to_cgns") and shutil.which("cgns_to_plot3d")):
        pytest.skip("the CGNS tools (Debian package cgns-convert) are not installed")
    ours, cgns, theirs = tmp_path / "ours.x", tmp_path / "grid.cgns", tmp_path / "theirs.x"
    ng.write(ours, blocks)
    subprocess.run(["plot3d_to_cgns", "-u", "-d", str(ours), str(cgns)], check=True,
                   capture_output=True)
    subprocess.run(["cgns_to_plot3d", *options.split(), str(cgns), str(theirs)], check=True,
                   capture_output=True)
    layout = plot3d.probe(theirs)
    assert (layout.encoding, layout.precision) == (encoding, precision)
    # cgns_to_plot3d writes ASCII with 7 significant digits.
    atol = {"double": DOUBLE, "single": SINGLE}[precision] if encoding != "ascii" else 1e-5
    for got, block in zip(ng.read_plot3d(theirs), blocks):
        np.testing.assert_allclose(got, block.points, rtol=0, atol=atol)


def write_stream(path, ints, reals, order="<", real="f8", fortran=False):
    """Write a PLOT3D file by hand: int header records, then real records."""
    with open(path, "wb") as f:
        for values, dtype in [*((i, "i4") for i in ints), *((r, real) for r in reals)]:
            data = np.asarray(values, dtype=f"{order}{dtype}").tobytes()
            marker = np.array([len(data)], dtype=f"{order}i4").tobytes()
            f.write((marker + data + marker) if fortran else data)


@pytest.mark.parametrize("fortran", [False, True], ids=["binary", "fortran"])
def test_read_plot3d_reads_single_grid_files(tmp_path, fortran):
    points = curved_grid(7, 5)
    xyz = np.moveaxis(points, -1, 0).transpose(0, 2, 1).ravel()
    path = tmp_path / "single.x"
    write_stream(path, [[7, 5, 1]], [xyz], fortran=fortran)
    layout = plot3d.probe(path)
    assert not layout.multigrid and layout.dims == [(7, 5, 1)]
    np.testing.assert_allclose(ng.read_plot3d(path)[0], points, rtol=0, atol=DOUBLE)


@pytest.mark.parametrize("fortran", [False, True], ids=["binary", "fortran"])
def test_read_plot3d_reads_2d_files_with_z_zero(tmp_path, fortran):
    points = curved_grid(4, 9)
    points[:, :, 2] = 0.0
    xy = np.moveaxis(points[:, :, :2], -1, 0).transpose(0, 2, 1).ravel()
    path = tmp_path / "planar.x"
    write_stream(path, [[1], [4, 9]], [xy], order=">", fortran=fortran)
    layout = plot3d.probe(path)
    assert layout.ndim == 2 and layout.byteorder == "big"
    np.testing.assert_allclose(ng.read_plot3d(path)[0], points, rtol=0, atol=DOUBLE)


def test_read_plot3d_reads_a_stream_that_starts_like_a_fortran_record(tmp_path):
    # 4 blocks whose first has nj = 4: the bytes begin 4, ni, 4 like a Fortran
    # record of 4 bytes; the reader must fall back to the stream.
    grids = [curved_grid(3, 4), curved_grid(5, 2), curved_grid(2, 2), curved_grid(4, 3)]
    path = tmp_path / "four.x"
    ng.write(path, grids, encoding="binary")
    assert plot3d.probe(path).encoding == "binary"
    for got, expect in zip(ng.read_plot3d(path), grids):
        np.testing.assert_allclose(got, expect, rtol=0, atol=DOUBLE)


def test_read_plot3d_reads_fortran_d_exponents(tmp_path):
    path = tmp_path / "fortran.x"
    values = np.arange(12, dtype=float) / 7.0
    text = " ".join(f"{v:.16E}".replace("E", "D") for v in values)
    path.write_text(f"1\n2 2 1\n{text}\n")
    got = ng.read_plot3d(path)[0]
    np.testing.assert_allclose(got[:, :, 0].T.ravel(), values[:4], rtol=0, atol=DOUBLE)


# --------------------------------------------------------------------------- malformed


def assert_rejected(path, *words):
    with pytest.raises(ng.FormatError) as info:
        ng.read_plot3d(path)
    message = str(info.value)
    assert str(path) in message
    for word in words:
        assert word in message, message
    return message


@pytest.mark.parametrize("encoding", ["fortran", "binary", "ascii"])
@pytest.mark.parametrize("keep", [0.3, 0.9, -30, -1], ids=["30%", "90%", "all-but-30-bytes",
                                                          "all-but-1-byte"])
def test_truncated_files_are_rejected(tmp_path, blocks, encoding, keep):
    # tests/test_fuzz_io.py tries every length; these are the classic ones.
    path = tmp_path / "grid.x"
    ng.write(path, blocks, encoding=encoding)
    data = path.read_bytes()
    path.write_bytes(data[: int(len(data) * keep) if keep > 0 else keep])
    assert_rejected(path)


def test_truncated_fortran_record_names_the_block(tmp_path, blocks):
    path = tmp_path / "grid.x"
    ng.write(path, blocks)
    data = path.read_bytes()
    path.write_bytes(data[:-10])
    assert_rejected(path, "block 2", "truncated")


def test_wrong_record_marker_is_rejected(tmp_path, blocks):
    path = tmp_path / "grid.x"
    ng.write(path, blocks)
    data = bytearray(path.read_bytes())
    # The trailing marker of the first block's record: header (12) + dims (32) + 4
    # + 35 points * 3 * 8 bytes.
    end = 12 + 32 + 4 + 35 * 24
    data[end : end + 4] = np.array([123], dtype="<i4").tobytes()
    path.write_bytes(bytes(data))
    assert_rejected(path, "block 1", "marker")


def test_wrong_marker_of_the_first_record_is_rejected(tmp_path, blocks):
    path = tmp_path / "grid.x"
    ng.write(path, blocks, byteorder="big")
    data = bytearray(path.read_bytes())
    data[8:12] = np.array([5], dtype=">i4").tobytes()
    path.write_bytes(bytes(data))
    assert_rejected(path, "header", "ends with 5")


def test_extra_bytes_after_the_last_block_are_rejected(tmp_path, blocks):
    path = tmp_path / "grid.x"
    ng.write(path, blocks)
    path.write_bytes(path.read_bytes() + b"\0" * 16)
    assert_rejected(path, "follow the last block")


@pytest.mark.parametrize("fortran", [False, True], ids=["binary", "fortran"])
def test_header_claiming_huge_blocks_is_rejected_without_allocating(tmp_path, fortran):
    path = tmp_path / "huge.x"
    # 2 blocks of 50000 x 40000 points (16 GB as doubles) in a file of a few bytes.
    write_stream(path, [[2], [50000, 40000, 1, 50000, 40000, 1]], [np.zeros(10)],
                 fortran=fortran)
    tracemalloc.start()
    try:
        with pytest.raises(ng.FormatError) as info:
            ng.read_plot3d(path)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert str(path) in str(info.value)
    assert peak < 1_000_000


def test_header_claiming_huge_block_count_is_rejected(tmp_path):
    path = tmp_path / "count.x"
    write_stream(path, [[2**30], [7, 5, 1]], [np.zeros(105)])
    tracemalloc.start()
    try:
        assert_rejected(path)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert peak < 1_000_000


def test_ascii_header_claiming_more_points_than_the_file_holds_is_rejected(tmp_path):
    path = tmp_path / "grid.x"
    path.write_text("1\n1000 1000 1\n0.0 1.0 2.0\n")
    assert_rejected(path, "1000000 points")


def test_negative_fortran_record_marker_is_rejected(tmp_path, blocks):
    path = tmp_path / "grid.x"
    ng.write(path, blocks)
    data = bytearray(path.read_bytes())
    start = 12 + 32
    data[start : start + 4] = np.array([-840], dtype="<i4").tobytes()
    path.write_bytes(bytes(data))
    assert_rejected(path, "negative")


@pytest.mark.parametrize(
    "content, words",
    [(b"", ["empty"]), (b"hello world\n", []), (b"\x01\x02\x03", []),
     ("1\n2 2 1\n0 1 2 3 é\n".encode("latin-1"), ["non-ASCII"])],
    ids=["empty", "text", "three-bytes", "latin-1"],
)
def test_files_that_are_not_plot3d_are_rejected(tmp_path, content, words):
    path = tmp_path / "bad.x"
    path.write_bytes(content)
    assert_rejected(path, *words)


def test_missing_file_is_a_format_error(tmp_path):
    assert_rejected(tmp_path / "missing.x", "No such file")


def test_volume_blocks_are_rejected(tmp_path):
    path = tmp_path / "volume.x"
    write_stream(path, [[1], [3, 3, 2]], [np.zeros(54)], fortran=True)
    assert_rejected(path, "volume", "3 x 3 x 2")


def test_nan_coordinates_are_rejected(tmp_path):
    path = tmp_path / "nan.x"
    write_stream(path, [[1], [2, 2, 1]], [[0, 1, 2, np.nan, *range(8)]], fortran=True)
    assert_rejected(path, "block 1", "NaN")


# --------------------------------------------------------------------------- options


def test_iblank_of_the_wrong_shape_is_an_input_error(tmp_path, blocks):
    with pytest.raises(ng.InputError, match="block 2.*flap.*shape"):
        ng.write(tmp_path / "grid.x", blocks, iblank=[np.ones((7, 5)), np.ones((9, 4))])
    assert not list(tmp_path.iterdir())


def test_iblank_count_must_match_blocks(tmp_path, blocks):
    with pytest.raises(ng.InputError, match="1 arrays for 2 blocks"):
        ng.write(tmp_path / "grid.x", blocks, iblank=[np.ones((7, 5))])


def test_iblank_must_hold_integers(tmp_path):
    with pytest.raises(ng.InputError, match="integers"):
        ng.write(tmp_path / "grid.x", curved_grid(7, 5), iblank=[np.full((7, 5), 0.5)])


def test_big_endian_ascii_is_refused(tmp_path, blocks):
    with pytest.raises(ng.InputError, match="byteorder"):
        ng.write(tmp_path / "grid.x", blocks, encoding="ascii", byteorder="big")


@pytest.mark.parametrize("name, value", [("encoding", "unformatted"), ("precision", "half"),
                                         ("byteorder", "middle")])
def test_bad_option_values_name_the_allowed_ones(tmp_path, blocks, name, value):
    with pytest.raises(ng.OptionError, match=f"{name}={value!r}"):
        ng.write(tmp_path / "grid.x", blocks, **{name: value})


def test_fortran_record_over_2gb_is_refused_and_leaves_no_file(tmp_path, blocks, monkeypatch):
    monkeypatch.setattr(plot3d, "_MAX_RECORD", 100)
    with pytest.raises(ng.FormatError, match="encoding='binary'"):
        ng.write(tmp_path / "grid.x", blocks)
    assert not list(tmp_path.iterdir())



# --------------------------------------------------------------------------- strict reading


def test_ascii_cut_inside_a_number_is_rejected(tmp_path, blocks):
    # "...e-01\n" cut to "...e-0": still a number, a different one; the missing line
    # end tells.
    path = tmp_path / "grid.x"
    ng.write(path, blocks, encoding="ascii")
    path.write_bytes(path.read_bytes()[:-2])
    assert_rejected(path, "ends inside a number")


def test_ascii_file_without_a_final_line_end_is_rejected(tmp_path):
    path = tmp_path / "grid.x"
    path.write_text("1\n2 2 1\n" + " ".join(["0.5"] * 12))
    assert_rejected(path, "no line end")
    path.write_text("1\n2 2 1\n" + " ".join(["0.5"] * 12) + "\n")
    assert ng.read_plot3d(path)[0].shape == (2, 2, 3)


@pytest.mark.parametrize("precision", ["double", "single"])
@pytest.mark.parametrize("iblank", [False, True], ids=["no-iblank", "iblank"])
def test_c_stream_cut_to_the_size_of_another_layout_is_rejected(tmp_path, blocks, precision,
                                                                iblank):
    # A double stream cut to the size of a single one (or one with iblank cut to the
    # size of one without) fits a layout exactly: its values give it away.
    path = tmp_path / "grid.x"
    ng.write(path, blocks, encoding="binary", precision=precision,
             iblank=iblank_arrays() if iblank else None)
    data = path.read_bytes()
    n = 35 + 36
    header = 4 + 24
    sizes = {header + per * n for per in (12, 16, 24, 28)} - {len(data)}
    for size in sorted(s for s in sizes if s < len(data)):
        path.write_bytes(data[:size])
        assert_rejected(path)


def test_fortran_file_is_never_read_as_a_c_stream(tmp_path, blocks):
    # Its first records are well formed: every later problem is a Fortran problem.
    path = tmp_path / "grid.x"
    ng.write(path, blocks)
    data = path.read_bytes()
    for size in (12 + 32 + 4 + 12 * 35, 12 + 32 + 8 + 24 * 35 + 4 + 12 * 36):
        path.write_bytes(data[:size])
        message = assert_rejected(path, "truncated")
        assert "C stream" not in message


def test_header_that_reads_as_surface_blocks_is_not_read_another_way(tmp_path, blocks):
    # Cut to the size the header would state read as 2-D blocks (7 x 5 and 1 x 4).
    path = tmp_path / "grid.x"
    ng.write(path, blocks, encoding="binary")
    data = path.read_bytes()
    path.write_bytes(data[: 4 + 16 + 16 * (35 + 4)])
    assert_rejected(path, "header states 2 block(s) of 71 points")


@pytest.mark.parametrize("value", [3, -3, 1000, -(2**31)])
def test_iblank_out_of_range_in_a_file_is_rejected(tmp_path, value):
    path = tmp_path / "grid.x"
    ints = np.ones(4, dtype=int)
    ints[2] = value
    with open(path, "wb") as f:
        for part in (np.array([1, 2, 2, 1], "<i4"), np.zeros(12, "<f8") + 0.5, ints.astype("<i4")):
            f.write(part.tobytes())
    assert_rejected(path, "iblank value", "(i, j) = (0, 1)", "from -1 to 2")


def test_non_integer_iblank_in_an_ascii_file_is_rejected(tmp_path):
    path = tmp_path / "grid.x"
    path.write_text("1\n2 2 1\n" + " ".join(["0.5"] * 12) + "\n1 1 0.5 1\n")
    assert_rejected(path, "iblank value 0.5")


def test_ascii_that_may_be_an_iblank_file_cut_short_is_rejected(tmp_path, blocks):
    # Two blocks with iblank, cut after as many numbers as the points: the count is
    # that of the same blocks without iblank, block 2 starting with block 1's iblank.
    path = tmp_path / "grid.x"
    ng.write(path, blocks, encoding="ascii", iblank=iblank_arrays())
    # Cut after a space, after the 7 + 3 * 71 numbers (lines hold 4 or 10 numbers).
    text, count = "", 0
    for line in path.read_text().splitlines(keepends=True):
        take = line.split()[: 7 + 3 * 71 - count]
        count += len(take)
        text += " ".join(take) + ("\n" if len(take) == len(line.split()) else " ")
        if count == 7 + 3 * 71:
            break
    path.write_text(text)
    assert_rejected(path, "ambiguous")


def test_integer_coordinates_in_ascii_are_not_taken_for_iblank(tmp_path):
    # A hand-written two-block file of integer coordinates: read as it says.
    path = tmp_path / "grid.x"
    square = "0 1 0 1\n0 0 1 1\n0 0 0 0\n"
    path.write_text("2\n2 2 1\n2 2 1\n" + square + square)
    read = ng.read_plot3d(path)
    assert len(read) == 2 and read[1][1, 1].tolist() == [1.0, 1.0, 0.0]


@pytest.mark.parametrize("value, real", [(1e31, "<f8"), (-1e300, "<f8"), (1e-310, "<f8"),
                                         (3.4e38, "<f4"), (1e-40, "<f4")])
def test_coordinates_no_grid_holds_are_rejected_in_a_file(tmp_path, value, real):
    path = tmp_path / "grid.x"
    xyz = np.zeros(12) + 0.5
    xyz[5] = value
    with open(path, "wb") as f:
        f.write(np.array([1, 2, 2, 1], "<i4").tobytes() + xyz.astype(real).tobytes())
    assert_rejected(path, "block 1", "y at (i, j) = (1, 0)")


@pytest.mark.parametrize("value, precision", [(1e31, "double"), (1e-310, "double"),
                                              (1e39, "single"), (1e-40, "single")])
def test_writer_refuses_coordinates_the_reader_would(tmp_path, value, precision):
    points = curved_grid(3, 4)
    points[1, 2, 2] = value
    with pytest.raises(ng.InputError, match=r"block 1 .*z = .* at \(i, j\) = \(1, 2\)"):
        ng.write(tmp_path / "grid.x", points, precision=precision)
    assert not list(tmp_path.iterdir())


def test_writer_refuses_iblank_outside_the_convention(tmp_path, blocks):
    with pytest.raises(ng.InputError, match=r"iblank of block 2 .*value 3.*from -2 to 2"):
        ng.write(tmp_path / "grid.x", blocks, iblank=[np.ones((7, 5)), np.full((4, 9), 3)])
    assert not list(tmp_path.iterdir())


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="no FIFOs here")
def test_fifo_is_refused_without_blocking(tmp_path):
    fifo = tmp_path / "grid.x"
    os.mkfifo(fifo)
    code = (
        "import sys, nurbsgrid as ng\n"
        "try:\n    ng.read_plot3d(sys.argv[1])\n"
        "except ng.FormatError as exc:\n    print(exc)\n"
    )
    done = subprocess.run([sys.executable, "-c", code, str(fifo)], capture_output=True,
                          text=True, timeout=120, check=False)
    assert "a FIFO (named pipe), not a regular file" in done.stdout, done.stderr
    assert str(fifo) in done.stdout


def test_directory_and_device_are_refused(tmp_path):
    assert_rejected(tmp_path, "a directory")
    if os.path.exists("/dev/zero"):
        with pytest.raises(ng.FormatError, match="character device"):
            ng.read_plot3d("/dev/zero")


_MEMORY = r"""
import sys, tracemalloc
import nurbsgrid as ng
tracemalloc.start()
blocks = ng.read_plot3d(sys.argv[1])
print(tracemalloc.get_traced_memory()[1])
"""


@pytest.mark.parametrize("precision", ["double", "single"])
def test_ascii_read_peak_memory_is_at_most_three_times_the_file(tmp_path, precision):
    # Measured (tracemalloc counts numpy's buffers) in a process of its own.
    path = tmp_path / "grid.x"
    ng.write(path, [curved_grid(400, 300, offset=k) for k in range(3)], encoding="ascii",
             precision=precision, iblank=True)
    size = path.stat().st_size
    done = subprocess.run([sys.executable, "-c", _MEMORY, str(path)], capture_output=True,
                          text=True, timeout=300, check=True)
    peak = int(done.stdout)
    # The blocks returned alone are 24 bytes a point, and a point takes 3 numbers
    # and an iblank of 17 or 9 digits in the file.
    assert peak <= 3 * size, (peak, size)
    assert peak >= 24 * 3 * 400 * 300
