"""Backward mapping, step 3: evaluate the background's patches at located points
(section 5 of the paper).

- ``"bilinear"`` (eq. 13): the four corner points.
- ``"bicubic"`` (eq. 14): a Coons (Hermite) patch from the corner points, the
  parameter rates dR/di, dR/dj and the twist d2R/didj at the four corners.

Corner derivatives (with respect to the grid index, one index per patch):

- ``"central"`` (eq. 15): central differences, second-order one-sided at the ends.
- ``"cubic"`` / ``"akima"`` (eqs. 16-17): R is splined against the arc length E of
  its line (scipy's ``CubicSpline`` / ``Akima1DInterpolator``), and dR/dE is scaled
  by the mean of the two neighbouring intervals.
- ``"pchip"``: the same with scipy's monotone ``PchipInterpolator``, which never
  overshoots its data: :func:`nurbsgrid.generate` uses it for the native (u, v) of
  ``exact=True``, where a spline of u against arc length overshoots wherever the
  native parameterization is far from arc length (OpenVSP tip caps) and would fold
  the grid.
- with ``scale="spline"`` (eq. 18): dR/dE is scaled by dE/di from a spline (of the
  same kind) of E against the index, which suits backgrounds whose spacing jumps.

The twist is the j-derivative of dR/di, by the same method. A line whose points do not
strictly advance (a pole, or repeated points) is splined against its index instead.
Any field over the background can be interpolated this way (the native (u, v) of
the samples too), always with the arc length of the background's points.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from ._jit import jit
from .options import DERIVATIVES, INTERPOLATIONS, SCALES, Derivatives, Interpolation, Scale
from .parameter_space import segment_lengths

__all__ = ["INTERPOLATIONS", "DERIVATIVES", "SCALES", "hermite_data", "evaluate", "evaluate_derivatives"]


def hermite_data(
    field: np.ndarray,
    points: np.ndarray,
    derivatives: Derivatives = "cubic",
    scale: Scale = "average",
    periodic: bool = False,
    lengths: tuple[np.ndarray, np.ndarray] | None = None,
) -> np.ndarray:
    """Corner values and index derivatives of a field, for bicubic patches.

    Parameters
    ----------
    field : (ni, nj, k) float
        The values to interpolate (the background points, or their native uv).
    points : (ni, nj, 3) float
        The background points, whose arc length the splines run against.
    derivatives : {"central", "cubic", "akima"}
    scale : {"average", "spline"}
        How dF/dE becomes dF/di for the splines: eq. 17 or eq. 18.
    periodic : bool
        The background closes on itself along i (its last i-line is its first):
        lines along i whose field closes too are differentiated as periodic.
    lengths : ((ni - 1, nj), (nj - 1, ni)) float, optional
        The points' segment lengths along i and along j, where the caller has them
        (:func:`nurbsgrid.parameter_space.segment_lengths` of the lines).

    Returns
    -------
    (ni, nj, 4, k) float64
        ``[..., 0, :]`` F, ``[..., 1, :]`` dF/di, ``[..., 2, :]`` dF/dj,
        ``[..., 3, :]`` d2F/didj.
    """
    field = np.asarray(field, dtype=np.float64)
    # written in place, each derivative into its slot of the result
    data = np.empty(field.shape[:2] + (4,) + field.shape[2:])
    data[:, :, 0] = field
    # the arc lengths along j serve fj and the twist alike
    if derivatives == "central":
        arc_i = arc_j = None
    else:
        e_i, e_j = (None, None) if lengths is None else lengths
        arc_i, arc_j = _arc(points, 0, e_i), _arc(points, 1, e_j)
    _index_derivative(field, arc_i, 0, derivatives, scale, periodic, out=data[:, :, 1])
    if derivatives in ("central", "cubic", "pchip") and scale == "average" and field.shape[1] >= 4:
        # dF/dj and the twist d(dF/di)/dj in one pass: the same lines, each component
        # on its own (scipy's n = 3 solve, which is not, is left out)
        both = data[:, :, :2].view()
        both.shape = field.shape[:2] + (-1,)  # (ni, nj, 2k), a view (raises if it cannot be)
        out = data[:, :, 2:].view()
        out.shape = both.shape
        _index_derivative(both, arc_j, 1, derivatives, scale, False, out=out)
    else:
        _index_derivative(field, arc_j, 1, derivatives, scale, False, out=data[:, :, 2])
        _index_derivative(data[:, :, 1], arc_j, 1, derivatives, scale, False, out=data[:, :, 3])
    return data


def _arc(points: np.ndarray, axis: int, e: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Along ``axis``: the lengths of the intervals (n-1, m) (``e``, where given), which
    lines strictly advance (m,), and what each line is splined against (n, m): its arc
    length, or its index where it does not advance."""
    if e is None:
        e = segment_lengths(np.moveaxis(points, axis, 0))  # (n-1, m)
    n = points.shape[axis]
    index = np.arange(n, dtype=np.float64)
    advancing = np.all(e > 0, axis=0)  # lines splined against arc length
    x = np.where(advancing, np.concatenate([np.zeros((1, e.shape[1])), np.cumsum(e, axis=0)]), index[:, None])
    return e, advancing, x


def _index_derivative(
    field: np.ndarray, arc: tuple[np.ndarray, np.ndarray, np.ndarray] | None, axis: int, method: str,
    scale: str, periodic: bool, out: np.ndarray | None = None,
) -> np.ndarray:
    """dF/d(index) along ``axis`` of every line (``arc``: :func:`_arc` of the points),
    written into ``out`` (the field's shape) if given; returned."""
    f = np.moveaxis(field, axis, 0)
    result = np.empty_like(field) if out is None else out
    o = np.moveaxis(result, axis, 0)
    n = f.shape[0]
    closed = np.zeros(f.shape[1], bool)
    if periodic and n >= 4:
        closed = np.all(np.abs(f[-1] - f[0]) <= 1e-12 * (1.0 + np.abs(f[0])), axis=-1)
    if method == "central" or n < 3:
        if n >= 3:
            o[1:-1] = 0.5 * (f[2:] - f[:-2])
            o[0] = -1.5 * f[0] + 2.0 * f[1] - 0.5 * f[2]
            o[-1] = 1.5 * f[-1] - 2.0 * f[-2] + 0.5 * f[-3]
            o[0, closed] = o[-1, closed] = 0.5 * (f[1, closed] - f[-2, closed])
        else:
            o[:] = f[1] - f[0]
        return result
    e, advancing, x = arc
    index = np.arange(n, dtype=np.float64)
    dedi = np.empty_like(x)
    if scale == "average":
        dedi[1:-1] = 0.5 * (e[:-1] + e[1:])
        seam = 0.5 * (e[0] + e[-1])
        dedi[0] = np.where(closed, seam, e[0])
        dedi[-1] = np.where(closed, seam, e[-1])
    simple = advancing & ~closed & (method == "cubic") & (scale == "average")
    if simple.any():
        # not-a-knot cubic splines of the simple lines (the equations of scipy's
        # CubicSpline, solved line by line in compiled code; tests compare the two),
        # their slopes times dE/di written into the result in place
        _not_a_knot_slopes(x, f, dedi, simple, o)
    if method == "pchip":
        simple = advancing & ~closed & (scale == "average")
        if simple.all():  # every line: no copies of the chosen ones
            slopes = _pchip_slopes(x, f)
            for q in range(f.shape[2]):  # a component at a time (a short last axis is slow)
                np.multiply(slopes[:, :, q], dedi, out=o[:, :, q])
        else:
            o[:, simple] = _pchip_slopes(x[:, simple], f[:, simple]) * dedi[:, simple, None]
    rest = np.flatnonzero(~simple)
    if rest.size and method == "cubic" and scale == "average":
        # scipy's CubicSpline of the lines that closed or do not advance, its operations
        # side by side (tests compare the two bit for bit); what it cannot take, below
        done = np.zeros(f.shape[1], bool)
        pole = rest[~advancing[rest]]
        if pole.size and n >= 4:
            xs = np.broadcast_to(index[:, None], (n, pole.size))
            slopes, ok = _spline_slopes(xs, f[:, pole], periodic=False)
            o[:, pole[ok]] = slopes[:, ok]
            done[pole[ok]] = True
        seam = rest[advancing[rest] & closed[rest]]
        if seam.size:
            y = f[:, seam].copy()
            y[-1] = y[0]
            slopes, ok = _spline_slopes(x[:, seam], y, periodic=True)
            o[:, seam[ok]] = slopes[:, ok] * dedi[:, seam[ok], None]
            done[seam[ok]] = True
        rest = rest[~done[rest]]
    if not rest.size:
        return result
    # here: scipy.interpolate costs about 1 s to import, and most backgrounds never need it
    from scipy.interpolate import Akima1DInterpolator, CubicSpline, PchipInterpolator

    spline = {"cubic": CubicSpline, "akima": Akima1DInterpolator, "pchip": PchipInterpolator}[method]
    for line in rest:
        if not advancing[line]:
            o[:, line] = spline(index, f[:, line], axis=0)(index, 1)
            continue
        E = x[:, line]
        if closed[line] and method == "cubic":
            y = f[:, line].copy()
            y[-1] = y[0]
            dfde = CubicSpline(E, y, axis=0, bc_type="periodic")(E, 1)
        else:
            dfde = spline(E, f[:, line], axis=0)(E, 1)
        scale_line = dedi[:, line] if scale == "average" else spline(index, E)(index, 1)
        o[:, line] = dfde * scale_line[:, None]
    return result


def _spline_slopes(x: np.ndarray, y: np.ndarray, periodic: bool) -> tuple[np.ndarray, np.ndarray]:
    """``CubicSpline(x[:, l], y[:, l], axis=0, bc_type=bc)(x[:, l], 1)`` of every line l,
    bc ``"periodic"`` or ``"not-a-knot"``, the lines side by side: scipy's operations in
    its order (its bits), each line's tridiagonal system solved by the LAPACK routine
    scipy's ``solve_banded`` calls (``gtsv``), without scipy.interpolate's checks and
    objects (a tenth of the time).

    x : (n, L), n >= 4; y : (n, L, k), ``y[-1] == y[0]`` for ``periodic``.

    Returns
    -------
    slopes : (n, L, k) float64
    ok : (L,) bool
        The lines done; scipy refuses the others (non-finite data, x not increasing, a
        singular system) or they have non-finite slopes: call scipy for its error.
    """
    from scipy.linalg.lapack import dgtsv

    n, lines, k = y.shape
    dx = x[1:] - x[:-1]
    dxr = dx[..., None]
    ok = np.isfinite(x).all(axis=0) & np.isfinite(y).all(axis=(0, 2)) & (dx > 0).all(axis=0)
    with np.errstate(all="ignore"):  # lines not ok are not used
        slope = (y[1:] - y[:-1]) / dxr
        b = np.empty((n, lines, k))
        b[1:-1] = 3 * (dxr[1:] * slope[:-1] + dxr[:-1] * slope[1:])
    s = np.zeros((n, lines, k))
    if periodic:
        # (n - 1) unknowns (y[-1] = y[0]), condensed to (n - 2) by the last one
        m = n - 2
        d, du, dl = np.empty((m, lines)), np.empty((m - 1, lines)), np.empty((m - 1, lines))
        d[0] = 2 * (dx[-1] + dx[0])
        d[1:] = 2 * (dx[: m - 1] + dx[1:m])
        du[0] = dx[-1]
        du[1:] = dx[: m - 2]
        dl[:] = dx[1:m]
        b[0] = 3 * (dxr[0] * slope[-1] + dxr[-1] * slope[0])
        b[n - 2] = 3 * (dxr[-1] * slope[-2] + dxr[-2] * slope[-1])
        b2 = np.zeros((m, lines, k))
        b2[0] = -dxr[0]
        b2[-1] = -dxr[-3]
        s1, s2 = np.zeros((m, lines, k)), np.zeros((m, lines, k))
        for line in np.flatnonzero(ok):
            for rhs, sol in ((b[:m, line], s1), (b2[:, line], s2)):
                *_, solved, info = dgtsv(dl[:, line], d[:, line], du[:, line], rhs)
                ok[line] &= info == 0
                sol[:, line] = solved
        a_m1_0, a_m1_m2 = dxr[-2], dxr[-1]
        a_m1_m1 = 2 * (dxr[-1] + dxr[-2])
        with np.errstate(all="ignore"):  # lines not ok are not used
            s_m1 = (b[n - 2] - a_m1_0 * s1[0] - a_m1_m2 * s1[-1]) / (a_m1_m1 + a_m1_0 * s2[0] + a_m1_m2 * s2[-1])
        s[:-2] = s1 + s_m1 * s2
        s[-2] = s_m1
        s[-1] = s[0]
    else:
        d, du, dl = np.empty((n, lines)), np.empty((n - 1, lines)), np.empty((n - 1, lines))
        d[1:-1] = 2 * (dx[:-1] + dx[1:])
        du[1:] = dx[:-1]
        dl[:-1] = dx[1:]
        d[0] = dx[1]
        du[0] = x[2] - x[0]
        e = (x[2] - x[0])[:, None]
        b[0] = ((dxr[0] + 2 * e) * dxr[1] * slope[0] + dxr[0] ** 2 * slope[1]) / e
        d[-1] = dx[-2]
        dl[-1] = x[-1] - x[-3]
        e = (x[-1] - x[-3])[:, None]
        b[-1] = (dxr[-1] ** 2 * slope[-2] + (2 * e + dxr[-1]) * dxr[-2] * slope[-1]) / e
        for line in np.flatnonzero(ok):
            *_, solved, info = dgtsv(dl[:, line], d[:, line], du[:, line], b[:, line])
            ok[line] &= info == 0
            s[:, line] = solved
    ok &= np.isfinite(s).all(axis=(0, 2))
    # CubicHermiteSpline's coefficients, and PPoly's first derivative at the knots: the
    # interval starting there at 0 (the last knot: the last interval at its end, or for a
    # periodic spline the first knot, where it wraps)
    with np.errstate(all="ignore"):
        t = (s[:-1] + s[1:] - 2 * slope) / dxr
        c0 = t / dxr
        c1 = (slope - s[:-1]) / dxr - t
        c2 = s[:-1]
        out = np.empty((n, lines, k))
        out[:-1] = ((0.0 + c2) + (c1 * 0.0) * 2.0) + (c0 * 0.0) * 3.0
        if periodic:
            out[-1] = out[0]
        else:
            out[-1] = ((0.0 + c2[-1]) + (c1[-1] * 1.0) * 2.0) + (c0[-1] * 1.0) * 3.0
    return out, ok


def evaluate(
    data: np.ndarray, i: np.ndarray, j: np.ndarray, s: np.ndarray, t: np.ndarray, kind: Interpolation
) -> np.ndarray:
    """Evaluate patches at located points.

    Parameters
    ----------
    data : (ni, nj, k) float for "bilinear", (ni, nj, 4, k) float for "bicubic"
        The field at the background points (with its derivatives for "bicubic",
        from :func:`hermite_data`).
    i, j : (...) int
        Patch indices.
    s, t : (...) float
        Local coordinates in the patches.
    kind : {"bilinear", "bicubic"}

    Returns
    -------
    (..., k) float64
    """
    shape = np.shape(s)
    args = [np.ascontiguousarray(np.ravel(a)) for a in (i, j, s, t)]
    k = data.shape[-1]
    out = np.empty((args[0].size, k))
    if kind == "bilinear":
        _bilinear(np.ascontiguousarray(data, dtype=np.float64), *args, out)
    else:
        _bicubic(np.ascontiguousarray(data, dtype=np.float64), *args, out)
    return out.reshape(shape + (k,))


def _bilinear_vectorized(F, pi, pj, ps, pt, out):
    """:func:`_bilinear` across the points with numpy (its operations, its bits)."""
    s, t = ps[:, None], pt[:, None]
    a = (1 - s) * (1 - t)
    b = s * (1 - t)
    c = (1 - s) * t
    d = s * t
    out[:] = a * F[pi, pj] + b * F[pi + 1, pj] + c * F[pi, pj + 1] + d * F[pi + 1, pj + 1]


def _patch_work(calls: int) -> Callable[..., int]:
    """The microseconds of a vectorized patch kernel of about ``calls`` numpy calls: about
    6 us a call, and the points' share."""
    return lambda F, pi, pj, ps, pt, out: int(calls * (6 + ps.size * F.shape[-1] / 100))


@jit(work=_patch_work(10), vectorized=_bilinear_vectorized)
def _bilinear(F, pi, pj, ps, pt, out):
    for n in range(ps.size):
        i, j, s, t = pi[n], pj[n], ps[n], pt[n]
        a = (1 - s) * (1 - t)
        b = s * (1 - t)
        c = (1 - s) * t
        d = s * t
        for k in range(F.shape[2]):
            out[n, k] = a * F[i, j, k] + b * F[i + 1, j, k] + c * F[i, j + 1, k] + d * F[i + 1, j + 1, k]


@jit(inline="always")
def _hermite(s, h):
    # Hermite basis: [S][M] of eq. 14 in the order (R_i, R_i+1, R'_i, R'_i+1)
    s2 = s * s
    s3 = s2 * s
    h[0] = 2 * s3 - 3 * s2 + 1
    h[1] = -2 * s3 + 3 * s2
    h[2] = s3 - 2 * s2 + s
    h[3] = s3 - s2


@jit(inline="always")
def _hermite_slope(s, d):
    # d/ds of _hermite's basis
    s2 = s * s
    d[0] = 6 * s2 - 6 * s
    d[1] = -6 * s2 + 6 * s
    d[2] = 3 * s2 - 4 * s + 1
    d[3] = 3 * s2 - 2 * s


def _hermite_vectorized(s):
    """:func:`_hermite` of every s: (4, n)."""
    s2 = s * s
    s3 = s2 * s
    return np.stack([2 * s3 - 3 * s2 + 1, -2 * s3 + 3 * s2, s3 - 2 * s2 + s, s3 - s2])


def _hermite_slope_vectorized(s):
    """:func:`_hermite_slope` of every s: (4, n)."""
    s2 = s * s
    return np.stack([6 * s2 - 6 * s, -6 * s2 + 6 * s, 3 * s2 - 4 * s + 1, 3 * s2 - 2 * s])


def _bicubic_vectorized(D, pi, pj, ps, pt, out):
    """:func:`_bicubic` across the points with numpy (its operations, its bits)."""
    hs = _hermite_vectorized(ps)[..., None]
    ht = _hermite_vectorized(pt)[..., None]
    acc = np.zeros(out.shape)
    for a in range(4):
        ii = pi + (a & 1)
        di = a >> 1
        for b in range(4):
            acc += hs[a] * ht[b] * D[ii, pj + (b & 1), di + 2 * (b >> 1)]
    out[:] = acc


@jit(work=_patch_work(60), vectorized=_bicubic_vectorized)
def _bicubic(D, pi, pj, ps, pt, out):
    hs = np.empty(4)
    ht = np.empty(4)
    for n in range(ps.size):
        i, j, s, t = pi[n], pj[n], ps[n], pt[n]
        _hermite(s, hs)
        _hermite(t, ht)
        for k in range(D.shape[3]):
            acc = 0.0
            for a in range(4):
                ii = i + (a & 1)  # rows of [B]: R_i, R_i+1, dR/di_i, dR/di_i+1
                di = a >> 1  # 0: value, 1: i-derivative
                for b in range(4):
                    jj = j + (b & 1)
                    dj = b >> 1
                    acc += hs[a] * ht[b] * D[ii, jj, di + 2 * dj, k]
            out[n, k] = acc


def evaluate_derivatives(
    data: np.ndarray, i: np.ndarray, j: np.ndarray, s: np.ndarray, t: np.ndarray, kind: Interpolation
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Evaluate patches and their derivatives along s and t at located points.

    Parameters
    ----------
    data, i, j, s, t, kind
        As for :func:`evaluate`.

    Returns
    -------
    value, d_ds, d_dt : (..., k) float64
        The field and its derivatives with respect to the patch's local coordinates
        (one unit of s is one background index along i).
    """
    shape = np.shape(s)
    args = [np.ascontiguousarray(np.ravel(a)) for a in (i, j, s, t)]
    k = data.shape[-1]
    out = np.empty((3, args[0].size, k))
    kernel = _bilinear_d if kind == "bilinear" else _bicubic_d
    kernel(np.ascontiguousarray(data, dtype=np.float64), *args, out)
    return tuple(o.reshape(shape + (k,)) for o in out)


def _bilinear_d_vectorized(F, pi, pj, ps, pt, out):
    """:func:`_bilinear_d` across the points with numpy (its operations, its bits)."""
    s, t = ps[:, None], pt[:, None]
    f00, f10 = F[pi, pj], F[pi + 1, pj]
    f01, f11 = F[pi, pj + 1], F[pi + 1, pj + 1]
    out[0] = (1 - s) * (1 - t) * f00 + s * (1 - t) * f10 + (1 - s) * t * f01 + s * t * f11
    out[1] = (1 - t) * (f10 - f00) + t * (f11 - f01)
    out[2] = (1 - s) * (f01 - f00) + s * (f11 - f10)


@jit(work=_patch_work(12), vectorized=_bilinear_d_vectorized)
def _bilinear_d(F, pi, pj, ps, pt, out):
    for n in range(ps.size):
        i, j, s, t = pi[n], pj[n], ps[n], pt[n]
        for k in range(F.shape[2]):
            f00, f10 = F[i, j, k], F[i + 1, j, k]
            f01, f11 = F[i, j + 1, k], F[i + 1, j + 1, k]
            out[0, n, k] = (1 - s) * (1 - t) * f00 + s * (1 - t) * f10 + (1 - s) * t * f01 + s * t * f11
            out[1, n, k] = (1 - t) * (f10 - f00) + t * (f11 - f01)
            out[2, n, k] = (1 - s) * (f01 - f00) + s * (f11 - f10)


def _bicubic_d_vectorized(D, pi, pj, ps, pt, out):
    """:func:`_bicubic_d` across the points with numpy (its operations, its bits)."""
    hs = _hermite_vectorized(ps)[..., None]
    ht = _hermite_vectorized(pt)[..., None]
    ds = _hermite_slope_vectorized(ps)[..., None]
    dt = _hermite_slope_vectorized(pt)[..., None]
    v = np.zeros(out.shape[1:])
    vs = np.zeros(out.shape[1:])
    vt = np.zeros(out.shape[1:])
    for a in range(4):
        ii = pi + (a & 1)
        di = a >> 1
        for b in range(4):
            c = D[ii, pj + (b & 1), di + 2 * (b >> 1)]
            v += hs[a] * ht[b] * c
            vs += ds[a] * ht[b] * c
            vt += hs[a] * dt[b] * c
    out[0] = v
    out[1] = vs
    out[2] = vt


@jit(work=_patch_work(60), vectorized=_bicubic_d_vectorized)
def _bicubic_d(D, pi, pj, ps, pt, out):
    # the Hermite basis of _bicubic and its derivatives
    hs = np.empty(4)
    ht = np.empty(4)
    ds = np.empty(4)
    dt = np.empty(4)
    for n in range(ps.size):
        i, j, s, t = pi[n], pj[n], ps[n], pt[n]
        _hermite(s, hs)
        _hermite(t, ht)
        _hermite_slope(s, ds)
        _hermite_slope(t, dt)
        for k in range(D.shape[3]):
            v = 0.0
            vs = 0.0
            vt = 0.0
            for a in range(4):
                ii = i + (a & 1)
                di = a >> 1
                for b in range(4):
                    jj = j + (b & 1)
                    dj = b >> 1
                    c = D[ii, jj, di + 2 * dj, k]
                    v += hs[a] * ht[b] * c
                    vs += ds[a] * ht[b] * c
                    vt += hs[a] * dt[b] * c
            out[0, n, k] = v
            out[1, n, k] = vs
            out[2, n, k] = vt


def _pchip_slopes(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """dy/dx at the knots of scipy's PCHIP interpolants, every line at once.

    x : (n, L) strictly increasing along axis 0; y : (n, L, k). The formulas of
    ``PchipInterpolator`` (Fritsch-Butland weighted harmonic means, shape-preserving
    three-point ends), with a different x per line; tests compare the two. A component
    at a time (numpy is slow over a short last axis).
    """
    h = np.diff(x, axis=0)
    d = np.zeros_like(y)
    if y.shape[0] == 2:
        for q in range(y.shape[2]):
            d[:, :, q] = (y[1, :, q] - y[0, :, q]) / h[0]
        return d
    w1 = 2 * h[1:] + h[:-1]
    w2 = h[1:] + 2 * h[:-1]
    w12 = w1 + w2

    def end(h0, h1, m0, m1):
        e = ((2 * h0 + h1) * m0 - h0 * m1) / (h0 + h1)
        e = np.where(np.sign(e) != np.sign(m0), 0.0, e)
        return np.where((np.sign(m0) != np.sign(m1)) & (np.abs(e) > 3 * np.abs(m0)), 3 * m0, e)

    for q in range(y.shape[2]):
        yq = y[:, :, q]
        m = (yq[1:] - yq[:-1]) / h
        sign = np.sign(m)
        flat = (sign[1:] != sign[:-1]) | (m[1:] == 0) | (m[:-1] == 0)
        with np.errstate(divide="ignore", invalid="ignore"):
            mean = (w1 / m[:-1] + w2 / m[1:]) / w12
            d[1:-1, :, q] = np.where(flat, 0.0, 1.0 / mean)
        d[0, :, q] = end(h[0], h[1], m[0], m[1])
        d[-1, :, q] = end(h[-1], h[-2], m[-1], m[-2])
    return d


def _not_a_knot_slopes_vectorized(x, y, scale, lines, out):
    """:func:`_not_a_knot_slopes` across the lines with numpy (its operations, its bits)."""
    use = np.flatnonzero(lines)
    n = y.shape[0]
    if use.size == 0:
        return
    x, y = x[:, use], y[:, use]  # (n, m), (n, m, k)
    if n == 2:
        d0 = (y[1] - y[0]) / (x[1] - x[0])[:, None]
        slope = np.stack([d0, d0])
    elif n == 3:  # both conditions coincide: the parabola through the points
        h0 = (x[1] - x[0])[:, None]
        h1 = (x[2] - x[1])[:, None]
        d0 = (y[1] - y[0]) / h0
        d1 = (y[2] - y[1]) / h1
        c = (d1 - d0) / (h0 + h1)  # half the second derivative
        slope = np.stack([d0 - c * h0, d0 + c * h0, d1 + c * h1])
    else:
        h = (x[1:] - x[:-1])[..., None]  # (n - 1, m, 1)
        dd = (y[1:] - y[:-1]) / h
        lower = np.empty_like(x[..., None])
        diag = np.empty_like(lower)
        upper = np.empty_like(lower)
        rhs = np.empty_like(y)
        h0, h1 = h[:-1], h[1:]
        lower[1:-1] = h1
        diag[1:-1] = 2.0 * (h0 + h1)
        upper[1:-1] = h0
        rhs[1:-1] = 3.0 * (h1 * dd[:-1] + h0 * dd[1:])
        h0, h1 = h[0], h[1]
        d = (x[2] - x[0])[:, None]
        diag[0] = h1
        upper[0] = d
        rhs[0] = ((h0 + 2.0 * d) * h1 * dd[0] + h0 * h0 * dd[1]) / d
        h0, h1 = h[n - 3], h[n - 2]
        d = (x[n - 1] - x[n - 3])[:, None]
        diag[n - 1] = h0
        lower[n - 1] = d
        rhs[n - 1] = (h1 * h1 * dd[n - 3] + (2.0 * d + h1) * h0 * dd[n - 2]) / d
        # Thomas algorithm
        for i in range(1, n):
            wgt = lower[i] / diag[i - 1]
            diag[i] -= wgt * upper[i - 1]
            rhs[i] -= wgt * rhs[i - 1]
        slope = np.empty_like(y)
        slope[n - 1] = rhs[n - 1] / diag[n - 1]
        for i in range(n - 2, -1, -1):
            slope[i] = (rhs[i] - upper[i] * slope[i + 1]) / diag[i]
    out[:, use] = slope * scale[:, use, None]


def _not_a_knot_work(x, y, scale, lines, out):
    """The microseconds of :func:`_not_a_knot_slopes_vectorized`: about 5 us a numpy
    call, 8 calls a knot, and the lines' share."""
    return int(y.shape[0] * (40 + y.size / y.shape[0] / 25)) + 100


@jit(inline="always")
def _not_a_knot_every(x, y, scale, out):
    """:func:`_not_a_knot_slopes` of every line, n >= 4: the same operations in the same
    order, each line's in place (no gather of the lines used, no copy of the slopes:
    out holds them until they are scaled), which the compiler can vectorize."""
    n, m, k = y.shape
    h = np.empty((n - 1, m))
    dd = np.empty((n - 1, m, k))
    for i in range(n - 1):
        for r in range(m):
            hr = x[i + 1, r] - x[i, r]
            h[i, r] = hr
            for q in range(k):
                dd[i, r, q] = (y[i + 1, r, q] - y[i, r, q]) / hr
    first = np.empty(m)
    last = np.empty(m)
    for r in range(m):
        first[r] = x[2, r] - x[0, r]
        last[r] = x[n - 1, r] - x[n - 3, r]
    _not_a_knot_solve(h, dd, first, last, out)
    for i in range(n):
        for r in range(m):
            s = scale[i, r]
            for q in range(k):
                out[i, r, q] = out[i, r, q] * s


@jit(inline="always")
def _not_a_knot_solve(h, dd, first, last, slope):
    """Kernel helper: the not-a-knot slopes of m lines of n >= 4 knots into ``slope``
    (n, m, k), from their intervals' widths h (n - 1, m) and slopes dd (n - 1, m, k)
    and the spans of their first and last two intervals (x[2] - x[0], x[n - 1] -
    x[n - 3]; each (m,)): the equations, then the Thomas algorithm across the lines."""
    n, m, k = slope.shape
    lower = np.empty((n, m))
    diag = np.empty((n, m))
    upper = np.empty((n, m))
    rhs = np.empty((n, m, k))
    for i in range(1, n - 1):
        for r in range(m):
            h0 = h[i - 1, r]
            h1 = h[i, r]
            lower[i, r] = h1
            diag[i, r] = 2.0 * (h0 + h1)
            upper[i, r] = h0
            for q in range(k):
                rhs[i, r, q] = 3.0 * (h1 * dd[i - 1, r, q] + h0 * dd[i, r, q])
    for r in range(m):
        h0 = h[0, r]
        h1 = h[1, r]
        d = first[r]
        diag[0, r] = h1
        upper[0, r] = d
        for q in range(k):
            rhs[0, r, q] = ((h0 + 2.0 * d) * h1 * dd[0, r, q] + h0 * h0 * dd[1, r, q]) / d
        h0 = h[n - 3, r]
        h1 = h[n - 2, r]
        d = last[r]
        diag[n - 1, r] = h0
        lower[n - 1, r] = d
        for q in range(k):
            rhs[n - 1, r, q] = (h1 * h1 * dd[n - 3, r, q] + (2.0 * d + h1) * h0 * dd[n - 2, r, q]) / d
    for i in range(1, n):
        for r in range(m):
            wgt = lower[i, r] / diag[i - 1, r]
            diag[i, r] -= wgt * upper[i - 1, r]
            for q in range(k):
                rhs[i, r, q] -= wgt * rhs[i - 1, r, q]
    for r in range(m):
        for q in range(k):
            slope[n - 1, r, q] = rhs[n - 1, r, q] / diag[n - 1, r]
    for i in range(n - 2, -1, -1):
        for r in range(m):
            for q in range(k):
                slope[i, r, q] = (rhs[i, r, q] - upper[i, r] * slope[i + 1, r, q]) / diag[i, r]


@jit(work=_not_a_knot_work, vectorized=_not_a_knot_slopes_vectorized)
def _not_a_knot_slopes(x, y, scale, lines, out):
    """dy/dx at the knots of not-a-knot cubic splines, one per line, times ``scale``.

    x, scale : (n, L), x strictly increasing along axis 0 on the lines used; y, out :
    (n, L, k); lines : (L,) bool, the lines to do (the others of ``out`` are left as
    they are). ``out[i, line] = scale[i, line] * dy/dx``.

    Each line's equations are solved by the Thomas algorithm, the lines side by side
    (the inner loops run across lines, whose chains of divisions do not wait on each
    other); each line sees the same operations in the same order as alone.
    """
    n, nlines, k = y.shape
    use = np.empty(nlines, np.int64)
    m = 0
    for line in range(nlines):
        if lines[line]:
            use[m] = line
            m += 1
    if m == nlines and n >= 4:
        _not_a_knot_every(x, y, scale, out)
        return
    slope = np.empty((n, m, k))
    if n == 2:
        for r in range(m):
            line = use[r]
            for q in range(k):
                d0 = (y[1, line, q] - y[0, line, q]) / (x[1, line] - x[0, line])
                slope[0, r, q] = slope[1, r, q] = d0
    elif n == 3:  # both conditions coincide: the parabola through the points
        for r in range(m):
            line = use[r]
            h0 = x[1, line] - x[0, line]
            h1 = x[2, line] - x[1, line]
            for q in range(k):
                d0 = (y[1, line, q] - y[0, line, q]) / h0
                d1 = (y[2, line, q] - y[1, line, q]) / h1
                c = (d1 - d0) / (h0 + h1)  # half the second derivative
                slope[0, r, q] = d0 - c * h0
                slope[1, r, q] = d0 + c * h0
                slope[2, r, q] = d1 + c * h1
    elif m > 0:
        # each interval's width and slope once (the rows of two knots share one)
        h = np.empty((n - 1, m))
        dd = np.empty((n - 1, m, k))
        for i in range(n - 1):
            for r in range(m):
                line = use[r]
                h[i, r] = x[i + 1, line] - x[i, line]
                for q in range(k):
                    dd[i, r, q] = (y[i + 1, line, q] - y[i, line, q]) / h[i, r]
        first = np.empty(m)
        last = np.empty(m)
        for r in range(m):
            line = use[r]
            first[r] = x[2, line] - x[0, line]
            last[r] = x[n - 1, line] - x[n - 3, line]
        _not_a_knot_solve(h, dd, first, last, slope)
    for i in range(n):
        for r in range(m):
            line = use[r]
            for q in range(k):
                out[i, line, q] = slope[i, r, q] * scale[i, line]
