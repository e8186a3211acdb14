"""One-dimensional point distributions for the sides of a CFD grid.

A distribution is called as ``dist(n, length)`` and returns ``(n,) float64``: the
normalized positions ``0 = t[0] < t[1] < ... < t[n-1] = 1`` of n points along a side
of physical length ``length``. Spacings given to a distribution are physical lengths
in model units.

- :class:`Uniform`: equal intervals.
- :class:`Geometric`: intervals growing by a constant ratio.
- :class:`Tanh`: Vinokur's one- and two-sided stretching (tanh, or tan when the ends
  are coarser than the middle) with the first and/or last interval prescribed.

Vinokur's formulas (J. Comput. Phys. 50, 1983) match the end *slopes* ds/dxi of the
stretching function, not the end intervals, which differ from them by the curvature
of the function over one interval. :class:`Tanh` corrects the slopes by a fixed-point
iteration until the first and last intervals are what was asked (to 1e-6).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

from .errors import InputError

__all__ = ["Distribution", "Uniform", "Geometric", "Tanh", "Explicit"]


class Distribution:
    """Base class: ``dist(n, length=1.0) -> (n,) float64`` positions in [0, 1]."""

    def __call__(self, n: int, length: float = 1.0) -> np.ndarray:
        n = _count(n)
        if not (np.isfinite(length) and length > 0):
            raise InputError(f"a side of length {length!r} cannot be distributed")
        t = self._positions(n, float(length))
        t[0], t[-1] = 0.0, 1.0
        if not np.all(np.diff(t) > 0):
            raise InputError(f"{self!r} gives points out of order for n={n}")
        return t

    def _positions(self, n: int, length: float) -> np.ndarray:  # pragma: no cover
        raise NotImplementedError


def _count(n: int) -> int:
    if int(n) != n or n < 2:
        raise InputError(f"a side needs at least 2 points; got {n!r}")
    return int(n)


@dataclass(frozen=True)
class Uniform(Distribution):
    """Equal intervals."""

    def _positions(self, n: int, length: float) -> np.ndarray:
        return np.linspace(0.0, 1.0, n)


@dataclass(frozen=True)
class Geometric(Distribution):
    """Intervals in geometric progression: each is ``ratio`` times the one before.

    Parameters
    ----------
    ratio : float
        Growth ratio (> 0); 1 is uniform, > 1 clusters points at the start.
    reverse : bool
        Grow from the end instead, clustering points there.
    """

    ratio: float
    reverse: bool = False

    def __post_init__(self) -> None:
        if not (np.isfinite(self.ratio) and self.ratio > 0):
            raise InputError(f"Geometric ratio must be positive; got {self.ratio!r}")

    def _positions(self, n: int, length: float) -> np.ndarray:
        d = self.ratio ** np.arange(n - 1, dtype=np.float64)
        if self.reverse:
            d = d[::-1]
        t = np.concatenate([[0.0], np.cumsum(d)])
        return t / t[-1]


@dataclass(frozen=True)
class Explicit(Distribution):
    """Given positions, used as they are (their count must match the side's)."""

    t: tuple[float, ...]

    def _positions(self, n: int, length: float) -> np.ndarray:
        t = np.asarray(self.t, dtype=np.float64)
        if t.shape != (n,):
            raise InputError(f"Explicit distribution has {t.size} points, the side {n}")
        if not (np.isclose(t[0], 0.0) and np.isclose(t[-1], 1.0)):
            raise InputError("Explicit distribution must run from 0 to 1")
        return t.copy()


@dataclass(frozen=True)
class Tanh(Distribution):
    """Vinokur's stretching with the first and/or last interval prescribed.

    Parameters
    ----------
    start : float, optional
        Length of the first interval, in model units.
    end : float, optional
        Length of the last interval, in model units.

    Notes
    -----
    With both ends given this is the two-sided function
    ``s = u / (A + (1 - A) u)``, ``u = (1 + tanh(d (x - 1/2)) / tanh(d/2)) / 2``
    (``tan`` in place of ``tanh`` where the ends are coarser than the middle); with
    one end, the one-sided ``s = 1 + tanh(d (x - 1) / 2) / tanh(d / 2)``. The slopes
    fed to these are corrected until the intervals match to 1e-6 (relative).
    """

    start: float | None = None
    end: float | None = None

    def __post_init__(self) -> None:
        if self.start is None and self.end is None:
            raise InputError("Tanh needs a start or an end spacing (or both)")
        for name in ("start", "end"):
            v = getattr(self, name)
            if v is not None and not (np.isfinite(v) and v > 0):
                raise InputError(f"Tanh {name} spacing must be positive; got {v!r}")

    def _positions(self, n: int, length: float) -> np.ndarray:
        xi = np.linspace(0.0, 1.0, n)
        m = n - 1
        want = [None if s is None else s / length for s in (self.start, self.end)]
        given = [w for w in want if w is not None]
        if sum(given) >= 1.0 or (m == 1 and given):
            raise InputError(
                f"end spacings {self.start}, {self.end} do not fit {m} intervals "
                f"on a side of length {length:.6g}"
            )
        if m == 1:
            return xi
        slope = [None if w is None else w * m for w in want]
        for _ in range(200):
            s = _vinokur(xi, *slope)
            got = [s[1] - s[0], s[-1] - s[-2]]
            err = max(abs(g / w - 1.0) for g, w in zip(got, want) if w is not None)
            if err < 1e-6:
                return s
            slope = [None if w is None else sl * w / g for sl, w, g in zip(slope, want, got)]
        raise InputError(
            f"Tanh(start={self.start}, end={self.end}) cannot be met with {n} points "
            f"on a side of length {length:.6g} (intervals off by {err:.1%})"
        )


def _solve(b: float) -> tuple[float, bool]:
    """delta with sinh(delta)/delta = b (b > 1) or sin(delta)/delta = b (b < 1)."""
    if abs(b - 1.0) < 1e-12:
        return 0.0, True
    if b > 1.0:
        hi = 1.0
        while math.sinh(hi) / hi < b:
            hi *= 2.0
        return brentq(lambda d: math.sinh(d) / d - b, 1e-12, hi, xtol=1e-15), True
    b = max(b, 1e-12)
    return brentq(lambda d: math.sin(d) / d - b, 1e-12, math.pi * (1 - 1e-15), xtol=1e-15), False


def _vinokur(xi: np.ndarray, s0: float | None, s1: float | None) -> np.ndarray:
    """Vinokur's function for end slopes s0 = ds/dxi(0), s1 = ds/dxi(1)."""
    if s0 is not None and s1 is not None:
        a = math.sqrt(s1 / s0)
        delta, hyperbolic = _solve(1.0 / math.sqrt(s0 * s1))
        if delta == 0.0:
            u = xi
        elif hyperbolic:
            u = 0.5 * (1.0 + np.tanh(delta * (xi - 0.5)) / math.tanh(delta / 2))
        else:
            u = 0.5 * (1.0 + np.tan(delta * (xi - 0.5)) / math.tan(delta / 2))
        return u / (a + (1.0 - a) * u)
    if s0 is None:
        return 1.0 - _vinokur(1.0 - xi[::-1], s1, None)[::-1]
    delta, hyperbolic = _solve(1.0 / s0)
    if delta == 0.0:
        return xi.copy()
    if hyperbolic:
        return 1.0 + np.tanh(delta * (xi - 1.0) / 2) / math.tanh(delta / 2)
    return 1.0 + np.tan(delta * (xi - 1.0) / 2) / math.tan(delta / 2)
