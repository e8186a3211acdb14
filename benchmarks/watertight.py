"""Conformal shells of every corpus file: open and non-manifold edges of the merged mesh, unsewn and sewn.

For each file, at a spacing of 1/40 of the model's diagonal, ``mesh_cad(spacing=...)``
without sewing and with it (the default); the blocks are merged into one triangle mesh
(shared points merged exactly, as ``ng.write(..., merge=True)`` does) and its edges
counted: open (used by one triangle) and non-manifold (by more than two). Beside them,
the CAD's own free edges as read and after sewing, the edges sewing left shared by more
than two faces, the shell's open edges (edges bounding one block side: the CAD's free
edges and edges beside skipped faces) and its non-manifold ones
(``ShellGrid.nonmanifold_edges``), and whether every open / non-manifold segment of the
merged mesh lies on those shell edges. Files of several solids are also gridded as
their outer skin (``solids="skin"``).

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


def segments(grids, uses):
    from nurbsgrid.io._base import as_blocks
    from nurbsgrid.io.mesh import merged_triangles

    points, tris = merged_triangles(as_blocks(grids))
    edges = np.sort(np.concatenate([tris[:, [0, 1]], tris[:, [1, 2]], tris[:, [2, 0]]]), axis=1)
    edges = edges[edges[:, 0] != edges[:, 1]]
    u, counts = np.unique(edges, axis=0, return_counts=True)
    return points[u[uses(counts)]].reshape(-1, 3)


def on_edges(seg, shell, edges) -> str:
    """'yes' when every end of those mesh segments is a shared point of those shell edges."""
    from scipy.spatial import cKDTree

    if len(seg) == 0:
        return "yes"
    if not edges:
        return "no"
    rim = np.concatenate([shell.edge_points[g] for g in edges])
    return "yes" if cKDTree(rim).query(seg)[0].max() == 0.0 else "no"


def main() -> None:
    import nurbsgrid as ng

    files = sorted(p for p in CORPUS.rglob("*") if p.suffix.lower() in (".stp", ".step", ".igs", ".iges"))
    print("| file | blocks | skipped | CAD free edges as read -> sewn | CAD edges of >2 faces, sewn | "
          "mesh open edges unsewn -> sewn | mesh non-manifold unsewn -> sewn | shell open / non-manifold edges | "
          "mesh open on shell open / non-manifold on shell non-manifold | faces sewing left alone | s |")  # fmt: skip
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for path in files:
        model = ng.read_cad(path)
        spacing = model.shape.BoundingBox().DiagonalLength / 40
        t = time.perf_counter()
        loose = ng.mesh_cad(path, spacing=spacing, sew=False)
        sewn = ng.mesh_cad(path, spacing=spacing)
        seconds = time.perf_counter() - t
        (o0, n0), (o1, n1) = mesh_edges(loose.grids), mesh_edges(sewn.grids)
        rep, shell = sewn.shell.sewing, sewn.shell
        fits = (on_edges(segments(sewn.grids, lambda c: c == 1), shell, shell.open_edges) + " / "
                + on_edges(segments(sewn.grids, lambda c: c > 2), shell, shell.nonmanifold_edges))  # fmt: skip
        print(f"| {path.name} | {len(sewn.grids)} | {len(sewn.skipped)} | {rep.free_before} -> {rep.free_after} | "
              f"{rep.nonmanifold} | {o0} -> {o1} | {n0} -> {n1} | {len(shell.open_edges)} / "
              f"{len(shell.nonmanifold_edges)} | {fits} | {len(rep.undone)} | {seconds:.1f} |", flush=True)  # fmt: skip
        if len(set(solid_groups(model))) > 1:
            t = time.perf_counter()
            skin = ng.mesh_cad(path, spacing=spacing, solids="skin")
            o, n = mesh_edges(skin.grids)
            print(f"| {path.name}, skin | {len(skin.grids)} | {len(skin.skipped)} | {skin.shell.sewing.free_before} "
                  f"-> {skin.shell.sewing.free_after} | {skin.shell.sewing.nonmanifold} | | {o} | {n} | "
                  f"{len(skin.shell.open_edges)} / {len(skin.shell.nonmanifold_edges)} | | | "
                  f"{time.perf_counter() - t:.1f} |", flush=True)  # fmt: skip


def solid_groups(model) -> list[int]:
    from nurbsgrid.occ.shell import solid_groups as groups

    return groups(model.occ_shape, model.occ_faces)


if __name__ == "__main__":
    main()
