"""What every format shares: the registry, the blocks written, atomic writes.

Each format module registers itself once, at import, with :func:`register`: its name,
its file extensions and its writer. A writer is ``write(path, blocks, *, option=...)``
with its options keyword-only; the registry reads their names from the signature, so
an unknown option is refused before any file is touched.
"""

from __future__ import annotations

import importlib
import inspect
import os
import tempfile
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from .._validate import grid_array
from ..errors import FormatError, InputError, OptionError
from ..grid import SurfaceGrid

__all__ = [
    "Block",
    "Format",
    "FORMATS",
    "register",
    "find_format",
    "check_options",
    "as_blocks",
    "atomic_file",
    "unique_names",
    "format_values",
    "require",
]


class Block(NamedTuple):
    """One structured block to write.

    Attributes
    ----------
    name : str
        The block name (unique among the blocks of one file).
    points : (ni, nj, 3) float64
        The grid points, C-contiguous, finite.
    """

    name: str
    points: np.ndarray


@dataclass(frozen=True)
class Format:
    """A registered file format.

    Attributes
    ----------
    name : str
        What ``write(..., format=name)`` calls it.
    extensions : tuple of str
        Lower-case extensions with the dot, e.g. ``(".x", ".xyz")``.
    writer : callable
        ``writer(path, blocks, **options)``.
    options : tuple of str
        The writer's keyword-only option names.
    atomic : bool
        True: the writer is given a temporary path in the target's directory, which
        is renamed over the target on success. False: the writer writes several files
        and makes its own writes atomic.
    """

    name: str
    extensions: tuple[str, ...]
    writer: Callable[..., None]
    options: tuple[str, ...]
    atomic: bool = True


# The registry: file extension -> format (several extensions may share one format).
FORMATS: dict[str, Format] = {}


def register(
    name: str,
    extensions: Sequence[str],
    writer: Callable[..., None],
    *,
    atomic: bool = True,
) -> Format:
    """Register ``writer`` for ``extensions`` under the format name ``name``."""
    params = inspect.signature(writer).parameters.values()
    options = tuple(p.name for p in params if p.kind is inspect.Parameter.KEYWORD_ONLY)
    fmt = Format(name, tuple(e.lower() for e in extensions), writer, options, atomic)
    for ext in fmt.extensions:
        FORMATS[ext] = fmt
    return fmt


def _known() -> str:
    by_name: dict[str, list[str]] = {}
    for ext, fmt in FORMATS.items():
        by_name.setdefault(fmt.name, []).append(ext)
    return "; ".join(f"{name} ({' '.join(exts)})" for name, exts in sorted(by_name.items()))


def find_format(path: str | os.PathLike, format: str | None = None) -> Format:  # noqa: A002
    """The format named ``format``, or else the one registered for ``path``'s extension.

    Raises
    ------
    FormatError
        For an unknown name or extension, listing the known formats.
    """
    path = Path(path)
    if format is not None:
        key = str(format).lower()
        for fmt in FORMATS.values():
            if key == fmt.name or key in fmt.extensions or "." + key in fmt.extensions:
                return fmt
        raise FormatError(f"unknown format {format!r}; known formats: {_known()}")
    ext = path.suffix.lower()
    if ext not in FORMATS:
        what = f"extension {ext!r}" if ext else "no extension"
        raise FormatError(f"cannot tell the format of {str(path)!r} ({what}); known: {_known()}")
    return FORMATS[ext]


def check_options(fmt: Format, options: dict[str, Any]) -> None:
    """Refuse an option ``fmt``'s writer does not take, naming the allowed ones.

    Raises
    ------
    OptionError
        Naming the unknown options and the format's options.
    """
    unknown = sorted(set(options) - set(fmt.options))
    if unknown:
        allowed = ", ".join(fmt.options) if fmt.options else "none"
        raise OptionError(
            f"{fmt.name} takes no option {', '.join(map(repr, unknown))}; its options: {allowed}"
        )


def require(module: str, what: str) -> Any:
    """Import an optional dependency, or say which format needs it."""
    try:
        return importlib.import_module(module)
    except ImportError:
        raise FormatError(f"writing {what} needs the {module} package: pip install {module}") from None


def unique_names(names: Sequence[str]) -> list[str]:
    """``names`` with repeats made unique by a ``_2``, ``_3``, ... suffix."""
    seen: set[str] = set()
    out = []
    for name in names:
        candidate, k = name, 1
        while candidate in seen:
            k += 1
            candidate = f"{name}_{k}"
        seen.add(candidate)
        out.append(candidate)
    return out


def as_blocks(grids: Any) -> list[Block]:
    """Turn what ``write`` accepts into a list of validated, uniquely named blocks.

    Parameters
    ----------
    grids : SurfaceGrid, (ni, nj, 3) array, or a sequence of them
        Arrays are named ``block1``, ``block2``, ... by position.

    Raises
    ------
    InputError
        For no blocks, a wrong shape, or a NaN / inf, naming the block.
    """
    if isinstance(grids, SurfaceGrid) or isinstance(grids, np.ndarray):
        items = [grids]
    elif isinstance(grids, (list, tuple)):
        items = list(grids)
    else:
        raise InputError(
            "grids must be a SurfaceGrid, an (ni, nj, 3) array or a list of them; "
            f"got {type(grids).__name__}"
        )
    if not items:
        raise InputError("no grids to write: the list is empty")
    names, arrays = [], []
    for k, item in enumerate(items, start=1):
        if isinstance(item, SurfaceGrid):
            name, points = str(item.name), item.points
        else:
            name, points = f"block{k}", item
        arrays.append(grid_array(f"block {k} ({name!r})", points, 3))
        names.append(name)
    return [Block(n, a) for n, a in zip(unique_names(names), arrays)]


def _new_file_mode(path: Path) -> int:
    try:
        return path.stat().st_mode & 0o7777
    except OSError:
        umask = os.umask(0)
        os.umask(umask)
        return 0o666 & ~umask


@contextmanager
def atomic_file(path: Path) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; rename it over ``path`` on success.

    On any exception the temporary file is removed and ``path`` is left as it was.
    """
    path = Path(path)
    fd, tmp_name = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    os.close(fd)
    tmp = Path(tmp_name)
    try:
        yield tmp
        os.chmod(tmp, _new_file_mode(path))
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def format_values(values: np.ndarray, fmt: str, per_line: int) -> Iterator[str]:
    """Format a flat array as text lines of ``per_line`` values each.

    One ``%`` operation formats many lines at once (no Python loop per value); the
    text is yielded in chunks so that memory stays bounded on big grids.
    """
    values = np.asarray(values).ravel()
    line = " ".join([fmt] * per_line) + "\n"
    chunk = per_line * 20000
    full = values.size - values.size % per_line
    for start in range(0, full, chunk):
        part = values[start : min(start + chunk, full)]
        yield (line * (part.size // per_line)) % tuple(part.tolist())
    if full < values.size:
        rest = values[full:]
        yield " ".join([fmt] * rest.size) % tuple(rest.tolist()) + "\n"
