"""Throughput of nurbsgrid.generate on a background grid alone (no CAD).

Prints grid points per second at 201^2, 801^2 and 2001^2 grid points, bilinear and
bicubic, medians of --repeat runs, on a 101 x 101 background sampled from a sphere
patch with clustered spacing. The one-time numba compilation (or cache load) is
timed apart.

    python benchmarks/bench_core.py [--repeat 5]
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np


def sphere_background(n: int = 101) -> np.ndarray:
    a = np.linspace(0.0, 1.0, n) ** 1.5
    lon, lat = np.meshgrid(-0.9 + 1.8 * a, -0.7 + 1.4 * a, indexing="ij")
    return 2.0 * np.stack([np.cos(lat) * np.cos(lon), np.cos(lat) * np.sin(lon), np.sin(lat)], axis=-1)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--sizes", default="201,801,2001")
    args = parser.parse_args(argv)

    t = time.perf_counter()
    import nurbsgrid as ng

    bg = ng.BackgroundGrid(sphere_background())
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
