"""Background grids with known answers, shared by the core tests."""

from __future__ import annotations

import numpy as np


def plane(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """(ni, nj, 3) points of the plane z = 0 at x[i, j], y[i, j]."""
    return np.stack([x, y, np.zeros_like(x)], axis=-1)


def spacing_jumps(ni: int = 31, nj: int = 25) -> np.ndarray:
    """A 2 x 1 planar rectangle whose Cartesian spacing jumps (the paper's case 2)."""
    a = np.concatenate([np.linspace(0.0, 0.3, ni // 2, endpoint=False), np.linspace(0.3, 2.0, ni - ni // 2)])
    b = np.concatenate([np.linspace(0.0, 0.7, nj - nj // 3, endpoint=False), np.linspace(0.7, 1.0, nj // 3)])
    x, y = np.meshgrid(a, b, indexing="ij")
    return plane(x, y)


def angle_jumps(ni: int = 31, nj: int = 25) -> np.ndarray:
    """A 2 x 1 planar rectangle whose j-lines are straight but tilt by a shear that
    changes abruptly across i (the angle between grid lines jumps; the paper's case 3).
    i-lines are horizontal, spanning the full width with non-uniform spacing."""
    s = np.linspace(0.0, 1.0, ni)
    bottom = 2.0 * s**1.3
    shear = 0.25 * np.clip(1.0 - np.abs(s - 0.5) / 0.25, 0.0, None)  # a hat: kinks at 0.25, 0.5, 0.75
    top = bottom + shear
    y = np.linspace(0.0, 1.0, nj) ** 1.4
    x = bottom[:, None] + (top - bottom)[:, None] * y[None, :]
    return plane(x, np.broadcast_to(y, x.shape).copy())


def sphere_patch(ni: int, nj: int, radius: float = 2.0, cluster: float = 1.0) -> np.ndarray:
    """A latitude-longitude patch of a sphere, spacing clustered by ``cluster``."""
    a = np.linspace(0.0, 1.0, ni) ** cluster
    b = np.linspace(0.0, 1.0, nj) ** cluster
    lon, lat = np.meshgrid(-0.9 + 1.8 * a, -0.7 + 1.4 * b, indexing="ij")
    return radius * np.stack([np.cos(lat) * np.cos(lon), np.cos(lat) * np.sin(lon), np.sin(lat)], axis=-1)


def cylinder_patch(ni: int, nj: int, radius: float = 1.5) -> np.ndarray:
    """Half a cylinder, axis z, with non-uniform spacing around."""
    th = np.pi * np.linspace(0.0, 1.0, ni) ** 1.2
    z = np.linspace(0.0, 3.0, nj)
    T, Z = np.meshgrid(th, z, indexing="ij")
    return np.stack([radius * np.cos(T), radius * np.sin(T), Z], axis=-1)


class SphereDistance:
    """Distance to a sphere centred at the origin."""

    def __init__(self, radius: float) -> None:
        self.radius = radius

    def distance(self, points: np.ndarray) -> np.ndarray:
        return np.abs(np.linalg.norm(points, axis=-1) - self.radius)


def folded_back_across_a_collapsed_row(n: int = 5) -> np.ndarray:
    """A planar grid that rises along j, runs one row of cells of zero area along the
    line y = 2 (two coincident j-lines) and comes back over itself: the cells on the two
    sides of the collapsed row (m = 1 and m = 3) have opposite orientation and overlap."""
    x, y = np.meshgrid(np.linspace(0.0, 4.0, n), [0.0, 1.0, 2.0, 2.0, 1.0, 0.0], indexing="ij")
    return plane(x, y)


def bow_tie(n: int = 5) -> np.ndarray:
    """A planar grid whose middle row of cells collapses to the line y = 0 (its two
    j-lines lie on it, one of them reversed): the cells below it are counter-clockwise,
    those above clockwise, like the two halves of a bow tie."""
    x = np.linspace(0.0, 4.0, n)
    lines = [(x, -2.0), (x, -1.0), (x, 0.0), (x[::-1], 0.0), (x[::-1], 1.0), (x[::-1], 2.0)]
    return np.stack([np.column_stack([a, np.full(n, b), np.zeros(n)]) for a, b in lines], axis=1)


def disc_through_its_centre(ni: int = 9, nj: int = 7) -> np.ndarray:
    """A planar disc gridded by diameters: the middle j-line is a pole (all its points at
    the centre), the cells around it triangles; orientation reverses across the pole,
    which is no fold (the two halves do not overlap)."""
    th = np.linspace(0.0, np.pi, ni)
    r = np.linspace(-1.0, 1.0, nj)
    T, R = np.meshgrid(th, r, indexing="ij")
    return plane(R * np.cos(T), R * np.sin(T))


def knife_root(nl: int = 41, nm: int = 11, thickness: float = 0.2, exponent: float = 0.5,
               root: float = 0.0) -> np.ndarray:
    """A wing of unit chord and span 2 whose elliptic sections, run from the trailing
    edge over the upper side to the leading edge and back under it (i), thin as
    ``root + thickness * (y / 2) ** exponent`` towards the root y = 0 (j): with ``root``
    0, the root section collapses to its chord, and the line j = 0 runs out to the
    leading edge (i = (nl - 1) / 2 for an odd nl) and back along itself."""
    phi = np.linspace(0.0, 2.0 * np.pi, nl)
    h = np.linspace(0.0, 1.0, nm)
    t = root + thickness * h**exponent
    x = np.broadcast_to((0.5 * (1.0 + np.cos(phi)))[:, None], (nl, nm))
    y = np.broadcast_to(2.0 * h[None, :], (nl, nm))
    z = 0.5 * np.sin(phi)[:, None] * t[None, :]
    return np.stack([x, y, z], axis=-1)
