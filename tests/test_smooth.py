"""Elliptic smoothing in the parameter space (nurbsgrid.smooth): properties of the grid."""

from __future__ import annotations

import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

import nurbsgrid as ng
from nurbsgrid.edges import boundary_sides
from nurbsgrid.errors import InputError, OptionError
from nurbsgrid.metrics import fold_mask
from nurbsgrid.options import GridOptions, Smoothing
from nurbsgrid.pipeline import Mapper
from nurbsgrid.smooth import SmoothingWarning, folded_cells_uv, mapper_derivatives, smooth
from nurbsgrid.tfi import tfi

REPO = Path(__file__).resolve().parents[1]


# --------------------------------------------------------------------------- backgrounds


def _warped_indices(ni: int, nj: int, strength: float) -> tuple[np.ndarray, np.ndarray]:
    """Index fractions of a strongly and non-separably distorted parameterization: the
    clustering along i changes with j and the clustering along j with i."""
    s = np.linspace(0.0, 1.0, ni)[:, None]
    t = np.linspace(0.0, 1.0, nj)[None, :]
    a = s ** (1.0 + strength * (0.2 + 1.3 * t))
    b = t ** (1.0 + strength * (1.5 - 1.3 * s))
    return a, b


def sphere_face(ni: int = 81, nj: int = 71, radius: float = 2.0) -> ng.BackgroundGrid:
    """A latitude-longitude patch of a sphere sampled with distorted spacing."""
    a, b = _warped_indices(ni, nj, 1.0)
    lon, lat = -0.9 + 1.8 * a, -0.7 + 1.4 * b
    points = radius * np.stack([np.cos(lat) * np.cos(lon), np.cos(lat) * np.sin(lon), np.sin(lat)], axis=-1)
    return ng.BackgroundGrid(points, name="sphere")


def distorted_face(ni: int = 81, nj: int = 71) -> ng.BackgroundGrid:
    """A smooth surface z(x, y) sampled as a B-spline face with a distorted native
    parameterization would be: at strongly non-uniform, non-separable (x, y)."""
    a, b = _warped_indices(ni, nj, 1.2)
    x, y = 2.0 * a, 1.5 * b
    z = 0.4 * np.exp(-((x - 1.1) ** 2 + (y - 0.7) ** 2) / 0.25) + 0.1 * np.sin(2.0 * x) * y
    return ng.BackgroundGrid(np.stack([x, y, z], axis=-1), name="distorted")


def indented_face(ni: int = 101, nj: int = 81, depth: float = 0.25, curved: bool = True) -> ng.BackgroundGrid:
    """The unit square with its side jmin pushed in by a bump of ``depth`` (strongly
    concave for large depths), corners at right angles; curved out of the plane."""
    x = np.linspace(0.0, 1.0, ni)[:, None] * np.ones((1, nj))
    eta = np.linspace(0.0, 1.0, nj)[None, :] * np.ones((ni, 1))
    f = depth * np.sin(np.pi * x) ** 2
    y = f + (1.0 - f) * eta
    z = 0.3 * np.sin(1.5 * x) * np.cos(y) if curved else np.zeros_like(x)
    return ng.BackgroundGrid(np.stack([x, y, z], axis=-1), name="indented")


def size_of(points: np.ndarray) -> float:
    return float(np.ptp(points.reshape(-1, 3), axis=0).max())


def smoothed(bg: ng.BackgroundGrid, shape, smoothing: Smoothing, **options):
    """(algebraic grid, smoothed points, result, mapper) through the public pieces."""
    opts = GridOptions(**options)
    grid = ng.generate(bg, shape, **options)
    mapper = Mapper(bg, opts)
    result = smooth(grid.uv, mapper_derivatives(mapper), smoothing)
    points = mapper.evaluate(mapper.locate(result.w))[0]
    return grid, points, result, mapper


def wall_angles(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Angles (degrees) between the side jmin and the grid lines leaving it, and the
    first-cell lengths, at the side's interior points."""
    side, first = points[:, 0], points[:, 1]
    tangent = side[2:] - side[:-2]
    cell = first[1:-1] - side[1:-1]
    cos = np.einsum("ij,ij->i", tangent, cell) / np.linalg.norm(tangent, axis=1) / np.linalg.norm(cell, axis=1)
    return np.degrees(np.arccos(cos)), np.linalg.norm(cell, axis=1)


# --------------------------------------------------------------------------- properties


@pytest.mark.parametrize("make", [sphere_face, distorted_face], ids=["sphere", "distorted-bspline"])
def test_smoothed_grid_is_the_same_from_the_uniform_and_the_arclength_space(make):
    bg = make()
    size = size_of(bg.points)
    out = {space: smoothed(bg, (41, 41), Smoothing(), space=space) for space in ("uniform", "arclength")}
    tfi_gap = np.linalg.norm(out["uniform"][0].points - out["arclength"][0].points, axis=-1).max() / size
    smooth_gap = np.linalg.norm(out["uniform"][1] - out["arclength"][1], axis=-1).max() / size
    assert all(o[2].converged for o in out.values())
    assert smooth_gap < 1e-3
    assert tfi_gap > 0.05  # the algebraic grids differ by far more
    assert smooth_gap * 100 < tfi_gap


def test_smoothing_the_same_face_twice_from_either_space_converges_to_one_grid_as_the_tolerance_falls():
    bg = distorted_face()
    gaps = []
    for tol in (1e-5, 1e-8):
        pts = [smoothed(bg, (33, 33), Smoothing(tolerance=tol), space=s)[1] for s in ("uniform", "arclength")]
        gaps.append(np.linalg.norm(pts[0] - pts[1], axis=-1).max())
    assert gaps[1] < gaps[0]


@pytest.mark.parametrize("spacing", [0.005, None])
def test_orthogonal_side_meets_the_grid_lines_at_right_angles_with_the_requested_first_cell(spacing):
    bg = indented_face()
    grid, points, result, _ = smoothed(bg, (41, 41), Smoothing(orthogonal=("jmin",), spacing=spacing))
    angle_tfi, first_tfi = wall_angles(grid.points)
    angle, first = wall_angles(points)
    target = spacing if spacing is not None else first_tfi
    assert result.converged
    assert np.abs(angle_tfi - 90.0).max() > 20.0  # the algebraic grid is far from orthogonal
    assert np.abs(angle - 90.0).max() < 2.0
    assert np.abs(first / target - 1.0).max() < 0.05
    assert ng.quality(points).folded == 0


def test_orthogonal_control_holds_on_a_finer_grid_and_at_the_side_jmax():
    bg = indented_face()
    mirrored = ng.BackgroundGrid(bg.points[:, ::-1].copy())  # the indented side becomes jmax
    _, points, result, _ = smoothed(mirrored, (61, 61), Smoothing(orthogonal=("jmax",), spacing=0.004))
    angle, first = wall_angles(points[:, ::-1])
    assert result.converged
    assert np.abs(angle - 90.0).max() < 2.0
    assert np.abs(first / 0.004 - 1.0).max() < 0.05


def test_boundary_points_do_not_move_and_the_history_is_recorded():
    grid, _, result, _ = smoothed(sphere_face(), (31, 25), Smoothing())
    w0 = grid.uv
    for a, b in ((result.w[0], w0[0]), (result.w[-1], w0[-1]), (result.w[:, 0], w0[:, 0]), (result.w[:, -1], w0[:, -1])):
        np.testing.assert_array_equal(a, b)
    assert result.iterations == len(result.history) > 0
    assert result.history[-1] < Smoothing().tolerance
    assert result.status == "converged"


def test_reaching_the_iteration_bound_warns_and_still_returns_an_unfolded_grid():
    bg = distorted_face()
    grid = ng.generate(bg, (41, 41), space="uniform")
    mapper = Mapper(bg, GridOptions(space="uniform"))
    with pytest.warns(SmoothingWarning, match="max_iterations"):
        result = smooth(grid.uv, mapper_derivatives(mapper), Smoothing(max_iterations=5))
    assert not result.converged and result.iterations == 5
    assert folded_cells_uv(result.w) == 0


def test_a_folded_algebraic_grid_on_a_face_with_a_concave_side_is_unfolded():
    # TFI blended by index (not Soni's arc length) between sides clustered at opposite
    # ends folds on this face with a deep concave side
    bg = indented_face(121, 101, depth=0.5, curved=False)
    mapper = Mapper(bg, GridOptions())
    G = ng.Geometric
    dist = {"jmin": G(1.12), "jmax": G(1.12, reverse=True), "imin": G(1.12), "imax": G(1.12, reverse=True)}
    sides = boundary_sides(bg.points, mapper.U, mapper.V, (31, 31), dist, "arclength")
    index = np.linspace(0.0, 1.0, 31)
    w0 = tfi(sides["imin"], sides["imax"], sides["jmin"], sides["jmax"], index, index, index, index)
    assert fold_mask(mapper.evaluate(mapper.locate(w0))[0]).sum() > 10
    for control in ("thomas-middlecoff", "none"):
        with warnings.catch_warnings():
            warnings.simplefilter("error", SmoothingWarning)
            result = smooth(w0, mapper_derivatives(mapper), Smoothing(control=control))
        points = mapper.evaluate(mapper.locate(result.w))[0]
        assert result.converged
        assert folded_cells_uv(result.w) == 0
        assert fold_mask(points).sum() == 0


def test_hsct_paper_case_smoothed_without_folds_and_with_smoother_spacing():
    sys.path.insert(0, str(REPO / "examples"))
    try:
        from _cases import hsct_wing
    finally:
        sys.path.remove(str(REPO / "examples"))
    grid, points, result, _ = smoothed(hsct_wing(81, 41), (41, 31), Smoothing(), edge_measure="parameter")
    q0, q = ng.quality(grid.points), ng.quality(points)
    assert result.converged
    assert q.folded == 0
    assert max(q.length_ratio_i, q.length_ratio_j) < max(q0.length_ratio_i, q0.length_ratio_j)
    assert q.skewness_mean < q0.skewness_mean


def test_smoothing_options_are_checked():
    with pytest.raises(OptionError):
        Smoothing(control="laplace")
    with pytest.raises(OptionError):
        Smoothing(orthogonal=("kmin",))
    with pytest.raises(InputError):
        Smoothing(spacing=0.1)
    with pytest.raises(InputError):
        Smoothing(relaxation=1.5)
    bg = sphere_face(21, 21)
    mapper = Mapper(bg, GridOptions())
    with pytest.raises(InputError):
        smooth(np.zeros((5, 5, 3)), mapper_derivatives(mapper))


# --------------------------------------------------------------------------- CAD


@pytest.fixture(scope="module")
def distorted_patch():
    pytest.importorskip("cadquery")
    faces = ng.read_cad(REPO / "models" / "distorted_patch.step")
    return ng.sample_face(faces[0], (101, 101))


@pytest.mark.parametrize("exact", [False, True])
def test_distorted_patch_is_smoothed_without_folds(distorted_patch, exact):
    grid, points, result, _ = smoothed(distorted_patch, (41, 41), Smoothing(), exact=exact)
    q0, q = ng.quality(grid.points), ng.quality(points)
    assert result.converged
    assert q.folded == 0
    assert q.skewness_max < q0.skewness_max
    assert max(q.length_ratio_i, q.length_ratio_j) < max(q0.length_ratio_i, q0.length_ratio_j)


def test_smoothed_points_lie_on_the_exact_surface(distorted_patch):
    surface = distorted_patch.surface
    _, points, result, _ = smoothed(distorted_patch, (41, 41), Smoothing(orthogonal=("jmin",)), exact=True)
    assert result.converged
    assert surface.distance(points).max() < 1e-9 * surface.size


def test_generate_smooths_through_its_hook_and_records_the_result():
    bg = distorted_face()
    _, points, result, _ = smoothed(bg, (33, 29), Smoothing(orthogonal=("jmin",)))
    grid = ng.generate(bg, (33, 29), smoothing=Smoothing(orthogonal=("jmin",)))
    np.testing.assert_allclose(grid.points, points, atol=1e-12)
    assert grid.smoothing.converged and grid.smoothing.iterations == result.iterations
    plain = ng.generate(bg, (33, 29), smoothing=True)
    assert plain.smoothing.converged
