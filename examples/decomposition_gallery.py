"""Block decompositions of plane faces: L, T, U outlines, n-sided faces, caps, plates with holes.

Pure (no CAD): each face is given as loops in the plane, cut into 4-sided blocks by
``nurbsgrid.decompose``, and each block filled by a linear Coons patch of its four
sides. Prints, per model, the method, the block count and the equiangle skewness of
the patches (max / mean), and draws each model's blocks in different colours.

    python examples/decomposition_gallery.py --out /tmp/gallery [--spacing 0.05]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from nurbsgrid.decompose import FaceLoops, Loop, LoopEdge, coons, decompose
from nurbsgrid.metrics import quality


def polygon_loop(verts, prefix: str) -> Loop:
    """Straight edges through ``verts``; interior angles on the left of the loop."""
    v = np.asarray(verts, dtype=float)
    m = len(v)
    edges, angles = [], []
    for k in range(m):
        a, b = v[k], v[(k + 1) % m]
        edges.append(LoopEdge(f"{prefix}{k}", float(np.linalg.norm(b - a)), np.array([a, b])))
        d1, d2 = v[k - 1] - a, b - a
        angles.append((np.arctan2(d1[1], d1[0]) - np.arctan2(d2[1], d2[0])) % (2 * np.pi))
    return Loop(tuple(edges), np.array(angles))


def circle_loop(c, r, prefix: str, *, hole: bool = False, pieces: int = 1, n: int = 96) -> Loop:
    edges = []
    for k in range(pieces):
        th = np.linspace(2 * np.pi * k / pieces, 2 * np.pi * (k + 1) / pieces, n // pieces + 1)
        th = -th if hole else th
        edges.append(LoopEdge(f"{prefix}{k}", 2 * np.pi * r / pieces,
                              np.column_stack([c[0] + r * np.cos(th), c[1] + r * np.sin(th)])))
    return Loop(tuple(edges), np.full(pieces, np.pi))


def models() -> dict[str, FaceLoops]:
    plate = [(0, 0), (3, 0), (3, 2), (0, 2)]
    five = [(0.6, 0.5), (0.6, 1.5), (1.5, 1.0), (2.4, 0.5), (2.4, 1.5)]
    out = {
        "L": [(0, 0), (2, 0), (2, 1), (1, 1), (1, 2), (0, 2)],
        "T": [(0, 0), (1, 0), (1, 1), (2, 1), (2, 2), (-1, 2), (-1, 1), (0, 1)],
        "U": [(0, 0), (3, 0), (3, 2), (2, 2), (2, 1), (1, 1), (1, 2), (0, 2)],
        "pentagon": [(np.cos(a), np.sin(a)) for a in np.linspace(0, 2 * np.pi, 6)[:-1] + np.pi / 2],
        "fillet pentagon": [(0, 0), (2, 0), (2, 1), (1.5, 1.6), (0, 2)],
        "triangle": [(0, 0), (1, 0), (0.5, 0.9)],
    }
    faces = {k: FaceLoops((polygon_loop(v, "e"),), k) for k, v in out.items()}
    faces["disc cap"] = FaceLoops((circle_loop((0, 0), 1.0, "c"),), "disc cap")
    holes = {
        "plate, 1 hole": [circle_loop((1.5, 1.0), 0.35, "h", hole=True)],
        "plate, 2 holes": [circle_loop((0.8, 1.0), 0.35, "h", hole=True), circle_loop((2.2, 1.0), 0.35, "g", hole=True)],
        "plate, 5 holes": [circle_loop(c, 0.2, f"h{i}_", hole=True) for i, c in enumerate(five)],
        "plate, hole near the edge": [circle_loop((1.5, 0.4), 0.3, "h", hole=True)],
        "plate, square hole": [polygon_loop([(1, 0.6), (1, 1.4), (2, 1.4), (2, 0.6)], "h")],
    }
    for k, hs in holes.items():
        faces[k] = FaceLoops((polygon_loop(plate, "e"), *hs), k)
    faces["L, 1 hole"] = FaceLoops((polygon_loop([(0, 0), (3, 0), (3, 1), (1, 1), (1, 3), (0, 3)], "e"),
                                    circle_loop((2.0, 0.5), 0.25, "h", hole=True)), "L, 1 hole")
    return faces


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=Path("decomposition_gallery"))
    ap.add_argument("--spacing", type=float, default=0.05)
    args = ap.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    print(f"{'model':<28}{'method':<16}{'blocks':>7}{'skew max':>10}{'skew mean':>10}{'min area':>12}")
    for name, face in models().items():
        dec = decompose(face, spacing=args.spacing)
        grids = [coons(*dec.block_sides(k)) for k in range(len(dec.blocks))]
        qs = [quality(np.concatenate([G, np.zeros(G.shape[:2] + (1,))], axis=2)) for G in grids]
        cells = np.array([G.shape[0] * G.shape[1] for G in grids], float)
        area = min(float(_areas(G).min()) for G in grids)
        mean = float(np.average([q.skewness_mean for q in qs], weights=cells))
        print(f"{name:<28}{dec.method:<16}{len(dec.blocks):>7}{max(q.skewness_max for q in qs):>10.3f}"
              f"{mean:>10.3f}{area:>12.2e}")
        fig, ax = plt.subplots(figsize=(6, 6))
        for k, G in enumerate(grids):
            colour = plt.cm.tab20(k % 20)
            ax.plot(G[..., 0], G[..., 1], color=colour, lw=0.4)
            ax.plot(G[..., 0].T, G[..., 1].T, color=colour, lw=0.4)
        ax.set_aspect("equal")
        ax.set_title(f"{name}: {len(dec.blocks)} blocks ({dec.method})")
        fig.savefig(args.out / (name.replace(" ", "_").replace(",", "") + ".png"), dpi=90)
        plt.close(fig)
    return 0


def _areas(G: np.ndarray) -> np.ndarray:
    a, b = G[1:, 1:] - G[:-1, :-1], G[:-1, 1:] - G[1:, :-1]
    return 0.5 * (a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0])


if __name__ == "__main__":
    raise SystemExit(main())
