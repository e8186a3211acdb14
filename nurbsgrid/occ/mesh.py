"""Whole CAD files to grids: read, sample each face, generate, and say why a face was skipped."""

from __future__ import annotations

import inspect
import os
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from .. import _validate
from ..edges import EDGE_MEASURES, side_distributions
from ..errors import FaceError, GridError, InputError, OptionError
from ..metrics import folded_cells
from ..pipeline import generate
from ..grid import SurfaceGrid
from ..parameter_space import SPACES
from ..patches import DERIVATIVES, INTERPOLATIONS, SCALES
from .read import read_cad
from .sample import sample_face
from .shell import grid_shell

__all__ = ["MeshResult", "mesh_cad", "grid_faces"]

#: progress(done, total), called after each face.
Progress = Callable[[int, int], Any]


@dataclass(frozen=True)
class MeshResult:
    """The grids of a CAD file, one block per face that could be gridded.

    Attributes
    ----------
    grids : list of SurfaceGrid
        One grid per gridded face, named after it (see :attr:`CADModel.names`).
    skipped : list of (int, str)
        Face index and the reason, for each face that could not be gridded.
    unit : str or None
        The length unit of the grids' coordinates (the file's; None for BREP).
    indices : list of int
        The face index of each grid, parallel to ``grids``.
    shell : ShellGrid or None
        With ``spacing=``: the conformal shell (edges, block sides on them), see
        :func:`nurbsgrid.occ.shell.grid_shell`; None otherwise.
    """

    grids: list[SurfaceGrid]
    skipped: list[tuple[int, str]]
    unit: str | None
    indices: list[int] = field(default_factory=list)
    shell: Any = field(default=None, repr=False)


def mesh_cad(
    path: str | os.PathLike,
    shape: tuple[int, int] = (41, 41),
    faces: int | Iterable[int] | None = None,
    *,
    background: tuple[int, int] | None = None,
    progress: Progress | None = None,
    spacing: float | None = None,
    cluster: Mapping[int, float] | None = None,
    **generate_options: Any,
) -> MeshResult:
    """Grid the faces of a STEP, IGES or BREP file.

    Parameters
    ----------
    path : str or path-like
        The CAD file (see :func:`~nurbsgrid.occ.read.read_cad`).
    shape : (nl, nm) int
        Points of each CFD grid along i and j.
    faces : int, iterable of int, or None
        Face indices to grid (the order of :func:`read_cad`); None for all.
    background : (ni, nj) int, optional
        Samples of each face's background grid (default 101 x 101; with ``spacing``,
        about twice the block's points).
    progress : callable, optional
        ``progress(done, total)``, called after each face (with ``spacing``, once at
        the end).
    spacing : float, optional
        Conformal, watertight blocks instead of a fixed ``shape``: each edge gets
        ``ceil(length / spacing)`` intervals (model units), shared by the faces it
        bounds, and opposite sides of each block equal counts (see
        :func:`nurbsgrid.occ.shell.grid_shell`); ``shape`` is then not used.
    cluster : mapping of int to float, optional
        With ``spacing``: edge index -> first spacing, clustering the edges that meet
        that edge toward it (tanh).
    **generate_options
        Keyword options of :func:`nurbsgrid.generate` (``space``, ``edge_measure``,
        ``distribution``, ``interpolation``, ``derivatives``, ``derivative_scale``,
        ``exact``).

    Returns
    -------
    MeshResult
        ``.grids`` (named per face), ``.skipped`` (face index, reason), ``.unit``,
        ``.indices``.

    Raises
    ------
    CADError
        The file cannot be read.
    InputError, OptionError
        A bad shape, background or option, or a face index out of range; checked
        before any face is gridded.

    Notes
    -----
    A face that cannot be gridded (holes, too few sides, a parameter space that
    folds, a grid point off the surface, an OpenCASCADE failure on that face) does
    not stop the others: it is listed in ``skipped`` with the reason.
    """
    if spacing is not None:
        if not isinstance(spacing, (int, float)) or isinstance(spacing, bool) or not spacing > 0:
            raise InputError(f"spacing must be a positive length; got {spacing!r}")
        if "distribution" in generate_options:
            raise InputError("spacing= sets the distributions; do not pass distribution= with it")
        check_options(shape, background or (101, 101), generate_options)
        model = read_cad(path)
        selected = _select(faces, len(model), path)
        shell = grid_shell(
            [model[k] for k in selected], [model.names[k] for k in selected],
            spacing=float(spacing), cluster=cluster, background=background, skip=True,
            **generate_options,
        )  # fmt: skip
        if progress is not None:
            progress(len(selected), len(selected))
        return MeshResult(
            grids=shell.grids,
            skipped=[(selected[n], _reason(model.names[selected[n]], r)) for n, r in shell.skipped],
            unit=model.unit,
            indices=[selected[n] for n in shell.indices],
            shell=shell,
        )
    if cluster is not None:
        raise InputError("cluster= needs spacing=")
    shape, background = check_options(shape, background or (101, 101), generate_options)
    model = read_cad(path)
    selected = _select(faces, len(model), path)
    grids, skipped, indices = grid_faces(
        [model[k] for k in selected],
        [model.names[k] for k in selected],
        shape,
        background=background,
        progress=progress,
        **generate_options,
    )
    return MeshResult(
        grids=grids,
        skipped=[(selected[n], reason) for n, reason in skipped],
        unit=model.unit,
        indices=[selected[n] for n in indices],
    )


def grid_faces(
    faces: Sequence[Any],
    names: Sequence[str],
    shape: tuple[int, int],
    *,
    background: tuple[int, int] = (101, 101),
    progress: Progress | None = None,
    **generate_options: Any,
) -> tuple[list[SurfaceGrid], list[tuple[int, str]], list[int]]:
    """Sample and grid each face; faces that cannot be gridded are skipped with the reason.

    Parameters
    ----------
    faces : sequence of cadquery.Face or TopoDS_Face
    names : sequence of str
        A block name per face.
    shape, background, progress, **generate_options
        As for :func:`mesh_cad`.

    Returns
    -------
    grids : list of SurfaceGrid
    skipped : list of (int, str)
        Position in ``faces`` and the reason.
    indices : list of int
        Position in ``faces`` of each grid.
    """
    shape, background = check_options(shape, background, generate_options)
    grids: list[SurfaceGrid] = []
    skipped: list[tuple[int, str]] = []
    indices: list[int] = []
    total = len(faces)
    for n, (face, name) in enumerate(zip(faces, names, strict=True)):
        try:
            bg = sample_face(face, background, name=name)
            grid = generate(bg, shape, **generate_options)
            _check_unfolded(grid, bg)
            grids.append(grid)
            indices.append(n)
        except GridError as exc:
            skipped.append((n, _reason(name, str(exc))))
        except Exception as exc:
            # OpenCASCADE's exceptions (Standard_Failure and kin) on one odd face
            if not type(exc).__module__.startswith("OCP"):
                raise
            skipped.append((n, _reason(name, f"OpenCASCADE failed: {type(exc).__name__}: {exc}")))
        if progress is not None:
            progress(n + 1, total)
    return grids, skipped, indices


def _check_unfolded(grid: SurfaceGrid, bg: Any) -> None:
    """Refuse a grid that folds (see :class:`nurbsgrid.Quality`), saying whether its
    background does too."""
    folded = folded_cells(grid.points)
    if not folded:
        return
    cells = (grid.shape[0] - 1) * (grid.shape[1] - 1)
    surface = folded_cells(bg.points)
    why = (
        f"so does its {bg.shape[0]}x{bg.shape[1]} background ({surface} cells): the surface "
        "doubles back on itself, or the background is too coarse for its curvature"
        if surface
        else "a finer grid or background may help"
    )
    raise FaceError(
        f"its {grid.shape[0]}x{grid.shape[1]} grid folds, turning by more than 120 degrees "
        f"between neighbouring cells ({folded} of {cells} cells); {why}"
    )


def check_options(
    shape: Any, background: Any, options: dict[str, Any]
) -> tuple[tuple[int, int], tuple[int, int]]:
    """Check the shapes and :func:`nurbsgrid.generate` options before any face is read.

    Returns
    -------
    shape, background : (2,) tuple of int

    Raises
    ------
    InputError, OptionError
        Naming the bad value and the allowed ones.
    """
    shape = _validate.grid_shape("shape", shape)
    background = _validate.grid_shape("background", background)
    allowed = [
        name for name, p in inspect.signature(generate).parameters.items() if p.kind is p.KEYWORD_ONLY
    ]
    for name in options:
        if name not in allowed:
            raise OptionError(f"unknown grid option {name!r}; the options are {', '.join(allowed)}")
    checks = {
        "space": SPACES,
        "edge_measure": EDGE_MEASURES,
        "interpolation": INTERPOLATIONS,
        "derivatives": DERIVATIVES,
        "derivative_scale": SCALES,
    }
    for name, values in checks.items():
        if name in options:
            _validate.option(name, options[name], values)
    if "exact" in options and not isinstance(options["exact"], bool):
        raise InputError(f"exact must be True or False; got {options['exact']!r}")
    if "distribution" in options:
        side_distributions(options["distribution"])
    return shape, background


def _select(faces: int | Iterable[int] | None, count: int, path: Any) -> list[int]:
    if faces is None:
        return list(range(count))
    if isinstance(faces, (int,)) and not isinstance(faces, bool):
        faces = [faces]
    try:
        selected = list(faces)  # type: ignore[arg-type]
    except TypeError:
        raise InputError(f"faces must be None, a face index or a list of them; got {faces!r}") from None
    plural = "face" if count == 1 else "faces"
    seen = set()
    for k in selected:
        if isinstance(k, bool) or not isinstance(k, int) and not hasattr(k, "__index__"):
            raise InputError(f"face index {k!r} is not an integer")
        if not 0 <= int(k) < count:
            raise InputError(
                f"{path}: face index {k} out of range: the file has {count} {plural}"
                + (f" (0 to {count - 1})" if count else "")
            )
        if int(k) in seen:
            raise InputError(f"face index {k} is listed twice")
        seen.add(int(k))
    return [int(k) for k in selected]


def _reason(name: str, message: str) -> str:
    return message if message.startswith(f"{name}:") or message.startswith(f"{name} ") else f"{name}: {message}"
