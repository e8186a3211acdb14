import numpy as np
import pytest

import nurbsgrid as ng
from nurbsgrid.errors import FoldedGridError
from nurbsgrid.parameter_space import SPACES, check_unfolded

from backgrounds import angle_jumps, plane, sphere_patch, spacing_jumps


def straight_line_grid(ni=13, nj=9):
    """A quadrilateral of straight grid lines (a bilinear map), spacing non-uniform."""
    s = np.linspace(0, 1, ni) ** 1.7
    t = np.linspace(0, 1, nj) ** 0.6
    S, T = np.meshgrid(s, t, indexing="ij")
    c = np.array([[0.0, 0.0, 0.0], [3.0, 0.2, 0.5], [0.4, 2.0, 1.0], [3.5, 2.5, 0.0]])
    return ((1 - S) * (1 - T))[..., None] * c[0] + (S * (1 - T))[..., None] * c[1] + ((1 - S) * T)[..., None] * c[2] + (S * T)[..., None] * c[3]


def test_foley_equals_arclength_on_straight_lines():
    p = straight_line_grid()
    Ua, Va = ng.parameterize(p, "arclength")
    Uf, Vf = ng.parameterize(p, "foley")
    np.testing.assert_allclose(Uf, Ua, atol=1e-14)
    np.testing.assert_allclose(Vf, Va, atol=1e-14)


def test_foley_differs_from_arclength_where_lines_turn():
    p = sphere_patch(15, 11, cluster=1.5)
    Ua, _ = ng.parameterize(p, "arclength")
    Uf, _ = ng.parameterize(p, "foley")
    # deflection at interior points re-weights segments unequally only where the
    # turning or the spacing varies along a line
    p2 = spacing_jumps().copy()
    p2[..., 2] = np.abs(p2[..., 0] - 1.0)  # a ridge: lines turn at x = 1
    Ua2, _ = ng.parameterize(p2, "arclength")
    Uf2, _ = ng.parameterize(p2, "foley")
    assert np.abs(Uf2 - Ua2).max() > 1e-3


@pytest.mark.parametrize("method", SPACES)
@pytest.mark.parametrize("maker", [straight_line_grid, spacing_jumps, angle_jumps, lambda: sphere_patch(17, 12, cluster=2)])
def test_every_space_runs_0_to_1_and_is_monotone_on_every_line(method, maker):
    U, V = ng.parameterize(maker(), method)
    assert U.dtype == np.float64 and V.shape == U.shape
    np.testing.assert_array_equal(U[0, :], 0.0)
    np.testing.assert_array_equal(U[-1, :], 1.0)
    np.testing.assert_array_equal(V[:, 0], 0.0)
    np.testing.assert_array_equal(V[:, -1], 1.0)
    assert (np.diff(U, axis=0) > 0).all()
    assert (np.diff(V, axis=1) > 0).all()
    check_unfolded(U, V)


def test_arclength_is_normalized_chord_length():
    p = spacing_jumps()
    U, V = ng.parameterize(p, "arclength")
    x = p[:, 0, 0]
    np.testing.assert_allclose(U[:, 3], (x - x[0]) / (x[-1] - x[0]), atol=1e-15)


def test_centripetal_is_normalized_cumulative_root_of_chord():
    p = spacing_jumps()
    U, _ = ng.parameterize(p, "centripetal")
    r = np.concatenate([[0], np.cumsum(np.sqrt(np.diff(p[:, 0, 0])))])
    np.testing.assert_allclose(U[:, 0], r / r[-1], atol=1e-15)


def test_uniform_is_the_index():
    U, V = ng.parameterize(sphere_patch(7, 5), "uniform")
    np.testing.assert_allclose(U[:, 2], np.linspace(0, 1, 7), atol=1e-15)
    np.testing.assert_allclose(V[4], np.linspace(0, 1, 5), atol=1e-15)


@pytest.mark.parametrize("method", SPACES)
def test_a_pole_line_gets_the_uniform_parameterization(method):
    p = sphere_patch(9, 7)
    p[:, -1] = p[0, -1]  # the side j = nj-1 collapses to one point
    U, V = ng.parameterize(p, method)
    np.testing.assert_allclose(U[:, -1], np.linspace(0, 1, 9), atol=1e-15)
    assert np.isfinite(U).all() and np.isfinite(V).all()


def test_foley_by_hand_on_one_line():
    # points of one line: a right-angle turn at point 1, straight at point 2
    line = np.array([[0, 0, 0], [1, 0, 0], [1, 2, 0], [1, 3, 0]], float)
    p = np.stack([line, line + [0, 0, 1]], axis=1)  # (4, 2, 3)
    U, _ = ng.parameterize(p, "foley")
    e = np.array([1.0, 2.0, 1.0])
    th = np.array([0.0, np.pi / 2, 0.0, 0.0])  # deflection min(pi - theta, pi/2) per point
    d = [
        1.5 * e[0] * (2 / 3 + th[1] * e[1] / (e[0] + e[1])),
        1.5 * e[1] * (2 / 3 + th[1] * e[0] / (e[0] + e[1]) + th[2] * e[2] / (e[1] + e[2])),
        1.5 * e[2] * (2 / 3 + th[2] * e[1] / (e[1] + e[2])),
    ]
    expect = np.concatenate([[0], np.cumsum(d)]) / np.sum(d)
    np.testing.assert_allclose(U[:, 0], expect, atol=1e-15)


def test_folded_parameter_space_is_reported():
    x, y = np.meshgrid(np.linspace(0, 1, 6), np.linspace(0, 1, 5), indexing="ij")
    crumpled = plane(x, y) + np.random.default_rng(0).normal(scale=0.5, size=(6, 5, 3))
    with pytest.raises(ng.FoldedParameterSpaceError, match=r"1 of 20 patches fold over, the first at patch \(i, j\) = \(2, 2\)"):
        check_unfolded(*ng.parameterize(crumpled, "arclength"))
    with pytest.raises(ng.FoldedParameterSpaceError):
        ng.generate(ng.BackgroundGrid(crumpled), (9, 9))
    check_unfolded(*ng.parameterize(crumpled, "uniform"))  # the index space never folds


def test_a_concave_patch_is_not_a_fold_and_its_points_are_located():
    from nurbsgrid.locate import locate

    x, y = np.meshgrid(np.linspace(0, 1, 6), np.linspace(0, 1, 5), indexing="ij")
    p = plane(x, y)
    p[1, 2, 2] = 3.0  # a spike: its two lines detour, patches (1, 1) and (1, 2) turn concave
    U, V = ng.parameterize(p, "arclength")
    reflex = check_unfolded(U, V)
    assert (reflex >= 0).sum() == 2 and reflex[1, 1] >= 0
    w = np.stack(np.meshgrid(np.linspace(0, 1, 61), np.linspace(0, 1, 61), indexing="ij"), -1)
    loc = locate(U, V, w)
    assert loc.found.all()
    i, j, s, t = loc.i, loc.j, loc.s, loc.t
    back = [(1 - s) * (1 - t) * F[i, j] + s * (1 - t) * F[i + 1, j] + (1 - s) * t * F[i, j + 1] + s * t * F[i + 1, j + 1] for F in (U, V)]
    np.testing.assert_allclose(np.stack(back, -1), w, atol=1e-12)
    assert ((s >= 0) & (s <= 1) & (t >= 0) & (t <= 1)).all()
    # and the pipeline runs on it: every point located; the bicubic patches over a spike 15
    # times taller than its cells are wide fold, which generate says (folds="mark" returns them)
    with pytest.raises(FoldedGridError) as raised:
        ng.generate(ng.BackgroundGrid(p), (21, 17))
    g = ng.generate(ng.BackgroundGrid(p), (21, 17), folds="mark")
    assert g.stats.failures == 0
    assert sorted(map(tuple, np.argwhere(g.folded).tolist())) == sorted(raised.value.cells)


def test_a_patch_collapsed_to_a_triangle_is_not_a_fold():
    x, y = np.meshgrid(np.linspace(0, 1, 6), np.linspace(0, 1, 5), indexing="ij")
    p = plane(x, y)
    p[0, 1] = p[0, 0]  # two coincident points at a corner: patch (0, 0) is a triangle
    U, V = ng.parameterize(p, "arclength")
    assert (check_unfolded(U, V) == -1).all()
    g = ng.generate(ng.BackgroundGrid(p), (11, 9), interpolation="bilinear")
    assert g.stats.failures == 0


@pytest.mark.parametrize(
    "points, match",
    [
        (np.zeros((4, 4)), r"shape \(ni, nj, 3\)"),
        (np.zeros((4, 4, 2)), r"shape \(ni, nj, 3\)"),
        (np.zeros((1, 4, 3)), "at least 2"),
        ("abc", "not an array of numbers"),
    ],
)
def test_bad_points_raise_input_error(points, match):
    with pytest.raises(ng.InputError, match=match):
        ng.parameterize(points, "arclength")


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_nan_or_inf_is_named_with_its_index(bad):
    p = sphere_patch(5, 5)
    p[3, 1, 2] = bad
    with pytest.raises(ng.InputError, match=r"\(i, j\) = \(3, 1\)"):
        ng.parameterize(p, "foley")


def test_unknown_method_names_the_allowed_ones():
    with pytest.raises(ng.OptionError, match="'chordal'.*'arclength'"):
        ng.parameterize(sphere_patch(4, 4), "chordal")
