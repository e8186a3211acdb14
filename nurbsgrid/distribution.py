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
import numbers
from dataclasses import dataclass
from typing import Any

import numpy as np

from .errors import InputError

__all__ = ["Distribution", "Uniform", "Geometric", "Tanh", "Explicit"]


class Distribution:
    """Base class: ``dist(n, length=1.0) -> (n,) float64`` positions in [0, 1]."""

    def __call__(self, n: int, length: float = 1.0) -> np.ndarray:
        n = _count(n)
        length = _real("side length", length)
        if not (math.isfinite(length) and length > 0):
            raise InputError(f"a side of length {length!r} cannot be distributed")
        t = self._positions(n, float(length))
        t[0], t[-1] = 0.0, 1.0
        if not np.all(np.diff(t) > 0):
            raise InputError(f"{self!r} gives points out of order for n={n}")
        return t

    def _positions(self, n: int, length: float) -> np.ndarray:  # pragma: no cover
        raise NotImplementedError


# Intervals below this fraction of a side are lost to rounding in float64 positions
# near 1 (Vinokur's functions cancel to zero there): refused rather than misplaced.
MIN_FRACTION = 1e-11


def _count(n: Any) -> int:
    if not isinstance(n, numbers.Integral) or isinstance(n, (bool, np.bool_)):
        ok = isinstance(n, numbers.Real) and not isinstance(n, (bool, np.bool_))
        if not (ok and math.isfinite(n) and float(n).is_integer()):
            raise InputError(f"a side needs an integer count of at least 2 points; got {n!r}")
    if n < 2:
        raise InputError(f"a side needs at least 2 points; got {n!r}")
    return int(n)


def _isclose(a: float, b: float) -> bool:
    """``np.isclose(a, b)`` of two finite floats (its test, without its array machinery)."""
    return abs(a - b) <= 1e-08 + 1e-05 * abs(b)


def _real(what: str, value: Any) -> float:
    """``value`` as a float, or InputError naming it (strings, complex, None, bools)."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        raise InputError(f"{what} must be a real number; got {value!r} ({type(value).__name__})")
    return float(value)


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
        ratio = _real("Geometric ratio", self.ratio)
        if not (math.isfinite(ratio) and ratio > 0):
            raise InputError(f"Geometric ratio must be positive and finite; got {self.ratio!r}")
        if not isinstance(self.reverse, (bool, np.bool_)):
            raise InputError(f"Geometric reverse must be True or False; got {self.reverse!r}")

    def _positions(self, n: int, length: float) -> np.ndarray:
        growth = (n - 2) * math.log(self.ratio)  # log of the last interval over the first
        if abs(growth) < 600.0:
            d = self.ratio ** np.arange(n - 1, dtype=np.float64)
        else:  # ratio ** k overflows: scale the intervals by the largest
            k = np.arange(n - 1, dtype=np.float64) * math.log(self.ratio)
            d = np.exp(k - k.max())
        if self.reverse:
            d = d[::-1]
        t = np.concatenate([[0.0], np.cumsum(d)])
        t /= t[-1]
        if not np.all(np.diff(t) > 0):
            raise InputError(
                f"Geometric(ratio={self.ratio!r}) cannot place {n} points in float64: "
                f"its intervals span a factor of 1e{abs(growth) / math.log(10):.0f}"
            )
        return t


@dataclass(frozen=True)
class Explicit(Distribution):
    """Given positions, used as they are (their count must match the side's)."""

    t: tuple[float, ...]

    def __post_init__(self) -> None:
        values = self.t.tolist() if isinstance(self.t, np.ndarray) else self.t
        if isinstance(values, (str, bytes)) or not hasattr(values, "__iter__"):
            raise InputError(f"Explicit positions must be a sequence of numbers; got {self.t!r}")
        t = tuple(_real("an Explicit position", v) for v in values)
        if not all(math.isfinite(v) for v in t):
            raise InputError(f"Explicit positions must be finite; got {self.t!r}")
        object.__setattr__(self, "t", t)

    def _positions(self, n: int, length: float) -> np.ndarray:
        t = np.asarray(self.t, dtype=np.float64)
        if t.shape != (n,):
            raise InputError(f"Explicit distribution has {t.size} points, the side {n}")
        if not (_isclose(float(t[0]), 0.0) and _isclose(float(t[-1]), 1.0)):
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
            if v is not None and not (math.isfinite(_real(f"Tanh {name} spacing", v)) and v > 0):
                raise InputError(f"Tanh {name} spacing must be positive and finite; got {v!r}")

    def _positions(self, n: int, length: float) -> np.ndarray:
        xi = np.linspace(0.0, 1.0, n)
        m = n - 1
        want = [None if s is None else s / length for s in (self.start, self.end)]
        given = [w for w in want if w is not None]
        for name, spacing, w in zip(("start", "end"), (self.start, self.end), want):
            if w is not None and w < MIN_FRACTION:
                raise InputError(
                    f"Tanh {name} spacing {spacing!r} is {w:.3g} of the side's length "
                    f"{length:.6g}: float64 cannot place intervals below {MIN_FRACTION:g} of a side"
                )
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
        from scipy.optimize import brentq  # here: scipy.optimize costs 0.3 s to import

        return brentq(lambda d: math.sinh(d) / d - b, 1e-12, hi, xtol=1e-15), True
    b = max(b, 1e-12)
    from scipy.optimize import brentq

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
