import numpy as np
import pytest

import nurbsgrid as ng


@pytest.mark.parametrize(
    "start, end, n, length",
    [
        (0.001, 0.01, 41, 2.0),
        (0.01, 0.001, 41, 2.0),
        (1e-5, 1e-3, 101, 1.0),
        (0.05, 0.05, 21, 1.0),  # coarser than uniform at both ends: the tan branch
        (0.2, 0.02, 11, 1.0),
        (0.5, 0.5, 5, 3.0),
    ],
)
def test_two_sided_tanh_meets_both_end_intervals_within_one_percent(start, end, n, length):
    x = ng.Tanh(start, end)(n, length) * length
    assert abs((x[1] - x[0]) / start - 1) < 0.01
    assert abs((x[-1] - x[-2]) / end - 1) < 0.01
    assert np.all(np.diff(x) > 0)


@pytest.mark.parametrize("spacing", [1e-4, 0.01, 0.2])
def test_one_sided_tanh_meets_its_interval_and_grows_monotonically(spacing):
    x = ng.Tanh(start=spacing)(31, 1.0)
    assert abs((x[1] - x[0]) / spacing - 1) < 0.01
    d = np.diff(x)
    assert np.all(np.diff(d) * np.sign(d[-1] - d[0]) >= -1e-15)
    y = ng.Tanh(end=spacing)(31, 1.0)
    np.testing.assert_allclose(y, 1 - x[::-1], atol=1e-12)


def test_raw_vinokur_slopes_miss_the_interval_which_the_correction_fixes():
    from nurbsgrid.distribution import _vinokur

    n, ds = 21, 0.002
    raw = _vinokur(np.linspace(0, 1, n), ds * (n - 1), None)
    assert abs((raw[1] - raw[0]) / ds - 1) > 0.05  # the slope is not the interval
    fixed = ng.Tanh(start=ds)(n)
    assert abs((fixed[1] - fixed[0]) / ds - 1) < 1e-5


def test_geometric_intervals_grow_by_the_ratio():
    x = ng.Geometric(1.2)(8)
    d = np.diff(x)
    np.testing.assert_allclose(d[1:] / d[:-1], 1.2)
    r = ng.Geometric(1.2, reverse=True)(8)
    np.testing.assert_allclose(r, 1 - x[::-1], atol=1e-15)


def test_uniform_is_linspace():
    np.testing.assert_array_equal(ng.Uniform()(5), np.linspace(0, 1, 5))


@pytest.mark.parametrize(
    "call, match",
    [
        (lambda: ng.Tanh(), "start or an end"),
        (lambda: ng.Tanh(-1.0), "positive"),
        (lambda: ng.Tanh(0.6, 0.6)(11, 1.0), "do not fit"),
        (lambda: ng.Uniform()(1), "at least 2 points"),
        (lambda: ng.Geometric(0.0), "positive"),
        (lambda: ng.Uniform()(5, 0.0), "length"),
    ],
)
def test_impossible_distributions_raise_input_error(call, match):
    with pytest.raises(ng.InputError, match=match):
        call()
