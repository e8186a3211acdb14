"""nurbsgrid against Gmsh's transfinite mesher on the same 4-sided B-spline face.

Builds a tapered wing's upper surface (a B-spline face approximated through NACA-like
sections with cadquery), writes it to STEP, and at each grid size times, in one run:

- nurbsgrid ``sample_face`` (101 x 101 background) + ``generate`` with bilinear
  patches, bicubic patches, and ``exact=True`` (bicubic native uv, true surface);
- Gmsh (PyPI ``gmsh``): the STEP face with transfinite curves of the same node
  counts, a transfinite surface, recombined into quads: ``mesh.generate(2)``.

Each time is the median of --repeat runs, Gmsh's and each mode's taking turns (after one
untimed run of each mode at that size). Printed: seconds, microseconds per grid
point, the ratio to Gmsh, mean patches searched and Newton iterations per point, and
the peak memory nurbsgrid allocated (tracemalloc: numpy arrays and Python objects).
Then the peak resident memory of a fresh process meshing the largest grid, and the
command line: ``nurbsgrid mesh wing.step -o wing.x`` against the same library
call plus the interpreter's import time, and ``nurbsgrid --help``.

    python benchmarks/bench_gmsh.py [--repeat 3] [--sizes 201,801,2001]
"""

from __future__ import annotations

import argparse
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
import tracemalloc
from pathlib import Path

import numpy as np


def wing_face():
    """The upper surface of a tapered, swept wing: one 4-sided B-spline face."""
    import cadquery as cq

    x = 0.5 * (1 - np.cos(np.linspace(0, np.pi, 25)))  # cosine clustering at both edges
    zt = 0.6 * (0.2969 * np.sqrt(x) - 0.126 * x - 0.3516 * x**2 + 0.2843 * x**3 - 0.1036 * x**4)
    sections = []
    for eta in np.linspace(0, 1, 9):
        chord, xle, y = 2.0 - 1.2 * eta, 1.0 * eta, 5.0 * eta
        sections.append([cq.Vector(xle + chord * a, y, chord * z) for a, z in zip(x, zt)])
    return cq.Face.makeSplineApprox(sections, tol=1e-6)


def median_time(fn, repeat):
    times, out = [], None
    for _ in range(repeat):
        t = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t)
    return statistics.median(times), out


def gmsh_once(step: str, n: int) -> float:
    """Seconds of one ``mesh.generate(2)`` of the STEP face, transfinite n x n."""
    import gmsh

    gmsh.initialize()
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.model.occ.importShapes(step)
        gmsh.model.occ.synchronize()
        for _, c in gmsh.model.getEntities(1):
            gmsh.model.mesh.setTransfiniteCurve(c, n)
        for _, s in gmsh.model.getEntities(2):
            gmsh.model.mesh.setTransfiniteSurface(s)
            gmsh.model.mesh.setRecombine(2, s)
        t = time.perf_counter()
        gmsh.model.mesh.generate(2)
        seconds = time.perf_counter() - t
        nodes = len(gmsh.model.mesh.getNodes()[0])
        assert nodes == n * n, f"gmsh made {nodes} nodes, expected {n * n}"
    finally:
        gmsh.finalize()
    return seconds


def gmsh_time(step: str, n: int, repeat: int) -> float:
    return statistics.median(gmsh_once(step, n) for _ in range(repeat))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--sizes", default="201,801,2001")
    parser.add_argument("--background", type=int, default=101)
    args = parser.parse_args(argv)

    import cadquery as cq

    import nurbsgrid as ng

    tmp = Path(tempfile.mkdtemp(prefix="nurbsgrid-bench-"))
    step = str(tmp / "wing.step")
    cq.exporters.export(cq.Workplane().add(wing_face()), step)
    face = ng.read_cad(step)[0]
    nb = (args.background, args.background)

    t = time.perf_counter()
    bg = ng.sample_face(face, shape=nb)
    for interp in ("bilinear", "bicubic"):
        ng.generate(bg, (5, 5), interpolation=interp)
    ng.generate(bg, (5, 5), exact=True)
    print(f"one-time: first sample_face + generate calls (numba compile or cache load): {time.perf_counter() - t:.2f} s")

    modes = {
        "bilinear": dict(interpolation="bilinear"),
        "bicubic": dict(interpolation="bicubic"),
        "exact": dict(interpolation="bicubic", exact=True),
    }
    print(
        f"{'grid':>10} {'method':<9} {'seconds':>8} {'us/pt':>7} {'Mpt/s':>6} {'/gmsh':>6} "
        f"{'patches':>7} {'newton':>6} {'peak MB':>8}"
    )
    for n in (int(s) for s in args.sizes.split(",")):
        runs = {name: (lambda opts=opts: ng.generate(ng.sample_face(face, shape=nb), (n, n), **opts))
                for name, opts in modes.items()}  # fmt: skip
        for run in runs.values():
            run()  # the kernels this size compiles or loads, and first-touch allocations: not timed
        # runs alternating, Gmsh and each mode in turn, so that a slower or faster spell of
        # a shared machine falls on all of them
        times: dict[str, list[float]] = {"gmsh": [], **{name: [] for name in modes}}
        grids = {}
        for _ in range(args.repeat):
            times["gmsh"].append(gmsh_once(step, n))
            for name, run in runs.items():
                t = time.perf_counter()
                grids[name] = run()
                times[name].append(time.perf_counter() - t)
        tg = statistics.median(times["gmsh"])
        print(f"{f'{n}x{n}':>10} {'gmsh':<9} {tg:8.3f} {tg / n**2 * 1e6:7.3f} {n**2 / tg / 1e6:6.2f} {1.0:6.2f}")
        for name, run in runs.items():
            tn, grid = statistics.median(times[name]), grids[name]
            tracemalloc.start()
            run()
            peak = tracemalloc.get_traced_memory()[1] / 2**20
            tracemalloc.stop()
            s = grid.stats
            print(
                f"{f'{n}x{n}':>10} {name:<9} {tn:8.3f} {tn / n**2 * 1e6:7.3f} {n**2 / tn / 1e6:6.2f} "
                f"{tn / tg:6.2f} {s.patches:7.2f} {s.newton:6.2f} {peak:8.0f}"
            )

    n = max(int(s) for s in args.sizes.split(","))
    rss = subprocess.run(
        [sys.executable, "-c", _RSS.format(step=step, n=n, nb=args.background)],
        check=True, capture_output=True, text=True,
    ).stdout.strip()
    print(f"peak RSS of a fresh process, {n}x{n} exact: {rss}")

    exe = shutil.which("nurbsgrid")
    if exe:
        n = 801
        out = str(tmp / "wing.x")
        cmd = [exe, "mesh", step, "-o", out, "--shape", f"{n}x{n}", "--exact"]
        t_cli = statistics.median(_wall(cmd) for _ in range(args.repeat))
        t_import = statistics.median(
            _wall([sys.executable, "-c", "import nurbsgrid, nurbsgrid.occ.read, nurbsgrid.occ.sample, nurbsgrid.io"])
            for _ in range(args.repeat)
        )
        t_lib, _ = median_time(
            lambda: ng.write(out, [ng.generate(ng.sample_face(ng.read_cad(step)[0], shape=nb), (n, n), exact=True)]),
            args.repeat,
        )
        t_help = statistics.median(_wall([exe, "--help"]) for _ in range(5))
        print(
            f"CLI mesh {n}x{n} --exact: {t_cli:.2f} s; library read+sample+generate+write {t_lib:.2f} s "
            f"+ interpreter with imports {t_import:.2f} s = {t_lib + t_import:.2f} s; "
            f"ratio {t_cli / (t_lib + t_import):.2f}"
        )
        print(f"nurbsgrid --help: {t_help:.3f} s")
    else:
        print("nurbsgrid command not installed: CLI timings skipped")
    shutil.rmtree(tmp, ignore_errors=True)
    print(f"machine: {os.cpu_count()} cores, Python {sys.version.split()[0]}, numpy {np.__version__}")
    return 0


_RSS = """
import nurbsgrid as ng


def hwm():  # peak resident memory of this process (ru_maxrss survives exec from a big parent)
    with open("/proc/self/status") as f:
        return next(int(l.split()[1]) for l in f if l.startswith("VmHWM")) / 1024


face = ng.read_cad({step!r})[0]
base = hwm()
ng.generate(ng.sample_face(face, shape=({nb}, {nb})), ({n}, {n}), exact=True)
print(f"{{hwm():.0f}} MB ({{base:.0f}} MB of it the interpreter, cadquery and the model)")
"""


def _wall(cmd: list[str]) -> float:
    t = time.perf_counter()
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return time.perf_counter() - t


if __name__ == "__main__":
    raise SystemExit(main())
