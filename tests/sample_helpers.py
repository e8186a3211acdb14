"""Faces to sample and checks on the backgrounds made from them (face sampling tests)."""

from __future__ import annotations

import math
import warnings

import cadquery as cq
import numpy as np
from OCP.BRep import BRep_Builder, BRep_Tool
from OCP.BRepAdaptor import BRepAdaptor_Curve
from OCP.BRepBuilderAPI import (
    BRepBuilderAPI_MakeEdge,
    BRepBuilderAPI_MakeFace,
    BRepBuilderAPI_MakeWire,
)
from OCP.BRepClass3d import BRepClass3d_SolidClassifier
from OCP.BRepLib import BRepLib
from OCP.BRepTopAdaptor import BRepTopAdaptor_FClass2d
from OCP.Extrema import Extrema_LocateExtPC
from OCP.Geom2d import Geom2d_BezierCurve
from OCP.GeomAbs import GeomAbs_C2
from OCP.GeomAPI import GeomAPI_PointsToBSplineSurface
from OCP.gp import gp_Pnt, gp_Pnt2d
from OCP.TColgp import TColgp_Array1OfPnt2d, TColgp_Array2OfPnt
from OCP.IFSelect import IFSelect_RetDone
from OCP.IGESControl import IGESControl_Reader
from OCP.STEPControl import STEPControl_Reader
from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE, TopAbs_IN, TopAbs_ON, TopAbs_OUT
from OCP.TopExp import TopExp, TopExp_Explorer
from OCP.TopoDS import TopoDS, TopoDS_Face
from OCP.TopTools import TopTools_IndexedMapOfShape

from nurbsgrid.errors import CADError
from nurbsgrid.occ.read import read_cad
from occ_helpers import corpus_file

# -- faces ----------------------------------------------------------------------------


def wavy_surface():
    """A bicubic B-spline over [0, 1]^2 in (u, v): a wavy sheet about 3 x 2."""
    ni, nj = 9, 7
    pts = TColgp_Array2OfPnt(1, ni, 1, nj)
    for i in range(ni):
        for j in range(nj):
            x, y = 3.0 * i / (ni - 1), 2.0 * j / (nj - 1)
            z = 0.3 * math.sin(1.3 * x) * math.cos(y) + 0.1 * x * y
            pts.SetValue(i + 1, j + 1, gp_Pnt(x, y, z))
    return GeomAPI_PointsToBSplineSurface(pts, 3, 3, GeomAbs_C2, 1e-9).Surface()


def natural_face() -> cq.Face:
    """The wavy surface over its natural bounds (the wire is the natural boundary)."""
    return cq.Face(BRepBuilderAPI_MakeFace(wavy_surface(), 1e-7).Face())


def edgeless_face(surface=None) -> TopoDS_Face:
    """A face on a surface with no wire at all (as bare-surface exports give)."""
    face = TopoDS_Face()
    BRep_Builder().MakeFace(face, surface if surface is not None else wavy_surface(), 1e-7)
    return face


def trimmed_face(corners_uv, bulge: float = 0.08) -> cq.Face:
    """A face on the wavy surface trimmed by curved pcurves through ``corners_uv``.

    Each side is a quadratic Bezier curve in (u, v) whose middle control point is
    pushed ``bulge`` outward, so the trim is neither iso-parametric nor straight.
    """
    surface = wavy_surface()
    c = np.asarray(corners_uv, dtype=float)
    centre = c.mean(axis=0)
    wire = BRepBuilderAPI_MakeWire()
    for k in range(len(c)):
        a, b = c[k], c[(k + 1) % len(c)]
        mid = 0.5 * (a + b)
        out = mid - centre
        mid = mid + bulge * out / np.linalg.norm(out)
        poles = TColgp_Array1OfPnt2d(1, 3)
        for m, p in enumerate((a, mid, b)):
            poles.SetValue(m + 1, gp_Pnt2d(float(p[0]), float(p[1])))
        wire.Add(BRepBuilderAPI_MakeEdge(Geom2d_BezierCurve(poles), surface).Edge())
    face = BRepBuilderAPI_MakeFace(surface, wire.Wire()).Face()
    # Tight 3-D curves, so that "on the edge" can be checked to 1e-9 of the size.
    BRepLib.BuildCurves3d_s(face, 1e-12, GeomAbs_C2, 14, 200)
    return cq.Face(face)


def quad_face() -> cq.Face:
    return trimmed_face([(0.2, 0.15), (0.85, 0.1), (0.8, 0.9), (0.15, 0.8)])


def triangle_face() -> cq.Face:
    """A trimmed triangle whose sharpest corner (about 30 degrees) is at (0.9, 0.5)."""
    return trimmed_face([(0.1, 0.2), (0.9, 0.5), (0.1, 0.8)], bulge=0.02)


def polygon(points) -> cq.Face:
    return cq.Face.makeFromWires(cq.Wire.makePolygon([cq.Vector(*p, 0) for p in points], close=True))


def filleted_rectangle(width=4.0, height=2.0, radius=0.4) -> cq.Face:
    face = polygon([(0, 0), (width, 0), (width, height), (0, height)])
    return face.fillet2D(radius, face.Vertices())


def closed_wing() -> cq.Face:
    """The side face of a loft between two closed, smooth airfoil-like sections."""

    def section(z, chord):
        t = np.linspace(0, 2 * np.pi, 24, endpoint=False)
        x = chord * (0.5 + 0.5 * np.cos(t))
        y = chord * 0.12 * np.sin(t) * (1.2 - np.cos(t)) / 2.2
        pts = [cq.Vector(float(a), float(b), z) for a, b in zip(x, y)]
        return cq.Wire.assembleEdges([cq.Edge.makeSpline(pts, periodic=True)])

    solid = cq.Solid.makeLoft([section(0.0, 2.0), section(3.0, 1.0)])
    return max(solid.Faces(), key=lambda f: f.Area())


def corpus_faces(name: str) -> list:
    """The faces of a corpus file (skips the test without the corpus).

    Read with :func:`nurbsgrid.occ.read.read_cad`; should it fail on a file, the
    faces are read with OpenCASCADE's own reader (in the same order) and a warning
    says so, so that these tests keep testing the sampler.
    """
    path = corpus_file(name)
    try:
        return list(read_cad(path))
    except CADError as exc:
        warnings.warn(f"read_cad failed, reading with OCP directly: {exc}", stacklevel=2)
    reader = STEPControl_Reader() if path.suffix.lower() in (".stp", ".step") else IGESControl_Reader()
    assert reader.ReadFile(str(path)) == IFSelect_RetDone
    reader.TransferRoots()
    faces = TopTools_IndexedMapOfShape()
    TopExp.MapShapes_s(reader.OneShape(), TopAbs_FACE, faces)
    return [cq.Face(TopoDS.Face_s(faces.FindKey(k))) for k in range(1, faces.Extent() + 1)]


# -- checks -----------------------------------------------------------------------------


def edge_distance(points, face) -> np.ndarray:
    """Distance of each point (..., 3) to the nearest non-degenerate edge of ``face``."""
    topo = getattr(face, "wrapped", face)
    curves = []
    ex = TopExp_Explorer(topo, TopAbs_EDGE)
    while ex.More():
        e = TopoDS.Edge_s(ex.Current())
        ex.Next()
        if BRep_Tool.Degenerated_s(e):
            continue
        c = BRepAdaptor_Curve(e)
        ts = np.linspace(c.FirstParameter(), c.LastParameter(), 201)
        curves.append((c, ts, np.array([c.Value(t).Coord() for t in ts])))
    out = []
    for p in np.asarray(points, dtype=float).reshape(-1, 3):
        g, best = gp_Pnt(*p), math.inf
        for c, ts, xyz in curves:
            # A dense sample finds the nearest span; Extrema refines it from there.
            k = int(np.argmin(np.linalg.norm(xyz - p, axis=1)))
            best = min(best, float(np.linalg.norm(xyz[k] - p)))
            loc = Extrema_LocateExtPC(g, c, float(ts[k]), 1e-14)
            if loc.IsDone():
                best = min(best, math.sqrt(loc.SquareDistance()))
        out.append(best)
    return np.array(out).reshape(np.shape(points)[:-1])


def max_edge_tolerance(face) -> float:
    topo = getattr(face, "wrapped", face)
    tol = 0.0
    ex = TopExp_Explorer(topo, TopAbs_EDGE)
    while ex.More():
        tol = max(tol, BRep_Tool.Tolerance_s(TopoDS.Edge_s(ex.Current())))
        ex.Next()
    return tol


def classify(face, uv) -> np.ndarray:
    """TopAbs state (IN / ON / OUT) of each (u, v) (..., 2) in the face's trim."""
    topo = getattr(face, "wrapped", face)
    cls = BRepTopAdaptor_FClass2d(topo, 1e-9)
    flat = np.asarray(uv, dtype=float).reshape(-1, 2)
    return np.array([cls.Perform(gp_Pnt2d(*q)) for q in flat], dtype=object).reshape(np.shape(uv)[:-1])


def interior_inside(face, bg) -> bool:
    """All interior samples of a background lie inside (or on) the face's trim."""
    states = classify(face, bg.uv[1:-1, 1:-1])
    return all(s in (TopAbs_IN, TopAbs_ON) for s in states.ravel()) and not any(
        s == TopAbs_OUT for s in states.ravel()
    )


def cell_normals(points: np.ndarray) -> np.ndarray:
    """(ni-1, nj-1, 3) d/di x d/dj of each cell (the cross product of its diagonals)."""
    return np.cross(points[1:, 1:] - points[:-1, :-1], points[:-1, 1:] - points[1:, :-1])


def outward_fraction(bg) -> float:
    """The fraction of cells whose normal d/di x d/dj points along the face's outward normal.

    The cell normal is (S_u x S_v) det(d(u, v)/d(i, j)) at the cell's centre, the
    normal of the smooth map the grid samples: coarse cells on a strongly curved face
    (a thread's flank) give a chord-based normal no meaning.
    """
    uv = bg.uv
    mid = 0.25 * (uv[1:, 1:] + uv[:-1, :-1] + uv[1:, :-1] + uv[:-1, 1:])
    d1, d2 = uv[1:, 1:] - uv[:-1, :-1], uv[:-1, 1:] - uv[1:, :-1]
    det = d1[..., 0] * d2[..., 1] - d1[..., 1] * d2[..., 0]
    d = bg.surface.derivatives(mid, order=1)
    n = np.cross(d[..., 1, 0, :], d[..., 0, 1, :]) * det[..., None]
    dots = np.einsum("ijk,ijk->ij", n, bg.surface.normal(mid))
    big = np.linalg.norm(n, axis=-1) > 1e-12 * np.linalg.norm(n, axis=-1).max()
    return float(np.mean(dots[big] > 0))


def points_out_of_solid(solid, bg, step: float = 1e-3) -> bool:
    """A step along each cell's normal from the surface at its centre leaves the solid."""
    n = cell_normals(bg.points)
    n = n / np.linalg.norm(n, axis=-1, keepdims=True)
    mid = 0.25 * (bg.uv[1:, 1:] + bg.uv[:-1, :-1] + bg.uv[1:, :-1] + bg.uv[:-1, 1:])
    probes = (bg.surface.evaluate(mid) + step * bg.surface.size * n).reshape(-1, 3)
    shape = getattr(solid, "wrapped", solid)
    cls = BRepClass3d_SolidClassifier(shape)
    states = []
    for p in probes[:: max(1, len(probes) // 25)]:
        cls.Perform(gp_Pnt(*p), 1e-9)
        states.append(cls.State())
    return all(s == TopAbs_OUT for s in states)
