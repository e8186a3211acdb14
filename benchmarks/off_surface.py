"""How far the grids of every corpus file lie off their CAD surfaces, without and with ``exact``.

For each corpus file ($NURBSGRID_CORPUS, default ../shared/corpus), ``mesh_cad(path,
shape=(21, 21))`` (101 x 101 backgrounds), and for every grid with a known surface each
point projected onto the surface from its native (u, v) (``FaceSurface.distance``):
the largest distance relative to the grid's size, the median over the grids, how
many grids lie more than 1e-4 of their size off, and the worst; beside them, how many
grids the run itself says lie off (``SurfaceGrid.off_surface``: beyond 1e-4 of the
face's surface's size, ``FaceSurface.size``, which is not the grid's). ``--exact`` grids
with ``exact=True`` instead (their points are evaluated on the surface).

    python benchmarks/off_surface.py [--exact] [--only supersonic.stp ...]
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
CORPUS = Path(os.environ.get("NURBSGRID_CORPUS", REPO.parent / "shared" / "corpus"))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--exact", action="store_true")
    parser.add_argument("--only", nargs="+", metavar="NAME")
    args = parser.parse_args()
    import nurbsgrid as ng

    files = sorted(p for p in CORPUS.rglob("*") if p.suffix.lower() in (".stp", ".step", ".igs", ".iges"))
    files = [p for p in files if not args.only or p.name in args.only]
    if not files:
        raise SystemExit(f"no corpus files at {CORPUS}: set NURBSGRID_CORPUS (or check --only)")
    print("| file | grids | largest / size | median / size | grids above 1e-4 | worst grid | the run's notes |")
    print("|---|---|---|---|---|---|---|")
    for path in files:
        result = ng.mesh_cad(path, shape=(21, 21), exact=args.exact)
        off = []
        for g in result.grids:
            if g.surface is None or g.native_uv is None:
                continue
            p = g.points.reshape(-1, 3)
            size = float(np.ptp(p, axis=0).max())
            d = float(g.surface.distance(p, g.native_uv.reshape(-1, 2)).max())
            off.append((d / size if size > 0 else 0.0, g.name))
        off.sort()
        rel = np.array([r for r, _ in off])
        noted = sum(1 for g in result.grids if g.off_surface)
        print(f"| {path.name} | {len(off)} | {rel.max():.2e} | {np.median(rel):.2e} | {int((rel > 1e-4).sum())} | "
              f"{off[-1][1]} | {noted} |")  # fmt: skip


if __name__ == "__main__":
    main()
