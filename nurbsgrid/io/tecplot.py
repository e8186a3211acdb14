"""Tecplot ASCII files (``.dat``, ``.tec``): one ordered zone per block.

::

    TITLE = "nurbsgrid"
    VARIABLES = "X" "Y" "Z"
    ZONE T="wing", I=7, J=5, K=1, DATAPACKING=POINT
    x y z            one line per point, I varying fastest
    ...

``DATAPACKING=BLOCK`` writes all X, then all Y, then all Z instead.
"""

from __future__ import annotations

import os
from typing import Literal

import numpy as np

from .._validate import option
from ._base import Block, format_values, register

__all__ = ["write"]


def _quoted(text: str) -> str:
    # Tecplot strings are double-quoted. Tecplot escapes a quote inside with a
    # backslash, but other readers (VTK's) end the string there: use ' instead.
    flat = " ".join(str(text).split())
    return '"' + flat.replace('"', "'") + '"'


def write(
    path: str | os.PathLike,
    blocks: list[Block],
    *,
    datapacking: Literal["point", "block"] = "point",
    precision: Literal["double", "single"] = "double",
    title: str = "nurbsgrid",
) -> None:
    """Write blocks as ordered zones of a Tecplot ASCII data file.

    Parameters
    ----------
    path : path-like
        The file to write.
    blocks : list of Block
        Each block's points are (ni, nj, 3) float64; the zone titles are the block
        names.
    datapacking : {"point", "block"}
        One line of X Y Z per point, or all X, all Y, all Z.
    precision : {"double", "single"}
        17 or 9 significant digits (enough to read back the same double or float).
    title : str
        The dataset title.
    """
    option("datapacking", datapacking, ("point", "block"))
    option("precision", precision, ("double", "single"))
    fmt = "%.16e" if precision == "double" else "%.8e"
    with open(path, "w", encoding="utf-8") as f:
        f.write(f"TITLE = {_quoted(title)}\n")
        f.write('VARIABLES = "X" "Y" "Z"\n')
        for block in blocks:
            ni, nj = block.points.shape[:2]
            f.write(
                # No ZONETYPE: ORDERED is the default, and VTK's reader misreads
                # DATAPACKING=BLOCK when ZONETYPE=ORDERED is given.
                f"ZONE T={_quoted(block.name)}, I={ni}, J={nj}, K=1, "
                f"DATAPACKING={datapacking.upper()}\n"
            )
            ordered = block.points.transpose(1, 0, 2)  # (nj, ni, 3): I fastest
            if datapacking == "point":
                f.writelines(format_values(ordered, fmt, 3))
            else:
                for axis in range(3):
                    f.writelines(format_values(np.ascontiguousarray(ordered[..., axis]), fmt, 5))


register("tecplot", (".dat", ".tec"), write)
