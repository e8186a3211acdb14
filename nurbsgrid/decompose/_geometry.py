"""Small plane-geometry helpers over numpy arrays."""

from __future__ import annotations

import numpy as np

__all__ = ["coons", "skewness", "resample", "signed_area", "centroid", "inside", "inside_face", "segment_crosses",
           "offset_normals"]


def coons(imin: np.ndarray, imax: np.ndarray, jmin: np.ndarray, jmax: np.ndarray) -> np.ndarray:
    """Linear Coons patch (TFI with blending linear in the point index) of four sides.

    Parameters
    ----------
    imin, imax : (nj + 1, k) float
        The sides l = 0 and l = ni.
    jmin, jmax : (ni + 1, k) float
        The sides m = 0 and m = nj; corners shared with imin and imax.

    Returns
    -------
    (ni + 1, nj + 1, k) float64
    """
    imin, imax, jmin, jmax = (np.asarray(x, dtype=np.float64) for x in (imin, imax, jmin, jmax))
    xi = np.linspace(0.0, 1.0, jmin.shape[0])[:, None, None]
    eta = np.linspace(0.0, 1.0, imin.shape[0])[None, :, None]
    p00, p10, p01, p11 = jmin[0], jmin[-1], jmax[0], jmax[-1]
    w = (
        (1 - xi) * imin[None] + xi * imax[None] + (1 - eta) * jmin[:, None] + eta * jmax[:, None]
        - ((1 - xi) * (1 - eta) * p00 + xi * (1 - eta) * p10 + (1 - xi) * eta * p01 + xi * eta * p11)
    )
    w[0], w[-1], w[:, 0], w[:, -1] = imin, imax, jmin, jmax
    return w


def resample(points: np.ndarray, param: np.ndarray, count: int) -> np.ndarray:
    """(count + 1, 2): points at equal steps of ``param`` (0 to 1) along a polyline."""
    s = np.linspace(0.0, 1.0, count + 1)
    out = np.column_stack([np.interp(s, param, points[:, 0]), np.interp(s, param, points[:, 1])])
    out[0], out[-1] = points[0], points[-1]
    return out


def resample_index(points: np.ndarray, count: int) -> np.ndarray:
    """(count + 1, 2): a run of points resampled by index to ``count`` intervals."""
    n = points.shape[0] - 1
    if n == count:
        return points.copy()
    t = np.linspace(0.0, n, count + 1)
    return np.column_stack([np.interp(t, np.arange(n + 1), points[:, k]) for k in range(2)])


def loop_polygon(edges, oriented) -> np.ndarray:
    """The polygon of a loop of edges, ``oriented`` as (edge index, forward) pairs:
    each edge's polyline in the loop's direction, its last point left to the next."""
    return np.concatenate([(edges[e].points if fwd else edges[e].points[::-1])[:-1] for e, fwd in oriented])


def signed_area(poly: np.ndarray) -> float:
    """Signed area of a closed polygon (n, 2) (first point not repeated): > 0 counter-clockwise."""
    x, y = poly[:, 0], poly[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))


def centroid(poly: np.ndarray) -> np.ndarray:
    """(2,): area centroid of a closed polygon (vertex mean when its area vanishes)."""
    x, y = poly[:, 0], poly[:, 1]
    cr = x * np.roll(y, -1) - np.roll(x, -1) * y
    a = 0.5 * cr.sum()
    if abs(a) < 1e-300:
        return poly.mean(axis=0)
    return np.array([((x + np.roll(x, -1)) * cr).sum(), ((y + np.roll(y, -1)) * cr).sum()]) / (6.0 * a)


def inside(poly: np.ndarray, pts: np.ndarray) -> np.ndarray:
    """(m,) bool: whether each point lies inside a closed polygon (even-odd rule)."""
    pts = np.atleast_2d(pts)
    a, b = poly, np.roll(poly, -1, axis=0)
    px, py = pts[:, 0:1], pts[:, 1:2]
    straddle = (a[None, :, 1] > py) != (b[None, :, 1] > py)
    with np.errstate(divide="ignore", invalid="ignore"):
        x = a[None, :, 0] + (py - a[None, :, 1]) * (b[None, :, 0] - a[None, :, 0]) / (b[None, :, 1] - a[None, :, 1])
    return (np.count_nonzero(straddle & (px < x), axis=1) % 2) == 1


def inside_face(face, pts: np.ndarray) -> np.ndarray:
    """(m,) bool: whether each point (m, 2) lies on a face (a FaceLoops): inside its
    outer loop and outside its holes."""
    pts = np.atleast_2d(np.asarray(pts, dtype=np.float64))
    ok = inside(face.loops[0].polyline(), pts)
    for hole in face.loops[1:]:
        ok &= ~inside(hole.polyline(), pts)
    return ok


def tangent(poly: np.ndarray, *, at_end: bool = False) -> np.ndarray:
    """The unit direction of a polyline leaving its start (or arriving at its end);
    zero for a polyline of one point."""
    steps = np.diff(poly, axis=0)
    steps = steps[np.linalg.norm(steps, axis=1) > 0]
    if not len(steps):
        return np.zeros(2)
    t = steps[-1] if at_end else steps[0]
    return t / np.linalg.norm(t)


def crossings(p: np.ndarray, r: np.ndarray, poly: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Where the line p + t r meets each segment of a polyline: (t, u), u the fraction
    along the segment; nan where they are parallel."""
    a0, a1 = poly[:-1], poly[1:]
    s = a1 - a0
    den = r[0] * s[:, 1] - r[1] * s[:, 0]
    qp = a0 - p
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (qp[:, 0] * s[:, 1] - qp[:, 1] * s[:, 0]) / den
        u = (qp[:, 0] * r[1] - qp[:, 1] * r[0]) / den
    flat = np.abs(den) <= 1e-300
    return np.where(flat, np.nan, t), np.where(flat, np.nan, u)


def segment_crosses(p: np.ndarray, q: np.ndarray, poly: np.ndarray, *, closed: bool, margin: float = 1e-6) -> bool:
    """Whether the segment p-q crosses a polyline away from its own end points.

    Intersections within ``margin`` (a fraction of |pq|) of p or q are ignored: a cut
    starts and ends on the boundary.
    """
    t, u = crossings(p, q - p, poly if not closed else np.vstack([poly, poly[:1]]))
    with np.errstate(invalid="ignore"):
        return bool(((t > margin) & (t < 1 - margin) & (u >= 0) & (u <= 1)).any())


def ray_hit(p: np.ndarray, d: np.ndarray, polys: list[np.ndarray], margin: float) -> float:
    """Distance along the ray from p in the unit direction d to its first crossing of
    the polylines (each closed when its last point is its first), ignoring crossings
    nearer than ``margin``; inf when it meets none."""
    best = np.inf
    for poly in polys:
        t, u = crossings(p, d, poly)
        with np.errstate(invalid="ignore"):
            ok = (t > margin) & (u >= 0) & (u <= 1)
        if ok.any():
            best = min(best, float(t[ok].min()))
    return best


def offset_normals(poly: np.ndarray, cap: float = 2.0):
    """A function giving, at points on a closed polyline, the unit left normal scaled
    for a mitred offset (1 / cos of half the turn at a vertex, at most ``cap``).

    Parameters
    ----------
    poly : (n, 2) float
        The closed polyline (first point not repeated).

    Returns
    -------
    callable (m, 2) -> (m, 2)
    """
    a, b = poly, np.roll(poly, -1, axis=0)
    t = b - a
    t = t / np.linalg.norm(t, axis=1, keepdims=True)
    seg_n = np.column_stack([-t[:, 1], t[:, 0]])
    prev = np.roll(seg_n, 1, axis=0)
    vn = seg_n + prev
    vn = vn / np.maximum(np.linalg.norm(vn, axis=1, keepdims=True), 1e-300)
    cos_half = np.einsum("ij,ij->i", vn, seg_n)
    vn = vn / np.clip(cos_half, 1.0 / cap, None)[:, None]
    scale = max(float(np.ptp(poly, axis=0).max()), 1e-300)

    def normals(pts: np.ndarray) -> np.ndarray:
        pts = np.atleast_2d(pts)
        d_v = np.linalg.norm(pts[:, None, :] - a[None], axis=2)
        kv = np.argmin(d_v, axis=1)
        ab = b - a
        w = np.einsum("mnk,nk->mn", pts[:, None, :] - a[None], ab) / np.einsum("nk,nk->n", ab, ab)
        w = np.clip(w, 0.0, 1.0)
        foot = a[None] + w[..., None] * ab[None]
        ks = np.argmin(np.linalg.norm(pts[:, None, :] - foot, axis=2), axis=1)
        at_vertex = d_v[np.arange(len(pts)), kv] < 1e-9 * scale
        return np.where(at_vertex[:, None], vn[kv], seg_n[ks])

    return normals


def skewness(grid: np.ndarray) -> float:
    """Largest equiangle skewness ``max((amax - 90) / 90, (90 - amin) / 90)`` of the
    cells of a plane grid (ni, nj, 2); cells with a side of zero length are left out."""
    p = np.asarray(grid, dtype=np.float64)
    corners = [p[:-1, :-1], p[1:, :-1], p[1:, 1:], p[:-1, 1:]]
    worst = 0.0
    angles = []
    for k in range(4):
        a = corners[k - 1] - corners[k]
        b = corners[(k + 1) % 4] - corners[k]
        la, lb = np.linalg.norm(a, axis=-1), np.linalg.norm(b, axis=-1)
        with np.errstate(invalid="ignore", divide="ignore"):
            cos = np.einsum("...k,...k->...", a, b) / (la * lb)
        angles.append(np.degrees(np.arccos(np.clip(cos, -1.0, 1.0))))
    angles = np.stack(angles)
    ok = np.all(np.isfinite(angles), axis=0)
    if ok.any():
        s = np.maximum((angles.max(axis=0) - 90.0) / 90.0, (90.0 - angles.min(axis=0)) / 90.0)
        worst = float(s[ok].max())
    return worst
