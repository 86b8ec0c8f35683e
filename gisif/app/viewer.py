"""Polyscope: headless figures (``render``) and the interactive viewer (``view``).

Rendering uses polyscope's EGL backend (no window); the viewer opens a window.
The viewer's callback only draws widgets and calls the pure functions of
``ViewerState``, which the tests drive without a GUI event loop.
"""

from __future__ import annotations

import contextlib
import os
import sys
from dataclasses import dataclass, field as dataclass_field
from pathlib import Path

import numpy as np

from ..analysis.params import AUTO, PAPER_EPS, Params
from ..analysis.pipeline import regroup
from ..errors import GisifError, ParameterError, named
from ..invariants.descriptors import SCALES
from .camera import UPS
from .fields import Field, colors, field_names, gisif_label, named_field, pulled_back
from .figures import (DEFAULT_CMAP, FOV_DEGREES, compose, facing, fit_camera, font_points, mark_colour,
                      picture_size)

#: ImGui's ini file name: empty, so it neither reads nor writes one (the empty string lives as long as the process).
NO_FILE = ""

#: Fields the viewer computes only when they are first selected.
LAZY_FIELDS = ("agd", "mgd")


class RenderError(GisifError):
    """Headless rendering is not available (no EGL), or the viewer has no display."""


@contextlib.contextmanager
def _stdout_to_stderr():
    """Send what native code writes to file descriptor 1 (polyscope's ``[polyscope] EGL: ...`` lines) to stderr."""
    sys.stdout.flush()
    saved = os.dup(1)
    try:
        os.dup2(2, 1)
        yield
    finally:
        os.dup2(saved, 1)
        os.close(saved)


def check_display() -> None:
    """Raise ``RenderError`` where a window cannot open: Linux without ``$DISPLAY`` or ``$WAYLAND_DISPLAY``."""
    if sys.platform.startswith("linux") and not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        raise RenderError("the viewer needs a display and there is none ($DISPLAY is not set); "
                          "use 'gisif render' for a picture without one")


def up_axis(V: np.ndarray) -> tuple[int, float]:
    """The axis (0, 1, 2) and direction (+1 or -1) that points up for a shape standing on the ground.

    Of the coordinate axes closest to the shape's two longest principal axes, the one along which the vertices
    are most negatively skewed: limbs and feet hang below the bulk. A heuristic: it finds the up axis of
    40 of the 45 shared FAUST (y) and TOSCA (z) shapes; pass the axis where it does not.

    Examples
    --------
    >>> rng = np.random.default_rng(0)
    >>> body = rng.normal(size=(2000, 3)) * [0.5, 0.2, 1.0]
    >>> legs = rng.normal(size=(400, 3)) * [0.3, 0.1, 0.2] - [0, 0, 2.5]
    >>> up_axis(np.vstack([body, legs]))
    (2, 1.0)
    """
    X = V - V.mean(axis=0)
    _, vectors = np.linalg.eigh(X.T @ X)
    candidates = {int(np.argmax(np.abs(vectors[:, j]))) for j in (2, 1)}
    skew = {a: float(np.mean(X[:, a] ** 3) / max(np.mean(X[:, a] ** 2), 1e-300) ** 1.5) for a in candidates}
    axis = min(candidates, key=lambda a: skew[a])
    return axis, -1.0 if skew[axis] > 0 else 1.0


def upright(V: np.ndarray, up: str = "y") -> np.ndarray:
    """The vertices turned (a rotation) so that ``up`` (``x``, ``y``, ``z`` or ``auto``: ``up_axis``) points to +y.

    Examples
    --------
    >>> upright(np.array([[1.0, 2.0, 3.0]]), "z").tolist()
    [[2.0, 3.0, 1.0]]
    """
    if up not in UPS:
        raise ParameterError(f"{named('up')} = {up!r} is not one of {', '.join(UPS)}")
    axis, sign = up_axis(V) if up == "auto" else ("xyz".index(up), 1.0)
    turned = V[:, [(axis + 2) % 3, axis, (axis + 1) % 3]]  # a cyclic permutation: a rotation
    return turned * [sign, sign, 1.0]  # upside down: half a turn about z


def _start(headless: bool) -> None:
    import polyscope as ps
    import polyscope.imgui as psim

    if ps.is_initialized():
        ps.remove_all_structures()
        return
    ps.set_use_prefs_file(False)  # no .polyscope.ini (window size and position) in the working folder
    if headless:
        ps.set_allow_headless_backends(True)
        try:
            with _stdout_to_stderr():
                ps.init("openGL3_egl")
        except Exception as exc:  # polyscope raises plain RuntimeError without EGL
            raise RenderError(f"headless rendering needs EGL (libEGL and a GL driver such as Mesa): {exc}") from exc
    else:
        check_display()
        try:
            with _stdout_to_stderr():
                ps.init()
        except Exception as exc:
            raise RenderError(f"the viewer could not open a window: {str(exc).splitlines()[0]}") from exc
    psim.GetIO().IniFilename = NO_FILE  # ImGui's window layout stays out of the user's folder
    ps.set_ground_plane_mode("none")


def _register(shape, name: str = "shape"):
    import polyscope as ps

    if shape.F is None:
        return ps.register_point_cloud(name, shape.V, radius=0.004)
    return ps.register_surface_mesh(name, shape.V, shape.F, smooth_shade=True)


def shape_frame(V: np.ndarray, up: str = "y") -> np.ndarray:
    """The vertices in the shape's own frame: ``up`` (``upright``) to +y, then its broadest side to +z (``facing``).

    The frame of ``gisif render``'s views: ``front`` looks at the broadest side, ``side`` from 90° about the up
    axis, ``top`` from above (``gisif.app.figures.VIEWS``). Both turns are rotations: the picture is never mirrored.
    """
    turned = upright(V, up)
    return turned @ facing(turned).T


#: How much of a picture's lightness comes from the lighting: the field's flat colours are darkened by up to this
#: fraction where the surface turns from the light. Measured on the bundled star, creature, cup and octopus (GISIF 1,
#: viridis; scripts/checks/check_shading.py, docs/applications.md#pictures-and-the-viewer): polyscope's clay material
#: left 2–6% of the surface pixels within CIE76 ΔE 10 of a colour of the bar; this mild light leaves 96–99.6%, the
#: largest tried that keeps 90% on every shape (0.35 left 88% on the octopus).
LIGHT = 0.25
#: The colour of the shading pass (any grey: only its lightness is used).
SHADING_GREY = (0.7, 0.7, 0.7)


def screenshot(shape, f: Field, path: Path, view: str = "front", size=(800, 800), cmap: str = DEFAULT_CMAP,
               marks: np.ndarray | None = None) -> None:
    """Render one field headlessly to a PNG of ``size`` pixels, the whole shape in the picture (``fit_camera``).

    The field's colours are drawn flat and darkened by a mild light (``LIGHT``, from a second, lit pass in grey),
    so that a surface pixel's colour stays on the colour bar while the surface still shows its relief.
    ``marks`` are an orbit's vertex ids, its source first: the source is drawn as a larger sphere in the second
    farthest colour from ``cmap``, its images as spheres in the farthest (``mark_colour``), so that the two are told
    apart.
    """
    import matplotlib.pyplot as plt

    palette = "tab20" if f.categorical else cmap
    flat = _shot(shape, colors(f, cmap), view, size, marks, palette, "flat")
    lit = _shot(shape, np.tile(SHADING_GREY, (shape.n_vertices, 1)), view, size, marks, None, "clay")
    plt.imsave(path, np.clip(flat * (1 - LIGHT * (1 - _shading(lit))), 0, 1), format="png")


def _shading(lit: np.ndarray) -> np.ndarray:
    """(h, w, 1) lightness of the lit grey pass in [0, 1], 1 where the surface faces the light (the 95th percentile of
    the surface) and on the white background."""
    lightness = lit.mean(axis=2)
    surface = (lit < 0.97).any(axis=2)
    top = np.percentile(lightness[surface], 95) if surface.any() else 1.0
    return np.where(surface, np.clip(lightness / top, 0, 1), 1.0)[..., None]


def _shot(shape, vertex_colours: np.ndarray, view: str, size, marks, palette: str | None, material: str) -> np.ndarray:
    """One headless picture (h, w, 3) in [0, 1] of ``shape`` coloured ``vertex_colours`` in ``material``; the marks in
    ``palette``'s mark colours (None: in the shading grey)."""
    import polyscope as ps

    _start(headless=True)
    ps.set_window_size(*size)
    structure = _register(shape)
    structure.set_material(material)
    structure.add_color_quantity("field", vertex_colours, enabled=True)
    if marks is not None and len(marks):
        for name, ids, radius, rank in (("source", marks[:1], 0.02, 1), ("images", marks[1:], 0.012, 0)):
            if len(ids):
                points = ps.register_point_cloud(name, shape.V[ids], radius=radius)
                points.set_color(SHADING_GREY if palette is None else mark_colour(palette, rank))
                points.set_material(material)
    aspect = size[0] / size[1]
    root, look, up = fit_camera(shape.V, view, aspect)
    ps.set_view_camera_parameters(ps.CameraParameters(ps.CameraIntrinsics(fov_vertical_deg=FOV_DEGREES, aspect=aspect),
                                                      ps.CameraExtrinsics(root=root, look_dir=look, up_dir=up)))
    return np.asarray(ps.screenshot_to_buffer(transparent_bg=False), dtype=np.float64)[..., :3] / 255.0


def panels(shape, fields: list[Field], view: str = "front", size=(800, 800), cmap: str = DEFAULT_CMAP, marks=None,
           up: str = "y") -> list[np.ndarray]:
    """One picture (an RGB(A) array) per field, the shape in its frame (``shape_frame``) seen from ``view``.

    Each is the largest picture within ``size`` that has the aspect of the shape's projected bounding box
    (``picture_size``): the shape fills it up to the ``MARGIN``.
    ``marks`` (vertex ids) is one array for every panel or a list with one per panel.
    """
    import tempfile

    from matplotlib.image import imread

    from ..shapes.shape import Shape

    framed = Shape(shape_frame(shape.V, up), shape.F, shape.name)
    size = picture_size(framed.V, view, size)
    per_panel = marks if isinstance(marks, list) else [marks] * len(fields)
    images = []
    with tempfile.TemporaryDirectory() as folder:
        for i, (f, panel_marks) in enumerate(zip(fields, per_panel)):
            png = Path(folder) / f"{i}.png"
            screenshot(framed, f, png, view, size, cmap, panel_marks)
            images.append(imread(png))
    return images


def render(shape, fields: list[Field], out: Path, view: str = "front", size=(800, 800), cmap: str | None = None,
           colorbar: bool = True, marks=None, up: str = "y") -> Path:
    """Render fields side by side (one panel each) into the PNG ``out``: a title and a labelled colour bar each.

    The shape is seen in its own frame (``shape_frame``: ``up`` is the axis drawn upwards) from ``view``,
    every vertex inside the picture (``fit_camera``); continuous fields use ``cmap`` (``DEFAULT_CMAP``,
    viridis, by default), segment labels tab20. ``marks``: see ``panels``. Returns ``out``.
    """
    from ..files import staged

    cmap = cmap or DEFAULT_CMAP
    fig = compose(panels(shape, fields, view, size, cmap, marks, up), fields, cmap, colorbar, font_points(size[1], 100))
    try:
        with staged([out]) as (tmp,):
            fig.savefig(tmp, format="png")
    finally:
        import matplotlib.pyplot as plt

        plt.close(fig)
    return Path(out)


# -- interactive viewer -----------------------------------------------------------------------


@dataclass
class ViewerState:
    """What the side panel shows and changes; every change goes through a method (tested without a GUI).

    ``eps`` is the number in the ε field; with ``auto_eps`` the groups are decided automatically
    and the field keeps the last number (``PAPER_EPS`` at first).
    """

    analysis: object
    selected: str = "gisif:1"
    sources: list = dataclass_field(default_factory=list)
    eps: float = PAPER_EPS
    hks_index: int = SCALES // 2
    wks_index: int = SCALES // 2
    clusters: int = 6
    isolines: bool = False
    symmetry: int | None = None
    transfer: str = "x"
    computed: dict = dataclass_field(default_factory=dict, repr=False)
    found_orbits: list = dataclass_field(default_factory=list, repr=False)

    def __post_init__(self):
        if self.analysis.params.eps != AUTO:
            self.eps = self.analysis.params.eps

    @property
    def params(self) -> Params:
        return self.analysis.params

    @property
    def auto_eps(self) -> bool:
        return self.params.eps == AUTO

    @property
    def auto_select(self) -> bool:
        return self.params.select == AUTO

    @property
    def m(self) -> int:
        return self.params.m

    def names(self) -> list[str]:
        return field_names(self.analysis)

    def current(self) -> Field:
        """The selected field (SFD when a source is picked and 'sfd' is selected)."""
        name = self.selected
        name = {"hks": f"hks:{self.hks_index}", "wks": f"wks:{self.wks_index}",
                "labels": f"labels:{self.clusters}"}.get(name.split(":")[0], name)
        if name == "sfd":
            return named_field(self.analysis, name, self.sources[-1] if self.sources else None)
        if name not in self.computed:  # each field is computed once (AGD costs many geodesic solves)
            self.computed[name] = named_field(self.analysis, name)
        return self.computed[name]

    def pick(self, vertex: int, add: bool = False) -> None:
        """A click on ``vertex``: it becomes the source (shift-click adds it)."""
        self.sources = [*self.sources, int(vertex)] if add else [int(vertex)]
        self.selected = "sfd"
        self._find_orbits()

    def orbits(self) -> list:
        """The detected orbit of every source (found when the sources or the embedding change)."""
        return self.found_orbits

    def _find_orbits(self) -> None:
        self.found_orbits = [self.analysis.orbit(s) for s in self.sources]

    def regroup(self, eps: float, m: int, auto_eps: bool = False, auto_select: bool = False) -> None:
        """New ε (or automatic grouping), m and selection: regroup and rebuild GISIFs and SFE from the
        stored spectrum (no new solve)."""
        self.analysis = regroup(self.analysis, eps=AUTO if auto_eps else eps, m=m,
                                select=AUTO if auto_select else "first")
        self.eps = eps
        self.computed.clear()
        self._find_orbits()
        if self.selected.startswith("gisif:") and int(self.selected[6:]) >= len(self.analysis.groups):
            self.selected = "gisif:1"

    def symmetries(self):
        """The shape's symmetries (``gisif.symmetries``), computed when first asked for."""
        if "symmetries" not in self.computed:
            self.computed["symmetries"] = self.analysis.symmetries()
        return self.computed["symmetries"]

    def symmetry_list(self) -> list[str]:
        """One line per symmetry: index, order, orientation, fixed vertices, confidence; then the group's name."""
        found = self.symmetries()
        return [f"{e}: order {found.orders[e]}, {'reverses' if found.reverses[e] else 'keeps'} orientation, "
                f"{found.fixed_points[e]} fixed, conf {found.confidence[e]:.2f}" for e in range(found.order)]

    def select_symmetry(self, element: int) -> None:
        """Show symmetry ``element``: the field ``transfer`` carried through its map, and its fixed points."""
        if not 0 <= element < self.symmetries().order:
            raise ParameterError(f"element must be in 0..{self.symmetries().order - 1}, got {element}")
        self.symmetry = int(element)

    def transferred(self) -> Field:
        """The field ``transfer`` pulled back through the selected symmetry ``T``: ``f(T(x))`` at ``x``."""
        T = self.symmetries().maps[self.symmetry or 0]
        return pulled_back(named_field(self.analysis, self.transfer), T, f"symmetry {self.symmetry or 0}")

    def fixed_points(self) -> np.ndarray:
        """Vertices the selected symmetry maps within half a mean edge length of themselves."""
        from ..symmetry.maps.measures import fixed_vertices, half_edge

        T = self.symmetries().maps[self.symmetry or 0]
        return fixed_vertices(T, self.analysis.shape.V, half_edge(self.analysis.shape))

    def group_table(self) -> list[str]:
        """A line per group for the side panel: its title and, where grouping was automatic, its confidence."""
        evidence = self.analysis.evidence
        return [gisif_label(self.analysis, g) + (f" conf {evidence[g]['confidence']:.2f}"
                                                 if g < len(evidence) and "confidence" in evidence[g] else "")
                for g in range(len(self.analysis.groups))]

    def save(self, folder: Path) -> list[Path]:
        """Screenshot ``STEM_view.png`` and ``STEM_view.ply`` with the selected field, GISIFs and SFE."""
        import polyscope as ps

        from ..files import staged
        from ..analysis.field_files import write_fields_ply

        name = self.analysis.shape.name
        png, ply = Path(folder) / f"{name}_view.png", Path(folder) / f"{name}_view.ply"
        with staged([png, ply]) as (png_file, ply_file):
            ps.screenshot(str(png_file), transparent_bg=False)
            fields = {"selected": self.current().values, "gisif": self.analysis.gisifs, "sfe": self.analysis.sfe}
            write_fields_ply(ply_file, self.analysis.shape, fields, atomic=False)
        return [png, ply]

    def histogram(self, bins: int = 40) -> np.ndarray:
        """Counts of the selected field's values (the paper's Figure 4), float32 for ImGui."""
        return np.histogram(self.current().values, bins=bins)[0].astype(np.float32)


def view(analysis) -> None:
    """Open the interactive viewer on an analysis (needs a display)."""
    import polyscope as ps

    _start(headless=False)
    window = _Window(analysis)
    window.show_current()
    ps.set_user_callback(window.frame)
    ps.show()


class _Window:
    """The interactive viewer's polyscope structures and its control panel, drawn once per frame."""

    def __init__(self, analysis):
        self.analysis, self.state = analysis, ViewerState(analysis)
        self.structure = _register(analysis.shape)
        for name in self.state.names():
            if name in LAZY_FIELDS:  # computed when first selected
                continue
            f = named_field(analysis, name)
            if f.categorical:
                self.structure.add_scalar_quantity(name, f.values, datatype="categorical")
            else:
                self.structure.add_scalar_quantity(name, f.values, cmap=DEFAULT_CMAP, isolines_enabled=False)

    def show_current(self) -> None:
        """The selected field, and the orbit points of the picked sources."""
        import polyscope as ps

        state = self.state
        self.structure.add_scalar_quantity("selected", state.current().values, cmap=DEFAULT_CMAP, enabled=True,
                                           isolines_enabled=state.isolines)
        marks = np.concatenate([o.ids for o in state.orbits()]) if state.sources else np.array([], int)
        if len(marks):
            cloud = ps.register_point_cloud("orbit points", self.analysis.shape.V[marks], radius=0.01)
            cloud.set_color(mark_colour(DEFAULT_CMAP))
        elif ps.has_point_cloud("orbit points"):
            ps.remove_point_cloud("orbit points")

    def show_symmetry(self) -> None:
        """The selected field moved by the selected symmetry, and its fixed points."""
        import polyscope as ps

        self.structure.add_scalar_quantity("symmetry transfer", self.state.transferred().values, cmap=DEFAULT_CMAP,
                                           enabled=True)
        ps.register_point_cloud("fixed points", self.analysis.shape.V[self.state.fixed_points()],
                                radius=0.006).set_color((1.0, 1.0, 1.0))

    def frame(self) -> None:
        """One frame of the control panel (polyscope's user callback)."""
        self._pick()
        self._field_choice()
        self._regroup()
        self._sliders()
        self._tables()
        self._symmetries()
        self._save()

    def _pick(self) -> None:
        import polyscope as ps
        import polyscope.imgui as psim

        io = psim.GetIO()
        if io.MouseClicked[0] and not io.WantCaptureMouse:
            hit = ps.pick(screen_coords=io.MousePos)
            if hit.is_hit and hit.structure_name == "shape" and hit.element_type == "vertex":
                self.state.pick(hit.local_index, add=io.KeyShift)
                self.show_current()

    def _field_choice(self) -> None:
        import polyscope.imgui as psim

        names = self.state.names()
        changed, index = psim.Combo("field", names.index(self.state.selected) if self.state.selected in names else 0,
                                    names)
        if changed:
            self.state.selected = names[index]
            self.show_current()

    def _regroup(self) -> None:
        import polyscope.imgui as psim

        state = self.state
        changed_eps, eps = psim.InputFloat("eps (Weyl units)", state.eps)
        changed_auto, auto_eps = psim.Checkbox("automatic eps", state.auto_eps)
        changed_select, auto_select = psim.Checkbox("automatic GISIF selection", state.auto_select)
        changed_m, m = psim.SliderInt("m", state.m, 1, 40)
        if (psim.Button("regroup (no new solve)") or (changed_eps and eps > 0) or changed_m or changed_auto
                or changed_select):
            state.regroup(max(eps, 0.0), m, auto_eps, auto_select)
            self.show_current()

    def _sliders(self) -> None:
        import polyscope.imgui as psim

        state = self.state
        _, state.isolines = psim.Checkbox("isolines", state.isolines)
        changed_t, state.hks_index = psim.SliderInt("HKS time index", state.hks_index, 0, SCALES - 1)
        changed_e, state.wks_index = psim.SliderInt("WKS energy index", state.wks_index, 0, SCALES - 1)
        changed_k, state.clusters = psim.SliderInt("segments K", state.clusters, 2, 20)
        if changed_t or changed_e or changed_k:
            self.show_current()

    def _tables(self) -> None:
        import polyscope.imgui as psim

        psim.PlotHistogram("histogram", self.state.histogram())
        for orbit in self.state.orbits():
            psim.TextUnformatted(f"source {orbit.source}: " + ", ".join(
                f"{i} ({d:.2g})" for i, d in zip(orbit.ids.tolist(), orbit.sfd.tolist())))
        for line in self.state.group_table()[:40]:
            psim.TextUnformatted(line)

    def _symmetries(self) -> None:
        import polyscope.imgui as psim

        state = self.state
        if state.symmetry is None and psim.Button("find symmetries"):
            state.select_symmetry(0)
            self.show_symmetry()
        if state.symmetry is not None:
            psim.TextUnformatted(f"group {state.symmetries().name}")
            for e, line in enumerate(state.symmetry_list()):
                if psim.Selectable(line, e == state.symmetry)[0]:
                    state.select_symmetry(e)
                    self.show_symmetry()

    def _save(self) -> None:
        import polyscope.imgui as psim

        if psim.Button("save screenshot and fields"):
            for path in self.state.save(Path.cwd()):
                print(f"wrote {path}")
