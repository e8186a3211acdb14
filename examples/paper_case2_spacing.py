"""Test case 2 of the paper: a planar background with spacing discontinuities.

Samareh-Abolhassani & Stewart (1994), Figs. 3 and 4: a Cartesian background whose
spacing jumps (here fine / 5x / 2x across x and 4x / fine across y, see
``_cases.spacing_jumps``). With the sides placed evenly in each parameter space, an
ideal parameter space gives the uniform Cartesian grid. The arc-length space (APS)
is the background scaled, so it does, to rounding; the Foley space (FPS) equals it
on orthogonal straight lines; the uniform (UPS) and centripetal (CPS) spaces carry
the jumps into the CFD grid. The last column measures it: the largest distance of a
grid point from the uniform Cartesian grid, over the domain's larger side.

Run ``python examples/paper_case2_spacing.py [--out DIR]``: it writes
``case2_background.png``, ``case2_space_{ups,aps,cps,fps}.png``,
``case2_grid_{ups,aps,cps,fps}.png`` and ``case2_all.png`` and prints the metrics.
"""

from __future__ import annotations

import sys

from _cases import parser, run_case, spacing_jumps, table


def main(argv: list[str] | None = None) -> int:
    args = parser(__doc__, background=(41, 31), shape=(31, 21), interpolation="bilinear").parse_args(argv)
    bg = spacing_jumps(*args.background)
    rows = run_case(bg, args.out, "case2", args.shape, interpolation=args.interpolation,
                    edge_measure=args.edge_measure, planar=True)  # fmt: skip
    ni, nj = bg.shape
    print(table(rows, f"Case 2, spacing discontinuities: background {ni}x{nj}, CFD grid "
                      f"{args.shape[0]}x{args.shape[1]}, {args.interpolation}, "
                      f"edges placed by {args.edge_measure}"))  # fmt: skip
    print(f"pictures in {args.out}/case2_*.png")
    return 0


if __name__ == "__main__":
    sys.exit(main())
