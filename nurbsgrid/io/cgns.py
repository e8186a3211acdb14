"""CGNS files (``.cgns``) in the HDF5 form, written with h5py.

One ``CGNSBase_t`` (CellDimension 2, PhysicalDimension 3) holds one structured
``Zone_t`` per block, named after it, with its ``ZoneType`` and ``GridCoordinates``
(``CoordinateX``, ``CoordinateY``, ``CoordinateZ``); the base's ``DataClass`` is
``NormalizedByUnknownDimensional`` (the CAD units are not known) and each
coordinate has ``DimensionalExponents`` of a length.

The SIDS-to-HDF5 mapping, as the CGNS library's ADFH layer writes and reads it:

- every node is an HDF5 group with the attributes ``name`` and ``label`` (fixed-length
  33-byte strings), ``type`` (3 bytes: "MT", "I4", "I8", "R4", "R8", "C1") and
  ``flags`` (one 32-bit integer, 1); groups track the creation order of their links,
  which is the order of the node's children;
- a node's data is the dataset ``" data"`` (leading space) of its group, C1 data as
  8-bit integers;
- arrays are stored with their dimensions reversed (the ``" hdf5version"`` dataset
  tells the library so): a coordinate array of Fortran shape (ni, nj) is an HDF5
  dataset of shape (nj, ni);
- the root group carries the name "HDF5 MotherNode", the label "Root Node of HDF5
  File", type "MT", and the datasets ``" format"`` and ``" hdf5version"``.

HDF5 builds the file in memory and Python writes it out. HDF5 itself never does file
I/O here: its write errors (a full disk, a file size limit) surface late, when cached
objects are freed, where h5py can only print and ignore them — the write seemed to
succeed, a corrupt file replaced the old one, and the process could crash later.
Python's own writes raise an OSError at the first failure instead.
"""

from __future__ import annotations

import io
import os
from typing import Literal

import numpy as np

from .._validate import option
from ..errors import FormatError
from ._base import Block, WriteFailure, register, require, unique_names
from .connectivity import one_to_one

__all__ = ["write", "LIBRARY_VERSION"]

# The CGNS version the file claims. Structured zones are unchanged since CGNS 3.1
# (HDF5 became the default then); claiming 3.4 keeps older libraries reading it.
LIBRARY_VERSION = 3.4
_NAME_LENGTH = 32  # ADF_NAME_LENGTH: names and labels hold at most 32 characters
_LENGTH = np.array([0.0, 1.0, 0.0, 0.0, 0.0], dtype=np.float32)


def _str_attr(obj, key: str, value: str, size: int) -> None:
    import h5py  # already imported by write

    tid = h5py.h5t.C_S1.copy()
    tid.set_size(size)
    tid.set_strpad(h5py.h5t.STR_NULLTERM)
    space = h5py.h5s.create(h5py.h5s.SCALAR)
    attr = h5py.h5a.create(obj.id, key.encode("ascii"), tid, space)
    attr.write(np.array(value.encode("ascii").ljust(size, b"\0"), dtype=f"S{size}"), mtype=tid)


def _chars(text: str) -> np.ndarray:
    return np.frombuffer(text.encode("ascii"), dtype=np.int8)


_TYPES = {
    np.dtype(np.int8): "C1",
    np.dtype(np.int32): "I4",
    np.dtype(np.int64): "I8",
    np.dtype(np.float32): "R4",
    np.dtype(np.float64): "R8",
}


def _node(parent, name: str, label: str, data: np.ndarray | None = None):
    """Create a CGNS node; ``data`` is given in HDF5 (C, reversed) order."""
    group = parent.create_group(name, track_order=True)
    _str_attr(group, "name", name, _NAME_LENGTH + 1)
    _str_attr(group, "label", label, _NAME_LENGTH + 1)
    _str_attr(group, "type", "MT" if data is None else _TYPES[data.dtype], 3)
    group.attrs.create("flags", np.array([1], dtype=np.int32))
    if data is not None:
        group.create_dataset(" data", data=data)
    return group


def _zone_names(blocks: list[Block]) -> list[str]:
    names = []
    for block in blocks:
        name = block.name.encode("ascii", "replace").decode().replace("/", "_").strip()
        name = name or "Zone"
        names.append(name[: _NAME_LENGTH - 4])  # room for a _NNN suffix
    return unique_names(names)


def write(
    path: str | os.PathLike,
    blocks: list[Block],
    *,
    precision: Literal["double", "single"] = "double",
    base: str = "Base",
    connectivity: bool = False,
) -> None:
    """Write blocks as structured zones of a CGNS/HDF5 file.

    Parameters
    ----------
    path : path-like
        The file to write.
    blocks : list of Block
        Each block's points are (ni, nj, 3) float64; zone names come from the block
        names (``/`` and non-ASCII characters replaced, cut to 28 characters,
        made unique).
    precision : {"double", "single"}
        Coordinates as RealDouble (R8) or RealSingle (R4).
    base : str
        The name of the CGNSBase_t node.
    connectivity : bool
        Write the 1-to-1 interfaces between blocks whose side points coincide (see
        :mod:`nurbsgrid.io.connectivity`) as ``ZoneGridConnectivity`` /
        ``GridConnectivity1to1`` nodes (``PointRange``, ``PointRangeDonor``,
        ``Transform``) in each zone.
    """
    h5py = require("h5py", "CGNS")
    option("precision", precision, ("double", "single"))
    base_name = str(base).strip()
    if not base_name or "/" in base_name or len(base_name) > _NAME_LENGTH or not base_name.isascii():
        raise FormatError(f"base={base!r} is not a CGNS node name (1-32 ASCII characters, no '/')")
    real = np.float64 if precision == "double" else np.float32
    index = np.int64 if max(max(b.points.shape[:2]) for b in blocks) > 2**31 - 1 else np.int32
    names = _zone_names(blocks)
    if not isinstance(connectivity, (bool, np.bool_)):
        raise FormatError(f"connectivity must be True or False; got {connectivity!r}")
    interfaces = one_to_one([b.points for b in blocks]) if connectivity else []

    image = io.BytesIO()
    try:
        _build(h5py, image, blocks, names, base_name, real, index, interfaces)
        _check_image(h5py, image, base_name, names, blocks)
    except (RuntimeError, OSError, ValueError, KeyError) as exc:
        raise WriteFailure(f"HDF5 failed: {' '.join(str(exc).split())}") from None
    with open(path, "wb") as out:
        out.write(image.getbuffer())


def _check_image(h5py, image: io.BytesIO, base_name: str, names: list[str],
                 blocks: list[Block]) -> None:
    """Open the finished file and check that every zone's coordinates are there."""
    image.seek(0)
    with h5py.File(image, "r") as f:
        base = f[base_name]
        for name, block in zip(names, blocks):
            ni, nj = block.points.shape[:2]
            for coord in "XYZ":
                shape = base[f"{name}/GridCoordinates/Coordinate{coord}/ data"].shape
                if shape != (nj, ni):
                    raise ValueError(f"zone {name!r} holds {shape} coordinates, not {(nj, ni)}")


def _build(h5py, image: io.BytesIO, blocks: list[Block], names: list[str], base_name: str,
           real, index, interfaces) -> None:
    with h5py.File(image, "w", track_order=True) as f:
        _str_attr(f, "name", "HDF5 MotherNode", _NAME_LENGTH + 1)
        _str_attr(f, "label", "Root Node of HDF5 File", _NAME_LENGTH + 1)
        _str_attr(f, "type", "MT", 3)
        f.create_dataset(" format", data=_chars("IEEE_LITTLE_32\0"))
        version = f"HDF5 Version {h5py.version.hdf5_version}".encode("ascii")
        f.create_dataset(" hdf5version", data=np.frombuffer(version.ljust(33, b"\0"), np.int8))

        _node(f, "CGNSLibraryVersion", "CGNSLibraryVersion_t",
              np.array([LIBRARY_VERSION], dtype=np.float32))
        cgns_base = _node(f, base_name, "CGNSBase_t", np.array([2, 3], dtype=np.int32))
        # CAD units are not known here: the coordinates are dimensional, in units
        # the file does not state.
        _node(cgns_base, "DataClass", "DataClass_t", _chars("NormalizedByUnknownDimensional"))
        for name, block in zip(names, blocks):
            ni, nj = block.points.shape[:2]
            # Zone_t data, Fortran shape (IndexDimension, 3): vertex, cell and
            # boundary-vertex sizes; stored reversed, as (3, 2).
            size = np.array([[ni, nj], [ni - 1, nj - 1], [0, 0]], dtype=index)
            zone = _node(cgns_base, name, "Zone_t", size)
            _node(zone, "ZoneType", "ZoneType_t", _chars("Structured"))
            coords = _node(zone, "GridCoordinates", "GridCoordinates_t")
            for axis, coord in enumerate("XYZ"):
                # Fortran (ni, nj), i fastest, is C (nj, ni).
                values = np.ascontiguousarray(block.points[:, :, axis].T, dtype=real)
                array = _node(coords, f"Coordinate{coord}", "DataArray_t", values)
                # Mass, length, time, temperature, angle: a coordinate is a length.
                _node(array, "DimensionalExponents", "DimensionalExponents_t", _LENGTH)
            mine = [f for f in interfaces if names[f.block] == name]
            if mine:
                _write_interfaces(zone, mine, names, index)


def _write_interfaces(zone, interfaces, names: list[str], index) -> None:
    """ZoneGridConnectivity_t with one GridConnectivity1to1_t per interface."""
    node = _node(zone, "ZoneGridConnectivity", "ZoneGridConnectivity_t")
    for k, f in enumerate(interfaces, 1):
        link = _node(node, f"1to1_{k}", "GridConnectivity1to1_t", _chars(names[f.donor]))
        # IndexRange_t: Fortran (IndexDimension, 2) = begin and end columns; stored
        # reversed, as C (2, IndexDimension): the rows are begin and end.
        _node(link, "PointRange", "IndexRange_t", np.asarray(f.point_range, dtype=index))
        _node(link, "PointRangeDonor", "IndexRange_t", np.asarray(f.donor_range, dtype=index))
        _node(link, "Transform", '"int[IndexDimension]"', np.asarray(f.transform, dtype=np.int32))


register("cgns", (".cgns",), write)
