"""Surface meshes made of the grid cells: triangles and quads.

Triangles (through trimesh): STL, OBJ, GLB, OFF; PLY is written here, with double
precision vertices (trimesh's PLY writer keeps only floats). Quads (through meshio):
VTU, Gmsh ``.msh`` 4.1; SU2 is written here (meshio's SU2 writer fails on
surface quads).

Orientation follows the grid: cell (i, j) is the quad (i, j), (i+1, j), (i+1, j+1),
(i, j+1), counter-clockwise seen from the side d/di x d/dj points to, so every face
normal is the grid normal. A quad is split into the triangles (i, j), (i+1, j),
(i+1, j+1) and (i, j), (i+1, j+1), (i, j+1); a triangle with two coincident corners
(at a pole, where a grid side collapses to a point) has no area and no normal and is
left out (quads are kept as they are). Blocks are concatenated, each with its own points: shared edges are not
merged — unless ``merge=True``: then points that are bitwise equal (as the shared edges
of :func:`nurbsgrid.occ.shell.grid_shell` are) become one, so that a conformal shell
is one watertight mesh; a quad with two equal corners becomes a triangle.

Precision: STL (binary) and GLB store 4-byte floats by their specifications; the
other formats keep doubles.
"""

from __future__ import annotations

import os
from typing import Literal

import numpy as np

from .._validate import option
from ..errors import FormatError
from ._base import Block, format_values, register, require

__all__ = ["quads", "triangles", "merged_triangles", "merged_quads"]


def _block_quads(ni: int, nj: int) -> np.ndarray:
    """(ni-1)*(nj-1) x 4 point indices of the cells of an ni x nj block, i-major."""
    index = np.arange(ni * nj).reshape(ni, nj)  # C order: point (i, j) is i*nj + j
    a = index[:-1, :-1]
    b = index[1:, :-1]
    c = index[1:, 1:]
    d = index[:-1, 1:]
    return np.stack([a, b, c, d], axis=-1).reshape(-1, 4)


def quads(blocks: list[Block]) -> tuple[np.ndarray, list[np.ndarray]]:
    """The points and the quads of each block.

    Returns
    -------
    points : (n, 3) float64
        All blocks' points, block after block, each block in C order of (i, j).
    cells : list of (m_b, 4) int64
        Each block's quads, indexing ``points``.
    """
    points, cells, offset = [], [], 0
    for block in blocks:
        ni, nj = block.points.shape[:2]
        points.append(block.points.reshape(-1, 3))
        cells.append(_block_quads(ni, nj) + offset)
        offset += ni * nj
    return np.concatenate(points), cells


def triangles(blocks: list[Block]) -> tuple[np.ndarray, np.ndarray]:
    """The points and the triangles of all blocks.

    A triangle with two coincident corners (a collapsed grid side) is left out.

    Returns
    -------
    points : (n, 3) float64
    faces : (m, 3) int64
        Counter-clockwise about the grid normal; the two triangles of a quad follow
        each other.
    """
    points, cells = quads(blocks)
    faces = []
    for block, q in zip(blocks, cells):
        p = block.points
        a, b, c, d = p[:-1, :-1], p[1:, :-1], p[1:, 1:], p[:-1, 1:]

        def same(x: np.ndarray, y: np.ndarray) -> np.ndarray:
            return np.all(x == y, axis=-1).ravel()

        ac = same(a, c)
        keep = np.stack([~(same(a, b) | same(b, c) | ac), ~(ac | same(c, d) | same(d, a))], 1)
        pairs = np.stack([q[:, [0, 1, 2]], q[:, [0, 2, 3]]], axis=1)  # (m, 2, 3)
        faces.append(pairs[keep])
    return points, np.concatenate(faces)


def _merge_points(points: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Unique points (k, 3), the new index of each old point (n,), first old index (k,)."""
    unique, first, inverse = np.unique(points, axis=0, return_index=True, return_inverse=True)
    return unique, inverse.reshape(-1), first


def merged_triangles(blocks: list[Block]) -> tuple[np.ndarray, np.ndarray]:
    """The triangles of all blocks on merged points (bitwise-equal points are one).

    Returns
    -------
    points : (k, 3) float64
    faces : (m, 3) int64
        Triangles with three distinct corners.
    """
    points, faces = triangles(blocks)
    unique, inverse, _ = _merge_points(points)
    faces = inverse[faces]
    keep = (faces[:, 0] != faces[:, 1]) & (faces[:, 1] != faces[:, 2]) & (faces[:, 0] != faces[:, 2])
    return unique, faces[keep]


def merged_quads(blocks: list[Block]) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The cells of all blocks on merged points: quads, and triangles where a quad collapses.

    Returns
    -------
    points : (k, 3) float64
    quads : (m, 4) int64
    quad_block : (m,) int32
        Block number (1, 2, ...) of each quad.
    tris : (t, 3) int64
        Quads with two equal corners (at poles), as triangles.
    tri_block : (t,) int32
    """
    points, cells = quads(blocks)
    unique, inverse, _ = _merge_points(points)
    q = inverse[np.concatenate(cells)]
    block = np.concatenate([np.full(len(c), k + 1, dtype=np.int32) for k, c in enumerate(cells)])
    nxt = np.roll(q, -1, axis=1)
    same = q == nxt  # corner k equals corner k + 1
    distinct = 4 - same.sum(axis=1)
    full = distinct == 4
    tri = (distinct == 3) & (same.sum(axis=1) == 1)
    # drop the repeated corner of each collapsed quad, keeping the order
    t = q[tri][~same[tri]].reshape(-1, 3)
    return unique, q[full], block[full], t, block[tri]


# --------------------------------------------------------------------------- triangles


def _export_trimesh(path: str | os.PathLike, blocks: list[Block], file_type: str,
                    what: str, merge: bool = False, **options) -> None:
    trimesh = require("trimesh", what)
    points, faces = merged_triangles(blocks) if merge else triangles(blocks)
    mesh = trimesh.Trimesh(vertices=points, faces=faces, process=False, validate=False)
    try:
        mesh.export(file_obj=str(path), file_type=file_type, **options)
    except (ValueError, TypeError, KeyError) as exc:
        raise FormatError(f"trimesh could not write {what}: {exc}") from exc


def write_stl(
    path: str | os.PathLike,
    blocks: list[Block],
    *,
    encoding: Literal["binary", "ascii"] = "binary",
    merge: bool = False,
) -> None:
    """Write the triangles of the blocks as STL.

    Parameters
    ----------
    encoding : {"binary", "ascii"}
        Binary STL stores 4-byte floats; ASCII STL keeps every digit of a double.
    merge : bool
        One mesh on merged points (see the module notes).
    """
    option("encoding", encoding, ("binary", "ascii"))
    file_type = "stl" if encoding == "binary" else "stl_ascii"
    _export_trimesh(path, blocks, file_type, "STL", merge=_flag(merge))


def write_obj(path: str | os.PathLike, blocks: list[Block], *, merge: bool = False) -> None:
    """Write the triangles of the blocks as Wavefront OBJ (17 decimals); ``merge`` as for STL."""
    _export_trimesh(path, blocks, "obj", "OBJ", merge=_flag(merge), digits=17, include_texture=False,
                    include_normals=False)


def write_off(path: str | os.PathLike, blocks: list[Block], *, merge: bool = False) -> None:
    """Write the triangles of the blocks as OFF (17 decimals); ``merge`` as for STL."""
    _export_trimesh(path, blocks, "off", "OFF", merge=_flag(merge), digits=17)


def write_glb(path: str | os.PathLike, blocks: list[Block], *, merge: bool = False) -> None:
    """Write the triangles of the blocks as binary glTF (GLB: 4-byte floats); ``merge`` as for STL."""
    _export_trimesh(path, blocks, "glb", "GLB", merge=_flag(merge))


def write_ply(
    path: str | os.PathLike,
    blocks: list[Block],
    *,
    encoding: Literal["binary", "ascii"] = "binary",
    merge: bool = False,
) -> None:
    """Write the triangles of the blocks as PLY with double-precision vertices.

    Parameters
    ----------
    encoding : {"binary", "ascii"}
        ``binary_little_endian`` or ``ascii``.
    merge : bool
        One mesh on merged points (see the module notes).
    """
    option("encoding", encoding, ("binary", "ascii"))
    points, faces = merged_triangles(blocks) if _flag(merge) else triangles(blocks)
    header = (
        "ply\n"
        f"format {'binary_little_endian' if encoding == 'binary' else 'ascii'} 1.0\n"
        "comment written by nurbsgrid\n"
        f"element vertex {len(points)}\n"
        "property double x\nproperty double y\nproperty double z\n"
        f"element face {len(faces)}\n"
        "property list uchar int vertex_indices\n"
        "end_header\n"
    )
    with open(path, "wb") as f:
        f.write(header.encode("ascii"))
        if encoding == "binary":
            f.write(np.ascontiguousarray(points, dtype="<f8").tobytes())
            packed = np.empty(len(faces), dtype=[("n", "u1"), ("v", "<i4", (3,))])
            packed["n"] = 3
            packed["v"] = faces
            f.write(packed.tobytes())
        else:
            text = [*format_values(points, "%.17g", 3)]
            counted = np.column_stack([np.full(len(faces), 3), faces])
            text += format_values(counted, "%d", 4)
            f.write("".join(text).encode("ascii"))


# --------------------------------------------------------------------------- quads


def _write_meshio(path: str | os.PathLike, blocks: list[Block], file_format: str,
                  what: str, merge: bool = False, **options) -> None:
    """Write the quads of the blocks with meshio; Gmsh tags when ``file_format`` is gmsh."""
    meshio = require("meshio", what)
    cell_data: dict[str, list[np.ndarray]] = {}
    point_data: dict[str, np.ndarray] = {}
    field_data: dict[str, np.ndarray] = {}
    if merge:
        points, q, qb, t, tb = merged_quads(blocks)
        kinds = [("quad", q)] + ([("triangle", t)] if len(t) else [])
        ids = [qb] + ([tb] if len(t) else [])
    else:
        points, cells = quads(blocks)
        kinds = [("quad", c) for c in cells]
        ids = [np.full(len(c), k + 1, dtype=np.int32) for k, c in enumerate(cells)]
    if file_format == "gmsh":
        # Gmsh: block k is surface entity k and physical surface k, named after it.
        cell_data["gmsh:physical"] = ids
        cell_data["gmsh:geometrical"] = ids
        sizes = [b.points.shape[0] * b.points.shape[1] for b in blocks]
        entity = np.repeat(np.arange(1, len(blocks) + 1), sizes)
        if merge:
            # a merged point belongs to the first block that has it
            entity = entity[_merge_points(quads(blocks)[0])[2]]
        point_data["gmsh:dim_tags"] = np.column_stack([np.full_like(entity, 2), entity])
        # $PhysicalNames quotes each name: a quote inside would end it.
        field_data = {b.name.replace('"', "'"): np.array([k + 1, 2])
                      for k, b in enumerate(blocks)}
    else:
        cell_data["block"] = ids
    mesh = meshio.Mesh(
        points,
        kinds,
        point_data=point_data,
        cell_data=cell_data,
        field_data=field_data,
    )
    try:
        meshio.write(str(path), mesh, file_format=file_format, **options)
    except (ValueError, TypeError, KeyError, meshio.WriteError) as exc:
        raise FormatError(f"meshio could not write {what}: {exc}") from exc


def write_vtu(path: str | os.PathLike, blocks: list[Block], *, merge: bool = False) -> None:
    """Write the quads of the blocks as a VTK XML UnstructuredGrid (zlib binary).

    Each cell carries a ``block`` number (1, 2, ...). There is no ASCII option:
    meshio writes ASCII VTU with 12 significant digits only. ``merge``: one mesh on
    merged points, quads collapsed at poles written as triangles.
    """
    _write_meshio(path, blocks, "vtu", "VTU", merge=_flag(merge), binary=True)


def write_msh(
    path: str | os.PathLike,
    blocks: list[Block],
    *,
    encoding: Literal["binary", "ascii"] = "binary",
    merge: bool = False,
) -> None:
    """Write the quads of the blocks as a Gmsh 4.1 mesh.

    Block k (1, 2, ...) is surface entity k and physical surface k, named after the
    block.

    Parameters
    ----------
    encoding : {"binary", "ascii"}
        meshio writes ASCII about ten times slower.
    merge : bool
        One mesh on merged points, as for VTU.
    """
    option("encoding", encoding, ("binary", "ascii"))
    _write_meshio(path, blocks, "gmsh", "Gmsh .msh", merge=_flag(merge), binary=encoding == "binary")


def write_su2(path: str | os.PathLike, blocks: list[Block]) -> None:
    """Write the quads of the blocks as an SU2 mesh, in the layout meshio reads.

    SU2 has no surface-only 3-D mesh: in 3-D, quads are boundary elements of a volume
    mesh. meshio writes them as markers with no volume elements, which its reader
    (and the one of meshio 5.3 at least) then refuses, and its writer fails on them
    (meshio issue 1429). This file lists the quads as the elements (VTK type 9) with
    no markers, so that SU2 readers see the surface; a solver needs a volume mesh.
    A comment line names each block and its range of elements.
    """
    points, cells = quads(blocks)
    q = np.concatenate(cells)
    comments = ["% SU2 mesh written by nurbsgrid: the quads of structured surface blocks\n"]
    first = 0
    for block, c in zip(blocks, cells):
        name = " ".join(block.name.split())
        comments.append(f"% block {name!r}: elements {first} to {first + len(c) - 1}\n")
        first += len(c)
    element = np.column_stack([np.full(len(q), 9), q, np.arange(len(q))])
    indexed = np.column_stack([points, np.arange(len(points))])
    with open(path, "w", encoding="utf-8") as f:
        f.writelines(comments)
        f.write(f"NDIME= 3\nNELEM= {len(q)}\n")
        f.writelines(format_values(element, "%d", 6))
        f.write(f"NPOIN= {len(points)}\n")
        f.writelines(format_values(indexed, "%.17g", 4))
        f.write("NMARK= 0\n")


def _flag(merge) -> bool:
    if not isinstance(merge, (bool, np.bool_)):
        raise FormatError(f"merge must be True or False; got {merge!r}")
    return bool(merge)


register("stl", (".stl",), write_stl)
register("obj", (".obj",), write_obj)
register("off", (".off",), write_off)
register("glb", (".glb",), write_glb)
register("ply", (".ply",), write_ply)
register("vtu", (".vtu",), write_vtu)
register("gmsh", (".msh",), write_msh)
register("su2", (".su2",), write_su2)
