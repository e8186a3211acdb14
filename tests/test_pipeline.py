import numpy as np
import pytest

import nurbsgrid as ng
from nurbsgrid.pipeline import Mapper

from backgrounds import SphereDistance, angle_jumps, cylinder_patch, knife_root, plane, sphere_patch, spacing_jumps


def uniform_cartesian(points, shape):
    """The uniform Cartesian grid over the bounding rectangle of a planar background."""
    lo, hi = points[..., :2].reshape(-1, 2).min(0), points[..., :2].reshape(-1, 2).max(0)
    x, y = np.meshgrid(np.linspace(lo[0], hi[0], shape[0]), np.linspace(lo[1], hi[1], shape[1]), indexing="ij")
    return plane(x, y), float(np.linalg.norm(hi - lo))


@pytest.mark.parametrize("maker", [spacing_jumps, angle_jumps], ids=["spacing", "angle"])
def test_arclength_space_reproduces_the_uniform_grid_where_the_uniform_space_does_not(maker):
    bg = ng.BackgroundGrid(maker())
    shape = (37, 23)
    target, size = uniform_cartesian(bg.points, shape)
    dev = {}
    for space in ("arclength", "foley", "centripetal", "uniform"):
        g = ng.generate(bg, shape, space=space, edge_measure="parameter", interpolation="bilinear")
        dev[space] = np.abs(g.points - target).max() / size
    assert dev["arclength"] < 1e-9
    assert dev["uniform"] > 0.05
    assert dev["centripetal"] > 0.01


@pytest.mark.parametrize("maker", [spacing_jumps, angle_jumps], ids=["spacing", "angle"])
def test_bicubic_patches_keep_the_arclength_space_far_closer_to_uniform_than_the_uniform_space(maker):
    # the paper's backward mapping locates (s, t) with the bilinear eq. 12 and then
    # evaluates a cubic patch in (s, t): at a spacing jump the two disagree slightly
    bg = ng.BackgroundGrid(maker())
    target, size = uniform_cartesian(bg.points, (37, 23))
    dev = {}
    for space in ("arclength", "uniform"):
        g = ng.generate(bg, (37, 23), space=space, edge_measure="parameter", interpolation="bicubic")
        dev[space] = np.abs(g.points - target).max() / size
    assert dev["arclength"] < 0.01
    assert dev["arclength"] * 10 < dev["uniform"]


def test_uniform_space_at_the_background_resolution_returns_the_background():
    p = sphere_patch(23, 17, cluster=1.7)
    g = ng.generate(ng.BackgroundGrid(p), (23, 17), space="uniform", edge_measure="parameter", interpolation="bilinear")
    np.testing.assert_allclose(g.points, p, atol=1e-12)


@pytest.mark.parametrize("derivatives", ["central", "cubic", "akima"])
def test_bicubic_is_at_least_5x_closer_to_a_sphere_than_bilinear(derivatives):
    radius = 2.0
    bg = ng.BackgroundGrid(sphere_patch(9, 7, radius=radius, cluster=1.3))
    d = {}
    for interpolation in ("bilinear", "bicubic"):
        g = ng.generate(bg, (61, 47), interpolation=interpolation, derivatives=derivatives)
        d[interpolation] = SphereDistance(radius).distance(g.points).max()
    assert d["bicubic"] * 5 <= d["bilinear"], d


def test_bicubic_is_at_least_5x_closer_to_a_cylinder_than_bilinear():
    bg = ng.BackgroundGrid(cylinder_patch(9, 4))
    err = {}
    for interpolation in ("bilinear", "bicubic"):
        g = ng.generate(bg, (51, 11), interpolation=interpolation)
        r = np.hypot(g.points[..., 0], g.points[..., 1])
        err[interpolation] = np.abs(r - 1.5).max()
    assert err["bicubic"] * 5 <= err["bilinear"], err


@pytest.mark.parametrize("scale", ["average", "spline"])
def test_akima_does_not_overshoot_a_slope_discontinuity_where_the_cubic_spline_does(scale):
    # a roof z = |x - 1|: planar pieces meeting at a ridge on a background line
    x, y = np.meshgrid(np.linspace(0, 2, 11), np.linspace(0, 1, 4), indexing="ij")
    p = plane(x, y)
    p[..., 2] = np.abs(x - 1.0)
    bg = ng.BackgroundGrid(p)
    over = {}
    for derivatives in ("cubic", "akima"):
        g = ng.generate(bg, (81, 9), interpolation="bicubic", derivatives=derivatives, derivative_scale=scale)
        # the roof is convex and lies on its own planes: any point below is an undershoot
        # and any point away from the ridge's two patches must be on the plane exactly
        roof = np.abs(g.points[..., 0] - 1.0)
        over[derivatives] = np.abs(g.points[..., 2] - roof)[np.abs(g.points[..., 0] - 1) > 0.2].max()
    assert over["akima"] < 1e-12
    assert over["cubic"] > 1e-3


def test_eq18_scaling_differs_from_eq17_on_a_spacing_jump_and_both_stay_on_the_sphere():
    p = sphere_patch(13, 9, cluster=2.2)
    bg = ng.BackgroundGrid(p)
    a = ng.generate(bg, (41, 31), derivative_scale="average")
    b = ng.generate(bg, (41, 31), derivative_scale="spline")
    assert np.abs(a.points - b.points).max() > 1e-8
    for g in (a, b):
        assert SphereDistance(2.0).distance(g.points).max() < 2e-3


def test_search_on_a_smooth_grid_takes_at_most_2_5_patches_and_3_newton_iterations():
    bg = ng.BackgroundGrid(sphere_patch(41, 31, cluster=1.6))
    for shape in [(41, 31), (121, 97), (31, 21)]:
        for space in ("arclength", "centripetal", "foley", "uniform"):
            s = ng.generate(bg, shape, space=space).stats
            assert s.failures == 0
            assert s.patches <= 2.5, (shape, space, s)
            assert s.newton <= 3.0, (shape, space, s)
            assert s.points == shape[0] * shape[1]


def test_grid_sides_follow_the_background_boundary_by_arc_length():
    p = sphere_patch(21, 15, cluster=2.0)
    g = ng.generate(ng.BackgroundGrid(p), (31, 25), interpolation="bilinear")
    side = g.points[:, 0]
    d = np.linalg.norm(np.diff(side, axis=0), axis=1)
    # uniform by arc length along the polyline: equal chords up to the polyline's corners
    assert d.max() / d.min() < 1.02
    np.testing.assert_allclose(g.points[0, 0], p[0, 0], atol=1e-14)
    np.testing.assert_allclose(g.points[-1, -1], p[-1, -1], atol=1e-14)


def test_tanh_side_distribution_gives_the_requested_physical_first_interval():
    p = sphere_patch(41, 31)
    ds = 0.004
    dist = {"jmin": ng.Tanh(start=ds), "jmax": ng.Tanh(start=ds)}
    g = ng.generate(ng.BackgroundGrid(p), (41, 21), distribution=dist)
    first = np.linalg.norm(g.points[1, 0] - g.points[0, 0])
    assert abs(first / ds - 1) < 0.01


def test_collapsed_side_gives_a_grid_with_a_pole():
    p = sphere_patch(15, 11)
    p[:, -1] = p[7, -1]  # side j = nj-1 collapses to one point
    g = ng.generate(ng.BackgroundGrid(p), (21, 17), interpolation="bilinear")
    np.testing.assert_allclose(g.points[:, -1], np.broadcast_to(p[7, -1], (21, 3)), atol=1e-12)
    assert g.stats.failures == 0
    assert g.quality().folded == 0


def test_grid_carries_its_parameter_space_native_uv_and_name():
    p = sphere_patch(9, 8)
    uv = np.stack(np.meshgrid(np.linspace(0, 3, 9), np.linspace(-1, 1, 8), indexing="ij"), -1)
    g = ng.generate(ng.BackgroundGrid(p, uv=uv, name="cap"), (13, 11), interpolation="bilinear")
    assert g.name == "cap" and g.points.shape == (13, 11, 3) and g.uv.shape == (13, 11, 2)
    assert g.native_uv.shape == (13, 11, 2)
    np.testing.assert_allclose(g.native_uv[0, 0], uv[0, 0], atol=1e-14)
    np.testing.assert_allclose(g.uv[-1, -1], [1, 1], atol=1e-14)


class ExactSphere:
    """A sphere in longitude-latitude parameters, as an exact surface."""

    def __init__(self, radius):
        self.radius = radius

    def evaluate(self, uv):
        lon, lat = uv[..., 0], uv[..., 1]
        return self.radius * np.stack([np.cos(lat) * np.cos(lon), np.cos(lat) * np.sin(lon), np.sin(lat)], -1)

    def distance(self, points):
        return SphereDistance(self.radius).distance(points)


def test_exact_puts_points_on_the_true_surface():
    s = ExactSphere(2.0)
    lon, lat = np.meshgrid(np.linspace(-1, 1, 7), np.linspace(-0.6, 0.8, 6), indexing="ij")
    uv = np.stack([lon, lat], -1)
    bg = ng.BackgroundGrid(s.evaluate(uv), uv=uv, surface=s)
    g = ng.generate(bg, (31, 29), exact=True)
    q = g.quality()
    assert q.distance_max < 1e-14
    off = ng.generate(bg, (31, 29), exact=False).quality()
    assert off.distance_max > 1e-5


def test_exact_without_a_surface_is_an_input_error():
    with pytest.raises(ng.InputError, match="exact=True needs"):
        ng.generate(ng.BackgroundGrid(sphere_patch(5, 5)), (9, 9), exact=True)


@pytest.mark.parametrize(
    "kwargs, error, match",
    [
        ({"shape": (1, 5)}, ng.InputError, "at least 2"),
        ({"shape": (5,)}, ng.InputError, "two integers"),
        ({"shape": (5.5, 4)}, ng.InputError, "two integers"),
        ({"space": "chordal"}, ng.OptionError, "space='chordal'"),
        ({"edge_measure": "index"}, ng.OptionError, "edge_measure"),
        ({"interpolation": "quintic"}, ng.OptionError, "interpolation"),
        ({"derivatives": "spline"}, ng.OptionError, "derivatives"),
        ({"derivative_scale": "mean"}, ng.OptionError, "derivative_scale"),
        ({"exact": "yes"}, ng.InputError, "exact"),
        ({"distribution": {"north": ng.Uniform()}}, ng.InputError, "unknown sides"),
        ({"distribution": 3}, ng.InputError, "distribution must be"),
    ],
)
def test_bad_options_raise_nurbsgrid_errors_naming_the_problem(kwargs, error, match):
    bg = ng.BackgroundGrid(sphere_patch(5, 5))
    kwargs = {"shape": (9, 9), **kwargs}
    with pytest.raises(error, match=match):
        ng.generate(bg, **kwargs)
    assert issubclass(error, ng.GridError)


def test_background_rejects_bad_arrays():
    with pytest.raises(ng.InputError, match="shape"):
        ng.BackgroundGrid(np.zeros((4, 4, 2)))
    with pytest.raises(ng.InputError, match="uv has shape"):
        ng.BackgroundGrid(sphere_patch(4, 4), uv=np.zeros((4, 5, 2)))
    with pytest.raises(ng.InputError, match="NaN"):
        p = sphere_patch(4, 4)
        p[1, 1, 1] = np.nan
        ng.BackgroundGrid(p)
    with pytest.raises(ng.InputError, match="BackgroundGrid"):
        ng.generate(sphere_patch(4, 4), (5, 5))


def test_points_off_the_surface_are_reported_not_clamped():
    bg = ng.BackgroundGrid(sphere_patch(11, 9))
    m = Mapper(bg, ng.GridOptions(interpolation="bilinear"))
    w = np.array([[0.5, 0.5], [1.2, 0.5], [0.3, -0.01]])
    from nurbsgrid.locate import locate

    loc = locate(m.U, m.V, w)
    np.testing.assert_array_equal(loc.found, [True, False, False])
    assert loc.stats().failures == 2
    with pytest.raises(ng.OffSurfaceError, match="2 grid points"):
        m.locate(w)


@pytest.mark.parametrize("derivatives", ["cubic", "central"])
def test_a_periodic_background_is_as_accurate_at_its_seam_as_elsewhere(derivatives):
    th = np.linspace(0, 2 * np.pi, 13)
    T, Z = np.meshgrid(th, np.linspace(0, 1, 4), indexing="ij")
    p = np.stack([np.cos(T), np.sin(T), Z], -1)
    p[-1] = p[0]  # the seam: the last i-line is the first
    err = {}
    for periodic in (False, True):
        g = ng.generate(ng.BackgroundGrid(p, periodic=periodic), (97, 5), derivatives=derivatives)
        r = np.abs(np.hypot(g.points[..., 0], g.points[..., 1]) - 1)
        err[periodic] = r.max()
        np.testing.assert_allclose(g.points[0], g.points[-1], atol=1e-14)
    interior = np.abs(np.hypot(*ng.generate(ng.BackgroundGrid(p, periodic=True), (97, 5), derivatives=derivatives).points[24:73, :, :2].transpose(2, 0, 1)) - 1).max()
    assert err[True] < err[False]
    assert err[True] <= 1.05 * interior


def test_grids_print_as_a_short_summary_not_their_arrays():
    bg = ng.BackgroundGrid(sphere_patch(9, 7), name="cap")
    g = ng.generate(bg, (11, 5))
    assert repr(bg) == "BackgroundGrid('cap', 9x7)"
    assert repr(g).startswith("SurfaceGrid('cap', 11x5; 55 points: ") and len(repr(g)) < 200


def test_fine_backgrounds_locate_every_point_whatever_the_rounding_of_large_parameters():
    # patches of 1/400 of the space: Newton's residual stops at the rounding of
    # u ~ 1, not at a fraction of the patch size
    bg = ng.BackgroundGrid(sphere_patch(401, 401, cluster=1.3))
    g = ng.generate(bg, (61, 61), interpolation="bilinear")
    assert g.stats.failures == 0
    assert g.stats.newton <= 3


# --------------------------------------------------------------------------- honest results


def test_a_misspelled_option_names_the_allowed_ones():
    bg = ng.BackgroundGrid(plane(*np.meshgrid(np.linspace(0, 1, 9), np.linspace(0, 1, 9), indexing="ij")))
    with pytest.raises(ng.OptionError, match=r"'spaec'.*space, edge_measure"):
        ng.generate(bg, (5, 5), spaec="foley")


def test_a_request_over_max_points_is_refused_before_allocating():
    bg = ng.BackgroundGrid(plane(*np.meshgrid(np.linspace(0, 1, 9), np.linspace(0, 1, 9), indexing="ij")))
    with pytest.raises(ng.LimitError, match=r"10,000,000,081 points .* limit of 50,000,000"):
        ng.generate(bg, (100000, 100000))
    with pytest.raises(ng.LimitError, match="limit of 100"):
        ng.generate(bg, (5, 5), max_points=100)  # 25 + 81 points


def _bow_tie_background() -> ng.BackgroundGrid:
    from backgrounds import bow_tie

    return ng.BackgroundGrid(bow_tie(9))


def test_a_grid_on_a_background_that_doubles_back_is_refused_naming_its_cells():
    with pytest.raises(ng.FoldedGridError) as info:
        ng.generate(_bow_tie_background(), (9, 11))
    err = info.value
    assert err.cells and all(0 <= l < 8 and 0 <= m < 10 for l, m in err.cells)
    assert f"cells (l, m) ({err.cells[0][0]}, {err.cells[0][1]})" in str(err)
    # asked for anyway, the same grid comes back with those cells marked
    grid = ng.generate(_bow_tie_background(), (9, 11), folds="mark")
    assert grid.folded.shape == (8, 10)
    assert sorted(map(tuple, np.argwhere(grid.folded).tolist())) == sorted(err.cells)


def test_every_fold_quality_reports_is_refused_and_no_pole_is():
    """The grid's own neighbour test (what ng.quality reports) refuses a grid too coarse
    for a thin leading edge; a sphere patch with a pole is not refused."""
    th = np.linspace(0.0, 2.0 * np.pi, 201)
    y = np.linspace(0.0, 1.0, 21)
    T, Y = np.meshgrid(th, y, indexing="ij")
    pts = np.stack([np.cos(T), Y, 0.2 * np.sin(T)], axis=-1)
    pts[-1] = pts[0]
    coarse = ng.generate(ng.BackgroundGrid(pts, periodic=True), (9, 5), folds="mark")
    assert coarse.folded is not None and int(coarse.folded.sum()) == ng.quality(coarse.points).folded
    with pytest.raises(ng.FoldedGridError):
        ng.generate(ng.BackgroundGrid(pts, periodic=True), (9, 5))
    fine = ng.generate(ng.BackgroundGrid(pts, periodic=True), (81, 5))
    assert fine.folded is None and ng.quality(fine.points).folded == 0


@pytest.mark.parametrize("shape", [(41, 11), (21, 6)])
def test_a_grid_on_a_wing_whose_root_section_collapses_to_its_chord_does_not_fold_there(shape):
    """The background's and the grid's line j = 0 run to the leading edge and back
    along themselves (a knife point): the patches and cells back to back there are
    the surface's two sheets, not a fold; the grid's root line retraces itself."""
    from nurbsgrid.metrics import knife_points

    bg = knife_root(101, 41, thickness=0.5)
    grid = ng.generate(ng.BackgroundGrid(bg), shape)
    assert grid.folded is None and ng.quality(grid.points).folded == 0
    nl = shape[0]
    assert np.argwhere(knife_points(grid.points)).tolist() == [[nl // 2, 0]]
    root = grid.points[:, 0]
    np.testing.assert_allclose(root[: nl // 2], root[: nl // 2 : -1], atol=1e-12)
