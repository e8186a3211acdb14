"""PLOT3D grid files (``.x .xyz .p3d .g``): multi-block, 3-D whole with nk = 1.

The layout OVERFLOW, Chimera Grid Tools, Pointwise and pyHyp read for surfaces::

    nblocks
    ni(1) nj(1) nk(1)  ...  ni(n) nj(n) nk(n)
    X(1) Y(1) Z(1) [IBLANK(1)]          one Fortran record per block
    ...

Each coordinate array is stored with i varying fastest, then j, then k (Fortran
order); iblank values are 4-byte integers. Three encodings:

``"fortran"``
    Fortran unformatted sequential: every record framed by 4-byte length markers
    (the header, the dimensions, then one record per block).
``"binary"``
    The same numbers as a plain C stream, without markers.
``"ascii"``
    Text; each array starts on a new line.

:func:`read` detects the encoding, precision, byte order, iblank, single- or
multi-grid and 2-D (x, y only) or 3-D files. It checks every length the file states
against the file's size before it reads any coordinates, so a corrupt header cannot
make it allocate memory for points that are not there.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any, BinaryIO, Literal

import numpy as np

from .._validate import option
from ..errors import FormatError, InputError
from ._base import Block, format_values, register

__all__ = ["write", "read", "probe", "Plot3DLayout"]

_EXTENSIONS = (".x", ".xyz", ".p3d", ".g")
_MAX_RECORD = 2**31 - 1  # a 4-byte signed record marker

Encoding = Literal["fortran", "binary", "ascii"]
Precision = Literal["double", "single"]
ByteOrder = Literal["little", "big"]


# --------------------------------------------------------------------------- writing


def _iblank_arrays(iblank: Any, blocks: list[Block]) -> list[np.ndarray] | None:
    """Validate ``iblank`` into one (ni, nj) int32 array per block, or None."""
    if iblank is None or iblank is False:
        return None
    if iblank is True:
        return [np.ones(b.points.shape[:2], dtype=np.int32) for b in blocks]
    if isinstance(iblank, np.ndarray) and len(blocks) == 1 and iblank.ndim in (2, 3):
        iblank = [iblank]
    if not isinstance(iblank, (list, tuple)):
        raise InputError(
            "iblank must be True, False, None or a list of (ni, nj) integer arrays, "
            f"one per block; got {type(iblank).__name__}"
        )
    if len(iblank) != len(blocks):
        raise InputError(f"iblank has {len(iblank)} arrays for {len(blocks)} blocks")
    out = []
    for k, (arr, block) in enumerate(zip(iblank, blocks), start=1):
        a = np.asarray(arr)
        shape = block.points.shape[:2]
        if a.ndim == 3 and a.shape[2] == 1:
            a = a[:, :, 0]
        if a.shape != shape:
            raise InputError(
                f"iblank of block {k} ({block.name!r}) has shape {a.shape}; "
                f"the block has {shape}"
            )
        if a.dtype.kind not in "biu":
            if a.dtype.kind != "f" or not np.array_equal(a, np.round(a)):
                raise InputError(f"iblank of block {k} ({block.name!r}) must hold integers")
        if a.size and (a.min() < np.iinfo(np.int32).min or a.max() > np.iinfo(np.int32).max):
            raise InputError(f"iblank of block {k} ({block.name!r}) does not fit in 4 bytes")
        out.append(a.astype(np.int32))
    return out


def _fortran_order(values: np.ndarray) -> np.ndarray:
    """(ni, nj, c) -> (c, nj, ni): C-raveling it gives each component, i fastest."""
    return np.ascontiguousarray(np.moveaxis(values, -1, 0).transpose(0, 2, 1))


def write(
    path: str | os.PathLike,
    blocks: list[Block],
    *,
    encoding: Encoding = "fortran",
    precision: Precision = "double",
    byteorder: ByteOrder = "little",
    iblank: Any = None,
) -> None:
    """Write blocks as a multi-block, 3-D whole (nk = 1) PLOT3D grid file.

    Parameters
    ----------
    path : path-like
        The file to write.
    blocks : list of Block
        Each block's points are (ni, nj, 3) float64.
    encoding : {"fortran", "binary", "ascii"}
        Fortran unformatted with 4-byte record markers, a C stream, or text.
    precision : {"double", "single"}
        8- or 4-byte reals (in ASCII: 17 or 9 significant digits, enough to read
        back the same double or float).
    byteorder : {"little", "big"}
        Byte order of the binary encodings; ASCII has none and refuses "big".
    iblank : None, False, True or list of (ni, nj) int arrays
        Write an IBLANK array after each block's coordinates: True writes all ones
        (every point a field point); a list gives one array per block.
    """
    option("encoding", encoding, ("fortran", "binary", "ascii"))
    option("precision", precision, ("double", "single"))
    option("byteorder", byteorder, ("little", "big"))
    if encoding == "ascii" and byteorder != "little":
        raise InputError("byteorder has no meaning for encoding='ascii'; leave it 'little'")
    iblanks = _iblank_arrays(iblank, blocks)
    order = "<" if byteorder == "little" else ">"
    real = np.dtype(f"{order}f{8 if precision == 'double' else 4}")
    integer = np.dtype(f"{order}i4")
    dims = np.array([[b.points.shape[0], b.points.shape[1], 1] for b in blocks], dtype=np.int64)
    if dims.max() > np.iinfo(np.int32).max:
        raise FormatError("a block is too large for PLOT3D's 4-byte dimensions")

    if encoding == "ascii":
        _write_ascii(path, blocks, dims, iblanks, precision)
        return

    with open(path, "wb") as f:
        fortran = encoding == "fortran"

        def record(*parts: np.ndarray) -> None:
            nbytes = sum(p.nbytes for p in parts)
            if fortran:
                if nbytes > _MAX_RECORD:
                    raise FormatError(
                        f"a record of {nbytes} bytes does not fit a 4-byte Fortran record "
                        "marker; write encoding='binary' instead"
                    )
                marker = np.array([nbytes], dtype=integer).tobytes()
                f.write(marker)
            for p in parts:
                f.write(memoryview(p).cast("B"))
            if fortran:
                f.write(marker)

        record(np.array([len(blocks)], dtype=integer))
        record(dims.astype(integer).ravel())
        for k, block in enumerate(blocks):
            xyz = _fortran_order(block.points).astype(real, copy=False)
            if iblanks is None:
                record(xyz)
            else:
                record(xyz, np.ascontiguousarray(iblanks[k].T).astype(integer, copy=False))


def _write_ascii(
    path: str | os.PathLike,
    blocks: list[Block],
    dims: np.ndarray,
    iblanks: list[np.ndarray] | None,
    precision: str,
) -> None:
    fmt = "%.16e" if precision == "double" else "%.8e"
    with open(path, "w", encoding="ascii") as f:
        f.write(f"{len(blocks)}\n")
        for ni, nj, nk in dims:
            f.write(f"{ni} {nj} {nk}\n")
        for k, block in enumerate(blocks):
            # Each array starts on a new line: line-oriented readers (NASA's plot3d
            # package among them) drop what follows an array on its last line.
            for component in _fortran_order(block.points):
                f.writelines(format_values(component, fmt, 4))
            if iblanks is not None:
                f.writelines(format_values(iblanks[k].T, "%d", 10))


register("plot3d", _EXTENSIONS, write)


# --------------------------------------------------------------------------- reading


@dataclass(frozen=True)
class Plot3DLayout:
    """What :func:`probe` found in a PLOT3D grid file.

    Attributes
    ----------
    encoding : {"fortran", "binary", "ascii"}
    precision : {"double", "single"}
        For ASCII files, "double" (values are read as float64).
    byteorder : {"little", "big"}
        "little" for ASCII files.
    iblank : bool
        Whether each block carries an IBLANK array.
    multigrid : bool
        Whether the file starts with a block count.
    ndim : {2, 3}
        2 for files with ni, nj and x, y only; 3 for 3-D whole files.
    dims : list of tuple of int
        (ni, nj) or (ni, nj, nk) per block.
    offsets : list of int
        For binary encodings: the byte offset of each block's coordinates. For ASCII:
        the index of each block's first value among the file's numbers.
    """

    encoding: str
    precision: str
    byteorder: str
    iblank: bool
    multigrid: bool
    ndim: int
    dims: list[tuple[int, ...]]
    offsets: list[int]

    @property
    def points(self) -> list[int]:
        """Points per block."""
        return [math.prod(d) for d in self.dims]


def _fail(path: Path, problem: str) -> FormatError:
    return FormatError(f"{str(path)!r} is not a PLOT3D grid file we can read: {problem}")


def _looks_like_text(head: bytes) -> bool:
    # A binary PLOT3D file starts with small 4-byte integers, so with zero bytes;
    # an ASCII one with a number.
    return b"\0" not in head and head.lstrip()[:1].isdigit()


def probe(path: str | os.PathLike) -> Plot3DLayout:
    """Detect the variant of a PLOT3D grid file and check its structure.

    Reads only the header, the record markers and the file size, never the
    coordinates (ASCII files excepted: their numbers are counted).

    Raises
    ------
    FormatError
        If the file is missing, empty, truncated, has mismatched record markers, or
        states more points than it holds; the message names the file and the problem.
    """
    return _probe(Path(path))[0]


def _probe(path: Path) -> tuple[Plot3DLayout, list[str] | None]:
    """The layout, and for ASCII files the file's words (read once)."""
    try:
        size = path.stat().st_size
        with open(path, "rb") as f:
            head = f.read(4096)
            if size == 0:
                raise _fail(path, "the file is empty")
            if _looks_like_text(head):
                return _probe_ascii(path, f)
            # A C stream may start like a Fortran record by chance (4 blocks, the
            # first with nj = 4): if the records do not hold together, try the
            # stream, and report the record problem only if that fails too.
            try:
                fortran = _probe_fortran(path, f, size)
            except FormatError as exc:
                fortran_error: FormatError | None = exc
            else:
                if fortran is not None:
                    return fortran, None
                fortran_error = None
            try:
                return _probe_binary(path, f, size), None
            except FormatError:
                if fortran_error is not None:
                    raise fortran_error from None
                raise
    except OSError as exc:
        raise FormatError(f"cannot read {str(path)!r}: {exc.strerror or exc}") from None


def _read_ints(f: BinaryIO, offset: int, count: int, order: str) -> list[int]:
    f.seek(offset)
    data = f.read(4 * count)
    return np.frombuffer(data, dtype=f"{order}i4", count=len(data) // 4).tolist()


def _per_point(ndim: int, real: int, iblank: bool) -> int:
    return ndim * real + (4 if iblank else 0)


def _probe_fortran(path: Path, f: BinaryIO, size: int) -> Plot3DLayout | None:
    """Walk the records of a Fortran unformatted file; None if it is not one."""
    if size < 8:
        return None
    # The first record holds the block count (4 bytes) or, in a single-grid file,
    # the dimensions (8 or 12 bytes); its markers are checked with the others.
    order = next((o for o in ("<", ">") if _read_ints(f, 0, 1, o)[0] in (4, 8, 12)), None)
    if order is None:
        return None

    pos = 0

    def next_record(what: str) -> tuple[int, int]:
        """(offset of the payload, its length) of the record at ``pos``."""
        nonlocal pos
        if pos + 4 > size:
            raise _fail(path, f"the file ends at byte {size} where the record of {what} begins")
        n = _read_ints(f, pos, 1, order)[0]
        if n < 0:
            raise _fail(
                path, f"the record of {what} at byte {pos} has a negative length marker ({n})"
            )
        if pos + 8 + n > size:
            raise _fail(
                path,
                f"the record of {what} at byte {pos} claims {n} bytes but only "
                f"{max(size - pos - 8, 0)} remain: the file is truncated",
            )
        end = _read_ints(f, pos + 4 + n, 1, order)[0]
        if end != n:
            raise _fail(
                path,
                f"the record of {what} at byte {pos} starts with length marker {n} "
                f"but ends with {end}",
            )
        start, pos = pos + 4, pos + 8 + n
        return start, n

    start, n = next_record("the header")
    if n == 4:
        multigrid = True
        nblocks = _read_ints(f, start, 1, order)[0]
        if nblocks < 1:
            raise _fail(path, f"the header gives {nblocks} blocks")
        start, n = next_record("the block dimensions")
        if n == 12 * nblocks:
            ndim = 3
        elif n == 8 * nblocks:
            ndim = 2
        else:
            raise _fail(
                path,
                f"the dimension record has {n} bytes; {nblocks} blocks need "
                f"{12 * nblocks} (3-D) or {8 * nblocks} (2-D)",
            )
    else:
        multigrid, nblocks, ndim = False, 1, n // 4
    flat = _read_ints(f, start, nblocks * ndim, order)
    dims = [tuple(flat[b * ndim : (b + 1) * ndim]) for b in range(nblocks)]
    _check_dims(path, dims)

    layouts = {_per_point(ndim, r, ib): (r, ib) for r in (8, 4) for ib in (False, True)}
    found: tuple[int, bool] | None = None
    offsets = []
    for b, d in enumerate(dims):
        start, n = next_record(f"block {b + 1}")
        npts = math.prod(d)
        per = n // npts if n % npts == 0 else None
        if per not in layouts:
            expect = ", ".join(
                f"{npts * p} ({'double' if r == 8 else 'single'}"
                f"{', iblank' if ib else ''})"
                for p, (r, ib) in layouts.items()
            )
            raise _fail(
                path,
                f"the record of block {b + 1} ({' x '.join(map(str, d))} points) has {n} "
                f"bytes; expected one of {expect}",
            )
        if found is not None and layouts[per] != found:
            raise _fail(path, f"block {b + 1} differs in precision or iblank from block 1")
        found = layouts[per]
        offsets.append(start)
    if pos != size:
        raise _fail(path, f"{size - pos} bytes follow the last block ({nblocks} blocks)")
    real, iblank = found  # type: ignore[misc]
    return Plot3DLayout(
        "fortran",
        "double" if real == 8 else "single",
        "little" if order == "<" else "big",
        iblank,
        multigrid,
        ndim,
        dims,
        offsets,
    )


def _check_dims(path: Path, dims: list[tuple[int, ...]]) -> None:
    for b, d in enumerate(dims, start=1):
        if min(d) < 1:
            raise _fail(path, f"block {b} has dimensions {d}")


def _probe_binary(path: Path, f: BinaryIO, size: int) -> Plot3DLayout:
    """Find the one reading of a C stream file whose stated size is the file's."""
    if size < 8:
        raise _fail(path, f"{size} bytes are too few for a PLOT3D header")
    first: str | None = None
    for order in ("<", ">"):
        for multigrid in (True, False):
            for ndim in (3, 2):
                if multigrid:
                    nblocks = _read_ints(f, 0, 1, order)[0]
                    header = 4 + 4 * ndim * max(nblocks, 0)
                    if nblocks < 1 or header > size:
                        continue
                    flat = _read_ints(f, 4, nblocks * ndim, order)
                else:
                    nblocks, header = 1, 4 * ndim
                    if header > size:
                        continue
                    flat = _read_ints(f, 0, ndim, order)
                dims = [tuple(flat[b * ndim : (b + 1) * ndim]) for b in range(nblocks)]
                if min(min(d) for d in dims) < 1:
                    continue
                npts = [math.prod(d) for d in dims]
                total = sum(npts)
                for real in (8, 4):
                    for iblank in (False, True):
                        per = _per_point(ndim, real, iblank)
                        if header + per * total == size:
                            offsets = np.cumsum([header] + [per * n for n in npts[:-1]])
                            return Plot3DLayout(
                                "binary",
                                "double" if real == 8 else "single",
                                "little" if order == "<" else "big",
                                iblank,
                                multigrid,
                                ndim,
                                dims,
                                [int(o) for o in offsets],
                            )
                if first is None:
                    first = (
                        f"read as a {'big' if order == '>' else 'little'}-endian C stream, the "
                        f"header states {nblocks} block(s) of {total} points in all, which "
                        f"need {header + _per_point(ndim, 4, False) * total} to "
                        f"{header + _per_point(ndim, 8, True) * total} bytes, but the file "
                        f"holds {size} bytes"
                    )
    raise _fail(
        path,
        "no PLOT3D layout (Fortran records or C stream; single or double; with or "
        "without iblank) matches its size"
        + (f"; {first}" if first else ""),
    )


def _probe_ascii(path: Path, f: BinaryIO) -> tuple[Plot3DLayout, list[str]]:
    f.seek(0)
    try:
        # Fortran writes exponents as 1.0D+00.
        tokens = f.read().decode("ascii").replace("D", "E").replace("d", "e").split()
    except UnicodeDecodeError:
        raise _fail(path, "it starts as text but holds non-ASCII bytes") from None

    def integer(k: int) -> int | None:
        if k >= len(tokens):
            return None
        try:
            return int(tokens[k])
        except ValueError:
            return None

    count = len(tokens)
    first: str | None = None
    for multigrid in (True, False):
        for ndim in (3, 2):
            if multigrid:
                nblocks = integer(0)
                if nblocks is None or nblocks < 1 or 1 + ndim * nblocks > count:
                    continue
                header = 1 + ndim * nblocks
            else:
                nblocks, header = 1, ndim
            flat = [integer(k) for k in range(header - ndim * nblocks, header)]
            if any(v is None or v < 1 for v in flat):
                continue
            dims = [tuple(flat[b * ndim : (b + 1) * ndim]) for b in range(nblocks)]
            npts = [math.prod(d) for d in dims]
            for iblank in (False, True):
                per = ndim + (1 if iblank else 0)
                if header + per * sum(npts) == count:
                    offsets = np.cumsum([header] + [per * n for n in npts[:-1]])
                    layout = Plot3DLayout(
                        "ascii", "double", "little", iblank, multigrid, ndim, dims,
                        [int(o) for o in offsets],
                    )
                    return layout, tokens
            if first is None:
                first = (
                    f"the header states {nblocks} block(s) of {sum(npts)} points in all, "
                    f"which need {header + ndim * sum(npts)} numbers "
                    f"({header + (ndim + 1) * sum(npts)} with iblank), but the file holds "
                    f"{count}"
                )
    raise _fail(path, "an ASCII file whose numbers do not fit its header" + (
        f": {first}" if first else ""
    ))


def read(
    path: str | os.PathLike, *, return_iblank: bool = False
) -> list[np.ndarray] | tuple[list[np.ndarray], list[np.ndarray] | None]:
    """Read a PLOT3D grid file of surface blocks; the variant is detected.

    Parameters
    ----------
    path : path-like
        A PLOT3D grid (XYZ) file: Fortran unformatted, C binary or ASCII; single or
        double; either byte order; with or without iblank; single- or multi-grid;
        3-D whole with nk = 1, or 2-D (z is then 0).
    return_iblank : bool
        Also return the iblank arrays.

    Returns
    -------
    blocks : list of (ni, nj, 3) float64
        The grid points of each block.
    iblanks : list of (ni, nj) int32, or None
        Only with ``return_iblank=True``; None when the file has no iblank.

    Raises
    ------
    FormatError
        For a malformed file (see :func:`probe`) or a volume block (nk > 1).
    """
    path = Path(path)
    layout, tokens = _probe(path)
    for b, d in enumerate(layout.dims, start=1):
        if layout.ndim == 3 and d[2] != 1:
            raise _fail(
                path,
                f"block {b} is a volume grid ({d[0]} x {d[1]} x {d[2]}); nurbsgrid reads "
                "surface grids, nk = 1",
            )
    order = "<" if layout.byteorder == "little" else ">"
    real = np.dtype(f"{order}f{8 if layout.precision == 'double' else 4}")
    nd = layout.ndim
    if tokens is not None:
        try:
            numbers = np.array(tokens, dtype=np.float64)
        except ValueError as exc:
            raise _fail(path, f"a value is not a number ({exc})") from None
    blocks, iblanks = [], []
    with open(path, "rb") as f:
        for d, offset in zip(layout.dims, layout.offsets):
            ni, nj = d[0], d[1]
            n = ni * nj
            if layout.encoding == "ascii":
                values = numbers[offset : offset + nd * n]
                ib = numbers[offset + nd * n : offset + (nd + 1) * n]
            else:
                f.seek(offset)
                values = np.fromfile(f, dtype=real, count=nd * n)
                ib = np.fromfile(f, dtype=f"{order}i4", count=n) if layout.iblank else None
            points = np.zeros((ni, nj, 3))
            points[:, :, :nd] = values.reshape(nd, nj, ni).transpose(2, 1, 0)
            blocks.append(points)
            if layout.iblank:
                iblanks.append(np.asarray(ib).reshape(nj, ni).T.astype(np.int32))
    for b, points in enumerate(blocks, start=1):
        if not np.isfinite(points).all():
            raise _fail(path, f"block {b} holds NaN or infinite coordinates")
    if return_iblank:
        return blocks, (iblanks if layout.iblank else None)
    return blocks
