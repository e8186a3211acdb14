import numpy as np
import pytest
from scipy.interpolate import Akima1DInterpolator, CubicSpline

from nurbsgrid.patches import _arc, _index_derivative, evaluate, hermite_data

from backgrounds import sphere_patch


@pytest.mark.parametrize("n", [2, 3, 4, 5, 9, 40])
def test_batched_not_a_knot_slopes_match_scipy_cubic_spline(n):
    rng = np.random.default_rng(n)
    p = np.cumsum(rng.random((n, 6, 3)) + 0.05, axis=0)  # lines with uneven spacing
    f = rng.normal(size=(n, 6, 2))
    d = _index_derivative(f, _arc(p, 0), 0, "cubic", "average", False)
    for line in range(6):
        e = np.linalg.norm(np.diff(p[:, line], axis=0), axis=1)
        E = np.concatenate([[0], np.cumsum(e)])
        ref = CubicSpline(E, f[:, line], axis=0)(E, 1)
        scale = np.concatenate([[e[0]], 0.5 * (e[:-1] + e[1:]), [e[-1]]]) if n > 2 else np.array([e[0], e[0]])
        np.testing.assert_allclose(d[:, line], ref * scale[:, None], rtol=1e-10, atol=1e-12)


def test_akima_and_eq18_derivatives_follow_scipy():
    p = sphere_patch(11, 4, cluster=2.0)
    f = p
    d = _index_derivative(f, _arc(p, 0), 0, "akima", "spline", False)
    i = np.arange(11.0)
    line = p[:, 2]
    E = np.concatenate([[0], np.cumsum(np.linalg.norm(np.diff(line, axis=0), axis=1))])
    ref = Akima1DInterpolator(E, line, axis=0)(E, 1) * Akima1DInterpolator(i, E)(i, 1)[:, None]
    np.testing.assert_allclose(d[:, 2], ref, rtol=1e-12)


def test_bicubic_patch_interpolates_corners_and_corner_derivatives():
    p = sphere_patch(6, 5, cluster=1.4)
    D = hermite_data(p, p, "cubic")
    i, j = np.array([2, 2, 2]), np.array([1, 1, 1])
    at = evaluate(D, i, j, np.array([0.0, 1.0, 1.0]), np.array([0.0, 0.0, 1.0]), "bicubic")
    np.testing.assert_allclose(at, [p[2, 1], p[3, 1], p[3, 2]], atol=1e-14)
    h = 1e-6
    ds = (evaluate(D, i[:1], j[:1], np.array([h]), np.array([0.0]), "bicubic") - at[:1]) / h
    np.testing.assert_allclose(ds[0], D[2, 1, 1], rtol=1e-4, atol=1e-8)


def test_bilinear_patch_is_eq13():
    p = sphere_patch(4, 4)
    s, t = np.array([0.3]), np.array([0.8])
    r = evaluate(p, np.array([1]), np.array([2]), s, t, "bilinear")[0]
    expect = 0.7 * 0.2 * p[1, 2] + 0.3 * 0.2 * p[2, 2] + 0.7 * 0.8 * p[1, 3] + 0.3 * 0.8 * p[2, 3]
    np.testing.assert_allclose(r, expect, atol=1e-15)


@pytest.mark.parametrize("n", [2, 3, 4, 7, 30])
def test_batched_pchip_slopes_match_scipy_pchip(n):
    from scipy.interpolate import PchipInterpolator

    rng = np.random.default_rng(10 + n)
    p = np.cumsum(rng.random((n, 5, 3)) + 0.05, axis=0)
    f = np.cumsum(rng.normal(size=(n, 5, 2)), axis=0)  # rises and falls: flat slopes too
    f[1:3, 0] = f[1, 0]  # a repeated value
    d = _index_derivative(f, _arc(p, 0), 0, "pchip", "average", False)
    for line in range(5):
        e = np.linalg.norm(np.diff(p[:, line], axis=0), axis=1)
        E = np.concatenate([[0], np.cumsum(e)])
        ref = PchipInterpolator(E, f[:, line], axis=0)(E, 1)
        scale = np.concatenate([[e[0]], 0.5 * (e[:-1] + e[1:]), [e[-1]]]) if n > 2 else np.array([e[0], e[0]])
        np.testing.assert_allclose(d[:, line], ref * scale[:, None], rtol=1e-10, atol=1e-12)


def test_pchip_patches_keep_a_monotone_field_monotone_where_splines_overshoot():
    # a native parameter that jumps over one background interval (a near-collapsed strip)
    x = np.linspace(0, 1, 9)
    p = np.stack([*np.meshgrid(x, np.linspace(0, 1, 3), indexing="ij"), np.zeros((9, 3))], -1)
    u = (x + (x > 0.45))[:, None] * np.ones((1, 3))
    field = np.stack([u, np.zeros_like(u)], -1)
    s = np.linspace(0, 1, 50)
    for method, monotone in (("cubic", False), ("pchip", True)):
        D = hermite_data(field, p, method)
        vals = np.concatenate([evaluate(D, np.full(50, i), np.zeros(50, int), s, np.zeros(50), "bicubic")[:, 0] for i in range(8)])
        assert (np.all(np.diff(vals) >= -1e-12)) == monotone, method
