"""nurbsgrid: structured surface grids for CFD on CAD geometry.

The method is Samareh-Abolhassani & Stewart, "Surface Grid Generation in a Parameter
Space" (J. Comput. Phys. 1994): the background grid is mapped to a non-uniform
parameter space, the CFD grid is made there by transfinite interpolation with Soni's
blending functions and mapped back by a patch search, Newton-Raphson and bilinear or
bicubic patches, or onto the exact surface.

Grids are ``(ni, nj, 3) float64`` arrays, ij-indexed (axis 0 is i, axis 1 is j).

``import nurbsgrid`` needs only numpy and scipy; the CAD functions (``read_cad``,
``sample_face``, ``mesh_cad``) import cadquery/OCP on first use.
"""

from __future__ import annotations

from typing import Any

from .distribution import Distribution, Geometric, Tanh, Uniform
from .errors import (
    CADError,
    FaceError,
    FoldedParameterSpaceError,
    FormatError,
    GridError,
    InputError,
    OffSurfaceError,
    OptionError,
)
from .generate import generate
from .grid import BackgroundGrid, SearchStats, Surface, SurfaceGrid
from .io import read_plot3d, write
from .parameter_space import parameterize
from .quality import Quality, quality

__version__ = "0.1.0"

__all__ = [
    "BackgroundGrid",
    "CADError",
    "Distribution",
    "FaceError",
    "FoldedParameterSpaceError",
    "FormatError",
    "Geometric",
    "GridError",
    "InputError",
    "OffSurfaceError",
    "OptionError",
    "Quality",
    "SearchStats",
    "Surface",
    "SurfaceGrid",
    "Tanh",
    "Uniform",
    "generate",
    "mesh_cad",
    "parameterize",
    "quality",
    "read_cad",
    "read_plot3d",
    "sample_face",
    "write",
]

# The CAD entry points live in nurbsgrid.occ, which imports cadquery (about 2 s):
# they are loaded on first use so that the numerics import without OpenCASCADE.
_LAZY = {
    "read_cad": ("nurbsgrid.occ.read", "read_cad"),
    "sample_face": ("nurbsgrid.occ.sample", "sample_face"),
    "mesh_cad": ("nurbsgrid.occ.mesh", "mesh_cad"),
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
