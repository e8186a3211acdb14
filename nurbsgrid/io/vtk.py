"""VTK XML files: ``.vts`` (one structured grid) and ``.vtm`` (a multi-block set).

Written with numpy alone (VTK is not needed to write them). A ``.vts`` holds one
block as a StructuredGrid with extent ni x nj x 1, i varying fastest. A ``.vtm``
lists one ``.vts`` per block, named after the block, written into a folder beside
it named after the file and this write (``case.vtm`` -> ``case_<8 hex digits>/case_0.vts``,
...).

A ``.vtm`` and its pieces are replaced as one: each write puts its pieces in a new
folder (hidden while it is written), renames that folder to its name, then renames
the new ``.vtm``, which names that folder, over the old one, and only then removes
the old folder. Killed at any moment, ``case.vtm`` names a folder that holds all of
its pieces: the old output or the new one, never a mix. A folder a killed write left
behind is removed by the next write of the same ``.vtm``; the renames and removals run
under a lock on the directory, so two writers of one ``.vtm`` do not remove each
other's folders.
"""

from __future__ import annotations

import base64
import html
import os
import re
import secrets
import shutil
from pathlib import Path
from typing import Literal

import numpy as np

from .._validate import option
from ..errors import FormatError
from ._base import (
    Block,
    clean_stale,
    create_temp,
    deferred_signals,
    directory_lock,
    format_values,
    fsync_dir,
    new_file_mode,
    register,
    temp_path,
)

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
    """Whether ``folder`` holds nothing but pieces of a ``stem.vtm`` (``stem_<k>.vts``)."""
    piece = re.compile(rf"{re.escape(stem)}_[0-9]+\.vts")
    try:
        return folder.is_dir() and not folder.is_symlink() and all(
            p.is_file() and not p.is_symlink() and piece.fullmatch(p.name)
            for p in folder.iterdir()
        )
    except OSError:
        return False


def _referenced_folders(path: Path) -> set[str]:
    """The folders (beside ``path``) whose pieces the ``.vtm`` at ``path`` names."""
    try:
        text = path.read_text(encoding="utf-8", errors="replace")
    except OSError:
        return set()
    out = set()
    for name in re.findall(r'\bfile="([^"]*)"', text):
        parts = html.unescape(name).split("/")
        if len(parts) == 2:
            out.add(parts[0])
    return out


def _remove_old_pieces(path: Path, keep: str, old: set[str]) -> None:
    """Remove the piece folders of ``path`` but ``keep``: those of earlier writes.

    They are the folders ``stem_<8 hex digits>`` (this writer's naming) and those the
    replaced ``.vtm`` named (``old``, e.g. ``stem/`` of earlier versions), each only if
    it holds nothing but pieces. Best effort: the new output is complete already.
    """
    stem = path.stem
    ours = re.compile(rf"{re.escape(stem)}_[0-9a-f]{{8}}")
    try:
        names = os.listdir(path.parent)
    except OSError:
        return
    for name in names:
        if name == keep or not (ours.fullmatch(name) or name in old):
            continue
        folder = path.parent / name
        if _piece_folder_is_ours(folder, stem):
            shutil.rmtree(folder, ignore_errors=True)


def write_vtm(
    path: str | os.PathLike,
    blocks: list[Block],
    *,
    encoding: Encoding = "raw",
    precision: Precision = "double",
) -> None:
    """Write blocks as a VTK XML multi-block set (``.vtm`` and a folder of ``.vts``).

    The pieces go to a new folder ``<stem>_<8 hex digits>`` beside the file; the
    ``.vtm`` and its folder are replaced as one (see the module notes): killed at any
    moment, the ``.vtm`` and what it names are wholly the old output or the new one.

    Parameters
    ----------
    path : path-like
        The ``.vtm`` file.
    blocks : list of Block
        Each block's points are (ni, nj, 3) float64; block names go to the ``name``
        attribute of each ``DataSet``.
    encoding, precision
        As for :func:`write_vts`, for each piece.
    """
    _check(encoding, precision)
    path = Path(path)
    parent, stem = path.parent, path.stem
    clean_stale(path)  # hidden folders and files of killed writes of this .vtm
    staging: Path | None = None
    tmp: Path | None = None
    folder: Path | None = None
    try:
        with deferred_signals():  # made and known, or not made
            staging = temp_path(path, ".d")
            os.mkdir(staging)
        pieces = []
        for k, block in enumerate(blocks):
            piece = f"{stem}_{k}.vts"
            with open(staging / piece, "wb") as f:
                f.write(_structured_grid(block.points, encoding, precision))
                f.flush()
                os.fsync(f.fileno())
            pieces.append((piece, block.name))
        fsync_dir(staging)
        with deferred_signals():
            tmp = create_temp(path)
        with directory_lock(parent):
            folder_name = f"{stem}_{secrets.token_hex(4)}"
            while os.path.lexists(parent / folder_name):
                folder_name = f"{stem}_{secrets.token_hex(4)}"
            with open(tmp, "w", encoding="utf-8") as f:
                f.write(_multiblock(folder_name, pieces))
                f.flush()
                os.fsync(f.fileno())
            os.chmod(tmp, new_file_mode(path))
            old = _referenced_folders(path)
            folder = parent / folder_name
            # Ctrl-C, SIGTERM and SIGHUP wait until the new output is in place and
            # the old one gone.
            with deferred_signals():
                os.rename(staging, folder)  # not named by any .vtm yet
                staging = None
                os.replace(tmp, path)  # the new output, whole
                tmp = None
                fsync_dir(parent)
                _remove_old_pieces(path, folder_name, old)
    except BaseException:
        if staging is not None:
            shutil.rmtree(staging, ignore_errors=True)
        if tmp is not None:
            tmp.unlink(missing_ok=True)
        # A folder renamed into place but named by no .vtm (the last rename failed).
        if folder is not None and folder.name not in _referenced_folders(path):
            shutil.rmtree(folder, ignore_errors=True)
        raise


def _multiblock(folder_name: str, pieces: list[tuple[str, str]]) -> str:
    lines = [
        '<?xml version="1.0"?>\n',
        (
            '<VTKFile type="vtkMultiBlockDataSet" version="1.0" byte_order="LittleEndian" '
            'header_type="UInt64">\n'
        ),
        "<vtkMultiBlockDataSet>\n",
    ]
    for k, (piece, name) in enumerate(pieces):
        file_attr = _quoteattr(f"{folder_name}/{piece}")
        lines.append(f'<DataSet index="{k}" name={_quoteattr(name)} file={file_attr}/>\n')
    lines += ["</vtkMultiBlockDataSet>\n", "</VTKFile>\n"]
    return "".join(lines)


register("vts", (".vts",), write_vts)
register("vtm", (".vtm",), write_vtm, atomic=False)
