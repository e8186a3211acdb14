"""VTK XML files: ``.vts`` (one structured grid) and ``.vtm`` (a multi-block set).

Written with numpy alone (VTK is not needed to write them). A ``.vts`` holds one
block as a StructuredGrid with extent ni x nj x 1, i varying fastest. A ``.vtm``
lists one ``.vts`` per block, named after the block, written into a folder beside
it named after the file (``case.vtm`` -> ``case/case_0.vts``, ...), as ParaView does.
"""

from __future__ import annotations

import base64
import html
import os
import shutil
import tempfile
from pathlib import Path
from typing import Literal

import numpy as np

from .._validate import option
from ..errors import FormatError
from ._base import Block, atomic_file, format_values, register

__all__ = ["write_vts", "write_vtm"]

Encoding = Literal["raw", "base64", "ascii"]
Precision = Literal["double", "single"]

_HEADER = np.dtype("<u8")  # header_type="UInt64": each binary block starts with its size


def _quoteattr(text: str) -> str:
    """``text`` as a quoted XML attribute value (xml.sax.saxutils costs 14 ms to import)."""
    return '"' + html.escape(text, quote=True) + '"'


def _structured_grid(points: np.ndarray, encoding: str, precision: str) -> bytes:
    """The bytes of a .vts file holding ``points`` (ni, nj, 3)."""
    ni, nj = points.shape[:2]
    real = np.dtype("<f8" if precision == "double" else "<f4")
    # VTK's point order: i fastest, then j.
    values = np.ascontiguousarray(points.transpose(1, 0, 2).reshape(-1, 3), dtype=real)
    kind = "Float64" if precision == "double" else "Float32"
    extent = f"0 {ni - 1} 0 {nj - 1} 0 0"
    if encoding == "raw":
        array = 'format="appended" offset="0"/>'
    elif encoding == "base64":
        payload = np.array([values.nbytes], dtype=_HEADER).tobytes() + values.tobytes()
        array = f'format="binary">\n{base64.b64encode(payload).decode("ascii")}\n</DataArray>'
    else:
        fmt = "%.17g" if precision == "double" else "%.9g"
        text = "".join(format_values(values, fmt, 3))
        array = f'format="ascii">\n{text}</DataArray>'
    head = (
        '<?xml version="1.0"?>\n'
        '<VTKFile type="StructuredGrid" version="1.0" byte_order="LittleEndian" '
        'header_type="UInt64">\n'
        f'<StructuredGrid WholeExtent="{extent}">\n'
        f'<Piece Extent="{extent}">\n'
        "<Points>\n"
        f'<DataArray type="{kind}" Name="Points" NumberOfComponents="3" {array}\n'
        "</Points>\n"
        "</Piece>\n"
        "</StructuredGrid>\n"
    )
    if encoding != "raw":
        return (head + "</VTKFile>\n").encode("ascii")
    return b"".join(
        [
            head.encode("ascii"),
            b'<AppendedData encoding="raw">\n_',
            np.array([values.nbytes], dtype=_HEADER).tobytes(),
            values.tobytes(),
            b"\n</AppendedData>\n</VTKFile>\n",
        ]
    )


def _check(encoding: str, precision: str) -> None:
    option("encoding", encoding, ("raw", "base64", "ascii"))
    option("precision", precision, ("double", "single"))


def write_vts(
    path: str | os.PathLike,
    blocks: list[Block],
    *,
    encoding: Encoding = "raw",
    precision: Precision = "double",
) -> None:
    """Write one block as a VTK XML StructuredGrid (``.vts``).

    Parameters
    ----------
    path : path-like
        The file to write.
    blocks : list of one Block
        Its points are (ni, nj, 3) float64. For several blocks write ``.vtm``.
    encoding : {"raw", "base64", "ascii"}
        Appended raw binary (compact and fast), inline base64, or text.
    precision : {"double", "single"}
        Float64 or Float32 points.
    """
    _check(encoding, precision)
    if len(blocks) != 1:
        raise FormatError(
            f"a .vts file holds one block; got {len(blocks)}: write a .vtm file instead"
        )
    Path(path).write_bytes(_structured_grid(blocks[0].points, encoding, precision))


def _piece_folder_is_ours(folder: Path, stem: str) -> bool:
    """Whether ``folder`` holds nothing but pieces of an earlier ``stem.vtm``."""
    return folder.is_dir() and all(
        p.is_file() and p.name.startswith(f"{stem}_") and p.suffix == ".vts"
        for p in folder.iterdir()
    )


def write_vtm(
    path: str | os.PathLike,
    blocks: list[Block],
    *,
    encoding: Encoding = "raw",
    precision: Precision = "double",
) -> None:
    """Write blocks as a VTK XML multi-block set (``.vtm`` and a folder of ``.vts``).

    The pieces are written to a temporary folder, then the folder and the ``.vtm``
    are renamed into place; an earlier output is replaced only once the new one is
    complete, and a folder of the same name holding other files is never touched.

    Parameters
    ----------
    path : path-like
        The ``.vtm`` file; its pieces go to the folder of the same name without the
        extension.
    blocks : list of Block
        Each block's points are (ni, nj, 3) float64; block names go to the ``name``
        attribute of each ``DataSet``.
    encoding, precision
        As for :func:`write_vts`, for each piece.
    """
    _check(encoding, precision)
    path = Path(path)
    stem = path.stem
    folder = path.with_suffix("")
    if folder.exists() and not _piece_folder_is_ours(folder, stem):
        raise FormatError(
            f"{str(folder)!r} exists and holds other files: it would hold the pieces "
            f"of {path.name}; remove it or choose another name"
        )
    staging = Path(tempfile.mkdtemp(dir=path.parent, prefix=f".{stem}.", suffix=".tmp"))
    backup: Path | None = None
    moved = False
    try:
        lines = [
            '<?xml version="1.0"?>\n',
            '<VTKFile type="vtkMultiBlockDataSet" version="1.0" byte_order="LittleEndian" '
            'header_type="UInt64">\n',
            "<vtkMultiBlockDataSet>\n",
        ]
        for k, block in enumerate(blocks):
            piece = f"{stem}_{k}.vts"
            (staging / piece).write_bytes(_structured_grid(block.points, encoding, precision))
            file_attr = _quoteattr(f"{folder.name}/{piece}")
            lines.append(f'<DataSet index="{k}" name={_quoteattr(block.name)} file={file_attr}/>\n')
        lines += ["</vtkMultiBlockDataSet>\n", "</VTKFile>\n"]
        with atomic_file(path) as tmp:
            tmp.write_text("".join(lines), encoding="utf-8")
            if folder.exists():
                backup = Path(tempfile.mkdtemp(dir=path.parent, prefix=f".{stem}.", suffix=".old"))
                os.rmdir(backup)
                os.rename(folder, backup)
            os.rename(staging, folder)
            moved = True
    except BaseException:
        if moved:
            shutil.rmtree(folder, ignore_errors=True)
        else:
            shutil.rmtree(staging, ignore_errors=True)
        if backup is not None and backup.exists():
            os.rename(backup, folder)
        raise
    if backup is not None:
        shutil.rmtree(backup, ignore_errors=True)


register("vts", (".vts",), write_vts)
register("vtm", (".vtm",), write_vtm, atomic=False)
