"""Fuzz: mutated real STEP files through ``nurbsgrid info`` and ``nurbsgrid mesh``.

Three small real files (``models/wing.step`` and two of the corpus) are mutated in
deterministic, seeded ways: truncations, byte flips, overflowing reals, deleted and
duplicated lines. Each mutant runs through ``python -m nurbsgrid info FILE`` and
``python -m nurbsgrid mesh FILE -o out.x --shape 11x11`` in a subprocess with a
timeout, and each run falls in one category:

- ``success``: exit 0 (``mesh`` wrote its output);
- ``clean error``: exit 2, exactly one stderr line, starting ``"nurbsgrid: "``, and the
  older output file left as it was;
- ``error after warnings``: exit 2 whose error line follows ``face k skipped``
  warnings (none may happen: every error is one line);
- ``traceback``, ``segfault`` (killed by a signal), ``hang`` (the timeout),
  ``partial output`` (a failure that touched the older ``out.x``, a success that did
  not write a complete one, a temporary file left behind), ``stray stderr`` (a
  success whose stderr holds lines not from nurbsgrid, e.g. numpy RuntimeWarnings),
  ``other`` (any other exit).

The test asserts that none of the last six occur. ``python tests/test_fuzz_cad.py
[--cases N]`` prints the table; ``NURBSGRID_FUZZ_CASES=N`` runs a larger sweep in the
test (default 45 cases, three of each source and kind, two workers: about four
minutes on two slow cores).
"""

from __future__ import annotations

import argparse
import os
import random
import re
import subprocess
import sys
import tempfile
from collections import Counter
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))
from occ_helpers import REPO, corpus_dir  # noqa: E402

#: The files mutated: (name, path inside the repo or the corpus, which of the two).
SOURCES = (
    ("wing", "models/wing.step", "repo"),
    ("simple_wing", "afem/simple_wing.stp", "corpus"),
    ("m6_screw", "build123d/M6-1x12-countersunk-screw.step", "corpus"),
)
KINDS = ("truncate", "flip", "overflow", "delete", "duplicate")
DEFAULT_CASES = 45
SEED = 20240915
TIMEOUT = 120.0  # seconds per command; a healthy run takes under 10
GOOD = ("success", "clean error")
CATEGORIES = ("success", "clean error", "error after warnings", "traceback", "segfault", "hang",
              "partial output", "stray stderr", "other")  # fmt: skip
# An error line after "face k skipped" warnings: the one-line rule broken (must not happen).
WARNED = "error after warnings"

# A STEP real: digits, a point, digits, an optional exponent (not inside a name or #id).
_REAL = re.compile(rb"(?<![#\w.'])[-+]?\d+\.\d*(?:[eE][-+]?\d+)?")


# -- mutants ------------------------------------------------------------------------------


@dataclass(frozen=True)
class Case:
    """One mutant: ``kind`` applied to source ``source`` with ``seed``."""

    source: str
    kind: str
    seed: int

    @property
    def name(self) -> str:
        return f"{self.source}-{self.kind}-{self.seed}"


def sources() -> dict[str, Path]:
    """The source files found, by name (corpus files are left out without a corpus)."""
    found = {}
    corpus = corpus_dir()
    for name, rel, where in SOURCES:
        root = REPO if where == "repo" else corpus
        if root is not None and (root / rel).is_file():
            found[name] = root / rel
    return found


def cases(n: int, names: list[str]) -> list[Case]:
    """n cases, round-robin over the sources and the kinds, seeded from :data:`SEED`."""
    out = []
    for k in range(n):
        source = names[k % len(names)]
        kind = KINDS[(k // len(names)) % len(KINDS)]
        out.append(Case(source, kind, SEED + k))
    return out


def mutate(data: bytes, kind: str, seed: int) -> tuple[bytes, str]:
    """The mutant of ``data`` (a STEP file) and a short description of the change."""
    rng = random.Random(seed)
    start = data.find(b"DATA;")
    start = 0 if start < 0 else start + 5
    if kind == "truncate":
        cut = rng.randrange(1, len(data))
        if rng.random() < 0.5:  # at a line end, so that the last line is whole
            cut = data.rfind(b"\n", 0, cut) + 1 or cut
        return data[:cut], f"cut at byte {cut} of {len(data)}"
    if kind == "flip":
        out = bytearray(data)
        count = rng.choice((1, 2, 4, 8, 32))
        alphabet = b"0123456789#(),;.'$*=-+E \n"
        for _ in range(count):
            at = rng.randrange(start, len(out))
            new = out[at]
            while new == out[at]:  # a byte that differs
                new = rng.choice(alphabet) if rng.random() < 0.7 else rng.randrange(256)
            out[at] = new
        return bytes(out), f"{count} bytes changed"
    if kind == "overflow":
        reals = [m for m in _REAL.finditer(data, start)]
        how = rng.choice(("one", "tenth", "every"))
        value = rng.choice((b"1.E999", b"-1.E999", b"1.E308", b"-1.7E308", b"1.E300", b"1.E-999"))
        if how == "one":
            chosen = [rng.choice(reals)]
        elif how == "tenth":
            chosen = sorted(rng.sample(reals, max(1, len(reals) // 10)), key=lambda m: m.start())
        else:
            chosen = reals
        parts, last = [], 0
        for m in chosen:
            parts += [data[last : m.start()], value]
            last = m.end()
        return b"".join(parts + [data[last:]]), f"{len(chosen)} reals set to {value.decode()}"
    lines = data.split(b"\n")
    first = data[:start].count(b"\n") + 1
    count = rng.choice((1, 1, 3, 10))
    picked = sorted(rng.sample(range(first, len(lines)), min(count, len(lines) - first)))
    if kind == "delete":
        drop = set(picked)
        return b"\n".join(line for k, line in enumerate(lines) if k not in drop), f"{len(drop)} lines deleted"
    if kind == "duplicate":
        out_lines = []
        twice = set(picked)
        for k, line in enumerate(lines):
            out_lines.append(line)
            if k in twice:
                out_lines.append(line)
        return b"\n".join(out_lines), f"{len(twice)} lines duplicated"
    raise ValueError(f"unknown mutation {kind!r}")


# -- running a case -----------------------------------------------------------------------

OLD_OUTPUT = b"an older out.x, to be replaced only by a complete grid\n"


@dataclass(frozen=True)
class Run:
    """One command on one mutant, and what came of it."""

    case: Case
    command: str
    category: str
    detail: str


def run_case(case: Case, source: Path, timeout: float = TIMEOUT) -> list[Run]:
    """Both commands on the case's mutant, each in a subprocess, in a fresh folder."""
    data, what = mutate(source.read_bytes(), case.kind, case.seed)
    runs = []
    with tempfile.TemporaryDirectory(prefix="nurbsgrid-fuzz-") as tmp:
        folder = Path(tmp)
        cad = folder / f"mutant{source.suffix}"
        cad.write_bytes(data)
        out = folder / "out.x"
        for command, args in (
            ("info", ["info", cad.name]),
            ("mesh", ["mesh", cad.name, "-o", out.name, "--shape", "11x11"]),
        ):
            out.write_bytes(OLD_OUTPUT)
            category, detail = _run(args, folder, timeout, expect_output=command == "mesh")
            runs.append(Run(case, command, category, f"{what}: {detail}"))
    return runs


def _run(args: list[str], folder: Path, timeout: float, *, expect_output: bool) -> tuple[str, str]:
    env = dict(os.environ, PYTHONFAULTHANDLER="1")
    try:
        proc = subprocess.run(
            [sys.executable, "-m", "nurbsgrid", *args], cwd=folder, env=env, capture_output=True,
            timeout=timeout, stdin=subprocess.DEVNULL,
        )  # fmt: skip
    except subprocess.TimeoutExpired:
        return "hang", f"no exit in {timeout:.0f} s"
    err = proc.stderr.decode("utf-8", "replace")
    lines = [line for line in err.splitlines() if line.strip()]
    extra = sorted(p.name for p in folder.iterdir() if p.name not in ("out.x",) and not p.name.startswith("mutant"))
    out = folder / "out.x"
    old = out.is_file() and out.read_bytes() == OLD_OUTPUT
    last = lines[-1] if lines else ""
    if proc.returncode < 0:
        return "segfault", f"killed by signal {-proc.returncode}; {last}"
    if "Traceback" in err:
        return "traceback", last
    if extra:
        return "partial output", f"left {extra}"
    if proc.returncode == 0:
        if expect_output and (old or not _valid_plot3d(out, proc.stdout)):
            return "partial output", "exit 0 without a complete out.x"
        if not expect_output and not old:
            return "partial output", "info changed out.x"
        stray = [line for line in lines if not line.startswith("nurbsgrid: ")]
        if stray:
            return "stray stderr", f"{len(stray)} lines, first: {stray[0]}"
        return "success", proc.stdout.decode("utf-8", "replace").strip().splitlines()[0] if proc.stdout else ""
    if proc.returncode == 2:
        if not old:
            return "partial output", f"out.x replaced or removed by a failing command; {last}"
        if len(lines) == 1 and lines[0].startswith("nurbsgrid: "):
            return "clean error", lines[0]
        if all(line.startswith("nurbsgrid: ") for line in lines) and last.startswith("nurbsgrid: error: "):
            return "error after warnings", f"{len(lines)} lines: {' | '.join(lines)}"
        return "other", f"exit 2 with {len(lines)} stderr lines: {lines[:3]}"
    return "other", f"exit {proc.returncode}; {last}"


def _valid_plot3d(path: Path, stdout: bytes) -> bool:
    """The file reads as PLOT3D with as many blocks as the command said it wrote."""
    from nurbsgrid import GridError, read_plot3d

    said = re.search(rb": (\d+) blocks?,", stdout)
    try:
        blocks = read_plot3d(path)
    except (GridError, OSError, ValueError):
        return False
    return said is not None and len(blocks) == int(said.group(1))


def run_all(n: int, workers: int = 2, timeout: float = TIMEOUT) -> list[Run]:
    """All runs of n cases, in case order, with ``workers`` cases at a time."""
    found = sources()
    todo = cases(n, sorted(found, key=[name for name, _, _ in SOURCES].index))
    with ThreadPoolExecutor(max_workers=workers) as pool:
        done = pool.map(lambda c: run_case(c, found[c.source], timeout), todo)
        return [run for runs in done for run in runs]


def table(runs: list[Run]) -> str:
    """Counts per command and category, then every run that is not good."""
    counts = Counter((r.command, r.category) for r in runs)
    commands = ("info", "mesh")
    width = max(len(c) for c in CATEGORIES)
    lines = [f"{'':{width}}  " + "  ".join(f"{c:>5}" for c in commands) + "  total"]
    for category in CATEGORIES:
        row = [counts[(c, category)] for c in commands]
        lines.append(f"{category:{width}}  " + "  ".join(f"{k:5d}" for k in row) + f"  {sum(row):5d}")
    cases_run = len({r.case for r in runs})
    lines.append(f"{'runs':{width}}  " + "  ".join(f"{sum(r.command == c for r in runs):5d}" for c in commands)
                 + f"  {len(runs):5d}   ({cases_run} cases)")  # fmt: skip
    bad = [r for r in runs if r.category not in GOOD]
    if bad:
        lines.append("")
        lines += [f"{r.case.name} {r.command}: {r.category}: {r.detail}" for r in bad]
    return "\n".join(lines)


# -- the test --------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def fuzz_runs() -> list[Run]:
    found = sources()
    if len(found) < len(SOURCES):
        missing = [name for name, _, _ in SOURCES if name not in found]
        pytest.skip(f"source files missing (no corpus? set NURBSGRID_CORPUS): {', '.join(missing)}")
    return run_all(int(os.environ.get("NURBSGRID_FUZZ_CASES", DEFAULT_CASES)))


@pytest.mark.slow
@pytest.mark.corpus
def test_mutated_step_files_fail_cleanly_or_succeed(fuzz_runs):
    bad = [r for r in fuzz_runs if r.category not in GOOD]
    assert not bad, "\n" + table(fuzz_runs)
    # both outcomes occur: the mutants are neither all harmless nor all fatal
    assert {"success", "clean error"} <= {r.category for r in fuzz_runs}, table(fuzz_runs)


@pytest.mark.slow
@pytest.mark.corpus
def test_an_error_is_one_line(fuzz_runs):
    warned = [r for r in fuzz_runs if r.category == WARNED]
    assert not warned, "\n" + table(fuzz_runs)


def test_mutants_are_deterministic_and_change_the_file():
    data = b"ISO-10303-21;\nHEADER;\nENDSEC;\nDATA;\n" + b"".join(
        f"#{k}=CARTESIAN_POINT('',({k}.5,-2.25E-3,1.E1));\n".encode() for k in range(1, 60)
    ) + b"ENDSEC;\nEND-ISO-10303-21;\n"
    for kind in KINDS:
        for seed in range(20):
            first, what = mutate(data, kind, seed)
            assert (first, what) == mutate(data, kind, seed)
            assert first != data, (kind, seed, what)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description="Fuzz nurbsgrid info/mesh with mutated STEP files.")
    parser.add_argument("--cases", type=int, default=DEFAULT_CASES, help=f"number of mutants (default {DEFAULT_CASES})")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--timeout", type=float, default=TIMEOUT, help="seconds per command")
    args = parser.parse_args(argv)
    found = sources()
    print(f"sources: {', '.join(f'{k} ({p})' for k, p in found.items())}", flush=True)
    runs = run_all(args.cases, args.workers, args.timeout)
    print(table(runs))
    return 0 if all(r.category in GOOD for r in runs) else 1


if __name__ == "__main__":
    sys.exit(main())
