"""Block decomposition of a face's loops: pure combinatorics and plane geometry.

A face given as loops of edges in a 2-D plane (its native (u, v) or an arc-length
parameter space) is cut into 4-sided blocks whose opposite sides have equal counts
and whose neighbours share their points on every cut:

- outer loops whose vertices close a block lattice by submapping (L, T, U, ...
  outlines, reflex corners): cuts along lattice lines from each reflex vertex;
- n-sided faces (a triangle, a regular pentagon): a centre joined to the middle of
  each side;
- caps: a butterfly (O-H), a central block and four around it; a half disc (two
  corners): a central block on its diameter and three around it;
- sliver spikes (a tip of a few degrees beside a near-reversal, where a boolean's
  intersection meets an edge at a shallow angle): the wedge cut off as a block whose
  side at the tip is collapsed (a pole), the rest submapped;
- run-outs (a strip round a periodic surface whose boundary steps one way across
  it, as a thread's helix does where the thread ends: with its seam's two sides
  equal no lattice closes): the steps cut off from the seam's end as a block whose
  side there is a pole, the rest submapped;
- bends (a slot with a rounded end: the loop turns away from the face along its
  edges, not at its vertices): new corners where it turns by quarter turns, then
  submapped;
- collapsed edges (a pole of the surface, long in the plane): counts set by the
  blocks they bound, their points one point;
- holes: each in a block of its own, with an O-grid ring around it;
- an annulus (a smooth outer loop around one smooth hole: a washer, a flange around a
  bolt hole): four ring sectors.

Nothing here imports OpenCASCADE: ``nurbsgrid.occ.topology`` builds the records and
``nurbsgrid.mesh`` grids the blocks.
"""

from ._classify import CLASS_NAMES, classify_vertices
from ._decompose import assign_intervals, count_system, decompose
from ._geometry import coons, inside_face
from ._records import Block, CountSystem, Cut, Decomposition, FaceLoops, Loop, LoopEdge, Piece

__all__ = [
    "CLASS_NAMES",
    "Block",
    "CountSystem",
    "Cut",
    "Decomposition",
    "FaceLoops",
    "Loop",
    "LoopEdge",
    "Piece",
    "assign_intervals",
    "classify_vertices",
    "coons",
    "count_system",
    "decompose",
    "inside_face",
]
