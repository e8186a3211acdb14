"""Write the demo CAD models of ``models/`` (run from anywhere: ``python examples/make_models.py``).

- ``hsct_wing_body.step``: an HSCT-like wing-body, a lofted fuselage and a
  cranked-delta wing of a thin biconvex-like section (3 % thick), in metres;
- ``wing.step``: one smooth 4-sided B-spline face, a tapered, swept wing's upper
  surface (NACA 0012 thickness), for benchmarks;
- ``distorted_patch.step``: a gently curved B-spline face whose native (u, v)
  follows a strongly distorted grid (clustered and sheared), far from arc length;
- ``closed_wing.step``: a closed lofted wing: one periodic side face with a seam at
  the trailing edge, and planar root and tip caps.

The script is deterministic: the same geometry and the same bytes on every run (the
STEP header's time stamp is fixed).
"""

from __future__ import annotations

import argparse
import math
import re
from pathlib import Path

import cadquery as cq
import numpy as np
from OCP.Approx import Approx_ChordLength, Approx_IsoParametric
from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeFace, BRepBuilderAPI_MakeVertex, BRepBuilderAPI_Transform
from OCP.BRepOffsetAPI import BRepOffsetAPI_ThruSections
from OCP.GeomAPI import GeomAPI_PointsToBSplineSurface
from OCP.gp import gp_Pnt, gp_Trsf
from OCP.Interface import Interface_Static
from OCP.STEPConstruct import STEPConstruct
from OCP.STEPControl import STEPControl_AsIs, STEPControl_Writer
from OCP.TCollection import TCollection_HAsciiString
from OCP.TopLoc import TopLoc_Location
from OCP.TColgp import TColgp_Array2OfPnt

MODELS = Path(__file__).resolve().parents[1] / "models"
_STAMP = "2024-01-01T00:00:00"
_CRANK_Y = 9.0  # the HSCT wing's crank, metres from the plane of symmetry


# -- airfoils ---------------------------------------------------------------------------


def naca00(x: np.ndarray, thickness: float) -> np.ndarray:
    """Half-thickness of a NACA 4-digit symmetric section (closed trailing edge)."""
    h = 5 * thickness * (0.2969 * np.sqrt(x) - 0.1260 * x - 0.3516 * x**2 + 0.2843 * x**3 - 0.1036 * x**4)
    # exactly closed at the trailing edge (the polynomial leaves 1e-17 there)
    return np.where(x >= 1.0, 0.0, h)


def cosine_spacing(n: int) -> np.ndarray:
    """n chordwise stations from 0 to 1, clustered at both ends."""
    return 0.5 * (1 - np.cos(np.linspace(0.0, math.pi, n)))


# -- faces from point grids -----------------------------------------------------------


def _points(grid: np.ndarray) -> TColgp_Array2OfPnt:
    ni, nj, _ = grid.shape
    pts = TColgp_Array2OfPnt(1, ni, 1, nj)
    for i in range(ni):
        for j in range(nj):
            pts.SetValue(i + 1, j + 1, gp_Pnt(*map(float, grid[i, j])))
    return pts


def interpolated_face(grid: np.ndarray, *, uniform: bool) -> cq.Face:
    """A bicubic B-spline face through a (ni, nj, 3) grid of points.

    ``uniform=True`` gives the grid's rows and columns equally spaced parameters
    (``Approx_IsoParametric``), so that the native (u, v) follows the grid; otherwise
    the parameters follow chord length.
    """
    builder = GeomAPI_PointsToBSplineSurface()
    builder.Interpolate(_points(grid), Approx_IsoParametric if uniform else Approx_ChordLength, False)
    return cq.Face(BRepBuilderAPI_MakeFace(builder.Surface(), 1e-7).Face())


# -- the models ---------------------------------------------------------------------------


def wing_upper_surface() -> cq.Face:
    """A tapered, swept wing's upper surface: span 10, root chord 4, taper 0.4, sweep 30 deg."""
    span, root, taper, sweep = 10.0, 4.0, 0.4, math.radians(30.0)
    s = cosine_spacing(33)
    t = np.linspace(0.0, 1.0, 17)
    grid = np.empty((len(s), len(t), 3))
    for j, tj in enumerate(t):
        y = span * tj
        chord = root * (1 - (1 - taper) * tj)
        grid[:, j, 0] = y * math.tan(sweep) + chord * s
        grid[:, j, 1] = y
        grid[:, j, 2] = chord * naca00(s, 0.12)
    return interpolated_face(grid, uniform=False)


def distorted_patch() -> cq.Face:
    """A gently curved 2 x 1 patch whose native (u, v) follows a distorted grid.

    Equal steps in u and v are uneven steps on the surface: cubic clustering in x,
    quadratic in y, and a shear of each against the other.
    """
    s, t = np.meshgrid(np.linspace(0, 1, 25), np.linspace(0, 1, 21), indexing="ij")
    x = 2.0 * (0.1 * s + 0.9 * s**3) + 0.25 * np.sin(math.pi * t) * s * (1 - s)
    y = 0.2 * t + 0.8 * t**2 + 0.2 * np.sin(math.pi * s) * t * (1 - t)
    z = 0.15 * np.sin(1.3 * x) * np.cos(1.7 * y) + 0.05 * x * y
    return interpolated_face(np.stack([x, y, z], axis=-1), uniform=True)


def _section(x_le: float, y: float, chord: float, thickness: float, n: int = 25) -> cq.Wire:
    """An airfoil section in the plane y = const: upper and lower splines, sharp trailing edge."""
    s = cosine_spacing(n)
    h = chord * naca00(s, thickness)
    upper = [cq.Vector(x_le + chord * a, y, b) for a, b in zip(s, h)]
    lower = [cq.Vector(x_le + chord * a, y, -b) for a, b in zip(s, h)]
    return cq.Wire.assembleEdges([cq.Edge.makeSpline(upper), cq.Edge.makeSpline(lower[::-1])])


def closed_wing() -> cq.Solid:
    """A closed lofted wing: a periodic section spline lofted from root to tip, with caps.

    The section is one periodic spline through the airfoil's points (the trailing
    edge is rounded by the spline), so the side is one face with a seam.
    """
    def section(y: float, chord: float, x_le: float) -> cq.Wire:
        s = cosine_spacing(21)[1:-1]
        h = chord * naca00(s, 0.10)
        # from the trailing edge, over the top to the leading edge, back under
        upper = [(x_le + chord * a, y, b) for a, b in zip(s[::-1], h[::-1])]
        lower = [(x_le + chord * a, y, -b) for a, b in zip(s, h)]
        pts = [cq.Vector(x_le + chord, y, 0.0)] + [cq.Vector(*p) for p in upper]
        pts += [cq.Vector(x_le, y, 0.0)] + [cq.Vector(*p) for p in lower]
        return cq.Wire.assembleEdges([cq.Edge.makeSpline(pts, periodic=True)])

    return cq.Solid.makeLoft([section(0.0, 3.0, 0.0), section(6.0, 1.5, 2.0)], ruled=False)


def hsct_wing_body() -> cq.Shape:
    """An HSCT-like wing-body, in metres: a 90 m area-ruled fuselage and a cranked delta.

    The fuselage lofts circles of a Sears-Haack radius distribution from a pointed
    nose to a pointed tail (one face with a seam and a pole at each end); the wing
    is a ruled loft of a 3 % thick section through five stations (tip, crank, root,
    crank, tip), its root buried in the fuselage. The two components overlap
    without a boolean union, as OpenVSP exports them and as overset (Chimera) grids
    want them: every face keeps four sides.
    """
    length, radius = 90.0, 1.8
    loft = BRepOffsetAPI_ThruSections(True, False, 1e-6)
    loft.AddVertex(BRepBuilderAPI_MakeVertex(gp_Pnt(0, 0, 0)).Vertex())
    for xi in np.linspace(0.0, 1.0, 15)[1:-1]:
        r = radius * (4 * xi * (1 - xi)) ** 0.75
        loft.AddWire(cq.Wire.makeCircle(r, cq.Vector(length * xi, 0, 0), cq.Vector(1, 0, 0)).wrapped)
    loft.AddVertex(BRepBuilderAPI_MakeVertex(gp_Pnt(length, 0, 0)).Vertex())
    loft.Build()
    fuselage = cq.Shape.cast(loft.Shape())

    # cranked delta: (x of leading edge, semi-span y, chord); a straight trailing edge
    root, crank, tip = (30.0, 0.0, 52.0), (58.0, _CRANK_Y, 24.0), (76.0, 21.0, 6.0)
    stations = [(x, -y, c) for x, y, c in (tip, crank)] + [root, crank, tip]
    wing = cq.Solid.makeLoft([_section(x, y, c, 0.03) for x, y, c in stations], ruled=True)
    return cq.Compound.makeCompound([fuselage, wing])


# -- writing ------------------------------------------------------------------------------


def _scaled(shape: cq.Shape, factor: float) -> cq.Shape:
    trsf = gp_Trsf()
    trsf.SetScale(gp_Pnt(0, 0, 0), factor)
    return cq.Shape.cast(BRepBuilderAPI_Transform(shape.wrapped, trsf, True).Shape())


def hsct_face_name(face: cq.Face) -> str:
    """fuselage, wing_{upper,lower}_{left,right}_{inboard,outboard}, wing_tip_{left,right}.

    For the model as written (millimetres): the crank is at |y| = 9 m.
    """
    centre = face.Center()
    half = "left" if centre.y < 0 else "right"
    if face.geomType() == "PLANE":
        return f"wing_tip_{half}"
    if abs(centre.y) < 1.0:  # the only face symmetric about y = 0
        return "fuselage"
    side = "upper" if centre.z > 0 else "lower"
    panel = "inboard" if abs(centre.y) < _CRANK_Y * 1000.0 else "outboard"
    return f"wing_{side}_{half}_{panel}"


def write_step(shape: cq.Shape, path: Path, *, unit: str = "MM", names=None) -> int:
    """Write ``shape`` to a STEP file in ``unit`` with a fixed time stamp; returns its size.

    OpenCASCADE takes the shape as millimetres and writes it in ``unit``.
    ``names(face) -> str`` names each face's ADVANCED_FACE entity (read back by
    :func:`nurbsgrid.read_cad` as the face's name).
    """
    writer = STEPControl_Writer()
    old = Interface_Static.CVal_s("write.step.unit") or "MM"
    Interface_Static.SetCVal_s("write.step.unit", unit)
    try:
        writer.Transfer(shape.wrapped, STEPControl_AsIs)
        if names is not None:
            finder = writer.WS().TransferWriter().FinderProcess()
            for face in shape.Faces():
                entity = STEPConstruct.FindEntity_s(finder, face.wrapped, TopLoc_Location())
                if entity is not None:
                    entity.SetName(TCollection_HAsciiString(names(face)))
        tmp = path.with_suffix(".tmp")
        writer.Write(str(tmp))
    finally:
        Interface_Static.SetCVal_s("write.step.unit", old)
    text = tmp.read_text()
    tmp.unlink()
    text = re.sub(r"(FILE_NAME\('[^']*',')[^']*'", rf"\g<1>{_STAMP}'", text, count=1)
    text = re.sub(r"FILE_NAME\('[^']*'", f"FILE_NAME('{path.name}'", text, count=1)
    path.write_text(text)
    return path.stat().st_size


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("-o", "--out", type=Path, default=MODELS, help="folder to write (default: models/)")
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    def closed_wing_name(face: cq.Face) -> str:
        if face.geomType() != "PLANE":
            return "wing"
        return "root" if abs(face.Center().y) < 1e-9 else "tip"

    models = {
        # metres: built in metres, handed over as millimetres, written in metres
        "hsct_wing_body.step": (lambda: _scaled(hsct_wing_body(), 1000.0), "M", hsct_face_name),
        "wing.step": (wing_upper_surface, "MM", lambda face: "wing_upper"),
        "distorted_patch.step": (distorted_patch, "MM", lambda face: "patch"),
        "closed_wing.step": (closed_wing, "MM", closed_wing_name),
    }
    for name, (build, unit, names) in models.items():
        size = write_step(build(), args.out / name, unit=unit, names=names)
        print(f"{args.out / name}: {size / 1024:.0f} kB")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
