"""Vertex classes of submapping (Whiteley, Benzley & Blacker 1996; CUBIT's submap).

A vertex of interior angle near 90 degrees is an *end* (the block turns there), near
180 a *side* (the boundary runs straight on in the block lattice), near 270 a *corner*
(a reflex vertex: a cut leaves it) and near 360 a *reversal*. Class c = 1..4 stands for
the lattice angle c * 90 degrees; a loop closes in the lattice when
``sum(2 - c) = 4`` (outer loop) or ``-4`` (a hole).
"""

from __future__ import annotations

from typing import Literal

import numpy as np

from ..errors import InputError, OptionError

__all__ = ["CLASS_NAMES", "classify_vertices"]

CLASS_NAMES = ("end", "side", "corner", "reversal")
_QUARTER = 0.5 * np.pi


def nearest_classes(angles: np.ndarray) -> np.ndarray:
    """(m,) int: the class nearest to each angle (ties at 135, 225, 315 go up)."""
    a = np.asarray(angles, dtype=np.float64)
    return np.clip(np.floor(a / _QUARTER + 0.5), 1, 4).astype(int)


def closed_classes(angles: np.ndarray, total: int) -> np.ndarray | None:
    """(m,) int: classes of least total deviation ``sum |angle - c pi/2|`` such that
    ``sum(2 - c) == total``; None when no classes can close the loop.

    The deviation is convex in each c and the constraint is one sum, so raising (or
    lowering) one class at a time where it costs least is optimal.
    """
    a = np.asarray(angles, dtype=np.float64)
    c = nearest_classes(a)
    cost = lambda k, cc: abs(a[k] - cc * _QUARTER)  # noqa: E731
    s = int(np.sum(2 - c))
    while s != total:
        step = 1 if s > total else -1
        best, best_k = np.inf, -1
        for k in range(a.size):
            cc = c[k] + step
            if 1 <= cc <= 4:
                d = cost(k, cc) - cost(k, c[k])
                if d < best:
                    best, best_k = d, k
        if best_k < 0:
            return None
        c[best_k] += step
        s -= step
    return c


def deviation(angles: np.ndarray, classes: np.ndarray) -> np.ndarray:
    """(m,) float: |angle - lattice angle| of each vertex, radians."""
    return np.abs(np.asarray(angles, dtype=np.float64) - np.asarray(classes) * _QUARTER)


def classify_vertices(
    angles: np.ndarray, *, loop: Literal["outer", "hole"] | None = None
) -> tuple[str, ...]:
    """Submapping class of each vertex of a loop.

    Parameters
    ----------
    angles : (m,) float
        Interior angles at the vertices, radians, on the face's side.
    loop : {"outer", "hole"} or None
        None: the nearest class of each angle alone (boundaries at 135, 225 and 315
        degrees, ties going up). ``"outer"`` / ``"hole"``: the classes closest to the
        angles (least total deviation) that close the loop in the block lattice,
        ``sum(2 - c) = 4`` for the outer loop and ``-4`` for a hole, c = 1 (end) to
        4 (reversal). An angle between two classes (120 to 150 degrees, say) thus goes
        where the loop needs it: in a pentagon of 108-degree corners, one of them
        becomes a side.

    Returns
    -------
    tuple of str
        ``"end"``, ``"side"``, ``"corner"`` or ``"reversal"`` per vertex.

    Raises
    ------
    InputError
        When no classes close the loop (fewer than four vertices of an outer loop
        could be ends: a triangle, a cap), or an angle is not in (0, 2 pi).
    """
    a = np.asarray(angles, dtype=np.float64).reshape(-1)
    if not np.isfinite(a).all() or np.any(a <= 0) or np.any(a > 2 * np.pi + 1e-9):
        raise InputError(f"interior angles must be in (0, 2 pi], got {a}")
    if loop is None:
        c = nearest_classes(a)
    elif loop in ("outer", "hole"):
        c = closed_classes(a, 4 if loop == "outer" else -4)
        if c is None:
            raise InputError(
                f"the {loop} loop's {a.size} vertices (angles {np.round(np.degrees(a), 1)} degrees) "
                f"cannot close a block lattice: an {loop} loop needs ends minus corners = "
                f"{4 if loop == 'outer' else -4}"
            )
    else:
        raise OptionError(f"loop must be 'outer', 'hole' or None, got {loop!r}")
    return tuple(CLASS_NAMES[k - 1] for k in c)
