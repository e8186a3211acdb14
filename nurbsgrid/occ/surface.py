"""The exact surface of a CAD face, evaluated vectorized at the face's native (u, v).

:class:`FaceSurface` is the ``Surface`` of :mod:`nurbsgrid.grid` for OpenCASCADE
faces. It evaluates the face's own geometric surface at the same (u, v) that
``BRep_Tool.Surface_s(face)`` and ``BRepAdaptor_Surface(face)`` use, so that the
native parameters a sampler records and the points this evaluator returns agree to
rounding.

Notes
-----
Converting an analytic face to a B-spline (``BRepBuilderAPI_NurbsConvert`` or
``GeomConvert.SurfaceToBSplineSurface_s``) reparameterizes it: a circle has no
rational parameterization by angle, so a converted cylinder is off by about 3 % of
its radius at the same (u, v). This module therefore keeps each surface type in its
own parameterization:

- B-spline (and Bezier) surfaces: homogeneous control points ``(w x, w y, w z, w)``
  evaluated by compiled de Boor loops (points alone with Piegl & Tiller's basis, twice
  as fast; derivatives with the operations of :class:`scipy.interpolate.NdBSpline`, in
  its order, so with its bits, without importing scipy.interpolate: tests compare them),
  then divided by the weight
  (rational surfaces keep their weights); periodic surfaces are unrolled to their
  non-periodic form over one period and parameters are wrapped into it;
- planes, cylinders, cones, spheres and tori: closed-form formulas;
- surfaces of revolution and of linear extrusion: their basis curve evaluated
  vectorized by :func:`curve_evaluator`, then rotated or swept;
- anything else (offset surfaces, ...): OpenCASCADE's own ``D0`` / ``DN`` in a loop
  over points; correct, but slow.

The face's location is applied as an affine map after evaluation, exactly as
``BRepAdaptor_Surface`` does.

:func:`curve_evaluator` is the one evaluator of curves, 3-D and 2-D: the basis curves
of swept surfaces and the pcurves of edges (:mod:`nurbsgrid.occ.topology`), B-splines by
a compiled loop of scipy's BSpline's operations (its bits), conics and lines by ElCLib's
formulas in its order (OpenCASCADE's bits).

Derivative arrays are laid out ``d[..., k, l, :]`` = d^(k+l) S / du^k dv^l.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from OCP.BRep import BRep_Tool
from OCP.BRepTools import BRepTools
from OCP.BSplSLib import BSplSLib
from OCP.Geom import (
    Geom_BezierSurface,
    Geom_BSplineSurface,
    Geom_ConicalSurface,
    Geom_CylindricalSurface,
    Geom_Plane,
    Geom_RectangularTrimmedSurface,
    Geom_SphericalSurface,
    Geom_Surface,
    Geom_SurfaceOfLinearExtrusion,
    Geom_SurfaceOfRevolution,
    Geom_ToroidalSurface,
)
from OCP.Geom import (
    Geom_BezierCurve,
    Geom_BSplineCurve,
    Geom_Circle,
    Geom_Ellipse,
    Geom_Hyperbola,
    Geom_Line,
    Geom_Parabola,
    Geom_TrimmedCurve,
)
from OCP.Geom2d import (
    Geom2d_BezierCurve,
    Geom2d_BSplineCurve,
    Geom2d_Circle,
    Geom2d_Curve,
    Geom2d_Ellipse,
    Geom2d_Hyperbola,
    Geom2d_Line,
    Geom2d_Parabola,
    Geom2d_TrimmedCurve,
)
from OCP.Geom2dConvert import Geom2dConvert
from OCP.GeomConvert import GeomConvert
from OCP.gp import gp_Pnt
from OCP.TColStd import TColStd_Array1OfReal
from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE, TopAbs_REVERSED
from OCP.TopExp import TopExp_Explorer
from OCP.TopLoc import TopLoc_Location
from OCP.TopoDS import TopoDS, TopoDS_Shape

from .._jit import jit
from ..errors import FaceError, InputError

__all__ = ["FaceSurface", "as_topods_face", "curve_evaluator"]

# Bounds beyond this are OpenCASCADE's "infinite" (Precision::Infinite() is 2e100).
_INFINITE = 1e99
# (u, v) bounds or a size beyond this are corrupt geometry, not a model: OpenCASCADE
# evaluates such faces' curves wrongly or crashes (a fuzzed file: a real set to 1e30).
ABSURD = 1e15


def as_topods_face(face: Any):
    """Return the ``TopoDS_Face`` of a cadquery ``Face`` or an OCP face shape.

    Raises
    ------
    InputError
        If ``face`` is neither.
    """
    shape = getattr(face, "wrapped", face)
    if not isinstance(shape, TopoDS_Shape) or shape.IsNull() or shape.ShapeType() != TopAbs_FACE:
        raise InputError(
            f"expected a cadquery Face or an OCP TopoDS_Face; got {type(face).__name__}"
        )
    return TopoDS.Face_s(shape)


class FaceSurface:
    """The exact surface of a face, evaluated at native (u, v), vectorized.

    Parameters
    ----------
    face : cadquery.Face or OCP.TopoDS.TopoDS_Face
        The face. Its geometric surface is evaluated with the face's location
        applied; its orientation only affects :meth:`normal`.

    Attributes
    ----------
    bounds : (4,) tuple of float
        ``(umin, umax, vmin, vmax)``, the face's (u, v) bounds (its trim's bounding
        box; the surface's natural bounds for a face without edges).
    periodic_u, periodic_v : bool
        Whether the underlying surface is periodic in u or in v.
    periods : (2,) tuple of float or None
        The periods in u and v (None where not periodic).
    size : float
        The diagonal of the bounding box of the surface over ``bounds``, in model
        units: the length scale for tolerances.
    reversed : bool
        True when the face is ``TopAbs_REVERSED``: its outward normal is
        ``-(S_u x S_v)``.
    kind : str
        The OpenCASCADE type of the surface, e.g. ``"Geom_BSplineSurface"``.
    vectorized : bool
        False when evaluation falls back to a Python loop over OpenCASCADE calls.

    Raises
    ------
    InputError
        If ``face`` is not a face.
    FaceError
        If the face has unbounded (u, v) bounds, or no surface, or absurd geometry:
        (u, v) bounds, or a size, beyond 1e15, or non-finite points.

    Notes
    -----
    Evaluation at parameters outside ``bounds`` is allowed: periodic directions
    wrap, others extend the surface as OpenCASCADE does for its type.
    """

    def __init__(self, face: Any) -> None:
        topo = as_topods_face(face)
        location = TopLoc_Location()
        geom = BRep_Tool.Surface_s(topo, location)
        if geom is None:
            raise FaceError("the face has no geometric surface")
        self.face = topo
        self.kind = geom.DynamicType().Name()
        self.reversed = topo.Orientation() == TopAbs_REVERSED
        try:
            self._eval = _surface_evaluator(geom)
        except ValueError as exc:  # scipy refuses non-finite knots or control points
            raise FaceError(f"its surface cannot be evaluated ({exc}): corrupt geometry") from None
        self.vectorized = not isinstance(self._eval, _LoopSurface)
        self._matrix, self._shift = _affine(location)
        self.periodic_u = bool(geom.IsUPeriodic())
        self.periodic_v = bool(geom.IsVPeriodic())
        self.periods = (
            float(geom.UPeriod()) if self.periodic_u else None,
            float(geom.VPeriod()) if self.periodic_v else None,
        )
        self.bounds = _face_bounds(topo, geom)
        if max(abs(b) for b in self.bounds) > ABSURD:
            raise FaceError(f"its (u, v) bounds {self.bounds} are beyond {ABSURD:g}: corrupt geometry")
        self.size = _size(self)
        if not self.size <= ABSURD:
            raise FaceError(f"its surface spans {self.size:.3g} model units over its (u, v) bounds: corrupt geometry")

    def __repr__(self) -> str:
        umin, umax, vmin, vmax = self.bounds
        return (
            f"FaceSurface({self.kind}, u=[{umin:g}, {umax:g}], v=[{vmin:g}, {vmax:g}], "
            f"size={self.size:g})"
        )

    # -- evaluation -------------------------------------------------------------

    def evaluate(self, uv: Any) -> np.ndarray:
        """Points of the surface.

        Parameters
        ----------
        uv : (..., 2) float
            Native (u, v).

        Returns
        -------
        (..., 3) float64
        """
        return self.derivatives(uv, order=0)[..., 0, 0, :]

    def derivatives(self, uv: Any, order: int = 1) -> np.ndarray:
        """Partial derivatives of the surface up to ``order`` in each parameter.

        Parameters
        ----------
        uv : (..., 2) float
            Native (u, v).
        order : int
            The highest derivative in u and in v, 0 to 2.

        Returns
        -------
        d : (..., order + 1, order + 1, 3) float64
            ``d[..., k, l, :]`` = d^(k+l) S / du^k dv^l; ``d[..., 0, 0, :]`` is the point.
        """
        if order not in (0, 1, 2):
            raise InputError(f"order must be 0, 1 or 2; got {order!r}")
        uv, lead = _flat_uv(uv)
        d = self._eval.derivs(uv, order)
        if self._matrix is not None:
            d = d @ self._matrix.T
            d[:, 0, 0, :] += self._shift
        return d.reshape(lead + (order + 1, order + 1, 3))

    def normal(self, uv: Any) -> np.ndarray:
        """Unit normals, pointing out of the face's solid (``TopAbs_REVERSED`` flips).

        Parameters
        ----------
        uv : (..., 2) float
            Native (u, v).

        Returns
        -------
        (..., 3) float64
            Zero where the normal is undefined (``S_u x S_v`` vanishes, as at a pole).
        """
        d = self.derivatives(uv, order=1)
        n = np.cross(d[..., 1, 0, :], d[..., 0, 1, :])
        if self.reversed:
            n = -n
        length = np.linalg.norm(n, axis=-1, keepdims=True)
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.where(length > 0, n / length, 0.0)

    # -- projection -------------------------------------------------------------

    def project(
        self, points: Any, uv_guess: Any = None, *, iterations: int = 50
    ) -> tuple[np.ndarray, np.ndarray]:
        """The nearest point of the surface within ``bounds``, by Newton iteration.

        Parameters
        ----------
        points : (..., 3) float
            Points in space.
        uv_guess : (..., 2) float, optional
            Starting (u, v) per point; by default the nearest of a 64 x 64 sample.
        iterations : int
            The most Newton steps.

        Returns
        -------
        uv : (..., 2) float64
            Native (u, v) of the foot points (wrapped into bounds in periodic
            directions, clamped to bounds in the others).
        distance : (...,) float64
            The distance from each point to its foot point.

        Notes
        -----
        Minimizes ``|S(u, v) - p|^2``: Gauss-Newton steps (first derivatives) with
        step halving, switching to full Newton (second derivatives) for the points
        that have not converged after a few steps. A local method: the start decides
        which local minimum it finds.
        """
        p = np.asarray(points, dtype=np.float64)
        if p.shape[-1:] != (3,):
            raise InputError(f"points must have shape (..., 3); got {p.shape}")
        lead = p.shape[:-1]
        p = p.reshape(-1, 3)
        if uv_guess is None:
            uv = self._seed(p)
        else:
            g = np.asarray(uv_guess, dtype=np.float64)
            if g.shape != lead + (2,):
                raise InputError(f"uv_guess must have shape {lead + (2,)}; got {g.shape}")
            uv = self._clamp(g.reshape(-1, 2).copy())
        if isinstance(self._eval, _BSplineSurface):
            uv, dist = self._eval.project(p, uv, self, iterations)
        else:
            uv, dist = self._newton(p, uv, iterations)
        return uv.reshape(lead + (2,)), dist.reshape(lead)

    def distance(self, points: Any, uv_guess: Any = None) -> np.ndarray:
        """Distance from each point to the surface (over ``bounds``).

        Parameters
        ----------
        points : (..., 3) float
        uv_guess : (..., 2) float, optional
            Native (u, v) near each point's foot (e.g. a grid's ``native_uv``).

        Returns
        -------
        (...,) float64
        """
        return self.project(points, uv_guess)[1]

    def distance_beyond(self, points: Any, uv_guess: Any, beyond: float) -> float:
        """The largest distance from the surface of the points farther than ``beyond``.

        Parameters
        ----------
        points : (..., 3) float
        uv_guess : (..., 2) float
            Native (u, v) near each point's foot (a grid's ``native_uv``).
        beyond : float
            The distance below which a point is not looked at further.

        Returns
        -------
        float
            The largest distance found above ``beyond``; 0.0 where every point is
            within it.

        Notes
        -----
        The distance to the surface point at each point's own (u, v) bounds its
        distance from above; only the points whose bound is beyond ``beyond`` are
        projected (:meth:`project` from their (u, v)), so a grid that lies on its
        surface costs one evaluation.
        """
        p = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        uv = np.asarray(uv_guess, dtype=np.float64).reshape(-1, 2)
        if len(p) != len(uv):
            raise InputError(f"{len(p)} points but {len(uv)} (u, v)")
        bound = np.linalg.norm(self.evaluate(uv) - p, axis=-1)
        far = np.flatnonzero(~(bound <= beyond))
        if far.size == 0:
            return 0.0
        _, dist = self.project(p[far], uv[far])
        found = float(np.fmin(dist, bound[far]).max())
        return found if found > beyond else 0.0

    def _seed(self, p: np.ndarray) -> np.ndarray:
        umin, umax, vmin, vmax = self.bounds
        uu, vv = np.meshgrid(np.linspace(umin, umax, 64), np.linspace(vmin, vmax, 64), indexing="ij")
        grid_uv = np.stack([uu, vv], axis=-1).reshape(-1, 2)
        from scipy.spatial import cKDTree  # here: scipy.spatial costs 0.3 s to import

        tree = cKDTree(self.evaluate(grid_uv))
        return grid_uv[tree.query(p)[1]].copy()

    def _clamp(self, uv: np.ndarray) -> np.ndarray:
        umin, umax, vmin, vmax = self.bounds
        for axis, (lo, hi), period in ((0, (umin, umax), self.periods[0]), (1, (vmin, vmax), self.periods[1])):
            if period is not None:
                uv[:, axis] = lo + np.mod(uv[:, axis] - lo, period)
            else:
                np.clip(uv[:, axis], lo, hi, out=uv[:, axis])
        return uv

    def _newton(self, p: np.ndarray, uv: np.ndarray, iterations: int):
        tol = 1e-15 * max(self.size, 1e-300)
        dist = np.linalg.norm(self.evaluate(uv) - p, axis=-1)
        active = np.arange(len(p))
        for it in range(iterations):
            if active.size == 0:
                break
            order = 1 if it < 6 else 2
            d = self.derivatives(uv[active], order=order)
            r = d[:, 0, 0] - p[active]
            su, sv = d[:, 1, 0], d[:, 0, 1]
            g = np.stack([np.einsum("ij,ij->i", r, su), np.einsum("ij,ij->i", r, sv)], axis=-1)
            a = np.einsum("ij,ij->i", su, su)
            b = np.einsum("ij,ij->i", su, sv)
            c = np.einsum("ij,ij->i", sv, sv)
            if order == 2:
                a2 = a + np.einsum("ij,ij->i", r, d[:, 2, 0])
                b2 = b + np.einsum("ij,ij->i", r, d[:, 1, 1])
                c2 = c + np.einsum("ij,ij->i", r, d[:, 0, 2])
                pd = (a2 > 0) & (a2 * c2 - b2 * b2 > 0)
                a, b, c = np.where(pd, a2, a), np.where(pd, b2, b), np.where(pd, c2, c)
            det = a * c - b * b
            scale = np.maximum(a + c, 1e-300)
            # A small ridge keeps the step finite where S_u x S_v vanishes (poles).
            ridge = 1e-14 * scale
            a, c = a + ridge, c + ridge
            det = a * c - b * b
            with np.errstate(invalid="ignore", divide="ignore"):
                step = -np.stack([c * g[:, 0] - b * g[:, 1], a * g[:, 1] - b * g[:, 0]], axis=-1)
                step /= det[:, None]
                # where the system is singular (a point on a pole), a gradient step
                bad = ~np.isfinite(step).all(axis=-1)
                if bad.any():
                    step[bad] = -g[bad] / scale[bad, None]
            step[~np.isfinite(step)] = 0.0
            old = dist[active]
            base = uv[active]
            accepted = np.zeros(active.size, dtype=bool)
            new_uv = base.copy()
            new_dist = old.copy()
            lam = 1.0
            for _ in range(12):
                todo = ~accepted
                if not todo.any():
                    break
                trial = self._clamp(base[todo] + lam * step[todo])
                td = np.linalg.norm(self.evaluate(trial) - p[active[todo]], axis=-1)
                ok = td <= old[todo]
                idx = np.flatnonzero(todo)[ok]
                new_uv[idx] = trial[ok]
                new_dist[idx] = td[ok]
                accepted[idx] = True
                lam *= 0.5
            moved = np.linalg.norm(
                (new_uv - base)[:, :1] * su + (new_uv - base)[:, 1:] * sv, axis=-1
            )
            uv[active] = new_uv
            dist[active] = new_dist
            keep = accepted & (moved > tol) & (old - new_dist > 1e-3 * tol)
            active = active[keep]
        return uv, dist


# -- helpers ------------------------------------------------------------------------


def _flat_uv(uv: Any) -> tuple[np.ndarray, tuple[int, ...]]:
    a = np.asarray(uv, dtype=np.float64)
    if a.shape[-1:] != (2,):
        raise InputError(f"uv must have shape (..., 2); got {a.shape}")
    return np.ascontiguousarray(a.reshape(-1, 2)), a.shape[:-1]


def _affine(location: TopLoc_Location) -> tuple[np.ndarray | None, np.ndarray | None]:
    if location.IsIdentity():
        return None, None
    trsf = location.Transformation()
    m = np.array([[trsf.Value(r, c) for c in range(1, 5)] for r in range(1, 4)])
    return m[:, :3].copy(), m[:, 3].copy()


def _face_bounds(face, geom: Geom_Surface) -> tuple[float, float, float, float]:
    if TopExp_Explorer(face, TopAbs_EDGE).More():
        bounds = tuple(float(b) for b in BRepTools.UVBounds_s(face))
    else:
        bounds = tuple(float(b) for b in geom.Bounds())
    if not all(math.isfinite(b) and abs(b) < _INFINITE for b in bounds):
        raise FaceError(f"the face's (u, v) bounds are unbounded: {bounds}")
    return bounds


def _size(surface: FaceSurface) -> float:
    umin, umax, vmin, vmax = surface.bounds
    # the (u, v) of a 33 x 33 ij-grid, row by row (meshgrid's, without its copies)
    uv = np.empty((33 * 33, 2))
    uv[:, 0] = np.repeat(np.linspace(umin, umax, 33), 33)
    uv[:, 1] = np.tile(np.linspace(vmin, vmax, 33), 33)
    with np.errstate(all="ignore"):  # non-finite sizes are refused by the caller
        pts = surface.evaluate(uv)
        # the extent a coordinate at a time: (n, 3).max(axis=0) loops over 3 numbers
        size = float(np.linalg.norm(np.array([pts[:, c].max() - pts[:, c].min() for c in range(3)])))
    return size if np.isfinite(pts).all() else math.inf


def _reals(array) -> np.ndarray:
    """An OpenCASCADE array of reals (TColStd_Array1OfReal) as a numpy array, read by
    ``np.fromiter`` over it (in index order): half the time of ``array.Value(i)`` index
    by index, and ``list(array)`` takes a hundred times as long (about 2 ms for a knot
    vector)."""
    return np.fromiter(array, dtype=np.float64, count=array.Length())


def _coords(p) -> np.ndarray:
    """A point or vector of OCP's, 3-D or 2-D, as a numpy array."""
    return np.array(p.Coord(), dtype=np.float64)


def _frame(ax) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Origin, X, Y, Z of a gp_Ax3 or gp_Ax2 (left-handed frames kept as they are)."""
    return _coords(ax.Location()), _coords(ax.XDirection()), _coords(ax.YDirection()), _coords(ax.Direction())


def _trig(t: np.ndarray, k: int) -> tuple[np.ndarray, np.ndarray]:
    """k-th derivatives of (cos t, sin t)."""
    shifted = t + k * (math.pi / 2)
    return np.cos(shifted), np.sin(shifted)


def _wrap(t: np.ndarray, first: float, period: float | None) -> np.ndarray:
    if period is None:
        return t
    return first + np.mod(t - first, period)


# -- surfaces -----------------------------------------------------------------------


def _surface_evaluator(geom: Geom_Surface):
    """A vectorized evaluator for ``geom`` in its own parameterization."""
    while isinstance(geom, Geom_RectangularTrimmedSurface):
        geom = geom.BasisSurface()
    if isinstance(geom, Geom_BezierSurface):
        # A Bezier patch is the B-spline on knots {0, 1}: the same parameterization.
        geom = GeomConvert.SurfaceToBSplineSurface_s(geom)
    if isinstance(geom, Geom_BSplineSurface):
        return _BSplineSurface(geom)
    if isinstance(geom, Geom_Plane):
        return _Plane(geom)
    if isinstance(geom, Geom_CylindricalSurface):
        r = geom.Radius()
        return _Rotational(geom.Position(), lambda v, l: _poly(v, l, (r,)), lambda v, l: _poly(v, l, (0.0, 1.0)))
    if isinstance(geom, Geom_ConicalSurface):
        r, s, c = geom.RefRadius(), math.sin(geom.SemiAngle()), math.cos(geom.SemiAngle())
        return _Rotational(geom.Position(), lambda v, l: _poly(v, l, (r, s)), lambda v, l: _poly(v, l, (0.0, c)))
    if isinstance(geom, Geom_SphericalSurface):
        r = geom.Radius()
        return _Rotational(geom.Position(), lambda v, l: r * _trig(v, l)[0], lambda v, l: r * _trig(v, l)[1])
    if isinstance(geom, Geom_ToroidalSurface):
        big, small = geom.MajorRadius(), geom.MinorRadius()
        return _Rotational(
            geom.Position(),
            lambda v, l: (big if l == 0 else 0.0) + small * _trig(v, l)[0],
            lambda v, l: small * _trig(v, l)[1],
        )
    if isinstance(geom, Geom_SurfaceOfRevolution):
        return _Revolution(geom, curve_evaluator(geom.BasisCurve()))
    if isinstance(geom, Geom_SurfaceOfLinearExtrusion):
        return _Extrusion(geom, curve_evaluator(geom.BasisCurve()))
    return _LoopSurface(geom)


def _poly(t: np.ndarray, l: int, coef: tuple[float, ...]) -> np.ndarray:
    """l-th derivative of the polynomial sum(coef[i] t^i)."""
    out = np.zeros_like(t)
    for i, c in enumerate(coef):
        if i >= l and c != 0.0:
            out = out + c * math.perm(i, l) * t ** (i - l)
    return out


@jit(inline="always")
def _span(t, p, x):
    """Knot span of x (as NdBSpline with extrapolate=True: the end spans go on)."""
    lo, hi = p, t.size - p - 2
    if x >= t[hi + 1]:
        return hi
    if x < t[lo + 1]:
        return lo
    while hi - lo > 1:  # t[lo] <= x < t[hi + 1]
        mid = (lo + hi) // 2
        if x < t[mid]:
            hi = mid - 1
        elif x >= t[mid + 1]:
            lo = mid + 1
        else:
            return mid
    return hi if x >= t[hi] else lo


@jit(inline="always")
def _span_from(t, p, x, guess):
    """:func:`_span` of x, tried first at ``guess`` (a neighbouring point's span): the
    same span (the one k with t[k] <= x < t[k + 1], the end spans going on), without
    the search where the guess holds it."""
    lo, hi = p, t.size - p - 2
    if guess <= lo:
        if x < t[lo + 1]:
            return lo
    elif guess >= hi:
        if x >= t[hi]:
            return hi
    elif t[guess] <= x and x < t[guess + 1]:
        return guess
    return _span(t, p, x)


@jit(inline="always")
def _basis(t, p, k, x, out, left, right):
    """The p + 1 non-zero B-spline basis functions at x in span k (Piegl & Tiller A2.2)."""
    out[0] = 1.0
    for j in range(1, p + 1):
        left[j] = x - t[k + 1 - j]
        right[j] = t[k + j] - x
        saved = 0.0
        for r in range(j):
            temp = out[r] / (right[r + 1] + left[j - r])
            out[r] = saved + right[r + 1] * temp
            saved = left[j - r] * temp
        out[j] = saved


def _spans_vectorized(t, p, x):
    """:func:`_span` of every x: the span k in [p, t.size - p - 2] with t[k] <= x < t[k + 1]
    (the end spans go on; NaN in the last, whose points are NaN all the same)."""
    return np.clip(np.searchsorted(t, x, side="right") - 1, p, t.size - p - 2)


def _basis_vectorized(t, p, k, x):
    """:func:`_basis` of every x: (p + 1, n), the same operations in the same order."""
    out = np.empty((p + 1, x.size))
    left = np.empty((p + 1, x.size))
    right = np.empty((p + 1, x.size))
    out[0] = 1.0
    for j in range(1, p + 1):
        left[j] = x - t[k + 1 - j]
        right[j] = t[k + j] - x
        saved = 0.0
        for r in range(j):
            temp = out[r] / (right[r + 1] + left[j - r])
            out[r] = saved + right[r + 1] * temp
            saved = left[j - r] * temp
        out[j] = saved
    return out


def _de_boor_vectorized(tu, tv, pu, pv, coef, uv, out):
    """:func:`_de_boor` across the points with numpy (its operations, its bits)."""
    x, y = uv[:, 0], uv[:, 1]
    ku = _spans_vectorized(tu, pu, x)
    kv = _spans_vectorized(tv, pv, y)
    with np.errstate(all="ignore"):  # quiet, as compiled (non-finite parameters)
        bu = _basis_vectorized(tu, pu, ku, x)
        bv = _basis_vectorized(tv, pv, kv, y)
        terms = _control_points(coef, ku - pu, kv - pv, pu, pv)  # (d, terms, n)
        terms *= (bu[:, None] * bv[None, :]).reshape(terms.shape[1:])
        out[:] = _sum_in_order(terms).T


def _control_points(coef: np.ndarray, iu: np.ndarray, iv: np.ndarray, pu: int, pv: int) -> np.ndarray:
    """(d, (pu + 1)(pv + 1), n): the control points coef[iu + a, iv + b] of each point,
    a major and b minor as the de Boor loops take them (one gather: ``np.take``)."""
    nv, d = coef.shape[1], coef.shape[2]
    rows = (iu + np.arange(pu + 1)[:, None]) * nv  # (pu + 1, n)
    index = rows[:, None, :] + (iv + np.arange(pv + 1)[:, None])[None, :, :]  # (pu + 1, pv + 1, n)
    flat = np.ascontiguousarray(coef.reshape(-1, d).T)  # (d, nu * nv)
    return np.take(flat, index.reshape(-1, len(iu)), axis=1)


def _sum_in_order(terms: np.ndarray) -> np.ndarray:
    """(d, t, n) -> (d, n): 0.0 plus ``terms[:, q]`` for q in order, as the loops add
    them (a sequential sum, from 0.0: -0.0 terms give 0.0 there too)."""
    total = np.zeros((terms.shape[0], terms.shape[2]))
    for q in range(terms.shape[1]):
        total += terms[:, q]
    return total


def _de_boor_work(tu, tv, pu, pv, coef, uv, out):
    """The microseconds of :func:`_de_boor_vectorized`: about 5 us a numpy call, and the
    points' share."""
    calls = 2 * (pu + 1) * (pv + 1) + 3 * (pu * pu + pv * pv) + 10
    return int(calls * (5 + uv.shape[0] * coef.shape[2] / 400))


@jit(work=_de_boor_work, vectorized=_de_boor_vectorized)
def _de_boor(tu, tv, pu, pv, coef, uv, out):
    """Tensor-product B-spline points: coef (nu, nv, d), d = 3 or 4 (homogeneous),
    uv (n, 2) -> out (n, d).

    Points of a background come in lines: each point's span is looked for first where
    its predecessor's was, and where its u (or v) is its predecessor's, bit for bit
    (along a u- or v-line), that parameter's basis functions are its predecessor's. The
    same functions of the same parameters: the same bits, with less work. (Equal and
    nonzero is bit for bit: 0.0 == -0.0, NaN is equal to nothing.)
    """
    bu = np.empty(pu + 1)
    bv = np.empty(pv + 1)
    left = np.empty(max(pu, pv) + 1)
    right = np.empty(max(pu, pv) + 1)
    d = coef.shape[2]
    ku, kv = pu, pv
    for n in range(uv.shape[0]):
        x0 = uv[n, 0]
        y0 = uv[n, 1]
        if n == 0 or not (x0 == uv[n - 1, 0] and x0 != 0.0):
            ku = _span_from(tu, pu, x0, ku)
            _basis(tu, pu, ku, x0, bu, left, right)
        if n == 0 or not (y0 == uv[n - 1, 1] and y0 != 0.0):
            kv = _span_from(tv, pv, y0, kv)
            _basis(tv, pv, kv, y0, bv, left, right)
        x = y = z = h = 0.0
        for a in range(pu + 1):
            row = coef[ku - pu + a]
            for b in range(pv + 1):
                wgt = bu[a] * bv[b]
                c = row[kv - pv + b]
                x += wgt * c[0]
                y += wgt * c[1]
                z += wgt * c[2]
                if d == 4:
                    h += wgt * c[3]
        out[n, 0] = x
        out[n, 1] = y
        out[n, 2] = z
        if d == 4:
            out[n, 3] = h


@jit(inline="always")
def _interval(t, p, x):
    """scipy's ``_find_interval`` as NdBSpline calls it (extrapolating, the search from
    span p): the last span l in [p, n - 1] with t[l] <= x, p below the first; -1 for NaN."""
    if x != x:
        return -1
    # scipy scans up from t[p + 1] to the first knot above x (at most t[last]); on
    # non-decreasing knots that is the bisection below, the same span
    lo, hi = p + 1, t.size - p - 1
    while lo < hi:
        mid = (lo + hi) // 2
        if x >= t[mid]:
            lo = mid + 1
        else:
            hi = mid
    return lo - 1


@jit(inline="always")
def _interval_from(t, p, x, guess):
    """:func:`_interval` of x, tried first at ``guess`` (the last point's): the same span
    (the last l in [p, t.size - p - 2] with t[l] <= x, p below the first; -1 for NaN),
    without the search where the guess is it."""
    lo, hi = p, t.size - p - 2
    if guess == lo:
        if x < t[lo + 1]:
            return lo
    elif guess == hi:
        if x >= t[hi]:
            return hi
    elif lo < guess < hi and t[guess] <= x and x < t[guess + 1]:
        return guess
    return _interval(t, p, x)


@jit(inline="always")
def _basis_d(t, p, ell, x, m, h, hh):
    """The p + 1 non-zero B-spline basis functions' m-th derivatives at x in span ell:
    scipy's ``_deBoor_D``, operation for operation (NdBSpline's bits)."""
    h[0] = 1.0
    for j in range(1, p - m + 1):
        for q in range(j):
            hh[q] = h[q]
        h[0] = 0.0
        for n in range(1, j + 1):
            xb = t[ell + n]
            xa = t[ell + n - j]
            if xb == xa:
                h[n] = 0.0
                continue
            w = hh[n - 1] / (xb - xa)
            h[n - 1] += w * (xb - x)
            h[n] = w * (x - xa)
    for j in range(p - m + 1, p + 1):
        for q in range(j):
            hh[q] = h[q]
        h[0] = 0.0
        for n in range(1, j + 1):
            xb = t[ell + n]
            xa = t[ell + n - j]
            if xb == xa:
                h[m] = 0.0  # sic: scipy's
                continue
            w = j * hh[n - 1] / (xb - xa)
            h[n - 1] -= w
            h[n] = w


def _intervals_vectorized(t, p, x):
    """:func:`_interval` of every x (-1 for NaN)."""
    # np.minimum and np.maximum: np.clip takes 10 us on a pcurve's 65 parameters
    k = np.minimum(np.maximum(np.searchsorted(t, x, side="right"), p + 1), t.size - p - 1) - 1
    k[np.isnan(x)] = -1
    return k


def _basis_d_vectorized(t, p, ell, x, top):
    """:func:`_basis_d` of every x for each m up to ``top``: a list of (p + 1, n), the
    same operations in the same order. The first loop's steps that several m share
    (j up to p - m) are done once."""
    # the knots t[ell + 1 - p] ... t[ell + p] of every x, and their offsets from it
    knots = t[ell + np.arange(1 - p, p + 1)[:, None]]  # (2p, n)
    rise, fall = x - knots, knots - x
    h = np.empty((p + 1, x.size))
    h[0] = 1.0
    out = [None] * (top + 1)
    for j in range(1, p - top + 1):
        _basis_d_rise(knots, rise, fall, p, j, h)
    for m in range(top, -1, -1):  # h: the first loop done up to j = p - m
        g = h.copy()
        for j in range(p - m + 1, p + 1):
            g = _basis_d_step(t, ell, j, g, m)
        out[m] = g
        if m > 0:
            _basis_d_rise(knots, rise, fall, p, p - m + 1, h)
    return out


def _basis_d_rise(knots, rise, fall, p, j, h):
    """One step j of :func:`_basis_d`'s first loop, in place on h, for every x and every
    n at once: its n-th pass sets ``h[n] = w_n (x - xa_n)`` and adds ``w_n (xb_n - x)``
    to ``h[n - 1]``, with ``w_n`` from the step's old h alone, so the passes' results
    are their own (each entry gets its operations in the loop's order). Where the
    knots coincide (same) the pass only sets ``h[n] = 0``."""
    a, b = slice(p - j, p), slice(p, p + j)  # rows of xa_n = t[ell + n - j], xb_n = t[ell + n]
    same = knots[b] == knots[a]
    w = h[:j] / (knots[b] - knots[a])
    up = w * rise[a]
    down = w * fall[b]
    h[0] = 0.0
    if same.any():
        h[1 : j + 1] = np.where(same, 0.0, up)
        h[:j] = np.where(same, h[:j], h[:j] + down)
    else:
        h[1 : j + 1] = up
        h[:j] += down


def _basis_d_step(t, ell, j, h, m):
    """One step j of :func:`_basis_d`'s second loop (the m-th derivative's), on every x;
    where knots coincide (same) the division is not used."""
    hh = h[:j].copy()
    h[0] = 0.0
    for n in range(1, j + 1):
        xb = t[ell + n]
        xa = t[ell + n - j]
        same = xb == xa
        w = j * hh[n - 1] / (xb - xa)
        if same.any():
            h[n - 1] = np.where(same, h[n - 1], h[n - 1] - w)
            h[n] = np.where(same, h[n], w)
            h[m] = np.where(same, 0.0, h[m])  # sic: scipy's
        else:
            h[n - 1] = h[n - 1] - w
            h[n] = w
    return h


def _de_boor_derivatives_vectorized(tu, tv, pu, pv, coef, uv, order, out):
    """:func:`_de_boor_derivatives` across the points with numpy (its operations, its bits)."""
    x, y = uv[:, 0], uv[:, 1]
    ku = _intervals_vectorized(tu, pu, x)
    kv = _intervals_vectorized(tv, pv, y)
    bad = (ku < 0) | (kv < 0)
    # NaN points: any span for the arithmetic, their derivatives NaN at the end
    su, sv = np.where(bad, pu, ku), np.where(bad, pv, kv)
    out[:] = 0.0
    with np.errstate(all="ignore"):  # quiet, as compiled (non-finite parameters)
        bu = _basis_d_vectorized(tu, pu, su, x, min(order, pu))
        bv = _basis_d_vectorized(tv, pv, sv, y, min(order, pv))
        points = _control_points(coef, su - pu, sv - pv, pu, pv)  # (d, terms, n)
        for k in range(min(order, pu) + 1):
            for l in range(min(order, pv) + 1):
                acc = _sum_in_order(points * (bu[k][:, None] * bv[l][None, :]).reshape(points.shape[1:]))
                acc[:, bad] = np.nan
                out[:, k, l] = acc.T


def _de_boor_derivatives_work(tu, tv, pu, pv, coef, uv, order, out):
    """The microseconds of :func:`_de_boor_derivatives_vectorized`."""
    terms = (min(order, pu) + 1) * (min(order, pv) + 1) * (pu + 1) * (pv + 1)
    calls = 2 * terms + 8 * (order + 1) * (pu * pu + pv * pv) + 20
    return int(calls * (5 + uv.shape[0] * coef.shape[2] / 400))


@jit(work=_de_boor_derivatives_work, vectorized=_de_boor_derivatives_vectorized)
def _de_boor_derivatives(tu, tv, pu, pv, coef, uv, order, out):
    """Tensor-product B-spline derivatives, as scipy's NdBSpline evaluates them (the same
    operations in the same order: its bits): coef (nu, nv, d), d = 3 or 4, uv (n, 2) -> out
    (n, order + 1, order + 1, d), ``out[:, k, l]`` = d^(k+l) / du^k dv^l (zero where k
    or l is above the degree)."""
    # each derivative's basis once per point (NdBSpline makes them again for each (k, l)),
    # and not again where u (or v) is the last point's whose basis was made, bit for bit
    # (equal and nonzero): along a loop's iso-parametric edges, a grid's lines; each
    # span looked for first at the last point's (the same span, as _de_boor's)
    bu = np.empty((order + 1, 2 * pu + 2))
    bv = np.empty((order + 1, 2 * pv + 2))
    d = coef.shape[2]
    ku = kv = -1
    made_u = made_v = np.nan  # the parameters bu and bv are made for (none yet)
    for n in range(uv.shape[0]):
        x, y = uv[n, 0], uv[n, 1]
        ku = _interval_from(tu, pu, x, ku)
        kv = _interval_from(tv, pv, y, kv)
        if ku >= 0 and kv >= 0:
            if not (x == made_u and x != 0.0):
                for m in range(min(order, pu) + 1):
                    _basis_d(tu, pu, ku, x, m, bu[m, : pu + 1], bu[m, pu + 1 :])
                made_u = x
            if not (y == made_v and y != 0.0):
                for m in range(min(order, pv) + 1):
                    _basis_d(tv, pv, kv, y, m, bv[m, : pv + 1], bv[m, pv + 1 :])
                made_v = y
        for k in range(order + 1):
            for l in range(order + 1):
                if k > pu or l > pv or ku < 0 or kv < 0:
                    fill = np.nan if k <= pu and l <= pv else 0.0
                    for c in range(d):
                        out[n, k, l, c] = fill
                    continue
                # the sums in registers, from 0.0, the terms in the same order
                x = y = z = h = 0.0
                for a in range(pu + 1):
                    row = coef[ku - pu + a]
                    for b in range(pv + 1):
                        factor = bu[k, a] * bv[l, b]
                        cc = row[kv - pv + b]
                        x += cc[0] * factor
                        y += cc[1] * factor
                        z += cc[2] * factor
                        if d == 4:
                            h += cc[3] * factor
                out[n, k, l, 0] = x
                out[n, k, l, 1] = y
                out[n, k, l, 2] = z
                if d == 4:
                    out[n, k, l, 3] = h


@jit()  # not inlined: it is called twice, and compiled once (a third of the kernel's compile time)
def _surface_d2(tu, tv, pu, pv, coef, rational, matrix, shift, u, v, bu, bv, h, out):
    """The point and first and second derivatives of a B-spline surface at (u, v), in
    model space (``matrix`` and ``shift``: the face's location): ``out[k, l]`` =
    d^(k+l) S / du^k dv^l, k + l <= 2 (NaN at a NaN parameter). ``h`` (3, 3, d), ``bu``
    (3, 2 pu + 2) and ``bv`` (3, 2 pv + 2) are scratch."""
    ku = _interval(tu, pu, u)
    kv = _interval(tv, pv, v)
    d = coef.shape[2]
    if ku < 0 or kv < 0:
        for k in range(3):
            for l in range(3):
                for c in range(3):
                    out[k, l, c] = np.nan
        return
    for m in range(3):
        if m <= pu:
            _basis_d(tu, pu, ku, u, m, bu[m, : pu + 1], bu[m, pu + 1 :])
        if m <= pv:
            _basis_d(tv, pv, kv, v, m, bv[m, : pv + 1], bv[m, pv + 1 :])
    for k in range(3):
        for l in range(3 - k):
            for c in range(d):
                h[k, l, c] = 0.0
            if k > pu or l > pv:
                continue
            for a in range(pu + 1):
                row = coef[ku - pu + a]
                for b in range(pv + 1):
                    factor = bu[k, a] * bv[l, b]
                    cc = row[kv - pv + b]
                    for c in range(d):
                        h[k, l, c] += cc[c] * factor
    if rational:
        # Leibniz on A = w S (Piegl & Tiller, algorithm A4.4), up to second order
        w = h[0, 0, 3]
        if w == 0.0:  # no point there (corrupt weights): NaN, without dividing by zero
            w = np.nan
        for c in range(3):
            s00 = h[0, 0, c] / w
            s10 = (h[1, 0, c] - h[1, 0, 3] * s00) / w
            s01 = (h[0, 1, c] - h[0, 1, 3] * s00) / w
            h[2, 0, c] = (h[2, 0, c] - 2.0 * h[1, 0, 3] * s10 - h[2, 0, 3] * s00) / w
            h[1, 1, c] = (h[1, 1, c] - h[1, 0, 3] * s01 - h[0, 1, 3] * s10 - h[1, 1, 3] * s00) / w
            h[0, 2, c] = (h[0, 2, c] - 2.0 * h[0, 1, 3] * s01 - h[0, 2, 3] * s00) / w
            h[0, 0, c], h[1, 0, c], h[0, 1, c] = s00, s10, s01
    for k in range(3):
        for l in range(3 - k):
            for r in range(3):
                acc = 0.0
                for c in range(3):
                    acc += matrix[r, c] * h[k, l, c]
                out[k, l, r] = acc + (shift[r] if k == 0 and l == 0 else 0.0)


@jit(inline="always")
def _into_bounds(x, lo, hi, period):
    """x wrapped into [lo, lo + period) where ``period`` > 0, clamped to [lo, hi] elsewhere."""
    if period > 0.0:
        return lo + (x - lo) % period
    return min(max(x, lo), hi)


@jit(inline="always")
def _wrapped(x, first, period):
    """x in the spline's one period from ``first`` (as :func:`_wrap`), where ``period`` > 0."""
    if period > 0.0:
        return first + (x - first) % period
    return x


def _project_work(tu, tv, pu, pv, coef, rational, matrix, shift, firsts, periods, bounds, size, points, uv,
                  iterations, dist):
    """The microseconds of :func:`_project_bspline` uncompiled: about 20 us a basis
    function's term a surface evaluation, a few evaluations an iteration."""
    return int(points.shape[0] * min(iterations, 10) * 3 * (60 + 20 * (pu + 1) * (pv + 1)))


@jit(work=_project_work)
def _project_bspline(tu, tv, pu, pv, coef, rational, matrix, shift, firsts, periods, bounds, size, points, uv,
                     iterations, dist):
    """Foot points of ``points`` (n, 3) on a B-spline surface by Newton iteration from
    ``uv`` (n, 2), in place, and their distances ``dist`` (n,): the iteration of
    :meth:`FaceSurface.project` point by point (Gauss-Newton steps, full Newton steps
    from the seventh where the Hessian is positive definite, step halving, (u, v)
    wrapped or clamped into ``bounds``). ``periods``: the face's periods in u and v
    (0 where not periodic); ``firsts`` and the spline's own periods (0 where not
    periodic) wrap parameters into the spline's first period as it is evaluated."""
    d = coef.shape[2]
    bu = np.empty((3, 2 * pu + 2))
    bv = np.empty((3, 2 * pv + 2))
    h = np.empty((3, 3, d))
    cur = np.empty((3, 3, 3))
    trial = np.empty((3, 3, 3))
    tol = 1e-15 * max(size, 1e-300)
    for n in range(points.shape[0]):
        px, py, pz = points[n, 0], points[n, 1], points[n, 2]
        u = _into_bounds(uv[n, 0], bounds[0], bounds[1], periods[0])
        v = _into_bounds(uv[n, 1], bounds[2], bounds[3], periods[1])
        _surface_d2(tu, tv, pu, pv, coef, rational, matrix, shift, _wrapped(u, firsts[0], periods[2]),
                    _wrapped(v, firsts[1], periods[3]), bu, bv, h, cur)
        best = math.sqrt((cur[0, 0, 0] - px) ** 2 + (cur[0, 0, 1] - py) ** 2 + (cur[0, 0, 2] - pz) ** 2)
        for it in range(iterations):
            rx, ry, rz = cur[0, 0, 0] - px, cur[0, 0, 1] - py, cur[0, 0, 2] - pz
            su, sv = cur[1, 0], cur[0, 1]
            gu = rx * su[0] + ry * su[1] + rz * su[2]
            gv = rx * sv[0] + ry * sv[1] + rz * sv[2]
            a = su[0] * su[0] + su[1] * su[1] + su[2] * su[2]
            b = su[0] * sv[0] + su[1] * sv[1] + su[2] * sv[2]
            c = sv[0] * sv[0] + sv[1] * sv[1] + sv[2] * sv[2]
            if it >= 6:
                a2 = a + rx * cur[2, 0, 0] + ry * cur[2, 0, 1] + rz * cur[2, 0, 2]
                b2 = b + rx * cur[1, 1, 0] + ry * cur[1, 1, 1] + rz * cur[1, 1, 2]
                c2 = c + rx * cur[0, 2, 0] + ry * cur[0, 2, 1] + rz * cur[0, 2, 2]
                if a2 > 0.0 and a2 * c2 - b2 * b2 > 0.0:
                    a, b, c = a2, b2, c2
            scale = max(a + c, 1e-300)
            # a small ridge keeps the step finite where S_u x S_v vanishes (poles)
            a += 1e-14 * scale
            c += 1e-14 * scale
            det = a * c - b * b
            du = dv = np.nan
            if det != 0.0:  # (both modes: numba would raise where numpy gives inf)
                du = -(c * gu - b * gv) / det
                dv = -(a * gv - b * gu) / det
            if not (math.isfinite(du) and math.isfinite(dv)):
                du, dv = -gu / scale, -gv / scale  # a gradient step where the system is singular
            if not math.isfinite(du):
                du = 0.0
            if not math.isfinite(dv):
                dv = 0.0
            lam = 1.0
            accepted = False
            nu, nv, found = u, v, best
            for _ in range(12):
                u1 = _into_bounds(u + lam * du, bounds[0], bounds[1], periods[0])
                v1 = _into_bounds(v + lam * dv, bounds[2], bounds[3], periods[1])
                _surface_d2(tu, tv, pu, pv, coef, rational, matrix, shift, _wrapped(u1, firsts[0], periods[2]),
                            _wrapped(v1, firsts[1], periods[3]), bu, bv, h, trial)
                td = math.sqrt((trial[0, 0, 0] - px) ** 2 + (trial[0, 0, 1] - py) ** 2 + (trial[0, 0, 2] - pz) ** 2)
                if td <= best:
                    nu, nv, found, accepted = u1, v1, td, True
                    break
                lam *= 0.5
            if not accepted:
                break
            mu, mv = nu - u, nv - v
            moved = math.sqrt((mu * su[0] + mv * sv[0]) ** 2 + (mu * su[1] + mv * sv[1]) ** 2
                              + (mu * su[2] + mv * sv[2]) ** 2)
            gain = best - found
            u, v, best = nu, nv, found
            for k in range(3):
                for l in range(3 - k):
                    for r in range(3):
                        cur[k, l, r] = trial[k, l, r]
            if moved <= tol or gain <= 1e-3 * tol:
                break
        uv[n, 0], uv[n, 1] = u, v
        dist[n] = best


def _check_spline(knots: tuple[np.ndarray, ...], coef: np.ndarray, degrees: tuple[int, ...]) -> None:
    """Raise ValueError where scipy's NdBSpline would refuse the spline, before it is
    made (its checks: too few knots, decreasing or non-finite knots, a single internal
    knot, coefficients that do not match)."""
    for axis, (t, k) in enumerate(zip(knots, degrees)):
        n = t.size - k - 1
        if n < k + 1:
            raise ValueError(f"need at least {2 * k + 2} knots for degree {k} in dimension {axis}")
        if (np.diff(t) < 0).any() or not np.isfinite(t).all():
            raise ValueError(f"knots in dimension {axis} must be finite and non-decreasing")
        if t[k] == t[n]:  # sorted: one distinct value (np.unique would import numpy.ma)
            raise ValueError(f"need at least two internal knots in dimension {axis}")
        if coef.shape[axis] != n:
            raise ValueError(f"{coef.shape[axis]} coefficients for {t.size} knots of degree {k} in dimension {axis}")


class _BSplineSurface:
    """Homogeneous control points: points by a compiled de Boor loop, derivatives by
    a compiled loop of scipy's NdBSpline's operations."""

    def __init__(self, geom: Geom_BSplineSurface) -> None:
        geom = geom.Copy()
        self.periods = []
        self.firsts = []
        for periodic, period, setter, first in (
            (geom.IsUPeriodic(), geom.UPeriod, geom.SetUNotPeriodic, geom.Bounds()[0]),
            (geom.IsVPeriodic(), geom.VPeriod, geom.SetVNotPeriodic, geom.Bounds()[2]),
        ):
            self.periods.append(float(period()) if periodic else None)
            self.firsts.append(float(first))
            if periodic:
                # The same surface and parameters over one period, as a plain B-spline.
                setter()
        nu, nv = geom.NbUPoles(), geom.NbVPoles()
        # the poles' coordinates copied into one array of reals by OpenCASCADE (row by
        # row, as Poles()(i, j).Coord() gives them), read at once: half the time of a
        # tuple per pole
        flat = TColStd_Array1OfReal(1, 3 * nu * nv)
        BSplSLib.SetPoles_s(geom.Poles(), flat, True)
        xyz = np.fromiter(flat, dtype=np.float64, count=3 * nu * nv).reshape(nu, nv, 3)
        self.rational = bool(geom.IsURational() or geom.IsVRational())
        if self.rational:
            weight = geom.Weights().Value
            w = np.array([weight(i, j) for i in range(1, nu + 1) for j in range(1, nv + 1)], dtype=np.float64)
            w = w.reshape(nu, nv)
            coef = np.concatenate([xyz * w[..., None], w[..., None]], axis=-1)
        else:
            coef = xyz
        tu, tv = _reals(geom.UKnotSequence()), _reals(geom.VKnotSequence())
        self.degrees = (geom.UDegree(), geom.VDegree())
        self.knots = (tu, tv)
        self.coef = np.ascontiguousarray(coef, dtype=np.float64)
        _check_spline(self.knots, self.coef, self.degrees)

    def derivs(self, uv: np.ndarray, order: int) -> np.ndarray:
        if self.periods[0] is not None or self.periods[1] is not None:
            uv = np.stack(
                [_wrap(uv[:, 0], self.firsts[0], self.periods[0]), _wrap(uv[:, 1], self.firsts[1], self.periods[1])],
                axis=-1,
            )
        x = uv
        n = len(uv)
        if order == 0:
            # points only: compiled de Boor, about 5x faster than NdBSpline here
            tu, tv = self.knots
            out = np.empty((n, self.coef.shape[-1]))
            _de_boor(tu, tv, self.degrees[0], self.degrees[1], self.coef, np.ascontiguousarray(x), out)
            if self.rational:
                out = out[:, :3] / out[:, 3:]
            return out[:, None, None, :]
        h = np.empty((n, order + 1, order + 1, self.coef.shape[-1]))
        tu, tv = self.knots
        _de_boor_derivatives(tu, tv, self.degrees[0], self.degrees[1], self.coef, np.ascontiguousarray(x), order, h)
        if not self.rational:
            return h
        # Leibniz on A = w S (Piegl & Tiller, algorithm A4.4).
        a, w = h[..., :3], h[..., 3]
        s = np.zeros((n, order + 1, order + 1, 3))
        w0 = w[:, 0, 0, None]
        for k in range(order + 1):
            for l in range(order + 1):
                acc = a[:, k, l].copy()
                for i in range(k + 1):
                    for j in range(l + 1):
                        if i or j:
                            acc -= math.comb(k, i) * math.comb(l, j) * w[:, i, j, None] * s[:, k - i, l - j]
                s[:, k, l] = acc / w0
        return s

    def project(self, p: np.ndarray, uv: np.ndarray, surface: FaceSurface, iterations: int):
        """:meth:`FaceSurface.project` by the compiled iteration (:func:`_project_bspline`)."""
        matrix = np.eye(3) if surface._matrix is None else surface._matrix
        shift = np.zeros(3) if surface._shift is None else surface._shift
        periods = np.array([surface.periods[0] or 0.0, surface.periods[1] or 0.0,
                            self.periods[0] or 0.0, self.periods[1] or 0.0])  # fmt: skip
        uv = np.ascontiguousarray(uv, dtype=np.float64).copy()
        dist = np.empty(len(p))
        tu, tv = self.knots
        _project_bspline(tu, tv, self.degrees[0], self.degrees[1], self.coef, self.rational, matrix, shift,
                         np.array(self.firsts), periods, np.array(surface.bounds), surface.size,
                         np.ascontiguousarray(p), uv, iterations, dist)  # fmt: skip
        return uv, dist


class _Plane:
    def __init__(self, geom: Geom_Plane) -> None:
        self.o, self.x, self.y, _ = _frame(geom.Position())

    def derivs(self, uv: np.ndarray, order: int) -> np.ndarray:
        u, v = uv[:, 0], uv[:, 1]
        d = np.zeros((len(u), order + 1, order + 1, 3))
        d[:, 0, 0] = self.o + u[:, None] * self.x + v[:, None] * self.y
        if order >= 1:
            d[:, 1, 0] = self.x
            d[:, 0, 1] = self.y
        return d


class _Rotational:
    """O + f(v) (cos u X + sin u Y) + g(v) Z: cylinders, cones, spheres, tori.

    ``f(v, l)`` and ``g(v, l)`` return the l-th derivatives of f and g.
    """

    def __init__(self, ax3, f, g) -> None:
        self.o, self.x, self.y, self.z = _frame(ax3)
        self.f, self.g = f, g

    def derivs(self, uv: np.ndarray, order: int) -> np.ndarray:
        u, v = uv[:, 0], uv[:, 1]
        d = np.zeros((len(u), order + 1, order + 1, 3))
        for k in range(order + 1):
            cu, su = _trig(u, k)
            radial = cu[:, None] * self.x + su[:, None] * self.y
            for l in range(order + 1):
                f = np.broadcast_to(self.f(v, l), u.shape)
                d[:, k, l] = f[:, None] * radial
                if k == 0:
                    g = np.broadcast_to(self.g(v, l), u.shape)
                    d[:, k, l] += g[:, None] * self.z
        d[:, 0, 0] += self.o
        return d


class _Revolution:
    """A curve C(v) rotated by the angle u about an axis."""

    def __init__(self, geom: Geom_SurfaceOfRevolution, curve) -> None:
        axis = geom.Axis()
        self.o = _coords(axis.Location())
        self.a = _coords(axis.Direction())
        self.curve = curve

    def derivs(self, uv: np.ndarray, order: int) -> np.ndarray:
        u, v = uv[:, 0], uv[:, 1]
        c = self.curve.derivs(v, order)  # (n, order + 1, 3)
        q = c.copy()
        q[:, 0] -= self.o
        along = np.einsum("nlj,j->nl", q, self.a)[..., None] * self.a  # (n, order+1, 3)
        perp = q - along
        cross = np.cross(self.a, q)
        d = np.zeros((len(u), order + 1, order + 1, 3))
        for k in range(order + 1):
            cu, su = _trig(u, k)
            d[:, k] = cu[:, None, None] * perp + su[:, None, None] * cross
            if k == 0:
                d[:, k] += along
        d[:, 0, 0] += self.o
        return d


class _Extrusion:
    """A curve C(u) swept along a direction: C(u) + v D."""

    def __init__(self, geom: Geom_SurfaceOfLinearExtrusion, curve) -> None:
        self.dir = _coords(geom.Direction())
        self.curve = curve

    def derivs(self, uv: np.ndarray, order: int) -> np.ndarray:
        u, v = uv[:, 0], uv[:, 1]
        d = np.zeros((len(u), order + 1, order + 1, 3))
        d[:, :, 0] = self.curve.derivs(u, order)
        d[:, 0, 0] += v[:, None] * self.dir
        if order >= 1:
            d[:, 0, 1] = self.dir
        return d


class _LoopSurface:
    """OpenCASCADE's own evaluation, one point at a time (the slow fallback)."""

    def __init__(self, geom: Geom_Surface) -> None:
        self.geom = geom

    def derivs(self, uv: np.ndarray, order: int) -> np.ndarray:
        u, v = uv[:, 0], uv[:, 1]
        d = np.zeros((len(u), order + 1, order + 1, 3))
        geom = self.geom
        p = gp_Pnt()
        for n, (a, b) in enumerate(zip(u.tolist(), v.tolist())):
            geom.D0(a, b, p)
            d[n, 0, 0] = p.X(), p.Y(), p.Z()
            for k in range(order + 1):
                for l in range(order + 1):
                    if k or l:
                        d[n, k, l] = _coords(geom.DN(a, b, k, l))
        return d


# -- curves: the basis curves of swept surfaces, and pcurves ----------------------------


def curve_evaluator(curve):
    """A vectorized evaluator of a 3-D or 2-D curve in its own parameterization.

    One evaluator serves the basis curves of swept surfaces (``Geom_Curve``) and the
    pcurves of edges on faces (``Geom2d_Curve``): both come in the same types and the
    same parameterizations.

    Parameters
    ----------
    curve : OCP Geom_Curve or Geom2d_Curve
        Trimmed curves are evaluated as their basis curve (the same parameterization).

    Returns
    -------
    evaluator
        ``evaluator.derivs(t (n,) float, order) -> (n, order + 1, dim) float``, the
        k-th derivative at ``[:, k]`` (dim 3 or 2). B-spline and Bezier curves (rational
        ones with their weights, periodic ones wrapped into their first period), lines,
        circles, ellipses, hyperbolas and parabolas are evaluated with numpy or compiled
        loops; anything else (offset curves, ...) point by point by OpenCASCADE.

    Raises
    ------
    ValueError
        A B-spline whose knots or poles cannot be a spline (corrupt geometry).
    """
    while isinstance(curve, (Geom_TrimmedCurve, Geom2d_TrimmedCurve)):
        curve = curve.BasisCurve()
    if isinstance(curve, Geom_BezierCurve):
        # A Bezier curve is the B-spline on knots {0, 1}: the same parameterization.
        curve = GeomConvert.CurveToBSplineCurve_s(curve)
    elif isinstance(curve, Geom2d_BezierCurve):
        curve = Geom2dConvert.CurveToBSplineCurve_s(curve)
    if isinstance(curve, (Geom_BSplineCurve, Geom2d_BSplineCurve)):
        return _BSplineCurve(curve)
    if isinstance(curve, (Geom_Line, Geom2d_Line)):
        return _Line(curve)
    if isinstance(curve, (Geom_Circle, Geom2d_Circle)):
        return _Conic(curve.Position(), curve.Radius(), curve.Radius(), _cos, _sin)
    if isinstance(curve, (Geom_Ellipse, Geom2d_Ellipse)):
        return _Conic(curve.Position(), curve.MajorRadius(), curve.MinorRadius(), _cos, _sin)
    if isinstance(curve, (Geom_Hyperbola, Geom2d_Hyperbola)):
        return _Conic(curve.Position(), curve.MajorRadius(), curve.MinorRadius(), _cosh, _sinh)
    if isinstance(curve, (Geom_Parabola, Geom2d_Parabola)) and curve.Focal() > 0.0:
        return _Conic(curve.Position(), 1.0, 1.0, _parabola(curve.Focal()), _identity)
    return _LoopCurve(curve)


def _curve_derivatives_vectorized(t, p, coef, x, order, out):
    """:func:`_curve_derivatives` across the points with numpy (its operations, its bits)."""
    k = _intervals_vectorized(t, p, x)
    bad = k < 0
    span = np.where(bad, p, k)  # NaN points: any span for the arithmetic, NaN at the end
    out[:] = 0.0
    with np.errstate(all="ignore"):  # quiet, as compiled (non-finite parameters)
        basis = _basis_d_vectorized(t, p, span, x, min(order, p))
        index = span - p + np.arange(p + 1)[:, None]  # (p + 1, n)
        points = np.take(np.ascontiguousarray(coef.T), index, axis=1)  # (d, p + 1, n)
        for m in range(min(order, p) + 1):
            out[:, m] = _sum_in_order(points * basis[m]).T
    out[bad] = np.nan


def _curve_derivatives_work(t, p, coef, x, order, out):
    """The microseconds of :func:`_curve_derivatives_vectorized` (its first loop a few
    calls a step j, the derivatives' loops a few a pass)."""
    calls = 12 + 3 * p + 4 * order * (order + 1) * p
    return int(calls * (5 + x.shape[0] * coef.shape[1] / 400))


@jit(work=_curve_derivatives_work, vectorized=_curve_derivatives_vectorized)
def _curve_derivatives(t, p, coef, x, order, out):
    """B-spline curve derivatives as scipy's BSpline evaluates them (its ``_deBoor_D``
    and its sums, in its order: its bits): coef (nc, d), x (n,) -> out (n, order + 1, d),
    ``out[:, m]`` = d^m / dx^m (zero above the degree; NaN, every m, at NaN)."""
    b = np.empty((order + 1, 2 * p + 2))
    d = coef.shape[1]
    for n in range(x.shape[0]):
        xn = x[n]
        k = _interval(t, p, xn)
        for m in range(order + 1):
            for c in range(d):
                out[n, m, c] = np.nan if k < 0 else 0.0
            if m > p or k < 0:
                continue
            _basis_d(t, p, k, xn, m, b[m, : p + 1], b[m, p + 1 :])
            for a in range(p + 1):
                row = coef[k - p + a]
                for c in range(d):
                    out[n, m, c] += row[c] * b[m, a]


class _BSplineCurve:
    """Homogeneous control points ``(w x, w y[, w z], w)`` by a compiled loop of scipy's
    BSpline's operations (no scipy import: a pcurve is evaluated for every face), then
    divided by the weight."""

    def __init__(self, geom) -> None:
        geom = geom.Copy()
        self.first = float(geom.FirstParameter())
        self.period = float(geom.Period()) if geom.IsPeriodic() else None
        if self.period is not None:
            # The same curve and parameters over one period, as a plain B-spline.
            geom.SetNotPeriodic()
        pole = geom.Poles().Value
        count = geom.NbPoles()
        xyz = np.array([pole(i).Coord() for i in range(1, count + 1)], dtype=np.float64)
        self.rational = bool(geom.IsRational())
        if self.rational:
            weight = geom.Weights().Value
            w = np.array([weight(i) for i in range(1, count + 1)], dtype=np.float64)
            coef = np.concatenate([xyz * w[:, None], w[:, None]], axis=-1)
        else:
            coef = xyz
        self.knots = _reals(geom.KnotSequence())
        self.degree = geom.Degree()
        self.coef = np.ascontiguousarray(coef)
        _check_spline((self.knots,), self.coef, (self.degree,))

    def derivs(self, t: np.ndarray, order: int) -> np.ndarray:
        t = np.ascontiguousarray(_wrap(np.asarray(t, dtype=np.float64), self.first, self.period))
        h = np.empty((len(t), order + 1, self.coef.shape[1]))
        _curve_derivatives(self.knots, self.degree, self.coef, t, order, h)
        if not self.rational:
            return h
        # Leibniz on A = w C (Piegl & Tiller, algorithm A4.2).
        a, w = h[..., :-1], h[..., -1]
        c = np.zeros_like(a)
        for k in range(order + 1):
            acc = a[:, k].copy()
            for i in range(1, k + 1):
                acc -= math.comb(k, i) * w[:, i, None] * c[:, k - i]
            c[:, k] = acc / w[:, 0, None]
        return c


class _Line:
    """O + t D, as OpenCASCADE's ElCLib evaluates it (its bits)."""

    def __init__(self, geom) -> None:
        pos = geom.Position()
        self.o, self.d = _coords(pos.Location()), _coords(pos.Direction())

    def derivs(self, t: np.ndarray, order: int) -> np.ndarray:
        points = self.o + t[:, None] * self.d
        if order == 0:
            return points[:, None]  # most pcurves are lines: no array of zeros to fill
        c = np.zeros((len(t), order + 1, len(self.o)))
        c[:, 0] = points
        c[:, 1] = self.d
        return c


def _cos(t: np.ndarray, k: int) -> np.ndarray:
    return np.cos(t + k * (math.pi / 2))


def _sin(t: np.ndarray, k: int) -> np.ndarray:
    return np.sin(t + k * (math.pi / 2))


def _cosh(t: np.ndarray, k: int) -> np.ndarray:
    return np.sinh(t) if k % 2 else np.cosh(t)


def _sinh(t: np.ndarray, k: int) -> np.ndarray:
    return np.cosh(t) if k % 2 else np.sinh(t)


def _identity(t: np.ndarray, k: int) -> np.ndarray:
    return _poly(t, k, (0.0, 1.0))


def _parabola(focal: float):
    """t^2 / (4 focal) and its derivatives, as ElCLib writes them (its bits)."""

    def f(t: np.ndarray, k: int) -> np.ndarray:
        if k == 0:
            return t * t / (4.0 * focal)
        if k == 1:
            return t / (2.0 * focal)
        return np.full_like(t, 1.0 / (2.0 * focal) if k == 2 else 0.0)

    return f


class _Conic:
    """O + (a f(t)) X + (b g(t)) Y: circles and ellipses (cos, sin), hyperbolas (cosh,
    sinh), parabolas (t^2 / 4 focal, t). ``f(t, k)`` and ``g(t, k)`` give the k-th
    derivatives. The points take ElCLib's operations in its order (each factor times
    its radius, times X and Y, summed, plus O), so they are OpenCASCADE's bits where
    numpy's cos and sin are the C library's."""

    def __init__(self, ax, a: float, b: float, f, g) -> None:
        self.o, self.x, self.y = _coords(ax.Location()), _coords(ax.XDirection()), _coords(ax.YDirection())
        self.a, self.b, self.f, self.g = a, b, f, g

    def derivs(self, t: np.ndarray, order: int) -> np.ndarray:
        c = np.zeros((len(t), order + 1, len(self.o)))
        for k in range(order + 1):
            fa = self.a * self.f(t, k)
            gb = self.b * self.g(t, k)
            c[:, k] = fa[:, None] * self.x + gb[:, None] * self.y
        c[:, 0] += self.o
        return c


class _LoopCurve:
    """OpenCASCADE's own evaluation, one point at a time (the slow fallback)."""

    def __init__(self, geom) -> None:
        self.geom = geom
        self.dim = 2 if isinstance(geom, Geom2d_Curve) else 3

    def derivs(self, t: np.ndarray, order: int) -> np.ndarray:
        c = np.zeros((len(t), order + 1, self.dim))
        for n, a in enumerate(t.tolist()):
            c[n, 0] = _coords(self.geom.Value(a))
            for k in range(1, order + 1):
                c[n, k] = _coords(self.geom.DN(a, k))
        return c
