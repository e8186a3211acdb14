"""The working graph of a decomposition: nodes, lines, chains and blocks.

A *line* is an edge of the face or a cut; it is divided by nodes into *chains*, each
with one interval count. A block is four runs of oriented chains, counter-clockwise.
A node on a line keeps the fraction of the line (the edge's ``param``, or the
parameter of a straight cut) where it was made, so that the geometry decided with
provisional counts stays when the counts are solved; within a chain the points are at
equal steps. Free nodes (a polar centre, a ring corner) follow other nodes.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from . import _geometry as geo
from ._records import FaceLoops

Run = list[tuple[int, bool]]  # (chain, forward) pieces


@dataclass
class _Line:
    kind: str  # "edge" | "straight" | "derived"
    chains: list[int]
    edge: int = -1  # index into Graph.edges for kind "edge"
    a: int = -1  # end nodes of cuts
    b: int = -1
    base: Run = field(default_factory=list)  # a derived line follows this run
    fn: Callable | None = None  # derived: fn(base_points (n+1,2), pa, pb, count) -> (count+1, 2)


@dataclass
class _Chain:
    line: int
    count: int
    a: int
    b: int
    fa: float = 0.0  # fractions of the line at a and b
    fb: float = 1.0


class Graph:
    """Nodes, lines, chains and blocks of one face's decomposition.

    Parameters
    ----------
    face : FaceLoops
    counts : (n_edges,) int
        Provisional counts of the face's edges (flat, loop by loop).
    """

    def __init__(self, face: FaceLoops, counts: np.ndarray) -> None:
        self.face = face
        self.edges = list(face.edges)
        self.nodes: list[tuple] = []
        self.lines: list[_Line] = []
        self.chains: list[_Chain] = []
        self.blocks: list[list[Run] | None] = []
        self.roles: list[str] = []
        self.vertex_nodes: list[list[int]] = []  # per loop, per vertex (the loop's own order)
        self.tracked: list[Run] = []  # runs kept current when a chain on them is split
        self.poles: set[int] = set()  # blocks' collapsed sides (their chains)
        self._cache: dict = {}
        e = 0
        for loop in face.loops:
            first = len(self.nodes)
            m = len(loop.edges)
            vn = [first + k for k in range(m)]
            for k in range(m):
                self.nodes.append(("line", e + k, 0.0))
            for k in range(m):
                self.chains.append(_Chain(e + k, int(counts[e + k]), vn[k], vn[(k + 1) % m]))
                self.lines.append(_Line("edge", [len(self.chains) - 1], edge=e + k))
            self.vertex_nodes.append(vn)
            e += m

    # ------------------------------------------------------------------ building
    def add_free_node(self, fn: Callable[["Graph"], np.ndarray]) -> int:
        self.nodes.append(("free", fn))
        return len(self.nodes) - 1

    def add_cut(self, a: int, b: int, count: int, *, base: Run | None = None, fn: Callable | None = None) -> int:
        """A new cut from node a to node b (straight, or derived from a run); its chain."""
        self.chains.append(_Chain(len(self.lines), max(1, int(count)), a, b))
        c = len(self.chains) - 1
        kind = "straight" if fn is None else "derived"
        self.lines.append(_Line(kind, [c], a=a, b=b, base=list(base or []), fn=fn))
        self._cache.clear()
        return c

    def add_pole(self, node: int, count: int) -> int:
        """A collapsed side at ``node`` (a chain from the node to itself, all its points
        there) of ``count`` intervals, for a block added after; its chain."""
        c = self.add_cut(node, node, count)
        self.poles.add(c)
        return c

    def opposite(self, c: int) -> list[int]:
        """The chains of the side across from the one-chain side ``c`` in its block (a
        pole's: the side whose count it takes)."""
        for blk in self.blocks:
            if blk is None:
                continue
            for k, side in enumerate(blk):
                if len(side) == 1 and side[0][0] == c:
                    return [cc for cc, _ in blk[(k + 2) % 4]]
        raise ValueError(f"chain {c} is no block's side")

    def track(self, run: Run) -> Run:
        """Keep ``run`` current (in place) when a chain on it is split; ``run``."""
        self.tracked.append(run)
        return run

    def add_block(self, sides: list[Run], role: str) -> int:
        self.blocks.append([list(s) for s in sides])
        self.roles.append(role)
        return len(self.blocks) - 1

    def remove_block(self, b: int) -> None:
        self.blocks[b] = None

    def split_piece(self, piece: tuple[int, bool], k: int, fraction: float | None = None
                    ) -> tuple[int, tuple[int, bool], tuple[int, bool]]:
        """Split a piece's chain (see :meth:`split`; ``k`` counts from the chain's
        start): the new node, and the pieces before and after it in the piece's
        direction."""
        c, fwd = piece
        line = self.lines[self.chains[c].line]
        node = self.split(c, k, fraction)
        c2 = line.chains[line.chains.index(c) + 1]
        return (node, (c, True), (c2, True)) if fwd else (node, (c2, False), (c, False))

    def split(self, c: int, k: int, fraction: float | None = None) -> int:
        """Split chain c at k intervals from its start (the node there, or at that
        ``fraction`` of the line, between the chain's ends); the new node."""
        ch = self.chains[c]
        if not 0 < k < ch.count:
            raise ValueError(f"cannot split a chain of {ch.count} intervals at {k}")
        if self.lines[ch.line].kind == "derived":
            raise ValueError("a derived line is not split")
        fm = ch.fa + (ch.fb - ch.fa) * k / ch.count if fraction is None else float(fraction)
        if not min(ch.fa, ch.fb) < fm < max(ch.fa, ch.fb):
            raise ValueError(f"cannot split a chain from {ch.fa} to {ch.fb} at {fm}")
        self.nodes.append(("line", ch.line, fm))
        m = len(self.nodes) - 1
        self.chains.append(_Chain(ch.line, ch.count - k, m, ch.b, fm, ch.fb))
        c2 = len(self.chains) - 1
        ch.count, ch.b, ch.fb = k, m, fm
        line = self.lines[ch.line]
        line.chains.insert(line.chains.index(c) + 1, c2)
        runs = [s for blk in self.blocks if blk is not None for s in blk] + [ln.base for ln in self.lines] + self.tracked
        for run in runs:
            for i in range(len(run) - 1, -1, -1):
                if run[i][0] == c:
                    run[i : i + 1] = [(c, True), (c2, True)] if run[i][1] else [(c2, False), (c, False)]
        self._cache.clear()
        return m

    # ------------------------------------------------------------------ runs
    def loop_run(self, oriented: list[tuple[int, bool]]) -> Run:
        """The chains of an oriented loop [(edge, forward)], in loop order."""
        run: Run = []
        for e, fwd in oriented:
            cs = self.lines[e].chains
            run += [(c, True) for c in cs] if fwd else [(c, False) for c in reversed(cs)]
        return run

    def start(self, piece: tuple[int, bool]) -> int:
        ch = self.chains[piece[0]]
        return ch.a if piece[1] else ch.b

    def end(self, piece: tuple[int, bool]) -> int:
        ch = self.chains[piece[0]]
        return ch.b if piece[1] else ch.a

    def count(self, run: Run) -> int:
        return sum(self.chains[c].count for c, _ in run)

    def node_at(self, run: Run, k: int) -> int:
        """The node k intervals along a run, splitting a chain if none is there."""
        acc = 0
        for c, fwd in run:
            n = self.chains[c].count
            if acc == k:
                return self.start((c, fwd))
            if acc < k < acc + n:
                return self.split(c, k - acc if fwd else acc + n - k)
            acc += n
        if acc == k:
            return self.end(run[-1])
        raise ValueError(f"index {k} is outside a run of {acc} intervals")

    def between(self, run: Run, a: int, b: int) -> Run:
        """The part of a closed run from node a to node b (around the loop)."""
        n = len(run)
        i = next(i for i in range(n) if self.start(run[i]) == a)
        out: Run = []
        for s in range(n):
            p = run[(i + s) % n]
            out.append(p)
            if self.end(p) == b:
                return out
        raise ValueError("node not on the run")

    def split_side(self, blk: int, side: int, node: int) -> tuple[Run, Run]:
        run = self.blocks[blk][side]
        i = next(i for i, p in enumerate(run) if self.start(p) == node)
        return run[:i], run[i:]

    # ------------------------------------------------------------------ geometry
    def chain_points(self, c: int) -> np.ndarray:
        """(count + 1, 2): a chain's points, from its node a to its node b."""
        key = ("chain", c)
        if key in self._cache:
            return self._cache[key]
        ch = self.chains[c]
        ln = self.lines[ch.line]
        f = np.linspace(ch.fa, ch.fb, ch.count + 1)
        if ln.kind == "edge":
            e = self.edges[ln.edge]
            pts = np.column_stack([np.interp(f, e.param, e.points[:, k]) for k in range(2)])
        else:
            pa, pb = self.position(ln.a), self.position(ln.b)
            if ln.a == ln.b:  # a pole: its one point
                pts = np.tile(pa, (ch.count + 1, 1))
            elif ln.kind == "straight":
                pts = (1 - f[:, None]) * pa + f[:, None] * pb
            else:
                pts = np.array(ln.fn(self.run_points(ln.base), pa, pb, ch.count), dtype=np.float64)
        pts[0], pts[-1] = self.position(ch.a), self.position(ch.b)
        self._cache[key] = pts
        return pts

    def chain_params(self, c: int) -> np.ndarray:
        ch = self.chains[c]
        return np.linspace(ch.fa, ch.fb, ch.count + 1)

    def chain_start_index(self, c: int) -> int:
        ch = self.chains[c]
        i = 0
        for cc in self.lines[ch.line].chains:
            if cc == c:
                return i
            i += self.chains[cc].count
        raise AssertionError

    def line_points(self, li: int) -> np.ndarray:
        parts = [self.chain_points(c) for c in self.lines[li].chains]
        return np.concatenate([parts[0]] + [p[1:] for p in parts[1:]])

    def line_params(self, li: int) -> np.ndarray:
        parts = [self.chain_params(c) for c in self.lines[li].chains]
        return np.concatenate([parts[0]] + [p[1:] for p in parts[1:]])

    def run_points(self, run: Run) -> np.ndarray:
        parts = []
        for c, fwd in run:
            p = self.chain_points(c)
            parts.append(p if fwd else p[::-1])
        return np.concatenate([parts[0]] + [p[1:] for p in parts[1:]]) if parts else np.zeros((0, 2))

    def position(self, n: int) -> np.ndarray:
        key = ("node", n)
        if key in self._cache:
            return self._cache[key]
        node = self.nodes[n]
        if node[0] == "free":
            p = np.asarray(node[1](self), dtype=np.float64)
        else:
            ln, f = self.lines[node[1]], node[2]
            if ln.kind == "edge":
                e = self.edges[ln.edge]
                p = np.array([np.interp(f, e.param, e.points[:, k]) for k in range(2)])
            else:
                p = (1 - f) * self.position(ln.a) + f * self.position(ln.b)
        self._cache[key] = p
        return p

    def block_polygon(self, b: int) -> np.ndarray:
        """(n, 2): a block's boundary, counter-clockwise (first point not repeated)."""
        return np.concatenate([self.run_points(s)[:-1] for s in self.blocks[b]])

    def block_grid(self, b: int) -> np.ndarray:
        """(ni + 1, nj + 1, 2): the linear Coons patch of a block at the present counts."""
        s0, s1, s2, s3 = (self.run_points(s) for s in self.blocks[b])
        return geo.coons(s3[::-1], s1, s0, s2[::-1])

    def set_counts(self, counts: np.ndarray) -> None:
        for ch, n in zip(self.chains, counts):
            ch.count = int(n)
        self._cache.clear()
