"""The paper's three test cases (examples/paper_case*.py) run and show its conclusion.

Each script's ``main`` runs into a temporary directory at a small size; the test
checks the pictures it writes and reads the metrics back from the table it prints:
the grid made in the arc-length space (APS) beats the one made in the uniform space
(UPS), and on the planar cases it is the uniform Cartesian grid to rounding.
"""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import numpy as np
import pytest

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
LABELS = ("ups", "aps", "cps", "fps")


@pytest.fixture
def examples(monkeypatch):
    """Import a script of examples/ by file name (with examples/ on sys.path for _cases)."""
    monkeypatch.syspath_prepend(str(EXAMPLES))

    loaded = []

    def load(name: str):
        if name == "_cases":
            return importlib.import_module("_cases")
        key = f"example_{name}"
        spec = importlib.util.spec_from_file_location(key, EXAMPLES / f"{name}.py")
        module = importlib.util.module_from_spec(spec)
        sys.modules[key] = module
        loaded.append(key)
        spec.loader.exec_module(module)
        return module

    yield load
    for key in [*loaded, "_cases"]:
        sys.modules.pop(key, None)


def run(examples, capsys, tmp_path, script, prefix, argv):
    """Run ``script``'s main into tmp_path; return the parsed table."""
    module = examples(script)
    assert module.main(["--out", str(tmp_path), *argv]) == 0
    out = capsys.readouterr().out
    names = [f"{prefix}_background.png", f"{prefix}_all.png"]
    names += [f"{prefix}_{kind}_{label}.png" for kind in ("space", "grid") for label in LABELS]
    for name in names:
        path = tmp_path / name
        assert path.is_file(), f"{name} not written"
        assert path.stat().st_size > 2000, f"{name} is nearly empty"
        assert path.read_bytes()[:8] == PNG_MAGIC, f"{name} is not a PNG"
    from _cases import parse_table

    return parse_table(out), out


def test_case1_curved_nonuniform_aps_beats_ups(examples, capsys, tmp_path):
    rows, out = run(examples, capsys, tmp_path, "paper_case1_hsct", "case1",
                    ["--background", "41x25", "--shape", "21x15"])  # fmt: skip
    ups, aps = rows["UPS"], rows["APS"]
    assert aps["skew max"] < ups["skew max"]
    assert aps["skew mean"] < ups["skew mean"]
    assert aps["area ratio"] < 0.25 * ups["area ratio"]
    assert aps["len ratio i"] < ups["len ratio i"]
    # the paper: about two patches searched per point, two to three Newton iterations
    for row in rows.values():
        assert row["patches/pt"] < 4.0 and row["newton/pt"] <= 4.0


def test_case1_full_size_numbers(examples, capsys, tmp_path):
    """At the script's default size the conclusion holds by a wide margin."""
    module = examples("_cases")
    bg = module.hsct_wing()
    rows = {r.label: r for r in module.run_case(bg, tmp_path, "c1", (41, 31), pictures=False)}
    assert rows["APS"].quality.area_ratio < 0.1 * rows["UPS"].quality.area_ratio
    assert rows["APS"].quality.skewness_max < 0.8 * rows["UPS"].quality.skewness_max
    assert all(r.quality.folded == 0 for r in rows.values())


def test_case2_spacing_jumps_aps_is_uniform_cartesian(examples, capsys, tmp_path):
    rows, _ = run(examples, capsys, tmp_path, "paper_case2_spacing", "case2",
                  ["--background", "25x19", "--shape", "13x11"])  # fmt: skip
    ups, aps, cps, fps = (rows[k] for k in ("UPS", "APS", "CPS", "FPS"))
    assert aps["max dev / size"] < 1e-9
    assert ups["max dev / size"] > 0.1
    assert cps["max dev / size"] > 1e-2
    assert fps["max dev / size"] < 1e-9  # Foley reduces to arc length on orthogonal lines
    assert aps["area ratio"] == pytest.approx(1.0, abs=1e-4)
    assert ups["area ratio"] > 5.0


def test_case3_angle_kinks_aps_is_uniform_cartesian(examples, capsys, tmp_path):
    rows, _ = run(examples, capsys, tmp_path, "paper_case3_angle", "case3",
                  ["--background", "25x19", "--shape", "15x15"])  # fmt: skip
    ups, aps = rows["UPS"], rows["APS"]
    assert aps["max dev / size"] < 1e-9
    assert aps["skew max"] < 1e-6
    assert ups["max dev / size"] > 0.05
    assert ups["skew max"] > 0.3
    for label in ("CPS", "FPS"):
        assert rows[label]["max dev / size"] > 1e-3
        assert rows[label]["skew max"] > aps["skew max"]


def test_table_round_trips_the_rows(examples, tmp_path):
    module = examples("_cases")
    rows = module.run_case(module.chevron(13, 9), tmp_path, "t", (9, 9), planar=True,
                           interpolation="bilinear", pictures=False)  # fmt: skip
    parsed = module.parse_table(module.table(rows, "title"))
    for r in rows:
        assert parsed[r.label]["area ratio"] == pytest.approx(r.quality.area_ratio, rel=1e-3, abs=1e-4)
        assert parsed[r.label]["max dev / size"] == pytest.approx(r.deviation, rel=1e-3, abs=1e-15)


@pytest.mark.parametrize("builder", ["hsct_wing", "spacing_jumps", "chevron"])
def test_case_backgrounds_are_valid_in_every_space(examples, builder):
    import nurbsgrid as ng
    from nurbsgrid.parameter_space import check_unfolded

    module = examples("_cases")
    bg = getattr(module, builder)()
    assert ng.quality(bg.points).folded == 0
    for space in module.SPACES:
        U, V = ng.parameterize(bg.points, space)
        check_unfolded(U, V)
        assert np.all(np.diff(U, axis=0) > 0) and np.all(np.diff(V, axis=1) > 0)


@pytest.mark.slow
def test_the_dask_example_meshes_files_on_a_local_cluster_as_mesh_cad_does(examples, tmp_path, capsys):
    pytest.importorskip("distributed")
    import nurbsgrid as ng

    models = Path(__file__).resolve().parents[1] / "models"
    files = [models / "wing.step", models / "hsct_wing_body.step"]
    results = examples("dask_cluster").main([*map(str, files), "--shape", "11x9", "--out", str(tmp_path)])
    assert "2 files" in capsys.readouterr().out
    for path, result in zip(files, results):
        serial = ng.mesh_cad(path, (11, 9))
        assert result.indices == serial.indices and result.skipped == serial.skipped
        for a, b in zip(result.grids, serial.grids, strict=True):
            assert np.array_equal(a.points, b.points)
        assert len(ng.read_plot3d(tmp_path / f"{path.stem}.x")) == len(serial.grids)
