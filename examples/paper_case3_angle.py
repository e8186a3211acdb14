"""Test case 3 of the paper: a planar background with angle discontinuities.

Samareh-Abolhassani & Stewart (1994), Figs. 5 and 6: a planar background whose grid
lines kink. Here the domain is a rectangle whose i-lines zigzag with an amplitude
growing from the bottom and top sides to the middle (see ``_cases.chevron``). With
the sides placed evenly in each parameter space, an ideal parameter space gives the
uniform Cartesian grid. The arc-length space (APS) brings the background's skewness
into the parameter space and gives it, to rounding; the uniform space (UPS) copies
the chevrons into the CFD grid, and the centripetal (CPS) and Foley (FPS) spaces
lie between. The last column measures it: the largest distance of a grid point from
the uniform Cartesian grid, over the domain's larger side.

Run ``python examples/paper_case3_angle.py [--out DIR]``: it writes
``case3_background.png``, ``case3_space_{ups,aps,cps,fps}.png``,
``case3_grid_{ups,aps,cps,fps}.png`` and ``case3_all.png`` and prints the metrics.
"""

from __future__ import annotations

import sys

from _cases import chevron, parser, run_case, table


def main(argv: list[str] | None = None) -> int:
    args = parser(__doc__, background=(41, 31), shape=(31, 31), interpolation="bilinear").parse_args(argv)
    bg = chevron(*args.background)
    rows = run_case(bg, args.out, "case3", args.shape, interpolation=args.interpolation,
                    edge_measure=args.edge_measure, planar=True)  # fmt: skip
    ni, nj = bg.shape
    print(table(rows, f"Case 3, angle discontinuities: background {ni}x{nj}, CFD grid "
                      f"{args.shape[0]}x{args.shape[1]}, {args.interpolation}, "
                      f"edges placed by {args.edge_measure}"))  # fmt: skip
    print(f"pictures in {args.out}/case3_*.png")
    return 0


if __name__ == "__main__":
    sys.exit(main())
