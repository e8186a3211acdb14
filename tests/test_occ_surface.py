"""FaceSurface against OpenCASCADE's own evaluation of the same face at the same (u, v)."""

from __future__ import annotations

import math

import cadquery as cq
import numpy as np
import pytest
from OCP.BRep import BRep_Tool
from OCP.BRepAdaptor import BRepAdaptor_Surface
from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeFace, BRepBuilderAPI_NurbsConvert
from OCP.BRepTools import BRepTools
from OCP.Geom import (
    Geom_BezierSurface,
    Geom_CylindricalSurface,
    Geom_OffsetSurface,
    Geom_Plane,
    Geom_RectangularTrimmedSurface,
)
from OCP.GeomAbs import GeomAbs_C2
from OCP.GeomAPI import GeomAPI_PointsToBSplineSurface, GeomAPI_ProjectPointOnSurf
from OCP.gp import gp_Ax3, gp_Dir, gp_Pln, gp_Pnt
from OCP.TColgp import TColgp_Array2OfPnt
from OCP.TColStd import TColStd_Array2OfReal
from OCP.TopoDS import TopoDS

from nurbsgrid.errors import FaceError, InputError
from nurbsgrid.occ.read import read_cad
from nurbsgrid.occ.surface import FaceSurface
from occ_helpers import corpus_file, random_uv

TOL = 1e-12  # relative to the face's size


def _face(surface, bounds=None) -> cq.Face:
    if bounds is None:
        return cq.Face(BRepBuilderAPI_MakeFace(surface, 1e-7).Face())
    return cq.Face(BRepBuilderAPI_MakeFace(surface, *bounds, 1e-7).Face())


def _grid(ni: int, nj: int) -> TColgp_Array2OfPnt:
    pts = TColgp_Array2OfPnt(1, ni, 1, nj)
    for i in range(ni):
        for j in range(nj):
            x, y = 3.0 * i / (ni - 1), 2.0 * j / (nj - 1)
            pts.SetValue(i + 1, j + 1, gp_Pnt(x, y, 0.3 * math.sin(1.3 * x) * math.cos(y) + 0.1 * x * y))
    return pts


def _nurbs(face: cq.Face) -> cq.Face:
    return cq.Face(TopoDS.Face_s(BRepBuilderAPI_NurbsConvert(face.wrapped, True).Shape()))


def _bspline() -> cq.Face:
    return _face(GeomAPI_PointsToBSplineSurface(_grid(9, 7), 3, 5, GeomAbs_C2, 1e-9).Surface())


def _bezier_rational() -> cq.Face:
    weights = TColStd_Array2OfReal(1, 4, 1, 3)
    for i in range(1, 5):
        for j in range(1, 4):
            weights.SetValue(i, j, 1.0 + 0.3 * i - 0.2 * j + 0.1 * i * j)
    return _face(Geom_BezierSurface(_grid(4, 3), weights))


def _unclamped_bspline() -> cq.Face:
    # uniform knots of multiplicity 1 in u: the surface does not reach its end poles
    from OCP.Geom import Geom_BSplineSurface
    from OCP.TColStd import TColStd_Array1OfInteger, TColStd_Array1OfReal

    def array(values, cls):
        out = cls(1, len(values))
        for k, v in enumerate(values):
            out.SetValue(k + 1, v)
        return out

    uknots = array([float(k) for k in range(11)], TColStd_Array1OfReal)
    umults = array([1] * 11, TColStd_Array1OfInteger)
    vknots = array([0.0, 0.5, 1.0], TColStd_Array1OfReal)
    vmults = array([4, 2, 4], TColStd_Array1OfInteger)
    return _face(Geom_BSplineSurface(_grid(7, 6), uknots, vknots, umults, vmults, 3, 3, False, False))


def _offset() -> cq.Face:
    base = GeomAPI_PointsToBSplineSurface(_grid(6, 5), 3, 3, GeomAbs_C2, 1e-9).Surface()
    return _face(Geom_OffsetSurface(base, 0.05))


def _trimmed_cylinder() -> cq.Face:
    cyl = Geom_CylindricalSurface(gp_Ax3(gp_Pnt(1, 2, 3), gp_Dir(0, 1, 1)), 0.7)
    return _face(Geom_RectangularTrimmedSurface(cyl, 0.5, 4.0, -1.0, 2.0))


def _revolution() -> cq.Face:
    profile = cq.Workplane("XZ").spline([(1, 0), (1.5, 1), (1.2, 2), (2, 3)]).lineTo(0, 3).lineTo(0, 0).close()
    faces = profile.revolve(300).faces().vals()
    return next(f for f in faces if f.geomType() == "REVOLUTION")


def _extrusion() -> cq.Face:
    body = cq.Workplane().spline([(0, 0), (1, 1), (2, 0.5), (3, 1)]).lineTo(3, -1).close().extrude(2)
    return next(f for f in body.faces().vals() if f.geomType() == "EXTRUSION")


def _ellipse_extrusion() -> cq.Face:
    body = cq.Workplane().ellipse(2, 1).extrude(1.5)
    return next(f for f in body.faces().vals() if f.geomType() not in ("PLANE",))


def _moved_torus() -> cq.Face:
    torus = cq.Solid.makeTorus(3, 1).moved(cq.Location(cq.Vector(1, 2, 3), cq.Vector(1, 0, 1), 30))
    return torus.Faces()[0]


FACES = {
    "bspline": (_bspline, "Geom_BSplineSurface"),
    "unclamped_bspline": (_unclamped_bspline, "Geom_BSplineSurface"),
    "nurbs_sphere": (lambda: _nurbs(cq.Solid.makeSphere(2).Faces()[0]), "Geom_BSplineSurface"),
    "nurbs_torus": (lambda: _nurbs(cq.Solid.makeTorus(3, 1).Faces()[0]), "Geom_BSplineSurface"),
    "rational_bezier": (_bezier_rational, "Geom_BezierSurface"),
    "plane": (lambda: cq.Solid.makeBox(1, 2, 3).Faces()[2], "Geom_Plane"),
    "cylinder": (lambda: cq.Solid.makeCylinder(1.5, 2, cq.Vector(1, 2, 3), cq.Vector(1, 1, 0)).Faces()[0], "Geom_CylindricalSurface"),
    "cone": (lambda: cq.Solid.makeCone(2, 1, 3).Faces()[0], "Geom_ConicalSurface"),
    "sphere": (lambda: cq.Solid.makeSphere(2).Faces()[0], "Geom_SphericalSurface"),
    "torus": (lambda: cq.Solid.makeTorus(3, 1).Faces()[0], "Geom_ToroidalSurface"),
    "moved_torus": (_moved_torus, "Geom_ToroidalSurface"),
    "revolution": (_revolution, "Geom_SurfaceOfRevolution"),
    "extrusion": (_extrusion, "Geom_SurfaceOfLinearExtrusion"),
    "ellipse_extrusion": (_ellipse_extrusion, None),
    "trimmed_cylinder": (_trimmed_cylinder, "Geom_RectangularTrimmedSurface"),
    "offset": (_offset, "Geom_OffsetSurface"),
}


@pytest.fixture(params=sorted(FACES), scope="module")
def case(request):
    build, kind = FACES[request.param]
    face = build()
    return request.param, face, kind


def _adaptor_points(face, uv) -> np.ndarray:
    adaptor = BRepAdaptor_Surface(face.wrapped)
    out = np.empty((len(uv), 3))
    for n, (u, v) in enumerate(uv):
        p = adaptor.Value(u, v)
        out[n] = p.X(), p.Y(), p.Z()
    return out


def test_evaluate_matches_brepadaptor_value(case):
    name, face, kind = case
    surface = FaceSurface(face)
    if kind is not None:
        assert surface.kind == kind
    assert surface.vectorized == (name != "offset")
    uv = random_uv(surface.bounds, 500)
    err = np.abs(surface.evaluate(uv) - _adaptor_points(face, uv)).max()
    assert err <= TOL * surface.size, f"{name}: {err / surface.size:.2e} of size"


def test_evaluate_matches_geom_surface_d0(case):
    name, face, _ = case
    surface = FaceSurface(face)
    geom = BRep_Tool.Surface_s(face.wrapped)  # a located copy
    uv = random_uv(surface.bounds, 200, seed=1)
    ref = np.array([[geom.Value(u, v).X(), geom.Value(u, v).Y(), geom.Value(u, v).Z()] for u, v in uv])
    assert np.abs(surface.evaluate(uv) - ref).max() <= TOL * surface.size


def test_derivatives_match_brepadaptor_dn(case):
    name, face, _ = case
    surface = FaceSurface(face)
    adaptor = BRepAdaptor_Surface(face.wrapped)
    uv = random_uv(surface.bounds, 40, seed=2)
    d = surface.derivatives(uv, order=2)
    assert d.shape == (40, 3, 3, 3)
    for n, (u, v) in enumerate(uv):
        for k in range(3):
            for l in range(3):
                if k + l == 0:
                    continue
                ref = adaptor.DN(u, v, k, l)
                ref = np.array([ref.X(), ref.Y(), ref.Z()])
                scale = max(1.0, np.abs(d[n, 1:, 1:]).max(), np.abs(d[n, 1, 0]).max())
                assert np.abs(d[n, k, l] - ref).max() <= 1e-9 * scale, (name, k, l)


def test_bounds_are_the_faces_uv_bounds(case):
    _, face, _ = case
    surface = FaceSurface(face)
    assert surface.bounds == pytest.approx(BRepTools.UVBounds_s(face.wrapped), abs=0)


def test_size_is_the_bounding_box_diagonal(case):
    _, face, _ = case
    surface = FaceSurface(face)
    box = face.BoundingBox()
    assert surface.size == pytest.approx(box.DiagonalLength, rel=0.05)


def test_evaluate_keeps_leading_shape():
    surface = FaceSurface(_bspline())
    uv = random_uv(surface.bounds, 24).reshape(2, 3, 4, 2)
    assert surface.evaluate(uv).shape == (2, 3, 4, 3)
    assert surface.derivatives(uv, order=1).shape == (2, 3, 4, 2, 2, 3)
    assert surface.normal(uv).shape == (2, 3, 4, 3)
    assert surface.distance(surface.evaluate(uv)).shape == (2, 3, 4)


def test_accepts_topods_face():
    face = _bspline()
    uv = random_uv(FaceSurface(face).bounds, 10)
    assert np.array_equal(FaceSurface(face.wrapped).evaluate(uv), FaceSurface(face).evaluate(uv))


@pytest.mark.parametrize("name", ["nurbs_sphere", "sphere", "torus", "cylinder"])
def test_periodic_directions_wrap(name):
    face = FACES[name][0]()
    surface = FaceSurface(face)
    assert surface.periodic_u
    uv = random_uv(surface.bounds, 50)
    shifted = uv + [surface.periods[0], 0.0]
    assert np.abs(surface.evaluate(shifted) - surface.evaluate(uv)).max() <= TOL * surface.size


def test_nurbs_conversion_reparameterizes_analytic_faces():
    # Why FaceSurface keeps analytic surfaces analytic: the B-spline of a cylinder
    # is not the cylinder at the same (u, v).
    face = cq.Solid.makeCylinder(1, 2).Faces()[0]
    uv = random_uv(FaceSurface(face).bounds, 50)
    converted = FaceSurface(_nurbs(face)).evaluate(uv)
    assert np.abs(converted - FaceSurface(face).evaluate(uv)).max() > 1e-3


def test_rational_weights_are_used():
    sphere = FaceSurface(_nurbs(cq.Solid.makeSphere(2).Faces()[0]))
    uv = random_uv(sphere.bounds, 300)
    assert np.linalg.norm(sphere.evaluate(uv), axis=-1) == pytest.approx(2.0, abs=1e-13)


@pytest.mark.parametrize("solid", ["box", "sphere", "cylinder", "torus"])
def test_normal_points_out_of_the_solid(solid):
    shape = {
        "box": cq.Solid.makeBox(1, 2, 3),
        "sphere": cq.Solid.makeSphere(2),
        "cylinder": cq.Solid.makeCylinder(1, 2),
        "torus": cq.Solid.makeTorus(3, 1),
    }[solid]
    for face in shape.Faces():
        surface = FaceSurface(face)
        uv = random_uv(surface.bounds, 5)
        n = surface.normal(uv)
        for k, (u, v) in enumerate(uv):
            assert n[k] @ _oriented_normal(face, u, v) == pytest.approx(1.0, abs=1e-9), surface.kind
        # Out of the solid: from the centre of mass towards the face, for these convex-ish shapes.
        if solid != "torus":
            centre = np.array(shape.Center().toTuple())
            assert ((surface.evaluate(uv) - centre) * n).sum(axis=-1).min() > 0


def _oriented_normal(face: cq.Face, u: float, v: float) -> np.ndarray:
    from OCP.BRepGProp import BRepGProp_Face
    from OCP.gp import gp_Vec

    prop = BRepGProp_Face(face.wrapped)
    p, n = gp_Pnt(), gp_Vec()
    prop.Normal(u, v, p, n)
    n = np.array([n.X(), n.Y(), n.Z()])
    return n / np.linalg.norm(n)


def test_distance_of_points_off_the_surface_along_the_normal(case):
    name, face, _ = case
    surface = FaceSurface(face)
    umin, umax, vmin, vmax = surface.bounds
    # Stay inside the bounds: a foot point on the bounds is not along the normal.
    inner = (umin + 0.1 * (umax - umin), umax - 0.1 * (umax - umin), vmin + 0.1 * (vmax - vmin), vmax - 0.1 * (vmax - vmin))
    uv = random_uv(inner, 300, seed=3)
    normal = surface.normal(uv)
    ok = np.linalg.norm(normal, axis=-1) > 0.5
    offset = 1e-4 * surface.size
    points = surface.evaluate(uv) + offset * normal
    guessed = surface.distance(points[ok], uv_guess=uv[ok])
    assert guessed == pytest.approx(offset, rel=1e-6), name
    unguessed = surface.distance(points[ok])
    assert unguessed == pytest.approx(offset, rel=1e-6), name


def test_project_agrees_with_geomapi_project_point_on_surf():
    face = _bspline()
    surface = FaceSurface(face)
    geom = BRep_Tool.Surface_s(face.wrapped)
    rng = np.random.default_rng(4)
    uv = random_uv(surface.bounds, 50, seed=4)
    points = surface.evaluate(uv) + rng.normal(scale=0.05, size=(50, 3))
    found_uv, dist = surface.project(points)
    umin, umax, vmin, vmax = surface.bounds
    inside = 0
    for p, (u, v), d in zip(points, found_uv, dist):
        proj = GeomAPI_ProjectPointOnSurf(gp_Pnt(*p), geom)
        # OpenCASCADE finds orthogonal projections only; a foot on the bounds can be nearer.
        assert d <= proj.LowerDistance() + 1e-12 * surface.size
        if umin < u < umax and vmin < v < vmax:
            inside += 1
            assert d == pytest.approx(proj.LowerDistance(), abs=1e-12 * surface.size)
    assert inside > 30


def test_points_on_surface_have_zero_distance():
    surface = FaceSurface(_bspline())
    uv = random_uv(surface.bounds, 1000)
    assert surface.distance(surface.evaluate(uv)).max() <= 1e-12 * surface.size


def test_not_a_face_is_an_input_error():
    with pytest.raises(InputError, match="expected a cadquery Face"):
        FaceSurface(cq.Solid.makeBox(1, 1, 1))
    with pytest.raises(InputError, match="expected a cadquery Face"):
        FaceSurface("face")


def test_bad_uv_shape_is_an_input_error():
    surface = FaceSurface(_bspline())
    with pytest.raises(InputError, match=r"\(\.\.\., 2\)"):
        surface.evaluate(np.zeros((4, 3)))
    with pytest.raises(InputError, match="order"):
        surface.derivatives(np.zeros((4, 2)), order=3)


def test_unbounded_face_is_a_face_error():
    infinite = cq.Face(BRepBuilderAPI_MakeFace(gp_Pln()).Face())
    with pytest.raises(FaceError, match="unbounded"):
        FaceSurface(infinite)


def test_bounded_plane_from_surface():
    face = _face(Geom_Plane(gp_Pln()), (-1.0, 2.0, 0.0, 3.0))
    surface = FaceSurface(face)
    assert surface.bounds == (-1.0, 2.0, 0.0, 3.0)
    assert surface.size == pytest.approx(math.hypot(3, 3))


@pytest.mark.corpus
@pytest.mark.parametrize(
    "name",
    [
        "afem/777-200LR.stp",
        "afem/777-200LR_Onshape.step",
        "afem/777-200LR_nosplit.stp",
        "afem/supersonic.stp",
        "afem/simple_wing.stp",
        "afem/uniform_wing.stp",
        "occt/linkrods.step",
        "build123d/M6-1x12-countersunk-screw.step",
        "tmr/ucrm_final_surface.igs",
    ],
)
def test_corpus_faces_match_brepadaptor(name):
    faces = read_cad(corpus_file(name))
    for k, face in enumerate(faces):
        surface = FaceSurface(face)
        uv = random_uv(surface.bounds, 100, seed=k)
        ref = _adaptor_points(face, uv)
        # Fully collapsed faces (a point) have size 0: compare to the coordinates.
        scale = max(surface.size, np.abs(ref).max() * 1e-3)
        assert np.abs(surface.evaluate(uv) - ref).max() <= TOL * scale, (name, k, surface.kind)


@pytest.mark.corpus
def test_corpus_rational_faces_are_rational():
    faces = read_cad(corpus_file("occt/linkrods.step"))
    rational = [
        f for f in faces
        if FaceSurface(f).kind == "Geom_BSplineSurface" and BRep_Tool.Surface_s(f.wrapped).IsURational()
    ]
    assert rational, "linkrods.step should hold rational B-spline faces"


def test_vectorized_evaluation_is_d0_point_by_point():
    """The one-call evaluation gives OpenCASCADE's D0 at every point (how much faster
    than the loop is for a benchmark, not a test)."""
    face = _bspline()
    surface = FaceSurface(face)
    geom = BRep_Tool.Surface_s(face.wrapped)
    uv = random_uv(surface.bounds, 2_000)
    p = gp_Pnt()
    out = np.empty((len(uv), 3))
    for n, (u, v) in enumerate(uv.tolist()):
        geom.D0(u, v, p)
        out[n] = p.X(), p.Y(), p.Z()
    assert surface.vectorized
    np.testing.assert_allclose(surface.evaluate(uv), out, rtol=0, atol=1e-12 * surface.size)


def test_compiled_de_boor_matches_ndbspline_at_knots_ends_and_beyond():
    from scipy.interpolate import NdBSpline

    from nurbsgrid.occ.surface import _de_boor

    rng = np.random.default_rng(3)
    for pu, pv in [(1, 1), (2, 3), (3, 3), (5, 2)]:
        # clamped knots with a repeated interior knot
        tu = np.concatenate([[0.0] * (pu + 1), [0.2, 0.5, 0.5, 0.7], [1.0] * (pu + 1)])
        tv = np.concatenate([[-1.0] * (pv + 1), [0.0, 0.3], [2.0] * (pv + 1)])
        coef = rng.normal(size=(len(tu) - pu - 1, len(tv) - pv - 1, 4))
        ref = NdBSpline((tu, tv), coef, (pu, pv), extrapolate=True)
        knots = np.array(np.meshgrid(np.unique(tu), np.unique(tv), indexing="ij")).reshape(2, -1).T
        uv = np.concatenate([rng.uniform([-0.1, -1.2], [1.1, 2.2], (500, 2)), knots])
        out = np.empty((len(uv), 4))
        _de_boor(tu, tv, pu, pv, coef, uv, out)
        np.testing.assert_allclose(out, ref(uv), rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("order", [None, 1, 2])
def test_compiled_de_boor_of_points_in_lines_equals_each_point_alone_bit_for_bit(order):
    # the kernels start each point's span search at the last point's and reuse its basis
    # where u (or v) repeats: along grid lines, jumps, at knots, 0.0 / -0.0, NaN
    from nurbsgrid.occ.surface import _de_boor, _de_boor_derivatives

    rng = np.random.default_rng(7)
    pu, pv = 3, 2
    tu = np.concatenate([[-1.0] * (pu + 1), [-0.5, 0.0, 0.0, 0.4, 0.9], [1.0] * (pu + 1)])
    tv = np.concatenate([[0.0] * (pv + 1), [0.25, 0.5, 0.75], [1.0] * (pv + 1)])
    coef = rng.normal(size=(len(tu) - pu - 1, len(tv) - pv - 1, 4))
    u = np.concatenate([np.linspace(-1.2, 1.2, 13), [0.0, -0.0, 0.4, 0.4, np.nan, 1.0, -1.0]])
    v = np.concatenate([np.linspace(-0.1, 1.1, 9), [0.0, -0.0, 0.5, np.nan]])
    lines = np.stack(np.meshgrid(u, v, indexing="ij"), axis=-1).reshape(-1, 2)
    uv = np.concatenate([lines, lines[:, ::-1].copy(), rng.permutation(lines)])

    def run(points):
        if order is None:
            out = np.empty((len(points), 4))
            _de_boor.compiled(tu, tv, pu, pv, coef, points, out)
        else:
            out = np.empty((len(points), order + 1, order + 1, 4))
            _de_boor_derivatives.compiled(tu, tv, pu, pv, coef, points, order, out)
        return out

    alone = np.concatenate([run(uv[n : n + 1].copy()) for n in range(len(uv))])
    assert run(uv).tobytes() == alone.tobytes()


@pytest.mark.parametrize("make", [
    lambda: cq.Solid.makeBox(2, 3, 4),  # planes: line pcurves
    lambda: cq.Solid.makeCylinder(1.5, 2.0),  # a seam (lines) and circles
    lambda: cq.Workplane().box(2, 2, 0.5).faces(">Z").workplane().hole(0.5).val(),
])  # fmt: skip
def test_pcurve_values_equal_opencascades_value_bit_for_bit(make):
    from OCP.BRepAdaptor import BRepAdaptor_Curve2d

    from nurbsgrid.occ.topology import pcurve_values

    checked = 0
    for face in make().Faces():
        for edge in face.Edges():
            c2d = BRepAdaptor_Curve2d(edge.wrapped, face.wrapped)
            t = np.linspace(c2d.FirstParameter(), c2d.LastParameter(), 33)
            expected = np.array([[c2d.Value(x).X(), c2d.Value(x).Y()] for x in t])
            np.testing.assert_array_equal(pcurve_values(c2d)(t), expected)
            checked += 1
    assert checked >= 5


def test_project_on_a_located_rational_periodic_bspline_agrees_with_geomapi():
    # the compiled iteration: the face's location, the weights and both periods
    face = _nurbs(cq.Solid.makeTorus(3, 1).Faces()[0]).moved(cq.Location(cq.Vector(1, 2, 3), cq.Vector(1, 0, 1), 30))
    surface = FaceSurface(face)
    assert surface.kind == "Geom_BSplineSurface" and surface._eval.rational and not face.wrapped.Location().IsIdentity()
    assert surface.periodic_u and surface.periodic_v
    geom = BRep_Tool.Surface_s(face.wrapped)  # with the location applied
    rng = np.random.default_rng(8)
    uv = random_uv(surface.bounds, 60, seed=8)
    points = surface.evaluate(uv) + rng.normal(scale=0.2, size=(60, 3))
    found_uv, dist = surface.project(points, uv + rng.normal(scale=0.05, size=(60, 2)))
    for p, d, q in zip(points, dist, surface.evaluate(found_uv)):
        proj = GeomAPI_ProjectPointOnSurf(gp_Pnt(*p), geom)
        assert d == pytest.approx(proj.LowerDistance(), abs=1e-12 * surface.size)
        assert d == pytest.approx(np.linalg.norm(q - p), abs=1e-12 * surface.size)
    umin, umax, vmin, vmax = surface.bounds
    assert (found_uv[:, 0] >= umin).all() and (found_uv[:, 0] < umax).all()
    assert (found_uv[:, 1] >= vmin).all() and (found_uv[:, 1] < vmax).all()


@pytest.mark.parametrize("name", ["bspline", "cylinder"])
def test_distance_beyond_is_the_farthest_point_s_distance_or_zero(name):
    surface = FaceSurface(FACES[name][0]())
    umin, umax, vmin, vmax = surface.bounds
    du, dv = umax - umin, vmax - vmin
    uv = random_uv((umin + 0.2 * du, umax - 0.2 * du, vmin + 0.2 * dv, vmax - 0.2 * dv), 200, seed=9)
    normal = surface.normal(uv)
    offsets = np.linspace(0.0, 1e-3, 200) * surface.size
    points = surface.evaluate(uv) + offsets[:, None] * normal
    # from a (u, v) that is off the foot point: the bound alone would say more
    guess = uv + 0.01 * np.array([du, dv])
    assert surface.distance_beyond(points, guess, 5e-4 * surface.size) == pytest.approx(offsets[-1], rel=1e-9)
    assert surface.distance_beyond(points, guess, 2e-3 * surface.size) == 0.0
    assert surface.distance_beyond(points[:5], uv[:5], 2.5e-5 * surface.size) == 0.0  # the first offsets, 0 to 2e-5
    assert surface.distance_beyond(points[:5], uv[:5], 1.5e-5 * surface.size) == pytest.approx(offsets[4], rel=1e-9)
