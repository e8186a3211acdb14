"""BackgroundGrid refuses what cannot be gridded, and accepts poles and collapsed sides."""

import numpy as np
import pytest

import nurbsgrid as ng

from backgrounds import disc_through_its_centre, plane, sphere_patch


def test_a_background_whose_points_all_coincide_is_refused():
    with pytest.raises(ng.InputError, match=r"all 121 points coincide at \(1, 2, 3\)"):
        ng.BackgroundGrid(np.broadcast_to([1.0, 2.0, 3.0], (11, 11, 3)), name="dot")


@pytest.mark.parametrize("offset", [0.0, 1e6])
def test_a_background_on_a_line_is_refused_wherever_it_lies(offset):
    t = np.linspace(0.0, 1.0, 121).reshape(11, 11)
    p = offset + np.stack([t, 2 * t, -t], axis=-1)
    with pytest.raises(ng.InputError, match="'stick' has no area"):
        ng.BackgroundGrid(p, name="stick")


def test_a_background_on_a_curve_has_no_area_either():
    s = np.add.outer(np.arange(9.0), np.arange(7.0))  # every cell's corners on one curve
    with pytest.raises(ng.InputError, match="no area"):
        ng.BackgroundGrid(plane(s, s**2))


@pytest.mark.parametrize("magnitude", [1e200, 1e151])
def test_coordinates_whose_squares_overflow_are_refused_naming_the_magnitude(magnitude):
    with pytest.raises(ng.InputError, match=r"magnitude 1e\+\d+.*overflow"):
        ng.BackgroundGrid(sphere_patch(9, 7) * magnitude / 2.0)


def test_a_background_too_small_for_float64_is_refused():
    with pytest.raises(ng.InputError, match="underflow"):
        ng.BackgroundGrid(sphere_patch(9, 7) * 1e-160)


def test_large_offsets_and_small_models_are_accepted():
    ng.BackgroundGrid(sphere_patch(9, 7) + 1e9)
    ng.BackgroundGrid(sphere_patch(9, 7) * 1e-9)
    ng.BackgroundGrid(sphere_patch(9, 7) * 1e140)


def test_a_thin_strip_is_a_grid():
    x, y = np.meshgrid(np.linspace(0.0, 1.0, 11), np.linspace(0.0, 1e-5, 5), indexing="ij")
    ng.BackgroundGrid(plane(x, y))


def test_poles_and_collapsed_sides_are_accepted():
    p = sphere_patch(9, 7)
    p[:, -1] = p[4, -1]  # a collapsed side
    p[:, 0] = p[4, 0]  # and the opposite one too
    assert ng.BackgroundGrid(p).shape == (9, 7)
    assert ng.BackgroundGrid(disc_through_its_centre()).shape == (9, 7)  # a pole inside
    q = sphere_patch(9, 7)
    q[0, :] = q[0, 3]  # a collapsed side along i
    ng.BackgroundGrid(q)

