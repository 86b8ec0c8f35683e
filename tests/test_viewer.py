"""Headless rendering (polyscope EGL) and the viewer's state logic, without a GUI event loop."""

import numpy as np
import pytest

from gisif.analysis.pipeline import analyze
from gisif.app.cli import main
from gisif.app.fields import colors, field_names, named_field
from gisif.errors import ParameterError
from gisif.synthetic import creature, star

from .conftest import SYNTHETIC, needs_viewer

pytestmark = needs_viewer


@pytest.fixture(scope="module")
def star_result():
    return analyze(star(2).shape)


def egl_panels(*args, **kwargs):
    from gisif.app.viewer import RenderError, panels

    try:
        return panels(*args, **kwargs)
    except RenderError as exc:  # a machine without EGL
        pytest.skip(str(exc))


def test_render_size_foreground_and_field_colours(star_result):
    images = {}
    for name in ("gisif:1", "gisif:5"):
        (image,) = egl_panels(star_result.shape, [named_field(star_result, name)], size=(320, 240))
        images[name] = image[..., :3]
        height, width = images[name].shape[:2]
        assert (width == 320 and height <= 240) or (height == 240 and width <= 320)  # the shape's aspect, within
    image = images["gisif:1"]
    foreground = (image < 0.97).any(axis=2)
    assert 0.05 < foreground.mean() < 0.95  # the shape fills part of the frame, the rest is background
    assert image[foreground].std(axis=0).max() > 0.1  # colours vary over the shape
    assert np.abs(images["gisif:1"] - images["gisif:5"]).mean() > 0.01  # another field, another picture


def test_render_command_grid_with_colour_bars(tmp_path, capsys, monkeypatch):
    import matplotlib.pyplot as plt

    monkeypatch.chdir(tmp_path)
    out = tmp_path / "grid.png"
    status = main(["render", str(SYNTHETIC / "star.off"), "--field", "gisif:1", "--field", "sfd", "--source", "100",
                   "--grid", "--colorbar", "--width", "300", "--height", "300", "--out", str(out)])
    if status == 2 and "EGL" in capsys.readouterr().err:
        pytest.skip("no EGL")
    assert status == 0
    assert plt.imread(out).shape[1] > 2 * 200  # two panels side by side
    assert sorted(p.name for p in tmp_path.iterdir()) == ["grid.png"]  # no imgui.ini or .polyscope.ini


def test_render_titles_given_or_none(tmp_path, capsys):
    """Issue 38: ``--title`` replaces a panel's title, ``--no-title`` leaves the room for titles out; default titles
    are in words."""
    import matplotlib.pyplot as plt

    heights, summaries = {}, {}
    for how in ([], ["--title", "First GISIF"], ["--no-title"]):
        out = tmp_path / f"{len(how)}{how[-1:] == ['--no-title']}.png"
        status = main(["render", str(SYNTHETIC / "star.off"), "--k", "30", "--field", "gisif:1", *how, "--width",
                       "300", "--height", "300", "--out", str(out), "--json"])
        captured = capsys.readouterr()
        if status == 2 and "EGL" in captured.err:
            pytest.skip("no EGL")
        assert status == 0, captured.err
        heights[tuple(how)] = plt.imread(out).shape[0]
        summaries[tuple(how)] = captured.out
    assert '"GISIF 1 (' in summaries[()] and '"First GISIF"' in summaries[("--title", "First GISIF")]
    assert heights[("--no-title",)] < heights[("--title", "First GISIF")] <= heights[()]
    status = main(["render", str(SYNTHETIC / "star.off"), "--field", "gisif:1", "--field", "x", "--title", "one",
                   "--out", str(tmp_path / "x.png")])
    assert status == 2 and "one title per panel" in capsys.readouterr().err


def test_render_a_mirror_map_and_a_symmetry_as_colour_transfers(tmp_path, capsys):
    """Issue 38: ``render --map`` draws a field beside the same field pulled back through each map; on the bird's
    exact mirror the pulled-back y coordinate is −y, so the second panel shows the first one's colours swapped."""
    import matplotlib.pyplot as plt

    from gisif.app.fields import pulled_back, read_maps
    from gisif.shapes.io import read_shape, read_symmetry

    bird = SYNTHETIC / "bird.off"
    assert main(["mirror", str(bird), "--k", "40", "--refine-k", "60", "--out", str(tmp_path / "m.npz"), "--quiet",
                 "--no-cache"]) == 0
    shape = read_shape(bird)
    ((T, what),) = read_maps(tmp_path / "m.npz", shape.n_vertices)
    y = named_field(analyze(shape, k=20), "y")
    exact = read_symmetry(str(bird) + ".symmetry.npz", shape.n_vertices)["perms"][1]
    assert what == "the mirror map" and np.mean(T == exact) > 0.95
    assert np.abs(pulled_back(y, exact, what).values + y.values).max() < 1e-9 * np.abs(y.values).max()
    out = tmp_path / "mirror.png"
    status = main(["render", str(bird), "--k", "20", "--field", "y", "--map", str(tmp_path / "m.npz"), "--view", "top",
                   "--width", "300", "--height", "300", "--out", str(out), "--json"])
    captured = capsys.readouterr()
    if status == 2 and "EGL" in captured.err:
        pytest.skip("no EGL")
    assert status == 0, captured.err
    assert '"y through the mirror map"' in captured.out
    image = plt.imread(out)[..., :3]
    left, right = image[:, : image.shape[1] // 2], image[:, image.shape[1] // 2:]
    shape_pixels = [(half < 0.97).any(axis=2) for half in (left, right)]
    assert all(0.05 < mask.mean() < 0.9 for mask in shape_pixels)  # framed: the shape and a margin in each panel
    assert np.abs(left.mean(axis=(0, 1)) - right.mean(axis=(0, 1))).max() > 0.02  # the colours moved
    star = SYNTHETIC / "star.off"
    assert main(["symmetries", str(star), "--k", "40", "--out", str(tmp_path / "s.npz"), "--quiet", "--no-cache"]) == 0
    assert main(["render", str(star), "--k", "20", "--field", "x", "--map", str(tmp_path / "s.npz"), "--element", "1",
                 "--width", "200", "--height", "200", "--out", str(tmp_path / "s.png")]) == 0
    assert plt.imread(tmp_path / "s.png").shape[1] > 2 * 150  # the field and its transfer through element 1


def test_rendered_surface_colours_stay_on_the_colour_bar(star_result):
    """Issue 38: under a lit material a surface's colours were not on the bar; with the mild light 98% of the star's
    surface pixels lie within CIE76 ΔE 10 of a colour of the bar (measured: scripts/checks/check_shading.py)."""
    import matplotlib

    from gisif.app.figures import cielab

    (image,) = egl_panels(star_result.shape, [named_field(star_result, "gisif:1")], size=(300, 300))
    image = image[..., :3]
    surface = (image < 0.97).any(axis=2)
    bar = cielab(matplotlib.colormaps["viridis"](np.linspace(0, 1, 64))[:, :3])
    distance = np.sqrt(((cielab(image[surface])[:, None] - bar[None]) ** 2).sum(-1)).min(axis=1)
    assert np.mean(distance < 10) > 0.8


def test_fields_and_colours(star_result):
    names = field_names(star_result)
    assert "gisif:0" in names and "sfe:14" in names and "labels:6" in names
    for name in ("hks:0", "wks:99", "labels:4", "x", "sfe:3"):
        f = named_field(star_result, name)
        assert f.values.shape == (star_result.shape.n_vertices,) and np.isfinite(f.values).all()
        assert colors(f).shape == (star_result.shape.n_vertices, 3)
    from gisif.errors import ParameterError

    for bad in ("gisif:999", "nope", "sfd", "hks:x"):
        with pytest.raises(ParameterError):
            named_field(star_result, bad)


def test_viewer_state_picking_regrouping_and_histogram(star_result):
    from gisif.app.viewer import ViewerState

    state = ViewerState(star_result)
    state.pick(100)
    state.pick(300, add=True)
    assert state.sources == [100, 300] and state.selected == "sfd"
    assert [len(o.ids) for o in state.orbits()] == [20, 20]
    assert state.orbits()[0] is state.orbits()[0]  # found once per pick, not on every frame
    assert state.current().label == "SFD from vertex 300"
    state.pick(5)
    assert state.sources == [5]
    spectrum = state.analysis.spectrum
    state.regroup(0.0, 5)
    assert state.analysis.spectrum is spectrum  # no new solve
    assert len(state.analysis.groups) > len(star_result.groups) and state.analysis.sfe.shape[1] == 5
    state.selected = "gisif:1"
    assert state.histogram().sum() == star_result.shape.n_vertices
    assert len(state.group_table()) == len(state.analysis.groups)
    state.regroup(0.0, 15, auto_eps=True, auto_select=True)
    assert state.analysis.spectrum is spectrum and state.analysis.params.eps == "auto"
    assert state.analysis.multiplicities.max() == 2 and "conf" in state.group_table()[1]
    assert ViewerState(state.analysis).auto_eps  # a result grouped automatically opens that way


def test_view_runs_a_frame_on_the_mock_backend(star_result, monkeypatch):
    import polyscope as ps

    import gisif.app.viewer as viewer

    def start(headless):
        if not ps.is_initialized():
            ps.init("openGL_mock")
        ps.remove_all_structures()

    frames = []
    monkeypatch.setattr(viewer, "_start", start)
    monkeypatch.setattr(ps, "show", lambda *a, **k: frames.append(ps.frame_tick()))
    viewer.view(star_result)
    assert frames and ps.has_surface_mesh("shape")
    ps.set_user_callback(None)


def test_viewer_saves_screenshot_and_fields(star_result, tmp_path):
    from gisif.app.viewer import RenderError, ViewerState, screenshot
    from gisif.shapes.io import read_ply_fields

    try:
        screenshot(star_result.shape, named_field(star_result, "gisif:1"), tmp_path / "warm.png", size=(200, 200))
    except RenderError as exc:
        pytest.skip(str(exc))
    png, ply = ViewerState(star_result).save(tmp_path)
    assert png.is_file() and "selected" in read_ply_fields(ply)


def test_viewer_computes_each_field_once(star_result, monkeypatch):
    import gisif.app.viewer as viewer

    calls = []
    real = viewer.named_field
    monkeypatch.setattr(viewer, "named_field", lambda *a, **k: calls.append(a[1]) or real(*a, **k))
    state = viewer.ViewerState(star_result)
    state.selected = "hks"
    state.current()
    state.current()
    assert calls == ["hks:50"]
    state.regroup(0.2, 10)
    state.current()
    assert calls == ["hks:50", "hks:50"]  # regrouping clears what depended on the groups


def test_viewer_symmetry_list_transfer_and_fixed_points():
    import gisif.app.viewer as viewer  # the panel's logic; polyscope itself is left to tests/test_viewer.py

    s = creature(1)
    state = viewer.ViewerState(analyze(s.shape, k=40))
    lines = state.symmetry_list()
    assert len(lines) == 2 and "reverses" in lines[1]
    state.select_symmetry(1)
    x = state.analysis.shape.V[:, 0]
    assert np.allclose(state.transferred().values, x[s.perms[1]])
    assert len(state.fixed_points()) == state.symmetries().fixed_points[1]
    with pytest.raises(ParameterError):
        state.select_symmetry(5)
