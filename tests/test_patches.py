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


@pytest.mark.parametrize("periodic", [False, True])
def test_spline_slopes_are_scipy_cubic_spline_bit_for_bit(periodic):
    from nurbsgrid.patches import _spline_slopes

    rng = np.random.default_rng(7 if periodic else 8)
    for trial in range(60):
        n, lines, k = int(rng.integers(4, 60)), int(rng.integers(1, 6)), int(rng.integers(1, 4))
        if periodic:
            x = np.concatenate([np.zeros((1, lines)), np.cumsum(rng.random((n - 1, lines)) ** 3 + 1e-3, axis=0)])
        else:
            x = np.broadcast_to(np.arange(n, dtype=float)[:, None], (n, lines))
        y = rng.normal(size=(n, lines, k)) * 10.0 ** float(rng.integers(-6, 6))
        y[:, 0, 0] = 2.5  # a constant: zero slopes (their sign too)
        if periodic:
            y[-1] = y[0]
        got, ok = _spline_slopes(x, y, periodic)
        assert ok.all()
        for line in range(lines):
            bc = "periodic" if periodic else "not-a-knot"
            ref = CubicSpline(x[:, line], y[:, line], axis=0, bc_type=bc)(x[:, line], 1)
            assert got[:, line].tobytes() == ref.tobytes()


def test_spline_slopes_leave_to_scipy_what_it_refuses():
    from nurbsgrid.patches import _spline_slopes

    x = np.cumsum(np.ones((6, 3)), axis=0) - 1.0
    x[3, 1] = x[2, 1]  # not increasing
    y = np.ones((6, 3, 2))
    y[2, 2, 0] = np.nan
    _, ok = _spline_slopes(x, y, True)
    assert ok.tolist() == [True, False, False]


def test_closed_and_pole_lines_take_scipy_cubic_spline_slopes():
    rng = np.random.default_rng(11)
    p = sphere_patch(12, 9, cluster=1.6)
    p[:, 0] = p[0, 0]  # a pole: the i-line j = 0 does not advance
    p[-1] = p[0]  # closed along i
    f = p + 0.01 * rng.normal(size=p.shape)
    f[-1] = f[0]
    checked = 0
    for axis, periodic in ((0, True), (0, False)):
        arc = _arc(p, axis)
        d = _index_derivative(f, arc, axis, "cubic", "average", periodic)
        e, advancing, x = arc
        g, dg = np.moveaxis(f, axis, 0), np.moveaxis(d, axis, 0)
        index = np.arange(g.shape[0], dtype=float)
        for line in range(g.shape[1]):
            if not advancing[line]:
                ref = CubicSpline(index, g[:, line], axis=0)(index, 1)
            elif periodic:
                ref = CubicSpline(x[:, line], g[:, line], axis=0, bc_type="periodic")(x[:, line], 1)
                ref = ref * np.concatenate([[0.5 * (e[0, line] + e[-1, line])], 0.5 * (e[:-1, line] + e[1:, line]),
                                            [0.5 * (e[0, line] + e[-1, line])]])[:, None]  # fmt: skip
            else:
                continue
            assert dg[:, line].tobytes() == ref.tobytes()
            checked += 1
    assert checked == 2 * 1 + (9 - 1)  # the pole line twice, the closed lines once


@pytest.mark.parametrize("derivatives", ["cubic", "pchip", "central", "akima"])
def test_j_derivative_and_twist_of_one_pass_are_those_of_two(derivatives):
    from nurbsgrid.patches import _arc, _index_derivative

    p = sphere_patch(14, 11, cluster=1.7)
    p[:, 0] = p[0, 0]  # a pole along j = 0: its i-line does not advance
    for field in (p, p[..., :2] * 3.0 + 1.0):
        d = hermite_data(field, p, derivatives)
        arc = _arc(p, 1)
        fi = _index_derivative(field, _arc(p, 0), 0, derivatives, "average", False)
        fj = _index_derivative(field, arc, 1, derivatives, "average", False)
        twist = _index_derivative(fi, arc, 1, derivatives, "average", False)
        for got, expected in ((d[:, :, 1], fi), (d[:, :, 2], fj), (d[:, :, 3], twist)):
            assert got.tobytes() == np.ascontiguousarray(expected).tobytes()
