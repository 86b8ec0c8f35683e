"""Figures for papers: the shape's own frame, a camera that frames it without clipping, and the panel layout.

``gisif render`` (``gisif.app.viewer.render``) turns the shape into its frame (``shape_frame``: up from
``--up``, the broadest side towards the ``front`` camera), places a perspective camera that holds every
vertex inside the picture with a ``MARGIN`` (``fit_camera``), draws each field with polyscope, and lays the
panels out with a title, a labelled colour bar and orbit marks in a colour the map does not use
(``compose``, ``mark_colour``). Everything here is numpy and matplotlib; polyscope stays in ``viewer``.
"""

from __future__ import annotations

import numpy as np

from ..errors import ParameterError, named
from .camera import VIEWS

#: Vertical field of view of the headless camera, in degrees (narrow: little perspective distortion).
FOV_DEGREES = 30.0
#: Blank border around the shape, as a fraction of the picture's half width and half height.
MARGIN = 0.05
#: Most moves of the camera's target that centre the projected box (each one fits the distance again).
CENTRING_STEPS = 50
#: Colour map of continuous fields (perceptually uniform, readable in greyscale and by colour-blind readers).
DEFAULT_CMAP = "viridis"
#: Mark colours to choose from: the one perceptually farthest (CIELAB) from every colour of the field's map is used.
MARK_COLOURS = {"red": (0.9, 0.0, 0.0), "magenta": (0.9, 0.0, 0.9), "orange": (1.0, 0.5, 0.0),
                "cyan": (0.0, 0.9, 0.9), "blue": (0.0, 0.0, 1.0), "green": (0.0, 0.8, 0.0)}


def facing(V: np.ndarray) -> np.ndarray:
    """The rotation (3, 3) about +y that turns the shape's broadest side to +z.

    The horizontal (x, z) principal axis of least spread becomes +z, the camera direction of ``front``:
    a standing person's front or an animal's flank. Of its two directions the one nearer the file's +z
    (else +x) is kept, so a shape that already faces +z is not turned round. Where both horizontal
    spreads are equal (an exactly symmetric shape) any turn is as good and the file's axes are kept.

    Examples
    --------
    >>> V = np.stack(np.meshgrid([-0.1, 0.1], [-1.0, 1.0], [-2.0, 2.0]), -1).reshape(-1, 3)  # thin along x
    >>> R = facing(V)
    >>> (np.round(R @ [1.0, 0, 0], 6) + 0.0).tolist(), round(float(np.linalg.det(R)), 6)  # x turned to +z
    ([0.0, 0.0, 1.0], 1.0)
    """
    X = V[:, [0, 2]] - V[:, [0, 2]].mean(axis=0)
    values, vectors = np.linalg.eigh(X.T @ X)
    if values[1] - values[0] <= 1e-9 * values[1]:
        return np.eye(3)
    wx, wz = vectors[:, 0]
    if wz < -1e-9 or (abs(wz) <= 1e-9 and wx < 0):
        wx, wz = -wx, -wz
    return np.array([[wz, 0.0, -wx], [0.0, 1.0, 0.0], [wx, 0.0, wz]])  # rows: new x, y, z in the old frame


def camera_axes(view: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The camera's look direction, the picture's right and its up of ``view``: orthonormal, right-handed.

    Examples
    --------
    >>> [v.round(3).tolist() for v in camera_axes("iso")]
    [[-0.615, -0.492, -0.615], [0.707, 0.0, -0.707], [-0.348, 0.87, -0.348]]
    """
    if view not in VIEWS:
        raise ParameterError(f"{named('view')} = {view!r} is not one of {', '.join(VIEWS)}")
    look = -np.asarray(VIEWS[view], dtype=float) / np.linalg.norm(VIEWS[view])
    up = np.array([0.0, 0.0, -1.0]) if view == "top" else np.array([0.0, 1.0, 0.0])  # top: the front at the bottom
    right = np.cross(look, up)
    right /= np.linalg.norm(right)
    return look, right, np.cross(right, look)


def fit_camera(V: np.ndarray, view: str, aspect: float, fov_degrees: float = FOV_DEGREES,
               margin: float = MARGIN) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A perspective camera (position, look direction, up) that shows every vertex of ``V`` from ``view``.

    The target is moved until the shape's projected bounding box is centred, and the camera is then
    placed at the least distance at which every vertex projects inside a picture of ``aspect`` (width /
    height), ``margin`` (a fraction of its half width and height) from the edge.

    Examples
    --------
    >>> V = np.random.default_rng(1).normal(size=(300, 3)) * [3.0, 1.0, 0.5]
    >>> root, look, up = fit_camera(V, "front", aspect=2.0)
    >>> x, y = project(V, root, look, up, aspect=2.0)
    >>> bool(np.abs(x).max() <= 0.95 + 1e-12 and np.abs(y).max() <= 0.95 + 1e-12)
    True
    """
    look, right, up = camera_axes(view)
    half_y = (1.0 - margin) * np.tan(np.radians(fov_degrees) / 2)
    half_x = aspect * half_y
    target = (V.min(axis=0) + V.max(axis=0)) / 2
    for _ in range(CENTRING_STEPS):  # centre the projected box; the distance is fitted again after every move
        distance = _fitting_distance(V - target, look, right, up, half_x, half_y)
        x, y = project(V, target - distance * look, look, up, aspect, fov_degrees)
        offset = np.array([x.max() + x.min(), y.max() + y.min()]) / 2
        if np.abs(offset).max() < 1e-4:
            break
        target = target + distance / (1.0 - margin) * (right * half_x * offset[0] + up * half_y * offset[1])
    return target - _fitting_distance(V - target, look, right, up, half_x, half_y) * look, look, up


def picture_size(V: np.ndarray, view: str, size: tuple[int, int]) -> tuple[int, int]:
    """The largest picture within ``size`` (width, height) whose aspect is the shape's projected bounding box's
    (with its margins): the shape then touches the margin on all four sides.

    Examples
    --------
    >>> box = np.stack(np.meshgrid([-3.0, 3.0], [-1.0, 1.0], [-0.5, 0.5]), -1).reshape(-1, 3)
    >>> picture_size(box, "front", (800, 800)), picture_size(box, "side", (800, 800))
    ((800, 267), (400, 800))
    """
    aspect = 1.0
    for _ in range(CENTRING_STEPS):  # the camera's distance, hence the perspective, depends on the aspect
        x, y = project(V, *fit_camera(V, view, aspect), aspect)
        change = (x.max() - x.min()) / (y.max() - y.min())
        aspect *= change
        if abs(change - 1.0) < 1e-4:
            break
    width, height = size
    return (width, max(1, round(width / aspect))) if width / aspect <= height else (max(1, round(height * aspect)),
                                                                                  height)


def _fitting_distance(Q: np.ndarray, look, right, up, half_x: float, half_y: float) -> float:
    """The least distance behind the target at which every point ``Q`` (relative to the target) projects
    within ``half_x`` and ``half_y`` (tangents of the half angles), the nearest one in front of the camera
    by at least a tenth of the shape's size."""
    fits = np.max(np.maximum(np.abs(Q @ right) / half_x, np.abs(Q @ up) / half_y) - Q @ look)
    in_front = np.max(-Q @ look) + 0.1 * np.linalg.norm(Q.max(axis=0) - Q.min(axis=0))
    return float(max(fits, in_front))


def project(V: np.ndarray, root: np.ndarray, look: np.ndarray, up: np.ndarray, aspect: float,
            fov_degrees: float = FOV_DEGREES) -> tuple[np.ndarray, np.ndarray]:
    """Picture coordinates in [-1, 1] (x right, y up) of the points ``V`` seen by a perspective camera
    (``look`` and ``up`` orthonormal)."""
    right = np.cross(look, up)
    Q = V - root
    depth = Q @ look
    half_y = np.tan(np.radians(fov_degrees) / 2)
    return (Q @ right) / (depth * aspect * half_y), (Q @ up) / (depth * half_y)


def mark_colour(cmap: str, rank: int = 0) -> tuple[float, float, float]:
    """The colour of ``MARK_COLOURS`` perceptually farthest (CIE76 ΔE in CIELAB) from every colour of ``cmap``
    (``rank`` 1: the next farthest, for a second kind of mark).

    Examples
    --------
    >>> mark_colour("viridis"), mark_colour("jet")
    ((0.9, 0.0, 0.0), (0.9, 0.0, 0.9))
    """
    import matplotlib

    samples = cielab(matplotlib.colormaps[cmap](np.linspace(0, 1, 256))[:, :3])
    gaps = {name: float(np.min(np.linalg.norm(samples - cielab(rgb), axis=-1))) for name, rgb in MARK_COLOURS.items()}
    return MARK_COLOURS[sorted(gaps, key=gaps.get, reverse=True)[rank]]


def cielab(rgb) -> np.ndarray:
    """CIELAB (D65) coordinates of sRGB colours in [0, 1], (..., 3).

    Examples
    --------
    >>> np.round(cielab([[1.0, 1.0, 1.0], [0.0, 0.0, 0.0]]), 1).tolist()
    [[100.0, 0.0, 0.0], [0.0, 0.0, 0.0]]
    """
    rgb = np.asarray(rgb, dtype=float)
    linear = np.where(rgb <= 0.04045, rgb / 12.92, ((rgb + 0.055) / 1.055) ** 2.4)
    to_xyz = np.array([[0.4124, 0.3576, 0.1805], [0.2126, 0.7152, 0.0722], [0.0193, 0.1192, 0.9505]])
    xyz = linear @ to_xyz.T / to_xyz.sum(axis=1)  # relative to the D65 white point
    f = np.where(xyz > (6 / 29) ** 3, np.cbrt(xyz), xyz / (3 * (6 / 29) ** 2) + 4 / 29)
    return np.stack([116 * f[..., 1] - 16, 500 * (f[..., 0] - f[..., 1]), 200 * (f[..., 1] - f[..., 2])], axis=-1)


def font_points(panel_height: int, dpi: int) -> float:
    """Title and label size: 4% of a panel's height (legible wherever the figure is scaled to fit a column)."""
    return max(8.0, 0.04 * panel_height * 72 / dpi)


#: Narrowest panel, in ems of its text: room for a title line and a colour bar's three tick labels.
MIN_PANEL_EMS = 16


def compose(images: list, fields: list, cmap: str = DEFAULT_CMAP, colorbar: bool = True, points: float = 12.0,
            dpi: int = 100):
    """The figure of ``images`` side by side (one per field): its title above, a labelled colour bar below.

    Every colour bar shows its field's minimum, middle and maximum and is labelled with the field's quantity
    (and the power of ten its ticks leave out); categorical fields (segment labels) get none. The layout is
    fixed in pixels (``Layout``): the pictures keep their size (narrow ones are widened with background to
    ``MIN_PANEL_EMS``), titles wider than a panel wrap, ``points`` sets the text. Returns the matplotlib figure.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    layout = Layout(images[0].shape, [f.label for f in fields], points, dpi, colorbar)
    fig = plt.figure(figsize=(layout.width / dpi, layout.height / dpi), dpi=dpi)
    for i, (image, f) in enumerate(zip(images, fields)):
        ax = fig.add_axes(layout.fractions(layout.picture(i)))
        ax.imshow(_widened(image, layout.picture_size[0]), interpolation="none")
        ax.set_axis_off()
        ax.set_title(layout.titles[i], fontsize=points, pad=0.4 * points)
        if colorbar and not f.categorical:
            _colour_bar(fig, fig.add_axes(layout.fractions(layout.bar(i))), f, cmap, points)
    return fig


def _widened(image: np.ndarray, width: int) -> np.ndarray:
    """``image`` padded on both sides with its corner colour (the background) to ``width`` pixels."""
    extra = width - image.shape[1]
    if extra <= 0:
        return image
    pad = [(0, 0), (extra // 2, extra - extra // 2)] + [(0, 0)] * (image.ndim - 2)
    return np.concatenate([np.broadcast_to(image[:1, :1], (image.shape[0], pad[1][0]) + image.shape[2:]), image,
                           np.broadcast_to(image[:1, :1], (image.shape[0], pad[1][1]) + image.shape[2:])], axis=1)


class Layout:
    """Where each panel's title, picture and colour bar go, in pixels from the figure's top left corner."""

    def __init__(self, image_shape: tuple, titles: list[str], points: float, dpi: int, colorbar: bool):
        import textwrap

        em = dpi / 72 * points  # one em, in pixels
        height, width = image_shape[:2]
        width = max(width, round(MIN_PANEL_EMS * em))
        self.picture_size, self.panels = (width, height), len(titles)
        self.titles = ["\n".join(textwrap.wrap(t, max(8, int(width / (0.6 * em))))) for t in titles]
        lines = max((t.count("\n") + 1) if t else 0 for t in self.titles)  # no titles: no room for them
        self.gap, self.top = round(0.5 * em), round((1.25 * lines + 1.0) * em) if lines else round(0.5 * em)
        self.bar_height = round(0.9 * em) if colorbar else 0
        self.bottom = round(3.6 * em) if colorbar else round(0.5 * em)
        self.width = self.panels * width + (self.panels + 1) * self.gap
        self.height = self.top + height + self.bar_height + self.bottom

    def picture(self, i: int) -> tuple[int, int, int, int]:
        """(left, top, width, height) of panel ``i``'s picture."""
        width, height = self.picture_size
        return self.gap + i * (width + self.gap), self.top, width, height

    def bar(self, i: int) -> tuple[int, int, int, int]:
        left, top, width, height = self.picture(i)
        return left + width // 20, top + height + self.gap // 2, width - width // 10, self.bar_height

    def fractions(self, box: tuple[int, int, int, int]) -> list[float]:
        """``box`` as matplotlib's [left, bottom, width, height] fractions of the figure."""
        left, top, width, height = box
        return [left / self.width, 1 - (top + height) / self.height, width / self.width, height / self.height]


def panel_boxes(images: list, fields: list, colorbar: bool = True, points: float = 12.0,
                dpi: int = 100) -> list[tuple]:
    """(left, top, width, height) in pixels of each picture in the PNG that ``compose`` makes of ``images``."""
    layout = Layout(images[0].shape, [f.label for f in fields], points, dpi, colorbar)
    return [layout.picture(i) for i in range(len(images))]


def _colour_bar(fig, cax, f, cmap: str, points: float) -> None:
    """A horizontal colour bar of ``f`` in ``cax``: ticks at its minimum, middle and maximum, its quantity (with the
    power of ten the ticks leave out) below."""
    import matplotlib

    lo, hi = float(f.values.min()), float(f.values.max())
    hi = hi if hi > lo else lo + 1.0
    bar = fig.colorbar(matplotlib.cm.ScalarMappable(norm=matplotlib.colors.Normalize(lo, hi), cmap=cmap), cax=cax,
                       orientation="horizontal")
    exponent = int(np.floor(np.log10(max(abs(lo), abs(hi)))))
    exponent = exponent if not -2 <= exponent <= 3 else 0
    ticks = [lo, (lo + hi) / 2, hi]
    decimals = max(0, 2 - int(np.floor(np.log10((hi - lo) / 10.0**exponent))))  # three digits of the range
    bar.set_ticks(ticks, labels=[f"{v / 10.0**exponent:.{decimals}f}" for v in ticks])
    bar.ax.tick_params(labelsize=0.8 * points, length=0.3 * points)
    labels = bar.ax.get_xticklabels()
    labels[0].set_horizontalalignment("left")  # the end ticks' labels stay inside the bar's width
    labels[-1].set_horizontalalignment("right")
    power = f" (×10$^{{{exponent}}}$)" if exponent else ""
    bar.set_label(f"{f.quantity}{power}", fontsize=0.8 * points, labelpad=0.2 * points)
