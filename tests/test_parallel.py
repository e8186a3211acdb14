"""Faces and files spread over worker processes or a Dask cluster give the serial result, bitwise."""

from __future__ import annotations

from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import cadquery as cq
import numpy as np
import pytest

import nurbsgrid as ng
from nurbsgrid.conformal import edge_mismatch
from occ_helpers import REPO, corpus_file

HSCT = REPO / "models" / "hsct_wing_body.step"


def assert_same(a: ng.MeshResult, b: ng.MeshResult) -> None:
    assert a.indices == b.indices and a.skipped == b.skipped and a.unit == b.unit and a.notes == b.notes
    for x, y in zip(a.grids, b.grids, strict=True):
        assert x.name == y.name and x.stats == y.stats and x.off_surface == y.off_surface
        for field in ("points", "uv", "native_uv"):
            assert np.array_equal(getattr(x, field), getattr(y, field)), (x.name, field)


@pytest.fixture(scope="module")
def wing_with_skips():
    """A corpus file with faces that grid and faces skipped (zero area, poles)."""
    return corpus_file("afem/simple_wing.stp")


def test_two_worker_processes_give_the_serial_result_and_the_same_skips(wing_with_skips):
    serial = ng.mesh_cad(wing_with_skips, (21, 21), exact=True)
    assert serial.skipped and serial.grids
    parallel = ng.mesh_cad(wing_with_skips, (21, 21), exact=True, jobs=2)
    assert_same(serial, parallel)
    # grids made in a worker still know their exact surface
    g = parallel.grids[0]
    assert np.allclose(g.surface.evaluate(g.native_uv), g.points, rtol=0, atol=1e-12)


def test_an_executor_of_the_callers_own_gives_the_serial_result(tmp_path):
    progress = []
    serial = ng.mesh_cad(HSCT, (17, 13))
    with ProcessPoolExecutor(2) as pool:
        parallel = ng.mesh_cad(HSCT, (17, 13), executor=pool, progress=lambda d, t: progress.append((d, t)))
    assert_same(serial, parallel)
    assert progress[-1] == (len(serial.grids) + len(serial.skipped),) * 2
    assert [d for d, _ in progress] == sorted(d for d, _ in progress)


def test_grids_off_their_surface_say_so_in_workers_as_in_serial():
    # coarse backgrounds: blocks lie off their faces; the check runs where they are made
    serial = ng.mesh_cad(HSCT, (17, 13), background=(11, 11))
    assert any(g.off_surface for g in serial.grids) and serial.notes
    assert_same(serial, ng.mesh_cad(HSCT, (17, 13), background=(11, 11), jobs=2))


def test_a_conformal_shell_is_made_edges_first_then_blocks_in_parallel():
    solid = cq.Workplane().box(2.0, 1.0, 0.5).edges().fillet(0.1).val()
    serial = ng.grid_shell(solid, spacing=0.1)
    with ProcessPoolExecutor(2) as pool:
        parallel = ng.grid_shell(solid, spacing=0.1, executor=pool)  # faces travel as BRep
    assert serial.indices == parallel.indices and len(serial.grids) == 26
    for x, y in zip(serial.grids, parallel.grids, strict=True):
        assert np.array_equal(x.points, y.points) and np.array_equal(x.uv, y.uv)
    for x, y in zip(serial.edge_points, parallel.edge_points, strict=True):
        assert np.array_equal(x, y)
    assert edge_mismatch(parallel) == 0.0


def test_mesh_cad_spacing_with_jobs_is_the_serial_shell():
    wing = REPO / "models" / "closed_wing.step"
    serial = ng.mesh_cad(wing, spacing=0.1)
    parallel = ng.mesh_cad(wing, spacing=0.1, jobs=2)
    assert_same(serial, parallel)


def test_mesh_many_is_mesh_cad_file_by_file(wing_with_skips):
    files = [HSCT, wing_with_skips, REPO / "models" / "wing.step"]
    calls = []
    many = ng.mesh_many(files, (11, 9), jobs=2, progress=lambda d, t: calls.append((d, t)))
    assert len(many) == 3
    for path, result in zip(files, many):
        assert_same(ng.mesh_cad(path, (11, 9)), result)
    total = sum(len(r.grids) + len(r.skipped) for r in many)
    assert calls[-1] == (total, total)


def test_a_job_reads_each_file_once_and_a_changed_file_again(tmp_path, monkeypatch):
    # more files than the old cache of eight held: each was read twice, once to count
    # its faces and again by its task, as the cache went round
    from nurbsgrid.occ import read

    files = []
    for k in range(10):
        files.append(tmp_path / f"wing{k}.step")
        files[-1].write_bytes((REPO / "models" / "wing.step").read_bytes())
    reads = []
    real = read.read_cad

    def counted(path, **kw):
        reads.append(Path(path).name)
        return real(path, **kw)

    monkeypatch.setattr(read, "read_cad", counted)
    first = ng.mesh_many(files, (9, 7))
    assert sorted(reads) == sorted(f.name for f in files)
    reads.clear()
    again = ng.mesh_many(files, (9, 7))
    assert reads == []
    for a, b in zip(first, again, strict=True):
        assert_same(a, b)
    text = files[3].read_text()
    files[3].write_text(text.replace("wing", "Wing", 1) if "wing" in text else text + "\n")
    ng.mesh_many(files, (9, 7))
    assert reads == ["wing3.step"]


def test_bad_parallel_arguments_are_refused():
    with pytest.raises(ng.InputError, match="jobs must be a whole number"):
        ng.mesh_cad(HSCT, (11, 9), jobs=0)
    with pytest.raises(ng.InputError, match="executor must be a concurrent.futures.Executor"):
        ng.mesh_cad(HSCT, (11, 9), executor="processes")


@pytest.mark.slow
def test_a_dask_local_cluster_gives_the_serial_result(wing_with_skips):
    distributed = pytest.importorskip("distributed")
    serial = ng.mesh_cad(wing_with_skips, (21, 21))
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:  # fmt: skip
        with distributed.Client(cluster) as client:
            parallel = ng.mesh_cad(wing_with_skips, (21, 21), executor=client.get_executor())
    assert_same(serial, parallel)


def test_a_face_error_keeps_its_face_name_and_fold_across_processes():
    import pickle

    from nurbsgrid.errors import FaceError

    error = pickle.loads(pickle.dumps(FaceError("f3: its 3x5 grid folds", face=3, name="f3", folded=True)))
    assert (str(error), error.face, error.name, error.reason, error.folded) == (
        "f3: its 3x5 grid folds", 3, "f3", "its 3x5 grid folds", True)
    assert pickle.loads(pickle.dumps(FaceError("f", face=0, name="g"))).folded is False
    # whether a milder parameter space may help: a fold says so, and so may others
    assert error.in_space is True
    spaced = pickle.loads(pickle.dumps(FaceError("f: the parameter space folds", face=0, name="f", in_space=True)))
    assert (spaced.folded, spaced.in_space) == (False, True)
    assert pickle.loads(pickle.dumps(FaceError("f", face=0, name="g"))).in_space is False
