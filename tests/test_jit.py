"""No writable numba cache, or a corrupt one, never crashes: compile in memory, warn once.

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


def run(code_or_args: str | list[str], env: dict[str, str], cwd: Path) -> subprocess.CompletedProcess:
    args = [sys.executable, "-c", code_or_args] if isinstance(code_or_args, str) else [sys.executable, *code_or_args]
    return subprocess.run(args, env=env, cwd=cwd, capture_output=True, text=True, timeout=600)


def environment(**changes: str) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if not k.startswith("NUMBA_")}
    env.update(PYTHONPATH=str(REPO), PYTHONDONTWRITEBYTECODE="1", **changes)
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
