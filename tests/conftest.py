"""Shared fixtures: where the corpus of real CAD files is.

The corpus lives outside the repository (``$NURBSGRID_CORPUS``, or ``../shared/corpus``
beside the checkout); ``python tests/fetch_corpus.py`` puts a copy there. Tests that
need it take the ``corpus`` fixture (or call :func:`corpus_path`) and are skipped, with
the reason, where it is absent.
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
DEFAULT_CORPUS = REPO.parent / "shared" / "corpus"
NO_CORPUS = "no CAD corpus: set NURBSGRID_CORPUS, put it at ../shared/corpus, or run python tests/fetch_corpus.py"


def corpus_root() -> Path:
    """Where the corpus should be: ``$NURBSGRID_CORPUS``, else ``../shared/corpus``."""
    return Path(os.environ.get("NURBSGRID_CORPUS") or DEFAULT_CORPUS)


def corpus_path(name: str | None = None) -> Path:
    """The corpus folder, or a file in it by its path there; skips the test when absent."""
    root = corpus_root()
    if not root.is_dir():
        pytest.skip(f"{NO_CORPUS} (looked in {root})")
    if name is None:
        return root
    path = root / name
    if not path.is_file():
        pytest.skip(f"corpus file {name} is not in {root}")
    return path


@pytest.fixture
def corpus() -> Path:
    """The corpus folder (skips the test without one)."""
    return corpus_path()
