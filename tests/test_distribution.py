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


@pytest.mark.parametrize(
    "call, match",
    [
        (lambda: ng.Geometric("1.2"), r"ratio must be a real number; got '1.2'"),
        (lambda: ng.Geometric(1 + 2j), r"ratio must be a real number; got \(1\+2j\)"),
        (lambda: ng.Geometric(None), "ratio must be a real number; got None"),
        (lambda: ng.Geometric(float("nan")), "positive and finite; got nan"),
        (lambda: ng.Geometric(-2.0), "positive and finite; got -2.0"),
        (lambda: ng.Geometric(1.2, reverse="yes"), "reverse must be True or False; got 'yes'"),
        (lambda: ng.Geometric(1e300)(11), r"ratio=1e\+300\) cannot place 11 points"),
        (lambda: ng.Geometric(2.0)(3000), r"ratio=2.0\) cannot place 3000 points"),
        (lambda: ng.Tanh("0.1"), "start spacing must be a real number; got '0.1'"),
        (lambda: ng.Tanh(0.01, 1j), "end spacing must be a real number; got 1j"),
        (lambda: ng.Tanh(float("nan")), "positive and finite; got nan"),
        (lambda: ng.Tanh(end=float("inf")), "positive and finite; got inf"),
        (lambda: ng.Tanh(1e-300)(11), "start spacing 1e-300 is 1e-300 of the side"),
        (lambda: ng.Tanh(1e-300, 1e-300)(11, 2.0), "start spacing 1e-300 is 5e-301 of the side"),
        (lambda: ng.Tanh(0.001)(11, 1e300), "start spacing 0.001 is 1e-303 of the side"),
        (lambda: ng.Tanh(0.1)(11, 1e-300), "do not fit"),
        (lambda: ng.Explicit(("a", "b")), "Explicit position must be a real number; got 'a'"),
        (lambda: ng.Explicit((0.0, 1j, 1.0)), r"got 1j"),
        (lambda: ng.Explicit((0.0, float("nan"), 1.0)), "must be finite"),
        (lambda: ng.Explicit(5), "sequence of numbers; got 5"),
        (lambda: ng.Uniform()("x"), "integer count of at least 2 points; got 'x'"),
        (lambda: ng.Uniform()(float("nan")), "got nan"),
        (lambda: ng.Uniform()(2.5), "got 2.5"),
        (lambda: ng.Uniform()(None), "got None"),
        (lambda: ng.Uniform()(11, "1"), "side length must be a real number; got '1'"),
        (lambda: ng.Uniform()(11, 1j), "got 1j"),
        (lambda: ng.Uniform()(11, -1.0), "length -1.0"),
    ],
)
def test_bad_arguments_raise_input_error_naming_the_value_without_warnings(call, match):
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no RuntimeWarning (overflow, divide) on the way
        with pytest.raises(ng.InputError, match=match):
            call()


def test_the_smallest_resolvable_tanh_spacing_is_met():
    t = ng.Tanh(2e-11, 2e-11)(101, 1.0)
    assert t[1] == pytest.approx(2e-11, rel=1e-6) and 1.0 - t[-2] == pytest.approx(2e-11, rel=1e-3)


def test_counts_and_lengths_of_numpy_types_and_integral_floats_are_accepted():
    np.testing.assert_allclose(ng.Uniform()(np.int64(5), np.float32(2.0)), np.linspace(0, 1, 5))
    np.testing.assert_allclose(ng.Uniform()(5.0), np.linspace(0, 1, 5))
    np.testing.assert_allclose(ng.Explicit(np.array([0.0, 0.25, 1.0]))(3), [0.0, 0.25, 1.0])
    d = ng.Geometric(1.5)(600)  # ratio ** 598 does not overflow; ratio ** k is used as is
    np.testing.assert_allclose(np.diff(d)[1:] / np.diff(d)[:-1], 1.5, rtol=1e-9)


def test_geometric_intervals_beyond_float64_powers_keep_their_ratio():
    d = ng.Geometric(1.02)(32000)  # 1.02 ** 31998 overflows; the intervals, scaled, do not
    assert d[1] > 0.0
    np.testing.assert_allclose(np.diff(d)[1:] / np.diff(d)[:-1], 1.02, rtol=1e-6)
