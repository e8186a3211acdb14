"""Write the CAD models of faces that one 4-sided block cannot grid well (``models/``).

Each file holds one face (millimetres), decomposed into 4-sided blocks by
``nurbsgrid.mesh_cad`` in shape mode:

- ``plate_1_hole.step``, ``plate_2_holes.step``, ``plate_5_holes.step``: a flat
  60 x 40 plate with bolt holes;
- ``fuselage_wing_root.step``: a 120-degree panel of a fuselage-like cylinder
  (radius 50) trimmed by a wing-root hole (an elliptic cylinder through it);
- ``l_outline.step``, ``t_outline.step``, ``u_outline.step``: flat L-, T- and
  U-shaped flanges;
- ``fillet_pentagon.step``: a curved 5-sided patch (OpenCASCADE's N-sided filling
  surface through five boundary curves), as a fillet ends in at a corner;
- ``disc_cap.step``: a flat disc bounded by one closed edge (a cylinder's end cap);
- ``half_disc.step``: a flat half disc (an arc on its diameter: a cap of two corners);
- ``tube_seam_slot.step``: the side of a tube with a slot across its seam (its outer
  loop holds the seam twice, the slot's halves at both ends of its (u, v) rectangle);
- ``spike_plate.step``: a flat 60 x 20 plate whose edge a sliver notch cuts at a
  shallow angle, as a fuselage's intersection cuts a wing root: a tip of 26.6 degrees
  beside a vertex of 338;
- ``slot_plate.step``: a flat 60 x 20 plate with a slot 6 wide up from its edge, its
  end a half circle whose ends are smooth (the loop turns there along one edge, not
  at a vertex: a wing root's rounded notch in a fuselage panel);
- ``notch_step_plate.step``: a flat 90 x 40 plate with a step in its bottom edge right
  below the reflex corner of a notch in its top (a thread's run-out on a cone, face 3
  of build123d's M6 screw, unrolled): one cut joins the two.

Deterministic: the same bytes on every run.

    python examples/make_decomposition_models.py [-o models/]
"""

from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path

import cadquery as cq

sys.path.insert(0, str(Path(__file__).resolve().parent))
from make_models import MODELS, write_step  # noqa: E402

__all__ = ["MODELS", "NOTCH_STEP_PLATE", "SPIKE_PLATE", "models", "main"]


# the notch rises from (30, 0) to (42, 1) and falls back to the edge at (40, 0)
SPIKE_PLATE = [(0, 0), (30, 0), (42, 1), (40, 0), (60, 0), (60, 20), (0, 20)]
# the step at x = 64 below the notch's reflex corner (64, 20), whose other side slants
NOTCH_STEP_PLATE = [(0, 0), (64, 0), (64, -10), (90, -10), (90, 40), (62, 40), (64, 20), (30, 20), (30, 40),
                    (0, 40)]


def _plane_face(outline: list[tuple[float, float]], holes=()) -> cq.Face:
    outer = cq.Wire.makePolygon([cq.Vector(x, y, 0) for x, y in outline], close=True)
    inner = [cq.Wire.makeCircle(r, cq.Vector(x, y, 0), cq.Vector(0, 0, 1)) for x, y, r in holes]
    return cq.Face.makeFromWires(outer, inner)


def _slot_plate() -> cq.Face:
    wire = (cq.Workplane().moveTo(0, 0).lineTo(27, 0).lineTo(27, 10).threePointArc((30, 13), (33, 10))
            .lineTo(33, 0).lineTo(60, 0).lineTo(60, 20).lineTo(0, 20).close().wire().val())
    return cq.Face.makeFromWires(wire)


def _plate(holes) -> cq.Face:
    return _plane_face([(0, 0), (60, 0), (60, 40), (0, 40)], holes)


def _fuselage() -> cq.Face:
    # a 120-degree panel of a cylinder along z (radius 50, length 120), cut by an
    # elliptic wing-root cylinder along x (through the panel at its middle)
    solid = cq.Solid.makeCylinder(50.0, 120.0, cq.Vector(0, 0, 0), cq.Vector(0, 0, 1), 120.0)
    panel = [f for f in solid.Faces() if f.geomType() == "CYLINDER"][0]
    panel = panel.rotate(cq.Vector(0, 0, 0), cq.Vector(0, 0, 1), -60.0)
    root = cq.Workplane("YZ").center(0.0, 60.0).ellipse(9.0, 28.0).extrude(80.0).val()
    cut = panel.cut(root)
    faces = cut.Faces()
    return max(faces, key=lambda f: f.Area())


def _tube_seam_slot() -> cq.Face:
    # the side of a tube (radius 10, length 24) with a slot through it across its seam
    # (OpenCASCADE's cylinders have their seam at +x): the slot's two halves lie at both
    # ends of the face's (u, v) rectangle
    solid = cq.Solid.makeCylinder(10.0, 24.0, cq.Vector(0, 0, 0), cq.Vector(0, 0, 1))
    side = [f for f in solid.Faces() if f.geomType() == "CYLINDER"][0]
    slot = cq.Workplane("YZ").center(0.0, 12.0).slot2D(12.0, 5.0, angle=90).extrude(20.0).val()
    return max(side.cut(slot).Faces(), key=lambda f: f.Area())


def _half_disc() -> cq.Face:
    # a half disc of radius 20: an arc on its diameter (two edges, two corners of 90 degrees)
    arc = cq.Edge.makeThreePointArc(cq.Vector(20, 0, 0), cq.Vector(0, 20, 0), cq.Vector(-20, 0, 0))
    diameter = cq.Edge.makeLine(cq.Vector(-20, 0, 0), cq.Vector(20, 0, 0))
    return cq.Face.makeFromWires(cq.Wire.assembleEdges([arc, diameter]))


def _fillet_pentagon() -> cq.Face:
    # five boundary curves of a gently domed pentagon
    import math

    pts = [cq.Vector(30 * math.cos(a), 30 * math.sin(a), 0) for a in [math.pi / 2 + 2 * math.pi * k / 5 for k in range(5)]]
    edges = []
    for k in range(5):
        a, b = pts[k], pts[(k + 1) % 5]
        mid = (a + b) * 0.5
        mid = cq.Vector(mid.x * 1.08, mid.y * 1.08, 6.0)
        edges.append(cq.Edge.makeSpline([a, mid, b]))
    return cq.Face.makeNSidedSurface(edges, [cq.Vector(0, 0, 9.0)])


def models() -> dict[str, cq.Face]:
    """The models by file name."""
    return {
        "plate_1_hole.step": _plate([(30, 20, 7)]),
        "plate_2_holes.step": _plate([(18, 20, 7), (42, 20, 7)]),
        "plate_5_holes.step": _plate([(12, 10, 4), (12, 30, 4), (30, 20, 4), (48, 10, 4), (48, 30, 4)]),
        "fuselage_wing_root.step": _fuselage(),
        "l_outline.step": _plane_face([(0, 0), (40, 0), (40, 20), (20, 20), (20, 40), (0, 40)]),
        "t_outline.step": _plane_face([(0, 0), (20, 0), (20, 20), (40, 20), (40, 40), (-20, 40), (-20, 20), (0, 20)]),
        "u_outline.step": _plane_face([(0, 0), (60, 0), (60, 40), (40, 40), (40, 20), (20, 20), (20, 40), (0, 40)]),
        "fillet_pentagon.step": _fillet_pentagon(),
        "disc_cap.step": cq.Face.makeFromWires(cq.Wire.makeCircle(20.0, cq.Vector(0, 0, 0), cq.Vector(0, 0, 1))),
        "tube_seam_slot.step": _tube_seam_slot(),
        "half_disc.step": _half_disc(),
        "spike_plate.step": _plane_face(SPIKE_PLATE),
        "slot_plate.step": _slot_plate(),
        "notch_step_plate.step": _plane_face(NOTCH_STEP_PLATE),
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("-o", "--out", type=Path, default=MODELS, help="folder to write (default: models/)")
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    for name, face in models().items():
        path = args.out / name
        write_step(face, path)
        # OpenCASCADE numbers the products it writes in a process: name it instead
        text = re.sub(r"'Open CASCADE STEP translator ([\d.]+) \d+'", rf"'Open CASCADE STEP translator \1 {path.stem}'",
                      path.read_text())
        path.write_text(text)
        print(f"{path}: {path.stat().st_size} bytes")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
