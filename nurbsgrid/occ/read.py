"""Read the faces of a STEP, IGES or BREP file.

The geometry keeps the file's own length unit: a model written in feet comes back in
feet (OpenCASCADE's readers convert to millimetres unless told otherwise), and
:attr:`CADModel.unit` says which unit that is.

Corrupt files must not take the process down with them. OpenCASCADE's STEP and IGES
transfers crash (SIGSEGV) or loop on some: reals that overflow (``1.E999``) or come
close (``1.E308``, ``1.E200``), and in IGES even reals of ``1.E30`` where the model
is a few metres across; its BREP reader loops on a NaN or a ``1e+30`` in the wrong
place. Two guards, both ending as :class:`~nurbsgrid.errors.CADError`:

- a scan of the file's bytes for reals of magnitude 1e100 or more (OpenCASCADE's
  infinity, ``Precision::Infinite()``, is 2e100: no model has such coordinates,
  parameters or weights), naming the line and the entity; it costs a
  translation of the bytes and plain finds (about 55 ms for 10 MB);
- files are read in a forked child process (where ``os.fork`` exists), which hands
  the shape back in OpenCASCADE's binary BREP format (exact: every double is kept
  bit for bit) with the unit and the face names; a child that dies or runs out of
  time is a corrupt file.

BREP text holding ``nan`` or ``inf`` is refused as well (OpenCASCADE never writes
them; its reader loops on a NaN).
"""

from __future__ import annotations

import contextlib
import ctypes
import json
import math
import os
import re
import select
import signal
import sys
import tempfile
import time
from collections.abc import Iterable, Iterator
from pathlib import Path
from typing import TYPE_CHECKING, Any

from OCP.BinTools import BinTools
from OCP.BRep import BRep_Builder
from OCP.BRepTools import BRepTools
from OCP.IFSelect import IFSelect_RetDone
from OCP.IGESControl import IGESControl_Reader
from OCP.Message import Message, Message_Gravity
from OCP.STEPConstruct import STEPConstruct_UnitContext
from OCP.STEPControl import STEPControl_Reader
from OCP.StepData import StepData_Factors
from OCP.StepShape import StepShape_FaceSurface, StepShape_GeometricSet
from OCP.TopAbs import TopAbs_FACE
from OCP.TopExp import TopExp
from OCP.TopoDS import TopoDS, TopoDS_Shape
from OCP.TopTools import TopTools_IndexedMapOfShape

from ..errors import CADError

if TYPE_CHECKING:
    import cadquery as cq

__all__ = ["CADModel", "read_cad", "FORMATS", "UNITS"]

#: File extensions (lower case) and the format each is read as.
FORMATS = {".step": "step", ".stp": "step", ".igs": "iges", ".iges": "iges", ".brep": "brep", ".brp": "brep"}

#: Length units by name, in millimetres.
UNITS = {
    "um": 1e-3,
    "mil": 0.0254,
    "mm": 1.0,
    "cm": 10.0,
    "inch": 25.4,
    "foot": 304.8,
    "yard": 914.4,
    "m": 1000.0,
    "km": 1e6,
    "mile": 1609344.0,
}


class CADModel(list):
    """The faces of a CAD file: a list of cadquery ``Face``, in a stable order.

    Face ``k`` is the k-th distinct face met by ``TopExp_Explorer`` over the whole
    shape the file holds (``TopExp.MapShapes_s`` order), so indices are stable from
    one read to the next.

    cadquery (about 2 s to import) is imported when the list is first used as a
    list (indexed, iterated, compared, ...): the faces become cadquery ``Face``
    objects then. :attr:`occ_faces` and :attr:`occ_shape` give the OpenCASCADE
    objects without importing cadquery (what the meshing path uses); ``len()``
    does not import it either.

    Attributes
    ----------
    path : pathlib.Path
        The file read.
    unit : str or None
        The length unit of the coordinates, a key of :data:`UNITS` (e.g. ``"mm"``,
        ``"inch"``, ``"foot"``), or ``"<factor> mm"`` for an unnamed one; None for
        BREP files, which carry no unit.
    names : list of str
        One name per face: the name the file gives the face's entity where it has
        one, else ``f"face{k}"``; unique within the model.
    shape : cadquery.Shape
        Everything the file holds, as one shape.
    occ_faces : tuple of OCP.TopoDS.TopoDS_Face
        The faces as read (``model[k].wrapped is model.occ_faces[k]`` holds for the
        faces read), without cadquery.
    occ_shape : OCP.TopoDS.TopoDS_Shape
        :attr:`shape` without cadquery.
    unread : int or None
        Faces of a STEP file (face entities, bare surfaces) that OpenCASCADE could
        not transfer (corrupt ones): they are not in the list, and the list's
        indices skip them. 0 when all were read (or when faces are shared between
        instances); None for IGES and BREP files, which are not counted.
    lost : tuple of str
        Entities of the file that failed to load, ``"entity N: why"`` (read without
        ``strict``): what the faces read may be missing.
    """

    def __init__(
        self,
        faces: Iterable[Any],
        *,
        path: Path,
        unit: str | None,
        names: list[str],
        shape: Any,
        unread: int | None = None,
        lost: tuple[str, ...] = (),
    ) -> None:
        faces = list(faces)
        # cadquery Faces (or TopoDS_Face): the list holds them unwrapped until used
        self.occ_faces = tuple(getattr(f, "wrapped", f) for f in faces)
        self._cq = all(_is_cq(f) for f in faces) and bool(faces)
        super().__init__(faces if self._cq else self.occ_faces)
        if len(names) != len(self):
            raise ValueError(f"{len(names)} names for {len(self)} faces")
        self.path = path
        self.unit = unit
        self.names = names
        self.occ_shape = getattr(shape, "wrapped", shape)
        self._shape = shape if _is_cq(shape) else None
        self.unread = unread
        self.lost = tuple(lost)

    @property
    def shape(self) -> cq.Shape:
        if self._shape is None:
            import cadquery as cq

            self._shape = cq.Shape.cast(self.occ_shape)
        return self._shape

    @shape.setter
    def shape(self, value: Any) -> None:
        self.occ_shape = getattr(value, "wrapped", value)
        self._shape = value if _is_cq(value) else None

    def _wrap(self) -> None:
        """The faces as cadquery Faces, from now on (imports cadquery)."""
        if self._cq:
            return
        import cadquery as cq

        faces = [f if isinstance(f, cq.Shape) else cq.Face(f) for f in list.__iter__(self)]
        list.__setitem__(self, slice(None), faces)
        self._cq = True

    def __reduce_ex__(self, protocol: Any) -> Any:
        # cadquery Faces and Shapes pickle (as binary BRep); OCP's own objects do not
        self._wrap()
        return (_model, (list(self), self.path, self.unit, self.names, self.shape, self.unread, self.lost))

    def __repr__(self) -> str:
        unread = f", {self.unread} unread" if self.unread else ""
        return f"CADModel({str(self.path)!r}, {len(self)} faces{unread}, unit={self.unit!r})"


def _model(
    faces: list, path: Path, unit: str | None, names: list[str], shape: Any, unread: int | None, lost: tuple = ()
) -> CADModel:
    return CADModel(faces, path=path, unit=unit, names=names, shape=shape, unread=unread, lost=lost)


def _is_cq(obj: Any) -> bool:
    """A cadquery Shape (without importing cadquery when it is not imported yet)."""
    cq = sys.modules.get("cadquery")
    return cq is not None and isinstance(obj, cq.Shape)


def _wrapping(name: str):
    method = getattr(list, name)

    def wrapped(self, *args, **kwargs):
        self._wrap()
        for other in args:
            if isinstance(other, CADModel):  # compared or added item by item, in C
                other._wrap()
        return method(self, *args, **kwargs)

    wrapped.__name__ = name
    wrapped.__doc__ = method.__doc__
    return wrapped


# Every list operation that hands out, takes or compares faces wraps them first.
for _name in ("__getitem__", "__iter__", "__reversed__", "__contains__", "__eq__", "__ne__", "__lt__",
              "__le__", "__gt__", "__ge__", "__add__", "__iadd__", "__mul__", "__rmul__", "__imul__",
              "__setitem__", "__delitem__", "append", "extend", "insert", "pop",
              "remove", "index", "count", "copy", "sort", "reverse", "clear"):  # fmt: skip
    setattr(CADModel, _name, _wrapping(_name))
del _name
CADModel.__hash__ = None  # type: ignore[assignment]  (a list: unhashable, as before)


def read_cad(
    path: str | os.PathLike, *, isolated: bool = True, timeout: float | None = None, strict: bool = False
) -> CADModel:
    """Read the faces of a STEP (.step, .stp), IGES (.igs, .iges) or BREP file.

    Parameters
    ----------
    path : str or path-like
        The file; its extension (any case) chooses the reader.
    isolated : bool
        Read the file in a forked child process, so that a file that crashes or
        hangs OpenCASCADE's reader ends as a :class:`CADError` (where ``os.fork``
        exists; elsewhere, and with False, in this process).
    timeout : float, optional
        Seconds the child may take (default 60 s plus 60 s per MB of file).
    strict : bool
        Refuse a STEP or IGES file in which some entities fail to load. By default
        the faces the reader still makes are read, and ``model.lost`` names the
        entities that were lost (``"entity N: why"``), for the caller to warn about.

    Returns
    -------
    CADModel
        A list of cadquery ``Face`` (each ``face.wrapped`` is the ``TopoDS_Face``)
        with ``.path``, ``.unit``, ``.names`` and ``.shape``. Coordinates are in the
        file's own length unit.

    Raises
    ------
    CADError
        The file is missing, has an unknown extension, is not a file of its format,
        is truncated or corrupt (a real of magnitude 1e100 or more, a reader that
        crashes or does not finish), or holds no faces. The message names the file.

    Notes
    -----
    STEP files of bare, untrimmed surfaces (as OpenVSP writes them) read as faces
    bounded by the surfaces' natural bounds. OpenCASCADE's reader messages are kept
    off standard output while reading.
    """
    path = Path(path)
    if not path.exists():
        raise CADError(f"{path}: no such file")
    if not path.is_file():
        raise CADError(f"{path}: not a file")
    fmt = FORMATS.get(path.suffix.lower())
    if fmt is None:
        known = ", ".join(sorted(FORMATS))
        raise CADError(f"{path}: unknown CAD file extension {path.suffix!r}; expected one of {known}")
    if path.stat().st_size == 0:
        raise CADError(f"{path}: empty file")
    _check_reals(path, fmt)
    if isolated and hasattr(os, "fork"):
        shape, unit, face_names, unread, lost = _read_in_child(path, fmt, timeout, strict)
        faces = _face_map(shape)
        if len(faces) != len(face_names):  # pragma: no cover - the binary format is exact
            raise CADError(f"{path}: {len(face_names)} faces read, {len(faces)} handed back by the reader process")
    else:
        shape, unit, faces, face_names, unread, lost = _read_here(path, fmt, strict)
    # cadquery is imported when the faces are first used as a list (see CADModel)
    return CADModel(faces, path=path, unit=unit, names=face_names, shape=shape, unread=unread, lost=tuple(lost))


def _read_here(path: Path, fmt: str, strict: bool = False):
    """Read in this process: (shape, unit, faces, names, unread, lost)."""
    lost: list[str] = []
    with _quiet() as output:
        try:
            if fmt == "step":
                shape, unit, names, expected, lost = _read_step(path, strict)
            elif fmt == "iges":
                (shape, unit, names, lost), expected = _read_iges(path, strict), None
            else:
                shape, unit, names, expected = _read_brep(path), None, _no_names, None
        except CADError as exc:
            error = exc
        else:
            error = None
    if error is not None:
        detail = _first_error(output.text)
        raise CADError(f"{error}: {detail}" if detail else str(error)) from None
    faces = _face_map(shape)
    if not faces:
        if lost:
            plural = "entity" if len(lost) == 1 else "entities"
            raise CADError(f"{path}: the file is corrupt: {len(lost)} {plural} could not be read ({lost[0]}), "
                           "and no face was")  # fmt: skip
        raise CADError(f"{path}: the file holds no faces")
    unread = None if expected is None else max(expected - len(faces), 0)
    return shape, unit, faces, _unique_names([names(f) for f in faces]), unread, lost


# -- the reader's process -----------------------------------------------------------

# Time a reader child may take: seconds, plus seconds per MB of file.
_TIMEOUT = (60.0, 60.0)


def _read_in_child(path: Path, fmt: str, timeout: float | None, strict: bool):
    """Read in a forked child: (shape, unit, names, unread, lost), the shape through binary BREP.

    The child reads as :func:`_read_here` does, writes the shape with ``BinTools``
    (every double bit for bit) and the rest as JSON into a temporary folder, and
    leaves with ``os._exit``; its reader messages go to its own redirected streams.
    """
    kind = fmt.upper()
    if timeout is None:
        timeout = _TIMEOUT[0] + _TIMEOUT[1] * path.stat().st_size / 1e6
    with tempfile.TemporaryDirectory(prefix="nurbsgrid-read-") as tmp:
        brep, meta = Path(tmp) / "shape.bin", Path(tmp) / "meta.json"
        for stream in (sys.stdout, sys.stderr):
            with contextlib.suppress(Exception):
                stream.flush()
        # the child holds the pipe's write end until it exits: the end of the pipe wakes
        # the wait (polling alone would sleep up to its pause past the child's exit)
        exited, holding = os.pipe()
        pid = os.fork()
        if pid == 0:  # pragma: no cover - the child (coverage does not follow it)
            os.close(exited)
            code = 1
            try:
                try:
                    shape, unit, _, names, unread, lost = _read_here(path, fmt, strict)
                    BinTools.Write_s(shape, str(brep))
                    meta.write_text(json.dumps({"unit": unit, "names": names, "unread": unread, "lost": lost}))
                except CADError as exc:
                    meta.write_text(json.dumps({"error": str(exc)}))
                except Exception as exc:
                    meta.write_text(json.dumps({"error": f"{path}: the {kind} reader failed ({type(exc).__name__}: {exc})"}))
                code = 0
            finally:
                os._exit(code)
        os.close(holding)
        try:
            status = _wait(pid, timeout, exited)
        finally:
            os.close(exited)
        if status is None:
            raise CADError(
                f"{path}: OpenCASCADE's {kind} reader did not finish in {timeout:.0f} s: the file is "
                "corrupt (or give read_cad a longer timeout=)"
            )
        if os.WIFSIGNALED(status):
            sig = os.WTERMSIG(status)
            try:
                name = signal.Signals(sig).name
            except ValueError:
                name = f"signal {sig}"
            raise CADError(f"{path}: OpenCASCADE's {kind} reader crashed on this file ({name}): it is corrupt")
        try:
            result = json.loads(meta.read_text())
        except (OSError, ValueError):
            result = None
        if os.WEXITSTATUS(status) != 0 or not isinstance(result, dict):
            raise CADError(f"{path}: the {kind} reader's process failed (exit status {os.WEXITSTATUS(status)})")
        if "error" in result:
            raise CADError(result["error"])
        shape = TopoDS_Shape()
        try:
            BinTools.Read_s(shape, str(brep))
        except Exception as exc:  # the reader made geometry its own checks refuse (knots too close)
            why = " ".join(_ADDRESS.sub("", str(exc)).split())
            raise CADError(
                f"{path}: the {kind} file is corrupt: OpenCASCADE refuses the shape its reader made ({why})"
            ) from None
    return shape, result["unit"], list(result["names"]), result["unread"], list(result["lost"])


_ADDRESS = re.compile(r"\s0x[0-9a-fA-F]+")


def _wait(pid: int, timeout: float, exited: int) -> int | None:
    """The child's wait status, or None after killing it at the timeout. ``exited``: the
    read end of a pipe whose write end only the child holds (it ends when the child
    does; a child forked meanwhile by another thread may hold it too, so the child's
    status is also checked every 50 ms)."""
    deadline = time.monotonic() + timeout
    try:
        while True:
            done, status = os.waitpid(pid, os.WNOHANG)
            if done:
                return status
            left = deadline - time.monotonic()
            if left <= 0:
                break
            if select.select([exited], [], [], min(left, 0.05))[0]:
                return os.waitpid(pid, 0)[1]
    except BaseException:  # Ctrl-C while waiting: take the child along
        _kill(pid)
        raise
    _kill(pid)
    return None


def _kill(pid: int) -> None:
    with contextlib.suppress(OSError):
        os.kill(pid, signal.SIGKILL)
    with contextlib.suppress(OSError):
        os.waitpid(pid, 0)


# -- reals too large for OpenCASCADE ---------------------------------------------------

# Reals of this magnitude or more are refused (OpenCASCADE's infinity is 2e100).
_HUGE = 1e100
# Bytes mapped so that plain finds spot what may be a large real: every digit becomes
# "0", every exponent letter (STEP writes E, IGES E or D) "E". A real >= 1e100 has a
# positive exponent of two or more digits ("E00", "E+00") or 100 digits ("0" * 100).
_SPOT = bytes.maketrans(b"0123456789eEdD", b"0000000000EEEE")
_SPOTS = (b"E00", b"E+00")
_NUMBER_BYTES = frozenset(b"0123456789.+-")
_ENTITY = re.compile(rb"\s*(#\d+)\s*=")
_NEWLINE = b"\n"
_NOT_FINITE = re.compile(rb"(?i)(?<![\w.])[-+]?(?:nan|inf(?:inity)?)(?![\w.])")
_NUMBER = re.compile(rb"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eEdD][-+]?\d+)?$")


def _check_reals(path: Path, fmt: str) -> None:
    """Raise CADError at the first real of magnitude >= 1e100 (or one that overflows).

    Only numbers count: not digits inside names, strings, STEP's header, or IGES
    columns that are not parameter data (sequence numbers such as ``1D0000999``).
    Plain ``bytes.find`` over a translated copy does the scan: about 5 ms per MB.
    """
    with open(path, "rb") as f:
        data = f.read()
    start = max(data.find(b"DATA;"), 0) if fmt == "step" else 0
    spot = data.translate(_SPOT)
    for pattern in _SPOTS:
        at = spot.find(pattern, start)
        while at >= 0:
            end = at + len(pattern)
            while end < len(data) and spot[end] == 48:  # the exponent's other digits
                end += 1
            first = at
            while first > 0 and data[first - 1] in _NUMBER_BYTES:
                first -= 1
            if first < at and not (first > 0 and (chr(data[first - 1]).isalnum() or data[first - 1] in b"_#$")):
                _check_number(path, fmt, data, first, end)  # digits before it, not in a name
            at = spot.find(pattern, end)
    if fmt == "brep":
        bad = _NOT_FINITE.search(data)
        if bad:
            line = data.count(_NEWLINE, 0, bad.start()) + 1
            raise CADError(f"{path}: line {line}: {bad.group().decode()} where a number should be: the file is corrupt")
    at = spot.find(b"0" * 100, start)
    while at >= 0:
        end = at
        while end < len(data) and spot[end] == 48:
            end += 1
        if at == 0 or data[at - 1] not in b".0123456789" and not chr(data[at - 1]).isalpha():
            _check_number(path, fmt, data, at, end)
        at = spot.find(b"0" * 100, end)


def _check_number(path: Path, fmt: str, data: bytes, first: int, end: int) -> None:
    number = _NUMBER.search(data[first:end])
    if number is None:
        return
    token = number.group()
    first = end - len(token)
    value = float(token.replace(b"D", b"E").replace(b"d", b"e"))
    if abs(value) < _HUGE:
        return
    line_start = data.rfind(_NEWLINE, 0, first) + 1
    column = first - line_start
    if fmt == "iges":
        record = data[line_start + 72 : line_start + 73]
        if not (record == b"P" and column < 64 or record == b"G" and column < 72):
            return  # a directory entry, a sequence number, a pointer
    else:
        if data.count(b"'", line_start, first) % 2:
            return  # inside a string
    where = f"line {data.count(_NEWLINE, 0, first) + 1}"
    if fmt == "step":
        entity = _ENTITY.match(data, data.rfind(b";", 0, first) + 1)
        if entity:
            where += f", entity {entity.group(1).decode()}"
    text = token.decode("ascii", "replace")
    text = text if len(text) <= 24 else f"{text[:12]}...{text[-8:]} ({len(text)} characters)"
    size = "overflows a double" if math.isinf(value) else "is beyond 1e100, OpenCASCADE's infinity"
    raise CADError(f"{path}: {where}: the real {text} {size}: the file is corrupt")


# -- readers ------------------------------------------------------------------------


def _read_step(path: Path, strict: bool):
    reader = STEPControl_Reader()
    status = _read_file(reader, path, "STEP")
    if status != IFSelect_RetDone:
        raise CADError(f"{path}: not a readable STEP file ({_status(status)})")
    model = reader.StepModel()
    if model is None or model.NbEntities() == 0:
        raise CADError(f"{path}: empty STEP file: no entities")
    lost = _check_load(reader, path, "STEP", strict)
    if reader.NbRootsForTransfer() == 0:
        raise CADError(f"{path}: the STEP file holds no shapes to transfer")
    factor = _step_length_factor(model)
    if factor is not None:
        # Transfer in the file's own unit rather than converting to millimetres.
        reader.SetSystemLengthUnit(factor)
    _transfer(reader, path, "STEP")
    shape = reader.OneShape()

    def name(face) -> str | None:
        # through the reader: it must outlive its transfer results
        entity = _entity(reader.WS().TransferReader(), face)
        if entity is None or not hasattr(entity, "Name"):
            return None
        value = entity.Name()
        return None if value is None else value.ToCString()

    return shape, _unit_name(1.0 if factor is None else factor), name, _step_faces(model), lost


def _read_iges(path: Path, strict: bool):
    _check_iges_text(path)
    reader = IGESControl_Reader()
    status = _read_file(reader, path, "IGES")
    if status != IFSelect_RetDone:
        raise CADError(f"{path}: not a readable IGES file ({_status(status)})")
    model = reader.IGESModel()
    if model is None or model.NbEntities() == 0:
        raise CADError(f"{path}: not an IGES file, or an empty one: no entities")
    lost = _check_load(reader, path, "IGES", strict)
    if reader.NbRootsForTransfer() == 0:
        raise CADError(f"{path}: the IGES file holds no shapes to transfer")
    section = model.GlobalSection()
    factor = float(section.UnitValue())
    if math.isfinite(factor) and factor > 0:
        # The reader scales by UnitValue / CascadeUnit: equal, it keeps the file's unit.
        section.SetCascadeUnit(factor)
        model.SetGlobalSection(section)
    else:
        factor = float(section.CascadeUnit())
    _transfer(reader, path, "IGES")
    shape = reader.OneShape()

    def name(face) -> str | None:
        # through the reader: it must outlive its transfer results
        entity = _entity(reader.WS().TransferReader(), face)
        if entity is None or not entity.HasName():
            return None
        return entity.NameValue().ToCString()

    return shape, _unit_name(factor), name, lost


def _read_brep(path: Path) -> TopoDS_Shape:
    _check_brep_text(path)
    shape = TopoDS_Shape()
    try:
        ok = BRepTools.Read_s(shape, str(path), BRep_Builder())
    except Exception as exc:  # OCP turns Standard_Failure into Python exceptions
        raise CADError(f"{path}: not a readable BREP file ({exc})") from None
    if not ok or shape.IsNull():
        raise CADError(f"{path}: not a readable BREP file")
    return shape


def _read_file(reader, path: Path, kind: str):
    try:
        return reader.ReadFile(str(path))
    except Exception as exc:
        raise CADError(f"{path}: not a readable {kind} file ({exc})") from None


def _transfer(reader, path: Path, kind: str) -> None:
    try:
        reader.TransferRoots()
    except Exception as exc:
        raise CADError(f"{path}: the {kind} file is corrupt: transfer failed ({exc})") from None
    if reader.NbShapes() == 0:
        raise CADError(f"{path}: the {kind} file is corrupt or empty: no shape could be transferred")


def _check_load(reader, path: Path, kind: str, strict: bool) -> list[str]:
    """The entities of the file that failed to load, each ``"entity N: why"``.

    With ``strict`` a file with any is refused (CADError); otherwise the faces the
    reader still makes are kept and the caller reports what was lost.
    """
    checks = reader.WS().ModelCheckList(False)
    lost = []
    checks.Start()
    while checks.More():
        check = checks.Value()
        if check.HasFailed():
            lost.append(f"entity {checks.Number()}: {check.Fail(1, True).ToCString()}")
        checks.Next()
    if lost and strict:
        plural = "entity" if len(lost) == 1 else "entities"
        raise CADError(f"{path}: the {kind} file is corrupt: {len(lost)} {plural} could not be read ({lost[0]})")
    return lost


def _check_iges_text(path: Path) -> None:
    """Refuse IGES text without its Terminate line: the reader keeps what it can of a truncated one."""
    start = max(0, path.stat().st_size - 400)
    with open(path, "rb") as f:
        f.seek(start)
        lines = f.read().splitlines()[1 if start else 0 :]  # the first may be a partial line
    lines = [line.rstrip(b"\r") for line in lines if line.strip()]
    records = {line[72] for line in lines if len(line) >= 73}
    if not records or not records <= set(b"SGDPT"):
        raise CADError(f"{path}: not a fixed-format IGES file (no 80-column records)")
    if lines[-1][72:73] != b"T":
        raise CADError(f"{path}: the IGES file is truncated (no Terminate section)")


_BREP_ROOT = re.compile(rb"^[+\-]\d+\s+\d+\s*$")


def _check_brep_text(path: Path) -> None:
    """Refuse BREP text that is not complete: OpenCASCADE can loop forever on a truncated one."""
    with open(path, "rb") as f:
        data = f.read()
    if b"CASCADE Topology V" not in data[:400]:
        raise CADError(f"{path}: not a BREP file (no 'CASCADE Topology' header)")
    lines = [line for line in data[-400:].splitlines() if line.strip()]
    if b"\nTShapes " not in data or not lines or not _BREP_ROOT.match(lines[-1]):
        raise CADError(f"{path}: the BREP file is truncated (it does not end with its shape)")


def _status(status) -> str:
    return str(status).rsplit(".", 1)[-1].replace("IFSelect_Ret", "status ")


def _step_faces(model) -> int:
    """The faces a STEP model describes: face entities, and bare surfaces of geometric sets."""
    count = 0
    for i in range(1, model.NbEntities() + 1):
        entity = model.Value(i)
        if isinstance(entity, StepShape_FaceSurface):  # ADVANCED_FACE too
            count += 1
        elif isinstance(entity, StepShape_GeometricSet):
            for k in range(1, entity.NbElements() + 1):
                count += entity.ElementsValue(k).Surface() is not None
    return count


# -- units --------------------------------------------------------------------------


def _step_length_factor(model) -> float | None:
    """The file's length unit in millimetres, when all its contexts agree on one."""
    factors = set()
    for i in range(1, model.NbEntities() + 1):
        entity = model.Value(i)
        context = getattr(entity, "GlobalUnitAssignedContext", None)
        if context is None:
            continue
        context = context() if callable(context) else None
        if context is None:
            continue
        units = STEPConstruct_UnitContext()
        if units.ComputeFactors(context, StepData_Factors()) == 0 and units.LengthDone():
            factors.add(round(float(units.LengthFactor()), 12))
    if len(factors) != 1:
        return None  # none, or several: let OpenCASCADE convert all to millimetres
    factor = factors.pop()
    return factor if math.isfinite(factor) and factor > 0 else None


def _unit_name(factor: float) -> str:
    for name, mm in UNITS.items():
        if math.isclose(factor, mm, rel_tol=1e-9):
            return name
    return f"{factor:g} mm"


# -- faces and names ----------------------------------------------------------------


def _face_map(shape: TopoDS_Shape) -> list:
    if shape is None or shape.IsNull():
        return []
    faces = TopTools_IndexedMapOfShape()
    TopExp.MapShapes_s(shape, TopAbs_FACE, faces)
    return [TopoDS.Face_s(faces.FindKey(i)) for i in range(1, faces.Extent() + 1)]


def _entity(transfer, face):
    # Mode 1 matches the face itself; -1 also finds faces the reader re-located.
    for mode in (1, -1):
        entity = transfer.EntityFromShapeResult(face, mode)
        if entity is not None:
            return entity
    return None


def _no_names(face) -> None:
    return None


def _unique_names(found: list[str | None]) -> list[str]:
    names = []
    for k, name in enumerate(found):
        name = (name or "").strip()
        if not name or name.upper() in ("NONE", "$"):
            name = f"face{k}"
        names.append(name)
    counts: dict[str, int] = {}
    for name in names:
        counts[name] = counts.get(name, 0) + 1
    return [f"{name}_{k}" if counts[name] > 1 else name for k, name in enumerate(names)]


class _Output:
    text = ""


@contextlib.contextmanager
def _quiet() -> Iterator[_Output]:
    """Keep OpenCASCADE's messages off standard output and error; keep them for errors.

    Library code never prints, and OpenCASCADE's parsers write to the C++ streams
    directly: file descriptors 1 and 2 point to a temporary file while reading.
    """
    output = _Output()
    printers = list(Message.DefaultMessenger_s().Printers())
    levels = [p.GetTraceLevel() for p in printers]
    for p in printers:
        p.SetTraceLevel(Message_Gravity.Message_Fail)
    for stream in (sys.stdout, sys.stderr):
        with contextlib.suppress(Exception):
            stream.flush()
    saved = []
    with tempfile.TemporaryFile() as sink:
        try:
            try:
                saved = [os.dup(1), os.dup(2)]
                os.dup2(sink.fileno(), 1)
                os.dup2(sink.fileno(), 2)
            except OSError:
                saved = []  # no file descriptors to redirect (an embedded interpreter)
            yield output
        finally:
            if saved:
                _flush_c_streams()
                os.dup2(saved[0], 1)
                os.dup2(saved[1], 2)
                for fd in saved:
                    os.close(fd)
            for p, level in zip(printers, levels):
                p.SetTraceLevel(level)
            sink.seek(0)
            output.text = sink.read().decode("utf-8", "replace")


def _flush_c_streams() -> None:
    with contextlib.suppress(Exception):
        ctypes.CDLL(None).fflush(None)


_ANSI = re.compile(r"\x1b\[[0-9;]*m")


def _first_error(text: str) -> str:
    """The first error line OpenCASCADE wrote, without colours and asterisks."""
    for line in _ANSI.sub("", text).splitlines():
        if "ERR" in line or "rror" in line:
            return line.strip(" *").replace("ERR StepFile : ", "").strip()
    return ""
