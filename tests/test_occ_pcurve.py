"""Pcurves evaluated at once by the one curve evaluator, against OpenCASCADE's own
``Value`` point by point: every pcurve of corpus files, and constructed curves of the
kinds that break a B-spline evaluator (weights, periods, Bezier, high degrees, repeated
knots, parameters exactly at knots and ends, and beyond the ends)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from OCP.BRepAdaptor import BRepAdaptor_Curve2d
from OCP.Geom import Geom_BSplineCurve
from OCP.Geom2d import (
    Geom2d_BezierCurve,
    Geom2d_BSplineCurve,
    Geom2d_Circle,
    Geom2d_Ellipse,
    Geom2d_Hyperbola,
    Geom2d_Line,
    Geom2d_OffsetCurve,
    Geom2d_Parabola,
    Geom2d_TrimmedCurve,
)
from OCP.Geom2dAdaptor import Geom2dAdaptor_Curve
from OCP.gp import gp_Ax2d, gp_Ax22d, gp_Dir2d, gp_Pnt, gp_Pnt2d
from OCP.TColgp import TColgp_Array1OfPnt, TColgp_Array1OfPnt2d
from OCP.TColStd import TColStd_Array1OfInteger, TColStd_Array1OfReal
from OCP.TopAbs import TopAbs_EDGE
from OCP.TopExp import TopExp_Explorer
from OCP.TopoDS import TopoDS

from conftest import corpus_path
from nurbsgrid.occ.read import read_cad
from nurbsgrid.occ.surface import _curve_derivatives, curve_evaluator
from nurbsgrid.occ.topology import pcurve_values

TOL = 1e-12  # relative to the curve's extent in parameter space


def _opencascade(curve, t: np.ndarray) -> np.ndarray:
    """(n, 2): OpenCASCADE's ``Value`` at each parameter, one call a point."""
    return np.array([curve.Value(x).Coord() for x in t.tolist()])


def _error(got: np.ndarray, expected: np.ndarray) -> float:
    """The largest deviation, relative to the points' extent (their bounding box's
    longest side) or, for a curve that is one point, to its distance from the origin."""
    size = float(np.ptp(expected, axis=0).max()) or float(np.abs(expected).max()) or 1.0
    return float(np.abs(got - expected).max()) / size


def _parameters(c2d) -> np.ndarray:
    """101 even parameters over the edge's range, its ends, and every knot in it."""
    first, last = c2d.FirstParameter(), c2d.LastParameter()
    t = [np.linspace(first, last, 101)]
    curve = c2d.Curve()
    while isinstance(curve, Geom2d_TrimmedCurve):
        curve = curve.BasisCurve()
    if isinstance(curve, Geom2d_BSplineCurve):
        knots = np.array([curve.Knot(i) for i in range(1, curve.NbKnots() + 1)])
        t.append(knots[(knots >= min(first, last)) & (knots <= max(first, last))])
    return np.concatenate(t)


CORPUS = {  # a file, and the kinds of pcurve it must have
    "build123d/M6-1x12-countersunk-screw.step": {"Geom2d_BSplineCurve", "Geom2d_Circle", "Geom2d_Hyperbola"},
    "occt/linkrods.step": {"Geom2d_BSplineCurve", "Geom2d_Circle", "Geom2d_Line"},
    "afem/777-200LR_Onshape.step": {"Geom2d_BSplineCurve", "Geom2d_Line"},
    "afem/supersonic.stp": {"Geom2d_Line"},
}


@pytest.mark.parametrize("name", list(CORPUS))
def test_every_corpus_pcurve_is_opencascades_to_rounding(name):
    model = read_cad(corpus_path(name))
    kinds: dict[str, int] = {}
    for face in model.occ_faces:
        ex = TopExp_Explorer(face, TopAbs_EDGE)
        while ex.More():
            edge = TopoDS.Edge_s(ex.Current())
            ex.Next()
            c2d = BRepAdaptor_Curve2d(edge, face)
            if c2d.Curve() is None:
                continue
            t = _parameters(c2d)
            expected = _opencascade(c2d, t)
            got = pcurve_values(c2d)(t)
            assert got.shape == expected.shape and got.dtype == np.float64
            kind = c2d.Curve().DynamicType().Name()
            kinds[kind] = kinds.get(kind, 0) + 1
            if kind == "Geom2d_Line":  # ElCLib's arithmetic, the same operations
                np.testing.assert_array_equal(got, expected)
            error = _error(got, expected)
            assert error <= TOL, f"{name}: a {kind} is off by {error:.2g} of its extent"
    assert CORPUS[name] <= set(kinds), kinds


# -- constructed curves -------------------------------------------------------------------


def _reals(values) -> TColStd_Array1OfReal:
    out = TColStd_Array1OfReal(1, len(values))
    for i, v in enumerate(values):
        out.SetValue(i + 1, float(v))
    return out


def _ints(values) -> TColStd_Array1OfInteger:
    out = TColStd_Array1OfInteger(1, len(values))
    for i, v in enumerate(values):
        out.SetValue(i + 1, int(v))
    return out


def _poles(points) -> TColgp_Array1OfPnt2d:
    out = TColgp_Array1OfPnt2d(1, len(points))
    for i, (x, y) in enumerate(points):
        out.SetValue(i + 1, gp_Pnt2d(float(x), float(y)))
    return out


def _bspline(degree, knots, mults, *, periodic=False, rational=False, seed=0):
    """A 2-D B-spline of random poles (and weights in [0.3, 3])."""
    rng = np.random.default_rng(seed)
    count = sum(mults) - (mults[0] if periodic else degree + 1)
    poles = _poles(rng.uniform(-2.0, 5.0, (count, 2)))
    if rational:
        weights = _reals(rng.uniform(0.3, 3.0, count))
        return Geom2d_BSplineCurve(poles, weights, _reals(knots), _ints(mults), degree, periodic)
    return Geom2d_BSplineCurve(poles, _reals(knots), _ints(mults), degree, periodic)


def _bezier(degree, *, rational=False, seed=0):
    rng = np.random.default_rng(seed)
    poles = _poles(rng.uniform(-1.0, 1.0, (degree + 1, 2)))
    if rational:
        return Geom2d_BezierCurve(poles, _reals(rng.uniform(0.2, 4.0, degree + 1)))
    return Geom2d_BezierCurve(poles)


CURVES = {
    "cubic": lambda: _bspline(3, [0, 0.3, 0.5, 1.2, 2], [4, 1, 1, 1, 4]),
    "linear": lambda: _bspline(1, [0, 1, 2, 3], [2, 1, 1, 2]),
    "rational quadratic": lambda: _bspline(2, [0, 1, 2, 3], [3, 1, 1, 3], rational=True),
    "rational degree 7": lambda: _bspline(7, [-1, 0, 0.5, 4], [8, 2, 3, 8], rational=True, seed=3),
    "degree 22": lambda: _bspline(22, [0, 0.25, 0.5, 1], [23, 1, 5, 23], seed=1),
    # interior knots of full multiplicity: a C0 curve, kinks at the knots
    "repeated knots": lambda: _bspline(3, [0, 1, 1.5, 2, 3], [4, 3, 2, 3, 4], seed=2),
    "uneven knots": lambda: _bspline(4, [10, 10.001, 10.5, 13, 100], [5, 1, 2, 1, 5], seed=4),
    "periodic cubic": lambda: _bspline(3, [0, 1, 2, 3, 4, 5], [1, 1, 1, 1, 1, 1], periodic=True, seed=5),
    "periodic rational": lambda: _bspline(
        2, [0.5, 1, 2.5, 3, 4], [2, 1, 2, 1, 2], periodic=True, rational=True, seed=6
    ),
    "periodic, shifted knots": lambda: _bspline(5, [-7, -6, -4, -3.5, -1], [2, 1, 3, 1, 2], periodic=True, seed=7),
    "bezier degree 3": lambda: _bezier(3),
    "bezier degree 15": lambda: _bezier(15, seed=8),
    "rational bezier": lambda: _bezier(5, rational=True, seed=9),
    "trimmed rational": lambda: Geom2d_TrimmedCurve(
        _bspline(3, [0, 1, 2, 3], [4, 2, 1, 4], rational=True, seed=10), 0.4, 2.7
    ),
}


def _knot_parameters(curve) -> tuple[np.ndarray, float, float]:
    """Every knot, 200 random parameters between the ends, and 2 % of the range beyond
    each end (a periodic curve: two periods on either side); the range. (Far beyond
    its ends a polynomial of high degree, or a rational one whose weight nears zero,
    has no digits left to compare.)"""
    first, last = curve.FirstParameter(), curve.LastParameter()
    basis = curve.BasisCurve() if isinstance(curve, Geom2d_TrimmedCurve) else curve
    knots = [first, last]
    if isinstance(basis, Geom2d_BSplineCurve):
        knots += [basis.Knot(i) for i in range(1, basis.NbKnots() + 1)]
    rng = np.random.default_rng(11)
    span = last - first
    if basis.IsPeriodic():
        extra = rng.uniform(first - 2 * span, last + 2 * span, 100)
        knots += [k + n * span for k in knots for n in (-2, -1, 1, 2)]
    else:
        extra = np.concatenate([rng.uniform(first - 0.02 * span, first, 20), rng.uniform(last, last + 0.02 * span, 20)])
    t = np.concatenate([np.array(knots), rng.uniform(first, last, 200), extra])
    return t, first, last


@pytest.mark.parametrize("name", list(CURVES))
def test_constructed_pcurves_are_opencascades_to_rounding(name):
    curve = CURVES[name]()
    c2d = Geom2dAdaptor_Curve(curve)
    t, _, _ = _knot_parameters(curve)
    got = pcurve_values(c2d)(t)
    # the curve's own Value: BSplCLib's de Boor on the poles
    own = _opencascade(curve, t)
    error = _error(got, own)
    assert error <= TOL, f"{name}: off by {error:.2g} of its extent"
    # a real comparison: a shift of a millionth of a millionth of the extent fails it
    assert _error(got, own + 1e-9 * np.ptp(own, axis=0).max()) > 100 * TOL
    basis = curve.BasisCurve() if isinstance(curve, Geom2d_TrimmedCurve) else curve
    if basis.Degree() <= 8:
        # the adaptor's Value (what the sampler used): a polynomial cache of each span in
        # the power basis, whose rounding grows with the degree (1e-10 of the extent at
        # degree 15, 5e-9 at 22: see the exact test below)
        error = _error(got, _opencascade(c2d, t))
        assert error <= TOL, f"{name}: off the adaptor's Value by {error:.2g} of its extent"


@pytest.mark.parametrize("name", ["degree 22", "bezier degree 15", "rational degree 7"])
def test_high_degree_pcurves_are_exact_to_rounding(name):
    """Against de Boor's algorithm in exact rational arithmetic on the same poles,
    weights and knots (every double is a fraction)."""
    from fractions import Fraction

    curve = CURVES[name]()
    evaluator = curve_evaluator(curve)
    knots = [Fraction(k) for k in evaluator.knots]
    p = evaluator.degree
    coef = [[Fraction(c) for c in row] for row in evaluator.coef]

    def de_boor(x: float) -> list[float]:
        x = Fraction(x)
        k = max(i for i in range(p, len(knots) - p - 1) if knots[i] <= x)
        d = [coef[j + k - p][:] for j in range(p + 1)]
        for r in range(1, p + 1):
            for j in range(p, r - 1, -1):
                a = (x - knots[j + k - p]) / (knots[j + 1 + k - r] - knots[j + k - p])
                d[j] = [(1 - a) * u + a * v for u, v in zip(d[j - 1], d[j])]
        h = d[p]
        return [float(c / h[-1]) for c in h[:-1]] if evaluator.rational else [float(c) for c in h]

    first, last = curve.FirstParameter(), curve.LastParameter()
    t = np.concatenate([np.linspace(first, last, 25), np.unique(evaluator.knots)])
    t = t[(t >= first) & (t <= last)]
    exact = np.array([de_boor(x) for x in t.tolist()])
    got = pcurve_values(Geom2dAdaptor_Curve(curve))(t)
    assert _error(got, exact) <= 1e-15


# (OpenCASCADE's derivatives of degree 22 are off by 1e-9 of their size: not compared)
@pytest.mark.parametrize("name", ["cubic", "rational degree 7", "periodic rational", "rational bezier", "trimmed rational"])
def test_constructed_curve_derivatives_are_opencascades(name):
    curve = CURVES[name]()
    evaluator = curve_evaluator(curve)
    t, first, last = _knot_parameters(curve)
    t = t[(t > first) & (t < last)]  # OpenCASCADE's one-sided derivatives at knots differ
    basis = curve if not isinstance(curve, Geom2d_TrimmedCurve) else curve.BasisCurve()
    if isinstance(basis, Geom2d_BSplineCurve):
        knots = np.array([basis.Knot(i) for i in range(1, basis.NbKnots() + 1)])
        t = t[np.abs(t[:, None] - knots).min(axis=1) > 1e-9 * (last - first)]
    d = evaluator.derivs(t, 2)
    assert d.shape == (len(t), 3, 2)
    for k in (1, 2):
        expected = np.array([curve.DN(x, k).Coord() for x in t.tolist()])
        scale = np.abs(expected).max()
        error = np.abs(d[:, k] - expected).max() / scale
        assert error <= 1e-10, f"{name}: derivative {k} off by {error:.2g} of its size"


@pytest.mark.parametrize("make", [
    lambda: Geom2d_Line(gp_Pnt2d(0.3, -1.0), gp_Dir2d(1.0, 2.0)),
    lambda: Geom2d_Circle(gp_Ax22d(gp_Pnt2d(1.0, 2.0), gp_Dir2d(0.6, 0.8), False), 0.7),
    lambda: Geom2d_Ellipse(gp_Ax22d(gp_Pnt2d(-1.0, 2.0), gp_Dir2d(1.0, 1.0), True), 3.0, 1.2),
    lambda: Geom2d_Hyperbola(gp_Ax22d(gp_Pnt2d(0.5, 0.5), gp_Dir2d(-1.0, 0.2), True), 2.0, 0.5),
    lambda: Geom2d_Parabola(gp_Ax22d(gp_Pnt2d(0.0, 1.0), gp_Dir2d(0.0, 1.0), False), 0.25),
    lambda: Geom2d_TrimmedCurve(Geom2d_Circle(gp_Ax2d(gp_Pnt2d(), gp_Dir2d(1.0, 0.0)), 2.0), 1.0, 5.0),
])  # fmt: skip
def test_lines_and_conics_are_opencascades_formulas(make):
    curve = make()
    c2d = Geom2dAdaptor_Curve(curve)
    t = np.concatenate([np.linspace(-3.0, 3.0, 301), [0.0, math.pi / 2, math.pi, 2 * math.pi]])
    got = pcurve_values(c2d)(t)
    expected = _opencascade(c2d, t)
    assert _error(got, expected) <= TOL
    # derivatives: ElCLib's DN
    d = curve_evaluator(curve).derivs(t, 3)
    for k in (1, 2, 3):
        reference = np.array([curve.DN(x, k).Coord() for x in t.tolist()])
        assert np.abs(d[:, k] - reference).max() <= 1e-12 * max(np.abs(reference).max(), 1.0)


def test_other_pcurves_are_evaluated_point_by_point_as_opencascade_does():
    basis = _bspline(3, [0, 1, 2], [4, 1, 4], seed=12)
    curve = Geom2d_OffsetCurve(basis, 0.05)
    c2d = Geom2dAdaptor_Curve(curve)
    t = np.linspace(0.0, 2.0, 41)
    got = pcurve_values(c2d)(t)
    np.testing.assert_array_equal(got, _opencascade(curve, t))  # the curve's own Value
    assert _error(got, _opencascade(c2d, t)) <= TOL  # the adaptor's: its basis from a cache


def test_a_periodic_curve_is_closed_bit_for_bit():
    curve = CURVES["periodic rational"]()
    first, last = curve.FirstParameter(), curve.LastParameter()
    values = pcurve_values(Geom2dAdaptor_Curve(curve))(np.array([first, last, last + (last - first)]))
    np.testing.assert_array_equal(values[0], values[1])  # t wrapped into the first period
    np.testing.assert_array_equal(values[0], values[2])


def test_three_d_curves_share_the_evaluator():
    # a periodic rational 3-D B-spline: the same evaluator, one more coordinate
    rng = np.random.default_rng(13)
    poles = TColgp_Array1OfPnt(1, 6)
    for i in range(6):
        poles.SetValue(i + 1, gp_Pnt(*rng.uniform(-1.0, 1.0, 3)))
    weights = _reals(rng.uniform(0.5, 2.0, 6))
    curve = Geom_BSplineCurve(poles, weights, _reals(np.arange(7.0)), _ints([1] * 7), 3, True)
    t = np.concatenate([np.linspace(-6.0, 12.0, 181), np.arange(-6.0, 13.0)])
    got = curve_evaluator(curve).derivs(t, 1)
    expected = np.array([curve.Value(x).Coord() for x in t.tolist()])
    assert got.shape == (len(t), 2, 3)
    assert np.abs(got[:, 0] - expected).max() <= TOL * np.ptp(expected, axis=0).max()


def test_the_curve_kernel_is_scipys_bspline_bit_for_bit():
    """The basis curves of swept surfaces were scipy's BSpline: the kernel keeps its bits
    (derivatives above the degree are zero, NaN parameters NaN)."""
    from scipy.interpolate import BSpline

    rng = np.random.default_rng(14)
    for degree in (1, 2, 3, 5, 8):
        t = np.concatenate([[0.0] * (degree + 1), [0.2, 0.5, 0.5, 0.7], [1.0] * (degree + 1)])
        coef = rng.normal(size=(len(t) - degree - 1, 3))
        x = np.concatenate([rng.uniform(-0.2, 1.2, 300), np.unique(t), [np.nan]])
        order = degree + 1
        out = np.empty((len(x), order + 1, 3))
        _curve_derivatives(t, degree, coef, x, order, out)
        spline = BSpline(t, coef, degree, extrapolate=True)
        for m in range(order + 1):
            np.testing.assert_array_equal(out[:, m], spline(x, nu=m), err_msg=f"degree {degree}, derivative {m}")
