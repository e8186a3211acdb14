"""Test grids and checks shared by the format tests (tests/test_io_*.py).

The grids are curved and not square (7 x 5 and 4 x 9), so that a transposed or
mis-ordered read cannot pass; their orientation d/di x d/dj is known.
"""

from __future__ import annotations

import numpy as np

from nurbsgrid.grid import SurfaceGrid

DOUBLE = 1e-12
SINGLE = 1e-6


def curved_grid(ni: int, nj: int, offset: float = 0.0) -> np.ndarray:
    """(ni, nj, 3) points of a doubly curved patch, no two points alike."""
    u = np.linspace(0.0, 1.0, ni)[:, None]
    v = np.linspace(0.0, 1.0, nj)[None, :]
    x = np.cos(1.7 * u + 0.3 * v) * (1.0 + v) + offset
    y = np.sin(1.7 * u) * (1.0 + 0.5 * v**2) - 0.2 * offset
    z = 1.5 * v + 0.1 * u * u + 0.05 * u * v + offset
    return np.stack(np.broadcast_arrays(x, y, z), axis=-1)


def two_blocks() -> list[SurfaceGrid]:
    """A 7 x 5 block "wing" and a 4 x 9 block "flap"."""
    return [
        SurfaceGrid(curved_grid(7, 5), name="wing"),
        SurfaceGrid(curved_grid(4, 9, offset=3.0), name="flap"),
    ]


def vtk_order(points: np.ndarray) -> np.ndarray:
    """(ni, nj, 3) -> (ni*nj, 3) with i varying fastest, as VTK stores points."""
    return points.transpose(1, 0, 2).reshape(-1, 3)


def cell_normals(points: np.ndarray) -> np.ndarray:
    """(ni-1, nj-1, 3) unit normals of the grid cells, by their diagonals."""
    d1 = points[1:, 1:] - points[:-1, :-1]
    d2 = points[:-1, 1:] - points[1:, :-1]
    n = np.cross(d1, d2)
    return n / np.linalg.norm(n, axis=-1, keepdims=True)


def polygon_normals(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """(m, 3) unit normals of triangles or quads (Newell's method)."""
    p = vertices[faces]
    q = np.roll(p, -1, axis=1)
    n = np.cross(p, q).sum(axis=1)
    return n / np.linalg.norm(n, axis=-1, keepdims=True)
