"""Iterations and seconds of elliptic smoothing (nurbsgrid.smooth) to its tolerance.

Smooths the TFI grid of two backgrounds without CAD -- a smooth surface sampled at a
strongly distorted, non-separable parameterization (what a B-spline face with a bad
native parameterization gives) and the examples' HSCT-like wing -- at 101^2, 201^2
and 401^2 grid points, in the arc-length space, with the default Smoothing()
(Thomas-Middlecoff, tolerance 1e-6) and with orthogonality and a first-cell spacing at
one side. Prints, per case: the sweeps of every grid of the sequence (coarse to
fine), evaluations of the surface, and the median (min-max) seconds of --repeat runs
of smooth() alone (the TFI and the final locate + evaluate are not timed). The
numba compilation (or cache load) is done once before timing.

    python benchmarks/bench_smooth.py [--repeat 3] [--sizes 101,201,401]
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
import warnings
from pathlib import Path

import numpy as np

import nurbsgrid as ng
from nurbsgrid.options import GridOptions, Smoothing
from nurbsgrid.pipeline import Mapper
from nurbsgrid.smooth import mapper_derivatives, smooth

REPO = Path(__file__).resolve().parents[1]


def distorted_background(ni: int = 101, nj: int = 101) -> ng.BackgroundGrid:
    s = np.linspace(0.0, 1.0, ni)[:, None]
    t = np.linspace(0.0, 1.0, nj)[None, :]
    a = s ** (1.0 + 1.2 * (0.2 + 1.3 * t))
    b = t ** (1.0 + 1.2 * (1.5 - 1.3 * s))
    x, y = 2.0 * a, 1.5 * b
    z = 0.4 * np.exp(-((x - 1.1) ** 2 + (y - 0.7) ** 2) / 0.25) + 0.1 * np.sin(2.0 * x) * y
    return ng.BackgroundGrid(np.stack([x, y, z], axis=-1), name="distorted")


def hsct_background() -> ng.BackgroundGrid:
    sys.path.insert(0, str(REPO / "examples"))
    from _cases import hsct_wing

    return hsct_wing(161, 81)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--sizes", default="101,201,401")
    args = parser.parse_args(argv)
    sizes = [int(s) for s in args.sizes.split(",")]
    backgrounds = {"distorted": distorted_background(), "hsct": hsct_background()}
    cases = {
        "default": Smoothing(),
        "orthogonal jmin": Smoothing(orthogonal=("jmin",)),
    }

    # compile (or load) the kernels once
    bg = backgrounds["distorted"]
    mapper = Mapper(bg, GridOptions())
    smooth(ng.generate(bg, (21, 21)).uv, mapper_derivatives(mapper), Smoothing(orthogonal=("jmin",)))

    head = f"{'background':<10} {'smoothing':<16} {'grid':>8} {'status':<10} {'sweeps (coarse..fine)':<26} {'evals':>5} {'seconds':>22}"
    print(head)
    print("-" * len(head))
    for name, bg in backgrounds.items():
        mapper = Mapper(bg, GridOptions())
        surface_map = mapper_derivatives(mapper)
        for label, opts in cases.items():
            for n in sizes:
                w0 = ng.generate(bg, (n, n)).uv
                times = []
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")
                    for _ in range(args.repeat):
                        t = time.perf_counter()
                        result = smooth(w0, surface_map, opts)
                        times.append(time.perf_counter() - t)
                sweeps = "/".join(str(level[2]) for level in result.levels)
                spread = f"{statistics.median(times):.3f} ({min(times):.3f}-{max(times):.3f})"
                status = "converged" if result.converged else result.status
                print(f"{name:<10} {label:<16} {f'{n}x{n}':>8} {status:<10} {sweeps:<26} {result.evaluations:>5} {spread:>22}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
