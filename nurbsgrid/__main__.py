"""``python -m nurbsgrid``: the ``nurbsgrid`` command (see :mod:`nurbsgrid.cli`)."""

import sys

from .cli import main

sys.exit(main())
