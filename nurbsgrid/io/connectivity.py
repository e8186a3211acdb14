"""1-to-1 interfaces between structured surface blocks, found from their points.

Two block sides abut point for point where their points are bitwise equal over a run
of consecutive indices (as on the shared edges of
:func:`nurbsgrid.occ.shell.grid_shell`). Each interface is listed once from each
side, as CGNS records a 1-to-1 connection in both zones; a block that wraps around a
seam (its lines i = 0 and i = ni - 1 equal) is connected to itself. Sides collapsed
to one point (poles) and runs of a single point (blocks meeting at a vertex) are not
interfaces.

Indices follow CGNS: 1-based ``(i, j)``; ``transform`` is CGNS's short form: entry
``a`` is ``±(b + 1)`` when index direction ``a`` of the block runs along direction
``b`` of the donor (the sign: the same or the opposite way).
"""

from __future__ import annotations

from typing import NamedTuple, Sequence

import numpy as np

__all__ = ["Interface", "one_to_one"]

# side name -> (fixed axis, at the end (True) or the start, running axis)
_SIDES = {"imin": (0, False, 1), "imax": (0, True, 1), "jmin": (1, False, 0), "jmax": (1, True, 0)}


class Interface(NamedTuple):
    """One 1-to-1 interface, seen from ``block``.

    Attributes
    ----------
    block, donor : int
        Block positions in the list given.
    point_range : (2, 2) int
        ``[[i_begin, j_begin], [i_end, j_end]]`` in ``block``, 1-based.
    donor_range : (2, 2) int
        The donor's indices of the same two points.
    transform : (2,) int
        CGNS's short-form transform (see the module notes).
    """

    block: int
    donor: int
    point_range: np.ndarray
    donor_range: np.ndarray
    transform: np.ndarray


def _side_points(points: np.ndarray, name: str) -> np.ndarray:
    fixed, end, _ = _SIDES[name]
    index = -1 if end else 0
    return points[index, :] if fixed == 0 else points[:, index]


def _index(shape: tuple[int, int], name: str, k: np.ndarray) -> np.ndarray:
    """1-based (i, j) of the points k (n,) along side ``name`` of a block of ``shape``."""
    fixed, end, running = _SIDES[name]
    out = np.empty((len(k), 2), dtype=np.int64)
    out[:, fixed] = shape[fixed] if end else 1
    out[:, running] = k + 1
    return out


def _runs(match: np.ndarray) -> list[tuple[int, int, int]]:
    """Runs (a0, a1, step) of consecutive A indices whose matches in B step by ±1."""
    step = np.diff(match)
    good = (match[:-1] >= 0) & (match[1:] >= 0) & (np.abs(step) == 1)
    runs = []
    n = len(step)
    # runs of equal, good steps: boundaries where goodness or the step changes
    if n > 1:
        change = np.flatnonzero(~good[:-1] | ~good[1:] | (step[:-1] != step[1:])) + 1
    else:
        change = np.array([], dtype=int)
    starts = np.concatenate([[0], change])
    ends = np.concatenate([change, [n]])
    for a, b in zip(starts.tolist(), ends.tolist()):
        if b > a and good[a]:
            runs.append((a, b, int(step[a])))
    return runs


def one_to_one(blocks: Sequence[np.ndarray]) -> list[Interface]:
    """The 1-to-1 interfaces between blocks whose side points coincide exactly.

    Parameters
    ----------
    blocks : sequence of (ni, nj, 3) float
        Block points.

    Returns
    -------
    list of Interface
        Each interface once from each of its two blocks (for a seam, twice from the
        same block), ordered by block.
    """
    sides = []
    for b, points in enumerate(blocks):
        for name in _SIDES:
            x = _side_points(np.asarray(points), name)
            if len(x) < 2 or np.all(x == x[0]):
                continue  # a pole
            sides.append((b, name, x))
    if not sides:
        return []
    every = np.concatenate([x for _, _, x in sides])
    _, ids = np.unique(every, axis=0, return_inverse=True)
    ids = ids.reshape(-1)
    bounds = np.cumsum([0] + [len(x) for _, _, x in sides])
    side_ids = [ids[bounds[k]:bounds[k + 1]] for k in range(len(sides))]
    out = []
    for p, (ba, na, _) in enumerate(sides):
        ia = side_ids[p]
        for q, (bb, nb, _) in enumerate(sides):
            if p == q:
                continue
            ib = side_ids[q]
            common = np.intersect1d(ia, ib)
            if len(common) < 2:
                continue
            found = set()
            # a closed side holds its first point twice: try either occurrence
            for last in (False, True):
                keys = ib[::-1] if last else ib
                order = np.argsort(keys, kind="stable")
                uniq, first = np.unique(keys[order], return_index=True)
                pos_of = order[first]
                if last:
                    pos_of = len(ib) - 1 - pos_of
                loc = np.searchsorted(uniq, ia)
                loc = np.minimum(loc, len(uniq) - 1)
                match = np.where(uniq[loc] == ia, pos_of[loc], -1)
                for a0, a1, step in _runs(match):
                    found.add((a0, a1, int(match[a0]), step))
            for a0, a1, m0, step in sorted(found):
                if any(c0 <= a0 and a1 <= c1 and (c0, c1) != (a0, a1) for c0, c1, _, _ in found):
                    continue
                shape_a = np.asarray(blocks[ba]).shape[:2]
                shape_b = np.asarray(blocks[bb]).shape[:2]
                ka = np.array([a0, a1])
                kb = np.array([m0, m0 + step * (a1 - a0)])
                fa, ea, ra = _SIDES[na]
                fb, eb, rb = _SIDES[nb]
                transform = np.zeros(2, dtype=np.int64)
                transform[ra] = step * (rb + 1)
                # out of the block across the interface is into the donor
                transform[fa] = -(1 if ea else -1) * (1 if eb else -1) * (fb + 1)
                out.append(Interface(ba, bb, _index(shape_a, na, ka), _index(shape_b, nb, kb), transform))
    out.sort(key=lambda f: f.block)
    return out
