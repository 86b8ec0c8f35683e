"""Figures: the shape's frame, a camera that never clips, marks outside the map, and a grid of a bent TOSCA shape
whose PNG keeps a margin around the shape in every panel (polyscope's EGL backend; skipped without EGL)."""

from __future__ import annotations

import numpy as np
import pytest

from gisif.app.camera import VIEWS
from gisif.app.figures import (MARGIN, MIN_PANEL_EMS, camera_axes, cielab, compose, facing, fit_camera,
                               mark_colour, panel_boxes, picture_size, project)
from gisif.shapes.io import read_shape
from gisif.synthetic import star

from .conftest import needs_viewer, shared_file

#: Bent TOSCA poses (../shared/data/README.md: "cats and david in strongly bent poses are the hard cases").
BENT = ("tosca_cat4", "tosca_cat6", "tosca_david10", "tosca_david11")


def bent(name: str) -> np.ndarray:
    from gisif.app.viewer import shape_frame

    return shape_frame(read_shape(shared_file(f"meshes/{name}.off")).V, "z")  # TOSCA is z-up


@pytest.mark.parametrize("name", BENT)
@pytest.mark.parametrize("view", list(VIEWS))
def test_every_vertex_projects_inside_the_margin(name, view):
    V = bent(name)
    for aspect in (0.5, 1.0, 2.0):
        x, y = project(V, *fit_camera(V, view, aspect), aspect)
        reach = np.maximum(np.abs(x), np.abs(y)).max()
        assert reach <= 1 - MARGIN + 1e-9
        assert max(np.abs(x).max(), np.abs(y).max()) >= (1 - MARGIN) * (1 - 1e-6)  # tight on one side
        assert abs(x.max() + x.min()) < 1e-3 and abs(y.max() + y.min()) < 1e-3  # centred


@pytest.mark.parametrize("name", BENT)
def test_the_picture_has_the_shapes_aspect(name):
    V = bent(name)
    for view in VIEWS:
        width, height = picture_size(V, view, (800, 600))
        assert (width == 800 and height <= 600) or (height == 600 and width <= 800)
        x, y = project(V, *fit_camera(V, view, width / height), width / height)
        pixel = 2 / min(width, height)  # the picture's size is rounded to whole pixels
        assert np.abs(x).max() == pytest.approx(1 - MARGIN, abs=pixel)  # the shape touches the margin on all sides
        assert np.abs(y).max() == pytest.approx(1 - MARGIN, abs=pixel)


def test_the_camera_axes_are_orthonormal_and_right_handed():
    for view in VIEWS:
        look, right, up = camera_axes(view)
        frame = np.array([right, up, -look])
        assert np.allclose(frame @ frame.T, np.eye(3)) and np.linalg.det(frame) == pytest.approx(1.0)


def test_facing_is_a_rotation_that_turns_the_broadest_side_to_the_front():
    rng = np.random.default_rng(3)
    V = rng.normal(size=(2000, 3)) * [2.0, 3.0, 0.4]  # thin along z
    angle = 0.7
    turn = np.array([[np.cos(angle), 0, np.sin(angle)], [0, 1, 0], [-np.sin(angle), 0, np.cos(angle)]])
    W = V @ turn.T  # the same cloud turned about the up axis
    R = facing(W)
    assert np.linalg.det(R) == pytest.approx(1.0) and np.allclose(R @ R.T, np.eye(3))
    spread = (W @ R.T).std(axis=0)
    assert spread[2] == pytest.approx(0.4, rel=0.1) and spread[0] == pytest.approx(2.0, rel=0.1)
    assert np.allclose(facing(W[rng.permutation(len(W))]), R)  # the vertex order does not matter


def test_an_exactly_symmetric_shape_keeps_the_files_axes():
    box = np.stack(np.meshgrid([-1.0, 1.0], [-2.0, 2.0], [-1.0, 1.0]), -1).reshape(-1, 3)
    assert np.array_equal(facing(box), np.eye(3))


@needs_viewer
@pytest.mark.parametrize("cmap", ["viridis", "magma", "jet", "gray", "tab20", "cividis"])
def test_marks_are_far_from_every_colour_of_the_map(cmap):
    import matplotlib

    samples = cielab(matplotlib.colormaps[cmap](np.linspace(0, 1, 256))[:, :3])
    gap = np.linalg.norm(samples - cielab(mark_colour(cmap)), axis=1).min()
    assert gap > 25  # ΔE: clearly another colour (2.3 is a just-noticeable difference)


def foreground_box(image: np.ndarray) -> tuple[int, int, int, int]:
    """Rows and columns (first, last) of the pixels that differ from the corner's (background) colour."""
    rgb = image[..., :3]
    rows, cols = np.nonzero(np.abs(rgb - rgb[0, 0]).max(axis=2) > 0.02)
    return rows.min(), rows.max(), cols.min(), cols.max()


@needs_viewer
@pytest.mark.parametrize("name", ["tosca_cat6", "tosca_david10"])
def test_a_grid_of_a_bent_shape_keeps_a_margin_in_every_panel(name, tmp_path):
    import matplotlib.pyplot as plt

    from gisif.analysis.pipeline import analyze
    from gisif.app.fields import named_field
    from gisif.app.viewer import RenderError, panels

    a = analyze(read_shape(shared_file(f"meshes/{name}.off")), k=20)
    fields = [named_field(a, name) for name in ("gisif:1", "gisif:2")] + [named_field(a, "sfd", 100)]
    try:
        images = panels(a.shape, fields, "front", (300, 300), "viridis", a.orbit(100).ids, up="z")
    except RenderError as exc:
        pytest.skip(str(exc))
    fig = compose(images, fields, points=10.0)
    fig.savefig(tmp_path / "grid.png")
    plt.close(fig)
    png = plt.imread(tmp_path / "grid.png")
    for left, top, width, height in panel_boxes(images, fields, points=10.0):
        picture = png[top:top + height, left:left + width]
        first_row, last_row, first_col, last_col = foreground_box(picture)
        margins = (first_row, height - 1 - last_row, first_col, width - 1 - last_col)
        assert min(margins) >= 2, margins  # nothing touches the edge: no vertex is clipped
        fill = max((last_row - first_row) / height, (last_col - first_col) / width)
        assert fill > 0.8  # and the shape fills the panel up to the margin
    boxes = panel_boxes(images, fields, points=10.0)
    assert png.shape[1] > sum(box[2] for box in boxes) and png.shape[0] > boxes[0][3]  # titles and colour bars


@needs_viewer
def test_render_command_writes_one_figure_with_colour_bars(tmp_path, capsys):
    import matplotlib.pyplot as plt

    from gisif.app.cli import main

    shape = tmp_path / "star.off"
    from gisif.shapes.io import write_mesh

    write_mesh(shape, star(1).shape)
    status = main(["render", str(shape), "--field", "gisif:1", "--field", "labels:3", "--k", "20", "--width", "200",
                   "--height", "200", "--out", str(tmp_path / "s.png")])
    if status == 2 and "EGL" in capsys.readouterr().err:
        pytest.skip("no EGL")
    assert status == 0
    image = plt.imread(tmp_path / "s.png")
    em = 100 / 72 * 8.0  # the smallest text size (font_points)
    assert image.shape[1] >= 2 * MIN_PANEL_EMS * em  # two panels, each at least MIN_PANEL_EMS wide
