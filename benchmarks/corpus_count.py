"""How many corpus faces of nonzero area get gridded (shape mode), and why the rest not.

    python benchmarks/corpus_count.py [--corpus DIR] [--shape 21x21] [--background 41x41]

Per file: faces, faces of nonzero area (OpenCASCADE's surface area above 1e-9 of the
square of the face's bounding-box diagonal), those gridded (one block or several),
those decomposed into blocks and the block count, then every skip of a face of nonzero
area with its reason, and every face made in a milder parameter space than asked (with
its blocks, their worst skewness and why); last the totals. Grids are made on the exact surface
(``exact=True``), as tests/test_occ_corpus.py does.
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

from OCP.Bnd import Bnd_Box
from OCP.BRepBndLib import BRepBndLib
from OCP.BRepGProp import BRepGProp
from OCP.GProp import GProp_GProps

from nurbsgrid.mesh import mesh_cad
from nurbsgrid.metrics import quality
from nurbsgrid.occ.read import read_cad

EXTS = {".step", ".stp", ".igs", ".iges", ".brep"}


def has_area(face) -> bool:
    props = GProp_GProps()
    BRepGProp.SurfaceProperties_s(face.wrapped, props)
    box = Bnd_Box()
    BRepBndLib.Add_s(face.wrapped, box)
    if box.IsVoid():
        return False
    x0, y0, z0, x1, y1, z1 = box.Get()
    diag2 = (x1 - x0) ** 2 + (y1 - y0) ** 2 + (z1 - z0) ** 2
    return abs(props.Mass()) > 1e-9 * diag2


def main(argv: list[str] | None = None) -> int:
    default = os.environ.get("NURBSGRID_CORPUS") or str(Path(__file__).resolve().parents[2] / "shared" / "corpus")
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--corpus", default=default)
    parser.add_argument("--shape", default="21x21")
    parser.add_argument("--background", default="41x41")
    args = parser.parse_args(argv)
    shape = tuple(int(x) for x in args.shape.split("x"))
    background = tuple(int(x) for x in args.background.split("x"))
    root = Path(args.corpus)
    files = sorted(p for p in root.rglob("*") if p.suffix.lower() in EXTS)
    if not files:
        print(f"no CAD files under {root}")
        return 1
    totals = dict(faces=0, area=0, gridded=0, decomposed=0, blocks=0, folded=0, milder=0)
    for path in files:
        t = time.perf_counter()
        model = read_cad(path)
        area = [has_area(f) for f in model]
        result = mesh_cad(path, shape, background=background, exact=True)
        faces = sorted(set(result.indices))
        decomposed = [k for k in faces if len(result.blocks_of(k)) > 1]
        folded = sum(g.folded is not None or quality(g.points).folded > 0 for g in result.grids)
        gridded = sum(area[k] for k in faces)
        print(f"{path.relative_to(root)}: {len(model)} faces, {sum(area)} of nonzero area, {gridded} gridded "
              f"({len(decomposed)} as {sum(len(result.blocks_of(k)) for k in decomposed)} blocks), "
              f"{folded} folded blocks, {time.perf_counter() - t:.1f} s")
        for k, reason in result.skipped:
            if area[k]:
                print(f"    skipped {k}: {reason}")
        for k, note in result.notes:
            grids = result.blocks_of(k)
            worst = max(quality(g.points).skewness_max for g in grids)
            print(f"    milder space {k} ({len(grids)} block{'s' if len(grids) > 1 else ''}, skewness max "
                  f"{worst:.3f}): {note}")
        totals["milder"] += len(result.notes)
        totals["faces"] += len(model)
        totals["area"] += sum(area)
        totals["gridded"] += gridded
        totals["decomposed"] += len(decomposed)
        totals["blocks"] += sum(len(result.blocks_of(k)) for k in decomposed)
        totals["folded"] += folded
    share = 100.0 * totals["gridded"] / max(totals["area"], 1)
    print(f"total: {totals['gridded']} of {totals['area']} faces of nonzero area gridded ({share:.1f}%), "
          f"{totals['decomposed']} of them as {totals['blocks']} blocks, {totals['milder']} in a milder parameter "
          f"space; {totals['folded']} folded blocks; {totals['faces']} faces in all")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
