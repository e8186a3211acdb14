"""The ``nurbsgrid`` command: mesh, info, plot; bad input is one line and exit 2.

Most tests call :func:`nurbsgrid.cli.main` in-process on STEP files made here with
cadquery; a few run the installed ``nurbsgrid`` script and ``python -m nurbsgrid`` as
subprocesses, to see what a user sees. Models in ``models/`` are used when present.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from nurbsgrid import cli

ROOT = Path(__file__).resolve().parents[1]
MODELS = sorted((ROOT / "models").glob("*.step")) if (ROOT / "models").is_dir() else []
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


# --------------------------------------------------------------------------- fixtures


@pytest.fixture(scope="module")
def cad(tmp_path_factory):
    """STEP files: a filleted box (10 faces), a cylinder, a plate with a hole (faces 2
    and 4, with two wires, which one block cannot cover), and bad files: not CAD, empty,
    truncated, a text file."""
    import cadquery as cq

    d = tmp_path_factory.mktemp("cad")
    files = {"box": d / "box.step", "cylinder": d / "cylinder.step"}
    cq.exporters.export(cq.Workplane().box(2, 1, 0.5).edges("|Z").fillet(0.2), str(files["box"]))
    cq.exporters.export(cq.Workplane().cylinder(2, 0.5), str(files["cylinder"]))
    files["holed"] = d / "holed.step"
    cq.Workplane().box(2, 2, 0.5).faces(">Z").workplane().hole(0.5).val().exportStep(str(files["holed"]))
    files["notcad"] = d / "notcad.step"
    files["notcad"].write_text("this is not a STEP file\n")
    files["empty"] = d / "empty.step"
    files["empty"].write_bytes(b"")
    files["truncated"] = d / "truncated.step"
    files["truncated"].write_bytes(files["box"].read_bytes()[:3000])
    files["text"] = d / "notes.txt"
    files["text"].write_text("notes\n")
    files["missing"] = d / "missing.step"
    return files


def run(argv, capsys):
    """main(argv) in-process: (exit status, stdout, stderr)."""
    code = cli.main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def assert_one_line_error(code, err, *words):
    assert code == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1, f"expected one line on stderr, got:\n{err}"
    assert "error:" in lines[0] and "Traceback" not in err
    for w in words:
        assert w in lines[0], f"{w!r} not in {lines[0]!r}"


# --------------------------------------------------------------------------- the parser


def test_option_choices_are_the_library_tables():
    from nurbsgrid import options

    parser = cli.build_parser()
    mesh = next(a for a in parser._subparsers._actions if a.choices).choices["mesh"]
    choices = {a.dest: tuple(a.choices) for a in mesh._actions if a.choices}
    assert choices["space"] == options.SPACES
    assert choices["edge_measure"] == options.EDGE_MEASURES
    assert choices["interpolation"] == options.INTERPOLATIONS
    assert choices["derivatives"] == options.DERIVATIVES
    assert choices["derivative_scale"] == options.SCALES


@pytest.mark.parametrize(
    "text, faces",
    [("0", [0]), ("0,2-5", [0, 2, 3, 4, 5]), ("3, 1,3", [3, 1]), ("4-4", [4])],
)
def test_face_lists(text, faces):
    assert cli._faces(text) == faces


@pytest.mark.parametrize("text", ["", "a", "1-", "-1", "3-1", "1,,2", "0.5"])
def test_bad_face_lists_are_refused(text):
    import argparse

    with pytest.raises(argparse.ArgumentTypeError):
        cli._faces(text)


@pytest.mark.parametrize("text, size", [("41x31", (41, 31)), ("5X7", (5, 7)), ("2x2", (2, 2))])
def test_sizes(text, size):
    assert cli._size("NLxNM")(text) == size


@pytest.mark.parametrize(
    "argv, words",
    [
        (["mesh", "{box}", "-o", "{out}", "--shape", "41"], ["--shape", "NLxNM"]),
        (["mesh", "{box}", "-o", "{out}", "--shape", "1x5"], ["--shape", "at least 2"]),
        (["mesh", "{box}", "-o", "{out}", "--shape", "axb"], ["--shape"]),
        (["mesh", "{box}", "-o", "{out}", "--space", "chord"], ["--space", "chord"]),
        (["mesh", "{box}", "-o", "{out}", "--faces", "2-1"], ["--faces", "backwards"]),
        (["mesh", "{box}"], ["-o"]),
        (["mesh", "{box}", "-o", "{out}", "--encoding", "hex"], ["--encoding"]),
        (["plot", "{box}", "-o", "{out}", "--face", "x"], ["--face"]),
        (["frobnicate"], ["frobnicate"]),
    ],
)
def test_usage_errors_are_one_line_and_exit_2(argv, words, cad, tmp_path, capsys):
    out = tmp_path / "out.x"
    argv = [a.format(box=cad["box"], out=out) for a in argv]
    code, stdout, err = run(argv, capsys)
    assert_one_line_error(code, err, *words)
    assert not out.exists()


def test_help_exits_0(capsys):
    code, out, _ = run(["--help"], capsys)
    assert code == 0
    for command in ("mesh", "info", "plot"):
        assert command in out


def test_no_command_prints_help_and_exits_2(capsys):
    code, _, err = run([], capsys)
    assert code == 2 and "usage:" in err


def _modules_after(code: str) -> set[str]:
    script = f"import sys\n{code}\nprint('\\n'.join(sorted(sys.modules)))"
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, check=True)
    return set(done.stdout.split())


def test_help_imports_nothing_beyond_the_package_itself():
    """cli --help adds no module to what ``import nurbsgrid`` loads: no CAD, no plots."""
    base = _modules_after("import nurbsgrid")
    helped = _modules_after(
        "import contextlib, io\nfrom nurbsgrid.cli import main\n"
        "with contextlib.redirect_stdout(io.StringIO()):\n    main(['mesh', '--help'])"
    )
    extra = helped - base
    stdlib = {m for m in extra if m.split(".")[0].lstrip("_") in sys.stdlib_module_names or m.split(".")[0] in sys.stdlib_module_names}
    assert extra - stdlib <= {"nurbsgrid.cli", "nurbsgrid.options"}, extra


def test_help_loads_no_numerics():
    loaded = _modules_after("from nurbsgrid.cli import main")
    assert not {"numpy", "scipy", "numba", "cadquery", "OCP", "matplotlib"} & loaded
    assert {m for m in loaded if m.startswith("nurbsgrid")} == {
        "nurbsgrid", "nurbsgrid.errors", "nurbsgrid.options", "nurbsgrid.cli"
    }


# --------------------------------------------------------------------------- info


def test_info_lists_every_face_with_type_sides_and_verdict(cad, capsys):
    code, out, err = run(["info", cad["box"]], capsys)
    assert code == 0, err
    lines = out.strip().splitlines()
    assert "10 faces" in lines[0] and "unit mm" in lines[0]
    assert lines[1].split() == ["#", "name", "surface", "edges", "sides", "size", "grid"]
    rows = lines[2:]
    assert len(rows) == 10
    assert [r.split()[0] for r in rows] == [str(k) for k in range(10)]
    kinds = {r.split()[2] for r in rows}
    assert kinds == {"plane", "cylinder"}
    assert all(r.split()[-1] == "yes" for r in rows)


def test_info_says_why_a_face_cannot_be_gridded(cad, capsys):
    code, out, _ = run(["info", cad["cylinder"]], capsys)
    assert code == 0
    rows = out.strip().splitlines()[2:]
    assert "yes (periodic)" in rows[0]
    # its two caps: butterflies (a centre block and four around it), not one block
    assert all("yes, decomposed (a cap): butterfly, 5 blocks" in r for r in rows[1:])
    code, out, _ = run(["info", cad["holed"], "--background", "21x21"], capsys)
    rows = out.strip().splitlines()[2:]
    # the holed faces are not one block, and info shows the blocks mesh makes instead
    assert [k for k, r in enumerate(rows) if "(as one block: " in r] == [2, 4]
    for k in (2, 4):
        assert "yes, decomposed (1 hole): " in rows[k] and "blocks (" in rows[k]
        assert "(as one block: has 1 hole (2 wires)" in rows[k]
    assert not any("no: " in r for r in rows)


@pytest.mark.parametrize("model", MODELS, ids=[m.name for m in MODELS])
def test_info_on_the_models(model, capsys):
    code, out, err = run(["info", model], capsys)
    assert code == 0, err
    assert "face" in out.splitlines()[0]


# --------------------------------------------------------------------------- plot


def test_plot_draws_background_space_and_grid(cad, tmp_path, capsys):
    out = tmp_path / "face.png"
    code, stdout, err = run(["plot", cad["box"], "--face", "2", "-o", out,
                             "--background", "21x21", "--shape", "9x7", "--space", "foley"], capsys)  # fmt: skip
    assert code == 0, err
    assert out.read_bytes()[:8] == PNG_MAGIC
    assert out.stat().st_size > 10_000
    assert "face 2" in stdout and "foley" in stdout


@pytest.mark.parametrize(
    "file, extra, words",
    [
        ("missing", [], ["no such file"]),
        ("notcad", [], ["not a readable STEP"]),
        ("empty", [], ["empty"]),
        ("truncated", [], ["truncated.step"]),
        ("text", [], ["extension"]),
        ("box", ["--face", "10"], ["face index 10", "10 faces"]),
    ],
)
def test_plot_bad_input_is_one_line_exit_2_and_no_file(file, extra, words, cad, tmp_path, capsys):
    out = tmp_path / "face.png"
    code, _, err = run(["plot", cad[file], "-o", out, "--background", "11x11", "--shape", "5x5", *extra], capsys)
    assert_one_line_error(code, err, *words)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(
    "name, words",
    [("face.xyz", ["picture format"]), ("nodir/face.png", ["no directory"]), (".", ["directory"])],
)
def test_plot_bad_output_is_refused(name, words, cad, tmp_path, capsys):
    out = tmp_path / name
    code, _, err = run(["plot", cad["box"], "-o", out, "--background", "11x11", "--shape", "5x5"], capsys)
    assert_one_line_error(code, err, *words)
    assert list(tmp_path.iterdir()) == []


# --------------------------------------------------------------------------- mesh


@pytest.mark.parametrize(
    "file, words",
    [
        ("missing", ["no such file"]),
        ("notcad", ["not a readable STEP"]),
        ("empty", ["empty"]),
        ("truncated", ["truncated.step"]),
        ("text", ["extension"]),
    ],
)
def test_mesh_bad_input_is_one_line_exit_2_and_no_file(file, words, cad, tmp_path, capsys):
    out = tmp_path / "grid.x"
    code, _, err = run(["mesh", cad[file], "-o", out, "--shape", "5x5", "--background", "11x11"], capsys)
    assert_one_line_error(code, err, *words)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(
    "out, extra, words",
    [
        ("grid.unknown", [], ["cannot tell the format"]),
        ("grid.x", ["--format", "nope"], ["unknown format 'nope'"]),
        ("grid.cgns", ["--encoding", "ascii"], ["cgns", "encoding"]),
        ("nodir/grid.x", [], ["no directory"]),
    ],
)
def test_mesh_bad_output_is_refused_before_any_work(out, extra, words, cad, tmp_path, capsys, monkeypatch):
    import nurbsgrid as ng

    def never(*args, **kwargs):  # the output is checked before meshing starts
        raise AssertionError("mesh_cad called")

    monkeypatch.setitem(vars(ng), "mesh_cad", never)
    code, _, err = run(["mesh", cad["box"], "-o", tmp_path / out, *extra], capsys)
    assert_one_line_error(code, err, *words)
    assert list(tmp_path.iterdir()) == []


class _FakeResult:
    def __init__(self, grids, skipped, unit="mm", notes=()):
        self.grids, self.skipped, self.unit, self.notes = grids, skipped, unit, list(notes)


def _fake_grid(name, n=5):
    import nurbsgrid as ng

    x, y = np.meshgrid(np.linspace(0, 1, n), np.linspace(0, 2, n), indexing="ij")
    return ng.SurfaceGrid(np.stack([x, y, np.zeros_like(x)], axis=-1), name=name)


def test_mesh_passes_the_options_to_one_library_call(cad, tmp_path, capsys, monkeypatch):
    import nurbsgrid as ng

    calls = []

    def fake(path, shape, **kwargs):
        calls.append((path, shape, kwargs))
        return _FakeResult([_fake_grid("a"), _fake_grid("b")], [(3, "face3: it has a hole")],
                           notes=[(2, "face2: made in the uniform parameter space; in the centripetal space: ...")])

    monkeypatch.setitem(vars(ng), "mesh_cad", fake)
    out = tmp_path / "grid.x"
    code, stdout, err = run(["mesh", cad["box"], "-o", out, "--faces", "0,2-3", "--shape", "9x7",
                             "--background", "33x21", "--space", "centripetal", "--interpolation",
                             "bilinear", "--derivatives", "akima", "--derivative-scale", "spline",
                             "--edge-measure", "parameter", "--exact", "--encoding", "ascii",
                             "--precision", "single", "--no-space-fallback"], capsys)  # fmt: skip
    assert code == 0, err
    (path, shape, kwargs), = calls
    assert Path(path) == cad["box"] and tuple(shape) == (9, 7)
    progress = kwargs.pop("progress")
    assert progress is None  # stderr is not a terminal under pytest
    assert kwargs == dict(faces=[0, 2, 3], background=(33, 21), jobs=1, strict=False, options=ng.GridOptions(
        space="centripetal", edge_measure="parameter", interpolation="bilinear", derivatives="akima",
        derivative_scale="spline", exact=True, space_fallback=False))  # fmt: skip
    assert err.strip().splitlines() == [
        "nurbsgrid: face 3 skipped: face3: it has a hole",
        "nurbsgrid: face 2: face2: made in the uniform parameter space; in the centripetal space: ..."]
    assert "2 blocks" in stdout and "unit mm" in stdout
    blocks = ng.read_plot3d(out)
    assert len(blocks) == 2 and blocks[0].shape == (5, 5, 3)
    assert out.read_text().split()[0] == "2"  # ASCII, as asked


def test_mesh_with_no_griddable_face_writes_nothing(cad, tmp_path, capsys, monkeypatch):
    import nurbsgrid as ng

    skipped = [(0, "face0: a hole"), (1, "face1: zero area")]
    monkeypatch.setitem(vars(ng), "mesh_cad", lambda *a, **k: _FakeResult([], skipped))
    out = tmp_path / "grid.x"
    code, _, err = run(["mesh", cad["box"], "-o", out], capsys)
    # one line: why the first face failed, and how many more did
    assert_one_line_error(code, err, "no face could be gridded", "face 0: face0: a hole", "and 1 more faces")
    assert not out.exists()


def test_mesh_library_errors_become_one_line(cad, tmp_path, capsys, monkeypatch):
    import nurbsgrid as ng

    def fail(*args, **kwargs):
        raise ng.FaceError("face 12 is out of range: the file has 10 faces")

    monkeypatch.setitem(vars(ng), "mesh_cad", fail)
    out = tmp_path / "grid.x"
    code, _, err = run(["mesh", cad["box"], "-o", out, "--faces", "12"], capsys)
    assert_one_line_error(code, err, "out of range")
    assert not out.exists()


def test_unexpected_errors_are_one_line_and_keep_their_traceback_on_request(cad, tmp_path, capsys, monkeypatch):
    """A bug is not bad input (exit 1, not 2), and the command still prints no traceback;
    NURBSGRID_DEBUG=1 lets it through."""
    import nurbsgrid as ng

    def bug(*args, **kwargs):
        raise ZeroDivisionError("a bug")

    monkeypatch.setitem(vars(ng), "mesh_cad", bug)
    monkeypatch.delenv("NURBSGRID_DEBUG", raising=False)
    code, _, err = run(["mesh", str(cad["box"]), "-o", str(tmp_path / "g.x")], capsys)
    assert code == 1 and err.count("\n") == 1
    assert "internal error: ZeroDivisionError: a bug" in err and "Traceback" not in err
    assert not (tmp_path / "g.x").exists()
    monkeypatch.setenv("NURBSGRID_DEBUG", "1")
    with pytest.raises(ZeroDivisionError):
        cli.main(["mesh", str(cad["box"]), "-o", str(tmp_path / "g.x")])


def test_mesh_writes_one_block_per_face(cad, tmp_path, capsys):
    import nurbsgrid as ng

    out = tmp_path / "box.x"
    code, stdout, err = run(["mesh", cad["box"], "-o", out, "--shape", "9x7", "--background", "21x21"], capsys)
    assert code == 0, err
    blocks = ng.read_plot3d(out)
    assert len(blocks) == 10
    assert all(b.shape == (9, 7, 3) for b in blocks)
    assert "10 blocks" in stdout


def test_mesh_selected_faces(cad, tmp_path, capsys):
    import nurbsgrid as ng

    out = tmp_path / "some.x"
    code, _, err = run(["mesh", cad["box"], "-o", out, "--faces", "0,2-3", "--shape", "5x5",
                        "--background", "11x11"], capsys)  # fmt: skip
    assert code == 0, err
    assert len(ng.read_plot3d(out)) == 3


def test_mesh_writes_every_block_of_a_face_with_a_hole(cad, tmp_path, capsys):
    import nurbsgrid as ng

    out = tmp_path / "holed.x"
    code, _, err = run(["mesh", cad["holed"], "-o", out, "--shape", "5x5", "--background", "11x11"], capsys)
    assert code == 0 and "skipped" not in err
    result = ng.mesh_cad(cad["holed"], (5, 5), background=(11, 11))
    assert len(ng.read_plot3d(out)) == len(result.grids) > 7  # two faces in blocks, five in one


def test_mesh_skips_faces_it_cannot_grid_and_says_why(tmp_path, capsys):
    import cadquery as cq

    import nurbsgrid as ng

    # a blind hole in a ball: its flat bottom neither makes one block nor decomposes
    path = tmp_path / "ball.step"
    ball = cq.Solid.makeSphere(1.0).cut(cq.Solid.makeCylinder(0.3, 2, cq.Vector(0.5, 0, 0), cq.Vector(1, 0, 0)))
    ball.exportStep(str(path))
    out = tmp_path / "ball.x"
    code, _, err = run(["mesh", path, "-o", out, "--shape", "5x5", "--background", "21x21"], capsys)
    assert code == 0
    # four faces gridded: two in one block, the cap of two corners in four (half a
    # butterfly), the half of the sphere with the pole and the bite in three
    assert len(ng.read_plot3d(out)) == len(ng.mesh_cad(path, (5, 5), background=(21, 21)).grids) == 9
    skipped = err.strip().splitlines()
    assert len(skipped) == 1 and "skipped" in skipped[0] and "the background folds in (u, v)" in skipped[0]


def test_mesh_face_index_out_of_range(cad, tmp_path, capsys):
    out = tmp_path / "grid.x"
    code, _, err = run(["mesh", cad["box"], "-o", out, "--faces", "3,10"], capsys)
    assert_one_line_error(code, err, "10")
    assert not out.exists()


@pytest.mark.parametrize("model", MODELS, ids=[m.name for m in MODELS])
def test_mesh_the_models(model, tmp_path, capsys):
    import nurbsgrid as ng

    out = tmp_path / f"{model.stem}.x"
    # 33 points around the closed wing's sections, a background that resolves its edges
    code, _, err = run(["mesh", model, "-o", out, "--shape", "33x9", "--background", "61x61"], capsys)
    assert code == 0, err
    assert len(ng.read_plot3d(out)) >= 1


# --------------------------------------------------------------------------- as a user runs it


def _script() -> list[str]:
    exe = shutil.which("nurbsgrid")
    if exe is None:
        pytest.skip("the nurbsgrid script is not installed (pip install -e .)")
    return [exe]


def test_console_script_info(cad):
    done = subprocess.run([*_script(), "info", str(cad["box"])], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert "10 faces" in done.stdout


def test_python_m_nurbsgrid_bad_input_is_one_line_no_traceback(cad, tmp_path):
    out = tmp_path / "grid.png"
    env = dict(os.environ, PYTHONWARNINGS="ignore")
    done = subprocess.run([sys.executable, "-m", "nurbsgrid", "plot", str(cad["empty"]), "-o", str(out)],
                          capture_output=True, text=True, env=env)  # fmt: skip
    assert done.returncode == 2
    assert done.stderr.strip().splitlines() == [f"nurbsgrid: error: {cad['empty']}: empty file"]
    assert not out.exists()


def test_console_script_usage_error(cad, tmp_path):
    done = subprocess.run([*_script(), "mesh", str(cad["box"]), "-o", str(tmp_path / "g.x"), "--shape", "7"],
                          capture_output=True, text=True)  # fmt: skip
    assert done.returncode == 2
    assert len(done.stderr.strip().splitlines()) == 1 and "Traceback" not in done.stderr


@pytest.mark.parametrize(
    "extra, words",
    [
        (["--shape", "100000x100000"], ["10,000,010,201 points", "limit of 50,000,000"]),
        (["--spacing", "1e-9"], ["spacing 1e-09 asks for about", "limit of 50,000,000"]),
        (["--shape", "41x41", "--max-points", "1000"], ["limit of 1,000"]),
    ],
)
def test_requests_too_large_are_refused_before_any_work(extra, words, tmp_path, capsys):
    out = tmp_path / "w.x"
    code, _, err = run(["mesh", str(ROOT / "models" / "wing.step"), "-o", str(out), *extra], capsys)
    assert_one_line_error(code, err, *words)
    assert not out.exists()


def test_version():
    import nurbsgrid

    proc = subprocess.run([sys.executable, "-m", "nurbsgrid", "--version"], capture_output=True, text=True)
    assert proc.returncode == 0 and proc.stdout.strip() == f"nurbsgrid {nurbsgrid.__version__}"


def test_plot_help_names_only_its_own_options():
    proc = subprocess.run([sys.executable, "-m", "nurbsgrid", "plot", "--help"], capture_output=True, text=True)
    assert proc.returncode == 0
    assert "--spacing" not in proc.stdout and "--faces" not in proc.stdout and "--encoding" not in proc.stdout


def test_an_output_path_that_is_a_directory_says_so(tmp_path, capsys):
    code, _, err = run(["mesh", str(ROOT / "models" / "wing.step"), "-o", str(tmp_path)], capsys)
    assert_one_line_error(code, err, "is a directory")


def _sigint_default() -> None:
    """In a child before it runs: Ctrl-C's default disposition, as in a terminal's
    foreground. A process started in the background by a shell without job control
    (``cmd &`` in a script) inherits SIGINT ignored, and Python then leaves it so."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_DFL)


def test_ctrl_c_during_the_imports_exits_130_with_one_line(tmp_path):
    """SIGINT while the command still loads its libraries: sent as soon as numpy's
    extension is mapped into the process (whatever the machine's load), long before
    OCP, numba and the job."""
    import signal

    proc = subprocess.Popen(
        [sys.executable, "-m", "nurbsgrid", "mesh", str(ROOT / "models" / "wing.step"), "-o", str(tmp_path / "w.x")],
        stderr=subprocess.PIPE, stdout=subprocess.PIPE, text=True, preexec_fn=_sigint_default,
    )  # fmt: skip
    maps = Path(f"/proc/{proc.pid}/maps")
    deadline = time.monotonic() + 60.0
    while proc.poll() is None and time.monotonic() < deadline:
        try:
            if "_multiarray_umath" in maps.read_text():
                break
        except OSError:
            pass
        time.sleep(0.005)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    assert err.strip() == "nurbsgrid: interrupted"
    assert not (tmp_path / "w.x").exists()


def test_ctrl_c_while_the_command_itself_is_imported_is_one_line():
    """An interrupt while ``python -m nurbsgrid`` (and the ``nurbsgrid`` script, the
    same function) still imports the command's own module: status 130 and one line,
    not a traceback."""
    script = """
import runpy, sys

class Interrupting:
    def find_spec(self, name, path=None, target=None):
        if name == "nurbsgrid.options":
            raise KeyboardInterrupt
        return None

sys.meta_path.insert(0, Interrupting())
sys.argv = ["nurbsgrid", "--help"]
runpy.run_module("nurbsgrid", run_name="__main__")
"""
    proc = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 130, proc.stderr
    assert proc.stderr.strip() == "nurbsgrid: interrupted"
    assert proc.stdout == ""


def test_an_interrupt_a_library_swallows_still_stops_the_command_before_it_writes(tmp_path):
    """A library that catches the KeyboardInterrupt of a Ctrl-C (here the job itself,
    which carries on and returns its grids) does not make the command finish: it stops
    once the job returns, status 130 and one line, and writes nothing."""
    out = tmp_path / "w.x"
    script = f"""
import os, signal, sys
import nurbsgrid as ng

job = ng.mesh_cad

def swallowing(*args, **kwargs):
    try:
        os.kill(os.getpid(), signal.SIGINT)
        for _ in range(10 ** 6):  # the handler runs between bytecodes
            pass
    except BaseException:
        pass
    return job(*args, **kwargs)

ng.mesh_cad = swallowing
sys.argv = ["nurbsgrid", "mesh", {str(ROOT / "models" / "wing.step")!r}, "-o", {str(out)!r}, "--shape", "9x7"]
from nurbsgrid.cli import run
run()
"""
    proc = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=300,
                          preexec_fn=_sigint_default)  # fmt: skip
    assert proc.returncode == 130, proc.stderr
    assert proc.stderr.strip() == "nurbsgrid: interrupted"
    assert not out.exists()


def test_the_command_ends_at_once_after_its_streams_and_atexit_functions(tmp_path):
    """run() leaves by os._exit (the interpreter's teardown is skipped), but only
    after what was printed is flushed to a pipe and the atexit functions have run;
    the grid file is whole and the status is main()'s."""
    import plot3d

    out, mark = tmp_path / "w.x", tmp_path / "atexit-ran"
    script = f"""
import atexit, sys
from pathlib import Path
atexit.register(lambda: Path({str(mark)!r}).write_text("ran"))
sys.argv = ["nurbsgrid", "mesh", {str(ROOT / "models" / "wing.step")!r}, "-o", {str(out)!r}, "--shape", "9x7"]
print("before the command", end="")  # no newline: held in the buffer of a pipe
from nurbsgrid.cli import run
run()
"""
    env = {k: v for k, v in os.environ.items() if k != "PYTHONUNBUFFERED"}  # buffered, as a pipe's are
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, env=env)
    assert done.returncode == 0, done.stderr
    assert done.stdout.startswith("before the command") and "1 block, 63 points" in done.stdout
    assert mark.read_text() == "ran"
    (block,) = plot3d.read_plot3D(str(out))
    assert (block.IMAX, block.JMAX, block.KMAX) == (9, 7, 1)
    bad = subprocess.run([sys.executable, "-c", script.replace("9x7", "9")], capture_output=True, text=True, env=env)
    assert bad.returncode == 2 and "Traceback" not in bad.stderr


def test_spacing_reports_sewing_and_open_edges_and_writes_one_mesh_per_solid(tmp_path, capsys):
    import cadquery as cq
    import trimesh

    a = cq.Workplane().box(1.0, 1.0, 1.0).val()
    b = cq.Workplane().box(1.0, 1.0, 1.0).translate((1.0, 0.0, 0.0)).val()
    path = tmp_path / "two.step"
    cq.Compound.makeCompound([a, b]).exportStep(str(path))
    out = tmp_path / "two.stl"
    code, stdout, err = run(["mesh", str(path), "-o", str(out), "--spacing", "0.25", "--solids", "each"], capsys)
    assert code == 0, err
    assert "(solid 1): sewing at" in stdout and "open along 0 edges" in stdout
    for s in (0, 1):
        assert trimesh.load(tmp_path / f"two.solid{s}.stl").is_watertight
    assert not out.exists()
    # together: the two copies of each of the common wall's four edges are named
    code, stdout, err = run(["mesh", str(path), "-o", str(out), "--spacing", "0.25"], capsys)
    assert code == 0, err
    assert "non-manifold along 8 edges (shared by more than two faces, or two copies of one curve)" in stdout
    # each named with the point halfway along it: the wall's edges lie in x = 0.5
    import re

    where = re.findall(r"\d+ at \(([^,]+), [^,]+, [^)]+\)", stdout.split("non-manifold along")[1])
    assert len(where) == 8 and all(float(x) == pytest.approx(0.5) for x in where)
    code, _, err = run(["mesh", str(path), "-o", str(out), "--solids", "each"], capsys)
    assert_one_line_error(code, err, "need --spacing")


def test_plot_draws_the_blocks_of_a_decomposed_face(cad, tmp_path, capsys):
    out = tmp_path / "holed.png"
    code, stdout, err = run(["plot", cad["holed"], "--face", "2", "-o", out, "--shape", "21x21"], capsys)
    assert code == 0, err
    assert out.read_bytes()[:8] == PNG_MAGIC
    assert "face 2" in stdout and " blocks (" in stdout
