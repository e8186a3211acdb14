"""tests/fetch_corpus.py, offline: its table is the corpus, and it refuses wrong bytes.

The script downloads from GitHub, which this machine cannot reach; here the upstream
repositories are a local tree served by file:// URLs (or an opener handing over bytes).
"""

from __future__ import annotations

import io
import subprocess
import sys
from pathlib import Path

import pytest

import fetch_corpus
from fetch_corpus import FILES, ChecksumError, fetch, main, sha256_of

SCRIPT = Path(fetch_corpus.__file__)


def test_the_table_names_every_corpus_file_with_its_sha256(corpus):
    on_disk = sorted(
        str(p.relative_to(corpus)) for p in corpus.rglob("*") if p.is_file() and p.name != "SOURCES.md"
    )
    assert sorted(e.name for e in FILES) == on_disk
    for entry in FILES:
        assert sha256_of(corpus / entry.name) == entry.sha256, entry.name


def test_the_table_agrees_with_the_corpus_sources(corpus):
    sources = (corpus / "SOURCES.md").read_text(encoding="utf-8")
    for entry in FILES:
        if entry.name.lower().endswith((".stp", ".step", ".igs", ".iges")):
            assert f"{entry.sha256}  {entry.name}" in sources
            assert f"{entry.repo} : {entry.path} @ {entry.commit}" in sources


def upstream(tmp_path: Path, corpus: Path) -> str:
    """A file:// tree OWNER/REPO/COMMIT/PATH holding the corpus's files."""
    root = tmp_path / "upstream"
    for entry in FILES:
        path = root / entry.url_path
        path.parent.mkdir(parents=True, exist_ok=True)
        path.symlink_to(corpus / entry.name)
    return root.as_uri()


def test_fetch_puts_every_file_where_the_tests_look_and_keeps_good_ones(tmp_path, corpus, capsys):
    base = upstream(tmp_path, corpus)
    dest = tmp_path / "corpus"
    assert main(["--dest", str(dest), "--base-url", base]) == 0
    for entry in FILES:
        assert sha256_of(dest / entry.name) == entry.sha256
    assert capsys.readouterr().out.count(": fetched") == len(FILES)
    assert main(["--dest", str(dest), "--base-url", base]) == 0  # a second run downloads nothing
    assert capsys.readouterr().out.count(": ok") == len(FILES)
    assert main(["--dest", str(dest), "--check"]) == 0
    assert not [p for p in dest.rglob("*") if p.name.endswith(".part")]


def test_fetch_refuses_a_wrong_checksum_and_leaves_the_existing_file(tmp_path):
    entry = FILES[0]
    dest = tmp_path / "corpus"
    with pytest.raises(ChecksumError, match=f"not the pinned {entry.sha256}"):
        fetch(entry, dest, opener=lambda url: io.BytesIO(b"ISO-10303-21; not the pinned file"))
    assert not (dest / entry.name).exists()
    (dest / entry.name).write_bytes(b"an old copy")  # a stale file is replaced only by the pinned one
    with pytest.raises(ChecksumError):
        fetch(entry, dest, opener=lambda url: io.BytesIO(b"something else"))
    assert (dest / entry.name).read_bytes() == b"an old copy"
    assert sorted(p.name for p in (dest / entry.name).parent.iterdir()) == [Path(entry.name).name]


def test_a_tampered_upstream_file_fails_the_run_with_status_1(tmp_path, corpus, capsys):
    base = upstream(tmp_path, corpus)
    victim = tmp_path / "upstream" / FILES[2].url_path
    victim.unlink()
    victim.write_bytes((corpus / FILES[2].name).read_bytes()[:-10])  # truncated upstream
    dest = tmp_path / "corpus"
    assert main(["--dest", str(dest), "--base-url", base]) == 1
    out = capsys.readouterr()
    assert f"{FILES[2].name}: FAILED" in out.out and "1 of" in out.err
    assert not (dest / FILES[2].name).exists()
    assert all((dest / e.name).is_file() for e in FILES if e is not FILES[2])


def test_the_urls_are_the_pinned_raw_github_ones(tmp_path):
    urls = []

    def opener(url):
        urls.append(url)
        return io.BytesIO(b"")

    with pytest.raises(ChecksumError):
        fetch(FILES[7], tmp_path, opener=opener)
    assert urls == [
        "https://raw.githubusercontent.com/Open-Cascade-SAS/OCCT/"
        "b8f597c677811d1f9f4d8a97f5ae2825c0353a42/data/step/linkrods.step"
    ]


def test_the_script_runs_on_its_own_and_says_what_is_missing(tmp_path):
    done = subprocess.run(
        [sys.executable, str(SCRIPT), "--dest", str(tmp_path / "empty"), "--check"],
        capture_output=True, text=True, timeout=60,
    )  # fmt: skip
    assert done.returncode == 1
    assert done.stdout.count(": missing") == len(FILES)
    assert f"{len(FILES)} of {len(FILES)} files not in place" in done.stderr
