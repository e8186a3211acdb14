"""Conformal shells of the corpus at several spacings: which faces are skipped, and
whether the shell is open only where the CAD is after sewing.

For each file and each spacing (the model's diagonal over each division given), one
``mesh_cad(path, spacing=...)``; printed: blocks, the faces skipped for a reason other
than having no area or being held twice, the shell's open edges beside the CAD's free
edges after sewing, and the time. ``benchmarks/watertight.py`` gives the merged mesh's
edges at 1/40.

    python benchmarks/spacings.py                       # 1/20, 1/30, 1/40, 1/60, 1/80
    python benchmarks/spacings.py --divisions 80 --solids skin --smoothing --files 777-200LR_Onshape.step
"""

from __future__ import annotations

import argparse
import os
import time
import warnings
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
CORPUS = Path(os.environ.get("NURBSGRID_CORPUS", REPO.parent / "shared" / "corpus"))
# skip reasons of faces that have nothing to grid
NOTHING = ("collapses to a point", "has zero area", "the file holds it twice")


def main() -> None:
    import nurbsgrid as ng

    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--divisions", type=int, nargs="+", default=[20, 30, 40, 60, 80],
                        help="spacings as the model's diagonal over these")
    parser.add_argument("--files", nargs="+", help="file names in the corpus (default: all)")
    parser.add_argument("--solids", choices=("together", "each", "skin"), default="together")
    parser.add_argument("--smoothing", action="store_true", help="elliptic smoothing of every grid")
    parser.add_argument("--reasons", action="store_true", help="print each skipped face's reason")
    args = parser.parse_args()
    files = sorted(p for p in CORPUS.rglob("*") if p.suffix.lower() in (".stp", ".step", ".igs", ".iges"))
    if args.files:
        files = [p for p in files if p.name in args.files]
    options = ng.GridOptions(smoothing=True) if args.smoothing else None
    print("| file | spacing | blocks | faces skipped (not of zero area, not repeats) | shell open edges | "
          "CAD free edges, sewn | s |")
    print("|---|---|---|---|---|---|---|")
    for path in files:
        diagonal = ng.read_cad(path).shape.BoundingBox().DiagonalLength
        for k in args.divisions:
            t = time.perf_counter()
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")  # milder spaces, smoothing stopped early: in the notes
                result = ng.mesh_cad(path, spacing=diagonal / k, solids=args.solids, options=options)
            seconds = time.perf_counter() - t
            skipped = [(n, why) for n, why in result.skipped if not any(s in why for s in NOTHING)]
            shell = result.shell
            print(f"| {path.name} | 1/{k} | {len(result.grids)} | {', '.join(str(n) for n, _ in skipped) or '-'} | "
                  f"{len(shell.open_edges)} | {shell.sewing.free_after} | {seconds:.1f} |", flush=True)
            if args.reasons:
                for _, why in skipped:
                    print(f"    {why}", flush=True)


if __name__ == "__main__":
    main()
