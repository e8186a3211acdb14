"""nurbsgrid: structured surface grids for CFD on CAD geometry.

The method is Samareh-Abolhassani & Stewart, "Surface Grid Generation in a Parameter
Space" (J. Comput. Phys. 1994): the background grid is mapped to a non-uniform
parameter space, the CFD grid is made there by transfinite interpolation with Soni's
blending functions and mapped back by a patch search, Newton-Raphson and bilinear or
bicubic patches, or onto the exact surface.

Grids are ``(ni, nj, 3) float64`` arrays, ij-indexed (axis 0 is i, axis 1 is j).

``import nurbsgrid`` loads nothing heavy: each name loads its module on first use;
the CAD functions (``read_cad``, ``sample_face``, ``describe_face``, ``mesh_cad``)
import cadquery/OCP then.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from .errors import (
    CADError,
    FaceError,
    FoldedGridError,
    FoldedParameterSpaceError,
    FormatError,
    GridError,
    InputError,
    LimitError,
    OffSurfaceError,
    OffSurfaceWarning,
    OptionError,
    SmoothingError,
    SmoothingWarning,
    SpaceFallbackWarning,
)

__version__ = "0.1.0"

__all__ = [
    "BackgroundGrid",
    "CADError",
    "Distribution",
    "Explicit",
    "FaceError",
    "FoldedGridError",
    "FoldedParameterSpaceError",
    "FormatError",
    "Geometric",
    "GridError",
    "GridOptions",
    "InputError",
    "LimitError",
    "MeshResult",
    "OffSurfaceError",
    "OffSurfaceWarning",
    "OptionError",
    "Quality",
    "SearchStats",
    "ShellGrid",
    "Smoothing",
    "SmoothingError",
    "SmoothingWarning",
    "SpaceFallbackWarning",
    "Surface",
    "SurfaceGrid",
    "Tanh",
    "Uniform",
    "describe_face",
    "fold_mask",
    "generate",
    "grid_shell",
    "mesh_cad",
    "mesh_many",
    "parameterize",
    "quality",
    "read_cad",
    "read_plot3d",
    "sample_face",
    "write",
]

# Everything but the errors is loaded on first use: the command line's --help must
# not pay for scipy and numba, and the CAD entry points in nurbsgrid.occ import
# cadquery (about 2 s), which the numerics never need.
if TYPE_CHECKING:
    from .distribution import Distribution, Explicit, Geometric, Tanh, Uniform
    from .pipeline import generate
    from .grid import BackgroundGrid, SearchStats, Surface, SurfaceGrid
    from .io import read_plot3d, write
    from .conformal import ShellGrid
    from .mesh import MeshResult, grid_shell, mesh_cad, mesh_many
    from .options import GridOptions, Smoothing
    from .occ.read import read_cad
    from .occ.sample import describe_face, sample_face
    from .parameter_space import parameterize
    from .metrics import Quality, fold_mask, quality

_LAZY = {
    "BackgroundGrid": ("nurbsgrid.grid", "BackgroundGrid"),
    "SearchStats": ("nurbsgrid.grid", "SearchStats"),
    "Surface": ("nurbsgrid.grid", "Surface"),
    "SurfaceGrid": ("nurbsgrid.grid", "SurfaceGrid"),
    "Distribution": ("nurbsgrid.distribution", "Distribution"),
    "Explicit": ("nurbsgrid.distribution", "Explicit"),
    "Geometric": ("nurbsgrid.distribution", "Geometric"),
    "Tanh": ("nurbsgrid.distribution", "Tanh"),
    "Uniform": ("nurbsgrid.distribution", "Uniform"),
    "generate": ("nurbsgrid.pipeline", "generate"),
    "parameterize": ("nurbsgrid.parameter_space", "parameterize"),
    "Quality": ("nurbsgrid.metrics", "Quality"),
    "quality": ("nurbsgrid.metrics", "quality"),
    "fold_mask": ("nurbsgrid.metrics", "fold_mask"),
    "read_plot3d": ("nurbsgrid.io", "read_plot3d"),
    "write": ("nurbsgrid.io", "write"),
    "read_cad": ("nurbsgrid.occ.read", "read_cad"),
    "sample_face": ("nurbsgrid.occ.sample", "sample_face"),
    "describe_face": ("nurbsgrid.occ.sample", "describe_face"),
    "mesh_cad": ("nurbsgrid.mesh", "mesh_cad"),
    "mesh_many": ("nurbsgrid.mesh", "mesh_many"),
    "MeshResult": ("nurbsgrid.mesh", "MeshResult"),
    "grid_shell": ("nurbsgrid.mesh", "grid_shell"),
    "ShellGrid": ("nurbsgrid.conformal", "ShellGrid"),
    "GridOptions": ("nurbsgrid.options", "GridOptions"),
    "Smoothing": ("nurbsgrid.options", "Smoothing"),
}


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        import importlib

        module, attr = _LAZY[name]
        value = getattr(importlib.import_module(module), attr)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'nurbsgrid' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(__all__)
