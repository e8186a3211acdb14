"""Whole files: time per file and per face, Gmsh's quad mesher beside it, parallel speed-up, start-up.

In one run, on every corpus file ($NURBSGRID_CORPUS, default ../shared/corpus):

1. ``mesh_cad(path, shape=(21, 21))`` (101 x 101 backgrounds), median of --repeat:
   seconds, faces per second, milliseconds per face;
2. Gmsh (PyPI ``gmsh``) on the same STEP/IGES file: its default unstructured mesher
   with ``Mesh.RecombineAll`` (quads), with the element size set from the surface
   area so that its node count is near nurbsgrid's points; the ratio of the times;
3. the speed-up of ``jobs=2`` (forked worker processes) on ``supersonic.stp`` and on
   the whole corpus as one ``mesh_many`` job, and of a Dask ``LocalCluster`` with two
   worker processes (its start-up reported apart, as the overhead), with its workers'
   statistical profiler on (Dask's default) and off, ``jobs=2`` beside each;
4. the command ``nurbsgrid mesh models/wing.step -o w.x --shape 21x21``, whole process
   (after a warm-up run, with its bytecode cached as an installed package has it), and
   the top entries of ``python -X importtime`` for it.

With ``--against DIR`` (another checkout of nurbsgrid, e.g. ``git worktree add /tmp/old
HEAD~3``) it prints instead, in the same run, the whole-file times of both (each in its
own worker process, warmed up on models/wing.step, the two taking turns on each file;
wall and CPU time), whether their grids and skips are bitwise equal, and the command's
times (runs alternating; whether the two output files are byte for byte the same) and
top imports of both. ``--only NAME ...`` keeps the corpus
files of those names.

    python benchmarks/bench_files.py [--repeat 3] [--skip-gmsh] [--skip-dask] [--against DIR]
                                     [--only supersonic.stp ...]
"""

from __future__ import annotations

import argparse
import os
import re
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
CORPUS = Path(os.environ.get("NURBSGRID_CORPUS", REPO.parent / "shared" / "corpus"))
SHAPE = (21, 21)

_GMSH = r"""
import sys, time, gmsh
path, nodes = sys.argv[1], int(sys.argv[2])
gmsh.initialize(); gmsh.option.setNumber("General.Terminal", 0)
gmsh.model.occ.importShapes(path); gmsh.model.occ.synchronize()
area = sum(gmsh.model.occ.getMass(2, s) for _, s in gmsh.model.getEntities(2))
h = (area / max(nodes, 1)) ** 0.5
gmsh.option.setNumber("Mesh.MeshSizeMin", 0.5 * h)
gmsh.option.setNumber("Mesh.MeshSizeMax", h)
gmsh.option.setNumber("Mesh.MeshSizeFromCurvature", 0)
gmsh.option.setNumber("Mesh.RecombineAll", 1)
t = time.perf_counter(); gmsh.model.mesh.generate(2); t = time.perf_counter() - t
print(t, len(gmsh.model.mesh.getNodes()[0]))
gmsh.finalize()
"""


def median(fn, repeat):
    times, out = [], None
    for _ in range(repeat):
        t = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t)
    return statistics.median(times), out


def alternating(fns, repeat):
    """The median seconds of each of ``fns``, run in turn ``repeat`` times."""
    times = [[] for _ in fns]
    for _ in range(repeat):
        for fn, seconds in zip(fns, times):
            t = time.perf_counter()
            fn()
            seconds.append(time.perf_counter() - t)
    return [statistics.median(t) for t in times]


def gmsh(path: Path, nodes: int, timeout: float) -> tuple[float, int] | None:
    try:
        proc = subprocess.run([sys.executable, "-c", _GMSH, str(path), str(nodes)],
                              capture_output=True, text=True, timeout=timeout)  # fmt: skip
    except subprocess.TimeoutExpired:
        return None
    if proc.returncode != 0 or not proc.stdout.strip():
        return None
    t, n = proc.stdout.split()[-2:]
    return float(t), int(n)


def command(repeat: int) -> tuple[float, list[tuple[float, str]]]:
    folder = Path(tempfile.mkdtemp())
    argv = [sys.executable, "-m", "nurbsgrid", "mesh", str(REPO / "models" / "wing.step"), "-o", str(folder / "w.x"),
            "--shape", "21x21"]  # fmt: skip
    env = command_environment(REPO, folder / "bytecode")
    subprocess.run(argv, check=True, capture_output=True, env=env)  # warm-up: bytecode and numba caches
    seconds, _ = median(lambda: subprocess.run(argv, check=True, capture_output=True, env=env), repeat)
    return seconds, import_times(REPO, folder / "bytecode")


_WORKER = r"""
import hashlib, sys, time
sys.path.insert(0, sys.argv[1])
import nurbsgrid as ng
assert ng.__file__.startswith(sys.argv[1]), ng.__file__
ng.mesh_cad(sys.argv[2], (21, 21))
print("ready", flush=True)
for line in sys.stdin:
    t, c = time.perf_counter(), time.process_time()
    result = ng.mesh_cad(line.strip(), (21, 21))
    seconds, cpu = time.perf_counter() - t, time.process_time() - c
    faces = len(set(result.indices)) + len(result.skipped)
    # the results, bit for bit: every grid's name, points, parameter-space and native uv
    # and folded cells, the indices, and the skip reasons
    h = hashlib.sha1(repr((result.indices, result.skipped)).encode())
    for g in result.grids:
        h.update(g.name.encode())
        for a in (g.points, g.uv, g.native_uv, g.folded):
            h.update(b"-" if a is None else repr((a.shape, a.dtype.str)).encode() + a.tobytes())
    print(seconds, cpu, faces, len(result.grids), h.hexdigest(), flush=True)
"""


def against(files: list[Path], other: Path, repeat: int) -> None:
    """Whole-file times of this checkout and ``other``, side by side, and the command."""
    trees = {"this": REPO, "other": other.resolve()}
    workers = {}
    for name, tree in trees.items():
        env = dict(os.environ, PYTHONPATH=str(tree))
        workers[name] = subprocess.Popen(
            [sys.executable, "-c", _WORKER, str(tree), str(REPO / "models" / "wing.step")],
            stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True, env=env, cwd=tree,
        )  # fmt: skip
        assert workers[name].stdout.readline().strip() == "ready"
    print(f"## Whole files, mesh_cad(shape={SHAPE[0]}x{SHAPE[1]}): this checkout against {other}; "
          f"median of {repeat}, runs alternating\n")  # fmt: skip
    print("| file | faces | ms/face other | ms/face this | s other | s this | other / this | "
          "CPU ms/face other | CPU ms/face this | results |")  # fmt: skip
    print("|---|---|---|---|---|---|---|---|---|---|")
    totals = {"this": 0.0, "other": 0.0}
    cpu_totals = {"this": 0.0, "other": 0.0}
    all_faces = 0
    differ = []
    for path in files:
        times = {"this": [], "other": []}
        cpus = {"this": [], "other": []}
        digests = {"this": set(), "other": set()}
        for _ in range(repeat):
            for name in ("other", "this"):
                workers[name].stdin.write(f"{path}\n")
                workers[name].stdin.flush()
                seconds, cpu, faces, _, digest = workers[name].stdout.readline().split()
                times[name].append(float(seconds))
                cpus[name].append(float(cpu))
                digests[name].add(digest)
        same = digests["this"] == digests["other"] and len(digests["this"]) == 1
        if not same:
            differ.append(path.name)
        m = {name: statistics.median(t) for name, t in times.items()}
        c = {name: statistics.median(t) for name, t in cpus.items()}
        faces = int(faces)
        all_faces += faces
        for name in totals:
            totals[name] += m[name]
            cpu_totals[name] += c[name]
        print(f"| {path.name} | {faces} | {1e3 * m['other'] / faces:.1f} | {1e3 * m['this'] / faces:.1f} | "
              f"{m['other']:.2f} | {m['this']:.2f} | {m['other'] / m['this']:.2f} | "
              f"{1e3 * c['other'] / faces:.1f} | {1e3 * c['this'] / faces:.1f} | "
              f"{'bitwise equal' if same else 'DIFFER'} |", flush=True)  # fmt: skip
    for w in workers.values():
        w.stdin.close()
        w.wait()
    print(f"\nAll files, {all_faces} faces: other {1e3 * totals['other'] / all_faces:.1f} ms a face, "
          f"this {1e3 * totals['this'] / all_faces:.1f} ms a face (CPU: other "
          f"{1e3 * cpu_totals['other'] / all_faces:.1f}, this {1e3 * cpu_totals['this'] / all_faces:.1f}); grids and skips "
          f"{'bitwise equal on every file' if not differ else 'DIFFER on ' + ', '.join(differ)}\n")  # fmt: skip
    folder = Path(tempfile.mkdtemp())
    runs = {"this": [], "other": []}
    cpu = {"this": [], "other": []}
    for k in range(repeat + 1):  # the first round warms up (bytecode and numba caches): not timed
        for name, tree in (("other", trees["other"]), ("this", trees["this"])):
            argv = [sys.executable, "-m", "nurbsgrid", "mesh", str(REPO / "models" / "wing.step"), "-o",
                    str(folder / f"{name}.x"), "--shape", "21x21"]  # fmt: skip
            before = resource.getrusage(resource.RUSAGE_CHILDREN)
            t = time.perf_counter()
            subprocess.run(argv, check=True, capture_output=True, cwd=tree, env=command_environment(tree, folder / name))
            if k:
                runs[name].append(time.perf_counter() - t)
                after = resource.getrusage(resource.RUSAGE_CHILDREN)
                cpu[name].append(after.ru_utime - before.ru_utime + after.ru_stime - before.ru_stime)
    same = (folder / "this.x").read_bytes() == (folder / "other.x").read_bytes()
    print(f"## The command `nurbsgrid mesh models/wing.step -o w.x --shape 21x21`, median of {repeat}, "
          f"runs alternating; output files {'byte for byte the same' if same else 'DIFFER'}\n")  # fmt: skip
    for name in ("other", "this"):
        print(f"- {name}: {statistics.median(runs[name]):.2f} s ({', '.join(f'{r:.2f}' for r in runs[name])}); "
              f"CPU {statistics.median(cpu[name]):.2f} s")  # fmt: skip
    for name in ("other", "this"):
        print(f"\nTop imports, {name} (python -X importtime, cumulative s):\n")
        for s, module in import_times(trees[name], folder / name):
            print(f"- {module}: {s:.3f}")


def command_environment(tree: Path, bytecode: Path) -> dict[str, str]:
    """The command's environment: ``tree`` imported, bytecode written and read in its own
    folder (as an installed package has it; PYTHONDONTWRITEBYTECODE would compile every
    module from source in every run: 0.2 s here)."""
    env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
    return dict(env, PYTHONPATH=str(tree), PYTHONPYCACHEPREFIX=str(bytecode))


def import_times(tree: Path, bytecode: Path) -> list[tuple[float, str]]:
    """The ten slowest top-level imports of the command, run in ``tree`` (bytecode in
    ``bytecode``, see :func:`command_environment`)."""
    out = Path(tempfile.mkdtemp()) / "w.x"
    argv = [sys.executable, "-X", "importtime", "-m", "nurbsgrid", "mesh", str(REPO / "models" / "wing.step"),
            "-o", str(out), "--shape", "21x21"]  # fmt: skip
    proc = subprocess.run(argv, capture_output=True, text=True, cwd=tree, env=command_environment(tree, bytecode))
    rows = []
    for line in proc.stderr.splitlines():
        m = re.match(r"import time:\s+(\d+) \|\s+(\d+) \|(\s*)(\S+)", line)
        if m and not m.group(3).strip() and len(m.group(3)) <= 1:
            rows.append((int(m.group(2)) / 1e6, m.group(4)))
    rows.sort(reverse=True)
    return rows[:10]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--skip-gmsh", action="store_true")
    parser.add_argument("--skip-dask", action="store_true")
    parser.add_argument("--gmsh-timeout", type=float, default=300.0)
    parser.add_argument("--against", type=Path, help="another checkout to time side by side")
    parser.add_argument("--only", nargs="+", metavar="NAME", help="only the corpus files of these names")
    args = parser.parse_args()

    import nurbsgrid as ng

    files = sorted(p for p in CORPUS.rglob("*") if p.suffix.lower() in (".stp", ".step", ".igs", ".iges"))
    if args.only:
        files = [p for p in files if p.name in args.only]
    if not files:
        sys.exit(f"no corpus files at {CORPUS}: set NURBSGRID_CORPUS (or check --only)")
    if args.against is not None:
        against(files, args.against, args.repeat)
        return
    ng.mesh_cad(REPO / "models" / "wing.step", SHAPE)  # compile / load the kernels once

    print(f"## Whole files, mesh_cad(shape={SHAPE[0]}x{SHAPE[1]}), 101 x 101 backgrounds; median of {args.repeat}\n")
    print("| file | faces | gridded | s | faces/s | ms/face | points | Gmsh quads s | Gmsh nodes | nurbsgrid / Gmsh |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    total_s = total_faces = 0
    for path in files:
        seconds, result = median(lambda: ng.mesh_cad(path, SHAPE), args.repeat)
        faces = len(set(result.indices)) + len(result.skipped)  # a decomposed face is several blocks
        points = sum(g.points.shape[0] * g.points.shape[1] for g in result.grids)
        total_s += seconds
        total_faces += faces
        g = None if args.skip_gmsh else gmsh(path, points, args.gmsh_timeout)
        gcols = f"{g[0]:.2f} | {g[1]} | {seconds / g[0]:.2f}" if g else "- | - | -"
        print(f"| {path.name} | {faces} | {len(result.grids)} | {seconds:.2f} | {faces / seconds:.0f} | "
              f"{1e3 * seconds / faces:.1f} | {points} | {gcols} |", flush=True)  # fmt: skip
    print(f"\nAll files: {total_faces} faces in {total_s:.1f} s, {1e3 * total_s / total_faces:.1f} ms a face.\n")

    print("## Two worker processes (jobs=2), side by side with serial\n")
    print("| job | serial s | jobs=2 s | speed-up |")
    print("|---|---|---|---|")
    supersonic = CORPUS / "afem" / "supersonic.stp"
    jobs = [("supersonic.stp", lambda j: ng.mesh_cad(supersonic, SHAPE, jobs=j)),
            ("whole corpus, mesh_many", lambda j: ng.mesh_many(files, SHAPE, jobs=j))]  # fmt: skip
    for name, run in jobs:
        s1, _ = median(lambda: run(None), args.repeat)
        s2, _ = median(lambda: run(2), args.repeat)
        print(f"| {name} | {s1:.2f} | {s2:.2f} | {s1 / s2:.2f} |", flush=True)

    if not args.skip_dask:
        import dask
        from distributed import Client, LocalCluster

        for profiled in (True, False):  # Dask's default, and its workers' profiler off
            t = time.perf_counter()
            with dask.config.set({"distributed.worker.profile.enabled": profiled}), \
                    LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                 dashboard_address=None) as cluster, Client(cluster) as client:  # fmt: skip
                started = time.perf_counter() - t
                pool = client.get_executor()
                ng.mesh_cad(REPO / "models" / "wing.step", SHAPE, executor=pool)  # workers import and compile
                ng.mesh_many(files, SHAPE, executor=pool)  # and read the files once
                # taking turns: the machine's load drifts over the seconds each takes
                s1, s2, s3 = alternating([lambda: ng.mesh_many(files, SHAPE),
                                          lambda: ng.mesh_many(files, SHAPE, executor=pool),
                                          lambda: ng.mesh_many(files, SHAPE, jobs=2)], args.repeat)  # fmt: skip
            print(f"\nDask LocalCluster, 2 worker processes, workers' profiler {'on' if profiled else 'off'}: "
                  f"start-up {started:.1f} s; whole corpus serial {s1:.2f} s, on the cluster {s2:.2f} s "
                  f"(speed-up {s1 / s2:.2f}), jobs=2 {s3:.2f} s (speed-up {s1 / s3:.2f})\n")  # fmt: skip

    seconds, rows = command(args.repeat)
    print(f"## The command\n\n`nurbsgrid mesh models/wing.step -o w.x --shape 21x21`: {seconds:.2f} s "
          f"(median of {args.repeat}, whole process)\n")  # fmt: skip
    print("Top imports (python -X importtime, cumulative s):\n")
    for s, name in rows:
        print(f"- {name}: {s:.3f}")


if __name__ == "__main__":
    main()
