"""``python -m nurbsgrid`` and the ``nurbsgrid`` command (see :mod:`nurbsgrid.cli`)."""

import sys


def main() -> None:
    """Import the command and run it; a Ctrl-C while it is still being imported is one
    line and status 130, as it is later (see :func:`nurbsgrid.cli.run`)."""
    try:
        from .cli import run
    except KeyboardInterrupt:
        print("nurbsgrid: interrupted", file=sys.stderr)
        raise SystemExit(130) from None
    run()


if __name__ == "__main__":
    main()
