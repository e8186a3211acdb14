"""Fetch the corpus of real CAD files the tests and benchmarks run on.

    python tests/fetch_corpus.py [--dest DIR]

Each file comes from its upstream repository at a pinned commit and is checked against
its sha256 before it is put in place, with its repository's license beside it. The
files go where the tests look: ``--dest``, else ``$NURBSGRID_CORPUS``, else
``../shared/corpus`` beside this checkout. Files already there with the right sum are
kept; a download whose sum differs is refused and leaves nothing behind (an existing
file stays as it was). Exit status 0 when every file is in place, 1 otherwise.

The table below is the corpus's ``SOURCES.md`` (repository, path, commit, sha256),
kept here so that a fresh clone needs nothing else. Nothing but the standard library.
"""

from __future__ import annotations

import argparse
import hashlib
import os
import sys
import tempfile
import urllib.request
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import BinaryIO, NamedTuple

REPO = Path(__file__).resolve().parents[1]
DEFAULT_DEST = REPO.parent / "shared" / "corpus"
BASE_URL = "https://raw.githubusercontent.com"

AFEM = ("trelau/AFEM", "48455e5d6545f78bc8add8a321e3dc833ca6e44b")
OCCT = ("Open-Cascade-SAS/OCCT", "b8f597c677811d1f9f4d8a97f5ae2825c0353a42")
BUILD123D = ("gumyr/build123d", "fdd4dc610b3bb121f656b79fce438db322291aa1")
TMR = ("smdogroup/tmr", "ac1b0c837eee256aacd9c2478ccfb6223d61ef4b")


class Entry(NamedTuple):
    """One corpus file: its path in the corpus, where it comes from, its sha256."""

    name: str
    repo: str
    path: str
    commit: str
    sha256: str

    @property
    def url_path(self) -> str:
        return f"{self.repo}/{self.commit}/{self.path}"


def _entry(name: str, source: tuple[str, str], path: str, sha256: str) -> Entry:
    return Entry(name, source[0], path, source[1], sha256)


FILES: tuple[Entry, ...] = (
    _entry("afem/777-200LR.stp", AFEM, "models/777-200LR.stp",
           "1696ba6598eea25fac8269c2fd185ec5bf1653f8afe85fb6b0670f12a4a2ceec"),
    _entry("afem/777-200LR_nosplit.stp", AFEM, "models/777-200LR_nosplit.stp",
           "adb75d100a2ffe2a7287a33802ae5b4b7560643a5c5e8ffc25b9db115e8af89a"),
    _entry("afem/777-200LR_Onshape.step", AFEM, "models/777-200LR_Onshape.step",
           "8d400513c016700fa8aab72c75f34b884ad5ab69747a3bb98fcb5828d241156c"),
    _entry("afem/supersonic.stp", AFEM, "models/supersonic.stp",
           "3b953917d17fe242a852802f8aa8eceb037d7a5e85e66db120206da89f67e2d2"),
    _entry("afem/simple_wing.stp", AFEM, "models/simple_wing.stp",
           "fc4a3465a8ed6ee7556614bbc383e83a0735b5dac24703becf27a996aae8bc19"),
    _entry("afem/uniform_wing.stp", AFEM, "models/uniform_wing.stp",
           "c12fb8bf89e8d5c759b2ac6029ec96824fd5fbd3efd4459e5bb9937932d0b459"),
    _entry("afem/LICENSE.txt", AFEM, "LICENSE.txt",
           "6e1f14e902209409fa857b786e358afe0a4f7df262e57b83a703703e6773da52"),
    _entry("occt/linkrods.step", OCCT, "data/step/linkrods.step",
           "3674e4b01ee0e983c81ed170f0574cda201ad08e0f7b46e05e4f4613400fd5f7"),
    _entry("occt/LICENSE_LGPL_21.txt", OCCT, "LICENSE_LGPL_21.txt",
           "e237fa56668030e928551ddd60f05df5fe957f75eab874bbd017e085ed722e7c"),
    _entry("occt/OCCT_LGPL_EXCEPTION.txt", OCCT, "OCCT_LGPL_EXCEPTION.txt",
           "04580a884ea6cea294402649ff7b5cbb167d47462d1340a4ed33e550db10a81b"),
    _entry("build123d/M6-1x12-countersunk-screw.step", BUILD123D, "docs/M6-1x12-countersunk-screw.step",
           "9498de2cbecee702169508984ceba3b87f72c6be83029f57f2de6da2f615bf41"),
    _entry("build123d/LICENSE", BUILD123D, "LICENSE",
           "cfc7749b96f63bd31c3c42b5c471bf756814053e847c10f3eb003417bc523d30"),
    _entry("tmr/ucrm_final_surface.igs", TMR, "examples/egads/crm/final_surface.igs",
           "7462e9d14185c9d22aa65a55abd59a4238b32c59627cb1ad9bf42c87898fcec5"),
    _entry("tmr/license.txt", TMR, "license.txt",
           "69ac846d63ef1cf9fbe681bcf70af2f1599e4bf112875fbba14d3a9324cf09eb"),
)  # fmt: skip

Opener = Callable[[str], BinaryIO]


class ChecksumError(Exception):
    """A downloaded file is not the one pinned: its sha256 differs."""


def sha256_of(path: Path) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def default_dest() -> Path:
    """``$NURBSGRID_CORPUS``, else ``../shared/corpus`` beside this checkout."""
    return Path(os.environ.get("NURBSGRID_CORPUS") or DEFAULT_DEST)


def _open_url(url: str) -> BinaryIO:
    request = urllib.request.Request(url, headers={"User-Agent": "nurbsgrid-fetch-corpus"})
    return urllib.request.urlopen(request, timeout=60)  # noqa: S310 (https or file, from the table)


def fetch(entry: Entry, dest: Path, *, base_url: str = BASE_URL, opener: Opener = _open_url) -> bool:
    """Put ``entry`` in ``dest``, checked; False when it was there already.

    The bytes go to a temporary file beside the target, whose sha256 must be the
    pinned one before it is renamed over the target.

    Raises
    ------
    ChecksumError
        The downloaded bytes are not the pinned file (nothing is written).
    OSError, urllib.error.URLError
        The download or the write failed (nothing is written).
    """
    target = dest / entry.name
    if target.is_file() and sha256_of(target) == entry.sha256:
        return False
    target.parent.mkdir(parents=True, exist_ok=True)
    url = f"{base_url.rstrip('/')}/{entry.url_path}"
    fd, tmp = tempfile.mkstemp(dir=target.parent, prefix=f".{target.name}.", suffix=".part")
    try:
        digest = hashlib.sha256()
        with os.fdopen(fd, "wb") as out, opener(url) as response:
            for block in iter(lambda: response.read(1 << 20), b""):
                digest.update(block)
                out.write(block)
            out.flush()
            os.fsync(out.fileno())
        if digest.hexdigest() != entry.sha256:
            raise ChecksumError(
                f"{url}: sha256 {digest.hexdigest()} is not the pinned {entry.sha256}; "
                f"{entry.name} not written"
            )
        os.replace(tmp, target)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
    return True


def main(argv: Sequence[str] | None = None, *, opener: Opener = _open_url) -> int:
    parser = argparse.ArgumentParser(
        prog="python tests/fetch_corpus.py",
        description="Fetch the CAD corpus from its upstream repositories at pinned commits, checked by sha256.",
    )
    parser.add_argument("--dest", type=Path, default=None,
                        help="where to put it (default: $NURBSGRID_CORPUS, else ../shared/corpus beside the checkout)")
    parser.add_argument("--base-url", default=BASE_URL,
                        help=f"where OWNER/REPO/COMMIT/PATH are served from (default: {BASE_URL})")
    parser.add_argument("--check", action="store_true",
                        help="download nothing: say which files are missing or differ")  # fmt: skip
    args = parser.parse_args(argv)
    dest = args.dest if args.dest is not None else default_dest()
    failures = 0
    for entry in FILES:
        target = dest / entry.name
        try:
            if args.check:
                ok = target.is_file() and sha256_of(target) == entry.sha256
                state = "ok" if ok else ("differs" if target.exists() else "missing")
                failures += not ok
            else:
                state = "fetched" if fetch(entry, dest, base_url=args.base_url, opener=opener) else "ok"
        except (ChecksumError, OSError) as exc:  # URLError is an OSError
            failures += 1
            state = f"FAILED: {exc}"
        print(f"{entry.name}: {state}")
    looked = default_dest().resolve() == dest.resolve()
    where = str(dest) if looked else f"{dest} (the tests look there with NURBSGRID_CORPUS={dest})"
    if failures:
        print(f"{failures} of {len(FILES)} files not in place in {where}", file=sys.stderr)
        return 1
    print(f"{len(FILES)} files in place in {where}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
