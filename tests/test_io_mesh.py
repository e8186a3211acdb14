"""Triangle meshes read back by trimesh, quad meshes by meshio and Gmsh: positions,
face counts and orientation (face normals agree with the grid normal d/di x d/dj)."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import nurbsgrid as ng
from nurbsgrid.grid import SurfaceGrid
from io_helpers import DOUBLE, SINGLE, cell_normals, curved_grid, polygon_normals, two_blocks

TRIANGLE_FORMATS = [
    ("stl", {}, SINGLE),
    ("stl", {"encoding": "ascii"}, DOUBLE),
    ("obj", {}, DOUBLE),
    ("off", {}, DOUBLE),
    ("ply", {}, DOUBLE),
    ("ply", {"encoding": "ascii"}, DOUBLE),
    ("glb", {}, SINGLE),
]
TRIANGLE_IDS = ["stl", "stl-ascii", "obj", "off", "ply", "ply-ascii", "glb"]


@pytest.fixture
def blocks():
    return two_blocks()


def all_points(blocks):
    return np.concatenate([b.points.reshape(-1, 3) for b in blocks])


def expected_cell_normals(blocks):
    """(cells, 3) grid normals per cell, cells i-major in each block, block after block."""
    return np.concatenate([cell_normals(b.points).reshape(-1, 3) for b in blocks])


def quads_of(blocks):
    """Expected (m, 4) quads indexing all_points(blocks), i-major per block."""
    out, offset = [], 0
    for b in blocks:
        ni, nj = b.shape
        idx = np.arange(ni * nj).reshape(ni, nj) + offset
        out.append(np.stack([idx[:-1, :-1], idx[1:, :-1], idx[1:, 1:], idx[:-1, 1:]], -1)
                   .reshape(-1, 4))
        offset += ni * nj
    return np.concatenate(out)


def load_trimesh(path):
    trimesh = pytest.importorskip("trimesh")
    return trimesh.load(str(path), force="mesh", process=False)


@pytest.mark.parametrize("ext, options, atol", TRIANGLE_FORMATS, ids=TRIANGLE_IDS)
def test_trimesh_reads_the_triangles_of_every_cell(tmp_path, blocks, ext, options, atol):
    path = tmp_path / f"grid.{ext}"
    ng.write(path, blocks, **options)
    mesh = load_trimesh(path)
    cells = sum((b.shape[0] - 1) * (b.shape[1] - 1) for b in blocks)
    assert len(mesh.faces) == 2 * cells
    points = all_points(blocks)
    if ext != "stl":  # STL has no shared vertices: each triangle has its own three
        assert mesh.vertices.shape == points.shape
        np.testing.assert_allclose(mesh.vertices, points, rtol=0, atol=atol)
    # The triangles themselves, corner by corner: positions and winding. Cell
    # (a, b, c, d) is split into (a, b, c) and (a, c, d).
    q = quads_of(blocks)
    faces = np.stack([q[:, [0, 1, 2]], q[:, [0, 2, 3]]], axis=1).reshape(-1, 3)
    np.testing.assert_allclose(mesh.triangles, points[faces], rtol=0, atol=atol)


@pytest.mark.parametrize("ext, options, atol", TRIANGLE_FORMATS, ids=TRIANGLE_IDS)
def test_triangle_normals_follow_the_grid_normal(tmp_path, blocks, ext, options, atol):
    path = tmp_path / f"grid.{ext}"
    ng.write(path, blocks, **options)
    mesh = load_trimesh(path)
    normals = polygon_normals(mesh.vertices, mesh.faces)
    expected = np.repeat(expected_cell_normals(blocks), 2, axis=0)  # two per cell
    assert np.all(np.einsum("ij,ij->i", normals, expected) > 0.9)
    # trimesh's own face normals agree too.
    assert np.all(np.einsum("ij,ij->i", mesh.face_normals, expected) > 0.9)


def test_glb_keeps_the_axes(tmp_path, blocks):
    # glTF is y-up; the exporter must not rotate the grid to make it so.
    ng.write(tmp_path / "grid.glb", blocks)
    mesh = load_trimesh(tmp_path / "grid.glb")
    np.testing.assert_allclose(mesh.bounds, [all_points(blocks).min(0), all_points(blocks).max(0)],
                               rtol=0, atol=SINGLE)


def nose(ni=6, nj=5):
    """A cone whose j = 0 side collapses to its tip."""
    s = np.linspace(0.0, 1.0, nj)[None, :]
    t = np.linspace(0.0, np.pi, ni)[:, None]
    x = np.broadcast_to(s, (ni, nj))
    return np.stack([x, s * np.cos(t), s * np.sin(t)], axis=-1)


@pytest.mark.parametrize("ext", ["stl", "obj", "ply", "off"])
def test_zero_area_triangles_at_a_pole_are_left_out(tmp_path, ext):
    points = nose()
    path = tmp_path / f"nose.{ext}"
    ng.write(path, points)
    mesh = load_trimesh(path)
    ni, nj = points.shape[:2]
    # Each cell touching the tip loses the triangle with two corners at the tip.
    assert len(mesh.faces) == 2 * (ni - 1) * (nj - 1) - (ni - 1)
    assert np.all(mesh.area_faces > 0)
    normals = polygon_normals(mesh.vertices, mesh.faces)
    ref = np.cross(np.gradient(points, axis=0), np.gradient(points, axis=1))[:, 1:].mean(axis=(0, 1))
    assert np.all(normals @ ref > 0)


# --------------------------------------------------------------------------- quads


def read_meshio(path):
    meshio = pytest.importorskip("meshio")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        return meshio.read(str(path))


@pytest.mark.parametrize("ext", ["vtu", "su2"])
def test_meshio_reads_the_quads_of_every_cell(tmp_path, blocks, ext):
    path = tmp_path / f"grid.{ext}"
    ng.write(path, blocks)
    mesh = read_meshio(path)
    np.testing.assert_allclose(mesh.points, all_points(blocks), rtol=0, atol=DOUBLE)
    assert [c.type for c in mesh.cells] == ["quad"]
    np.testing.assert_array_equal(mesh.cells[0].data, quads_of(blocks))
    normals = polygon_normals(mesh.points, mesh.cells[0].data)
    assert np.all(np.einsum("ij,ij->i", normals, expected_cell_normals(blocks)) > 0.9)


def test_vtu_cells_carry_their_block_number(tmp_path, blocks):
    path = tmp_path / "grid.vtu"
    ng.write(path, blocks)
    block = read_meshio(path).cell_data["block"][0]
    np.testing.assert_array_equal(block, np.repeat([1, 2], [24, 24]))


@pytest.mark.parametrize("encoding", ["binary", "ascii"])
def test_gmsh_reads_each_block_as_a_named_surface_of_quads(tmp_path, blocks, encoding):
    gmsh = pytest.importorskip("gmsh")
    path = tmp_path / "grid.msh"
    ng.write(path, blocks, encoding=encoding)
    assert path.read_bytes().startswith(b"$MeshFormat\n4.1 ")
    gmsh.initialize(["", "-v", "0"])
    try:
        gmsh.open(str(path))
        tags, coords, _ = gmsh.model.mesh.getNodes()
        position = dict(zip(tags.tolist(), coords.reshape(-1, 3)))
        np.testing.assert_allclose(np.array([position[t] for t in sorted(position)]),
                                   all_points(blocks), rtol=0, atol=DOUBLE)
        surfaces = gmsh.model.getEntities(2)
        assert len(surfaces) == 2
        for (dim, tag), block in zip(surfaces, blocks):
            types, _, nodes = gmsh.model.mesh.getElements(dim, tag)
            assert list(types) == [3]  # 4-node quadrangles
            quads = nodes[0].reshape(-1, 4)
            ni, nj = block.shape
            assert len(quads) == (ni - 1) * (nj - 1)
            corners = np.array([[position[t] for t in q] for q in quads.tolist()])
            normals = np.cross(corners[:, 2] - corners[:, 0], corners[:, 3] - corners[:, 1])
            expected = cell_normals(block.points).reshape(-1, 3)
            assert np.all(np.einsum("ij,ij->i", normals, expected) > 0)
            groups = gmsh.model.getPhysicalGroupsForEntity(dim, tag)
            assert [gmsh.model.getPhysicalName(2, g) for g in groups] == [block.name]
    finally:
        gmsh.finalize()


def test_single_array_writes_one_block(tmp_path):
    path = tmp_path / "one.vtu"
    ng.write(path, curved_grid(7, 5))
    assert len(read_meshio(path).cells[0].data) == 24


def test_repeated_names_become_distinct_gmsh_groups(tmp_path):
    gmsh = pytest.importorskip("gmsh")
    path = tmp_path / "grid.msh"
    ng.write(path, [SurfaceGrid(curved_grid(3, 3, k), name="face") for k in range(3)])
    gmsh.initialize(["", "-v", "0"])
    try:
        gmsh.open(str(path))
        names = [gmsh.model.getPhysicalName(d, t) for d, t in gmsh.model.getPhysicalGroups()]
    finally:
        gmsh.finalize()
    assert names == ["face", "face_2", "face_3"]
