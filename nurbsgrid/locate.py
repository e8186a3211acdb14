"""Backward mapping, step 1 and 2: find the patch that holds each grid point, then
its local coordinates (section 4 of the paper).

The search is the paper's: a blind search (the nearest background point) seeds the
first grid point; every next point starts from the patch and the closest point found
for its neighbour. The patch found last is tested first; then, from the closest
background point (reached by walking downhill in distance from the previous one), the
four patches around it; then ring after ring of patches around those, each patch
tested once, until the whole background is covered. A point that no patch contains is
off the surface and is reported as not found.

The angle-sum test of the paper (the angles subtended by the four sides add up to
2 pi inside the patch, 0 outside) is evaluated in an equivalent form that is exact on
a side, where the angle sum itself is undefined: for a convex patch, the point lies
on the inner side of all four sides; for a concave one (one reflex corner, see
:func:`nurbsgrid.parameter_space.check_unfolded`), it lies in one of the two
triangles that the diagonal from the reflex corner cuts the patch into.

Local coordinates solve the bilinear equations (eq. 12) by Newton-Raphson from
s = t = 1/2. In a concave patch the bilinear map is not one-to-one near the reflex
corner and Newton may land outside the patch; it then starts again from the centres
of the patch's quarters and keeps the first solution inside. A patch that passes the
test but where Newton finds no solution (rounding, at a side) is passed over and the
search goes on.

Grid points are visited in serpentine order (along i, back along i on the next j) so
that each point's predecessor is its neighbour on the grid. The kernel is compiled
with numba; the cost per point does not depend on the grid's size.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ._jit import jit
from .grid import SearchStats
from .parameter_space import check_unfolded

__all__ = ["Location", "locate", "locate_in"]


class Location(NamedTuple):
    """Where each grid point lies in the background.

    Attributes
    ----------
    i, j : (...) int32
        Lower-left index of the patch holding the point: the patch spans background
        points (i, j), (i+1, j), (i+1, j+1), (i, j+1).
    s, t : (...) float64
        Local coordinates in the patch, 0 to 1.
    found : (...) bool
        False where no patch holds the point (it is off the surface).
    patches : (...) int32
        Patches tested for each point.
    newton : (...) int32
        Newton-Raphson iterations for each point.
    """

    i: np.ndarray
    j: np.ndarray
    s: np.ndarray
    t: np.ndarray
    found: np.ndarray
    patches: np.ndarray
    newton: np.ndarray

    def stats(self) -> SearchStats:
        """Mean patches tested and Newton iterations per point, and the failures."""
        n = int(self.found.size)
        return SearchStats(
            patches=float(self.patches.mean()) if n else 0.0,
            newton=float(self.newton.mean()) if n else 0.0,
            failures=int(n - np.count_nonzero(self.found)),
            points=n,
        )


def locate(U: np.ndarray, V: np.ndarray, w: np.ndarray, reflex: np.ndarray | None = None) -> Location:
    """Locate parameter-space points in the patches of a background parameter space.

    Parameters
    ----------
    U, V : (ni, nj) float
        The background's parameter space.
    w : (nl, nm, 2) or (n, 2) float
        Points in the same parameter space. A 2-D grid is searched in serpentine
        order; a list of points in its own order.
    reflex : (ni-1, nj-1) int, optional
        The reflex corner of each patch, as :func:`check_unfolded` returns it (which
        is called when this is not given, and raises if the space folds).

    Returns
    -------
    Location
        Arrays of shape (nl, nm) or (n,).
    """
    if reflex is None:
        reflex = check_unfolded(U, V)
    return locate_in(np.stack([U, V], axis=-1), w, reflex)


def locate_in(W: np.ndarray, w: np.ndarray, reflex: np.ndarray) -> Location:
    """:func:`locate` in the background's parameter space as one (ni, nj, 2) array
    ``W = stack([U, V], -1)`` (for a caller that locates many times in it), with its
    ``reflex`` corners."""
    reflex = np.ascontiguousarray(reflex, dtype=np.int8)
    W = np.ascontiguousarray(W, dtype=np.float64)
    w = np.asarray(w, dtype=np.float64)
    grid_shape = w.shape[:-1]
    if w.ndim == 2:
        w = w[:, None, :]
    w = np.ascontiguousarray(w)
    nl, nm = w.shape[:2]
    pi = np.empty((nl, nm), np.int32)
    pj = np.empty((nl, nm), np.int32)
    s = np.empty((nl, nm), np.float64)
    t = np.empty((nl, nm), np.float64)
    found = np.empty((nl, nm), np.bool_)
    patches = np.empty((nl, nm), np.int32)
    newton = np.empty((nl, nm), np.int32)
    if w.size:
        # the blind search for the first point: the nearest background point
        ci, cj = (int(k) for k in np.unravel_index(_nearest(W, w[0, 0, 0], w[0, 0, 1]), W.shape[:2]))
        _locate_grid(W, reflex, w, ci, cj, pi, pj, s, t, found, patches, newton)
    return Location(*(a.reshape(grid_shape) for a in (pi, pj, s, t, found, patches, newton)))


@jit(inline="always")
def _d2(W, i, j, wu, wv):
    du = W[i, j, 0] - wu
    dv = W[i, j, 1] - wv
    return du * du + dv * dv


@jit(inline="always")
def _left_of(W, ia, ja, ib, jb, wu, wv):
    """True if (wu, wv) is on the inner (left) side of the side a -> b, or on it."""
    au = W[ia, ja, 0]
    av = W[ia, ja, 1]
    eu = W[ib, jb, 0] - au
    ev = W[ib, jb, 1] - av
    return eu * (wv - av) - ev * (wu - au) >= -1e-10 * (eu * eu + ev * ev)


@jit
def _inside(W, reflex, i, j, wu, wv):
    """True if (wu, wv) is inside or on patch (i, j)."""
    # corners counter-clockwise: (i,j) (i+1,j) (i+1,j+1) (i,j+1)
    ci = (i, i + 1, i + 1, i)
    cj = (j, j, j + 1, j + 1)
    r = reflex[i, j]
    if r < 0:
        for k in range(4):
            k1 = (k + 1) % 4
            if not _left_of(W, ci[k], cj[k], ci[k1], cj[k1], wu, wv):
                return False
        return True
    # concave: the two triangles on either side of the diagonal from the reflex corner
    a, b, c, d = r, (r + 1) % 4, (r + 2) % 4, (r + 3) % 4
    if (
        _left_of(W, ci[a], cj[a], ci[b], cj[b], wu, wv)
        and _left_of(W, ci[b], cj[b], ci[c], cj[c], wu, wv)
        and _left_of(W, ci[c], cj[c], ci[a], cj[a], wu, wv)
    ):
        return True
    return (
        _left_of(W, ci[c], cj[c], ci[d], cj[d], wu, wv)
        and _left_of(W, ci[d], cj[d], ci[a], cj[a], wu, wv)
        and _left_of(W, ci[a], cj[a], ci[c], cj[c], wu, wv)
    )


@jit
def _newton(W, i, j, wu, wv, s0, t0):
    """Local (s, t) of (wu, wv) in patch (i, j) by Newton-Raphson on eq. 12 from (s0, t0)."""
    u00, v00 = W[i, j, 0], W[i, j, 1]
    u10, v10 = W[i + 1, j, 0], W[i + 1, j, 1]
    u01, v01 = W[i, j + 1, 0], W[i, j + 1, 1]
    u11, v11 = W[i + 1, j + 1, 0], W[i + 1, j + 1, 1]
    size = max(abs(u10 - u00) + abs(v10 - v00), abs(u01 - u00) + abs(v01 - v00))
    # converged: the residual is at rounding level of the coordinates, or far below
    # the patch size; the point is accepted if it is within 1e-9 of the patch size
    tol = 1e-13 * size + 8.0 * 2.220446049250313e-16 * (abs(wu) + abs(wv))
    s = s0
    t = t0
    it = 0
    res = np.inf
    while it < 30:
        it += 1
        # derivatives of the bilinear map at (s, t)
        aus = (1 - t) * (u10 - u00) + t * (u11 - u01)
        avs = (1 - t) * (v10 - v00) + t * (v11 - v01)
        aut = (1 - s) * (u01 - u00) + s * (u11 - u10)
        avt = (1 - s) * (v01 - v00) + s * (v11 - v10)
        fu = (1 - s) * (1 - t) * u00 + s * (1 - t) * u10 + (1 - s) * t * u01 + s * t * u11 - wu
        fv = (1 - s) * (1 - t) * v00 + s * (1 - t) * v10 + (1 - s) * t * v01 + s * t * v11 - wv
        det = aus * avt - aut * avs
        if det == 0.0:
            break
        s -= (avt * fu - aut * fv) / det
        t -= (aus * fv - avs * fu) / det
        fu = (1 - s) * (1 - t) * u00 + s * (1 - t) * u10 + (1 - s) * t * u01 + s * t * u11 - wu
        fv = (1 - s) * (1 - t) * v00 + s * (1 - t) * v10 + (1 - s) * t * v01 + s * t * v11 - wv
        res = abs(fu) + abs(fv)
        if res <= tol:
            break
    return s, t, it, res <= 1e-9 * size


@jit
def _solve(W, reflex, i, j, wu, wv):
    """(ok, s, t, iterations): is (wu, wv) in patch (i, j), and where."""
    if not _inside(W, reflex, i, j, wu, wv):
        return False, 0.0, 0.0, 0
    s, t, it, ok = _newton(W, i, j, wu, wv, 0.5, 0.5)
    if reflex[i, j] >= 0:
        # concave: the map folds near the reflex corner; keep a solution in the patch
        q = 0
        while not (ok and -1e-9 <= s <= 1.0 + 1e-9 and -1e-9 <= t <= 1.0 + 1e-9) and q < 4:
            s, t, more, ok = _newton(W, i, j, wu, wv, 0.25 + 0.5 * (q & 1), 0.25 + 0.5 * (q >> 1))
            it += more
            q += 1
        ok = ok and -1e-9 <= s <= 1.0 + 1e-9 and -1e-9 <= t <= 1.0 + 1e-9
    # the inside test admits points 1e-10 of a side outside the patch: rounding only
    return ok, min(max(s, 0.0), 1.0), min(max(t, 0.0), 1.0), it


def _nearest_vectorized(W, wu, wv):
    """:func:`_nearest` with numpy."""
    du = W[:, :, 0] - wu
    dv = W[:, :, 1] - wv
    d = du * du + dv * dv
    d[np.isnan(d)] = np.inf  # never the nearest, as in the loop
    return int(np.argmin(d))


@jit(work=lambda W, wu, wv: 30 + W.shape[0] * W.shape[1] // 200, vectorized=_nearest_vectorized)
def _nearest(W, wu, wv):
    """The flat index of the background point nearest to (wu, wv): the first in C order
    at the least distance (0 if no distance is below infinity)."""
    best = np.inf
    k = 0
    for i in range(W.shape[0]):
        for j in range(W.shape[1]):
            d = _d2(W, i, j, wu, wv)
            if d < best:
                best, k = d, i * W.shape[1] + j
    return k


# uncompiled: 40 to 130 us a point
@jit(work=lambda W, reflex, w, *out: 150 * w.shape[0] * w.shape[1] + 100)
def _locate_grid(W, reflex, w, ci, cj, pi, pj, ps, pt, found, patches, newton):
    """Locate the points w in serpentine order, the first one's search starting from the
    background point (ci, cj) nearest to it."""
    ni, nj = W.shape[0], W.shape[1]
    npi, npj = ni - 1, nj - 1
    nl, nm = w.shape[0], w.shape[1]
    stamp = np.zeros((npi, npj), np.int64)  # last point that tested each patch
    li = min(max(ci - 1, 0), npi - 1)  # previous patch: one around the closest point
    lj = min(max(cj - 1, 0), npj - 1)
    count = 0
    for m in range(nm):
        for step in range(nl):
            l = step if m % 2 == 0 else nl - 1 - step
            count += 1
            wu, wv = w[l, m, 0], w[l, m, 1]
            tested = 0
            hit_i, hit_j = -1, -1
            s, t, it = 0.0, 0.0, 0
            # 1. the patch found for the previous point
            stamp[li, lj] = count
            tested += 1
            ok, s, t, it = _solve(W, reflex, li, lj, wu, wv)
            if ok:
                hit_i, hit_j = li, lj
            else:
                # 2. walk downhill from the previous closest point to the closest one
                d = _d2(W, ci, cj, wu, wv)
                moved = True
                while moved:
                    moved = False
                    bi, bj = ci, cj
                    for di in range(-1, 2):
                        for dj in range(-1, 2):
                            ii, jj = ci + di, cj + dj
                            if 0 <= ii < ni and 0 <= jj < nj:
                                dd = _d2(W, ii, jj, wu, wv)
                                if dd < d:
                                    d, bi, bj = dd, ii, jj
                    if bi != ci or bj != cj:
                        ci, cj = bi, bj
                        moved = True
                # 3. the four patches around it, the one on w's side first
                qi = 0 if (ci == ni - 1 or (ci > 0 and _d2(W, ci - 1, cj, wu, wv) < _d2(W, ci + 1, cj, wu, wv))) else 1
                qj = 0 if (cj == nj - 1 or (cj > 0 and _d2(W, ci, cj - 1, wu, wv) < _d2(W, ci, cj + 1, wu, wv))) else 1
                for a in range(2):
                    for b in range(2):
                        ii = ci - 1 + (qi if a == 0 else 1 - qi)
                        jj = cj - 1 + (qj if b == 0 else 1 - qj)
                        if hit_i < 0 and 0 <= ii < npi and 0 <= jj < npj and stamp[ii, jj] != count:
                            stamp[ii, jj] = count
                            tested += 1
                            ok, s, t, it = _solve(W, reflex, ii, jj, wu, wv)
                            if ok:
                                hit_i, hit_j = ii, jj
                # 4. rings of patches around those four, until the background is covered
                r = 0
                while hit_i < 0:
                    r += 1
                    i0, i1 = ci - 1 - r, ci + r
                    j0, j1 = cj - 1 - r, cj + r
                    for side in range(4):
                        if side < 2:  # the rows j0 and j1 of the ring, whole
                            jj = j0 if side == 0 else j1
                            if jj < 0 or jj >= npj:
                                continue
                            a0, a1 = max(i0, 0), min(i1, npi - 1)
                        else:  # the columns i0 and i1, without the corners
                            ii = i0 if side == 2 else i1
                            if ii < 0 or ii >= npi:
                                continue
                            a0, a1 = max(j0 + 1, 0), min(j1 - 1, npj - 1)
                        for a in range(a0, a1 + 1):
                            if side < 2:
                                ii = a
                            else:
                                jj = a
                            if stamp[ii, jj] == count:
                                continue
                            stamp[ii, jj] = count
                            tested += 1
                            ok, s, t, it = _solve(W, reflex, ii, jj, wu, wv)
                            if ok:
                                hit_i, hit_j = ii, jj
                                break
                        if hit_i >= 0:
                            break
                    if i0 <= 0 and i1 >= npi - 1 and j0 <= 0 and j1 >= npj - 1:
                        break  # the whole background has been searched
            patches[l, m] = tested
            if hit_i < 0:
                found[l, m] = False
                pi[l, m], pj[l, m] = li, lj
                ps[l, m], pt[l, m] = np.nan, np.nan
                newton[l, m] = 0
                continue
            found[l, m] = True
            pi[l, m], pj[l, m] = hit_i, hit_j
            ps[l, m], pt[l, m] = s, t
            newton[l, m] = it
            li, lj = hit_i, hit_j
