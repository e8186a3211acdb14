"""The ``nurbsgrid`` command: ``mesh``, ``info`` and ``plot``.

A thin layer over the library: each command parses its arguments, makes the library
call that does the work, and reports. Errors nurbsgrid raises on purpose
(:class:`nurbsgrid.GridError`) and file errors become one line on stderr and exit
status 2; nothing is written when a command fails.

Only ``argparse``, ``sys`` and :mod:`nurbsgrid.options` (which imports no numpy) are
imported here at module level, so that ``nurbsgrid --help`` answers at once and the
options are checked by the library's own tables before anything heavy loads;
nurbsgrid's numerics, matplotlib and cadquery (about 2 s) are imported by the
commands that need them.
"""

from __future__ import annotations

import argparse
import contextlib
import sys
from collections.abc import Sequence
from typing import Any

from . import __version__
from .options import (
    DERIVATIVES, EDGE_MEASURES, INTERPOLATIONS, MAX_POINTS, SCALES, SIDE_NAMES, SPACES, THREE_SIDED, GridOptions,
    Smoothing,
)  # fmt: skip

__all__ = ["main", "run"]

PROG = "nurbsgrid"
EXIT_OK = 0
EXIT_BAD_INPUT = 2
EXIT_INTERRUPTED = 130
EXIT_INTERNAL = 1

PLOT3D_ENCODINGS = ("fortran", "binary", "ascii")
PLOT3D_PRECISIONS = ("double", "single")
PLOT3D_BYTEORDERS = ("little", "big")


class _Parser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are one line on stderr and exit status 2."""

    def error(self, message: str) -> None:  # type: ignore[override]
        self.exit(EXIT_BAD_INPUT, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


# --------------------------------------------------------------------------- argument types


def _length(text: str) -> float:
    """A positive length."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a length; got {text!r}") from None
    if not (value > 0 and value < float("inf")):
        raise argparse.ArgumentTypeError(f"a spacing must be positive; got {text!r}")
    return value


def _cluster(text: str) -> tuple[int, float]:
    """``"12:0.001"`` -> (12, 0.001)."""
    edge, _, h = text.partition(":")
    try:
        k = int(edge)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected EDGE:H, e.g. 12:0.001; got {text!r}") from None
    return k, _length(h)


def _size(metavar: str) -> Any:
    """A parser of ``"41x31"`` -> (41, 31) whose messages name the option's metavar."""

    def parse(text: str) -> tuple[int, int]:
        parts = text.lower().replace("×", "x").split("x")
        try:
            a, b = (int(p) for p in parts)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected {metavar}, two point counts such as 41x31; got {text!r}") from None
        if a < 2 or b < 2:
            raise argparse.ArgumentTypeError(f"each count of {metavar} must be at least 2; got {text!r}")
        return a, b

    parse.__name__ = metavar
    return parse


def _whole(least: int, what: str) -> Any:
    """A parser of a whole number of at least ``least`` (``what`` names it in messages)."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected {what}; got {text!r}") from None
        if value < least:
            raise argparse.ArgumentTypeError(f"must be at least {least}; got {text!r}")
        return value

    parse.__name__ = what
    return parse


def _sides(text: str) -> tuple[str, ...]:
    """``"jmin,imax"`` -> ("jmin", "imax")."""
    sides = tuple(s.strip() for s in text.split(",") if s.strip())
    for s in sides:
        if s not in SIDE_NAMES:
            raise argparse.ArgumentTypeError(f"unknown side {s!r}; the sides are {', '.join(SIDE_NAMES)}")
    return sides


def _faces(text: str) -> list[int]:
    """``"0,2-5"`` -> [0, 2, 3, 4, 5] (in the order given, repeats dropped)."""
    out: list[int] = []
    for item in text.split(","):
        item = item.strip()
        try:
            if "-" in item[1:]:
                lo, hi = (int(v) for v in item.split("-", 1))
                if hi < lo:
                    raise argparse.ArgumentTypeError(f"face range {item!r} runs backwards")
                values = range(lo, hi + 1)
            else:
                values = [int(item)]
        except ValueError:
            raise argparse.ArgumentTypeError(
                f"expected face indices like 0,2-5; got {text!r}"
            ) from None
        for v in values:
            if v < 0:
                raise argparse.ArgumentTypeError(f"face indices start at 0; got {v}")
            if v not in out:
                out.append(v)
    return out


def _face(text: str) -> int:
    try:
        k = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a face index; got {text!r}") from None
    if k < 0:
        raise argparse.ArgumentTypeError(f"face indices start at 0; got {k}")
    return k


# --------------------------------------------------------------------------- the parser


def _grid_options(p: argparse.ArgumentParser, shape: str = "41x31", *, conformal: bool = True) -> None:
    g = p.add_argument_group("grid")
    g.add_argument("--shape", type=_size("NLxNM"), default=_size("NLxNM")(shape), metavar="NLxNM",
                   help=f"CFD grid points along i and j, NL x NM (default: {shape})")  # fmt: skip
    g.add_argument("--background", type=_size("NIxNJ"), default=None, metavar="NIxNJ",
                   help="background samples of each face along i and j, NI x NJ (default: "
                        "101x101" + ("; with --spacing, about twice the block's points)" if conformal else ")"))  # fmt: skip
    g.add_argument("--space", choices=SPACES, default="arclength",
                   help="parameter space the grid is made in (default: arclength)")  # fmt: skip
    g.add_argument("--edge-measure", choices=EDGE_MEASURES, default="arclength",
                   help="side points even in physical arc length or in the parameter "
                        "space (default: arclength)")  # fmt: skip
    g.add_argument("--interpolation", choices=INTERPOLATIONS, default="bicubic",
                   help="background patches (default: bicubic)")  # fmt: skip
    g.add_argument("--derivatives", choices=DERIVATIVES, default="cubic",
                   help="corner derivatives of bicubic patches (default: cubic)")  # fmt: skip
    g.add_argument("--derivative-scale", choices=SCALES, default="average",
                   help="dR/dE to dR/di by mean spacing (eq. 17) or a spline of arc "
                        "length (eq. 18) (default: average)")  # fmt: skip
    g.add_argument("--exact", action="store_true",
                   help="put the points on the true CAD surface")  # fmt: skip
    g.add_argument("--max-points", type=_whole(4, "a number of points"), default=MAX_POINTS, metavar="N",
                   help=f"refuse requests of more grid and background points (default: {MAX_POINTS:,})")  # fmt: skip
    g.add_argument("--three-sided", choices=THREE_SIDED, default="pole",
                   help="a face of three real corners: one block with a pole, or split into three "
                        "4-sided blocks from its centre (default: pole)")  # fmt: skip
    g.add_argument("--no-space-fallback", dest="space_fallback", action="store_false",
                   help="skip a face that cannot be gridded in --space instead of trying it in the "
                        "milder spaces (centripetal, then uniform; reported when used)")  # fmt: skip
    s = p.add_argument_group("elliptic smoothing")
    s.add_argument("--smooth", action="store_true",
                   help="smooth each grid by an elliptic solve in the parameter space, boundary "
                        "points fixed (Thomas-Middlecoff control)")  # fmt: skip
    s.add_argument("--orthogonal", type=_sides, metavar="SIDES",
                   help="with --smooth: grid lines meet these sides at right angles, e.g. jmin,jmax")  # fmt: skip
    s.add_argument("--first-spacing", type=_length, metavar="H",
                   help="with --orthogonal: first-cell spacing at those sides, in model units")  # fmt: skip


def _grid_value(args: argparse.Namespace) -> GridOptions:
    """The grid options of the command line, as the library's one value."""
    smoothing = None
    if args.smooth:
        smoothing = Smoothing(orthogonal=args.orthogonal or (), spacing=args.first_spacing)
    elif args.orthogonal or args.first_spacing is not None:
        raise _usage("--orthogonal and --first-spacing need --smooth")
    return GridOptions(
        space=args.space,
        edge_measure=args.edge_measure,
        interpolation=args.interpolation,
        derivatives=args.derivatives,
        derivative_scale=args.derivative_scale,
        exact=args.exact,
        smoothing=smoothing,
        max_points=args.max_points,
        three_sided=args.three_sided,
        space_fallback=args.space_fallback,
    )


def _usage(message: str) -> Exception:
    from .errors import InputError

    return InputError(message)


def build_parser() -> argparse.ArgumentParser:
    """The ``nurbsgrid`` argument parser."""
    parser = _Parser(
        prog=PROG,
        description="Structured surface grids for CFD on CAD geometry, made in a "
        "non-uniform parameter space (Samareh-Abolhassani & Stewart, 1994).",
        epilog="Errors are one line on stderr and exit status 2.",
    )
    parser.add_argument("--version", action="version", version=f"{PROG} {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)

    mesh = sub.add_parser("mesh", help="grid the faces of a CAD file and write the grids",
                          description="Grid the faces of a STEP, IGES or BREP file, one "
                          "block per face, and write them in the format of OUT's extension "
                          "(.x PLOT3D, .cgns, .vts/.vtm, .dat Tecplot, .stl, .obj, .vtu, .msh, "
                          "...). Faces that cannot be gridded are skipped with the reason.")  # fmt: skip
    mesh.add_argument("input", metavar="IN", help="STEP, IGES or BREP file")
    mesh.add_argument("-o", "--output", metavar="OUT", required=True, help="grid file to write")
    mesh.add_argument("--faces", type=_faces, metavar="LIST",
                      help="face indices to grid, e.g. 0,2-5 (default: all)")  # fmt: skip
    mesh.add_argument("--strict", action="store_true",
                      help="refuse a file in which some entities fail to load (default: mesh the "
                           "faces that load and list what was lost)")  # fmt: skip
    mesh.add_argument("--jobs", "-j", type=_whole(1, "a number of processes"), default=1, metavar="N",
                      help="grid the faces on N worker processes (default: 1)")  # fmt: skip
    _grid_options(mesh)
    c = mesh.add_argument_group("conformal blocks")
    c.add_argument("--spacing", type=_length, metavar="H",
                   help="target spacing along the edges, in model units: every edge gets "
                        "its count from it, shared edges carry the same points in both "
                        "blocks, and triangle/quad outputs are merged into one watertight "
                        "mesh, CGNS files get their 1-to-1 interfaces (instead of --shape)")  # fmt: skip
    c.add_argument("--sew", type=_length, metavar="TOL", default=None,
                   help="with --spacing: sewing tolerance in model units for faces whose edges "
                        "touch without being shared (default: from the model's size and edge "
                        "tolerances)")  # fmt: skip
    c.add_argument("--solids", choices=("together", "each", "skin"), default="together",
                   help="with --spacing: one conformal shell of all faces (solids that touch "
                        "share their walls), one per solid (merged outputs (.stl, .vtu, ...) "
                        "are then written one file per solid, OUT.solidK.EXT), or one of the "
                        "solids' outer skin, their union without the walls they share "
                        "(default: together)")  # fmt: skip
    c.add_argument("--no-sew", action="store_true",
                   help="with --spacing: take the faces' edges as they are")  # fmt: skip
    c.add_argument("--cluster", type=_cluster, action="append", metavar="EDGE:H",
                   help="with --spacing: cluster the edges meeting edge EDGE toward it, "
                        "first spacing H (repeatable)")  # fmt: skip
    w = mesh.add_argument_group("output")
    w.add_argument("--format", help="format name, instead of OUT's extension")
    w.add_argument("--encoding", choices=PLOT3D_ENCODINGS,
                   help="PLOT3D: Fortran unformatted (default), C binary or ASCII")  # fmt: skip
    w.add_argument("--precision", choices=PLOT3D_PRECISIONS, help="PLOT3D: double (default) or single")
    w.add_argument("--byteorder", choices=PLOT3D_BYTEORDERS, help="PLOT3D: little (default) or big endian")
    w.add_argument("--iblank", action="store_true", help="PLOT3D: write an IBLANK array of ones")
    mesh.set_defaults(handler=_mesh)

    info = sub.add_parser("info", help="list the faces of a CAD file and whether each can be gridded",
                          description="List the faces of a STEP, IGES or BREP file: index, "
                          "name, surface type, edges and sides, size, and whether it can be "
                          "gridded or why not.")  # fmt: skip
    info.add_argument("input", metavar="IN", help="STEP, IGES or BREP file")
    info.add_argument("--strict", action="store_true",
                      help="refuse a file in which some entities fail to load")  # fmt: skip
    info.add_argument("--shape", type=_size("NLxNM"), default=(41, 31), metavar="NLxNM",
                      help="grid the planned blocks are sized for, as mesh would (default: 41x31)")  # fmt: skip
    info.add_argument("--background", type=_size("NIxNJ"), default=(101, 101), metavar="NIxNJ",
                      help="background the check samples, as mesh would (default: 101x101)")  # fmt: skip
    info.set_defaults(handler=_info)

    plot = sub.add_parser("plot", help="picture of one face: background, parameter space, grid",
                          description="Draw one face's background grid, its parameter space "
                          "and the CFD grid made there, side by side (as in the paper's figures).")  # fmt: skip
    plot.add_argument("input", metavar="IN", help="STEP, IGES or BREP file")
    plot.add_argument("--face", type=_face, default=0, metavar="K", help="face index (default: 0)")
    plot.add_argument("-o", "--output", metavar="OUT", required=True,
                      help="picture to write (.png, .pdf, .svg, ...)")  # fmt: skip
    _grid_options(plot, conformal=False)
    plot.set_defaults(handler=_plot)
    return parser


# --------------------------------------------------------------------------- commands


def _mesh(args: argparse.Namespace) -> int:
    from pathlib import Path

    import nurbsgrid as ng
    from nurbsgrid.io import check_options, find_format

    out = Path(args.output)
    write_options: dict[str, Any] = {
        k: v for k in ("encoding", "precision", "byteorder") if (v := getattr(args, k)) is not None
    }
    if args.iblank:
        write_options["iblank"] = True
    # refuse a bad OUT before the (long) meshing: its directory, format and options
    _check_output_dir(out)
    check_options(find_format(out, args.format), write_options)

    fmt = find_format(out, args.format)
    if args.cluster and args.spacing is None:
        raise ng.InputError("--cluster needs --spacing")
    if (args.sew is not None or args.no_sew or args.solids != "together") and args.spacing is None:
        raise ng.InputError("--sew, --no-sew and --solids need --spacing")
    conformal: dict[str, Any] = {}
    if args.spacing is not None:
        sew = False if args.no_sew else (args.sew if args.sew is not None else True)
        conformal = {"spacing": args.spacing, "cluster": dict(args.cluster) if args.cluster else None, "sew": sew,
                     "solids": args.solids}  # fmt: skip
        if "merge" in fmt.options:
            write_options["merge"] = True
        if "connectivity" in fmt.options:
            write_options["connectivity"] = True
    options = _grid_value(args)
    with _progress("faces") as progress:
        result = ng.mesh_cad(args.input, args.shape, faces=args.faces, background=args.background,
                             progress=progress, options=options, jobs=args.jobs, strict=args.strict,
                             **conformal)  # fmt: skip
    _stop_if_interrupted()
    if not result.grids:
        # one line: the reason of the first face, and how many share the fate
        index, reason = result.skipped[0] if result.skipped else (None, "the file has no faces")
        more = f" (and {len(result.skipped) - 1} more faces)" if len(result.skipped) > 1 else ""
        where = f"face {index}: " if index is not None else ""
        raise ng.FaceError(f"{args.input}: no face could be gridded; nothing written; {where}{reason}{more}")
    for index, reason in result.skipped:
        _warn(f"face {index} skipped: {reason}")
    for index, note in getattr(result, "notes", ()):
        _warn(f"face {index}: {note}")
    if getattr(result, "lost", None):
        _warn(_lost(args.input, result.lost))
    if getattr(result, "unread", None):
        _warn(f"{result.unread} face{'s' if result.unread != 1 else ''} of {args.input} could not be read "
              "by OpenCASCADE and are left out")  # fmt: skip
    if getattr(result, "solids", None) is not None and write_options.get("merge"):
        written = []
        for s, grids in result.by_solid().items():
            path = out.with_name(f"{out.stem}.solid{s}{out.suffix}")
            ng.write(path, grids, format=args.format, **write_options)
            written.append(path.name)
        print(f"{out.parent / '*'}: one merged mesh per solid: {', '.join(written)}")
    else:
        ng.write(out, result.grids, format=args.format, **write_options)
    points = sum(g.points.shape[0] * g.points.shape[1] for g in result.grids)
    unit = f", unit {result.unit}" if getattr(result, "unit", None) else ""
    print(f"{out}: {len(result.grids)} block{'s' if len(result.grids) != 1 else ''}, "
          f"{points} points{unit}")  # fmt: skip
    shells = getattr(result, "shells", None) or []
    for s, shell in enumerate(shells):
        head = f"{out} (solid {s})" if len(shells) > 1 else f"{out}"
        if shell.sewing is not None:
            print(f"{head}: {shell.sewing}")
        opened = shell.open_edges
        where = f": edges {_edges_at(shell, opened)}" if opened else ""
        print(f"{head}: the merged grid is open along {len(opened)} edge{'s' if len(opened) != 1 else ''}{where}")
        shared = shell.nonmanifold_edges
        if shared:
            print(f"{head}: the merged grid is non-manifold along {len(shared)} edge{'s' if len(shared) != 1 else ''} "
                  f"(shared by more than two faces, or two copies of one curve): {_edges_at(shell, shared)}")  # fmt: skip
    return EXIT_OK


def _edges_at(shell: Any, edges: list[int], most: int = 8) -> str:
    """Edge numbers with the point halfway along each (the first ``most``)."""
    out = []
    for g in edges[:most]:
        p = shell.edge_points[g][len(shell.edge_points[g]) // 2]
        out.append(f"{g} at ({p[0]:.4g}, {p[1]:.4g}, {p[2]:.4g})")
    return ", ".join(out) + (f", ... ({len(edges) - most} more)" if len(edges) > most else "")


def _info(args: argparse.Namespace) -> int:
    import nurbsgrid as ng
    from nurbsgrid.occ.loops import describe_decomposition
    from nurbsgrid.occ.sample import describe_face

    faces = ng.read_cad(args.input, strict=args.strict)
    if faces.lost:
        _warn(_lost(args.input, faces.lost))
    infos, plans = [], []
    with _progress("faces", total=len(faces)) as progress:
        for k, (face, name) in enumerate(zip(faces, faces.names)):
            info = describe_face(face, name=name, shape=args.background)
            infos.append(info)
            # the blocks shape mode would make, where one block is not the whole story
            plan = describe_decomposition(face, args.shape, name=name)
            plans.append(None if info.can_grid and plan.startswith("one block") else plan)
            if progress is not None:
                progress(k + 1, len(faces))
    _stop_if_interrupted()
    unit = f", unit {faces.unit}" if faces.unit else ""
    unread = f"; {faces.unread} more that OpenCASCADE could not read" if faces.unread else ""
    print(f"{args.input}: {len(faces)} face{'s' if len(faces) != 1 else ''}{unit}{unread}")
    print(_info_table(infos, plans))
    return EXIT_OK


def _info_table(infos: Sequence[Any], plans: Sequence[str | None]) -> str:
    head = ("#", "name", "surface", "edges", "sides", "size", "grid")
    rows = []
    for k, (f, plan) in enumerate(zip(infos, plans)):
        kind = ("rational " if f.rational else "") + f.surface
        reason = f.reason or "unknown reason"
        if reason.startswith(f"{f.name}: "):
            reason = reason[len(f.name) + 2 :]
        decomposes = plan is not None and "not decomposable" not in plan
        if f.can_grid and plan is None:
            notes = [f"{f.collapsed} collapsed"] if f.collapsed else []
            notes += ["periodic"] if f.periodic else []
            grid = "yes" + (f" ({', '.join(notes)})" if notes else "")
        elif decomposes:
            grid = f"yes, {plan}" + ("" if f.can_grid else f" (as one block: {reason})")
        elif f.can_grid:
            grid = f"yes ({plan})"
        else:
            grid = f"no: {reason}" + (f"; {plan}" if plan else "")
        rows.append((str(k), f.name, kind, str(f.edges), str(f.sides), f"{f.size:.4g}", grid))
    widths = [max(len(r[c]) for r in [head, *rows]) for c in range(len(head) - 1)]
    lines = []
    for r in [head, *rows]:
        cells = [r[c].rjust(widths[c]) if c in (0, 3, 4, 5) else r[c].ljust(widths[c])
                 for c in range(len(widths))]  # fmt: skip
        lines.append("  ".join(cells + [r[-1]]))
    return "\n".join(lines)


def _plot(args: argparse.Namespace) -> int:
    from pathlib import Path

    import nurbsgrid as ng
    from nurbsgrid.plot import figure_face

    out = Path(args.output)
    _check_output_dir(out)
    faces = ng.read_cad(args.input)
    if args.face >= len(faces):
        raise ng.InputError(
            f"{args.input}: face index {args.face} out of range: the file has "
            f"{len(faces)} face{'s' if len(faces) != 1 else ''} (0 to {len(faces) - 1})"
        )
    name = faces.names[args.face]
    options = _grid_value(args)
    title = f"{Path(args.input).name}, face {args.face} ({name})"
    from nurbsgrid.mesh import grid_shaped

    made = grid_shaped(faces[args.face], name, options, args.shape, args.background)
    _stop_if_interrupted()
    if isinstance(made, tuple):
        # a face decomposed into blocks: all of them, each in its colour
        from nurbsgrid.plot import plot_blocks

        grids = [b.grid for b in made]
        plot_blocks(grids, title=f"{title}: {len(grids)} blocks", unit=faces.unit, path=out)
        sizes = ", ".join(f"{g.shape[0]}x{g.shape[1]}" for g in grids[:6]) + (", ..." if len(grids) > 6 else "")
        print(f"{out}: face {args.face} ({name}), {len(grids)} blocks ({sizes}) in the {args.space} space")
        return EXIT_OK
    grid = made.grid
    bg = ng.sample_face(faces[args.face], args.background or (101, 101), name=name)  # for its panels
    figure_face(bg, args.space, grid, out, title=title, unit=faces.unit)
    print(f"{out}: face {args.face} ({name}), background {bg.shape[0]}x{bg.shape[1]}, "
          f"grid {grid.shape[0]}x{grid.shape[1]} in the {args.space} space")  # fmt: skip
    return EXIT_OK


# --------------------------------------------------------------------------- helpers


def _check_output_dir(out: Any) -> None:
    import nurbsgrid as ng

    parent = out.parent if str(out.parent) else out.cwd()
    if not parent.is_dir():
        raise ng.FormatError(f"cannot write {str(out)!r}: no directory {str(parent)!r}")
    if out.is_dir():
        raise ng.FormatError(f"cannot write {str(out)!r}: it is a directory")


def _lost(path: Any, lost: Sequence[str]) -> str:
    """One line naming the entities of a file that failed to load."""
    shown = "; ".join(lost[:3]) + ("; ..." if len(lost) > 3 else "")
    plural = "entity" if len(lost) == 1 else "entities"
    return f"{path}: {len(lost)} {plural} could not be read and what they held is left out ({shown}); --strict refuses such files"


def _warn(message: str) -> None:
    print(f"{PROG}: {message}", file=sys.stderr)


class _progress:
    """A progress bar on stderr, given to the library as ``progress(done, total)``.

    Quiet (the callback is None) when stderr is not a terminal.
    """

    def __init__(self, unit: str, total: int | None = None) -> None:
        self.unit = unit
        self.total = total
        self.bar: Any = None

    def __enter__(self) -> Any:
        if not sys.stderr.isatty():
            return None
        return self

    def __call__(self, done: int, total: int) -> None:
        if self.bar is None:
            try:
                from tqdm import tqdm
            except ImportError:  # pragma: no cover - tqdm comes with the test tools
                tqdm = None
            if tqdm is None:
                self.bar = _SimpleBar(total, self.unit)
            else:
                self.bar = tqdm(total=total, unit=self.unit, file=sys.stderr, leave=False)
        self.bar.update(done - self.bar.n)

    def __exit__(self, *exc: Any) -> None:
        if self.bar is not None:
            self.bar.close()


class _SimpleBar:  # pragma: no cover - used only without tqdm
    def __init__(self, total: int, unit: str) -> None:
        self.total, self.unit, self.n = total, unit, 0

    def update(self, k: int) -> None:
        self.n += k
        width = 30
        filled = width * self.n // max(self.total, 1)
        sys.stderr.write(f"\r[{'#' * filled}{'.' * (width - filled)}] {self.n}/{self.total} {self.unit}")
        sys.stderr.flush()

    def close(self) -> None:
        sys.stderr.write("\r" + " " * 60 + "\r")
        sys.stderr.flush()


# --------------------------------------------------------------------------- main


def main(argv: Sequence[str] | None = None) -> int:
    """Run the ``nurbsgrid`` command.

    Parameters
    ----------
    argv : sequence of str, optional
        The arguments (default: ``sys.argv[1:]``).

    Returns
    -------
    int
        0 on success, 2 for bad input (a usage error, a file that cannot be read or
        written, a face or option nurbsgrid refuses), 130 when interrupted.
    """
    try:
        args = build_parser().parse_args(argv)
    except SystemExit as exc:  # --help, or a usage error already reported
        return exc.code if isinstance(exc.code, int) else EXIT_BAD_INPUT
    except KeyboardInterrupt:
        return _interrupted()
    if args.command is None:
        build_parser().print_help(sys.stderr)
        return EXIT_BAD_INPUT
    import signal

    interrupts = _INTERRUPTS
    interrupts.clear()

    def on_interrupt(signum: int, frame: Any) -> None:
        interrupts.append(signum)
        raise KeyboardInterrupt

    previous = signal.getsignal(signal.SIGINT)
    ours = previous is signal.default_int_handler and _main_thread()
    if ours:
        signal.signal(signal.SIGINT, on_interrupt)
    try:
        code = args.handler(args)
        return _interrupted() if interrupts else code
    except KeyboardInterrupt:
        return _interrupted()
    except Exception as exc:  # noqa: BLE001 - every failure is one line
        from nurbsgrid.errors import GridError

        if interrupts:
            # an interrupt that a library turned into an error of its own (numpy's
            # import turns one into an ImportError)
            return _interrupted()

        if isinstance(exc, (GridError, OSError)):
            print(f"{PROG}: error: {_one_line(exc)}", file=sys.stderr)
            return EXIT_BAD_INPUT
        if isinstance(exc, MemoryError):
            print(f"{PROG}: error: out of memory (try a smaller --shape, --background or a larger --spacing)",
                  file=sys.stderr)  # fmt: skip
            return EXIT_BAD_INPUT
        import os

        if os.environ.get("NURBSGRID_DEBUG"):
            raise
        print(f"{PROG}: internal error: {type(exc).__name__}: {_one_line(exc)} "
              "(a bug: NURBSGRID_DEBUG=1 shows the traceback)", file=sys.stderr)  # fmt: skip
        return EXIT_INTERNAL
    finally:
        if ours and signal.getsignal(signal.SIGINT) is on_interrupt:
            signal.signal(signal.SIGINT, previous)


# The interrupts main() has seen. A library may swallow the KeyboardInterrupt one
# raises (an import that catches it, or turns it into an error it catches itself);
# the command still stops at its next step, before it writes anything.
_INTERRUPTS: list[int] = []


def _stop_if_interrupted() -> None:
    """Raise KeyboardInterrupt where an interrupt came and was swallowed."""
    if _INTERRUPTS:
        raise KeyboardInterrupt


def _main_thread() -> bool:
    """This is the main thread (the only one that may set signal handlers)."""
    import threading

    return threading.current_thread() is threading.main_thread()


def _interrupted() -> int:
    """One line on stderr; status 130. A second Ctrl-C is ignored from here on."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    print(f"{PROG}: interrupted", file=sys.stderr)
    return EXIT_INTERRUPTED


def run() -> None:
    """The program: :func:`main`, then exit with its status.

    The process ends by ``os._exit`` once the streams are flushed and the ``atexit``
    functions have run: every output file is closed and every worker stopped by then
    (``with`` blocks), and the interpreter's own teardown (unloading OpenCASCADE's
    bindings, their static objects, every module) takes 0.3-0.4 s that a command of
    1.5 s need not pay. Interrupted while extension modules were half imported, that
    teardown could also raise the interrupt again and end the process by SIGINT
    instead of status 130.
    """
    import atexit
    import os

    code = main()
    for stream in (sys.stdout, sys.stderr):
        with contextlib.suppress(OSError, ValueError):  # a closed or broken pipe: nothing to add
            stream.flush()
    atexit._run_exitfuncs()
    os._exit(code)


def _one_line(exc: BaseException) -> str:
    if isinstance(exc, OSError) and exc.strerror:
        text = f"{exc.filename}: {exc.strerror}" if exc.filename else exc.strerror
    else:
        text = str(exc) or type(exc).__name__
    return " ".join(text.split())


if __name__ == "__main__":
    run()
