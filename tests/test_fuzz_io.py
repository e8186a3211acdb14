"""Fuzz of the file formats: deterministic, seeded, nothing printed.

(a) read_plot3d on every truncation and every header byte mutation of small valid
    PLOT3D files in each variant (Fortran / C binary / ASCII, double / single, little /
    big endian, with or without iblank; two blocks). Each case ends as a clean
    FormatError, the identical grid (a cut that only drops trailing white space), or
    - never - a different grid or another exception.
(b) Writers killed at seeded random moments, one case for each format: a driver
    process forks a writer, kills it with SIGKILL, SIGTERM or SIGHUP after a seeded
    delay, and checks that the target is wholly the old file or wholly the new one
    (bytes compared with reference files; a .vtm with every piece it names, read back
    by VTK), that SIGTERM/SIGHUP left no temporary file, and that the next write
    leaves nothing stale (SIGKILL's temporaries included).

By default (CI) (a) runs every header mutation, every truncation length at which some
reading of the header would fit the file, and a seeded quarter of the other lengths;
(b) runs each format once. ``NURBSGRID_FUZZ=full`` runs every truncation and every
format under each signal at three moments.

The table of counts: ``python tests/test_fuzz_io.py`` (``--full`` for everything).
"""

from __future__ import annotations

import collections
import itertools
import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import nurbsgrid as ng
from nurbsgrid.grid import SurfaceGrid
from nurbsgrid.io import plot3d
from io_helpers import curved_grid, two_blocks

SEED = 20261215
FULL = os.environ.get("NURBSGRID_FUZZ", "") == "full"
HERE = Path(__file__).resolve().parent

# --------------------------------------------------------------------------- (a) read_plot3d

VARIANTS = [
    (encoding, precision, byteorder, iblank)
    for encoding, precision, byteorder, iblank in itertools.product(
        ("fortran", "binary", "ascii"), ("double", "single"), ("little", "big"), (False, True)
    )
    if not (encoding == "ascii" and byteorder == "big")
]


def variant_id(variant) -> str:
    encoding, precision, byteorder, iblank = variant
    return f"{encoding}-{precision}-{byteorder}-{'iblank' if iblank else 'no-iblank'}"


def iblank_arrays() -> list[np.ndarray]:
    """Hole (0), field (1), wall (2) and fringe (-1, -2) points."""
    return [np.arange(35).reshape(7, 5) % 5 - 2, np.arange(36).reshape(4, 9) % 2]


def header_bytes(data: bytes, layout: plot3d.Plot3DLayout) -> list[int]:
    """Byte positions of the header: block count, dimensions, every record marker."""
    if layout.encoding == "ascii":
        tokens = list(re.finditer(rb"\S+", data))
        return list(range(tokens[layout.offsets[0]].start()))
    positions = list(range(layout.offsets[0]))
    if layout.encoding == "fortran":
        for offset, n in zip(layout.offsets, layout.points):
            end = offset + n * layout.per_point
            positions += [*range(offset - 4, offset), *range(end, end + 4)]
    return sorted(set(positions))


def fitting_lengths(data: bytes, encoding: str) -> set[int]:
    """Truncation lengths at which some reading of the header would fit the file.

    Every way the header's first numbers may be read (block count or not, 3-D or
    2-D, either byte order), every bytes-per-point or numbers-per-point: the lengths
    where a reader that trusts sizes alone would accept a cut file, and one around.
    """
    out: set[int] = set()
    if encoding == "ascii":
        tokens = list(re.finditer(rb"\S+", data))
        words = [t.group() for t in tokens[:64]]
        values = [int(w) if w.isdigit() else None for w in words]
        for header, dims in _readings(values):
            total = sum(int(np.prod(d)) for d in dims)
            for per in (2, 3, 4):
                count = header + per * total
                for c in range(count - 1, count + 2):
                    if 1 <= c <= len(tokens):
                        start = tokens[c - 1].start()
                        stop = tokens[c].start() if c < len(tokens) else len(data)
                        out.update(range(start, stop + 1))
        return {n for n in out if n < len(data)}
    for order in ("<", ">"):
        values = np.frombuffer(data[: 4 * 64], dtype=f"{order}i4").tolist()
        for header, dims in _readings(values, ints=4):
            total = sum(int(np.prod(d)) for d in dims)
            for per in (8, 12, 16, 20, 24, 28):
                size = header + per * total
                out.update(range(size - 8, size + 9))
    return {n for n in out if 0 <= n < len(data)}


def _readings(values: list, ints: int = 1):
    """(header length, dims) of each plausible reading of leading integers."""
    for multigrid, ndim in ((True, 3), (True, 2), (False, 3), (False, 2)):
        if multigrid:
            nblocks = values[0] if values else None
            if not isinstance(nblocks, int) or not 1 <= nblocks <= (len(values) - 1) // ndim:
                continue
            flat, header = values[1 : 1 + ndim * nblocks], (1 + ndim * nblocks) * ints
        else:
            flat, header = values[:ndim], ndim * ints
        if len(flat) < ndim or any(not isinstance(v, int) or v < 1 for v in flat):
            continue
        yield header, [flat[k : k + ndim] for k in range(0, len(flat), ndim)]


def plot3d_cases(directory: Path, variant, full: bool):
    """(reference blocks, reference iblanks, [(label, bytes), ...]) for one variant."""
    encoding, precision, byteorder, iblank = variant
    source = directory / f"{variant_id(variant)}.x"
    ng.write(source, two_blocks(), encoding=encoding, precision=precision, byteorder=byteorder,
             iblank=iblank_arrays() if iblank else None)
    data = source.read_bytes()
    reference = ng.read_plot3d(source, return_iblank=True)
    layout = plot3d.probe(source)
    rng = np.random.default_rng([SEED, VARIANTS.index(variant)])
    keep = fitting_lengths(data, encoding) | set(range(min(64, len(data))))
    cases = [
        (f"truncated to {n} bytes", data[:n])
        for n in range(len(data))
        if full or n in keep or rng.random() < 0.25
    ]
    for k in header_bytes(data, layout):
        for value in sorted({0x00, 0xFF, data[k] ^ 0x01} - {data[k]}):
            mutant = bytearray(data)
            mutant[k] = value
            cases.append((f"byte {k} set to {value:#04x}", bytes(mutant)))
    return reference, cases


def same_grid(got, reference) -> bool:
    (blocks, iblanks), (ref_blocks, ref_iblanks) = got, reference
    if len(blocks) != len(ref_blocks) or (iblanks is None) != (ref_iblanks is None):
        return False
    pairs = list(zip(blocks, ref_blocks)) + list(zip(iblanks or [], ref_iblanks or []))
    return all(a.shape == b.shape and np.array_equal(a, b) for a, b in pairs)


def plot3d_sweep(directory: Path, full: bool = FULL) -> dict[str, collections.Counter]:
    """Read every case of every variant; counts of each outcome, and the odd cases."""
    directory.mkdir(parents=True, exist_ok=True)
    table: dict[str, collections.Counter] = {}
    odd: list[str] = []
    case_path = directory / "case.x"
    for variant in VARIANTS:
        reference, cases = plot3d_cases(directory, variant, full)
        counts: collections.Counter = collections.Counter()
        for label, data in cases:
            case_path.unlink(missing_ok=True)  # a fresh file: rewriting one is slow on ext4
            case_path.write_bytes(data)
            try:
                got = ng.read_plot3d(case_path, return_iblank=True)
            except ng.FormatError:
                counts["clean error"] += 1
                continue
            except Exception as exc:  # noqa: BLE001 - counted: this is what the fuzz looks for
                counts["other exception"] += 1
                odd.append(f"{variant_id(variant)}, {label}: {type(exc).__name__}: {exc}")
                continue
            if same_grid(got, reference):
                counts["identical grid"] += 1
            else:
                counts["different grid"] += 1
                odd.append(f"{variant_id(variant)}, {label}: read as a different grid")
        counts["cases"] = len(cases)
        table[variant_id(variant)] = counts
    table["odd"] = odd  # type: ignore[assignment]
    return table


@pytest.fixture(scope="module")
def sweep(tmp_path_factory):
    return plot3d_sweep(tmp_path_factory.mktemp("plot3d_fuzz"))


def test_no_truncation_or_header_mutation_is_read_as_another_grid(sweep):
    odd = sweep["odd"]
    assert odd == []
    for variant in VARIANTS:
        counts = sweep[variant_id(variant)]
        assert counts["cases"] > 300
        assert counts["clean error"] + counts["identical grid"] == counts["cases"]
        # Only white space changed for white space (a line end made a vertical tab)
        # gives the same grid back; in binary files, nothing does.
        assert counts["identical grid"] <= (3 if variant[0] == "ascii" else 0)


def test_the_sample_holds_the_lengths_that_fit_another_reading(tmp_path):
    # The sample the CI runs holds every length where a size-trusting reader would
    # accept a cut file: a double C stream cut to the size of a single one, with or
    # without iblank; and every Fortran record marker is a header byte.
    blocks = two_blocks()
    n = sum(b.points.shape[0] * b.points.shape[1] for b in blocks)
    header = 4 + 12 * len(blocks)
    path = tmp_path / "g.x"
    ng.write(path, blocks, encoding="binary")
    lengths = fitting_lengths(path.read_bytes(), "binary")
    assert {header + 12 * n, header + 16 * n, header + 12 * n - 1} <= lengths
    ng.write(path, blocks, encoding="fortran")
    data = path.read_bytes()
    positions = header_bytes(data, plot3d.probe(path))
    last = len(data) - 4
    assert set(range(12 + 8 + 24 + 4)) <= set(positions) and last in positions


# --------------------------------------------------------------------------- (b) killed writes

# One case per format; ASCII options where there are, so that a write takes a while.
KILL_FORMATS = [
    (".x", {"encoding": "ascii"}), (".g", {"encoding": "fortran", "iblank": True}),
    (".cgns", {}), (".vts", {"encoding": "ascii"}), (".vtm", {"encoding": "ascii"}),
    (".dat", {}), (".stl", {"encoding": "ascii"}), (".obj", {}), (".ply", {"encoding": "ascii"}),
    (".glb", {}), (".off", {}), (".vtu", {}), (".msh", {"encoding": "ascii"}), (".su2", {}),
]
SIGNALS = ["SIGKILL", "SIGTERM", "SIGHUP"]


def kill_grids(ext: str, new: bool) -> list[SurfaceGrid]:
    """The old output (two blocks) and the new one (three, other points)."""
    if ext == ".vts":
        return [SurfaceGrid(curved_grid(130, 100, offset=1.0 if new else 0.0), name="one")]
    count = 3 if new else 2
    return [SurfaceGrid(curved_grid(75 + 5 * k, 55, offset=k + (0.5 if new else 0.0)),
                        name=f"b{k}") for k in range(count)]


def kill_cases(full: bool = FULL) -> list[dict]:
    rng = np.random.default_rng(SEED)
    cases = []
    for ext, options in KILL_FORMATS:
        if full:
            for sig in SIGNALS:
                for moment in rng.random(3):
                    cases.append({"ext": ext, "options": options, "signal": sig,
                                  "moment": float(moment)})
        else:
            cases.append({"ext": ext, "options": options, "signal": str(rng.choice(SIGNALS)),
                          "moment": float(rng.random())})
    return cases


def leftovers(target: Path) -> list[str]:
    """Hidden temporaries of ``target``; for a .vtm, also piece folders it does not name."""
    names = sorted(p.name for p in target.parent.iterdir() if p.name.startswith(f".{target.name}."))
    if target.suffix == ".vtm":
        named = set(_vtm_folders(target))
        names += sorted(p.name for p in target.parent.iterdir()
                        if p.is_dir() and p.name.startswith(target.stem) and p.name not in named)
    return names


def _vtm_folders(target: Path) -> list[str]:
    if not target.exists():
        return []
    return sorted({f.split("/")[0] for f in re.findall(r'file="([^"]*)"', target.read_text())})


def snapshot(target: Path):
    """What a reader sees: the file's bytes; for a .vtm, its text (folder name left out)
    and every piece it names, or "broken" if one is missing."""
    if not target.exists():
        return "absent"
    if target.suffix != ".vtm":
        return target.read_bytes()
    text = target.read_text()
    pieces = []
    for name in re.findall(r'file="([^"]*)"', text):
        piece = target.parent / name
        if not piece.is_file():
            return "broken"
        pieces.append(piece.read_bytes())
    for folder in _vtm_folders(target):
        text = text.replace(f'"{folder}/', '"FOLDER/')
    return text, tuple(pieces)


def vtk_block_count(target: Path) -> int:
    vtk = pytest.importorskip("vtk")
    reader = vtk.vtkXMLMultiBlockDataReader()
    reader.SetFileName(str(target))
    reader.Update()
    output = reader.GetOutput()
    for k in range(output.GetNumberOfBlocks()):
        if output.GetBlock(k) is None or output.GetBlock(k).GetNumberOfPoints() == 0:
            return -1
    return output.GetNumberOfBlocks()


def kill_driver(spec: dict) -> list[dict]:
    """Run in a process of its own: fork writers, kill them, look at what is left."""
    work = Path(spec["dir"])
    results = []
    references: dict[str, tuple] = {}
    durations: dict[str, float] = {}
    for number, case in enumerate(spec["cases"]):
        ext, options = case["ext"], case["options"]
        old, new = kill_grids(ext, False), kill_grids(ext, True)
        if ext not in references:
            for kind, grids in (("old", old), ("new", new)):
                (work / f"ref-{kind}{ext}").mkdir()
                start = time.perf_counter()
                ng.write(work / f"ref-{kind}{ext}" / f"grid{ext}", grids, **options)
                duration = time.perf_counter() - start  # of the new write, the one killed
            references[ext] = tuple(snapshot(work / f"ref-{kind}{ext}" / f"grid{ext}")
                                    for kind in ("old", "new"))
            durations[ext] = duration
        folder = work / f"case{number}"
        folder.mkdir()
        target = folder / f"grid{ext}"
        ng.write(target, old, **options)
        sig = getattr(signal, case["signal"])
        pid = os.fork()
        if pid == 0:  # the writer
            try:
                ng.write(target, new, **options)
                code = 0
            except BaseException:  # noqa: BLE001
                code = 3
            os._exit(code)
        # From before the write starts to a little after it ends.
        time.sleep(case["moment"] * 2.0 * durations[ext])
        os.kill(pid, sig)
        _, status = os.waitpid(pid, 0)
        if os.WIFSIGNALED(status):
            ended = f"killed by {signal.Signals(os.WTERMSIG(status)).name}"
        else:
            ended = f"exit {os.WEXITSTATUS(status)}"
        seen = snapshot(target)
        state = {references[ext][0]: "old", references[ext][1]: "new"}.get(seen, "corrupt") \
            if not isinstance(seen, str) else seen
        result = {**case, "ended": ended, "state": state, "left_after_kill": leftovers(target)}
        if ext == ".vtm" and state in ("old", "new"):
            result["vtk_blocks"] = vtk_block_count(target)
        ng.write(target, new, **options)
        result["after_next_write"] = "new" if snapshot(target) == references[ext][1] else "other"
        result["left_after_next_write"] = leftovers(target)
        results.append(result)
    return results


def run_kills(directory: Path, cases: list[dict]) -> list[dict]:
    directory.mkdir(parents=True, exist_ok=True)
    spec = json.dumps({"dir": str(directory), "cases": cases})
    done = subprocess.run([sys.executable, str(Path(__file__).resolve()), "--kill-driver", spec],
                          capture_output=True, text=True, timeout=600, cwd=HERE, check=False)
    assert done.returncode == 0, done.stderr[-3000:]
    return json.loads(done.stdout)


def kill_outcome(result: dict) -> str:
    """One word for a killed write: its target old or new, else what went wrong."""
    expected_end = {f"killed by {result['signal']}", "exit 0"}
    if result["ended"] not in expected_end:
        return "writer ended wrongly"
    if result["state"] not in ("old", "new"):
        return "partial file"
    if result.get("vtk_blocks", 0) == -1:
        return "partial file"
    if result["signal"] != "SIGKILL" and result["left_after_kill"]:
        return "stale file"
    if result["after_next_write"] != "new" or result["left_after_next_write"]:
        return "stale file"
    return f"{result['state']} kept" if result["state"] == "old" else "new whole"


@pytest.mark.skipif(not hasattr(os, "fork"), reason="the driver forks writers")
def test_killed_writes_leave_the_old_file_or_the_whole_new_one(tmp_path):
    results = run_kills(tmp_path, kill_cases())
    outcomes = {f"{r['ext']} {r['options']} {r['signal']} at {r['moment']:.2f}": kill_outcome(r)
                for r in results}
    assert all(o in ("old kept", "new whole") for o in outcomes.values()), outcomes
    assert len(results) == len(kill_cases())
    # A .vtm read back by VTK has the old (2) or the new (3) number of blocks.
    assert all(r.get("vtk_blocks", 2) in (2, 3) for r in results)


# --------------------------------------------------------------------------- the table


def table(directory: Path, full: bool) -> str:
    sweep_counts = plot3d_sweep(directory / "plot3d", full)
    odd = sweep_counts.pop("odd")
    rows = ["read_plot3d: truncations and header byte mutations",
            (f"{'variant':34s} {'cases':>6s} {'clean error':>12s} {'identical':>10s} "
             f"{'different':>10s} {'other':>6s}")]
    total: collections.Counter = collections.Counter()
    for name, c in sweep_counts.items():
        total += c
        rows.append(f"{name:34s} {c['cases']:6d} {c['clean error']:12d} {c['identical grid']:10d} "
                    f"{c['different grid']:10d} {c['other exception']:6d}")
    rows.append(f"{'all':34s} {total['cases']:6d} {total['clean error']:12d} "
                f"{total['identical grid']:10d} {total['different grid']:10d} "
                f"{total['other exception']:6d}")
    rows += [f"  {line}" for line in odd]
    results = run_kills(directory / "kills", kill_cases(full))
    counts = collections.Counter(kill_outcome(r) for r in results)
    rows += ["", "writers killed at random moments (SIGKILL, SIGTERM, SIGHUP)",
             (f"cases {len(results)}: old file kept {counts['old kept']}, new file whole "
              f"{counts['new whole']}, partial {counts['partial file']}, stale "
              f"{counts['stale file']}, writer ended wrongly {counts['writer ended wrongly']}")]
    by_format = collections.defaultdict(collections.Counter)
    for r in results:
        by_format[r["ext"]][kill_outcome(r)] += 1
    rows += [f"  {ext:6s} " + ", ".join(f"{k} {v}" for k, v in sorted(c.items()))
             for ext, c in by_format.items()]
    rows += [f"  {r}" for r in results if kill_outcome(r) not in ("old kept", "new whole")]
    return "\n".join(rows)


if __name__ == "__main__":
    if len(sys.argv) == 3 and sys.argv[1] == "--kill-driver":
        print(json.dumps(kill_driver(json.loads(sys.argv[2]))))
    else:
        import tempfile

        with tempfile.TemporaryDirectory() as tmp:
            print(table(Path(tmp), full="--full" in sys.argv[1:] or FULL))
