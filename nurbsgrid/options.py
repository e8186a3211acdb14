"""The options of a grid as one frozen, typed value, checked once where it is made.

:class:`GridOptions` holds everything :func:`nurbsgrid.generate` takes besides the
background and the shape; :func:`nurbsgrid.mesh_cad`, :func:`nurbsgrid.grid_shell`,
the cadquery plugin and the command line build one and pass it down unchanged.
Making one checks every field (an :class:`~nurbsgrid.errors.OptionError` names the
bad value and the allowed ones), so no code below the public boundary checks again.

This module imports no numpy, so that the command line can build and check its
options before anything heavy is loaded.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, fields
from typing import Any, Literal, get_args

from .errors import InputError, OptionError

__all__ = [
    "Space",
    "EdgeMeasure",
    "Interpolation",
    "Derivatives",
    "Scale",
    "Folds",
    "Control",
    "ThreeSided",
    "SPACES",
    "EDGE_MEASURES",
    "INTERPOLATIONS",
    "DERIVATIVES",
    "SCALES",
    "FOLDS",
    "CONTROLS",
    "THREE_SIDED",
    "SIDE_NAMES",
    "MAX_POINTS",
    "GridOptions",
    "Smoothing",
    "check_choice",
    "check_count",
    "milder_space",
]

Space = Literal["uniform", "arclength", "centripetal", "foley"]
EdgeMeasure = Literal["arclength", "parameter"]
Interpolation = Literal["bilinear", "bicubic"]
Derivatives = Literal["central", "cubic", "akima", "pchip"]
Scale = Literal["average", "spline"]
Folds = Literal["raise", "mark"]
Control = Literal["none", "thomas-middlecoff"]
ThreeSided = Literal["pole", "split"]

SPACES: tuple[str, ...] = get_args(Space)
EDGE_MEASURES: tuple[str, ...] = get_args(EdgeMeasure)
INTERPOLATIONS: tuple[str, ...] = get_args(Interpolation)
DERIVATIVES: tuple[str, ...] = get_args(Derivatives)
SCALES: tuple[str, ...] = get_args(Scale)
FOLDS: tuple[str, ...] = get_args(Folds)
CONTROLS: tuple[str, ...] = get_args(Control)
THREE_SIDED: tuple[str, ...] = get_args(ThreeSided)
#: Each parameter space's milder one: where a CAD face cannot be gridded in a space
#: (its background too skewed for it: the space folds, or the grid does), the next
#: one tried (``GridOptions.space_fallback``). Arc length follows the background's
#: every kink; centripetal (the square root of the chords) less; the uniform space is
#: the background's own lattice and never folds.
_MILDER: dict[str, str] = {"arclength": "centripetal", "foley": "centripetal", "centripetal": "uniform"}


def milder_space(space: str) -> str | None:
    """The parameter space tried after ``space`` (see ``GridOptions.space_fallback``);
    None after the uniform space."""
    return _MILDER.get(space)


#: The four sides of a grid: ``imin`` is the line l = 0, ``imax`` l = nl - 1,
#: ``jmin`` m = 0, ``jmax`` m = nm - 1.
SIDE_NAMES: tuple[str, ...] = ("imin", "imax", "jmin", "jmax")

#: The most grid and background points one request may make, by default
#: (about 1.2 GB of float64 coordinates for the grid alone).
MAX_POINTS = 50_000_000


def check_choice(name: str, value: Any, allowed: tuple[str, ...]) -> str:
    """Return ``value`` if it is one of ``allowed``, else raise OptionError naming both."""
    if not isinstance(value, str) or value not in allowed:
        choices = ", ".join(repr(a) for a in allowed)
        raise OptionError(f"{name}={value!r} is not one of {choices}")
    return value


def check_count(name: str, value: Any, least: int = 1) -> int:
    """Return ``value`` as an int of at least ``least``, else raise InputError."""
    if isinstance(value, bool) or not hasattr(value, "__index__"):
        raise InputError(f"{name} must be an integer; got {value!r}")
    if int(value) < least:
        raise InputError(f"{name} must be at least {least}; got {value!r}")
    return int(value)


def _check_bool(name: str, value: Any) -> bool:
    if type(value).__name__ not in ("bool", "bool_"):
        raise InputError(f"{name} must be True or False; got {value!r}")
    return bool(value)


def _check_positive(name: str, value: Any, *, upper: float = math.inf) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) and not hasattr(value, "__float__"):
        raise InputError(f"{name} must be a number; got {value!r}")
    try:
        x = float(value)
    except (TypeError, ValueError, OverflowError):
        raise InputError(f"{name} must be a number; got {value!r}") from None
    if not (x > 0 and math.isfinite(x) and x <= upper):
        bound = f" and at most {upper:g}" if math.isfinite(upper) else ""
        raise InputError(f"{name} must be positive and finite{bound}; got {value!r}")
    return x


@dataclass(frozen=True, kw_only=True)
class Smoothing:
    """Elliptic smoothing of a grid in the parameter space (see :mod:`nurbsgrid.smooth`).

    Attributes
    ----------
    control : {"thomas-middlecoff", "none"}
        Control functions: Thomas-Middlecoff's, from the boundary distribution (so that
        boundary spacing propagates inward), or none (Winslow's equations).
    orthogonal : tuple of str
        Sides (``"imin"``, ``"imax"``, ``"jmin"``, ``"jmax"``) where boundary control
        (Steger-Sorenson style) makes grid lines meet the side at right angles.
    spacing : float or None
        First-cell spacing, in model units, at the ``orthogonal`` sides; None keeps
        the spacing of the algebraic grid there.
    tolerance : float
        Stop when the largest change of (U, V) in an iteration (relative to the extent
        of the parameter space, which is 1 in :func:`nurbsgrid.generate`) falls below
        this, on the surface itself.
    max_iterations : int
        The most iterations; reaching it without convergence is reported in the
        result's residual history (and warned about).
    relaxation : float
        Under-relaxation of the boundary-control sources, in (0, 1].
    """

    control: Control = "thomas-middlecoff"
    orthogonal: tuple[str, ...] = ()
    spacing: float | None = None
    tolerance: float = 1e-6
    max_iterations: int = 2000
    relaxation: float = 0.2

    def __post_init__(self) -> None:
        check_choice("smoothing control", self.control, CONTROLS)
        orth = self.orthogonal
        if isinstance(orth, str):
            orth = (orth,)
        try:
            orth = tuple(orth)
        except TypeError:
            raise InputError(f"orthogonal must be side names; got {self.orthogonal!r}") from None
        for side in orth:
            check_choice("orthogonal side", side, SIDE_NAMES)
        if len(set(orth)) != len(orth):
            raise InputError(f"orthogonal names a side twice: {orth!r}")
        object.__setattr__(self, "orthogonal", orth)
        if self.spacing is not None:
            object.__setattr__(self, "spacing", _check_positive("smoothing spacing", self.spacing))
            if not orth:
                raise InputError("smoothing spacing= needs orthogonal= sides to apply to")
        object.__setattr__(self, "tolerance", _check_positive("smoothing tolerance", self.tolerance))
        object.__setattr__(self, "max_iterations", check_count("smoothing max_iterations", self.max_iterations))
        object.__setattr__(
            self, "relaxation", _check_positive("smoothing relaxation", self.relaxation, upper=1.0)
        )


@dataclass(frozen=True, kw_only=True)
class GridOptions:
    """How :func:`nurbsgrid.generate` makes a grid; every field is checked on creation.

    Attributes
    ----------
    space : {"arclength", "uniform", "centripetal", "foley"}
        The parameter space the grid is made in (eqs. 1-6).
    edge_measure : {"arclength", "parameter"}
        Side points placed by physical arc length along the background's boundary, or
        in the parameter space (the paper's experiment).
    distribution : None, Distribution, or mapping of side name to Distribution
        Point distribution along the sides (uniform by default).
    interpolation : {"bicubic", "bilinear"}
        Patches of the backward mapping (eq. 14 or eq. 13).
    derivatives : {"cubic", "akima", "central", "pchip"}
        Corner derivatives of the bicubic patches (eqs. 15-17).
    derivative_scale : {"average", "spline"}
        dR/dE to dR/di by the mean spacing (eq. 17) or by a spline of E (eq. 18).
    exact : bool
        Evaluate the true surface at the interpolated native (u, v).
    smoothing : Smoothing, True or None
        Elliptic smoothing after the algebraic grid (True: the defaults of
        :class:`Smoothing`); None for the algebraic grid alone.
    folds : {"raise", "mark"}
        A grid with folded cells raises :class:`~nurbsgrid.errors.FoldedGridError`
        (``"raise"``), or is returned with the folded cells marked in
        ``SurfaceGrid.folded`` (``"mark"``).
    max_points : int
        The most points (grid and background together) one request may make;
        larger requests raise :class:`~nurbsgrid.errors.InputError` before any
        memory is allocated. Default :data:`MAX_POINTS`.
    three_sided : {"pole", "split"}
        Where CAD faces are gridded (:func:`nurbsgrid.mesh_cad` in shape mode, the
        plugin, the command line; :func:`nurbsgrid.generate` has no face): a face of
        three real corners and no hole is one block with a collapsed side at one
        corner (``"pole"``), or three 4-sided blocks from its centre to the middle of
        each side (``"split"``, midpoint decomposition). A face whose CAD edge is
        itself collapsed keeps its pole either way.
    space_fallback : bool
        Where CAD faces are gridded: a face that cannot be gridded in ``space`` in any
        way (as one block, as blocks, with finer counts) is tried in the milder spaces
        (arc length and Foley, then centripetal, then uniform: see
        :func:`milder_space`) before it is skipped, and a face made so is reported
        (``MeshResult.notes``). False skips it instead.
    """

    space: Space = "arclength"
    edge_measure: EdgeMeasure = "arclength"
    distribution: Any = None
    interpolation: Interpolation = "bicubic"
    derivatives: Derivatives = "cubic"
    derivative_scale: Scale = "average"
    exact: bool = False
    smoothing: Smoothing | None = None
    folds: Folds = "raise"
    max_points: int = MAX_POINTS
    three_sided: ThreeSided = "pole"
    space_fallback: bool = True

    def __post_init__(self) -> None:
        check_choice("three_sided", self.three_sided, THREE_SIDED)
        check_choice("space", self.space, SPACES)
        check_choice("edge_measure", self.edge_measure, EDGE_MEASURES)
        check_choice("interpolation", self.interpolation, INTERPOLATIONS)
        check_choice("derivatives", self.derivatives, DERIVATIVES)
        check_choice("derivative_scale", self.derivative_scale, SCALES)
        check_choice("folds", self.folds, FOLDS)
        object.__setattr__(self, "exact", _check_bool("exact", self.exact))
        object.__setattr__(self, "space_fallback", _check_bool("space_fallback", self.space_fallback))
        object.__setattr__(self, "max_points", check_count("max_points", self.max_points, 4))
        smoothing = self.smoothing
        if smoothing is True:
            smoothing = Smoothing()
        elif smoothing is False:
            smoothing = None
        if smoothing is not None and not isinstance(smoothing, Smoothing):
            raise InputError(f"smoothing must be None, True or a Smoothing; got {smoothing!r}")
        object.__setattr__(self, "smoothing", smoothing)
        if self.distribution is not None:
            # a distribution is a numpy object: the user has numpy loaded already
            from .edges import side_distributions

            side_distributions(self.distribution)

    @classmethod
    def names(cls) -> tuple[str, ...]:
        """The field names, in order."""
        return tuple(f.name for f in fields(cls))

    @classmethod
    def from_keywords(cls, keywords: Mapping[str, Any], *, base: GridOptions | None = None) -> GridOptions:
        """Options from a mapping of field names (e.g. a function's keyword arguments).

        Unknown names raise :class:`~nurbsgrid.errors.OptionError` naming the allowed
        ones; names not given keep their value in ``base`` (default: the defaults).
        """
        allowed = cls.names()
        for key in keywords:
            if key not in allowed:
                raise OptionError(f"unknown grid option {key!r}; the options are {', '.join(allowed)}")
        values = {f: getattr(base, f) for f in allowed} if base is not None else {}
        values.update(keywords)
        return cls(**values)

    def replace(self, **changes: Any) -> GridOptions:
        """A copy with some fields changed (checked as on creation)."""
        return type(self).from_keywords(changes, base=self)
