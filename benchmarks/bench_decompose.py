"""Decomposed faces against Gmsh on the same faces: skewness of the cells, side by side.

For each model of ``examples/make_decomposition_models.py`` (``models/``; run it first):

- nurbsgrid: ``mesh_cad(path, (21, 21), exact=True)``, the face decomposed into 4-sided
  blocks (the block count, the largest and the mean equiangle skewness over all cells
  of all blocks, and the time);
- Gmsh's transfinite mesher: the face with ``setTransfiniteSurface`` (and its curves
  transfinite); whether Gmsh refuses it (it does for holes and for more or fewer than
  3 or 4 corners) and what it says;
- Gmsh's default mesher with quads (``Mesh.RecombineAll = 1``, Blossom recombination,
  ``Mesh.Algorithm = 8``, Frontal-Delaunay for quads), at the same edge spacing as
  nurbsgrid's (the face's outer perimeter over ``2 * (20 + 20)``): quads and
  triangles left, largest and mean equiangle skewness of its quads.

Skewness is ``max((amax - 90) / 90, (90 - amin) / 90)`` over each quad's corner angles,
the same formula for both (:func:`nurbsgrid.quality` for the structured blocks).

    python benchmarks/bench_decompose.py [--models models/]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from nurbsgrid.mesh import mesh_cad
from nurbsgrid.metrics import quality

MODELS = Path(__file__).resolve().parents[1] / "models"
NAMES = ["disc_cap", "plate_1_hole", "plate_2_holes", "plate_5_holes", "l_outline", "t_outline", "u_outline",
         "fillet_pentagon", "fuselage_wing_root", "tube_seam_slot", "half_disc", "spike_plate", "slot_plate", "notch_step_plate"]


def quad_skewness(quads: np.ndarray) -> np.ndarray:
    """(n,) equiangle skewness of quads given as (n, 4, 3) corner points (in order)."""
    angles = []
    for k in range(4):
        a = quads[:, k - 1] - quads[:, k]
        b = quads[:, (k + 1) % 4] - quads[:, k]
        cos = np.einsum("ij,ij->i", a, b) / (np.linalg.norm(a, axis=1) * np.linalg.norm(b, axis=1))
        angles.append(np.degrees(np.arccos(np.clip(cos, -1, 1))))
    angles = np.stack(angles)
    return np.maximum((angles.max(axis=0) - 90) / 90, (90 - angles.min(axis=0)) / 90)


def block_skewness(grids) -> tuple[float, float]:
    """Largest and mean skewness over every cell of the blocks."""
    cells = []
    for g in grids:
        p = g.points
        quads = np.stack([p[:-1, :-1], p[1:, :-1], p[1:, 1:], p[:-1, 1:]], axis=2).reshape(-1, 4, 3)
        ok = np.all(np.linalg.norm(quads - np.roll(quads, 1, axis=1), axis=2) > 0, axis=1)
        cells.append(quad_skewness(quads[ok]))
    s = np.concatenate(cells)
    return float(s.max()), float(s.mean())


def gmsh_runs(path: Path, spacing: float) -> tuple[str, str]:
    """(transfinite outcome, quad mesher outcome) for the file's face."""
    import gmsh

    out = []
    for transfinite in (True, False):
        gmsh.initialize()
        try:
            gmsh.option.setNumber("General.Terminal", 0)
            gmsh.logger.start()
            gmsh.model.occ.importShapes(str(path))
            gmsh.model.occ.synchronize()
            gmsh.option.setNumber("Mesh.MeshSizeMin", spacing)
            gmsh.option.setNumber("Mesh.MeshSizeMax", spacing)
            if transfinite:
                for _, c in gmsh.model.getEntities(1):
                    lo, hi = gmsh.model.getParametrizationBounds(1, c)
                    n = max(2, int(round(_curve_length(gmsh, c) / spacing)) + 1)
                    gmsh.model.mesh.setTransfiniteCurve(c, n)
                for _, s in gmsh.model.getEntities(2):
                    gmsh.model.mesh.setTransfiniteSurface(s)
                    gmsh.model.mesh.setRecombine(2, s)
            else:
                gmsh.option.setNumber("Mesh.RecombineAll", 1)
                gmsh.option.setNumber("Mesh.Algorithm", 8)
            try:
                gmsh.model.mesh.generate(2)
                failed = None
            except Exception as exc:  # gmsh raises on errors it logged
                failed = str(exc)
            log = [m for m in gmsh.logger.get() if m.startswith(("Error", "Warning"))]
            gmsh.logger.stop()
            if transfinite:
                msgs = [m for m in log if "ransfinite" in m] or log
                out.append(("refused: " + msgs[0][:90]) if msgs else ("meshed" if failed is None else f"failed: {failed}"))
                continue
            quads, tris = _elements(gmsh)
            if len(quads) == 0:
                out.append(f"no quads ({len(tris)} triangles)")
                continue
            s = quad_skewness(quads)
            out.append(f"{len(quads)} quads, {len(tris)} triangles, skewness max {s.max():.3f} mean {s.mean():.3f}")
        finally:
            gmsh.finalize()
    return out[0], out[1]


def _curve_length(gmsh, c: int) -> float:
    lo, hi = gmsh.model.getParametrizationBounds(1, c)
    t = np.linspace(lo[0], hi[0], 201)
    p = np.array(gmsh.model.getValue(1, c, t)).reshape(-1, 3)
    return float(np.linalg.norm(np.diff(p, axis=0), axis=1).sum())


def _elements(gmsh) -> tuple[np.ndarray, np.ndarray]:
    tags, coords, _ = gmsh.model.mesh.getNodes()
    xyz = np.asarray(coords).reshape(-1, 3)
    index = {int(t): k for k, t in enumerate(tags)}
    quads, tris = [], []
    types, _, nodes = gmsh.model.mesh.getElements(2)
    for kind, conn in zip(types, nodes):
        name, *_ = gmsh.model.mesh.getElementProperties(kind)
        k = 4 if "Quadrilateral" in name else 3
        ids = np.array([index[int(n)] for n in conn]).reshape(-1, k)
        (quads if k == 4 else tris).append(xyz[ids])
    q = np.concatenate(quads) if quads else np.empty((0, 4, 3))
    t = np.concatenate(tris) if tris else np.empty((0, 3, 3))
    return q, t


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--models", type=Path, default=MODELS)
    args = parser.parse_args(argv)
    from nurbsgrid.occ.loops import face_records, spacing_for_shape
    from nurbsgrid.occ.read import read_cad

    for name in NAMES:
        path = args.models / f"{name}.step"
        if not path.is_file():
            print(f"{path}: missing (run examples/make_decomposition_models.py)")
            continue
        t = time.perf_counter()
        result = mesh_cad(path, (21, 21), exact=True)
        elapsed = time.perf_counter() - t
        blocks = result.blocks_of(0)
        smax, smean = block_skewness(blocks)
        folded = sum(quality(g.points).folded for g in blocks)
        spacing = spacing_for_shape(face_records(read_cad(path)[0]), (21, 21))
        transfinite, quads = gmsh_runs(path, spacing)
        print(f"{name}:")
        print(f"  nurbsgrid: {len(blocks)} blocks, {sum((g.shape[0] - 1) * (g.shape[1] - 1) for g in blocks)} cells, "
              f"skewness max {smax:.3f} mean {smean:.3f}, {folded} folded, {elapsed:.2f} s")
        print(f"  gmsh transfinite: {transfinite}")
        print(f"  gmsh quads (RecombineAll): {quads}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
