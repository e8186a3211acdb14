"""Transfinite interpolation with Soni's blending functions (eqs. 7-9 of the paper).

The four sides of a grid of (nl, nm) points are named by the index they hold fixed:
``imin`` (l = 0, running along m), ``imax`` (l = nl-1), ``jmin`` (m = 0, running
along l) and ``jmax`` (m = nm-1). Each side runs from low to high index.
"""

from __future__ import annotations

import numpy as np

from ._jit import jit

__all__ = ["soni_blending", "tfi"]


def soni_blending(
    g_jmin: np.ndarray, g_jmax: np.ndarray, h_imin: np.ndarray, h_imax: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Soni's blending coordinates (xi, eta) (eqs. 8-9).

    Parameters
    ----------
    g_jmin, g_jmax : (nl,) float
        Normalized arc length along the sides m = 0 and m = nm-1 (the paper's
        g_{l,m1} and g_{l,m2}), each 0 to 1.
    h_imin, h_imax : (nm,) float
        Normalized arc length along the sides l = 0 and l = nl-1 (h_{l1,m}, h_{l2,m}).

    Returns
    -------
    xi, eta : (nl, nm) float64
        The blending functions are a = 1 - eta, b = eta, c = 1 - xi, d = xi.
    """
    g1 = np.asarray(g_jmin, dtype=np.float64)[:, None]
    g2 = np.asarray(g_jmax, dtype=np.float64)[:, None]
    h1 = np.asarray(h_imin, dtype=np.float64)[None, :]
    h2 = np.asarray(h_imax, dtype=np.float64)[None, :]
    p = 1.0 - (g2 - g1) * (h2 - h1)
    xi = (g1 + h1 * (g2 - g1)) / p
    eta = (h1 + g1 * (h2 - h1)) / p
    return xi, eta


def tfi(
    imin: np.ndarray,
    imax: np.ndarray,
    jmin: np.ndarray,
    jmax: np.ndarray,
    g_jmin: np.ndarray,
    g_jmax: np.ndarray,
    h_imin: np.ndarray,
    h_imax: np.ndarray,
) -> np.ndarray:
    """Transfinite interpolation of a grid from its four sides (eq. 7).

    Parameters
    ----------
    imin, imax : (nm, k) float
        The sides l = 0 and l = nl-1.
    jmin, jmax : (nl, k) float
        The sides m = 0 and m = nm-1. The corners must agree between sides.
    g_jmin, g_jmax, h_imin, h_imax
        As for :func:`soni_blending`.

    Returns
    -------
    (nl, nm, k) float64
        The grid; its boundary rows are the sides themselves.
    """
    sides = [np.ascontiguousarray(x, dtype=np.float64) for x in (imin, imax, jmin, jmax)]
    arcs = [np.ascontiguousarray(x, dtype=np.float64) for x in (g_jmin, g_jmax, h_imin, h_imax)]
    w = np.empty((sides[2].shape[0], sides[0].shape[0], sides[0].shape[1]))
    _tfi(*sides, *arcs, w)
    # the sides exactly, whatever the rounding of the blend
    w[0], w[-1], w[:, 0], w[:, -1] = imin, imax, jmin, jmax
    return w


@jit(work=lambda imin, imax, jmin, jmax, g1, g2, h1, h2, w: 12 * w.size)
def _tfi(imin, imax, jmin, jmax, g1, g2, h1, h2, w):
    # eq. 7 with the blending of eqs. 8-9, point by point (no temporaries)
    nl, nm, k = w.shape
    for l in range(nl):
        for m in range(nm):
            p = 1.0 - (g2[l] - g1[l]) * (h2[m] - h1[m])
            xi = (g1[l] + h1[m] * (g2[l] - g1[l])) / p
            eta = (h1[m] + g1[l] * (h2[m] - h1[m])) / p
            a, b, c, d = 1.0 - eta, eta, 1.0 - xi, xi
            for q in range(k):
                w[l, m, q] = (
                    a * jmin[l, q] + b * jmax[l, q] + c * imin[m, q] + d * imax[m, q]
                    - a * c * jmin[0, q] - b * c * jmax[0, q]
                    - a * d * jmin[nl - 1, q] - b * d * jmax[nl - 1, q]
                )
