"""cadquery plugin: ``import nurbsgrid.plugin`` adds ``Workplane.surfaceGrid``.

cadquery's plugin convention: a plain function attached to ``cq.Workplane``, working
on the objects on the stack (``self.vals()``)::

    import cadquery as cq
    import nurbsgrid.plugin

    grids = cq.Workplane().box(2, 1, 1).faces(">Z").surfaceGrid(shape=(21, 11))
"""

from __future__ import annotations

import warnings
from typing import Any

import cadquery as cq

from . import _validate
from .errors import InputError, OffSurfaceWarning, SmoothingWarning, SpaceFallbackWarning
from .grid import SurfaceGrid
from .mesh import grid_faces, grid_options, off_surface_note
from .options import GridOptions
from .pipeline import smoothing_shortfall

__all__ = ["surfaceGrid"]


def surfaceGrid(
    self: cq.Workplane,
    shape: tuple[int, int] = (41, 41),
    *,
    background: tuple[int, int] = (101, 101),
    skip: bool = False,
    options: GridOptions | None = None,
    **generate_options: Any,
) -> list[SurfaceGrid]:
    """Structured surface grids on the selected faces.

    Parameters
    ----------
    shape : (nl, nm) int
        Points of each grid along i and j.
    background : (ni, nj) int
        Samples of each face's background grid.
    skip : bool
        Leave out the faces that cannot be gridded instead of raising.
        A face gridded only in a milder parameter space than the one asked for
        (``GridOptions.space_fallback``) is kept, with a
        :class:`~nurbsgrid.errors.SpaceFallbackWarning` that says why; a grid whose
        smoothing stopped short of its tolerance, with a
        :class:`~nurbsgrid.errors.SmoothingWarning` naming it.
    options : GridOptions, optional
        The grid options as one value; keyword options override its fields.
    **generate_options
        Keyword options of :func:`nurbsgrid.generate`.

    Returns
    -------
    list of SurfaceGrid
        One grid per face, in the order of the stack; the faces of a selected solid,
        shell or compound in its own order. Grids are named ``face0``, ``face1``, ...
        after their position among the faces gridded.

    Raises
    ------
    InputError
        Nothing on the stack has faces (e.g. edges or vertices selected), or a bad
        shape or option.
    FaceError
        A face cannot be gridded (unless ``skip``); ``face`` and ``name`` say which,
        the message why.
    """
    opts = grid_options(options, generate_options)
    shape = _validate.grid_shape("shape", shape)
    background = _validate.grid_shape("background", background)
    faces = _selected_faces(self)
    names = [f"face{k}" for k in range(len(faces))]
    grids, skipped, _, notes = grid_faces(faces, names, shape, opts, background=background)
    for _, note in notes:
        warnings.warn(note, SpaceFallbackWarning, stacklevel=2)
    for grid in grids:
        said = ((smoothing_shortfall(grid, opts), SmoothingWarning), (off_surface_note(grid), OffSurfaceWarning))
        for why, kind in said:
            if why is not None:
                warnings.warn(why, kind, stacklevel=2)
    if skipped and not skip:
        first = skipped[0]
        if len(skipped) > 1:
            more = f" ({len(skipped) - 1} more faces cannot be gridded)"
            raise type(first)(f"{first}{more}", face=first.face, name=first.name)
        raise first
    return grids


def _selected_faces(wp: cq.Workplane) -> list[cq.Face]:
    faces: list[cq.Face] = []
    for obj in wp.vals():
        if isinstance(obj, cq.Face):
            found = [obj]
        elif isinstance(obj, cq.Shape) and not isinstance(obj, (cq.Edge, cq.Wire, cq.Vertex)):
            found = obj.Faces()
        else:
            raise InputError(
                f"surfaceGrid grids faces, shells and solids; the stack holds a {type(obj).__name__}"
            )
        for face in found:
            if not any(face.isSame(f) for f in faces):
                faces.append(face)
    if not faces:
        raise InputError("surfaceGrid: no faces selected")
    return faces


cq.Workplane.surfaceGrid = surfaceGrid  # type: ignore[attr-defined]
