"""``python -m nurbsgrid``: the ``nurbsgrid`` command (see :mod:`nurbsgrid.cli`)."""

from .cli import run

run()
