"""read_cad: STEP, IGES and BREP faces, stable order and names, the file's unit, clear errors."""

from __future__ import annotations

import faulthandler
import os
import pickle
import re
import shutil
import signal
import time

import cadquery as cq
import numpy as np
import pytest
from OCP.BRep import BRep_Builder
from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeFace
from OCP.BRepTools import BRepTools
from OCP.GeomAbs import GeomAbs_C2
from OCP.GeomAPI import GeomAPI_PointsToBSplineSurface
from OCP.gp import gp_Pnt
from OCP.IGESControl import IGESControl_Writer
from OCP.Interface import Interface_Static
from OCP.Message import Message
from OCP.STEPControl import STEPControl_AsIs, STEPControl_Writer
from OCP.TColgp import TColgp_Array2OfPnt
from OCP.TopoDS import TopoDS_Face

import nurbsgrid as ng
from nurbsgrid.errors import CADError
from nurbsgrid.occ.read import CADModel, read_cad
from nurbsgrid.occ.surface import FaceSurface
from occ_helpers import REPO, corpus_file

# faces and unit of each corpus file, as SOURCES.md lists them
CORPUS = {
    "afem/777-200LR.stp": (113, "foot"),
    "afem/777-200LR_Onshape.step": (51, "m"),
    "afem/777-200LR_nosplit.stp": (12, "foot"),
    "afem/supersonic.stp": (282, "foot"),
    "afem/simple_wing.stp": (13, "foot"),
    "afem/uniform_wing.stp": (13, "foot"),
    "occt/linkrods.step": (37, "mm"),
    "build123d/M6-1x12-countersunk-screw.step": (28, "mm"),
    "tmr/ucrm_final_surface.igs": (11, "inch"),
}


@pytest.fixture(scope="module")
def box() -> cq.Solid:
    return cq.Solid.makeBox(10, 20, 30)


@pytest.fixture
def box_step(tmp_path, box):
    path = tmp_path / "box.step"
    box.exportStep(str(path))
    return path


@pytest.fixture
def box_iges(tmp_path, box):
    path = tmp_path / "box.igs"
    _write_iges(box, path, "MM")
    return path


@pytest.fixture
def box_brep(tmp_path, box):
    path = tmp_path / "box.brep"
    box.exportBrep(str(path))
    return path


def _write_iges(shape: cq.Shape, path, unit: str) -> None:
    writer = IGESControl_Writer(unit, 1)
    writer.AddShape(shape.wrapped)
    writer.ComputeModel()
    assert writer.Write(str(path))


def _write_step(shape: cq.Shape, path, unit: str) -> None:
    writer = STEPControl_Writer()  # initializes the STEP statics
    old = Interface_Static.CVal_s("write.step.unit") or "MM"
    assert Interface_Static.SetCVal_s("write.step.unit", unit)
    try:
        writer.Transfer(shape.wrapped, STEPControl_AsIs)
        writer.Write(str(path))
    finally:
        Interface_Static.SetCVal_s("write.step.unit", old)


# -- what read_cad returns ------------------------------------------------------------


@pytest.mark.parametrize("fixture", ["box_step", "box_iges", "box_brep"])
def test_returns_a_list_of_cadquery_faces(fixture, request):
    path = request.getfixturevalue(fixture)
    model = read_cad(path)
    assert isinstance(model, list) and isinstance(model, CADModel)
    assert len(model) == 6
    assert all(isinstance(f, cq.Face) and isinstance(f.wrapped, TopoDS_Face) for f in model)
    assert model.path == path
    assert model.names == [f"face{k}" for k in range(6)]
    assert isinstance(model.shape, cq.Shape)
    assert sum(f.Area() for f in model) == pytest.approx(2 * (200 + 300 + 600))


def test_model_faces_are_the_occ_faces_and_pickle_as_cadquery_faces(box_step):
    import pickle

    model = read_cad(box_step)
    occ = model.occ_faces
    assert len(occ) == 6 and all(isinstance(f, TopoDS_Face) for f in occ)
    assert all(f.wrapped.IsSame(o) for f, o in zip(model, occ))
    assert model.occ_shape.IsSame(model.shape.wrapped)
    back = pickle.loads(pickle.dumps(model))
    assert isinstance(back, CADModel) and back.names == model.names and back.unit == model.unit
    assert all(isinstance(f, cq.Face) for f in back)
    assert sum(f.Area() for f in back) == pytest.approx(sum(f.Area() for f in model))


def test_read_cad_imports_cadquery_only_when_the_faces_are_used(box_step):
    import subprocess
    import sys

    code = (
        "import sys\n"
        "from nurbsgrid.occ.read import read_cad\n"
        f"m = read_cad({str(box_step)!r})\n"
        "assert len(m) == 6 and len(m.occ_faces) == 6 and 'cadquery' not in sys.modules\n"
        "import nurbsgrid as ng\n"
        "bg = ng.sample_face(m.occ_faces[0], shape=(5, 5))\n"
        "assert 'cadquery' not in sys.modules\n"
        "f = m[0]\n"
        "import cadquery as cq\n"
        "assert isinstance(f, cq.Face) and f.wrapped.IsSame(m.occ_faces[0])\n"
        "print('ok')\n"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=REPO)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == "ok"


def test_public_name_is_read_cad(box_step):
    assert ng.read_cad is read_cad


def test_face_order_is_stable_and_follows_the_file(box_step, box):
    first = [f.Center().toTuple() for f in read_cad(box_step)]
    second = [f.Center().toTuple() for f in read_cad(box_step)]
    assert first == second
    # the writer keeps the explorer order of the shape it wrote
    # (faces, 3) arrays: pytest.approx compares arrays elementwise, not nested lists
    assert np.array(first) == pytest.approx(np.array([f.Center().toTuple() for f in box.Faces()]))


@pytest.mark.parametrize("suffix", [".STEP", ".Stp", ".stp", ".IGS", ".iges", ".IGES", ".BREP", ".brp"])
def test_extension_is_case_insensitive(suffix, tmp_path, box_step, box_iges, box_brep):
    source = {"s": box_step, "i": box_iges, "b": box_brep}[suffix[1].lower()]
    target = tmp_path / f"copy{suffix}"
    shutil.copy(source, target)
    assert len(read_cad(target)) == 6


def test_accepts_str_paths(box_step):
    assert len(read_cad(str(box_step))) == 6


# -- units -----------------------------------------------------------------------------


@pytest.mark.parametrize(("unit", "name", "mm"), [("MM", "mm", 1.0), ("INCH", "inch", 25.4), ("FT", "foot", 304.8), ("M", "m", 1000.0)])
def test_step_keeps_the_files_unit(unit, name, mm, tmp_path):
    # a 254 mm cube, written in `unit`: the numbers in the file are 254 / mm
    path = tmp_path / "cube.step"
    _write_step(cq.Solid.makeBox(254, 254, 254), path, unit)
    model = read_cad(path)
    assert model.unit == name
    assert model.shape.BoundingBox().xlen == pytest.approx(254 / mm, rel=1e-9)


@pytest.mark.parametrize(("unit", "name", "mm"), [("MM", "mm", 1.0), ("IN", "inch", 25.4), ("FT", "foot", 304.8)])
def test_iges_keeps_the_files_unit(unit, name, mm, tmp_path):
    path = tmp_path / "cube.igs"
    _write_iges(cq.Solid.makeBox(254, 254, 254), path, unit)
    model = read_cad(path)
    assert model.unit == name
    assert model.shape.BoundingBox().xlen == pytest.approx(254 / mm, rel=1e-9)


def test_brep_has_no_unit(box_brep):
    assert read_cad(box_brep).unit is None


# -- faces as they come ---------------------------------------------------------------


def _bspline_surface():
    pts = TColgp_Array2OfPnt(1, 5, 1, 4)
    for i in range(5):
        for j in range(4):
            pts.SetValue(i + 1, j + 1, gp_Pnt(i, j, 0.1 * i * j))
    return GeomAPI_PointsToBSplineSurface(pts, 3, 3, GeomAbs_C2, 1e-9).Surface()


def test_face_without_edges_reads_with_natural_bounds(tmp_path):
    surface = _bspline_surface()
    face = TopoDS_Face()
    BRep_Builder().MakeFace(face, surface, 1e-7)  # no wire at all
    path = tmp_path / "bare.brep"
    BRepTools.Write_s(face, str(path))
    model = read_cad(path)
    assert len(model) == 1
    assert len(model[0].Edges()) == 0
    assert FaceSurface(model[0]).bounds == pytest.approx(surface.Bounds())


def test_untrimmed_surface_face_round_trips_through_step(tmp_path):
    surface = _bspline_surface()
    face = cq.Face(BRepBuilderAPI_MakeFace(surface, 1e-7).Face())
    path = tmp_path / "surface.step"
    face.exportStep(str(path))
    (read,) = read_cad(path)
    uv = np.array([[0.1, 0.2], [0.5, 0.5], [0.9, 0.7]]) * [[surface.Bounds()[1], surface.Bounds()[3]]]
    assert FaceSurface(read).evaluate(uv) == pytest.approx(FaceSurface(face).evaluate(uv), abs=1e-9)


def test_step_face_names_are_read(tmp_path, box):
    from OCP.STEPConstruct import STEPConstruct
    from OCP.TCollection import TCollection_HAsciiString
    from OCP.TopLoc import TopLoc_Location

    writer = STEPControl_Writer()
    writer.Transfer(box.wrapped, STEPControl_AsIs)
    finder = writer.WS().TransferWriter().FinderProcess()
    for k, face in enumerate(box.Faces()):
        if k != 3:  # one face left without a name
            entity = STEPConstruct.FindEntity_s(finder, face.wrapped, TopLoc_Location())
            entity.SetName(TCollection_HAsciiString("side" if k in (1, 4) else f"wall {k}"))
    path = tmp_path / "named.step"
    writer.Write(str(path))
    assert read_cad(path).names == ["wall 0", "side_1", "wall 2", "face3", "side_4", "wall 5"]


def test_duplicate_names_are_made_unique():
    from nurbsgrid.occ.read import _unique_names

    assert _unique_names(["wing", None, "wing", "", "NONE", "tail"]) == ["wing_0", "face1", "wing_2", "face3", "face4", "tail"]


@pytest.mark.corpus
@pytest.mark.parametrize("name", sorted(CORPUS))
def test_corpus_faces_and_units(name):
    faces, unit = CORPUS[name]
    model = read_cad(corpus_file(name))
    assert len(model) == faces
    assert model.unit == unit
    assert len(set(model.names)) == len(model)


@pytest.mark.corpus
def test_openvsp_777_reads_in_feet():
    model = read_cad(corpus_file("afem/777-200LR.stp"))
    # The 777-200LR is 63.7 m (209 ft 1 in) long.
    assert model.shape.BoundingBox().xlen == pytest.approx(209.1, rel=0.01)


# -- bad input ------------------------------------------------------------------------


def _step_text(box_step) -> str:
    return box_step.read_text()


def test_missing_file(tmp_path):
    path = tmp_path / "nothing.step"
    with pytest.raises(CADError, match=r"nothing\.step: no such file"):
        read_cad(path)


def test_directory_is_not_a_file(tmp_path):
    folder = tmp_path / "model.step"
    folder.mkdir()
    with pytest.raises(CADError, match="not a file"):
        read_cad(folder)


def test_unknown_extension(tmp_path):
    path = tmp_path / "picture.png"
    path.write_bytes(b"\x89PNG\r\n\x1a\n" + bytes(100))
    with pytest.raises(CADError, match=r"picture\.png: unknown CAD file extension '\.png'; expected one of"):
        read_cad(path)


def test_empty_file(tmp_path):
    path = tmp_path / "empty.step"
    path.write_bytes(b"")
    with pytest.raises(CADError, match=r"empty\.step: empty file"):
        read_cad(path)


@pytest.mark.parametrize(
    "content",
    [b"hello world\nthis is not a STEP file\n", b"\x89PNG\r\n\x1a\n" + bytes(range(256)) * 4],
    ids=["text", "png"],
)
def test_not_a_step_file(content, tmp_path):
    path = tmp_path / "model.step"
    path.write_bytes(content)
    with pytest.raises(CADError, match=r"model\.step: not a readable STEP file .*Line \d+"):
        read_cad(path)


def test_step_without_data_is_empty(tmp_path, box_step):
    text = _step_text(box_step)
    path = tmp_path / "header.step"
    path.write_text(text[: text.index("DATA;")] + "DATA;\nENDSEC;\nEND-ISO-10303-21;\n")
    with pytest.raises(CADError, match=r"header\.step: empty STEP file"):
        read_cad(path)


def test_step_with_only_points_has_no_shapes(tmp_path, box_step):
    text = _step_text(box_step)
    path = tmp_path / "points.step"
    path.write_text(
        text[: text.index("DATA;")]
        + "DATA;\n#1 = CARTESIAN_POINT('',(0.,0.,0.));\nENDSEC;\nEND-ISO-10303-21;\n"
    )
    with pytest.raises(CADError, match=r"points\.step: the STEP file holds no shapes"):
        read_cad(path)


@pytest.mark.parametrize("fraction", [0.1, 0.5, 0.9, 0.999])
def test_truncated_step(fraction, tmp_path, box_step):
    data = box_step.read_bytes()
    path = tmp_path / "cut.step"
    path.write_bytes(data[: int(len(data) * fraction)])
    with pytest.raises(CADError, match=r"cut\.step: not a readable STEP file .*(end of file|expecting)"):
        read_cad(path)


def test_a_corrupt_step_entity_is_refused_when_strict_and_reported_when_not(tmp_path, box_step):
    text = _step_text(box_step)
    path = tmp_path / "corrupt.step"
    path.write_text(text.replace("ADVANCED_FACE", "ADVANCED_FAXE", 1))
    with pytest.raises(CADError, match=r"corrupt\.step: the STEP file is corrupt: 1 entity could not be read \(entity \d+: .*illegal type"):
        read_cad(path, strict=True)
    whole = read_cad(box_step)
    model = read_cad(path)  # the faces that load, and what was lost
    assert len(model.lost) == 1 and re.match(r"entity \d+: .*illegal type", model.lost[0])
    assert 0 < len(model) < len(whole) and whole.lost == ()
    pickled = pickle.loads(pickle.dumps(model))
    assert pickled.lost == model.lost


def test_mesh_cad_and_the_command_grid_what_loads_and_name_what_was_lost(tmp_path, box_step):
    import subprocess
    import sys

    import nurbsgrid as ng

    path = tmp_path / "corrupt.step"
    path.write_text(_step_text(box_step).replace("ADVANCED_FACE", "ADVANCED_FAXE", 1))
    result = ng.mesh_cad(path, (9, 9))
    assert result.grids and len(result.lost) == 1
    with pytest.raises(CADError, match="1 entity could not be read"):
        ng.mesh_cad(path, (9, 9), strict=True)
    out = tmp_path / "g.x"
    proc = subprocess.run([sys.executable, "-m", "nurbsgrid", "mesh", str(path), "-o", str(out), "--shape", "9x9"],
                          capture_output=True, text=True)  # fmt: skip
    assert proc.returncode == 0 and out.exists()
    assert "1 entity could not be read" in proc.stderr and "--strict refuses" in proc.stderr
    proc = subprocess.run([sys.executable, "-m", "nurbsgrid", "mesh", str(path), "-o", str(tmp_path / "h.x"),
                           "--strict"], capture_output=True, text=True)  # fmt: skip
    assert proc.returncode == 2 and proc.stderr.count("\n") == 1 and "is corrupt" in proc.stderr


def test_not_an_iges_file(tmp_path):
    path = tmp_path / "model.igs"
    path.write_text("hello\nworld\n")
    with pytest.raises(CADError, match=r"model\.igs: not a fixed-format IGES file"):
        read_cad(path)


@pytest.mark.parametrize("fraction", [0.3, 0.9, 0.999])
def test_truncated_iges(fraction, tmp_path, box_iges):
    data = box_iges.read_bytes()
    path = tmp_path / "cut.igs"
    path.write_bytes(data[: int(len(data) * fraction)])
    with pytest.raises(CADError, match=r"cut\.igs: .*(truncated|not a fixed-format)"):
        read_cad(path)


def test_not_a_brep_file(tmp_path):
    path = tmp_path / "model.brep"
    path.write_text("hello\n")
    with pytest.raises(CADError, match=r"model\.brep: not a BREP file"):
        read_cad(path)


@pytest.mark.parametrize("fraction", [0.2, 0.5, 0.9, 0.95, 0.999])
def test_truncated_brep_does_not_hang(fraction, tmp_path, box_brep):
    # OpenCASCADE's BREP reader loops forever on some truncated files.
    data = box_brep.read_bytes()
    path = tmp_path / "cut.brep"
    path.write_bytes(data[: int(len(data) * fraction)])
    with pytest.raises(CADError, match=r"cut\.brep: .*(truncated|not a readable BREP)"):
        read_cad(path)


def test_reading_prints_nothing(capfd, tmp_path, box_step):
    path = tmp_path / "bad.step"
    path.write_text("not a step file\n")
    with pytest.raises(CADError):
        read_cad(path)
    read_cad(box_step)
    out, err = capfd.readouterr()
    assert out == "" and err == ""


def test_reading_restores_message_levels(box_step):
    printers = list(Message.DefaultMessenger_s().Printers())
    levels = [p.GetTraceLevel() for p in printers]
    read_cad(box_step)
    assert [p.GetTraceLevel() for p in printers] == levels


# -- input that crashes OpenCASCADE ------------------------------------------------------


def _with_point(box_step, tmp_path, point: str, name: str = "huge.step"):
    """The box's STEP text with one more CARTESIAN_POINT entity (unused by the shape)."""
    text = _step_text(box_step)
    at = text.index("DATA;") + len("DATA;\n")
    path = tmp_path / name
    path.write_text(text[:at] + f"#999999 = CARTESIAN_POINT('',{point});\n" + text[at:])
    return path


@pytest.mark.parametrize(
    ("real", "why"),
    [("1.E999", "overflows a double"), ("-1.E999", "overflows a double"), ("1.E308", "beyond 1e100"),
     ("1.5E+200", "beyond 1e100"), ("1.E100", "beyond 1e100"), ("9" * 120 + ".", "beyond 1e100")],
)  # fmt: skip
def test_step_reals_too_large_for_opencascade_are_refused(real, why, tmp_path, box_step):
    path = _with_point(box_step, tmp_path, f"(0.,{real},0.)")
    line = path.read_text().splitlines().index(f"#999999 = CARTESIAN_POINT('',(0.,{real},0.));") + 1
    with pytest.raises(CADError, match=rf"huge\.step: line {line}, entity #999999: the real .*{why}.*corrupt"):
        read_cad(path)


def test_every_real_set_to_1e308_is_refused_not_a_crash(tmp_path, box_step):
    # OpenCASCADE's STEP transfer segfaulted on such files
    text = _step_text(box_step)
    head, data = text.split("DATA;", 1)
    path = tmp_path / "all.step"
    path.write_text(head + "DATA;" + re.sub(r"(?<![#\w.'])-?\d+\.\d*(?:E[-+]?\d+)?", "1.E308", data))
    with pytest.raises(CADError, match=r"all\.step: line \d+, entity #\d+: the real 1\.E308 is beyond 1e100"):
        read_cad(path)


@pytest.mark.parametrize("real", ["1.E99", "-9.99E+99", "1.E-999", "1.E-300"])
def test_step_reals_below_1e100_pass_the_scan(real, tmp_path, box_step):
    path = _with_point(box_step, tmp_path, f"(0.,{real},0.)")
    assert len(read_cad(path)) == 6


def test_large_numbers_in_strings_and_names_are_not_reals(tmp_path, box_step):
    # a name holding '1.E999', digits inside an identifier-like string
    path = _with_point(box_step, tmp_path, "(0.,0.,0.)")
    text = path.read_text().replace("CARTESIAN_POINT('',(0.,0.,0.));", "CARTESIAN_POINT('p 1.E999 0d601',(0.,0.,0.));", 1)
    path.write_text(text)
    assert len(read_cad(path)) == 6


def test_iges_reals_too_large_are_refused(tmp_path, box_iges):
    lines = box_iges.read_bytes().split(b"\n")
    k = next(k for k, line in enumerate(lines) if line[72:73] == b"P" and b"0.," in line[:64])
    body = lines[k][:64].rstrip().replace(b"0.,", b"1.D999,", 1)
    assert len(body) <= 64
    lines[k] = body.ljust(64) + lines[k][64:]
    path = tmp_path / "huge.igs"
    path.write_bytes(b"\n".join(lines))
    with pytest.raises(CADError, match=rf"huge\.igs: line {k + 1}: the real 1\.D999 overflows a double"):
        read_cad(path)


def test_a_reader_that_crashes_is_a_cad_error(monkeypatch, tmp_path, box_step):
    # the child process dies as OpenCASCADE's transfer did on some corrupt files
    import nurbsgrid.occ.read as read

    def crash(path, fmt, strict=False):
        faulthandler.disable()  # no dump of the child's stack on the test's stderr
        os.kill(os.getpid(), signal.SIGSEGV)

    monkeypatch.setattr(read, "_read_here", crash)
    with pytest.raises(CADError, match=r"box\.step: OpenCASCADE's STEP reader crashed on this file \(SIGSEGV\)"):
        read_cad(box_step)


def test_a_reader_that_hangs_is_a_cad_error(monkeypatch, tmp_path, box_step):
    import nurbsgrid.occ.read as read

    monkeypatch.setattr(read, "_read_here", lambda path, fmt, strict=False: time.sleep(60))
    with pytest.raises(CADError, match=r"box\.step: OpenCASCADE's STEP reader did not finish in 1 s"):
        read_cad(box_step, timeout=1.0)


@pytest.mark.parametrize("name", ["wing", "m6"])
def test_isolated_read_equals_in_process_read(name):
    path = REPO / "models" / "wing.step" if name == "wing" else corpus_file("build123d/M6-1x12-countersunk-screw.step")
    child, here = read_cad(path), read_cad(path, isolated=False)
    assert (child.names, child.unit, len(child)) == (here.names, here.unit, len(here))
    for a, b in zip(child, here):
        sa, sb = FaceSurface(a), FaceSurface(b)
        assert sa.bounds == sb.bounds  # bit for bit: the binary BREP keeps every double
        u0, u1, v0, v1 = sa.bounds
        uv = np.stack(np.meshgrid(np.linspace(u0, u1, 5), np.linspace(v0, v1, 5), indexing="ij"), axis=-1)
        assert np.array_equal(sa.evaluate(uv), sb.evaluate(uv))
        assert a.wrapped.Orientation() == b.wrapped.Orientation()


def test_isolated_and_in_process_errors_say_the_same(tmp_path, box_step):
    path = tmp_path / "corrupt.step"
    path.write_text(_step_text(box_step).replace("ADVANCED_FACE", "ADVANCED_FAXE", 1))
    messages = []
    for isolated in (True, False):
        with pytest.raises(CADError) as info:
            read_cad(path, isolated=isolated, strict=True)
        messages.append(str(info.value))
        lenient = read_cad(path, isolated=isolated)
        messages.append(lenient.lost)
    assert messages[0] == messages[2] and messages[1] == messages[3]


def test_faces_opencascade_could_not_transfer_are_counted(tmp_path, box_step, box_iges):
    assert read_cad(box_step).unread == 0
    assert read_cad(box_iges).unread is None  # not counted for IGES
    # an OpenVSP file of 13 bare surfaces, one with every real of its own set to 1e30:
    # OpenCASCADE's transfer leaves that surface out, without an error
    text = corpus_file("afem/simple_wing.stp").read_text()
    surface = re.search(r"#\d+=B_SPLINE_SURFACE_WITH_KNOTS\(.*?\);", text, re.S).group(0)
    path = tmp_path / "lost.stp"
    path.write_text(text.replace(surface, re.sub(r"(?<![#\w.'])-?\d+\.\d*(?:E[-+]?\d+)?", "1.E30", surface)))
    lost = read_cad(path)
    assert (len(lost), lost.unread) == (12, 1)
    assert "1 unread" in repr(lost)


@pytest.mark.parametrize(("value", "why"), [("nan", "nan where a number should be"), ("1e+308", "the real 1e\\+308 is beyond 1e100")])
def test_brep_text_with_non_finite_or_huge_numbers_is_refused(value, why, tmp_path, box_brep):
    # OpenCASCADE's BREP reader loops forever on a NaN among the surfaces
    lines = box_brep.read_text().split("\n")
    k = lines.index(next(line for line in lines if line.startswith("Surfaces "))) + 1
    tokens = lines[k].split(" ")
    tokens[3] = value
    lines[k] = " ".join(tokens)
    path = tmp_path / "bad.brep"
    path.write_text("\n".join(lines))
    with pytest.raises(CADError, match=rf"bad\.brep: line {k + 1}: {why}"):
        read_cad(path)
