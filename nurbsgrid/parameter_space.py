"""Forward mapping: the background grid to a parameter space (section 2 of the paper).

Four spaces, each built line by line and normalized so that every line runs 0 to 1:

- ``"uniform"`` (UPS, eq. 1): the grid indices.
- ``"arclength"`` (APS, eqs. 2-3): cumulative chord length.
- ``"centripetal"`` (CPS, eqs. 4-5): cumulative square root of chord length.
- ``"foley"`` (FPS, eq. 6): chord length corrected by the turning angle at both
  ends of each segment.

U is normalized on every i-line separately (``U[:, j]`` runs 0 to 1 for each j) and V
on every j-line (``V[i, :]`` for each i). A line whose points all coincide (a pole)
has no length: it gets the uniform parameterization.
"""

from __future__ import annotations

import numpy as np

from . import _validate
from ._jit import jit
from .errors import FoldedParameterSpaceError
from .options import SPACES, Space

__all__ = ["SPACES", "parameterize", "parameterize_lengths", "line_parameter", "segment_lengths", "cross3", "norm3",
           "check_unfolded"]


def parameterize(points: np.ndarray, method: Space = "arclength") -> tuple[np.ndarray, np.ndarray]:
    """Map a background grid to a parameter space.

    Parameters
    ----------
    points : (ni, nj, 3) float
        The background surface grid, ij-indexed.
    method : {"uniform", "arclength", "centripetal", "foley"}
        The parameter space.

    Returns
    -------
    U, V : (ni, nj) float64
        ``U[:, j]`` runs from 0 to 1 along every i-line, ``V[i, :]`` along every
        j-line; both are non-decreasing (strictly increasing where the points differ).
    """
    U, V, _ = parameterize_lengths(points, method)
    return U, V


def parameterize_lengths(points: np.ndarray, method: Space) -> tuple[np.ndarray, np.ndarray, tuple[np.ndarray, np.ndarray]]:
    """:func:`parameterize`, and the segment lengths along i and along j it measured
    (:func:`segment_lengths` of the lines, (ni - 1, nj) and (nj - 1, ni)), which the
    bicubic patches use again."""
    _validate.option("method", method, SPACES)
    points = _validate.grid_array("points", points, 3)
    U, e_i = _line_parameter(points, method, 0)
    V, e_j = _line_parameter(points, method, 1)
    return U, V, (e_i, e_j)


def line_parameter(points: np.ndarray, method: Space, axis: int = 0) -> np.ndarray:
    """Normalized parameter along ``axis`` of every line of a point array.

    Parameters
    ----------
    points : (n, ..., 3) float (with the line along ``axis``)
        Points; the last axis holds the coordinates.
    method : {"uniform", "arclength", "centripetal", "foley"}
    axis : int
        The axis along which each line runs.

    Returns
    -------
    (n, ...) float64
        0 at the first point of every line and 1 at the last.
    """
    return _line_parameter(points, method, axis)[0]


def _line_parameter(points: np.ndarray, method: Space, axis: int) -> tuple[np.ndarray, np.ndarray]:
    """:func:`line_parameter` and the segment lengths (n - 1, ...) along the lines."""
    p = np.moveaxis(np.asarray(points, dtype=np.float64), axis, 0)
    n = p.shape[0]
    e = segment_lengths(p)  # (n-1, ...)
    if method == "uniform":
        d = np.ones_like(e)
    elif method == "arclength":
        d = e
    elif method == "centripetal":
        d = np.sqrt(e)
    elif method == "foley":
        d = _foley_increments(p, e)
    else:  # pragma: no cover - validated by callers
        raise ValueError(method)
    t = np.zeros((n,) + e.shape[1:])
    np.cumsum(d, axis=0, out=t[1:])
    total = t[-1]
    pole = ~(total > 0)
    with np.errstate(invalid="ignore", divide="ignore"):
        if pole.any():
            uniform = np.linspace(0.0, 1.0, n).reshape((n,) + (1,) * (t.ndim - 1))
            t = np.where(pole, uniform, t / np.where(pole, 1.0, total))
        else:  # the same, without the uniform lines no line needs
            t = t / total
    t[-1] = 1.0  # exactly, whatever the rounding of the sum
    return np.moveaxis(t, 0, axis), e


def segment_lengths(p: np.ndarray) -> np.ndarray:
    """Lengths of the segments along axis 0 of a point array.

    Parameters
    ----------
    p : (n, ..., d) float

    Returns
    -------
    (n - 1, ...) float64
        ``np.linalg.norm(np.diff(p, axis=0), axis=-1)``, bit for bit (the squares summed
        in the same order), a coordinate at a time: without the loops over d numbers
        that take most of numpy's time on such arrays.
    """
    e = None
    for c in range(p.shape[-1]):
        q = p[..., c]
        d = q[1:] - q[:-1]
        e = d * d if e is None else e + d * d
    return np.sqrt(e)


def cross3(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``np.cross(a, b)`` of (..., 3) arrays, bit for bit, a coordinate at a time (without
    np.cross's moving of axes, which costs more than the products on a few hundred
    vectors).

    Returns
    -------
    (..., 3) float64
    """
    out = np.empty(np.broadcast_shapes(a.shape, b.shape))
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    out[..., 0] = a1 * b2 - a2 * b1
    out[..., 1] = a2 * b0 - a0 * b2
    out[..., 2] = a0 * b1 - a1 * b0
    return out


def norm3(v: np.ndarray) -> np.ndarray:
    """``np.linalg.norm(v, axis=-1)`` of a (..., 3) array, bit for bit (the squares summed
    in its order; of a single vector too, which numpy takes by ``dot``), a coordinate at a
    time.

    Returns
    -------
    (...,) float64
    """
    x, y, z = v[..., 0], v[..., 1], v[..., 2]
    return np.sqrt(x * x + y * y + z * z)


def _foley_increments(p: np.ndarray, e: np.ndarray) -> np.ndarray:
    """Increments of eq. 6 along axis 0, from points ``p`` and segment lengths ``e``.

    ``dU_k = 3/2 e_k [2/3 + th_{k-1} e_{k-1} / (e_{k-1} + e_k) + th_k e_{k+1} / (e_k + e_{k+1})]``
    for the segment k from point k-1 to point k (``th`` the deflection at a point,
    ``min(pi - theta, pi/2)``); at the two ends of a line the missing neighbour
    terms are dropped.
    """
    n = p.shape[0]
    th = np.zeros((n,) + e.shape[1:])  # deflection at each point; 0 at both ends
    if n >= 3:
        a = p[:-2] - p[1:-1]
        b = p[2:] - p[1:-1]
        na = np.linalg.norm(a, axis=-1)
        nb = np.linalg.norm(b, axis=-1)
        with np.errstate(invalid="ignore", divide="ignore"):
            cos = np.einsum("...k,...k->...", a, b) / (na * nb)
        theta = np.arccos(np.clip(np.nan_to_num(cos, nan=-1.0), -1.0, 1.0))
        th[1:-1] = np.minimum(np.pi - theta, np.pi / 2)
    # segment k (0-based, between points k and k+1) has neighbours k-1 and k+1
    prev_e = np.zeros_like(e)
    prev_e[1:] = e[:-1]
    next_e = np.zeros_like(e)
    next_e[:-1] = e[1:]
    with np.errstate(invalid="ignore", divide="ignore"):
        left = np.where(prev_e + e > 0, th[:-1] * prev_e / (prev_e + e), 0.0)
        right = np.where(e + next_e > 0, th[1:] * next_e / (e + next_e), 0.0)
    return 1.5 * e * (2.0 / 3.0 + left + right)


def check_unfolded(U: np.ndarray, V: np.ndarray) -> np.ndarray:
    """Check that no patch of (U, V) folds; return where patches are concave.

    A patch (i, j) has corners (i, j), (i+1, j), (i+1, j+1), (i, j+1), counter-
    clockwise when U grows along i and V along j. Its corner turns (the cross
    products of the two sides at each corner) are all positive for a convex patch.
    A patch may have one reflex corner (concave, still a simple quadrilateral that
    the search handles) and corners where a side has no length (a patch collapsed to
    a triangle at a pole). Two or more reflex corners, or no positive area, mean the
    patch is folded or reversed: the parameter space folds.

    Returns
    -------
    (ni-1, nj-1) int8
        The reflex corner of each patch (0 to 3 in the order above), -1 if convex.

    Raises
    ------
    FoldedParameterSpaceError
        Naming how many patches fold and the first.
    """
    U = np.ascontiguousarray(U, dtype=np.float64)
    V = np.ascontiguousarray(V, dtype=np.float64)
    shape = (max(U.shape[0] - 1, 0), max(U.shape[1] - 1, 0))
    reflex = np.empty(shape, np.int8)
    bad = np.empty(shape, np.bool_)
    _patch_corners(U, V, reflex, bad)
    if bad.any():
        i, j = np.argwhere(bad)[0]
        raise FoldedParameterSpaceError(
            f"the parameter space folds: {int(bad.sum())} of {bad.size} patches fold over, "
            f"the first at patch (i, j) = ({i}, {j}); the background grid crosses "
            "itself or is too skewed for this space"
        )
    return reflex


def _patch_corners_vectorized(U, V, reflex, bad):
    """:func:`_patch_corners` with numpy (its operations, its bits)."""
    ru = [U[:-1, :-1], U[1:, :-1], U[1:, 1:], U[:-1, 1:]]  # corners counter-clockwise
    rv = [V[:-1, :-1], V[1:, :-1], V[1:, 1:], V[:-1, 1:]]
    # side k runs from corner k to corner k + 1; at corner k the two sides are side k
    # and side k - 1 reversed (negation is exact: the sines are those of the corners'
    # own vectors, bit for bit). Each grid edge once: sides 2 and 3 of a patch are sides
    # 0 and 1 of its neighbours, reversed (negated: the same numbers but for the sign of
    # a zero, which no sine below tells; hypot ignores signs)
    du_i, dv_i = U[1:] - U[:-1], V[1:] - V[:-1]  # (ni-1, nj): along i
    du_j, dv_j = U[:, 1:] - U[:, :-1], V[:, 1:] - V[:, :-1]  # (ni, nj-1): along j
    eu = [du_i[:, :-1], du_j[1:], -du_i[:, 1:], -du_j[:-1]]
    ev = [dv_i[:, :-1], dv_j[1:], -dv_i[:, 1:], -dv_j[:-1]]
    crosses = [ev[k] * eu[k - 1] - eu[k] * ev[k - 1] for k in range(4)]
    # cross / norms < -1e-12 needs cross < 0: the lengths (hypot, the slow part) only
    # where some corner turns that way (none in a convex space)
    if any((cross < 0).any() for cross in crosses):
        along_i, along_j = np.hypot(du_i, dv_i), np.hypot(du_j, dv_j)
        length = [along_i[:, :-1], along_j[1:], along_i[:, 1:], along_j[:-1]]
    corner = []
    for k in range(4):
        cross = crosses[k]
        if not (cross < 0).any():
            corner.append(np.zeros(cross.shape, dtype=bool))
            continue
        norms = length[k] * length[k - 1]
        with np.errstate(invalid="ignore", divide="ignore"):
            # a corner with a side of no length has no angle (its sine counts as 0)
            corner.append((norms > 0) & (cross / norms < -1e-12))
    area = 0.5 * sum(ru[k] * rv[(k + 1) % 4] - ru[(k + 1) % 4] * rv[k] for k in range(4))
    count = corner[0].astype(np.int8) + corner[1] + corner[2] + corner[3]
    bad[:] = (count >= 2) | ~(area > 0)
    reflex[:] = -1
    for k in (3, 2, 1, 0):  # the first reflex corner
        reflex[corner[k]] = k


@jit(work=lambda U, V, reflex, bad: 60 * (5 + U.size // 1000), vectorized=_patch_corners_vectorized)
def _patch_corners(U, V, reflex, bad):
    """Each patch's first reflex corner (0 to 3 counter-clockwise from (i, j), -1 if
    convex) into ``reflex``, and into ``bad`` whether it folds (two or more reflex
    corners, or no positive area): (ni - 1, nj - 1) each."""
    eu = np.empty(4)
    ev = np.empty(4)
    for i in range(reflex.shape[0]):
        for j in range(reflex.shape[1]):
            u00, u10, u11, u01 = U[i, j], U[i + 1, j], U[i + 1, j + 1], U[i, j + 1]
            v00, v10, v11, v01 = V[i, j], V[i + 1, j], V[i + 1, j + 1], V[i, j + 1]
            # the sides as the numpy form has them: along i and j, the last two negated
            a_u, a_v = u10 - u00, v10 - v00  # side 0: i-edge at j
            b_u, b_v = u11 - u10, v11 - v10  # side 1: j-edge at i + 1
            c_u, c_v = u11 - u01, v11 - v01  # side 2 reversed: i-edge at j + 1
            d_u, d_v = u01 - u00, v01 - v00  # side 3 reversed: j-edge at i
            eu[0], ev[0] = a_u, a_v
            eu[1], ev[1] = b_u, b_v
            eu[2], ev[2] = -c_u, -c_v
            eu[3], ev[3] = -d_u, -d_v
            count = 0
            first = -1
            for k in range(4):
                q = (k + 3) % 4
                cross = ev[k] * eu[q] - eu[k] * ev[q]
                # cross / norms < -1e-12 needs cross < 0 (norms > 0): the lengths (hypot,
                # the slow part) only then
                if cross < 0:
                    norms = np.hypot(eu[k], ev[k]) * np.hypot(eu[q], ev[q])
                    if norms > 0 and cross / norms < -1e-12:
                        count += 1
                        if first < 0:
                            first = k
            ru = (u00, u10, u11, u01)
            rv = (v00, v10, v11, v01)
            area = 0.0
            for k in range(4):
                area += ru[k] * rv[(k + 1) % 4] - ru[(k + 1) % 4] * rv[k]
            area = 0.5 * area
            bad[i, j] = count >= 2 or not area > 0
            reflex[i, j] = first
