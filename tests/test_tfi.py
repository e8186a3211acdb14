import numpy as np
import pytest

from nurbsgrid.tfi import soni_blending, tfi


def square_sides(g1, g2, h1, h2):
    jmin = np.stack([g1, np.zeros_like(g1)], -1)
    jmax = np.stack([g2, np.ones_like(g2)], -1)
    imin = np.stack([np.zeros_like(h1), h1], -1)
    imax = np.stack([np.ones_like(h2), h2], -1)
    return imin, imax, jmin, jmax


def test_soni_tfi_of_a_square_puts_points_where_lines_between_opposite_sides_cross():
    g1 = np.linspace(0, 1, 9) ** 1.5
    g2 = np.linspace(0, 1, 9) ** 0.8
    h1 = np.sin(np.linspace(0, np.pi / 2, 7))
    h2 = np.linspace(0, 1, 7) ** 2
    w = tfi(*square_sides(g1, g2, h1, h2), g1, g2, h1, h2)
    # point (l, m) lies on the line (g1[l], 0)-(g2[l], 1) and on (0, h1[m])-(1, h2[m])
    u, v = w[..., 0], w[..., 1]
    np.testing.assert_allclose(u, g1[:, None] + v * (g2 - g1)[:, None], atol=1e-14)
    np.testing.assert_allclose(v, h1[None, :] + u * (h2 - h1)[None, :], atol=1e-14)


def test_tfi_reproduces_a_bilinear_map_exactly():
    c = np.array([[0.1, 0.2], [1.3, 0.0], [0.0, 1.1], [1.5, 1.6]])
    g = np.linspace(0, 1, 6)
    h = np.linspace(0, 1, 5)
    S, T = np.meshgrid(g, h, indexing="ij")
    f = ((1 - S) * (1 - T))[..., None] * c[0] + (S * (1 - T))[..., None] * c[1] + ((1 - S) * T)[..., None] * c[2] + (S * T)[..., None] * c[3]
    w = tfi(f[0], f[-1], f[:, 0], f[:, -1], g, g, h, h)
    np.testing.assert_allclose(w, f, atol=1e-14)


def test_blending_meets_the_boundary_conditions():
    g1, g2 = np.linspace(0, 1, 5) ** 2, np.linspace(0, 1, 5)
    h1, h2 = np.linspace(0, 1, 4), np.linspace(0, 1, 4) ** 3
    xi, eta = soni_blending(g1, g2, h1, h2)
    np.testing.assert_allclose(eta[:, 0], 0, atol=1e-15)
    np.testing.assert_allclose(eta[:, -1], 1, atol=1e-15)
    np.testing.assert_allclose(xi[0, :], 0, atol=1e-15)
    np.testing.assert_allclose(xi[-1, :], 1, atol=1e-15)
    np.testing.assert_allclose(xi[:, 0], g1, atol=1e-15)
    np.testing.assert_allclose(eta[-1, :], h2, atol=1e-15)


@pytest.mark.parametrize("k", [2, 3])
def test_tfi_keeps_the_sides(k):
    rng = np.random.default_rng(0)
    jmin, jmax = rng.random((7, k)), rng.random((7, k))
    imin, imax = rng.random((5, k)), rng.random((5, k))
    imin[0], imin[-1], imax[0], imax[-1] = jmin[0], jmax[0], jmin[-1], jmax[-1]
    g, h = np.linspace(0, 1, 7), np.linspace(0, 1, 5)
    w = tfi(imin, imax, jmin, jmax, g, g, h, h)
    np.testing.assert_array_equal(w[0], imin)
    np.testing.assert_array_equal(w[:, -1], jmax)
