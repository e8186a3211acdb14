"""ng.write: the extension registry, options, input checks and atomic writes."""

from __future__ import annotations

import json
import os
import signal
import stat
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import nurbsgrid as ng
from nurbsgrid.grid import SurfaceGrid
from nurbsgrid.io import _base, formats, plot3d
from io_helpers import DOUBLE, curved_grid, two_blocks

EXTENSIONS = {
    ".x": "plot3d", ".xyz": "plot3d", ".p3d": "plot3d", ".g": "plot3d",
    ".cgns": "cgns", ".vts": "vts", ".vtm": "vtm", ".dat": "tecplot", ".tec": "tecplot",
    ".stl": "stl", ".obj": "obj", ".ply": "ply", ".glb": "glb", ".off": "off",
    ".vtu": "vtu", ".msh": "gmsh", ".su2": "su2",
}


@pytest.fixture
def blocks():
    return two_blocks()


def test_every_extension_of_the_design_is_registered():
    registered = {ext: fmt.name for ext, fmt in _base.FORMATS.items()}
    assert registered == EXTENSIONS
    assert set(formats()) == set(EXTENSIONS.values())


@pytest.mark.parametrize("ext", sorted(EXTENSIONS))
def test_every_format_writes_a_nonempty_file_and_no_leftovers(tmp_path, blocks, ext):
    grids = blocks[:1] if ext == ".vts" else blocks
    path = tmp_path / f"grid{ext}"
    ng.write(path, grids)
    assert path.stat().st_size > 0
    leftovers = [p.name for p in tmp_path.iterdir() if p.name.startswith(".")]
    assert leftovers == []


@pytest.mark.parametrize("ext", [".X", ".Cgns", ".STL"])
def test_extensions_are_case_insensitive(tmp_path, blocks, ext):
    ng.write(tmp_path / f"grid{ext}", blocks)


def test_format_argument_overrides_the_extension(tmp_path, blocks):
    path = tmp_path / "grid.bin"
    ng.write(path, blocks, format="plot3d", encoding="binary")
    assert plot3d.probe(path).encoding == "binary"
    ng.write(tmp_path / "grid.out", blocks, format=".x")
    ng.write(tmp_path / "grid.out2", blocks, format="xyz")


def test_unknown_extension_lists_the_known_ones(tmp_path, blocks):
    with pytest.raises(ng.FormatError) as info:
        ng.write(tmp_path / "grid.iges", blocks)
    message = str(info.value)
    assert "'.iges'" in message
    for ext in EXTENSIONS:
        assert ext in message
    assert not list(tmp_path.iterdir())


def test_missing_extension_is_a_format_error(tmp_path, blocks):
    with pytest.raises(ng.FormatError, match="no extension"):
        ng.write(tmp_path / "grid", blocks)


def test_unknown_format_name_lists_the_known_ones(tmp_path, blocks):
    with pytest.raises(ng.FormatError, match="unknown format 'fluent'.*plot3d"):
        ng.write(tmp_path / "grid.x", blocks, format="fluent")


def test_unknown_option_names_itself_and_the_allowed_ones(tmp_path, blocks):
    with pytest.raises(ng.OptionError) as info:
        ng.write(tmp_path / "grid.x", blocks, endian="big")
    message = str(info.value)
    assert "'endian'" in message
    for name in ("encoding", "precision", "byteorder", "iblank"):
        assert name in message
    assert not list(tmp_path.iterdir())


def test_format_without_options_says_so(tmp_path, blocks):
    with pytest.raises(ng.OptionError, match="su2 takes no option 'precision'; its options: none"):
        ng.write(tmp_path / "grid.su2", blocks, precision="single")


# --------------------------------------------------------------------------- input


def test_empty_list_is_an_input_error(tmp_path):
    with pytest.raises(ng.InputError, match="empty"):
        ng.write(tmp_path / "grid.x", [])
    assert not list(tmp_path.iterdir())


@pytest.mark.parametrize(
    "bad, words",
    [(np.zeros((4, 5)), "shape"), (np.zeros((4, 5, 2)), "shape"),
     (np.zeros((1, 5, 3)), "at least 2"), ([[1, 2], [3]], "not an array")],
    ids=["2d", "two-components", "one-line", "ragged"],
)
def test_malformed_block_is_an_input_error_naming_it(tmp_path, bad, words):
    with pytest.raises(ng.InputError, match=f"block 2 \\('block2'\\).*{words}"):
        ng.write(tmp_path / "grid.x", [curved_grid(3, 3), bad])
    assert not list(tmp_path.iterdir())


def test_nan_is_an_input_error_naming_the_block_and_point(tmp_path, blocks):
    points = curved_grid(4, 9)
    points[2, 6, 1] = np.nan
    grids = [blocks[0].points, blocks[0].points, points]
    with pytest.raises(ng.InputError, match=r"block 3 \('block3'\).*\(i, j\) = \(2, 6\)"):
        ng.write(tmp_path / "grid.cgns", grids)
    assert not list(tmp_path.iterdir())


def test_inf_is_an_input_error_too(tmp_path):
    points = curved_grid(4, 9)
    points[0, 1, 2] = np.inf
    with pytest.raises(ng.InputError, match=r"block 2 \('block2'\).*\(i, j\) = \(0, 1\)"):
        ng.write(tmp_path / "grid.stl", [curved_grid(3, 3), points])


def test_grids_of_another_type_are_an_input_error(tmp_path):
    with pytest.raises(ng.InputError, match="SurfaceGrid"):
        ng.write(tmp_path / "grid.x", {"wing": curved_grid(3, 3)})


def test_one_array_or_one_grid_writes_one_block(tmp_path):
    ng.write(tmp_path / "a.x", curved_grid(7, 5))
    ng.write(tmp_path / "b.x", SurfaceGrid(curved_grid(7, 5)))
    for name in ("a.x", "b.x"):
        (read,) = ng.read_plot3d(tmp_path / name)
        np.testing.assert_allclose(read, curved_grid(7, 5), rtol=0, atol=DOUBLE)


def test_arrays_are_named_by_position_and_names_made_unique():
    blocks = _base.as_blocks([curved_grid(3, 3), SurfaceGrid(curved_grid(3, 3), name="block1"),
                              SurfaceGrid(curved_grid(3, 3), name="block1")])
    assert [b.name for b in blocks] == ["block1", "block1_2", "block1_3"]


def test_blocks_are_float64_and_c_contiguous():
    (block,) = _base.as_blocks([np.asfortranarray(curved_grid(4, 3).astype(np.float32))])
    assert block.points.dtype == np.float64 and block.points.flags.c_contiguous


# --------------------------------------------------------------------------- atomic


@pytest.fixture
def failing_writer(monkeypatch):
    """Make the PLOT3D writer write part of its file, then fail."""

    def writer(path, blocks, **options):
        with open(path, "wb") as f:
            f.write(b"partial")
        raise OSError(28, "No space left on device")

    fmt = _base.FORMATS[".x"]
    monkeypatch.setitem(_base.FORMATS, ".x", _base.Format(fmt.name, fmt.extensions, writer, ()))


def test_failed_write_leaves_no_file(tmp_path, blocks, failing_writer):
    with pytest.raises(ng.FormatError, match="No space left on device"):
        ng.write(tmp_path / "grid.x", blocks)
    assert not list(tmp_path.iterdir())


def test_failed_write_keeps_the_existing_file(tmp_path, blocks, failing_writer):
    path = tmp_path / "grid.x"
    path.write_bytes(b"the previous grid")
    with pytest.raises(ng.FormatError):
        ng.write(path, blocks)
    assert path.read_bytes() == b"the previous grid"
    assert [p.name for p in tmp_path.iterdir()] == ["grid.x"]


def test_bad_option_value_keeps_the_existing_file(tmp_path, blocks):
    path = tmp_path / "grid.x"
    ng.write(path, blocks)
    before = path.read_bytes()
    with pytest.raises(ng.OptionError):
        ng.write(path, blocks, precision="half")
    assert path.read_bytes() == before
    assert [p.name for p in tmp_path.iterdir()] == ["grid.x"]


def test_interrupted_write_leaves_no_temporary_file(tmp_path, blocks, monkeypatch):
    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    fmt = _base.FORMATS[".cgns"]
    monkeypatch.setitem(_base.FORMATS, ".cgns",
                        _base.Format(fmt.name, fmt.extensions, interrupted, ()))
    with pytest.raises(KeyboardInterrupt):
        ng.write(tmp_path / "grid.cgns", blocks)
    assert not list(tmp_path.iterdir())


def test_overwrite_replaces_the_file(tmp_path, blocks):
    path = tmp_path / "grid.x"
    ng.write(path, blocks)
    ng.write(path, curved_grid(3, 3))
    assert len(ng.read_plot3d(path)) == 1


def test_new_file_gets_the_usual_permissions(tmp_path, blocks):
    umask = os.umask(0o022)
    try:
        ng.write(tmp_path / "grid.x", blocks)
    finally:
        os.umask(umask)
    assert stat.S_IMODE((tmp_path / "grid.x").stat().st_mode) == 0o644


def test_overwritten_file_keeps_its_permissions(tmp_path, blocks):
    path = tmp_path / "grid.x"
    path.write_bytes(b"old")
    path.chmod(0o600)
    ng.write(path, blocks)
    assert stat.S_IMODE(path.stat().st_mode) == 0o600


def test_missing_directory_is_a_format_error(tmp_path, blocks):
    with pytest.raises(ng.FormatError, match="cannot write.*No such file or directory"):
        ng.write(tmp_path / "missing" / "grid.x", blocks)


@pytest.mark.parametrize("ext, module", [(".stl", "trimesh"), (".msh", "meshio"),
                                         (".cgns", "h5py")])
def test_missing_optional_library_is_a_format_error_naming_it(tmp_path, blocks, monkeypatch,
                                                             ext, module):
    monkeypatch.setitem(sys.modules, module, None)  # makes "import module" fail
    with pytest.raises(ng.FormatError, match=f"needs the {module} package"):
        ng.write(tmp_path / f"grid{ext}", blocks)
    assert not list(tmp_path.iterdir())


def test_import_nurbsgrid_does_not_import_the_format_libraries():
    code = (
        "import sys, nurbsgrid; "
        "print(sorted(m for m in ('h5py', 'trimesh', 'meshio', 'vtk') if m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout
    assert out.strip() == "[]"


# --------------------------------------------------------------------------- I/O errors

# Writes every format under a file size limit (SIGXFSZ ignored, so a write past the
# limit fails with EFBIG): each must raise a FormatError naming the file and the
# error, keep the old file and leave no temporary; the process must go on (HDF5 used
# to report success, leave a corrupt file and crash at exit).
_FSIZE_SCRIPT = r"""
import json, os, resource, signal, sys
sys.path.insert(0, {tests!r})
import nurbsgrid as ng
from io_helpers import curved_grid
from nurbsgrid.grid import SurfaceGrid
directory = {directory!r}
out = {{}}
for ext in {exts!r}:
    small = [SurfaceGrid(curved_grid(3, 3), name="old")]
    big = [SurfaceGrid(curved_grid(120, 90, offset=k), name=f"b{{k}}") for k in range(2)]
    if ext == ".vts":
        big = big[:1]
    path = os.path.join(directory, "grid" + ext)
    ng.write(path, small)
    resource.setrlimit(resource.RLIMIT_FSIZE, (1 << 16, resource.RLIM_INFINITY))
    try:
        ng.write(path, big)
        out[ext] = "no error"
    except ng.FormatError as exc:
        out[ext] = "FormatError: " + str(exc)
    except BaseException as exc:
        out[ext] = type(exc).__name__ + ": " + str(exc)
    resource.setrlimit(resource.RLIMIT_FSIZE, (resource.RLIM_INFINITY, resource.RLIM_INFINITY))
print(json.dumps(out))
"""


def _write_all(directory):
    for ext in sorted(EXTENSIONS):
        ng.write(directory / f"grid{ext}", [SurfaceGrid(curved_grid(3, 3), name="old")])


def _tree(directory):
    return {p.relative_to(directory).as_posix(): p.read_bytes()
            for p in sorted(directory.rglob("*")) if p.is_file()}


def test_file_size_limit_is_a_format_error_and_keeps_every_old_file(tmp_path):
    pytest.importorskip("resource")
    written = tmp_path / "expected"
    written.mkdir()
    _write_all(written)
    before = _tree(written)
    script = _FSIZE_SCRIPT.format(tests=str(Path(__file__).parent), directory=str(tmp_path),
                                  exts=sorted(EXTENSIONS))
    done = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, timeout=300, check=False,
        preexec_fn=lambda: signal.signal(signal.SIGXFSZ, signal.SIG_IGN),
    )
    assert done.returncode == 0, done.stderr[-2000:]
    results = json.loads(done.stdout)
    for ext in sorted(EXTENSIONS):
        message = results[ext]
        path = tmp_path / f"grid{ext}"
        assert message.startswith("FormatError: "), (ext, message)
        assert f"cannot write {str(path)!r}" in message, (ext, message)
        # numpy's tofile (meshio's binary writers) reports a short write, no errno.
        assert "File too large" in message or "short write" in message, (ext, message)
    after = _tree(tmp_path)
    # The old files, byte for byte (the .vtm's folder has another name here).
    for name, data in before.items():
        if "/" not in name and not name.endswith(".vtm"):
            assert after[name] == data, name
    assert not [name for name in after if name.startswith(".") or "/." in name]
    vtm_folders = [p for p in tmp_path.iterdir() if p.is_dir() and p.name.startswith("grid_")]
    assert len(vtm_folders) == 1 and len(list(vtm_folders[0].iterdir())) == 1


def test_failing_fsync_is_a_format_error_and_keeps_the_old_file(tmp_path, blocks, monkeypatch):
    path = tmp_path / "grid.dat"
    ng.write(path, blocks)
    before = path.read_bytes()

    def failing(fd):
        raise OSError(5, "Input/output error")

    monkeypatch.setattr(_base.os, "fsync", failing)
    expect = r"cannot write .*grid\.dat.*Input/output error \(EIO\)"
    with pytest.raises(ng.FormatError, match=expect):
        ng.write(path, curved_grid(9, 9))
    assert path.read_bytes() == before
    assert [p.name for p in tmp_path.iterdir()] == ["grid.dat"]


def test_hdf5_failure_is_a_format_error_naming_the_file(tmp_path, blocks, monkeypatch):
    from nurbsgrid.io import cgns

    path = tmp_path / "grid.cgns"
    ng.write(path, blocks)
    before = path.read_bytes()

    def failing(*args, **kwargs):
        raise RuntimeError("Can't decrement id ref count (file write failed)")

    monkeypatch.setattr(cgns, "_build", failing)
    with pytest.raises(ng.FormatError, match=r"cannot write .*grid\.cgns.*HDF5 failed: Can't"):
        ng.write(path, curved_grid(9, 9))
    assert path.read_bytes() == before
    assert [p.name for p in tmp_path.iterdir()] == ["grid.cgns"]


# --------------------------------------------------------------------------- stale temporaries


def _dead_pid():
    child = subprocess.Popen([sys.executable, "-c", "pass"])
    child.wait()
    return child.pid


def _temp_of(path, pid, host=None, start=0):
    name = f".{path.name}.ng-{host or _base._host()}-{pid}-{start}-0123abcd.tmp"
    (path.parent / name).write_bytes(b"partial")
    return path.parent / name


def test_temporaries_of_dead_writers_go_with_the_next_write(tmp_path, blocks):
    path = tmp_path / "grid.x"
    stale = [_temp_of(path, _dead_pid()), _temp_of(path, _dead_pid())]
    folder = path.parent / f".{path.name}.ng-{_base._host()}-{_dead_pid()}-0-00ff00ff.d"
    folder.mkdir()
    (folder / "piece").write_bytes(b"x")
    ng.write(path, blocks)
    assert not any(p.exists() for p in stale)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["grid.x"]


def test_temporaries_of_live_or_remote_writers_are_kept(tmp_path, blocks):
    path = tmp_path / "grid.x"
    sleeper = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    try:
        live = _temp_of(path, sleeper.pid, start=_base._start_time(sleeper.pid) or 0)
        remote = _temp_of(path, _dead_pid(), host="00000000" if _base._host() != "00000000"
                          else "11111111")
        other_target = _temp_of(tmp_path / "other.x", _dead_pid())
        ng.write(path, blocks)
        assert live.exists() and remote.exists() and other_target.exists()
    finally:
        sleeper.kill()
        sleeper.wait()


def test_reused_pid_is_a_dead_writer(tmp_path, blocks):
    # The pid is alive but was started at another time: its writer is gone.
    path = tmp_path / "grid.x"
    start = _base._start_time(os.getpid())
    if start is None:
        pytest.skip("no /proc: process start times are not known")
    reused = _temp_of(path, os.getppid(), start=1)
    ng.write(path, blocks)
    assert not reused.exists()


# --------------------------------------------------------------------------- signals

_SLOW_WRITE = r"""
import sys
sys.path.insert(0, {tests!r})
import nurbsgrid as ng
from io_helpers import curved_grid
print("writing", flush=True)
ng.write({path!r}, [curved_grid(700, 600, offset=k) for k in range(3)], encoding="ascii")
print("written", flush=True)
"""


@pytest.mark.parametrize("name", ["SIGTERM", "SIGHUP"])
def test_sigterm_and_sighup_remove_the_temporary_and_end_the_process(tmp_path, blocks, name):
    path = tmp_path / "grid.x"
    ng.write(path, blocks)
    before = path.read_bytes()
    script = _SLOW_WRITE.format(tests=str(Path(__file__).parent), path=str(path))
    child = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE,
                             stderr=subprocess.PIPE, text=True)
    try:
        assert child.stdout.readline() == "writing\n"
        deadline = time.monotonic() + 120
        while not [p for p in tmp_path.iterdir() if p.name.startswith(".grid.x.")]:
            assert child.poll() is None and time.monotonic() < deadline
            time.sleep(0.005)
        child.send_signal(getattr(signal, name))
        _, err = child.communicate(timeout=120)
    finally:
        child.kill()
    assert child.returncode == -getattr(signal, name), err
    assert err == ""  # no traceback
    assert path.read_bytes() == before
    assert [p.name for p in tmp_path.iterdir()] == ["grid.x"]


def test_a_signal_the_program_ignores_stays_ignored(tmp_path, blocks):
    path = tmp_path / "grid.x"
    previous = signal.signal(signal.SIGHUP, signal.SIG_IGN)
    try:
        seen = []
        original = _base.FORMATS[".x"].writer

        def writer(target, grids, **options):
            seen.append(signal.getsignal(signal.SIGHUP))
            os.kill(os.getpid(), signal.SIGHUP)  # ignored: the write goes on
            original(target, grids, **options)

        fmt = _base.FORMATS[".x"]
        _base.FORMATS[".x"] = _base.Format(fmt.name, fmt.extensions, writer, fmt.options)
        try:
            ng.write(path, blocks)
        finally:
            _base.FORMATS[".x"] = fmt
    finally:
        signal.signal(signal.SIGHUP, previous)
    assert seen == [signal.SIG_IGN]
    assert len(ng.read_plot3d(path)) == 2
    assert signal.getsignal(signal.SIGTERM) is signal.SIG_DFL
