"""Kernels run uncompiled or compiled with the same results; no writable numba cache,
or a corrupt one, never crashes: compile in memory, warn once.

Each case runs in a fresh interpreter (numba decides about its cache at import). A
directory nobody can write into is a path below a regular file: chmod does not stop
root, who runs CI here.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import numba
import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[1]

GENERATE = """
import numpy as np
import nurbsgrid as ng
a, b = np.meshgrid(np.linspace(-0.9, 0.9, 21), np.linspace(-0.7, 0.7, 17), indexing="ij")
p = 2.0 * np.stack([np.cos(b) * np.cos(a), np.cos(b) * np.sin(a), np.sin(b)], axis=-1)
g = ng.generate(ng.BackgroundGrid(p), (15, 13))
print(repr(float(g.points.sum())), g.stats.failures)
"""


SMALL = """
import sys
import numpy as np
import nurbsgrid as ng
a, b = np.meshgrid(np.linspace(-0.9, 0.9, 9), np.linspace(-0.7, 0.7, 7), indexing="ij")
p = 2.0 * np.stack([np.cos(b) * np.cos(a), np.cos(b) * np.sin(a), np.sin(b)], axis=-1)
g = ng.generate(ng.BackgroundGrid(p), (5, 4))
print(repr(float(g.points.sum())), "numba" in sys.modules)
"""


BIG = """
import sys
import numpy as np
import nurbsgrid as ng
a, b = np.meshgrid(np.linspace(-0.9, 0.9, 101), np.linspace(-0.7, 0.7, 101), indexing="ij")
p = 2.0 * np.stack([np.cos(b) * np.cos(a), np.cos(b) * np.sin(a), np.sin(b)], axis=-1)
g = ng.generate(ng.BackgroundGrid(p), (121, 121))
print("numba" in sys.modules, g.stats.failures)
"""


ONE_FACE = """
import sys
from nurbsgrid.cli import main
code = main([sys.argv[1], sys.argv[2], "-o", sys.argv[3], "--shape", "21x21"])
print(code, "numba" in sys.modules)
"""


def _modes(monkeypatch, fn):
    """fn() uncompiled and compiled."""
    from nurbsgrid import _jit

    out = []
    for mode in ("python", "numba"):
        monkeypatch.setattr(_jit, "MODE", mode)
        out.append(fn())
    return out


def _same(a, b) -> None:
    for x, y in zip(a if isinstance(a, tuple) else (a,), b if isinstance(b, tuple) else (b,)):
        x, y = np.asarray(x), np.asarray(y)
        assert x.dtype == y.dtype and x.shape == y.shape
        assert np.array_equal(x, y, equal_nan=True), np.abs(x - y).max()


def _background(ni=23, nj=19) -> np.ndarray:
    a, b = np.meshgrid(np.linspace(-0.9, 0.9, ni) ** 3, np.linspace(-0.7, 0.7, nj), indexing="ij")
    return 2.0 * np.stack([np.cos(b) * np.cos(a), np.cos(b) * np.sin(a), np.sin(b) + 0.1 * a * b], axis=-1)


@pytest.mark.parametrize("kind", ["bilinear", "bicubic"])
def test_patch_kernels_are_bitwise_the_same_uncompiled_and_compiled(monkeypatch, kind):
    from nurbsgrid.patches import evaluate, evaluate_derivatives, hermite_data

    p = _background()
    rng = np.random.default_rng(3)
    i, j = rng.integers(0, 22, 300), rng.integers(0, 18, 300)
    s, t = rng.uniform(0, 1, 300), rng.uniform(0, 1, 300)
    s[:20], t[20:40] = 0.0, 1.0
    data = _modes(monkeypatch, lambda: hermite_data(p, p, "cubic")) if kind == "bicubic" else [p, p]
    _same(*data)  # the not-a-knot slopes
    _same(*_modes(monkeypatch, lambda: evaluate(data[0], i, j, s, t, kind)))
    _same(*_modes(monkeypatch, lambda: evaluate_derivatives(data[0], i, j, s, t, kind)))


@pytest.mark.parametrize("shape", [(3, 19), (4, 5), (101, 7)])
def test_not_a_knot_slopes_are_bitwise_the_same_vectorized_and_compiled(monkeypatch, shape):
    from nurbsgrid.patches import hermite_data

    p = _background(*shape)
    _same(*_modes(monkeypatch, lambda: hermite_data(p, p, "cubic")))
    _same(*_modes(monkeypatch, lambda: hermite_data(p[..., :2], p, "cubic")))


def test_search_and_tfi_are_bitwise_the_same_uncompiled_and_compiled(monkeypatch):
    from nurbsgrid.locate import locate
    from nurbsgrid.parameter_space import parameterize
    from nurbsgrid.tfi import tfi

    U, V = parameterize(_background(), "arclength")
    u, v = np.linspace(0, 1, 17), np.linspace(0, 1, 13)
    g = np.linspace(0, 1, 17) ** 1.3
    h = np.linspace(0, 1, 13) ** 0.8
    sides = (np.stack([0 * v, v], -1), np.stack([0 * v + 1, v], -1), np.stack([u, 0 * u], -1), np.stack([u, 0 * u + 1], -1))
    w = _modes(monkeypatch, lambda: tfi(*sides, g, g, h, h))
    _same(*w)
    off = w[0].copy()
    off[3, 4] = (1.5, 0.5)  # one point off the background: the whole search, not found
    for points in (w[0], off, w[0].reshape(-1, 2)):
        _same(*_modes(monkeypatch, lambda: tuple(locate(U, V, points))))


def test_patch_corners_are_bitwise_the_same_uncompiled_and_compiled(monkeypatch):
    from nurbsgrid.errors import FoldedParameterSpaceError
    from nurbsgrid.parameter_space import check_unfolded

    def outcome(U, V):  # the reflex corners, or the error's message
        try:
            return check_unfolded(U, V)
        except FoldedParameterSpaceError as exc:
            return str(exc)

    rng = np.random.default_rng(9)
    base = np.stack(np.meshgrid(np.linspace(0, 1, 31), np.linspace(0, 1, 27), indexing="ij"), -1)
    kinds = set()
    for noise in (0.0, 0.003, 0.006, 0.01, 0.03):  # a 1/30 spacing moved at random
        U, V = np.moveaxis(base + rng.normal(0, noise, base.shape), -1, 0)
        if noise == 0.0:
            U[0], V[0] = U[0, 0], V[0, 0]  # a pole along the first line
        python, compiled = _modes(monkeypatch, lambda: outcome(U, V))
        if isinstance(python, str):
            assert python == compiled
            kinds.add("folds")
        else:
            _same(python, compiled)
            kinds.add("concave" if (python >= 0).any() else "convex")
    assert kinds == {"convex", "concave", "folds"}, kinds


def _fold_grids() -> list[np.ndarray]:
    """Grids for the fold checks: smooth, folded, with a pole, a collapsed row, a
    repeated point, at random, with knife points."""
    rng = np.random.default_rng(12)
    smooth = _background(17, 13)
    folded = smooth.copy()
    folded[8:11, 5:8, 2] += 0.8  # a spike: its cells turn over
    pole = smooth.copy()
    pole[0] = pole[0, 6]  # the line i = 0 collapsed to a point
    flat = smooth.copy()
    flat[6] = flat[5]  # a row of cells of zero area
    repeat = smooth.copy()
    repeat[4, 3] = repeat[4, 4]  # a side of zero length
    noisy = rng.normal(size=(9, 11, 3))
    big = smooth * 2.0**80  # scaled to near 1 first
    knife = smooth.copy()
    knife[5:9, 0] = knife[3::-1, 0]  # the line j = 0 back along itself from i = 4
    knife[0, 6:10] = knife[0, 4:0:-1]  # and i = 0 from j = 5
    lattice = rng.integers(0, 3, size=(6, 7, 3)).astype(float)  # many lines back along themselves
    return [smooth, folded, pole, flat, repeat, noisy, big, knife, lattice, smooth[:2], smooth[:, :2], smooth[:3, :3]]


def test_fold_kernels_are_bitwise_the_same_uncompiled_and_compiled(monkeypatch):
    from nurbsgrid.metrics import _fold_cells, _scaled, fold_mask, knife_points
    from nurbsgrid.metrics import cells_turned

    rng = np.random.default_rng(13)
    background = _background(12, 10)
    seen = set()
    for p in _fold_grids():
        masks = _modes(monkeypatch, lambda: fold_mask(p))
        _same(*masks)
        knives = _modes(monkeypatch, lambda: knife_points(p))
        _same(*knives)
        q = _scaled(p)

        def parts():
            nl, nm = q.shape[:2]
            out = (np.zeros((nl - 1, nm - 1), bool), np.empty((3, nl - 1, nm - 1)), np.empty((nl - 1, nm - 1), bool),
                   np.empty((nl - 1, nm - 2), bool), np.empty((nl - 2, nm - 1), bool))  # fmt: skip
            common = _fold_cells(q, *out)
            return (np.array(common),) + (out if common else out[1:])

        _same(*_modes(monkeypatch, parts))
        i = rng.integers(0, 11, (p.shape[0] - 1, p.shape[1] - 1)).astype(np.int32)
        j = rng.integers(0, 9, (p.shape[0] - 1, p.shape[1] - 1)).astype(np.int32)

        def turned():
            out = np.empty(i.shape, bool)
            cells_turned(np.ascontiguousarray(p), background, i, j, out)
            return out

        result = _modes(monkeypatch, turned)
        _same(*result)
        b = background  # the patches' normals cell by cell, as grid_folds had them
        cell = np.cross(p[1:, 1:] - p[:-1, :-1], p[:-1, 1:] - p[1:, :-1])
        patch = np.cross(b[i + 1, j + 1] - b[i, j], b[i, j + 1] - b[i + 1, j])
        dot = np.einsum("...k,...k->...", cell, patch)
        _same(result[0], dot < -0.5 * np.linalg.norm(cell, axis=-1) * np.linalg.norm(patch, axis=-1))
        seen.update({"folds"} if masks[0].any() else set(), {"turned"} if result[0].any() else set(),
                    {"knife"} if knives[0].any() else set())  # fmt: skip
    assert seen == {"folds", "turned", "knife"}


def test_bspline_points_are_bitwise_the_same_uncompiled_and_compiled(monkeypatch):
    from nurbsgrid.occ.read import read_cad
    from nurbsgrid.occ.surface import FaceSurface

    surface = FaceSurface(read_cad(REPO / "models" / "wing.step").occ_faces[0])
    assert surface.kind == "Geom_BSplineSurface"
    umin, umax, vmin, vmax = surface.bounds
    rng = np.random.default_rng(5)
    uv = np.stack([rng.uniform(umin - 0.1, umax + 0.1, 500), rng.uniform(vmin - 0.1, vmax + 0.1, 500)], -1)
    uv[:4] = [(umin, vmin), (umax, vmax), (umin, vmax), (umax, vmin)]
    _same(*_modes(monkeypatch, lambda: surface.evaluate(uv)))


def test_bspline_derivatives_are_ndbsplines_bit_for_bit_uncompiled_and_compiled(monkeypatch):
    from scipy.interpolate import NdBSpline

    from nurbsgrid.occ.read import read_cad
    from nurbsgrid.occ.surface import FaceSurface

    surface = FaceSurface(read_cad(REPO / "models" / "wing.step").occ_faces[0])
    spline = surface._eval
    umin, umax, vmin, vmax = surface.bounds
    rng = np.random.default_rng(6)
    uv = np.stack([rng.uniform(umin - 0.1, umax + 0.1, 300), rng.uniform(vmin - 0.1, vmax + 0.1, 300)], -1)
    knots = np.stack(np.meshgrid(np.unique(spline.knots[0]), np.unique(spline.knots[1]), indexing="ij"), -1)
    uv = np.concatenate([uv, knots.reshape(-1, 2), [(np.nan, vmin), (umin, np.nan)]])
    reference = NdBSpline(spline.knots, spline.coef, spline.degrees, extrapolate=True)
    for order in (1, 2):
        d = _modes(monkeypatch, lambda: surface.derivatives(uv, order))
        _same(*d)
        expected = np.zeros_like(d[0])
        for k in range(order + 1):
            for l in range(order + 1):
                if k <= spline.degrees[0] and l <= spline.degrees[1]:
                    expected[:, k, l] = reference(uv, nu=(k, l))
        _same(d[0], expected)  # the same operations as scipy's, in its order


def test_bspline_projection_is_bitwise_the_same_uncompiled_and_compiled(monkeypatch):
    from nurbsgrid.occ.read import read_cad
    from nurbsgrid.occ.surface import FaceSurface

    surface = FaceSurface(read_cad(REPO / "models" / "wing.step").occ_faces[0])
    umin, umax, vmin, vmax = surface.bounds
    rng = np.random.default_rng(7)
    uv = np.stack([rng.uniform(umin, umax, 12), rng.uniform(vmin, vmax, 12)], -1)
    points = surface.evaluate(uv) + rng.normal(scale=0.05, size=(12, 3))
    points[0] = np.nan  # no foot point: its distance NaN, in both modes
    guess = uv + rng.normal(scale=0.02, size=(12, 2))
    _same(*_modes(monkeypatch, lambda: surface.project(points, guess)))


def test_bspline_curve_derivatives_are_bitwise_the_same_uncompiled_and_compiled(monkeypatch):
    from nurbsgrid.occ.surface import _curve_derivatives

    rng = np.random.default_rng(8)
    for degree in (1, 2, 3, 8, 22):
        # clamped, a repeated interior knot and one of full multiplicity (a kink)
        t = np.concatenate([[0.0] * (degree + 1), [0.2, 0.5, 0.5], [0.7] * degree, [1.0] * (degree + 1)])
        coef = rng.normal(size=(len(t) - degree - 1, 3))
        x = np.concatenate([rng.uniform(-0.2, 1.2, 300), np.unique(t), [np.nan]])
        for order in (0, 1, 3):
            def run():
                out = np.empty((len(x), order + 1, 3))
                _curve_derivatives(t, degree, coef, x, order, out)
                return out

            _same(*_modes(monkeypatch, run))


def test_background_sampling_is_bitwise_the_same_uncompiled_and_compiled(monkeypatch):
    from nurbsgrid.occ.read import read_cad
    from nurbsgrid.occ.sample import _inside_polygon, sample_face

    face = read_cad(REPO / "models" / "wing.step").occ_faces[0]
    # the Coons patch, its fold scan and the polygon test, then the surface's points
    _same(*_modes(monkeypatch, lambda: tuple((lambda g: (g.uv, g.points))(sample_face(face, (23, 19))))))
    rng = np.random.default_rng(8)
    angle = np.sort(rng.uniform(0, 2 * np.pi, 40))
    polygon = np.stack([np.cos(angle), np.sin(angle)], -1) * rng.uniform(0.3, 1.0, (40, 1))
    points = rng.uniform(-1, 1, (500, 2))
    points[:40] = polygon  # on its vertices
    _same(*_modes(monkeypatch, lambda: _inside_polygon(polygon, points)))


def test_a_small_job_runs_uncompiled_without_numba_with_the_compiled_result(tmp_path):
    auto = run(SMALL, environment(NURBSGRID_JIT="auto", NUMBA_CACHE_DIR=str(tmp_path)), tmp_path)
    compiled = run(SMALL, environment(NUMBA_CACHE_DIR=str(tmp_path)), tmp_path)
    assert auto.returncode == 0 and compiled.returncode == 0, auto.stderr + compiled.stderr
    assert auto.stdout.split()[1] == "False" and compiled.stdout.split()[1] == "True"
    assert auto.stdout.split()[0] == compiled.stdout.split()[0]
    big = run(BIG, environment(NURBSGRID_JIT="auto", NUMBA_CACHE_DIR=str(tmp_path)), tmp_path)
    assert big.returncode == 0 and big.stdout.split() == ["True", "0"], big.stderr


def test_the_one_face_command_runs_without_numba(tmp_path):
    # its kernels run uncompiled, the heavy ones vectorized: numba's import and set-up
    # would cost more than they do
    out = tmp_path / "wing.x"
    args = ["-c", ONE_FACE, "mesh", str(REPO / "models" / "wing.step"), str(out)]
    done = run(args, environment(NURBSGRID_JIT="auto", NUMBA_CACHE_DIR=str(tmp_path)), tmp_path)
    assert done.returncode == 0 and done.stdout.split()[-2:] == ["0", "False"], done.stderr
    assert out.stat().st_size > 0


def run(code_or_args: str | list[str], env: dict[str, str], cwd: Path) -> subprocess.CompletedProcess:
    args = [sys.executable, "-c", code_or_args] if isinstance(code_or_args, str) else [sys.executable, *code_or_args]
    return subprocess.run(args, env=env, cwd=cwd, capture_output=True, text=True, timeout=600)


def environment(**changes: str) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if not k.startswith("NUMBA_")}
    # compiled even where the work is small enough to run uncompiled (nurbsgrid._jit)
    env.update({"PYTHONPATH": str(REPO), "PYTHONDONTWRITEBYTECODE": "1", "NURBSGRID_JIT": "numba", **changes})
    return env


def unwritable(tmp_path: Path) -> Path:
    blocker = tmp_path / "a-file"
    blocker.write_text("")
    return blocker / "cache"


def warning_lines(stderr: str) -> list[str]:
    assert "Traceback" not in stderr, stderr
    return [line for line in stderr.splitlines() if line.strip()]


@pytest.fixture(scope="module")
def healthy(tmp_path_factory) -> tuple[str, Path]:
    """The generate script's output with a healthy cache, and that cache."""
    cache = tmp_path_factory.mktemp("healthy") / "numba"
    done = run(GENERATE, environment(NUMBA_CACHE_DIR=str(cache)), cache.parent)
    assert done.returncode == 0 and not done.stderr.strip(), done.stderr
    assert list(cache.rglob("*.nbi")) and list(cache.rglob("*.nbc"))
    return done.stdout, cache


@pytest.fixture
def reference(healthy) -> str:
    return healthy[0]


@pytest.mark.skipif(
    not hasattr(numba.config, "CACHE_LOCATOR_CLASSES"), reason="this numba cannot restrict its cache locators"
)
def test_no_writable_cache_location_compiles_in_memory_with_one_warning_line(tmp_path, reference):
    # only NUMBA_CACHE_DIR is looked at, and it cannot be created
    env = environment(NUMBA_CACHE_DIR=str(unwritable(tmp_path)), NUMBA_CACHE_LOCATOR_CLASSES="UserProvidedCacheLocator")
    done = run(GENERATE, env, tmp_path)
    assert done.returncode == 0 and done.stdout == reference
    lines = warning_lines(done.stderr)
    assert len(lines) == 1 and "JitCacheWarning" in lines[0] and "compiling in memory" in lines[0]

    out = tmp_path / "wing.x"
    command = ["-m", "nurbsgrid", "mesh", str(REPO / "models" / "wing.step"), "-o", str(out), "--shape", "11x11"]
    done = run(command, env, tmp_path)
    assert done.returncode == 0, done.stderr
    assert out.stat().st_size > 0 and "121 points" in done.stdout
    assert len(warning_lines(done.stderr)) <= 1


def test_a_read_only_install_and_home_compile_in_memory_with_one_warning_line(tmp_path, reference):
    # numba's three places: NUMBA_CACHE_DIR, the package's __pycache__, ~/.cache/numba
    site = tmp_path / "site"
    shutil.copytree(REPO / "nurbsgrid", site / "nurbsgrid", ignore=shutil.ignore_patterns("__pycache__"))
    for folder in [site / "nurbsgrid", *[p for p in (site / "nurbsgrid").rglob("*") if p.is_dir()]]:
        (folder / "__pycache__").write_text("")  # a file where the folder would go
    home = unwritable(tmp_path)
    env = environment(NUMBA_CACHE_DIR=str(home / "numba"), HOME=str(home), XDG_CACHE_HOME=str(home))
    env["PYTHONPATH"] = str(site)
    done = run(GENERATE, env, tmp_path)
    assert done.returncode == 0 and done.stdout == reference
    lines = warning_lines(done.stderr)
    assert len(lines) == 1 and "no writable numba cache" in lines[0]


def _garbage(path: Path) -> None:
    path.write_bytes(b"\x80\x05 not a pickle" * 50)


def _truncate(path: Path) -> None:
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])


def _flip(path: Path) -> None:  # object code whose bytes are wrong: LLVM refuses it
    data = bytearray(path.read_bytes())
    start = len(data) // 3
    data[start : start + 64] = bytes(b ^ 0xFF for b in data[start : start + 64])
    path.write_bytes(bytes(data))


@pytest.mark.parametrize(
    "suffix, damage",
    [
        (".nbi", _garbage),
        (".nbi", _truncate),
        (".nbc", _truncate),
        (".nbc", _flip),
        (".nbc", lambda p: p.write_bytes(b"")),
    ],
    ids=["index-garbage", "index-truncated", "data-truncated", "data-flipped", "data-empty"],
)
def test_a_corrupt_cache_is_compiled_over_with_one_warning_line_and_healed(tmp_path, healthy, suffix, damage):
    reference, cache = healthy
    shutil.copytree(cache, tmp_path / "numba")
    files = sorted((tmp_path / "numba").rglob(f"tfi.*{suffix}"))  # one function's: quicker to compile
    assert files
    for path in files:
        damage(path)
    env = environment(NUMBA_CACHE_DIR=str(tmp_path / "numba"))
    done = run(GENERATE, env, tmp_path)
    assert done.returncode == 0 and done.stdout == reference
    lines = warning_lines(done.stderr)
    assert len(lines) == 1 and "unreadable" in lines[0] and "compiling in memory" in lines[0]
    again = run(GENERATE, env, tmp_path)  # the damaged entries were written afresh
    assert again.returncode == 0 and again.stdout == reference and not again.stderr.strip()
