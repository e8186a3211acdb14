"""Checks at the public boundary: each names the bad value and what was expected."""

from __future__ import annotations

from typing import Any

import numpy as np

from .errors import InputError
from .options import check_choice as option  # noqa: F401  (one check of a choice)


def grid_array(name: str, array: Any, last: int, *, min_size: int = 2) -> np.ndarray:
    """Return ``array`` as a C-contiguous float64 array of shape (ni, nj, last).

    Raises InputError for a wrong rank or last axis, fewer than ``min_size`` points
    along either grid axis, or any NaN / inf.
    """
    try:
        a = np.asarray(array, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise InputError(f"{name} is not an array of numbers: {exc}") from None
    if a.ndim != 3 or a.shape[2] != last:
        raise InputError(f"{name} must have shape (ni, nj, {last}); got {a.shape}")
    if a.shape[0] < min_size or a.shape[1] < min_size:
        raise InputError(
            f"{name} must have at least {min_size} points along each axis; got {a.shape[:2]}"
        )
    finite = np.isfinite(a)
    if not finite.all():
        i, j = np.argwhere(~finite.all(axis=2))[0]
        raise InputError(f"{name} has a NaN or inf value at (i, j) = ({i}, {j})")
    return np.ascontiguousarray(a)


def grid_shape(name: str, shape: Any) -> tuple[int, int]:
    """Return ``shape`` as (nl, nm), each an int of at least 2."""
    try:
        nl, nm = (int(n) for n in shape)
        ok = all(float(n) == int(n) for n in shape)
    except (TypeError, ValueError):
        raise InputError(f"{name} must be two integers (nl, nm); got {shape!r}") from None
    if not ok or nl < 2 or nm < 2:
        raise InputError(f"{name} must be two integers of at least 2; got {shape!r}")
    return nl, nm
