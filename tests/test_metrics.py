import numpy as np
import pytest

import nurbsgrid as ng

from backgrounds import SphereDistance, plane, sphere_patch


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
