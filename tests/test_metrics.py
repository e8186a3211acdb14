import numpy as np
import pytest

import nurbsgrid as ng

from nurbsgrid.metrics import fold_mask, folded_cells, knife_points

from backgrounds import (
    knife_root,
    SphereDistance,
    bow_tie,
    disc_through_its_centre,
    folded_back_across_a_collapsed_row,
    plane,
    sphere_patch,
)


def cartesian(nx=6, ny=5, dx=1.0, dy=1.0):
    x, y = np.meshgrid(np.arange(nx) * dx, np.arange(ny) * dy, indexing="ij")
    return plane(x, y)


def test_a_uniform_cartesian_grid_is_perfect():
    q = ng.quality(cartesian())
    assert q.skewness_max == pytest.approx(0, abs=1e-12)
    assert q.length_ratio_i == pytest.approx(1) and q.length_ratio_j == pytest.approx(1)
    assert q.area_ratio == pytest.approx(1) and q.aspect_ratio == pytest.approx(1)
    assert q.folded == 0 and q.degenerate == 0 and q.distance_max is None


def test_a_45_degree_shear_has_skewness_one_half():
    p = cartesian()
    p[..., 0] += p[..., 1]  # cells are parallelograms with angles 45 and 135
    q = ng.quality(p)
    assert q.skewness_max == pytest.approx(0.5)
    assert q.skewness_mean == pytest.approx(0.5)


def test_geometric_stretching_gives_its_ratio_and_the_aspect_ratio():
    x = np.concatenate([[0], np.cumsum(1.3 ** np.arange(7))])
    X, Y = np.meshgrid(x, np.arange(4) * 2.0, indexing="ij")
    q = ng.quality(plane(X, Y))
    assert q.length_ratio_i == pytest.approx(1.3)
    assert q.length_ratio_j == pytest.approx(1.0)
    assert q.aspect_ratio == pytest.approx(1.3**6 / 2.0)
    assert q.area_ratio == pytest.approx(1.3**6)


def test_a_flipped_cell_is_counted_as_folded():
    p = cartesian(7, 7)
    p[3, 3, :2], p[4, 4, :2] = p[4, 4, :2].copy(), p[3, 3, :2].copy()
    q = ng.quality(p)
    assert q.folded >= 1
    assert q.skewness_max > 0.9


def test_a_collapsed_side_counts_degenerate_cells_and_no_fold():
    p = sphere_patch(9, 7)
    p[:, -1] = p[4, -1]
    q = ng.quality(p)
    assert q.degenerate == 8 and q.folded == 0


def test_distance_to_the_true_surface_when_one_is_given():
    p = sphere_patch(9, 7, radius=2.0)
    p *= 1.001
    q = ng.quality(p, surface=SphereDistance(2.0))
    assert q.distance_max == pytest.approx(0.002) and q.distance_mean == pytest.approx(0.002)
    assert "distance to surface" in str(q)


def test_surface_grid_quality_matches_the_function():
    g = ng.generate(ng.BackgroundGrid(sphere_patch(11, 9)), (15, 13))
    assert g.quality() == ng.quality(g.points)



def test_folded_cells_alone_agrees_with_quality():
    from nurbsgrid.metrics import folded_cells

    pole = sphere_patch(9, 7)
    pole[:, -1] = pole[4, -1]  # degenerate cells along a collapsed side
    flipped = cartesian(7, 7)
    flipped[3, 3, :2], flipped[4, 4, :2] = flipped[4, 4, :2].copy(), flipped[3, 3, :2].copy()
    assert folded_cells(pole) == ng.quality(pole).folded == 0
    assert folded_cells(flipped) == ng.quality(flipped).folded > 0


@pytest.mark.parametrize("make", [folded_back_across_a_collapsed_row, bow_tie])
def test_orientation_reversed_across_a_collapsed_row_is_a_fold_on_both_sides(make):
    p = make(5)
    mask = fold_mask(p)
    assert mask.shape == (4, 5)
    expected = np.zeros((4, 5), bool)
    expected[:, [1, 3]] = True  # the cells on the two sides of the collapsed row m = 2
    np.testing.assert_array_equal(mask, expected)
    assert folded_cells(p) == ng.quality(p).folded == 8


def test_a_row_collapsed_to_a_line_without_reversal_is_no_fold():
    p = folded_back_across_a_collapsed_row(5)
    p[:, 3:, 1] = 4.0 - p[:, 3:, 1]  # continue upwards after the collapsed row: 0 1 2 2 3 4
    assert not fold_mask(p).any() and ng.quality(p).folded == 0


def test_a_sliver_row_of_zero_area_is_looked_through():
    p = folded_back_across_a_collapsed_row(5)
    p[:, 3, 0] += 0.5  # the row's upper line slides along it: zero area, no zero-length side
    assert fold_mask(p)[:, [1, 3]].all() and not fold_mask(p)[:, [0, 2, 4]].any()


def test_a_pole_inside_the_grid_is_not_a_fold():
    p = disc_through_its_centre(9, 7)
    q = ng.quality(p)
    assert q.degenerate == 16 and q.folded == 0 and not fold_mask(p).any()


def test_a_fold_next_to_a_pole_is_found():
    p = sphere_patch(9, 7)
    p[:, -1] = p[4, -1]  # a pole along the last j-line
    p[3, -2], p[5, -2] = p[5, -2].copy(), p[3, -2].copy()  # the row next to the pole crosses over
    mask = fold_mask(p)
    assert mask.any() and np.argwhere(mask)[:, 0].min() >= 2 and np.argwhere(mask)[:, 0].max() <= 5
    assert np.argwhere(mask)[:, 1].min() >= 4


def test_the_two_cells_back_to_back_at_a_knife_point_are_no_fold():
    """A root section collapsed to its chord: its line j = 0 runs to the leading edge
    and back along itself, and the two cells at that point meet back to back, as the
    upper and lower sheets do; they are not compared. A root 1 % of the chord thick is
    no knife: its leading edge is too coarse for 41 points round it, and is refused."""
    p = knife_root(41, 11)
    expected = np.zeros((41, 11), bool)
    expected[20, 0] = True
    np.testing.assert_array_equal(knife_points(p), expected)
    assert not fold_mask(p).any() and folded_cells(p) == ng.quality(p).folded == 0
    thin = knife_root(41, 11, root=0.01)
    assert not knife_points(thin).any()
    assert {tuple(c) for c in np.argwhere(fold_mask(thin))} == {(19, 0), (20, 0)}
    assert ng.quality(thin).folded == 2


def test_beside_a_knife_point_a_coarse_leading_edge_and_a_fold_are_still_found():
    # thickness growing linearly from the root: the next section's leading edge is
    # too thin for its cells, which turn by more than 120 degrees from each other
    coarse = knife_root(41, 11, exponent=1.0)
    assert {tuple(c) for c in np.argwhere(fold_mask(coarse))} == {(19, 1), (20, 1)}
    folded = knife_root(41, 11)
    folded[21, 1], folded[21, 2] = folded[21, 2].copy(), folded[21, 1].copy()  # beside the knife cell (20, 0)
    cells = {tuple(c) for c in np.argwhere(fold_mask(folded))}
    assert (20, 1) in cells and all(19 <= l <= 22 and m <= 2 for l, m in cells)


def test_a_side_that_turns_back_by_less_than_179_99_degrees_has_no_knife_point():
    p = cartesian(7, 5)
    for turn, knife in ((179.9, False), (179.999, True)):
        q = p.copy()
        a = np.radians(180.0 - turn)  # the line j = 0 back from i = 3, off the x axis by a
        q[4:, 0, :2] = q[3, 0, :2] + np.outer(np.arange(1, 4), [-np.cos(a), np.sin(a)])
        assert knife_points(q)[3, 0] == knife and knife_points(q).sum() == knife


def test_fold_mask_names_the_cells_around_a_flipped_point():
    p = cartesian(7, 7)
    p[3, 3, :2], p[4, 4, :2] = p[4, 4, :2].copy(), p[3, 3, :2].copy()
    cells = {tuple(c) for c in np.argwhere(fold_mask(p))}
    assert cells and all(2 <= l <= 4 and 2 <= m <= 4 for l, m in cells)
    assert (3, 3) in cells
    assert len(cells) == folded_cells(p) == ng.quality(p).folded


def test_quality_accepts_a_surface_grid_and_uses_its_surface():
    g = ng.generate(ng.BackgroundGrid(sphere_patch(11, 9)), (15, 13))
    assert ng.quality(g) == ng.quality(g.points) == g.quality()
    with_surface = ng.SurfaceGrid(g.points, surface=SphereDistance(2.0))
    assert ng.quality(with_surface).distance_max == pytest.approx(0.0, abs=1e-2)
    assert ng.quality(with_surface).distance_max == with_surface.quality().distance_max
    assert fold_mask(g).shape == (14, 12) and folded_cells(g) == 0


@pytest.mark.parametrize("scale", [1e200, 1e-200])
def test_metrics_do_not_overflow_or_underflow_at_extreme_scales(scale):
    p = sphere_patch(9, 7)
    p[3, 3], p[4, 4] = p[4, 4].copy(), p[3, 3].copy()
    with np.errstate(all="raise"):
        q = ng.quality(p * scale)
        mask = fold_mask(p * scale)
    ref = ng.quality(p)
    np.testing.assert_array_equal(mask, fold_mask(p))
    assert q.folded == ref.folded > 0 and q.degenerate == ref.degenerate
    assert q.skewness_max == pytest.approx(ref.skewness_max, rel=1e-12)
    assert q.area_ratio == pytest.approx(ref.area_ratio, rel=1e-12)
