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
make it allocate memory for points that are not there; and it takes a file only when
exactly one layout accounts for every byte (Fortran records, C stream) or every
number (ASCII), so that a truncated or damaged file is refused, not read as another
grid (see :func:`read` for the rules, and tests/test_fuzz_io.py for the sweep of
every truncation and header byte that checks them).
"""

from __future__ import annotations

import math
import os
import re
import stat
import warnings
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
# Coordinates no grid holds, but a file read with the wrong precision or layout does:
# reals made of the bytes of other reals or of integers come out subnormal, huge, NaN
# or infinite (see _check_points).
_HUGE = 1e30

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
        if a.size and (a.min() < -len(blocks) or a.max() > 2):
            bad = np.argwhere((a < -len(blocks)) | (a > 2))[0]
            raise InputError(
                f"iblank of block {k} ({block.name!r}) has the value {a[tuple(bad)]} at "
                f"(i, j) = ({bad[0]}, {bad[1]}); PLOT3D iblank values are integers from "
                f"-{len(blocks)} to 2 (0 hole, 1 field, 2 wall, -n: next to block n)"
            )
        out.append(a.astype(np.int32))
    return out


def _check_reals(blocks: list[Block], real: np.dtype) -> None:
    """Refuse coordinates that the file's reals cannot hold, or that a reader refuses.

    Stored as ``real`` they must be finite (a double above 3.4e38 overflows a single),
    at most 1e30 in magnitude and not subnormal: values no grid holds, which
    :func:`read` takes for the sign of a misread file.
    """
    tiny = np.finfo(real).tiny
    for k, block in enumerate(blocks, start=1):
        with np.errstate(over="ignore"):
            stored = np.abs(block.points.astype(real))
        wrong = ~np.isfinite(stored) | (stored > _HUGE) | ((stored < tiny) & (stored != 0))
        if wrong.any():
            i, j, c = np.argwhere(wrong)[0]
            raise InputError(
                f"block {k} ({block.name!r}) has {'xyz'[c]} = {block.points[i, j, c]!r} at "
                f"(i, j) = ({i}, {j}): PLOT3D files written by nurbsgrid hold coordinates "
                f"from {tiny:.3g} to 1e30 in magnitude (or 0)"
            )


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
    _check_reals(blocks, real)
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

_WHITESPACE = b" \t\n\r\x0b\x0c"  # what bytes.split() and numpy's text parser skip
_CHUNK = 1 << 18  # bytes of an ASCII file parsed at a time
_LONGEST_TOKEN = 1000
_INTEGER = re.compile(rb"[+-]?[0-9]+")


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

    @property
    def per_point(self) -> int:
        """Values (ASCII) or bytes (binary) per point: coordinates and iblank."""
        if self.encoding == "ascii":
            return self.ndim + (1 if self.iblank else 0)
        return _per_point(self.ndim, 8 if self.precision == "double" else 4, self.iblank)


def _fail(path: Path, problem: str) -> FormatError:
    return FormatError(f"{str(path)!r} is not a PLOT3D grid file we can read: {problem}")


def _looks_like_text(head: bytes) -> bool:
    # A binary PLOT3D file starts with small 4-byte integers, so with zero bytes;
    # an ASCII one with a number.
    return b"\0" not in head and head.lstrip()[:1].isdigit()


def _open(path: Path) -> tuple[BinaryIO, int]:
    """Open a regular file for reading; anything else (a FIFO, a device) is refused.

    The file is opened without blocking and checked on the open descriptor, so that
    a FIFO cannot make the open wait forever and nothing can swap the file between
    the check and the read.
    """
    flags = os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_CLOEXEC", 0)
    try:
        fd = os.open(path, flags)
    except OSError as exc:
        raise FormatError(f"cannot read {str(path)!r}: {exc.strerror or exc}") from None
    try:
        info = os.fstat(fd)
        if not stat.S_ISREG(info.st_mode):
            kinds = [(stat.S_ISDIR, "a directory"), (stat.S_ISFIFO, "a FIFO (named pipe)"),
                     (stat.S_ISCHR, "a character device"), (stat.S_ISBLK, "a block device"),
                     (stat.S_ISSOCK, "a socket")]
            kind = next((k for test, k in kinds if test(info.st_mode)), "not a regular file")
            raise _fail(path, f"it is {kind}, not a regular file")
        if hasattr(os, "set_blocking"):
            os.set_blocking(fd, True)
        return os.fdopen(fd, "rb"), info.st_size
    except BaseException:
        os.close(fd)
        raise


def probe(path: str | os.PathLike) -> Plot3DLayout:
    """Detect the variant of a PLOT3D grid file and check its structure.

    Reads only the header, the record markers and the file size, never the
    coordinates (ASCII files excepted: their numbers are counted).

    Raises
    ------
    FormatError
        If the file is missing, not a regular file, empty, truncated, has mismatched
        record markers, or states more or fewer values than it holds; the message
        names the file and the problem.
    """
    path = Path(path)
    f, size = _open(path)
    with f:
        return _probe(path, f, size)


def _probe(path: Path, f: BinaryIO, size: int) -> Plot3DLayout:
    """The one layout the file's header, record markers and size agree on.

    How the variant is told, so that a truncated or damaged file is never read as a
    different grid:

    - Fortran: a file whose first two records are well formed (equal length markers
      around them) is read as Fortran records and nothing else; every record's
      markers must then match and the records must end exactly at the end of file.
    - C stream and ASCII: the header may be read several ways (block count or not,
      3-D or 2-D). A reading that gives surface blocks (nk = 1 for every block) is
      taken alone, before the others, whatever the file's size; the size (or count
      of numbers) must then be exactly what the header states, for one precision
      and iblank choice.
    """
    try:
        if size == 0:
            raise _fail(path, "the file is empty")
        f.seek(0)
        head = f.read(4096)
        if _looks_like_text(head):
            return _probe_ascii(path, f, size)
        layout, fortran_error, committed = _probe_fortran(path, f, size)
        if layout is not None:
            return layout
        if committed:
            raise fortran_error  # type: ignore[misc]
        try:
            return _probe_binary(path, f, size)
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


def _probe_fortran(
    path: Path, f: BinaryIO, size: int
) -> tuple[Plot3DLayout | None, FormatError | None, bool]:
    """Walk the records of a Fortran unformatted file.

    Returns (layout, None, True) for a good file; (None, error, committed) for a bad
    one, where ``committed`` says that its first two records are well formed (it is a
    Fortran file, to be read as nothing else); (None, None, False) if it does not
    start like a Fortran file.
    """
    if size < 8:
        return None, None, False
    # The first record holds the block count (4 bytes) or, in a single-grid file,
    # the dimensions (8 or 12 bytes); its markers are checked with the others.
    order = next((o for o in ("<", ">") if _read_ints(f, 0, 1, o)[0] in (4, 8, 12)), None)
    if order is None:
        return None, None, False

    pos = 0
    good = 0  # well-formed records so far

    def next_record(what: str) -> tuple[int, int]:
        """(offset of the payload, its length) of the record at ``pos``."""
        nonlocal pos, good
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
        good += 1
        return start, n

    try:
        return _walk_fortran(path, f, size, order, next_record, lambda: pos), None, True
    except FormatError as exc:
        return None, exc, good >= 2


def _walk_fortran(path: Path, f: BinaryIO, size: int, order: str, next_record: Any,
                  position: Any) -> Plot3DLayout:
    start, n = next_record("the header")
    if n == 4:
        multigrid = True
        nblocks = _read_ints(f, start, 1, order)[0]
        if nblocks < 1:
            next_record("the block dimensions")  # a well-formed second record commits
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
    if position() != size:
        raise _fail(path, f"{size - position()} bytes follow the last block ({nblocks} blocks)")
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


@dataclass(frozen=True)
class _Reading:
    """One way to read a header: where it ends, what blocks it states."""

    order: str
    multigrid: bool
    ndim: int
    dims: list[tuple[int, ...]]
    header: int  # bytes (C stream) or numbers (ASCII) before the first block

    @property
    def surface(self) -> bool:
        """3-D blocks that are all surfaces (nk = 1): the reading nurbsgrid writes."""
        return self.ndim == 3 and all(d[2] == 1 for d in self.dims)

    @property
    def total(self) -> int:
        return sum(math.prod(d) for d in self.dims)


_SHAPES = ((True, 3), (True, 2), (False, 3), (False, 2))


def _choose(readings: list[_Reading]) -> list[_Reading]:
    """The readings to try: the first surface reading alone, if there is one.

    A truncated or damaged 3-D file may fit its size under another reading (2-D, or
    without the block count); a file whose header reads as surface blocks is taken
    to be what it says and must then fit exactly.
    """
    surface = [r for r in readings if r.surface]
    return surface[:1] if surface else readings


def _probe_binary(path: Path, f: BinaryIO, size: int) -> Plot3DLayout:
    """Find the one reading of a C stream file whose stated size is the file's."""
    if size < 8:
        raise _fail(path, f"{size} bytes are too few for a PLOT3D header")
    readings = []
    for order in ("<", ">"):
        for multigrid, ndim in _SHAPES:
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
            if min(flat) < 1:
                continue
            dims = [tuple(flat[b * ndim : (b + 1) * ndim]) for b in range(nblocks)]
            readings.append(_Reading(order, multigrid, ndim, dims, header))
    candidates = _choose(readings)
    for r in candidates:
        npts = [math.prod(d) for d in r.dims]
        for real in (8, 4):
            for iblank in (False, True):
                per = _per_point(r.ndim, real, iblank)
                if r.header + per * r.total == size:
                    offsets = np.cumsum([r.header] + [per * n for n in npts[:-1]])
                    return Plot3DLayout(
                        "binary",
                        "double" if real == 8 else "single",
                        "little" if r.order == "<" else "big",
                        iblank,
                        r.multigrid,
                        r.ndim,
                        r.dims,
                        [int(o) for o in offsets],
                    )
    first = ""
    if candidates:
        r = candidates[0]
        sizes = sorted(r.header + _per_point(r.ndim, real, ib) * r.total
                       for real in (4, 8) for ib in (False, True))
        first = (
            f"; read as a {'big' if r.order == '>' else 'little'}-endian C stream, the "
            f"header states {len(r.dims)} block(s) of {r.total} points in all, which need "
            f"{', '.join(map(str, sizes))} bytes (single, single with iblank, double, "
            f"double with iblank), but the file holds {size} bytes"
        )
    raise _fail(
        path,
        "no PLOT3D layout (Fortran records or C stream; single or double; with or "
        "without iblank) matches its size" + first,
    )


def _scan_ascii(path: Path, f: BinaryIO) -> tuple[int, bool]:
    """Count the numbers of an ASCII file, chunk by chunk; and whether it ends in a space.

    Every byte must be printable ASCII or white space.
    """
    space = np.zeros(256, dtype=bool)
    space[list(_WHITESPACE)] = True
    allowed = space.copy()
    allowed[0x21:0x7F] = True
    count, after_space = 0, True
    f.seek(0)
    while chunk := f.read(_CHUNK):
        codes = np.frombuffer(chunk, dtype=np.uint8)
        if not allowed[codes].all():
            where = int(np.argmin(allowed[codes]))
            what = "non-ASCII bytes" if codes[where] >= 0x80 else "control characters"
            raise _fail(path, f"it starts as text but holds {what} (byte {codes[where]:#04x})")
        sp = space[codes]
        count += int(np.count_nonzero(~sp[0]) if after_space else 0)
        count += int(np.count_nonzero(sp[:-1] & ~sp[1:]))
        after_space = bool(sp[-1])
    return count, after_space


def _head_tokens(f: BinaryIO, k: int) -> list[bytes]:
    """The first ``k`` words of a text file (fewer if it has fewer)."""
    f.seek(0)
    tokens: list[bytes] = []
    rest = b""
    while len(tokens) < k:
        chunk = f.read(_CHUNK)
        if not chunk:
            if rest:
                tokens.append(rest)
            break
        data = rest + chunk
        parts = data.split()
        rest = parts.pop() if parts and not data[-1:].isspace() else b""
        tokens.extend(parts)
    return tokens[:k]


def _integer(token: bytes | None) -> int | None:
    if token is None or not _INTEGER.fullmatch(token):
        return None
    value = int(token)
    return value if abs(value) <= np.iinfo(np.int32).max else None


def _probe_ascii(path: Path, f: BinaryIO, size: int) -> Plot3DLayout:
    count, ends_in_space = _scan_ascii(path, f)
    if not ends_in_space:
        # A number cut short is still a number: only a line end after the last one
        # tells a whole file from a truncated one.
        raise _fail(
            path,
            "the file ends inside a number, with no line end after its last value: it "
            "may be truncated",
        )
    first = _integer(next(iter(_head_tokens(f, 1)), None))
    want = 3
    if first is not None and 1 <= first and 1 + 3 * first <= count:
        want = 1 + 3 * first
    tokens = _head_tokens(f, want)
    values = [_integer(t) for t in tokens]
    readings = []
    for multigrid, ndim in _SHAPES:
        if multigrid:
            nblocks = values[0] if values else None
            if nblocks is None or nblocks < 1 or 1 + ndim * nblocks > len(values):
                continue
            header = 1 + ndim * nblocks
            flat = values[1:header]
        else:
            nblocks, header = 1, ndim
            flat = values[:ndim]
            if len(flat) < ndim:
                continue
        if any(v is None or v < 1 for v in flat):
            continue
        dims = [tuple(flat[b * ndim : (b + 1) * ndim]) for b in range(nblocks)]
        readings.append(_Reading("<", multigrid, ndim, dims, header))  # type: ignore[arg-type]
    candidates = _choose(readings)
    for r in candidates:
        npts = [math.prod(d) for d in r.dims]
        for iblank in (False, True):
            per = r.ndim + (1 if iblank else 0)
            if r.header + per * r.total == count:
                offsets = np.cumsum([r.header] + [per * n for n in npts[:-1]])
                return Plot3DLayout(
                    "ascii", "double", "little", iblank, r.multigrid, r.ndim, r.dims,
                    [int(o) for o in offsets],
                )
    detail = ""
    if candidates:
        r = candidates[0]
        detail = (
            f": the header states {len(r.dims)} block(s) of {r.total} points in all, "
            f"which need {r.header + r.ndim * r.total} numbers "
            f"({r.header + (r.ndim + 1) * r.total} with iblank), but the file holds {count}"
        )
    raise _fail(path, "an ASCII file whose numbers do not fit its header" + detail)


def _parse_ascii(path: Path, f: BinaryIO, count: int) -> np.ndarray:
    """All ``count`` numbers of an ASCII file as float64, parsed chunk by chunk.

    Memory: the result (8 bytes a number) and one chunk, whatever the file's size.
    """
    numbers = np.empty(count, dtype=np.float64)
    filled = 0
    rest = b""
    f.seek(0)
    while True:
        chunk = f.read(_CHUNK)
        data = rest + chunk
        if chunk:
            cut = max(data.rfind(c) for c in _WHITESPACE)
            if cut < 0:
                if len(data) > _LONGEST_TOKEN:
                    raise _fail(path, f"it holds a word of more than {_LONGEST_TOKEN} characters")
                rest = data
                continue
            data, rest = data[: cut + 1], data[cut + 1 :]
        # Fortran writes exponents as 1.0D+00.
        data = data.replace(b"D", b"E").replace(b"d", b"e")
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            try:
                values = np.fromstring(data, dtype=np.float64, sep=" ")
            except (ValueError, DeprecationWarning):
                word = next((w for w in data.split() if not _is_number(w)), b"?")
                raise _fail(path, f"{word[:40].decode('ascii')!r} is not a number") from None
        if filled + values.size > count:
            raise _fail(path, "the file changed while it was read")
        numbers[filled : filled + values.size] = values
        filled += values.size
        if not chunk:
            break
    if filled != count:
        raise _fail(path, f"{filled} of its {count} words are numbers")
    return numbers


def _is_number(word: bytes) -> bool:
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            return np.fromstring(word, dtype=np.float64, sep=" ").size == 1
    except (ValueError, DeprecationWarning):
        return False


def _point(index: int, nd: int, ni: int, nj: int) -> str:
    """"x at (i, j) = (3, 4)" for a flat index into a block's (nd, nj, ni) values."""
    c, rest = divmod(index, ni * nj)
    j, i = divmod(rest, ni)
    return f"{'xyz'[c] if nd > 1 else 'iblank'} at (i, j) = ({i}, {j})"


def _check_points(path: Path, b: int, values: np.ndarray, nd: int, ni: int, nj: int) -> None:
    """Refuse coordinates no grid holds: NaN, infinite, subnormal or above 1e30.

    ``values`` are as stored (float32 or float64), (nd, nj, ni) raveled.
    """
    finite = np.isfinite(values)
    if not finite.all():
        k = int(np.argmin(finite))
        raise _fail(path, f"block {b} holds NaN or infinite coordinates ({_point(k, nd, ni, nj)})")
    magnitude = np.abs(values)
    tiny = np.finfo(values.dtype).tiny
    wrong = (magnitude > _HUGE) | ((magnitude < tiny) & (magnitude != 0))
    if wrong.any():
        k = int(np.argmax(wrong))
        raise _fail(
            path,
            f"block {b} holds the coordinate {float(values[k])!r} ({_point(k, nd, ni, nj)}), "
            f"{'above 1e30 in magnitude' if magnitude[k] > _HUGE else 'a subnormal number'}: "
            "no grid holds such values, but a file of another layout (precision, iblank, "
            "record markers) or a damaged one read as this one does",
        )


def _check_iblank(path: Path, b: int, ib: np.ndarray, nblocks: int, ni: int, nj: int) -> None:
    """Iblank values are integers from -nblocks to 2 (see :func:`read`)."""
    bad = (ib != np.round(ib)) | (ib < -nblocks) | (ib > 2)
    if bad.any():
        k = int(np.argmax(bad))
        j, i = divmod(k, ni)
        value = ib[k].item()
        if value == int(value):
            value = int(value)
        raise _fail(
            path,
            f"block {b} has the iblank value {value!r} at (i, j) = ({i}, {j}); iblank values "
            f"are integers from -{nblocks} to 2 (0 hole, 1 field, 2 wall, -n: next to block n)",
        )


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
        For a file that is not a regular file (a FIFO, a directory), a malformed or
        truncated one (see :func:`probe`), a volume block (nk > 1), and values that no
        grid holds: coordinates that are NaN, infinite, subnormal or above 1e30 in
        magnitude; iblank values that are not integers from -nblocks to 2 (PLOT3D's
        convention: 0 a hole, 1 a field point, 2 a wall point, -n a point next to
        block n). Such values are what a damaged file, or a file of one layout read as
        another, holds.

    Notes
    -----
    No truncation of a file nurbsgrid writes is read as a grid: Fortran records must
    match and end with the file; a C stream's size and an ASCII file's count of
    numbers must be exactly what its header states; an ASCII file must end with a
    line end (a number cut short is still a number); and a multi-block ASCII file
    without iblank whose second block would begin with a whole first block's worth of
    valid iblank values, after a first block of non-integer coordinates, is refused as
    ambiguous (it may be an iblank file cut short). What no reader can tell: a
    single-block file cut exactly at the end of its coordinates is a whole file
    without iblank.

    An ASCII file takes about the memory of its numbers as float64 (8 bytes a number,
    a third of the file's size for nurbsgrid's double-precision files) plus the
    blocks returned, and a fixed chunk.
    """
    path = Path(path)
    f, size = _open(path)
    with f:
        try:
            layout = _probe(path, f, size)
            for b, d in enumerate(layout.dims, start=1):
                if layout.ndim == 3 and d[2] != 1:
                    raise _fail(
                        path,
                        f"block {b} is a volume grid ({d[0]} x {d[1]} x {d[2]}); nurbsgrid "
                        "reads surface grids, nk = 1",
                    )
            raw = _read_values(path, f, layout)
        except OSError as exc:
            raise FormatError(f"cannot read {str(path)!r}: {exc.strerror or exc}") from None
    nd, nblocks = layout.ndim, len(layout.dims)
    blocks, iblanks = [], []
    for b, ((values, ib), d) in enumerate(zip(raw, layout.dims), start=1):
        ni, nj = d[0], d[1]
        _check_points(path, b, values, nd, ni, nj)
        if ib is not None:
            _check_iblank(path, b, ib, nblocks, ni, nj)
            iblanks.append(np.asarray(ib).reshape(nj, ni).T.astype(np.int32))
        points = np.zeros((ni, nj, 3))
        points[:, :, :nd] = values.reshape(nd, nj, ni).transpose(2, 1, 0)
        blocks.append(points)
    if layout.encoding == "ascii" and not layout.iblank and nblocks > 1:
        _check_not_cut_iblank(path, raw, layout)
    if return_iblank:
        return blocks, (iblanks if layout.iblank else None)
    return blocks


def _read_values(
    path: Path, f: BinaryIO, layout: Plot3DLayout
) -> list[tuple[np.ndarray, np.ndarray | None]]:
    """Each block's values as stored ((nd, nj, ni) raveled) and its iblank, or None."""
    nd = layout.ndim
    out = []
    if layout.encoding == "ascii":
        per = layout.per_point
        numbers = _parse_ascii(path, f, layout.offsets[-1] + per * layout.points[-1])
        for n, offset in zip(layout.points, layout.offsets):
            values = numbers[offset : offset + nd * n]
            ib = numbers[offset + nd * n : offset + (nd + 1) * n] if layout.iblank else None
            out.append((values, ib))
        return out
    order = "<" if layout.byteorder == "little" else ">"
    real = np.dtype(f"{order}f{8 if layout.precision == 'double' else 4}")
    integer = np.dtype(f"{order}i4")
    for n, offset in zip(layout.points, layout.offsets):
        f.seek(offset)
        nbytes = nd * n * real.itemsize + (4 * n if layout.iblank else 0)
        data = f.read(nbytes)
        if len(data) != nbytes:
            raise _fail(path, "the file changed while it was read")
        values = np.frombuffer(data, dtype=real, count=nd * n)
        ib = (np.frombuffer(data, dtype=integer, count=n, offset=nd * n * real.itemsize)
              if layout.iblank else None)
        out.append((values, ib))
    return out


def _check_not_cut_iblank(path: Path, raw: list, layout: Plot3DLayout) -> None:
    """Refuse a multi-block ASCII file that may be an iblank file cut short.

    Cut after exactly as many numbers as it has points, an iblank file holds as many
    numbers as the same blocks without iblank: block 2 then starts with block 1's
    iblank. Refused when those numbers are all valid iblank values, not all zero,
    and block 1's coordinates are not all integers (so integers are not simply how
    this file writes its coordinates).
    """
    values1 = raw[0][0]
    n1 = layout.points[0]
    parts, have = [], 0
    for values, _ in raw[1:]:
        if have >= n1:
            break
        parts.append(values[: n1 - have])
        have += parts[-1].size
    follow = np.concatenate(parts)
    nblocks = len(layout.dims)
    if follow.size < n1 or np.all(values1 == np.round(values1)):
        return
    valid = (follow == np.round(follow)) & (follow >= -nblocks) & (follow <= 2)
    if valid.all() and np.any(follow != 0):
        raise _fail(
            path,
            f"ambiguous: the {n1} numbers after block 1's coordinates are all iblank values, "
            "so the file may be a file with iblank cut short; it is read as neither",
        )
