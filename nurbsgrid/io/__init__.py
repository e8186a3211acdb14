"""Grid file formats (placeholder until the export work lands)."""

from __future__ import annotations

__all__ = ["write", "read_plot3d"]


def write(path, grids, format=None, **options):  # noqa: A002
    raise NotImplementedError("nurbsgrid.io.write is being written")


def read_plot3d(path):
    raise NotImplementedError("nurbsgrid.io.read_plot3d is being written")
