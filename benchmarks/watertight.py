"""Conformal shells of every corpus file: open and non-manifold edges of the merged mesh, unsewn and sewn.

For each file, at a spacing of 1/40 of the model's diagonal, ``mesh_cad(spacing=...)``
without sewing and with it (the default); the blocks are merged into one triangle mesh
(shared points merged exactly, as ``ng.write(..., merge=True)`` does) and its edges
counted: open (used by one triangle) and non-manifold (by more than two). Beside them,
the CAD's own free edges as read and after sewing, and the shell's open edges (edges
bounding one block side: the CAD's free edges and edges beside skipped faces).

    python benchmarks/watertight.py
"""

from __future__ import annotations

import os
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
CORPUS = Path(os.environ.get("NURBSGRID_CORPUS", REPO.parent / "shared" / "corpus"))


def mesh_edges(grids) -> tuple[int, int]:
    from nurbsgrid.io._base import as_blocks
    from nurbsgrid.io.mesh import merged_triangles

    _, tris = merged_triangles(as_blocks(grids))
    edges = np.sort(np.concatenate([tris[:, [0, 1]], tris[:, [1, 2]], tris[:, [2, 0]]]), axis=1)
    edges = edges[edges[:, 0] != edges[:, 1]]  # collapsed cells at poles
    _, counts = np.unique(edges, axis=0, return_counts=True)
    return int((counts == 1).sum()), int((counts > 2).sum())


def main() -> None:
    import nurbsgrid as ng

    files = sorted(p for p in CORPUS.rglob("*") if p.suffix.lower() in (".stp", ".step", ".igs", ".iges"))
    print("| file | blocks | skipped | CAD free edges as read -> sewn | mesh open edges unsewn -> sewn | "
          "mesh non-manifold unsewn -> sewn | shell open edges | faces sewing left alone | s |")  # fmt: skip
    print("|---|---|---|---|---|---|---|---|---|")
    for path in files:
        model = ng.read_cad(path)
        spacing = model.shape.BoundingBox().DiagonalLength / 40
        t = time.perf_counter()
        loose = ng.mesh_cad(path, spacing=spacing, sew=False)
        sewn = ng.mesh_cad(path, spacing=spacing)
        seconds = time.perf_counter() - t
        (o0, n0), (o1, n1) = mesh_edges(loose.grids), mesh_edges(sewn.grids)
        rep = sewn.shell.sewing
        print(f"| {path.name} | {len(sewn.grids)} | {len(sewn.skipped)} | {rep.free_before} -> {rep.free_after} | "
              f"{o0} -> {o1} | {n0} -> {n1} | {len(sewn.shell.open_edges)} | {len(rep.undone)} | {seconds:.1f} |",
              flush=True)  # fmt: skip


if __name__ == "__main__":
    main()
