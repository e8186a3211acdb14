"""Mesh several CAD files on a Dask cluster: here a LocalCluster of two worker processes.

On a real cluster, connect a ``distributed.Client`` to its scheduler instead
(``Client("tcp://scheduler:8786")``); the workers need nurbsgrid installed and the
files at the same paths (a shared file system), since each worker reads the files it
grids itself.

    python examples/dask_cluster.py models/*.step --shape 41x31 --out grids/

Each file's grid is the same, bitwise, as ``nurbsgrid.mesh_cad`` gives in one process.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import nurbsgrid as ng


def main(argv: list[str] | None = None) -> list[ng.MeshResult]:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("files", nargs="+", type=Path)
    parser.add_argument("--shape", default="41x31")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--out", type=Path, default=None, help="write one PLOT3D file per model here")
    args = parser.parse_args(argv)
    shape = tuple(int(n) for n in args.shape.lower().split("x"))

    from distributed import Client, LocalCluster

    with LocalCluster(n_workers=args.workers, threads_per_worker=1, processes=True,
                      dashboard_address=None) as cluster, Client(cluster) as client:  # fmt: skip
        start = time.perf_counter()
        results = ng.mesh_many(args.files, shape, executor=client.get_executor())
        seconds = time.perf_counter() - start
    faces = sum(len(r.grids) + len(r.skipped) for r in results)
    print(f"{len(args.files)} files, {faces} faces in {seconds:.1f} s on {args.workers} Dask workers")
    for path, result in zip(args.files, results):
        print(f"  {path.name}: {len(result.grids)} blocks, {len(result.skipped)} skipped")
        if args.out is not None:
            args.out.mkdir(parents=True, exist_ok=True)
            ng.write(args.out / f"{path.stem}.x", result.grids)
    return results


if __name__ == "__main__":
    main()
