"""Integer interval counts by mixed-integer linear programming (``scipy.optimize.milp``).

Counts x >= 1 minimize a weighted sum of deviations ``|a . x - t|``, each priced
piecewise linearly and convexly (cheap up to 10% of the target, dearer to 30%, dearest
beyond: a deviation is spread over many counts rather than put on one), subject to
linear equalities (opposite sides of a block equal, loops closing in the lattice) and
fixed values (edges shared with faces already counted).
"""

from __future__ import annotations

import hashlib
import threading
from collections import OrderedDict
from collections.abc import Sequence

import numpy as np

from ..errors import FaceError

__all__ = ["solve_counts"]

# Solutions of problems solved before, by a digest of what HiGHS is given (a shell
# plans its decomposed faces again each round with the same counts: over the corpus
# in conformal mode, 48 distinct problems of 217): the same problem, the same answer,
# without HiGHS's 10 ms or so a call. Bounded; a lock for threads sharing a process.
_SOLVED: OrderedDict[bytes, tuple[np.ndarray | None, str]] = OrderedDict()
_SOLVED_MAX = 1024
_SOLVED_LOCK = threading.Lock()

_BREAKS = (0.1, 0.2, np.inf)  # widths of the pieces of a deviation, as fractions of its target
_PRICES = (1.0, 2.0, 4.0)


def solve_counts(
    n: int,
    terms: Sequence[tuple[dict[int, float], float, float]],
    equalities: Sequence[dict[int, float]],
    fixed: Sequence[tuple[dict[int, float], int]] = (),
    *,
    name: str = "",
) -> np.ndarray:
    """Integer counts x (n,) >= 1.

    Parameters
    ----------
    n : int
        Number of count variables.
    terms : sequence of (coefficients, target, weight)
        Minimize ``sum weight * |sum_k coefficients[k] x_k - target|``.
    equalities : sequence of coefficients
        ``sum_k coefficients[k] x_k == 0``.
    fixed : sequence of (coefficients, value)
        ``sum_k coefficients[k] x_k == value``.
    name : str
        Names the face in errors.

    Returns
    -------
    (n,) int
    """
    from scipy.optimize import Bounds, LinearConstraint, milp

    pieces = len(_BREAKS)
    m = len(terms) * pieces
    nv = n + m  # counts, then the pieces of each term's deviation
    c = np.zeros(nv)
    upper = np.full(nv, np.inf)
    rows, lb, ub = [], [], []
    for t, (coef, target, weight) in enumerate(terms):
        d = n + pieces * t + np.arange(pieces)
        c[d] = weight * np.array(_PRICES)
        upper[d] = [b * max(abs(target), 1.0) for b in _BREAKS]
        for sign in (1.0, -1.0):  # d1 + d2 + d3 >= +-(a.x - target)
            r = np.zeros(nv)
            for k, v in coef.items():
                r[k] = sign * v
            r[d] = -1.0
            rows.append(r)
            lb.append(-np.inf)
            ub.append(sign * target)
    for coef in equalities:
        r = np.zeros(nv)
        for k, v in coef.items():
            r[k] += v
        if np.any(r):
            rows.append(r)
            lb.append(0.0)
            ub.append(0.0)
    for coef, value in fixed:
        r = np.zeros(nv)
        for k, v in coef.items():
            r[k] += v
        rows.append(r)
        lb.append(float(value))
        ub.append(float(value))
    integrality = np.concatenate([np.ones(n), np.zeros(m)])
    lower = np.concatenate([np.ones(n), np.zeros(m)])
    a = np.array(rows, dtype=np.float64).reshape(len(rows), nv)
    bl, bu = np.array(lb, dtype=np.float64), np.array(ub, dtype=np.float64)
    key = hashlib.blake2b(np.array([n, nv, len(rows)]).tobytes(), digest_size=20)
    for part in (c, integrality, lower, upper, a, bl, bu):
        key.update(np.ascontiguousarray(part, dtype=np.float64).tobytes())
    digest = key.digest()
    with _SOLVED_LOCK:
        known = _SOLVED.get(digest)
        if known is not None:
            _SOLVED.move_to_end(digest)
    if known is None:
        constraints = [LinearConstraint(a, bl, bu)] if rows else []
        res = milp(c, integrality=integrality, bounds=Bounds(lower, upper), constraints=constraints)
        ok = res.status == 0 and res.x is not None
        known = (np.rint(res.x[:n]).astype(int) if ok else None, str(res.message))
        with _SOLVED_LOCK:
            _SOLVED[digest] = known
            while len(_SOLVED) > _SOLVED_MAX:
                _SOLVED.popitem(last=False)
    x, message = known
    if x is None:
        raise FaceError(f"face {name!r}: no integer counts satisfy its blocks' side constraints ({message})")
    return x.copy()
