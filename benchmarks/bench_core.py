"""Throughput of nurbsgrid.generate on a background grid alone (no CAD).

Prints grid points per second at 201^2, 801^2 and 2001^2 grid points, bilinear and
bicubic, medians of --repeat runs, on a 101 x 101 background sampled from a sphere
patch with clustered spacing. The one-time numba compilation (or cache load) is
timed apart.

``--jit`` measures instead where each kernel's two modes cross (nurbsgrid._jit): in a
fresh process, the kernels of a small job (a 21 x 21 grid on that background) are run
uncompiled, their time set against their ``work`` estimate, then compiled: the first
load (numba's import and set-up with it), each next load, and the compiled run.

    python benchmarks/bench_core.py [--repeat 5] [--jit]
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import time

import numpy as np


def sphere_background(n: int = 101) -> np.ndarray:
    a = np.linspace(0.0, 1.0, n) ** 1.5
    lon, lat = np.meshgrid(-0.9 + 1.8 * a, -0.7 + 1.4 * a, indexing="ij")
    return 2.0 * np.stack([np.cos(lat) * np.cos(lon), np.cos(lat) * np.sin(lon), np.sin(lat)], axis=-1)


def crossover() -> None:
    """The --jit table (run in a fresh process: numba not imported yet)."""
    from nurbsgrid import _jit

    calls: dict[str, tuple] = {}
    python = _jit.Kernel.python.fget

    def first_call(kernel):  # the uncompiled function, recording each kernel's first call
        run = python(kernel)

        def call(*args):
            if kernel.work is not None:  # not a helper that only kernels call
                calls.setdefault(kernel.__name__, (kernel, args))
            return run(*args)

        return call

    _jit.MODE = "python"
    _jit.Kernel.python = property(first_call)
    import nurbsgrid as ng

    bg = ng.BackgroundGrid(sphere_background())
    ng.generate(bg, (21, 21))
    print("| kernel | work estimate, us | uncompiled, us | ratio | load, ms | compiled, us | crossover, us of work |")
    print("|---|---|---|---|---|---|---|")
    for name, (kernel, args) in calls.items():
        copies = [[a.copy() if hasattr(a, "copy") else a for a in args] for _ in range(3)]
        t = time.perf_counter()
        python(kernel)(*copies[0])
        slow = time.perf_counter() - t
        t = time.perf_counter()
        kernel.compiled(*copies[1])
        load = time.perf_counter() - t
        t = time.perf_counter()
        kernel.compiled(*copies[2])
        fast = time.perf_counter() - t
        work = kernel.work(*args)
        per = (slow - fast) / work  # seconds saved per unit of work by compiling (work in us)
        print(f"| {name} | {work} | {1e6 * slow:.0f} | {1e6 * slow / work:.2f} | {1e3 * load:.1f} | "
              f"{1e6 * fast:.0f} | {load / per:.0f} |")  # fmt: skip
    print(f"\nThe budgets (nurbsgrid._jit): {_jit.SETUP_WORK} us of work for all kernels before the first "
          f"is compiled (the first load includes numba's import and set-up), then {_jit.PYTHON_WORK} us "
          "a kernel.")  # fmt: skip


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--sizes", default="201,801,2001")
    parser.add_argument("--jit", action="store_true", help="where uncompiled and compiled kernels cross")
    parser.add_argument("--jit-child", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.jit_child:
        crossover()
        return 0
    if args.jit:
        env = {k: v for k, v in os.environ.items() if k != "NURBSGRID_JIT"}
        return subprocess.run([sys.executable, __file__, "--jit-child"], env=env).returncode

    t = time.perf_counter()
    import nurbsgrid as ng
    from nurbsgrid._jit import compiled

    bg = ng.BackgroundGrid(sphere_background())
    with compiled():  # small calls would run uncompiled: the timings below are of compiled kernels
        for interpolation in ("bilinear", "bicubic"):
            ng.generate(bg, (5, 5), interpolation=interpolation)
    print(f"import + first call (numba compile or cache load): {time.perf_counter() - t:.2f} s")
    print(f"{'interpolation':<13} {'grid':>11} {'median s':>9} {'M points/s':>11} {'us/point':>9} {'patches':>8} {'newton':>7}")
    for interpolation in ("bilinear", "bicubic"):
        for n in (int(s) for s in args.sizes.split(",")):
            times = []
            for _ in range(args.repeat):
                t = time.perf_counter()
                g = ng.generate(bg, (n, n), interpolation=interpolation)
                times.append(time.perf_counter() - t)
            med = statistics.median(times)
            print(
                f"{interpolation:<13} {f'{n}x{n}':>11} {med:9.3f} {n * n / med / 1e6:11.2f} "
                f"{med / (n * n) * 1e6:9.3f} {g.stats.patches:8.2f} {g.stats.newton:7.2f}"
            )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
