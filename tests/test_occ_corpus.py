"""Every face of every corpus file becomes a background grid or a specific reason why not."""

from __future__ import annotations

import re
import time
from collections import Counter

import numpy as np
import pytest
from OCP.BRep import BRep_Tool

from nurbsgrid.errors import FaceError
from nurbsgrid.occ.sample import sample_face
from nurbsgrid.occ.topology import face_loop
from occ_helpers import corpus_file, corpus_files
from sample_helpers import corpus_faces, edge_distance, interior_inside, max_edge_tolerance, outward_fraction

pytestmark = pytest.mark.corpus

SHAPE = (21, 21)

# Every reason sample_face gives, each naming what is wrong with the face.
REASONS = {
    "holes": r"has \d+ holes? \(\d+ wires\); a structured grid needs one outer boundary",
    "point": r"its surface collapses to a point \(size .*, within its tolerance .*\)",
    "zero area": r"has zero area \(its surface collapses to a curve\)",
    "one edge": r"its boundary has a single edge \(1 usable side\)",
    "no edges": r"its boundary has no edges that are not collapsed",
    "folds": r"the background folds in \(u, v\) \(\d+ of \d+ cells, first at i=\d+, j=\d+\)",
    "outside": r"\d+ of \d+ interior background samples fall outside the face",
    "seam crossings": r"its boundary crosses the seam \d+ times",
    "seam split": r"its seam edge does not split the boundary into two sides",
    "poles": r"has \d+ collapsed \(degenerate\) edges that cannot all be sides",
    "not closed": r"its boundary does not close in \(u, v\)",
    "unbounded": r"the face's \(u, v\) bounds are unbounded",
    "gap": r"its outer wire is not connected in \(u, v\)",
    "pcurve": r"edge \d+ of its wire has no usable pcurve",
}

# Faces sampled per file when this test was written: fewer is a regression.
SAMPLED = {
    "afem/777-200LR.stp": 67,
    "afem/777-200LR_Onshape.step": 51,
    "afem/777-200LR_nosplit.stp": 12,
    "afem/simple_wing.stp": 7,
    "afem/supersonic.stp": 234,
    "afem/uniform_wing.stp": 7,
    "build123d/M6-1x12-countersunk-screw.step": 25,
    "occt/linkrods.step": 31,
    "tmr/ucrm_final_surface.igs": 11,
}

FILES = corpus_files()


def reason_of(message: str, name: str) -> str:
    """The kind of a FaceError message (a key of REASONS); fails on any other message."""
    assert message.startswith(f"{name}: "), f"the message does not name the face: {message!r}"
    body = message[len(name) + 2 :]
    for kind, pattern in REASONS.items():
        if re.match(pattern, body):
            return kind
    raise AssertionError(f"{name}: not a known specific reason: {body!r}")


def check_background(face, bg, name: str, boundary_check: bool) -> None:
    size = bg.surface.size
    assert bg.points.shape == SHAPE + (3,) and bg.uv.shape == SHAPE + (2,), name
    assert np.isfinite(bg.points).all() and np.isfinite(bg.uv).all(), name
    # The samples are the exact surface at the recorded (u, v).
    assert np.abs(bg.surface.evaluate(bg.uv) - bg.points).max() <= 1e-12 * size, name
    assert outward_fraction(bg) == 1.0, f"{name}: grid normal against the face normal"
    if bg.periodic:
        np.testing.assert_array_equal(bg.points[-1], bg.points[0], err_msg=name)
    assert interior_inside(face, bg), f"{name}: interior samples outside the trim"
    # Some files flag an edge degenerate where the surface is a line: that side of the
    # background follows the surface, and has no 3-D edge to be on.
    line_edges = any(
        e.edge is not None and BRep_Tool.Degenerated_s(e.edge) and not e.degenerate
        for e in face_loop(face).edges
    )
    if boundary_check and not line_edges:
        ring = np.concatenate([bg.points[::4, 0], bg.points[-1, ::4], bg.points[::4, -1], bg.points[0, ::4]])
        tol = max_edge_tolerance(face) + 1e-9 * size
        assert edge_distance(ring, face).max() <= tol, f"{name}: boundary off the edges"


@pytest.mark.parametrize("file", FILES or [None])
def test_every_corpus_face_is_sampled_or_skipped_with_a_specific_reason(file, capsys):
    if file is None:
        pytest.skip("no CAD corpus: set NURBSGRID_CORPUS or put it at ../shared/corpus")
    faces = corpus_faces(file)
    start = time.perf_counter()
    sampled, reasons = 0, Counter()
    for k, face in enumerate(faces):
        name = f"face {k}"
        try:
            bg = sample_face(face, SHAPE, name=name)
        except FaceError as exc:
            reasons[reason_of(str(exc), name)] += 1
            continue
        check_background(face, bg, name, boundary_check=k % 3 == 0)
        sampled += 1
    elapsed = time.perf_counter() - start
    skipped = ", ".join(f"{n} {kind}" for kind, n in reasons.most_common()) or "none"
    with capsys.disabled():
        print(
            f"\n{file}: {len(faces)} faces, {sampled} sampled, {sum(reasons.values())} skipped "
            f"({skipped}) in {elapsed:.1f} s"
        )
    assert sampled + sum(reasons.values()) == len(faces)
    assert sampled >= SAMPLED.get(file, 0), f"{file}: {sampled} sampled, {SAMPLED[file]} before"


# Faces gridded per file (41 x 41 background, 21 x 21 grid, exact surface), as one
# block or decomposed into several, when this test was written: fewer is a regression.
# (Decomposition raised supersonic from 210, the screw from 23 and linkrods from 31; one
# block of square cells for slender faces the screw to 26, supersonic to 234 and
# nosplit to 8; the milder parameter spaces nosplit to 10.)
GRIDDED = {
    "afem/777-200LR.stp": 67,
    "afem/777-200LR_Onshape.step": 51,
    "afem/777-200LR_nosplit.stp": 10,
    "afem/simple_wing.stp": 7,
    "afem/supersonic.stp": 234,
    "afem/uniform_wing.stp": 7,
    "build123d/M6-1x12-countersunk-screw.step": 27,  # its flank 12 with a spike: a pole block and two more
    "occt/linkrods.step": 37,
    "tmr/ucrm_final_surface.igs": 11,
}
GRID_REASONS = dict(REASONS, grid_folds=r"its \d+x\d+ grid folds: \d+ of \d+ cells turn over, the first at \(l, m\) = \(\d+, \d+\)(; |$)")
# conformal mode: a face cut into blocks with the counts its neighbours give its edges
SHELL_REASONS = dict(
    GRID_REASONS,
    decomposition=r"cannot be decomposed: ",
    blocks=r"the counts the faces around it force on its edges cannot be met by the blocks of its decomposition",
    # its one block's counts conflict with its neighbours' (then its blocks failed too)
    conflict=r"its opposite sides cannot get equal point counts with the faces around it: .*; as blocks: ",
    duplicate=r"the same surface as \S+ \(face \d+\), on the same vertices: the file holds it twice",
    # a face whose grid folded with its edges' counts doubled too (the try its reason
    # names first, then the others)
    finer=r"with (twice|\d+ times) its edges' counts: its \d+x\d+ grid folds: ",
)


@pytest.mark.parametrize("key", FILES or [None])
def test_every_corpus_face_is_gridded_without_folds_on_its_true_surface_or_skipped_with_a_reason(key):
    from nurbsgrid.metrics import quality
    from nurbsgrid.mesh import mesh_cad
    from nurbsgrid.occ.read import read_cad

    if key is None:
        pytest.skip("no CAD corpus: set NURBSGRID_CORPUS or put it at ../shared/corpus")
    path = corpus_file(key)
    t = time.perf_counter()
    model = read_cad(path)
    result = mesh_cad(path, (21, 21), background=(41, 41), exact=True)
    gridded = sorted(set(result.indices))
    assert len(gridded) + len(result.skipped) == len(model)
    for k in gridded:
        blocks = result.blocks_of(k)
        names = [model.names[k]] if len(blocks) == 1 else [f"{model.names[k]}.{b}" for b in range(len(blocks))]
        assert [g.name for g in blocks] == names
    for grid, k in zip(result.grids, result.indices):
        assert grid.folded is None and quality(grid.points).folded == 0, grid.name
        assert np.isfinite(grid.points).all()
    notes = dict(result.notes)
    for k, note in result.notes:  # gridded in a milder space than asked: said
        name = re.escape(model.names[k])
        assert k in gridded and re.match(rf"{name}: made in the (centripetal|uniform) parameter space; in the "
                                         r"arclength space: ", note), note
    for grid, k in zip(result.grids, result.indices):
        assert grid.off_surface is None  # exact grids: on the surface, not checked
        assert f"{grid.name}: lies up to " not in notes.get(k, "")
    kinds = Counter()
    for k, reason in result.skipped:
        name = model.names[k]
        assert reason.startswith(f"{name}: "), reason
        body = reason[len(name) + 2 :]
        kind = [key_ for key_, pattern in GRID_REASONS.items() if re.match(pattern, body)]
        assert kind, f"face {k}: unexpected reason {reason!r}"
        kinds[kind[0]] += 1
        # tried again in a milder space only where the space may have been the cause:
        # never a surface that collapses
        if kind[0] in ("point", "zero area", "one edge", "no edges"):
            assert "space: " not in body, reason
    assert len(gridded) >= GRIDDED.get(key, 0), (key, len(gridded))
    print(
        f"\n{key}: {len(model)} faces, {len(gridded)} gridded ({len(result.grids)} blocks), {len(result.skipped)} skipped "
        f"({', '.join(f'{n} {k}' for k, n in kinds.most_common()) or 'none'}) in {time.perf_counter() - t:.1f} s"
    )


def _kind(body: str) -> str:
    """The kind of a skip reason (its patterns above, numbers aside)."""
    kinds = [k for k, pattern in SHELL_REASONS.items() if re.match(pattern, body)]
    assert kinds, f"unexpected reason {body!r}"
    return kinds[0]


@pytest.mark.slow
@pytest.mark.parametrize("key", FILES or [None])
def test_both_modes_return_no_folded_block_and_skip_a_face_for_its_own_reason_in_both(key):
    """Shape mode and conformal mode (spacing 1/40 of the model's diagonal) on one file:
    no returned block folds; every skip names the face and a known reason; a face
    skipped for a reason of its own (holes, zero area, a point, a seam, a background
    folding in (u, v)) in shape mode is skipped for that reason in conformal mode too.
    Only folds of the grid depend on its resolution, and so may differ between the
    modes; and both modes decompose faces into blocks (holes, caps, many corners,
    backgrounds that fold), conformal mode with the counts the neighbours give the
    face's edges, which may leave no decomposition where shape mode, free to choose
    its counts, finds one: those it skips for their own reason, and shape mode grids
    them."""
    from nurbsgrid.mesh import mesh_cad
    from nurbsgrid.metrics import quality
    from nurbsgrid.occ.read import read_cad

    if key is None:
        pytest.skip("no CAD corpus: set NURBSGRID_CORPUS or put it at ../shared/corpus")
    path = corpus_file(key)
    model = read_cad(path)
    spacing = model.shape.BoundingBox().DiagonalLength / 40
    shape = mesh_cad(path, (21, 21), background=(41, 41))
    shell = mesh_cad(path, spacing=spacing)
    kinds = []
    for result in (shape, shell):
        assert len(set(result.indices)) + len(result.skipped) == len(model)
        assert sorted(set(result.indices) | {k for k, _ in result.skipped}) == list(range(len(model)))
        for grid in result.grids:
            assert grid.folded is None and quality(grid.points).folded == 0, grid.name
        own = {}
        for k, reason in result.skipped:
            name = model.names[k]
            assert reason.startswith(f"{name}: "), reason
            kind = _kind(reason[len(name) + 2:])
            if kind not in ("grid_folds", "finer"):  # a fold: its grid's own
                own[k] = kind
        kinds.append(own)
    assert all(kinds[1].get(k) == kind for k, kind in kinds[0].items())
    folded = {k for k, reason in shape.skipped if _kind(reason[len(model.names[k]) + 2:]) == "grid_folds"}
    for k in set(kinds[1]) - set(kinds[0]):
        if kinds[1][k] in ("decomposition", "blocks", "conflict"):
            # its blocks depend on the counts its neighbours give its edges; shape
            # mode, choosing them, grids it (its grid may fold at this resolution)
            assert k in shape.indices or k in folded, (k, kinds[1][k])
            continue
        if kinds[1][k] == "duplicate":
            continue  # shape mode grids every face by itself, the repeat too (or says why not)
        assert k in shape.indices, (k, kinds[1][k])  # shape mode grids it, decomposed
        assert len(shape.blocks_of(k)) > 1 or shape.blocks_of(k)[0].shape != (21, 21), k
