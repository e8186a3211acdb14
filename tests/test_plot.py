"""nurbsgrid.plot: figures of backgrounds, parameter spaces and CFD grids."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

import nurbsgrid as ng
from nurbsgrid import plot

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def _plane(ni=9, nj=7):
    x = np.linspace(0.0, 2.0, ni) ** 1.5
    y = np.linspace(0.0, 1.0, nj)
    X, Y = np.meshgrid(x, y, indexing="ij")
    return ng.BackgroundGrid(np.stack([X, Y, np.zeros_like(X)], axis=-1))


def _cylinder(ni=9, nj=7):
    th = np.linspace(0.0, np.pi, ni)
    z = np.linspace(0.0, 3.0, nj)
    T, Z = np.meshgrid(th, z, indexing="ij")
    return ng.BackgroundGrid(np.stack([np.cos(T), np.sin(T), Z], axis=-1))


def _lines(ax):
    return sum(len(c.get_segments()) for c in ax.collections)


def test_import_does_not_load_matplotlib():
    code = "import nurbsgrid.plot, sys; print('matplotlib' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_planar_background_is_drawn_in_its_plane_with_every_line(tmp_path):
    bg = _plane(9, 7)
    fig = plot.plot_background(bg, path=tmp_path / "bg.png")
    (ax,) = fig.axes
    assert ax.name == "rectilinear"
    assert _lines(ax) == 9 + 7
    assert (tmp_path / "bg.png").read_bytes()[:8] == PNG_MAGIC


def test_curved_background_is_drawn_in_3d():
    fig = plot.plot_background(_cylinder())
    assert fig.axes[0].name == "3d"
    fig = plot.plot_background(_cylinder(), view=(30.0, -60.0))
    assert fig.axes[0].elev == 30.0 and fig.axes[0].azim == -60.0


@pytest.mark.parametrize("view, labels", [("xy", ("x", "y")), ("xz", ("x", "z")), ("yz", ("y", "z"))])
def test_coordinate_plane_views(view, labels):
    ax = plot.plot_grid(_cylinder().points, view=view).axes[0]
    assert (ax.get_xlabel(), ax.get_ylabel()) == labels


def test_parameter_space_draws_background_and_cfd_grid_in_the_unit_square(tmp_path):
    bg = _plane()
    U, V = ng.parameterize(bg.points, "arclength")
    grid = ng.generate(bg, (5, 4), space="arclength")
    fig = plot.plot_parameter_space(U, V, uv=grid.uv, title="APS", path=tmp_path / "ps.png")
    ax = fig.axes[0]
    assert _lines(ax) == (9 + 7) + (5 + 4)
    x0, x1 = ax.get_xlim()
    assert x0 <= 0.0 and x1 >= 1.0
    assert ax.get_title() == "APS"
    assert (tmp_path / "ps.png").stat().st_size > 1000


def test_draws_on_a_given_axes():
    from matplotlib.figure import Figure

    fig = Figure()
    ax = fig.add_subplot()
    assert plot.plot_background(_plane(), ax) is fig
    assert _lines(ax) == 16


def test_figure_face_puts_three_panels_side_by_side(tmp_path):
    bg = _cylinder(13, 9)
    grid = ng.generate(bg, (7, 5), space="centripetal")
    fig = plot.figure_face(bg, "centripetal", grid, tmp_path / "face.png", title="face 0")
    assert [ax.name for ax in fig.axes] == ["3d", "rectilinear", "3d"]
    assert "CPS" in fig.axes[1].get_title()
    assert (tmp_path / "face.png").read_bytes()[:8] == PNG_MAGIC


def test_plot_case_has_background_then_space_over_grid(tmp_path):
    bg = _plane()
    grids = {s: ng.generate(bg, (5, 5), space=s) for s in ("uniform", "arclength")}
    fig = plot.plot_case(bg, grids, tmp_path / "case.png")
    titles = [ax.get_title() for ax in fig.axes]
    assert titles == [
        "background grid, 9 \u00d7 7",
        "uniform\nparameter space (UPS)",
        "CFD grid in the UPS",
        "arc-length\nparameter space (APS)",
        "CFD grid in the APS",
    ]
    assert (tmp_path / "case.png").is_file()


@pytest.mark.parametrize(
    "call, match",
    [
        (lambda bg: plot.plot_background(bg, view="top"), "view='top'"),
        (lambda bg: plot.plot_background(bg, view=(1.0,)), "two angles"),
        (lambda bg: plot.plot_background(np.zeros((3, 3))), "shape"),
        (lambda bg: plot.plot_parameter_space(np.zeros((3, 3)), np.zeros((3, 4))), "one shape"),
        (lambda bg: plot.figure_face(bg, "chord", bg.points), "space='chord'"),
        (lambda bg: plot.plot_case(bg, {}), "non-empty"),
        (lambda bg: plot.plot_case(bg, {"nope": bg.points}), "space='nope'"),
    ],
)
def test_bad_input_raises_a_nurbsgrid_error(call, match):
    with pytest.raises(ng.GridError, match=match):
        call(_plane())


def test_a_3d_view_on_a_2d_axes_is_refused():
    from matplotlib.figure import Figure

    ax = Figure().add_subplot()
    with pytest.raises(ng.InputError, match="3-D axes"):
        plot.plot_background(_cylinder(), ax)


def test_save_refuses_an_unknown_extension_and_leaves_no_file(tmp_path):
    with pytest.raises(ng.InputError, match=r"picture format.*\.png"):
        plot.plot_background(_plane(), path=tmp_path / "bg.xyz")
    assert list(tmp_path.iterdir()) == []


def test_save_into_a_missing_directory_is_a_format_error(tmp_path):
    with pytest.raises(ng.FormatError, match="cannot write"):
        plot.plot_background(_plane(), path=tmp_path / "missing" / "bg.png")


@pytest.mark.parametrize("ext", ["png", "pdf", "svg"])
def test_save_writes_the_extension_s_format(tmp_path, ext):
    path = tmp_path / f"bg.{ext}"
    plot.plot_background(_plane(), path=path)
    assert path.stat().st_size > 500
    assert [p.name for p in tmp_path.iterdir()] == [path.name]


def test_dense_grids_are_thinned_to_max_lines_and_the_title_says_so():
    x, y = np.meshgrid(np.linspace(0, 1, 201), np.linspace(0, 1, 51), indexing="ij")
    points = np.stack([x, y, np.zeros_like(x)], axis=-1)
    ax = plot.plot_background(points, max_lines=100, title="bg").axes[0]
    segments = ax.collections[0].get_segments()
    # every 3rd line of 201 (0, 3, ..., 198, and 200) and of 51 (0, 3, ..., 48, and 50)
    assert len(segments) == (67 + 1) + (17 + 1)
    assert ax.get_title() == "bg\n(every 3rd line)"
    assert all(len(s) in (201, 51) for s in segments)  # whole lines, every point
    ax = plot.plot_background(points, max_lines=None).axes[0]
    assert _lines(ax) == 201 + 51 and ax.get_title() == ""


def test_auto_view_looks_at_a_surface_from_its_normal_side():
    x, y = np.meshgrid(np.linspace(0, 2, 9), np.linspace(0, 1, 7), indexing="ij")
    bump = np.stack([x, y, 0.1 * np.sin(np.pi * x / 2) * np.sin(np.pi * y)], axis=-1)
    ax = plot.plot_background(bump).axes[0]
    assert ax.name == "3d"
    assert ax.elev == pytest.approx(65.0, abs=5.0)  # from above (normal +z), tilted
    ax = plot.plot_background(bump[:, ::-1]).axes[0]  # the same surface, normal -z
    assert ax.elev == pytest.approx(-65.0, abs=5.0)


def _wing_like(ni=101, nj=101):
    """A swept, slightly cambered panel: long in y, thin in z (as models/wing.step)."""
    s, t = np.meshgrid(np.linspace(0, 1, ni), np.linspace(0, 1, nj), indexing="ij")
    x = (1 - 0.4 * t) * 4.0 * s + 3.0 * t
    return np.stack([x, 10.0 * t, 0.3 * np.sin(np.pi * s)], axis=-1)


def test_3d_panels_have_axes_labelled_with_the_unit_and_no_ticks_on_a_thin_axis():
    bg = ng.BackgroundGrid(_wing_like())
    grid = ng.generate(bg, (21, 17))
    fig = plot.figure_face(bg, "arclength", grid, unit="mm")
    for ax in (fig.axes[0], fig.axes[2]):
        assert ax.name == "3d"
        assert (ax.get_xlabel(), ax.get_ylabel()) == ("x (mm)", "y (mm)")
        assert len(ax.get_xticks()) >= 2 and len(ax.get_yticks()) >= 2
        assert list(ax.get_zticks()) == [] and ax.get_zlabel() == ""  # 0.3 of 10: no room
    ax = plot.plot_grid(grid, unit=None).axes[0]
    assert ax.get_xlabel() == "x"
    ax = plot.plot_background(_plane(), unit="ft").axes[0]  # a planar view has them too
    assert (ax.get_xlabel(), ax.get_ylabel()) == ("x (ft)", "y (ft)")


def test_an_axis_with_ticks_but_no_room_for_its_label_gets_the_unit_under_the_panel():
    s, t = np.meshgrid(np.linspace(0, 1, 21), np.linspace(0, 1, 11), indexing="ij")
    body = np.stack([80.0 * s, 1.5 * np.cos(np.pi * t), 1.5 * np.sin(np.pi * t) * np.sin(np.pi * s)], -1)
    ax = plot.plot_background(body, unit="m").axes[0]
    assert len(ax.get_xticks()) >= 2 and ax.get_xlabel() == ""
    assert [t.get_text() for t in ax.texts] == ["ticks: x in m"]


def test_the_parameter_space_has_a_legend_when_a_cfd_grid_is_drawn_over_it():
    bg = _plane()
    U, V = ng.parameterize(bg.points, "arclength")
    ax = plot.plot_parameter_space(U, V).axes[0]
    assert ax.get_legend() is None
    grid = ng.generate(bg, (5, 4))
    ax = plot.plot_parameter_space(U, V, uv=grid.uv).axes[0]
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert labels == ["background grid, 9 \u00d7 7", "CFD grid, 5 \u00d7 4"]


def test_the_space_is_spelled_out_and_dense_background_lines_are_thinned_for_reading():
    bg = ng.BackgroundGrid(_wing_like(101, 101))
    grid = ng.generate(bg, (41, 31))
    fig = plot.figure_face(bg, "arclength", grid)
    _boxes(fig)  # drawn: the 3-D panels' lines are projected
    assert fig.axes[1].get_title() == "arc-length parameter space (APS)"
    # the background: every 4th of 101 lines (0, 4, ..., 100), at most BACKGROUND_LINES a family
    assert _lines(fig.axes[0]) == 26 + 26 and 26 <= plot.BACKGROUND_LINES
    assert "every 4th line" in fig.axes[0].get_title()
    background, cfd = fig.axes[1].collections
    assert len(background.get_segments()) == 26 + 26
    assert len(cfd.get_segments()) == 41 + 31  # the CFD grid whole
    assert "every 4th line" in fig.axes[1].get_legend().get_texts()[0].get_text()
    assert _lines(fig.axes[2]) == 41 + 31
    assert [plot.NAMES[s] for s in ("uniform", "centripetal", "foley")] == [
        "uniform parameter space (UPS)",
        "centripetal parameter space (CPS)",
        "Foley parameter space (FPS)",
    ]


def _boxes(fig):
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    renderer = FigureCanvasAgg(fig).get_renderer()
    fig.draw(renderer)  # the layout as it is saved
    texts = [fig._suptitle] + [ax.title for ax in fig.axes]
    texts += [t for ax in fig.axes if ax.get_legend() for t in ax.get_legend().get_texts()]
    return [(t.get_text(), t.get_window_extent(renderer)) for t in texts if t is not None and t.get_text()]


@pytest.mark.parametrize("layout", ["face", "case"])
def test_titles_and_legend_do_not_overlap_each_other_or_leave_the_picture(layout):
    bg = ng.BackgroundGrid(_wing_like(101, 101))
    if layout == "face":
        fig = plot.figure_face(bg, "centripetal", ng.generate(bg, (21, 17), space="centripetal"),
                               title="wing_like.step, face 0 (wing_upper_left_outboard)", unit="mm")  # fmt: skip
    else:
        grids = {s: ng.generate(bg, (11, 9), space=s) for s in ("uniform", "arclength", "centripetal", "foley")}
        fig = plot.plot_case(bg, grids, title="a case with a long title over every panel", unit="mm")
    boxes = _boxes(fig)
    assert len(boxes) >= 4
    page = fig.bbox
    for k, (text, box) in enumerate(boxes):
        assert page.x0 <= box.x0 and box.x1 <= page.x1 and page.y0 <= box.y0 and box.y1 <= page.y1, text
        for other, box2 in boxes[k + 1 :]:
            assert not box.overlaps(box2), (text, other)


def test_a_unit_that_is_not_a_string_is_refused():
    with pytest.raises(ng.InputError, match="unit must be a string"):
        plot.plot_background(_plane(), unit=1000)
