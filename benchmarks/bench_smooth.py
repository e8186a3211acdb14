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
    python benchmarks/bench_smooth.py --numbers   # the grids' properties, no timing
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


def numbers() -> None:
    """Parameterization independence, orthogonality, quality and distance to the surface,
    on the test cases of tests/test_smooth.py."""
    sys.path.insert(0, str(REPO / "tests"))
    import test_smooth as t

    for make in (t.sphere_face, t.distorted_face):
        bg = make()
        size = t.size_of(bg.points)
        out = {sp: t.smoothed(bg, (41, 41), Smoothing(), space=sp) for sp in ("uniform", "arclength")}
        gap_tfi = np.linalg.norm(out["uniform"][0].points - out["arclength"][0].points, axis=-1).max() / size
        gap = np.linalg.norm(out["uniform"][1] - out["arclength"][1], axis=-1).max() / size
        print(f"{bg.name}: uniform vs arc-length space, largest distance / face size: TFI {gap_tfi:.3e}, smoothed {gap:.3e}")
    for spacing in (0.005, None):
        grid, pts, res, _ = t.smoothed(t.indented_face(), (41, 41), Smoothing(orthogonal=("jmin",), spacing=spacing))
        a0, d0 = t.wall_angles(grid.points)
        a, d = t.wall_angles(pts)
        target = spacing if spacing is not None else d0
        print(f"indented face, orthogonal jmin, spacing {spacing}: largest |angle - 90| TFI {np.abs(a0 - 90).max():.3f} deg, "
              f"smoothed {np.abs(a - 90).max():.2e} deg; first cell / requested - 1: TFI {np.abs(d0 / target - 1).max():.3f}, "
              f"smoothed {np.abs(d / target - 1).max():.2e} ({res.status}, {res.iterations} iterations)")

    from nurbsgrid.edges import boundary_sides
    from nurbsgrid.metrics import fold_mask
    from nurbsgrid.tfi import tfi

    bg = t.indented_face(121, 101, depth=0.5, curved=False)
    mapper = Mapper(bg, GridOptions())
    G = ng.Geometric
    dist = {"jmin": G(1.12), "jmax": G(1.12, reverse=True), "imin": G(1.12), "imax": G(1.12, reverse=True)}
    sides = boundary_sides(bg.points, mapper.U, mapper.V, (31, 31), dist, "arclength")
    index = np.linspace(0.0, 1.0, 31)
    w0 = tfi(sides["imin"], sides["imax"], sides["jmin"], sides["jmax"], index, index, index, index)
    folds = int(fold_mask(mapper.evaluate(mapper.locate(w0))[0]).sum())
    for control in ("thomas-middlecoff", "none"):
        res = smooth(w0, mapper_derivatives(mapper), Smoothing(control=control))
        after = int(fold_mask(mapper.evaluate(mapper.locate(res.w))[0]).sum())
        print(f"concave side, index-blended TFI: {folds} folded cells; smoothed ({control}): {after} ({res.status})")

    def row(label, p):
        q = ng.quality(p)
        print(f"  {label:<9} skewness max {q.skewness_max:.4f} mean {q.skewness_mean:.4f}  "
              f"length ratio i/j {q.length_ratio_i:.4f}/{q.length_ratio_j:.4f}  folded {q.folded}")

    grid, pts, res, _ = t.smoothed(hsct_background_small(), (41, 31), Smoothing(), edge_measure="parameter")
    print(f"HSCT case 1 (81x41 background, 41x31 grid): {res.status}, {res.iterations} iterations")
    row("TFI", grid.points)
    row("smoothed", pts)
    try:
        faces = ng.read_cad(REPO / "models" / "distorted_patch.step")
    except Exception as exc:  # no cadquery
        print(f"distorted_patch.step: skipped ({exc})")
        return
    bg = ng.sample_face(faces[0], (101, 101))
    for exact in (False, True):
        grid, pts, res, _ = t.smoothed(bg, (41, 41), Smoothing(), exact=exact)
        print(f"distorted_patch.step, 101x101 background, 41x41 grid, exact={exact}: {res.status}, {res.iterations} iterations")
        row("TFI", grid.points)
        row("smoothed", pts)
        if exact:
            print(f"  distance to the exact surface / face size: {bg.surface.distance(pts).max() / bg.surface.size:.2e}")
    _, pts, res, _ = t.smoothed(bg, (41, 41), Smoothing(orthogonal=("jmin",)), exact=True)
    print(f"  with orthogonal jmin: distance / size {bg.surface.distance(pts).max() / bg.surface.size:.2e} ({res.status})")


def hsct_background_small() -> ng.BackgroundGrid:
    sys.path.insert(0, str(REPO / "examples"))
    from _cases import hsct_wing

    return hsct_wing(81, 41)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--sizes", default="101,201,401")
    parser.add_argument("--numbers", action="store_true", help="print the grids' properties instead")
    args = parser.parse_args(argv)
    if args.numbers:
        numbers()
        return 0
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
