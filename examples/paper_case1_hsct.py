"""Test case 1 of the paper: a curved surface with strongly non-uniform spacing.

Samareh-Abolhassani & Stewart (1994) grid the surface of a generic HSCT in the four
parameter spaces (their Figs. 1 and 2). Here the background is the upper surface of
an HSCT-like cranked-arrow wing, clustered at the leading and trailing edges and
around the crank, with the clustering changing across the surface (see
``_cases.hsct_wing``). With the sides placed evenly in each space, the grid made in
the uniform space (UPS) inherits the background's clustering; the arc-length space
(APS) gives the most uniform grid.

Run ``python examples/paper_case1_hsct.py [--out DIR]``: it writes
``case1_background.png``, ``case1_space_{ups,aps,cps,fps}.png``,
``case1_grid_{ups,aps,cps,fps}.png`` and ``case1_all.png`` and prints the metrics.
"""

from __future__ import annotations

import sys

from _cases import hsct_wing, parser, run_case, table

VIEW = (60.0, -70.0)  # elevation, azimuth of the 3-D pictures


def main(argv: list[str] | None = None) -> int:
    args = parser(__doc__, background=(81, 41), shape=(41, 31), interpolation="bicubic").parse_args(argv)
    bg = hsct_wing(*args.background)
    rows = run_case(bg, args.out, "case1", args.shape, interpolation=args.interpolation,
                    edge_measure=args.edge_measure, view=VIEW)  # fmt: skip
    ni, nj = bg.shape
    print(table(rows, f"Case 1, HSCT-like wing: background {ni}x{nj}, CFD grid "
                      f"{args.shape[0]}x{args.shape[1]}, {args.interpolation}, "
                      f"edges placed by {args.edge_measure}"))  # fmt: skip
    print(f"pictures in {args.out}/case1_*.png")
    return 0


if __name__ == "__main__":
    sys.exit(main())
