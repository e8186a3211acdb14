"""One exception hierarchy for everything nurbsgrid raises on purpose.

Library code raises these and never prints or exits; only the command line turns
them into one line on stderr and an exit status.
"""

from __future__ import annotations

__all__ = [
    "GridError",
    "InputError",
    "OptionError",
    "FoldedParameterSpaceError",
    "OffSurfaceError",
    "CADError",
    "FaceError",
    "FormatError",
]


class GridError(Exception):
    """Base class of every error nurbsgrid raises on purpose."""


class InputError(GridError, ValueError):
    """An array or argument is malformed: wrong shape, NaN/inf, too few points."""


class OptionError(InputError):
    """An option has a value that is not one of the allowed ones."""


class FoldedParameterSpaceError(GridError):
    """The background's parameter space folds over itself (a patch is not convex)."""


class OffSurfaceError(GridError):
    """A grid point lies outside every patch of the background: it is off the surface."""


class CADError(GridError):
    """A CAD file cannot be read: missing, not CAD, empty or corrupt."""


class FaceError(GridError):
    """A CAD face cannot be gridded; the message says which face and why."""


class FormatError(GridError):
    """A grid file cannot be written or read in the requested format."""
