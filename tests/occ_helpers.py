"""Shared helpers of the CAD tests: the corpus of real files and small OCP shapes."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[1]


def corpus_dir() -> Path | None:
    """The shared corpus folder ($NURBSGRID_CORPUS or ../shared/corpus), or None."""
    path = Path(os.environ.get("NURBSGRID_CORPUS", REPO.parent / "shared" / "corpus"))
    return path if path.is_dir() else None


def corpus_file(name: str) -> Path:
    """A corpus file by its path inside the corpus; skips the test when absent."""
    root = corpus_dir()
    if root is None:
        pytest.skip("no CAD corpus: set NURBSGRID_CORPUS or put it at ../shared/corpus")
    path = root / name
    if not path.is_file():
        pytest.skip(f"corpus file {name} is not in {root}")
    return path


def corpus_files() -> list[str]:
    """Every CAD file of the corpus, as paths inside it (empty without a corpus)."""
    root = corpus_dir()
    if root is None:
        return []
    exts = {".step", ".stp", ".igs", ".iges", ".brep"}
    return sorted(
        str(p.relative_to(root)) for p in root.rglob("*") if p.suffix.lower() in exts
    )


def random_uv(bounds, n: int, seed: int = 0) -> np.ndarray:
    """(n, 2) uniform random (u, v) inside ``(umin, umax, vmin, vmax)``."""
    rng = np.random.default_rng(seed)
    umin, umax, vmin, vmax = bounds
    return np.column_stack([rng.uniform(umin, umax, n), rng.uniform(vmin, vmax, n)])
