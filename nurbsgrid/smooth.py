"""Elliptic smoothing of a grid in the parameter space, with the surface's own metric.

The algebraic grid of the method (TFI in the parameter space) carries every kink of
the boundary distribution into the interior and depends on the parameter space it
was made in. :func:`smooth` moves its interior points, in the parameter space (U, V),
until the physical grid x(xi, eta) = R(U(xi, eta), V(xi, eta)) satisfies the surface
grid equations (Winslow's, with control functions; Thompson, Warsi & Mastin, and for
surfaces Khamayseh & Kuprat, Handbook of Grid Generation ch. 9; Steinbrenner & Chawner
for GRIDGEN)::

    alpha (x_xixi + Phi x_xi) - 2 beta x_xieta + gamma (x_etaeta + Psi x_eta) = 0
    tangentially to the surface, with
    alpha = x_eta . x_eta,  beta = x_xi . x_eta,  gamma = x_xi . x_xi.

Written with x = R(U, V) this is the system for (U, V) whose coefficients come from
the first fundamental form g11 = R_U . R_U, g12 = R_U . R_V, g22 = R_V . R_V of the
surface with respect to (U, V) (alpha = g11 U_eta^2 + 2 g12 U_eta V_eta + g22 V_eta^2
and so on), plus the Beltrami terms (the Christoffel symbols of the surface in (U, V)).
Rather than differentiating the metric to get those, the equations are discretized on
the physical points themselves (central differences of x over the grid's indices) and
only their tangential part is solved, through the metric: a point's step in (U, V) is
G^-1 [R_U R_V]^T r / (2 (alpha + gamma)) for the residual vector r. The discrete
equations are then the same whatever the parameterization of the surface: a grid
smoothed from the uniform space and from the arc-length space is the same grid.

Solver: nonlinear point SOR (compiled with numba, no Python loop per point), on a
sequence of grids (every other grid line, coarse to fine: each level starts from the
one below, interpolated), with a relaxation factor near the optimal one for the
Laplacian. Between sweeps, points move in the tangent planes of the last evaluation
of the surface; the surface (points and R_U, R_V) is evaluated again every few sweeps,
and always before the tolerance is accepted, so that the converged grid satisfies the
equations on the surface itself.

Control functions (Phi, Psi):

- ``"none"``: Winslow's equations, the smoothest grid, blind to the boundary spacing.
- ``"thomas-middlecoff"``: Phi = -(x_xi . x_xixi) / |x_xi|^2 from the points of the
  sides jmin and jmax, interpolated linearly in eta between them (Psi likewise from
  imin and imax): the boundary spacing propagates into the interior.
- ``orthogonal`` sides: boundary control in the manner of Steger & Sorenson and of
  Hilgenstock & White. At each point of the first grid line off the side, sources
  are corrected, under-relaxed, by the step that would bring the point onto the
  normal to the side (in the surface) at the requested first-cell distance; they
  decay into the interior as exp(-0.5 k) over the k-th line.

Boundary points never move (conformal blocks stay conformal). A grid with folded
cells (in the parameter space) is never returned: the last unfolded iterate is kept,
or :class:`SmoothingError` is raised when there is none (a folded start that the
solver could not unfold).
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.interpolate import RectBivariateSpline

from ._jit import jit
from .errors import GridError, InputError, SmoothingError, SmoothingWarning
from .options import Smoothing
from .patches import evaluate_derivatives, hermite_data

__all__ = [
    "SurfaceMap",
    "SmoothResult",
    "SmoothingError",
    "SmoothingWarning",
    "smooth",
    "smooth_quietly",
    "smooth_grid",
    "mapper_derivatives",
    "folded_cells_uv",
]

#: ``surface_map(w) -> (x, R_U, R_V)``: for parameter-space points ``w`` of shape
#: ``(..., 2)``, the surface points and the derivatives dR/dU, dR/dV, each ``(..., 3)``.
SurfaceMap = Callable[[np.ndarray], tuple[np.ndarray, np.ndarray, np.ndarray]]

_COARSEN_ABOVE = 40  # grids with more lines than this both ways are first solved coarser
_DECAY = 0.5  # decay of boundary-control sources per grid line into the interior
_SOURCE_LIMIT = 1.8  # |Phi|, |Psi| below 2 keep the stencil's weights positive
_FINE_OMEGA = 0.8  # SOR factor of the finer grids, as a fraction of the Laplacian's optimal one above 1
_CORNER_BLEND = 3.0  # cells (of the finest grid) over which the target turns toward a corner's other side
_COARSE_SWEEPS = 300  # the most sweeps of a coarser grid
_REFRESH_MOVE = 0.25  # evaluate the surface again once points may have moved this many cells


@dataclass(frozen=True, eq=False)
class SmoothResult:
    """The outcome of :func:`smooth`.

    Attributes
    ----------
    w : (nl, nm, 2) float64
        The smoothed grid in the parameter space (boundary points unchanged).
    history : (iterations,) float64
        The largest change of (U, V) in each sweep of the finest grid, relative to
        the extent of the parameter space.
    iterations : int
        Sweeps of the finest grid.
    converged : bool
        The largest change fell below the tolerance on the surface itself.
    status : str
        ``"converged"``, ``"max_iterations"``, ``"stalled"``, ``"diverged"`` or
        ``"off surface"``; with ``", kept the last unfolded iterate"`` appended when
        the final iterate folded and an earlier one is returned.
    levels : tuple of (nl, nm, sweeps)
        The grids solved, coarse to fine, and their sweeps.
    evaluations : int
        Calls of the surface map.
    omega : float
        The SOR relaxation factor of the finest grid.
    """

    w: np.ndarray
    history: np.ndarray
    iterations: int
    converged: bool
    status: str
    levels: tuple[tuple[int, int, int], ...]
    evaluations: int
    omega: float

    def shortfall(self, tolerance: float) -> str | None:
        """What stopped the smoothing short of ``tolerance``, in a sentence; None
        where it converged."""
        if self.converged:
            return None
        last = self.history[-1] if len(self.history) else float("nan")
        return (
            f"elliptic smoothing of a {self.w.shape[0]}x{self.w.shape[1]} grid stopped before its tolerance "
            f"{tolerance:g}: {self.status} after {self.iterations} iterations (last change {last:.3g})"
        )

    def __repr__(self) -> str:
        last = f"{self.history[-1]:.2e}" if self.history.size else "-"
        return (
            f"SmoothResult({self.w.shape[0]}x{self.w.shape[1]}, {self.status}, "
            f"{self.iterations} iterations, last change {last})"
        )


def smooth(w0: np.ndarray, surface_map: SurfaceMap, smoothing: Smoothing | None = None) -> SmoothResult:
    """Smooth a grid in the parameter space by the surface grid equations.

    Parameters
    ----------
    w0 : (nl, nm, 2) float
        The starting grid in the parameter space (the TFI grid); its boundary points
        stay where they are.
    surface_map : callable
        ``surface_map(w)`` for ``w`` of shape ``(nl, nm, 2)`` returns the surface
        points and dR/dU, dR/dV there, each ``(nl, nm, 3)`` (see
        :func:`mapper_derivatives`). It may raise
        :class:`~nurbsgrid.errors.OffSurfaceError`.
    smoothing : Smoothing, optional
        Control functions, orthogonal sides, tolerance, iteration bound, relaxation
        (default: ``Smoothing()``).

    Returns
    -------
    SmoothResult

    Raises
    ------
    InputError
        ``w0`` is not an (nl, nm, 2) finite array, or ``surface_map`` returns arrays
        of the wrong shape.
    SmoothingError
        Every iterate folds (the start folds and the solver could not unfold it).

    Warns
    -----
    SmoothingWarning
        The tolerance was not reached (iteration bound, stall, divergence); the
        result is still the last unfolded iterate.
    """
    result = smooth_quietly(w0, surface_map, smoothing)
    why = result.shortfall((Smoothing() if smoothing is None else smoothing).tolerance)
    if why is not None:
        warnings.warn(why, SmoothingWarning, stacklevel=2)
    return result


def smooth_quietly(w0: np.ndarray, surface_map: SurfaceMap, smoothing: Smoothing | None = None) -> SmoothResult:
    """:func:`smooth` without its warning, for a caller that reports the shortfall
    itself (:meth:`SmoothResult.shortfall`): the face gridding of ``mesh_cad``, which
    names the face."""
    opts = Smoothing() if smoothing is None else smoothing
    if not isinstance(opts, Smoothing):
        raise InputError(f"smoothing must be a Smoothing; got {type(opts).__name__}")
    w0 = np.array(w0, dtype=np.float64)
    if w0.ndim != 3 or w0.shape[2] != 2 or w0.shape[0] < 2 or w0.shape[1] < 2:
        raise InputError(f"w0 must have shape (nl, nm, 2) with nl, nm >= 2; got {w0.shape}")
    if not np.isfinite(w0).all():
        raise InputError("w0 has NaN or infinite coordinates")
    nl, nm = w0.shape[:2]
    extent = float(np.ptp(w0.reshape(-1, 2), axis=0).max())
    if nl < 3 or nm < 3 or not extent > 0:
        return SmoothResult(w0, np.zeros(0), 0, True, "converged", ((nl, nm, 0),), 0, 1.0)
    orient = _orientation(w0)
    if orient == 0:
        raise InputError("w0 encloses no area in the parameter space")

    # the grids, coarse to fine, as index subsets of the finest one
    chain = [(np.arange(nl), np.arange(nm))]
    while min(len(chain[-1][0]), len(chain[-1][1])) > _COARSEN_ABOVE:
        il, im = chain[-1]
        chain.append((_coarser(il), _coarser(im)))
    chain.reverse()

    counter = [0]

    def evaluate(w: np.ndarray):
        counter[0] += 1
        x, ru, rv = surface_map(w)
        out = [np.ascontiguousarray(a, dtype=np.float64) for a in (x, ru, rv)]
        for name, a in zip(("points", "dR/dU", "dR/dV"), out):
            if a.shape != w.shape[:2] + (3,):
                raise InputError(f"surface_map returned {name} of shape {a.shape}; expected {w.shape[:2] + (3,)}")
        return out

    # the algebraic grid's own first cells, for orthogonal sides without a spacing
    x0 = evaluate(w0)[0] if opts.orthogonal and opts.spacing is None else None
    levels = []
    w = None
    controls = []
    prev_idx = None
    for depth, (il, im) in enumerate(chain):
        finest = depth == len(chain) - 1
        start = w0[np.ix_(il, im)].copy()
        if w is not None:
            # the coarse grid's correction to the algebraic grid, interpolated: it is
            # smooth where (U, V) themselves are not (clustered sides)
            correction = _prolong(w - w0[np.ix_(*prev_idx)], prev_idx, (il, im))
            start[1:-1, 1:-1] += correction[1:-1, 1:-1]
        # first-cell spacing on a coarse grid: the fine spacing over the coarse first step
        x0_level = None if x0 is None else x0[np.ix_(il, im)]
        # the coarsest grid starts from the algebraic one: the smooth error dominates and
        # SOR near its optimal factor removes it fastest; finer grids start close to
        # their solution, with rough interpolation errors that a smaller factor damps
        stretch = 1.0 if depth == 0 else _FINE_OMEGA
        algebraic = w0[np.ix_(il, im)]
        if w is not None and folded_cells_uv(start, orient) > folded_cells_uv(algebraic, orient):
            start = algebraic.copy()
        # a coarser grid only gives the next one its start: its own discretization error
        # (4x per halving) is far above the tolerance, so it stops sooner
        coarseness = len(chain) - 1 - depth
        bound = opts.max_iterations if finest else min(opts.max_iterations, _COARSE_SWEEPS)
        budget = (opts.tolerance * 4.0**coarseness, bound)
        try:
            out = _solve_level(start, evaluate, opts, orient, extent, (il, im), x0_level, stretch, controls, budget)
        except GridError:
            if w is None:
                raise
            # the interpolated start left the surface: start again from the algebraic grid
            out = _solve_level(
                algebraic.copy(), evaluate, opts, orient, extent, (il, im), x0_level, stretch, controls, budget
            )
        w, history, status, omega, good, controls = out
        levels.append((len(il), len(im), len(history)))
        prev_idx = (il, im)
        if finest:
            break
        if good is not None:
            w = good

    converged = status == "converged"
    if good is None:
        raise SmoothingError(
            f"elliptic smoothing of a {nl}x{nm} grid found no unfolded grid "
            f"({folded_cells_uv(w, orient)} folded cells at the end, status {status})"
        )
    if good is not w:
        status += ", kept the last unfolded iterate"
        converged = False
    return SmoothResult(
        w=good,
        history=np.asarray(history, dtype=np.float64),
        iterations=len(history),
        converged=converged,
        status=status,
        levels=tuple(levels),
        evaluations=counter[0],
        omega=omega,
    )


def _solve_level(w, evaluate, opts, orient, extent, index, x0, stretch, coarse_controls, budget):
    """Smooth one grid of the sequence; returns (w, history, status, omega, last unfolded)."""
    nl, nm = w.shape[:2]
    w = np.ascontiguousarray(w)
    x, T, M = _frame(w, evaluate)
    # boundary points do not move: their physical points are fixed from here on
    phi, psi = _thomas_middlecoff(x) if opts.control == "thomas-middlecoff" else (np.zeros((nl, nm)),) * 2
    controls = [_SideControl(side, x0, x, T, orient, opts, index) for side in opts.orthogonal]
    for c, coarse in zip(controls, coarse_controls):
        c.start_from(coarse)
    Phi = phi.copy()
    Psi = psi.copy()
    mu = 0.5 * (math.cos(math.pi / (nl - 1)) + math.cos(math.pi / (nm - 1)))
    omega = 2.0 / (1.0 + math.sqrt(max(1.0 - mu * mu, 0.0)))
    omega = 1.0 + stretch * (min(omega, 1.97) - 1.0)
    history: list[float] = []
    good = w.copy() if folded_cells_uv(w, orient) == 0 else None
    since = 0  # sweeps since the surface was evaluated
    moved = 0.0  # how far points may have moved since, in cells
    cell = 1.0 / (max(nl, nm) - 1)
    recheck = False
    status = "max_iterations"
    tolerance, bound = budget
    window = max(200, bound // 4)
    it = 0
    while it < bound:
        if recheck or (moved > _REFRESH_MOVE and since >= 2):
            try:
                x_new, T, M = _frame(w, evaluate)
            except GridError:
                status = "off surface"
                break
            x[1:-1, 1:-1] = x_new[1:-1, 1:-1]
            since = 0
            moved = 0.0
            recheck = False
            if folded_cells_uv(w, orient) == 0:
                good = w.copy()
        if controls:
            Phi[:] = phi
            Psi[:] = psi
            for c in controls:
                c.update(x, T, opts.relaxation)
                c.add_sources(Phi, Psi)
            np.clip(Phi, -_SOURCE_LIMIT, _SOURCE_LIMIT, out=Phi)
            np.clip(Psi, -_SOURCE_LIMIT, _SOURCE_LIMIT, out=Psi)
        change = _sweep(w, x, T, M, Phi, Psi, omega, orient) / extent
        it += 1
        since += 1
        moved += change / cell
        history.append(change)
        if not math.isfinite(change):
            status = "diverged"
            break
        if change < tolerance:
            if since == 1:
                status = "converged"
                break
            recheck = True  # check again on the surface itself
        if it >= 2 * window and min(history[-window:]) > 0.9 * min(history[:-window]):
            status = "stalled"
            break
    if status in ("converged", "max_iterations", "stalled") and folded_cells_uv(w, orient) == 0:
        if status == "converged" or _on_surface(w, evaluate):
            good = w
    return w, history, status, omega, good, controls


def _on_surface(w, evaluate) -> bool:
    try:
        evaluate(w)
    except GridError:
        return False
    return True


class _SideControl:
    """Boundary control of one side: first-cell vectors normal to it, at a spacing."""

    def __init__(self, side, x0, x, T, orient, opts, index):
        self.side = side
        # axis: the index across the side; b, f: the side's line and the first one off it
        self.axis = 1 if side in ("jmin", "jmax") else 0
        n_across = x.shape[self.axis]
        low = side.endswith("min")
        self.b = 0 if low else n_across - 1
        self.f = 1 if low else n_across - 2
        self.inward = 1.0 if low else -1.0
        across = index[self.axis]
        self.along = index[1 - self.axis]  # the finest grid's indices along the side
        # index steps of this grid in the finest one's units, across the side and at it
        self.steps = tuple(float(ix[1] - ix[0]) if low or ax != self.axis else float(ix[-1] - ix[-2])
                           for ax, ix in enumerate(index))  # fmt: skip
        xb = self._line(x, self.b)
        self.normal = self._normals(xb, self._line(T, self.b), self._line(x, self.f) - xb)
        # near a corner the target turns toward the side that meets this one there (a
        # corner of other than 90 degrees cannot be met at right angles by both)
        xf = self._line(x, self.f)
        dist = np.abs(self.along - self.along[0]).astype(np.float64)
        for end, weight in ((0, np.exp(-dist / _CORNER_BLEND)), (-1, np.exp(-dist[::-1] / _CORNER_BLEND))):
            adjacent = xf[end] - xb[end]
            length = np.linalg.norm(adjacent)
            if length > 0 and np.any(self.normal[end]):
                # by how much the side that meets this one misses the right angle there
                self.normal = self.normal + weight[:, None] * (adjacent / length - self.normal[end])
        length = np.linalg.norm(self.normal, axis=-1, keepdims=True)
        with np.errstate(invalid="ignore", divide="ignore"):
            self.normal = np.ascontiguousarray(np.where(length > 0, self.normal / length, 0.0))
        self.normal[0] = self.normal[-1] = 0.0
        if opts.spacing is None:  # the algebraic grid's first cells
            self.d = np.linalg.norm(self._line(x0, self.f) - self._line(x0, self.b), axis=-1)
        else:  # on a coarser grid, the first cell spans several of the finest one
            self.d = np.full(xb.shape[0], opts.spacing * self.steps[self.axis])
        self.src = np.zeros((xb.shape[0], 2))
        # the decay is the same function of the finest grid's index on every grid
        dist = np.abs(across - across[self.b]).astype(np.float64) / self.steps[self.axis]
        decay = np.where(dist >= 1, np.exp(-_DECAY * self.steps[self.axis] * (dist - 1)), 0.0)
        self.band = int(np.count_nonzero(decay > 1e-6))
        self.decay = decay

    def start_from(self, coarse: _SideControl) -> None:
        """Sources interpolated from the same side of a coarser grid (per index unit)."""
        for k in range(2):
            ratio = self.steps[k] / coarse.steps[k]
            self.src[:, k] = ratio * np.interp(self.along, coarse.along, coarse.src[:, k])

    def _line(self, a, k):
        return a[:, k] if self.axis == 1 else a[k, :]

    def _normals(self, xb, Tb, inward):
        """Unit normals to the side in the surface, pointing into the grid."""
        tangent = np.empty_like(xb)
        tangent[1:-1] = xb[2:] - xb[:-2]
        if len(xb) > 2:  # second-order one-sided at the corners
            tangent[0] = -3.0 * xb[0] + 4.0 * xb[1] - xb[2]
            tangent[-1] = 3.0 * xb[-1] - 4.0 * xb[-2] + xb[-3]
        else:
            tangent[0] = tangent[-1] = xb[-1] - xb[0]
        # in the tangent plane (spanned by R_U, R_V), across the side, on the side of the
        # start's first cells (the sign of R_U x R_V is not trusted: bicubic patches of
        # strongly clustered backgrounds can turn over at a side)
        n = np.cross(np.cross(Tb[..., 0, :], Tb[..., 1, :]), tangent)
        n *= np.where(np.einsum("ij,ij->i", n, inward) < 0, -1.0, 1.0)[:, None]
        length = np.linalg.norm(n, axis=-1, keepdims=True)
        with np.errstate(invalid="ignore", divide="ignore"):
            n = np.where(length > 1e-14 * (1.0 + np.abs(xb).max()), n / length, 0.0)
        return np.ascontiguousarray(n)

    def update(self, x, T, relaxation):
        _control_update(x, self.axis, self.b, self.f, self.normal, self.d, self.src, relaxation)

    def add_sources(self, Phi, Psi):
        dec = self.decay
        if self.axis == 1:
            cols = slice(1, 1 + self.band) if self.b == 0 else slice(len(dec) - 1 - self.band, len(dec) - 1)
            Phi[:, cols] += self.src[:, 0:1] * dec[None, cols]
            Psi[:, cols] += self.src[:, 1:2] * dec[None, cols]
        else:
            rows = slice(1, 1 + self.band) if self.b == 0 else slice(len(dec) - 1 - self.band, len(dec) - 1)
            Phi[rows, :] += dec[rows, None] * self.src[None, :, 0]
            Psi[rows, :] += dec[rows, None] * self.src[None, :, 1]


@jit
def _control_update(x, axis, b, f, normal, d, src, relax):
    """Correct the sources of one side by the local step that would put each point of
    the first line at boundary point + d * normal."""
    n = normal.shape[0]
    for k in range(1, n - 1):
        if normal[k, 0] == 0.0 and normal[k, 1] == 0.0 and normal[k, 2] == 0.0:
            continue
        if axis == 1:
            l, m = k, f
            lb, mb = k, b
        else:
            l, m = f, k
            lb, mb = b, k
        xi0 = 0.5 * (x[l + 1, m, 0] - x[l - 1, m, 0])
        xi1 = 0.5 * (x[l + 1, m, 1] - x[l - 1, m, 1])
        xi2 = 0.5 * (x[l + 1, m, 2] - x[l - 1, m, 2])
        et0 = 0.5 * (x[l, m + 1, 0] - x[l, m - 1, 0])
        et1 = 0.5 * (x[l, m + 1, 1] - x[l, m - 1, 1])
        et2 = 0.5 * (x[l, m + 1, 2] - x[l, m - 1, 2])
        alpha = et0 * et0 + et1 * et1 + et2 * et2
        gamma = xi0 * xi0 + xi1 * xi1 + xi2 * xi2
        a0, a1, a2 = alpha * xi0, alpha * xi1, alpha * xi2
        b0, b1, b2 = gamma * et0, gamma * et1, gamma * et2
        dx0 = x[lb, mb, 0] + d[k] * normal[k, 0] - x[l, m, 0]
        dx1 = x[lb, mb, 1] + d[k] * normal[k, 1] - x[l, m, 1]
        dx2 = x[lb, mb, 2] + d[k] * normal[k, 2] - x[l, m, 2]
        aa = a0 * a0 + a1 * a1 + a2 * a2
        ab = a0 * b0 + a1 * b1 + a2 * b2
        bb = b0 * b0 + b1 * b1 + b2 * b2
        det = aa * bb - ab * ab
        if not det > 1e-12 * aa * bb:
            continue
        # the first line moves as a whole under smooth sources: only the coupling
        # across the side resists (2 gamma for jmin/jmax, 2 alpha for imin/imax), not
        # the point's whole diagonal 2 (alpha + gamma); the smaller gain keeps cells long
        # along the side stable
        scale = 2.0 * gamma if axis == 1 else 2.0 * alpha
        ra = scale * (a0 * dx0 + a1 * dx1 + a2 * dx2)
        rb = scale * (b0 * dx0 + b1 * dx1 + b2 * dx2)
        dp = (bb * ra - ab * rb) / det
        dq = (aa * rb - ab * ra) / det
        src[k, 0] = min(max(src[k, 0] + relax * dp, -2.0), 2.0)
        src[k, 1] = min(max(src[k, 1] + relax * dq, -2.0), 2.0)


@jit(inline="always")
def _ring_limit(w, l, m, u, v, du, dv, orient):
    """The fraction of the step (du, dv) from (u, v) to take so that no triangle of the
    point and two consecutive of its eight neighbours (counter-clockwise from
    (l + 1, m)) that turns the grid's way turns the other way: 1, or half the way to
    the first that would.

    The triangle (p, a, b) after the step s d has orientation
    cross(a - p, b - p) - s cross(d, b - a).
    """
    ring_l = (1, 1, 0, -1, -1, -1, 0, 1, 1)
    ring_m = (0, 1, 1, 1, 0, -1, -1, -1, 0)
    limit = 1.0
    au = w[l + 1, m, 0] - u
    av = w[l + 1, m, 1] - v
    for k in range(8):
        bu = w[l + ring_l[k + 1], m + ring_m[k + 1], 0] - u
        bv = w[l + ring_l[k + 1], m + ring_m[k + 1], 1] - v
        before = orient * (au * bv - av * bu)
        if before > 0.0:
            c = orient * (du * (bv - av) - dv * (bu - au))
            if c >= before:
                limit = min(limit, 0.5 * before / c)
        au = bu
        av = bv
    return limit


@jit
def _sweep(w, x, T, M, Phi, Psi, omega, orient):
    """One SOR sweep over the interior points; returns the largest change of (U, V)."""
    nl, nm = w.shape[0], w.shape[1]
    r = np.empty(3)
    biggest = 0.0
    for l in range(1, nl - 1):
        for m in range(1, nm - 1):
            alpha = 0.0
            beta = 0.0
            gamma = 0.0
            for c in range(3):
                xi = 0.5 * (x[l + 1, m, c] - x[l - 1, m, c])
                et = 0.5 * (x[l, m + 1, c] - x[l, m - 1, c])
                alpha += et * et
                beta += xi * et
                gamma += xi * xi
            diag = 2.0 * (alpha + gamma)
            if not diag > 0.0:
                continue
            phi = Phi[l, m]
            psi = Psi[l, m]
            for c in range(3):
                xc = x[l, m, c]
                xe = x[l + 1, m, c]
                xw = x[l - 1, m, c]
                xn = x[l, m + 1, c]
                xs = x[l, m - 1, c]
                cross = 0.25 * (x[l + 1, m + 1, c] - x[l - 1, m + 1, c] - x[l + 1, m - 1, c] + x[l - 1, m - 1, c])
                r[c] = (
                    alpha * (xe - 2.0 * xc + xw + 0.5 * phi * (xe - xw))
                    - 2.0 * beta * cross
                    + gamma * (xn - 2.0 * xc + xs + 0.5 * psi * (xn - xs))
                )
            # strong sources make the stencil lopsided (like convection): over-relax less
            om = 1.0 + (omega - 1.0) * max(0.0, 1.0 - 0.5 * max(abs(phi), abs(psi)))
            du = om * (M[l, m, 0, 0] * r[0] + M[l, m, 0, 1] * r[1] + M[l, m, 0, 2] * r[2]) / diag
            dv = om * (M[l, m, 1, 0] * r[0] + M[l, m, 1, 1] * r[1] + M[l, m, 1, 2] * r[2]) / diag
            # never step further than half the way to the nearest neighbour
            u0 = w[l, m, 0]
            v0 = w[l, m, 1]
            h = abs(w[l + 1, m, 0] - u0) + abs(w[l + 1, m, 1] - v0)
            h = min(h, abs(w[l - 1, m, 0] - u0) + abs(w[l - 1, m, 1] - v0))
            h = min(h, abs(w[l, m + 1, 0] - u0) + abs(w[l, m + 1, 1] - v0))
            h = min(h, abs(w[l, m - 1, 0] - u0) + abs(w[l, m - 1, 1] - v0))
            step = abs(du) + abs(dv)
            if step > 0.5 * h and step > 0.0:
                f = 0.5 * h / step
                du *= f
                dv *= f
            # no triangle of the point and two consecutive of its eight neighbours that
            # turns the right way may turn the wrong way after the step: cells do not
            # fold and no point crosses the (fixed) boundary, while folded cells unfold
            f = _ring_limit(w, l, m, u0, v0, du, dv, orient)
            du *= f
            dv *= f
            w[l, m, 0] = u0 + du
            w[l, m, 1] = v0 + dv
            for c in range(3):
                x[l, m, c] += du * T[l, m, 0, c] + dv * T[l, m, 1, c]
            a = max(abs(du), abs(dv))
            if a > biggest or a != a:
                biggest = a
    return biggest


def _frame(w, evaluate):
    """Points, tangents T = [R_U, R_V] (nl, nm, 2, 3) and M = G^-1 T (nl, nm, 2, 3)."""
    x, ru, rv = evaluate(w)
    T = np.empty(x.shape[:2] + (2, 3))
    M = np.empty_like(T)
    _metric(ru, rv, T, M)
    return x, T, M


@jit
def _metric(ru, rv, T, M):
    """T = [R_U, R_V]; M = G^-1 T with G the first fundamental form (0 where singular)."""
    for l in range(ru.shape[0]):
        for m in range(ru.shape[1]):
            g11 = 0.0
            g12 = 0.0
            g22 = 0.0
            for c in range(3):
                a = ru[l, m, c]
                b = rv[l, m, c]
                T[l, m, 0, c] = a
                T[l, m, 1, c] = b
                g11 += a * a
                g12 += a * b
                g22 += b * b
            det = g11 * g22 - g12 * g12
            inv = 1.0 / det if det > 1e-300 else 0.0
            for c in range(3):
                a = ru[l, m, c]
                b = rv[l, m, c]
                M[l, m, 0, c] = (g22 * a - g12 * b) * inv
                M[l, m, 1, c] = (g11 * b - g12 * a) * inv


def _thomas_middlecoff(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Thomas-Middlecoff control functions (nl, nm) from the boundary points."""
    nl, nm = x.shape[:2]

    def along(line):
        out = np.zeros(line.shape[0])
        d1 = 0.5 * (line[2:] - line[:-2])
        d2 = line[2:] - 2.0 * line[1:-1] + line[:-2]
        n1 = np.einsum("ij,ij->i", d1, d1)
        with np.errstate(invalid="ignore", divide="ignore"):
            out[1:-1] = np.where(n1 > 0, -np.einsum("ij,ij->i", d1, d2) / n1, 0.0)
        return np.clip(out, -_SOURCE_LIMIT, _SOURCE_LIMIT)

    eta = np.linspace(0.0, 1.0, nm)[None, :]
    xi = np.linspace(0.0, 1.0, nl)[:, None]
    phi = (1.0 - eta) * along(x[:, 0])[:, None] + eta * along(x[:, -1])[:, None]
    psi = (1.0 - xi) * along(x[0, :])[None, :] + xi * along(x[-1, :])[None, :]
    return np.ascontiguousarray(phi), np.ascontiguousarray(psi)


def _orientation(w: np.ndarray) -> int:
    """+1 or -1: the sign of the area the grid's boundary encloses in (U, V) (0: none)."""
    loop = np.concatenate([w[:, 0], w[-1, 1:], w[-2::-1, -1], w[0, -2:0:-1]])
    u, v = loop[:, 0], loop[:, 1]
    area = 0.5 * float(np.sum(u * np.roll(v, -1) - np.roll(u, -1) * v))
    scale = float(np.ptp(loop, axis=0).prod())
    if not abs(area) > 1e-14 * scale:
        return 0
    return 1 if area > 0 else -1


def folded_cells_uv(w: np.ndarray, orient: int | None = None) -> int:
    """Folded cells of a parameter-space grid: cells with two or more corners that turn
    against the grid's orientation (inverted or crossed quadrilaterals; a cell with one
    reflex corner is not convex, but it does not fold).

    Parameters
    ----------
    w : (nl, nm, 2) float
    orient : {1, -1}, optional
        The orientation of the grid; by default that of its boundary.

    Returns
    -------
    int
    """
    w = np.asarray(w, dtype=np.float64)
    if orient is None:
        orient = _orientation(w) or 1
    a, b, c, d = w[:-1, :-1], w[1:, :-1], w[1:, 1:], w[:-1, 1:]

    def wrong(p, q, r):  # the corner at p, between q and r, turns the wrong way
        turn = (q[..., 0] - p[..., 0]) * (r[..., 1] - p[..., 1]) - (q[..., 1] - p[..., 1]) * (r[..., 0] - p[..., 0])
        return (orient * turn <= 0).astype(np.int8)

    count = wrong(a, b, d) + wrong(b, c, a) + wrong(c, d, b) + wrong(d, a, c)
    return int(np.count_nonzero(count >= 2))


def _coarser(idx: np.ndarray) -> np.ndarray:
    """Every other one of a sorted index set, both ends kept."""
    n = len(idx)
    pick = np.unique(np.round(np.linspace(0, n - 1, (n + 1) // 2)).astype(np.int64))
    return idx[pick]


def _prolong(wc: np.ndarray, coarse: tuple[np.ndarray, np.ndarray], fine: tuple[np.ndarray, np.ndarray]) -> np.ndarray:
    """A field on a coarse grid, interpolated linearly in the finest index onto a finer one."""
    il, im = coarse
    out = np.empty((len(fine[0]), len(fine[1]), 2))
    kx = ky = 1  # linear: a convex combination of the coarse corrections never overshoots
    for k in range(2):
        spline = RectBivariateSpline(il.astype(float), im.astype(float), wc[..., k], kx=kx, ky=ky, s=0)
        out[..., k] = spline(fine[0].astype(float), fine[1].astype(float))
    return out


def smooth_grid(mapper, w: np.ndarray, smoothing: Smoothing) -> tuple[np.ndarray, SmoothResult]:
    """Smooth a grid made by :func:`nurbsgrid.generate`: the hook of the pipeline.

    Parameters
    ----------
    mapper : Mapper
        The backward mapping of the grid's background.
    w : (nl, nm, 2) float
        The algebraic (TFI) grid in the mapper's parameter space.
    smoothing : Smoothing

    Returns
    -------
    w : (nl, nm, 2) float64
        The smoothed grid in the parameter space.
    result : SmoothResult
        Its residual history, iterations and status (``SurfaceGrid.smoothing``);
        a shortfall is not warned of here but by the caller, who names the grid
        (:func:`nurbsgrid.pipeline.make_grid`, or a face's note in ``mesh_cad``).
    """
    result = smooth_quietly(w, mapper_derivatives(mapper), smoothing)
    return result.w, result


def mapper_derivatives(mapper) -> SurfaceMap:
    """The surface map of a :class:`~nurbsgrid.pipeline.Mapper`, for :func:`smooth`.

    Points are those the mapper makes (its patches, or the exact surface with
    ``exact=True``). dR/dU and dR/dV are the derivatives of the patch (bicubic or
    bilinear in the background's index) through the bilinear parameter-space map of
    the located patch; with ``exact=True`` the surface's own derivatives, when it has
    ``derivatives(uv, order)``, through the patches of the native (u, v); otherwise
    bicubic patches of the background points.

    Parameters
    ----------
    mapper : Mapper
        Anything with ``U``, ``V``, ``locate(w)``, ``evaluate(loc)``, ``bg``,
        ``data``, ``interpolation`` and ``exact`` as :class:`Mapper` has them.

    Returns
    -------
    callable
        ``surface_map(w) -> (x, R_U, R_V)`` for ``w`` of shape (..., 2).
    """
    U = np.ascontiguousarray(mapper.U, dtype=np.float64)
    V = np.ascontiguousarray(mapper.V, dtype=np.float64)
    bg = mapper.bg
    kind = mapper.interpolation
    surface = bg.surface if mapper.exact else None
    exact_derivs = surface is not None and callable(getattr(surface, "derivatives", None))
    if mapper.exact and not exact_derivs:
        tangent_data = hermite_data(bg.points, bg.points, periodic=bg.periodic) if kind == "bicubic" else bg.points
    else:
        tangent_data = None

    def surface_map(w: np.ndarray):
        loc = mapper.locate(w)
        i, j, s, t = loc.i, loc.j, loc.s, loc.t
        if exact_derivs:
            uv, uv_s, uv_t = evaluate_derivatives(mapper.data, i, j, s, t, kind)
            d = np.asarray(surface.derivatives(uv, 1), dtype=np.float64)
            x, su, sv = d[..., 0, 0, :], d[..., 1, 0, :], d[..., 0, 1, :]
            r_s = su * uv_s[..., 0:1] + sv * uv_s[..., 1:2]
            r_t = su * uv_t[..., 0:1] + sv * uv_t[..., 1:2]
        elif tangent_data is not None:
            x = mapper.evaluate(loc)[0]
            _, r_s, r_t = evaluate_derivatives(tangent_data, i, j, s, t, kind)
        else:
            x, r_s, r_t = evaluate_derivatives(mapper.data, i, j, s, t, kind)
        # the parameter-space patch is bilinear in (s, t): [R_s R_t] = [R_U R_V] J
        shape = np.shape(s)
        ru = np.empty(shape + (3,))
        rv = np.empty(shape + (3,))
        _chain(U, V, *(np.ascontiguousarray(a).reshape(-1) for a in (i, j, s, t)),
               np.ascontiguousarray(r_s).reshape(-1, 3), np.ascontiguousarray(r_t).reshape(-1, 3),
               ru.reshape(-1, 3), rv.reshape(-1, 3))  # fmt: skip
        return x, ru, rv

    return surface_map


@jit
def _chain(U, V, pi, pj, ps, pt, r_s, r_t, ru, rv):
    """dR/dU, dR/dV from dR/ds, dR/dt through the bilinear map (s, t) -> (U, V) of each patch."""
    for n in range(ps.size):
        i, j, s, t = pi[n], pj[n], ps[n], pt[n]
        us = (1 - t) * (U[i + 1, j] - U[i, j]) + t * (U[i + 1, j + 1] - U[i, j + 1])
        ut = (1 - s) * (U[i, j + 1] - U[i, j]) + s * (U[i + 1, j + 1] - U[i + 1, j])
        vs = (1 - t) * (V[i + 1, j] - V[i, j]) + t * (V[i + 1, j + 1] - V[i, j + 1])
        vt = (1 - s) * (V[i, j + 1] - V[i, j]) + s * (V[i + 1, j + 1] - V[i + 1, j])
        det = us * vt - ut * vs
        inv = 1.0 / det if det != 0.0 else 0.0
        for c in range(3):
            ru[n, c] = (r_s[n, c] * vt - r_t[n, c] * vs) * inv
            rv[n, c] = (r_t[n, c] * us - r_s[n, c] * ut) * inv
