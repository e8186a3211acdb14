"""Sewing: faces whose edges coincide within a tolerance come to share those edges.

Files made of bare surfaces (OpenVSP exports, IGES) give each face its own copy of an
edge it shares with a neighbour; a conformal shell would then give the two copies
their own points and leave the merged mesh open along them. OpenCASCADE's
``BRepBuilderAPI_Sewing`` replaces coincident edges by one, so that
:func:`nurbsgrid.occ.shell.shell_topology` finds them shared.

Sewing runs in two passes. The first pairs edges (manifold sewing). Where it leaves
free edges, a second, non-manifold pass joins an edge with every coincident one, so
that three or more faces can share it: a wing's halves meeting a centre-line face,
a reference surface inside a wing, a component face ending on another's edge. That
pass is kept only if it gives no face an edge that does not lie on it (see
``SewReport.undone``) and leaves fewer free edges; the report counts the edges shared
by more than two faces, the CAD's own non-manifold edges, which a merged mesh then
has too.

:func:`outer_skin` is for solids that touch (the components of an aircraft, parts of
an assembly): their union's boundary, without the walls they share, from
OpenCASCADE's Boolean fuse (``BRepAlgoAPI_Fuse``) and the merging of the faces it
split that lie on one surface (``ShapeUpgrade_UnifySameDomain``).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from OCP.Bnd import Bnd_Box
from OCP.BRep import BRep_Builder, BRep_Tool
from OCP.BRepBndLib import BRepBndLib
from OCP.BRepAlgoAPI import BRepAlgoAPI_Fuse
from OCP.BRepBuilderAPI import BRepBuilderAPI_Sewing
from OCP.ShapeUpgrade import ShapeUpgrade_UnifySameDomain
from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE, TopAbs_SOLID
from OCP.TopExp import TopExp
from OCP.TopoDS import TopoDS, TopoDS_Compound
from OCP.TopTools import TopTools_IndexedDataMapOfShapeListOfShape, TopTools_IndexedMapOfShape, TopTools_ListOfShape

from ..errors import CADError, InputError

__all__ = ["SewReport", "sew_faces", "free_edges", "default_tolerance", "outer_skin"]


@dataclass(frozen=True)
class SewReport:
    """What sewing did.

    Attributes
    ----------
    tolerance : float
        The sewing tolerance, in model units.
    free_before, free_after : int
        Edges bounding only one face, before and after sewing (the CAD's own open
        boundary; a closed solid has none).
    joined : int
        Edges that sewing made one with another.
    nonmanifold : int
        Edges bounding more than two faces after sewing.
    faces_changed : int
        Faces whose edges sewing replaced.
    passes : int
        1, or 2 when the non-manifold pass was kept.
    undone : tuple of int
        Faces (positions in the input) whose sewn edges no longer lie on them within
        twice the tolerance (sewing took a neighbour's edge that only touches this
        face at its ends): they keep their own edges, and the shell stays open there.
    """

    tolerance: float
    free_before: int
    free_after: int
    joined: int
    nonmanifold: int
    faces_changed: int
    undone: tuple[int, ...] = ()
    passes: int = 1

    def __str__(self) -> str:
        undone = f"; undone on faces {', '.join(map(str, self.undone))}" if self.undone else ""
        undone += "; non-manifold pass" if self.passes == 2 else ""
        return (
            f"sewing at {self.tolerance:.3g}: {self.free_before} free edges as read, {self.free_after} after "
            f"({self.joined} joined, {self.nonmanifold} shared by more than two faces{undone})"
        )


def _compound(faces: Sequence[Any]) -> TopoDS_Compound:
    comp = TopoDS_Compound()
    builder = BRep_Builder()
    builder.MakeCompound(comp)
    for f in faces:
        builder.Add(comp, f)
    return comp


def free_edges(faces: Sequence[Any]) -> tuple[int, int]:
    """Edges bounding exactly one of the faces, and edges bounding more than two.

    Seam edges (twice in one face) and degenerate edges are not counted.
    """
    amap = TopTools_IndexedDataMapOfShapeListOfShape()
    TopExp.MapShapesAndUniqueAncestors_s(_compound(faces), TopAbs_EDGE, TopAbs_FACE, amap)
    free = multiple = 0
    for k in range(1, amap.Extent() + 1):
        edge = TopoDS.Edge_s(amap.FindKey(k))
        if BRep_Tool.Degenerated_s(edge):
            continue
        n = amap.FindFromIndex(k).Size()
        if n == 1:
            # a seam bounds its one face twice: not free
            face = TopoDS.Face_s(amap.FindFromIndex(k).First())
            if not BRep_Tool.IsClosed_s(edge, face):
                free += 1
        elif n > 2:
            multiple += 1
    return free, multiple


def default_tolerance(faces: Sequence[Any]) -> float:
    """A sewing tolerance from the model: 1e-5 of its diagonal, or twice its largest
    edge tolerance where that is larger, at most 1e-3 of the diagonal."""
    box = Bnd_Box()
    comp = _compound(faces)
    BRepBndLib.Add_s(comp, box)
    diag = box.CornerMin().Distance(box.CornerMax()) if not box.IsVoid() else 1.0
    emap = TopTools_IndexedDataMapOfShapeListOfShape()
    TopExp.MapShapesAndUniqueAncestors_s(comp, TopAbs_EDGE, TopAbs_FACE, emap)
    worst = max((BRep_Tool.Tolerance_s(TopoDS.Edge_s(emap.FindKey(k))) for k in range(1, emap.Extent() + 1)),
                default=0.0)  # fmt: skip
    return float(min(max(1e-5 * diag, 2.0 * worst), 1e-3 * diag))


def sew_faces(faces: Sequence[Any], tolerance: float | None = None) -> tuple[list[Any], SewReport]:
    """Sew faces so that edges coinciding within ``tolerance`` become one.

    Parameters
    ----------
    faces : sequence of TopoDS_Face
    tolerance : float, optional
        In model units (default: :func:`default_tolerance`).

    Returns
    -------
    faces : list of TopoDS_Face
        The sewn faces, in the input's order (a face sewing left alone is itself).
    report : SewReport
    """
    faces = [TopoDS.Face_s(f) for f in faces]
    if tolerance is None:
        tolerance = default_tolerance(faces)
    elif not (isinstance(tolerance, (int, float)) and tolerance > 0):
        raise InputError(f"sewing tolerance must be a positive length; got {tolerance!r}")
    before, _ = free_edges(faces)
    out, changed, undone = _sew(faces, float(tolerance), nonmanifold=False)
    after, multiple = free_edges(out)
    passes = 1
    if after:
        again, _, refused = _sew(out, float(tolerance), nonmanifold=True)
        free, shared = free_edges(again)
        if not refused and free < after:
            out, after, multiple, passes = again, free, shared, 2
            changed = sum(not a.IsSame(b) for a, b in zip(faces, out))
    edges_before = _edge_count(faces)
    edges_after = _edge_count(out)
    return out, SewReport(
        float(tolerance), before, after, max(0, edges_before - edges_after), multiple, changed, tuple(undone),
        passes,
    )


def _sew(faces: list[Any], tolerance: float, *, nonmanifold: bool) -> tuple[list[Any], int, list[int]]:
    """One sewing pass: the faces after it (in order), how many changed, and the faces
    whose sewn edges did not lie on them (those keep their own)."""
    sewing = BRepBuilderAPI_Sewing(tolerance, True, True, True, nonmanifold)
    for f in faces:
        sewing.Add(f)
    sewing.Perform()
    out, changed, undone = [], 0, []
    for n, f in enumerate(faces):
        if sewing.IsModifiedSubShape(f):
            new = sewing.ModifiedSubShape(f)
            if not new.IsNull() and new.ShapeType() == TopAbs_FACE:
                new = TopoDS.Face_s(new)
                if _same_boundary(f, new, tolerance):
                    out.append(new)
                    changed += 1
                    continue
                undone.append(n)
        out.append(f)
    return out, changed, undone


def _same_boundary(old: Any, new: Any, tolerance: float) -> bool:
    """The sewn face's edges lie on its surface as its own did: no edge's tolerance
    (the distance between its 3-D curve and its curve on the face) grew past twice
    the sewing tolerance. An edge that did was taken from a neighbour that only
    touches this face at the edge's ends."""
    return _worst_edge_tolerance(new) <= 2.0 * max(tolerance, _worst_edge_tolerance(old))


def _worst_edge_tolerance(face: Any) -> float:
    edges = TopTools_IndexedMapOfShape()
    TopExp.MapShapes_s(face, TopAbs_EDGE, edges)
    return max((BRep_Tool.Tolerance_s(TopoDS.Edge_s(edges.FindKey(k))) for k in range(1, edges.Extent() + 1)),
               default=0.0)  # fmt: skip


def _edge_count(faces: Sequence[Any]) -> int:
    amap = TopTools_IndexedDataMapOfShapeListOfShape()
    TopExp.MapShapesAndUniqueAncestors_s(_compound(faces), TopAbs_EDGE, TopAbs_FACE, amap)
    return amap.Extent()


def outer_skin(shape: Any, faces: Sequence[Any]) -> tuple[list[Any], list[int]]:
    """The outer skin of a shape's solids: the boundary of their union.

    Parameters
    ----------
    shape : TopoDS_Shape
        The model (its solids are fused; faces in no solid are kept as they are).
    faces : sequence of TopoDS_Face
        The model's faces, to say which one each skin face comes from.

    Returns
    -------
    skin : list of TopoDS_Face
        The union's faces (``TopExp.MapShapes`` order), then the faces in no solid.
    origin : list of int
        Per skin face, the position in ``faces`` of the face it is (a part of); faces
        merged into one give the first.

    Raises
    ------
    CADError
        OpenCASCADE cannot fuse the solids.
    """
    faces = [TopoDS.Face_s(f) for f in faces]
    solids = TopTools_IndexedMapOfShape()
    TopExp.MapShapes_s(shape, TopAbs_SOLID, solids)
    in_solid = TopTools_IndexedMapOfShape()
    for k in range(1, solids.Extent() + 1):
        TopExp.MapShapes_s(solids.FindKey(k), TopAbs_FACE, in_solid)
    loose = [n for n, f in enumerate(faces) if not in_solid.Contains(f)]
    if solids.Extent() < 2:
        return list(faces), list(range(len(faces)))
    arguments, tools = TopTools_ListOfShape(), TopTools_ListOfShape()
    arguments.Append(solids.FindKey(1))
    for k in range(2, solids.Extent() + 1):
        tools.Append(solids.FindKey(k))
    fuse = BRepAlgoAPI_Fuse()
    fuse.SetArguments(arguments)
    fuse.SetTools(tools)
    fuse.SetRunParallel(False)
    fuse.Build()
    if not fuse.IsDone():
        raise CADError(f"OpenCASCADE cannot fuse the {solids.Extent()} solids into one skin")
    unify = ShapeUpgrade_UnifySameDomain(fuse.Shape(), True, True, False)
    unify.Build()
    history = fuse.History()
    history.Merge(unify.History())
    result = TopTools_IndexedMapOfShape()
    TopExp.MapShapes_s(unify.Shape(), TopAbs_FACE, result)
    origin = [-1] * result.Extent()
    for n, f in enumerate(faces):
        images = [f] if not history.IsRemoved(f) and history.Modified(f).Size() == 0 else list(history.Modified(f))
        for image in images:
            k = result.FindIndex(image)
            if k > 0 and origin[k - 1] < 0:
                origin[k - 1] = n
    skin = [TopoDS.Face_s(result.FindKey(k)) for k in range(1, result.Extent() + 1)]
    if min(origin, default=0) < 0:
        missing = origin.index(-1)
        raise CADError(f"the fused skin's face {missing} comes from none of the model's faces")
    return skin + [faces[n] for n in loose], origin + loose
