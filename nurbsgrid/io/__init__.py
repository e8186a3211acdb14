"""Grid file formats, one module per format, chosen by file extension.

``write(path, grids)`` writes PLOT3D, CGNS, VTK XML, Tecplot and mesh formats;
``read_plot3d(path)`` reads PLOT3D grid files back. Each format module registers its
writer in :data:`nurbsgrid.io._base.FORMATS` (extension -> format) when imported.
"""

from __future__ import annotations

import errno
import os
from pathlib import Path
from typing import Any

from ..errors import FormatError
from . import cgns, mesh, plot3d, tecplot, vtk  # noqa: F401  (each registers its format)
from ._base import (
    FORMATS,
    WriteFailure,
    as_blocks,
    atomic_file,
    check_options,
    find_format,
    terminate_cleanly,
)

# find_format and check_options let a caller (the CLI) refuse a bad output path or
# option before the long work of meshing.
__all__ = ["write", "read_plot3d", "formats", "find_format", "check_options"]


def formats() -> dict[str, tuple[str, ...]]:
    """The known formats: name -> extensions."""
    out: dict[str, tuple[str, ...]] = {}
    for fmt in FORMATS.values():
        out[fmt.name] = fmt.extensions
    return dict(sorted(out.items()))


def write(path: str | os.PathLike, grids: Any, format: str | None = None, **options: Any) -> None:  # noqa: A002
    """Write grids to a file, in the format its extension names.

    Parameters
    ----------
    path : path-like
        The file to write. It is written to a hidden temporary file in the same
        directory, flushed to the device (fsync) and renamed into place: a failure, a
        full disk, Ctrl-C, SIGTERM or SIGHUP never leaves a partial file nor harms an
        existing one. A write killed outright (SIGKILL) leaves its temporary file,
        which the next write to the same path removes.
    grids : SurfaceGrid, (ni, nj, 3) array, or a list of them
        The blocks. Arrays are named ``block1``, ``block2``, ... by position; repeated
        names get a ``_2``, ``_3``, ... suffix.
    format : str, optional
        A format name (see :func:`formats`) to use instead of the extension's.
    **options
        The format's options, e.g. for PLOT3D ``encoding``, ``precision``,
        ``byteorder`` and ``iblank``. An option the format does not take is refused.

    Raises
    ------
    InputError
        No blocks, a wrong shape or NaN / inf (the message names the block), or a bad
        option value (OptionError).
    FormatError
        An unknown format or extension, or a file that cannot be written (the message
        names the file and the system's error: full disk, file size limit, ...).
    """
    path = Path(os.fspath(path))
    fmt = find_format(path, format)
    check_options(fmt, options)
    blocks = as_blocks(grids)
    try:
        with terminate_cleanly():
            if fmt.atomic:
                with atomic_file(path) as tmp:
                    fmt.writer(tmp, blocks, **options)
            else:
                fmt.writer(path, blocks, **options)
    except OSError as exc:
        raise FormatError(f"cannot write {str(path)!r}: {_os_error(exc)}") from None
    except WriteFailure as exc:
        raise FormatError(f"cannot write {str(path)!r}: {exc}") from None


def _os_error(exc: OSError) -> str:
    """``exc`` as "File too large (EFBIG)"; the temporary file's name is left out."""
    if exc.errno is None or not exc.strerror:
        if " requested and " in str(exc):  # numpy's tofile loses the errno
            return f"a short write ({exc}): the disk is full or a file size limit was reached"
        return str(exc)
    return f"{exc.strerror} ({errno.errorcode.get(exc.errno, exc.errno)})"


def read_plot3d(path: str | os.PathLike, *, return_iblank: bool = False) -> Any:
    """Read a PLOT3D grid file; see :func:`nurbsgrid.io.plot3d.read`.

    Returns
    -------
    blocks : list of (ni, nj, 3) float64
        One array per block (PLOT3D blocks have no names). With
        ``return_iblank=True``, a pair ``(blocks, iblanks)``.
    """
    return plot3d.read(path, return_iblank=return_iblank)
