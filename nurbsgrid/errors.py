"""One exception hierarchy for everything nurbsgrid raises on purpose.

Library code raises these and never prints or exits; only the command line turns
them into one line on stderr and an exit status.
"""

from __future__ import annotations

__all__ = [
    "GridError",
    "InputError",
    "OptionError",
    "LimitError",
    "FoldedParameterSpaceError",
    "OffSurfaceError",
    "SmoothingError",
    "SmoothingWarning",
    "SpaceFallbackWarning",
    "OffSurfaceWarning",
    "CADError",
    "FaceError",
    "FoldedGridError",
    "FormatError",
]


class GridError(Exception):
    """Base class of every error nurbsgrid raises on purpose."""


class InputError(GridError, ValueError):
    """An array or argument is malformed: wrong shape, NaN/inf, too few points."""


class LimitError(InputError):
    """A request asks for more than a limit allows (``max_points``): refused before any work."""


class OptionError(InputError):
    """An option has a value that is not one of the allowed ones."""


class FoldedParameterSpaceError(GridError):
    """The background's parameter space folds over itself (a patch is not convex)."""


class FoldedGridError(GridError):
    """The grid made has folded cells; ``cells`` holds their (l, m) indices.

    Attributes
    ----------
    cells : list of (int, int)
        The folded cells (cell (l, m) has corners (l, m) and (l + 1, m + 1)).
    grid : SurfaceGrid or None
        The grid, its folded cells marked, for a caller that wants to look at it.
    """

    def __init__(self, message: str, cells: list[tuple[int, int]] | None = None, grid: object = None) -> None:
        super().__init__(message)
        self.cells = list(cells or [])
        self.grid = grid


class OffSurfaceError(GridError):
    """A grid point lies outside every patch of the background: it is off the surface."""


class SmoothingError(GridError):
    """Elliptic smoothing could not make an unfolded grid (nor keep one)."""


class SmoothingWarning(UserWarning):
    """Elliptic smoothing stopped before its tolerance (iteration bound, stall, divergence)."""


class SpaceFallbackWarning(UserWarning):
    """A face could be gridded only in a milder parameter space than the one asked for
    (``GridOptions.space_fallback``); the message says which face, and why."""


class OffSurfaceWarning(UserWarning):
    """A grid made without ``exact`` lies off its face's exact surface by more than
    :data:`nurbsgrid.mesh.OFF_SURFACE` of the face's size; the message says which
    grid, and how far."""


class CADError(GridError):
    """A CAD file cannot be read: missing, not CAD, empty or corrupt."""


class FaceError(GridError):
    """A CAD face cannot be gridded; the message says which face and why.

    Attributes
    ----------
    face : int or None
        The face's index (0-based, in the order of :func:`nurbsgrid.read_cad`), where known.
    name : str or None
        The face's name, where known.
    reason : str
        Why, without the face's name.
    folded : bool
        Its grid folded (a finer grid may not).
    in_space : bool
        What failed may depend on the parameter space (the space folded, or the grid
        made in it): a milder space may not fail.
    """

    def __init__(self, message: str, *, face: int | None = None, name: str | None = None,
                 folded: bool = False, in_space: bool = False) -> None:
        super().__init__(message)
        self.face = face
        self.name = name
        self.folded = folded
        self.in_space = in_space or folded
        self.reason = message[len(name) + 2:] if name and message.startswith(f"{name}: ") else message

    def __reduce__(self):  # pickled by worker processes: keep the attributes
        return (_face_error, (str(self), self.face, self.name, self.folded, self.in_space))


def _face_error(message: str, face: int | None, name: str | None, folded: bool = False,
                in_space: bool = False) -> FaceError:
    return FaceError(message, face=face, name=name, folded=folded, in_space=in_space)


class FormatError(GridError):
    """A grid file cannot be written or read in the requested format."""
