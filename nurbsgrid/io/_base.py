"""What every format shares: the registry, the blocks written, atomic writes.

Each format module registers itself once, at import, with :func:`register`: its name,
its file extensions and its writer. A writer is ``write(path, blocks, *, option=...)``
with its options keyword-only; the registry reads their names from the signature, so
an unknown option is refused before any file is touched.

Atomic writes. A file is written to a hidden temporary file beside its target, flushed
and fsync'ed, then renamed over the target (and the directory fsync'ed): the target is
at every moment either the old file or the whole new one. A temporary file's name
holds its writer's identity (host, process id and start time)::

    .grid.x.ng-<host>-<pid>-<start>-<random>.tmp

so that the next write to the same target removes the ones a killed writer left
(SIGKILL cannot be caught), and only those: a temporary file of a live writer, or of a
writer on another host, is left alone. While a write runs in the main thread, SIGTERM
and SIGHUP (when their action is the default one, to die) raise an exception instead,
so that the temporary file is removed as for Ctrl-C; then the signal is delivered
again and the process dies of it as it would have.
"""

from __future__ import annotations

import errno
import importlib
import inspect
import os
import re
import secrets
import shutil
import signal
import socket
import threading
import zlib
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
    "temp_path",
    "create_temp",
    "new_file_mode",
    "clean_stale",
    "fsync_file",
    "fsync_dir",
    "directory_lock",
    "terminate_cleanly",
    "deferred_signals",
    "WriteFailure",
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


def new_file_mode(path: Path) -> int:
    """The mode a new ``path`` gets: the old file's, or 0666 less the umask."""
    try:
        return path.stat().st_mode & 0o7777
    except OSError:
        umask = os.umask(0)
        os.umask(umask)
        return 0o666 & ~umask


# --------------------------------------------------------------------------- temporaries

_TAG = "ng"
_NAME_KEEP = 100  # characters of the target's name kept in a temporary's name
_TEMP = re.compile(
    r"\.ng-(?P<host>[0-9a-f]{8})-(?P<pid>[0-9]+)-(?P<start>[0-9]+)-[0-9a-f]{8}\.(?:tmp|d)"
)


def _host() -> str:
    return f"{zlib.crc32(socket.gethostname().encode('utf-8', 'replace')):08x}"


def _start_time(pid: int) -> int | None:
    """The start time of process ``pid`` (clock ticks since boot), or None if unknown."""
    try:
        with open(f"/proc/{pid}/stat", "rb") as f:
            stat_line = f.read()
        # The command name (field 2) is in parentheses and may hold spaces.
        fields = stat_line[stat_line.rindex(b")") + 2 :].split()
        return int(fields[19])  # field 22, starttime
    except (OSError, ValueError, IndexError):
        return None


def _prefix(path: Path) -> str:
    return f".{path.name[:_NAME_KEEP]}.{_TAG}-"


def temp_path(path: Path, suffix: str = ".tmp") -> Path:
    """A new, unused hidden name beside ``path`` carrying this process's identity.

    ``suffix`` is ``".tmp"`` for a file, ``".d"`` for a folder. Nothing is created.
    """
    path = Path(path)
    ident = f"{_host()}-{os.getpid()}-{_start_time(os.getpid()) or 0}"
    while True:
        candidate = path.parent / f"{_prefix(path)}{ident}-{secrets.token_hex(4)}{suffix}"
        if not os.path.lexists(candidate):
            return candidate


def create_temp(path: Path) -> Path:
    """Create an empty temporary file for ``path`` (mode 0600 until renamed).

    Call it inside :func:`deferred_signals`, assigning the result there, so that an
    interruption cannot come between the file's creation and its name being known.
    """
    while True:
        tmp = temp_path(path)
        try:
            fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_CLOEXEC", 0),
                         0o600)
        except FileExistsError:
            continue
        os.close(fd)
        return tmp


def _writer_gone(host: str, pid: int, start: int) -> bool:
    """Whether the process that made a temporary file has ended (False if unsure)."""
    if host != _host():
        return False  # another machine's writer (a shared file system): cannot tell
    if pid == os.getpid():
        return start != (_start_time(pid) or 0)
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return True
    except OSError:
        pass  # it exists (EPERM: another user's process)
    now = _start_time(pid)
    return bool(start) and now is not None and now != start  # the pid was reused


def clean_stale(path: Path) -> list[Path]:
    """Remove the temporary files and folders of ``path`` whose writers are gone.

    Best effort: what cannot be listed or removed is left. Returns what was removed.
    """
    path = Path(path)
    prefix = _prefix(path)
    removed = []
    try:
        entries = list(os.scandir(path.parent))
    except OSError:
        return removed
    for entry in entries:
        if not entry.name.startswith(prefix):
            continue
        match = _TEMP.fullmatch(entry.name, len(prefix) - len(f".{_TAG}-"))
        if match is None:
            continue
        if not _writer_gone(match["host"], int(match["pid"]), int(match["start"])):
            continue
        try:
            if entry.is_dir(follow_symlinks=False):
                shutil.rmtree(entry.path)
            else:
                os.unlink(entry.path)
            removed.append(Path(entry.path))
        except OSError:
            pass
    return removed


# --------------------------------------------------------------------------- durability


def fsync_file(path: Path) -> None:
    """Flush ``path``'s data to the device; an error (EIO, ENOSPC) is raised."""
    fd = os.open(path, os.O_RDONLY | getattr(os, "O_CLOEXEC", 0))
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def fsync_dir(directory: Path) -> None:
    """Flush a directory's entries (a rename) to the device, where the system can."""
    try:
        fd = os.open(directory, os.O_RDONLY | getattr(os, "O_DIRECTORY", 0))
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError as exc:
        if exc.errno not in (errno.EINVAL, errno.ENOTSUP, errno.EBADF, errno.EACCES):
            raise
    finally:
        os.close(fd)


@contextmanager
def directory_lock(directory: Path) -> Iterator[None]:
    """Hold an exclusive ``flock`` on ``directory`` (none where it is not supported).

    The lock goes with the process: a killed holder releases it.
    """
    try:
        import fcntl
    except ImportError:  # not POSIX
        yield
        return
    try:
        fd = os.open(directory, os.O_RDONLY | getattr(os, "O_DIRECTORY", 0))
    except OSError:
        yield
        return
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX)
        except OSError:
            pass
        yield
    finally:
        os.close(fd)


@contextmanager
def atomic_file(path: Path) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; rename it over ``path`` on success.

    The temporary file is fsync'ed before the rename. Stale temporary files of ``path``
    (their writers gone) are removed first. On any exception the temporary file is
    removed and ``path`` is left as it was.
    """
    path = Path(path)
    clean_stale(path)
    tmp: Path | None = None
    try:
        with deferred_signals():  # made and known, or not made
            tmp = create_temp(path)
        yield tmp
        fsync_file(tmp)
        os.chmod(tmp, new_file_mode(path))
        os.replace(tmp, path)
    except BaseException:
        try:
            if tmp is not None:
                tmp.unlink(missing_ok=True)
        except OSError:
            pass
        raise
    fsync_dir(path.parent)


# --------------------------------------------------------------------------- signals


class WriteFailure(Exception):
    """A writer could not write its file for a reason other than an OSError (HDF5).

    :func:`nurbsgrid.io.write` turns it into a FormatError naming the target file.
    """


class Terminated(BaseException):
    """Raised in place of a SIGTERM or SIGHUP during a write; see :func:`terminate_cleanly`."""

    def __init__(self, signum: int) -> None:
        super().__init__(f"terminated by signal {signum}")
        self.signum = signum


_CAUGHT = tuple(getattr(signal, name) for name in ("SIGTERM", "SIGHUP") if hasattr(signal, name))


_DEFERRED = tuple(getattr(signal, name) for name in ("SIGINT", "SIGTERM", "SIGHUP")
                  if hasattr(signal, name))


@contextmanager
def deferred_signals() -> Iterator[None]:
    """Hold SIGINT, SIGTERM and SIGHUP back for a few steps that must not be split
    (renames that commit a write and the clean-up after them); they are delivered
    when the block ends. Only in the main thread, where Python handles signals."""
    main = threading.current_thread() is threading.main_thread()
    if not hasattr(signal, "pthread_sigmask") or not main:
        yield
        return
    old = signal.pthread_sigmask(signal.SIG_BLOCK, _DEFERRED)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)


@contextmanager
def terminate_cleanly() -> Iterator[None]:
    """Make SIGTERM and SIGHUP clean up like Ctrl-C for the duration of a write.

    Only in the main thread (where Python runs signal handlers) and only for signals
    whose action is the default one: a signal the program ignores or handles itself
    is left to it. The handler raises :class:`Terminated`, which unwinds the write
    (removing its temporary files); then the default action is restored and the
    signal sent again, so the process ends as the signal would have ended it.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    state = {"active": True}

    def handler(signum: int, frame: Any) -> None:
        if state["active"]:
            state["active"] = False  # a second signal while unwinding: die at once
            raise Terminated(signum)
        signal.signal(signum, signal.SIG_DFL)
        os.kill(os.getpid(), signum)

    installed = []
    for signum in _CAUGHT:
        try:
            if signal.getsignal(signum) is signal.SIG_DFL:
                signal.signal(signum, handler)
                installed.append(signum)
        except (ValueError, OSError):
            pass

    def restore() -> None:
        for signum in installed:
            signal.signal(signum, signal.SIG_DFL)

    try:
        yield
    except Terminated as exc:
        restore()
        os.kill(os.getpid(), exc.signum)
        raise SystemExit(128 + exc.signum) from None  # the signal was blocked
    finally:
        state["active"] = False
        restore()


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
