"""Transfinite interpolation with Soni's blending functions (eqs. 7-9 of the paper).

The four sides of a grid of (nl, nm) points are named by the index they hold fixed:
``imin`` (l = 0, running along m), ``imax`` (l = nl-1), ``jmin`` (m = 0, running
along l) and ``jmax`` (m = nm-1). Each side runs from low to high index.
"""

from __future__ import annotations

import numpy as np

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
    xi, eta = soni_blending(g_jmin, g_jmax, h_imin, h_imax)
    a, b, c, d = (1.0 - eta)[..., None], eta[..., None], (1.0 - xi)[..., None], xi[..., None]
    w = (
        a * jmin[:, None, :]
        + b * jmax[:, None, :]
        + c * imin[None, :, :]
        + d * imax[None, :, :]
        - a * c * jmin[0]
        - b * c * jmax[0]
        - a * d * jmin[-1]
        - b * d * jmax[-1]
    )
    # the sides exactly, whatever the rounding of the blend
    w[0], w[-1], w[:, 0], w[:, -1] = imin, imax, jmin, jmax
    return w
