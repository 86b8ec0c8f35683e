"""Named scalar fields of an analysis, as the viewer and the renderer show them.

Names: ``gisif:G`` (the GISIF of group G, the paper's f_{a,b}), ``sfe:J`` (SFE
component J), ``hks:T`` (HKS at the T-th of Sun et al.'s ``SCALES`` times), ``wks:E``
(WKS at the E-th of Aubry et al.'s ``SCALES`` energies), ``sfd`` (SFD from a source),
``labels:K`` (k-means segmentation into K parts; categorical), ``agd`` and
``mgd`` (geodesic baselines of Kim et al. 2010, heat method), and ``x``, ``y``,
``z`` (coordinates).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import ParameterError
from ..invariants.descriptors import SCALES, hks, hks_times, wks, wks_energies
from ..invariants.embedding import sfd


@dataclass(frozen=True)
class Field:
    """Values on the vertices, how to colour them, a label (a picture's title) and the quantity (its colour bar's)."""

    values: np.ndarray
    label: str
    categorical: bool = False
    quantity: str = "value"


#: Multiplicities in words, for titles.
MULTIPLICITY_WORDS = {1: "simple", 2: "double", 3: "triple"}


def gisif_label(analysis, g: int) -> str:
    """A title in words for the GISIF of group ``g``: ``GISIF 1 (λ = 7.90, simple)``, the multiplicity as a word up
    to three (``×9`` beyond); one short line, so that it does not wrap above a panel (the grouping's confidence is in
    ``gisif groups`` and the viewer's group list).

    Examples
    --------
    >>> from gisif.synthetic import sphere
    >>> from gisif.analysis.pipeline import analyze
    >>> gisif_label(analyze(sphere(2).shape, k=10, eps=0.1, select="first", m=2), 1)
    'GISIF 1 (λ = 2.00, triple)'
    """
    a, b = analysis.groups[g]
    values = analysis.group_values
    value = 0.0 if abs(values[g]) <= 1e-8 * np.abs(values).max() else values[g]  # λ₀ is 0 to the solver's accuracy
    return f"GISIF {g} (λ = {value:#.3g}, {MULTIPLICITY_WORDS.get(b - a, f'×{b - a}')})"


def field_names(analysis) -> list[str]:
    """Every field name available for ``analysis`` (without ``sfd``, which needs a source)."""
    return ([f"gisif:{g}" for g in range(len(analysis.groups))] +
            [f"sfe:{j}" for j in range(analysis.sfe.shape[1])] +
            [f"hks:{SCALES // 2}", f"wks:{SCALES // 2}", "labels:6", "agd", "mgd", "x", "y", "z"])


#: Field kinds with an index (``gisif:G``) and without (``sfd``).
INDEXED, PLAIN = ("gisif", "sfe", "hks", "wks", "labels"), ("sfd", "agd", "mgd", "x", "y", "z")


def check_field_name(name: str) -> str:
    """``name`` if it names a field kind as ``named_field`` takes it (an index where the kind has one), so that a
    typo is refused before the analysis; the index's range is checked by ``named_field``.

    Examples
    --------
    >>> check_field_name("gisif:1")
    'gisif:1'
    >>> check_field_name("gisf:1")
    Traceback (most recent call last):
    ...
    gisif.errors.ParameterError: unknown field 'gisf:1'; use gisif:G, sfe:J, hks:T, wks:E, labels:K, sfd, agd, mgd, \
x, y or z
    """
    kind, colon, index = name.partition(":")
    known = (kind in INDEXED and colon and index.lstrip("-").isdigit()) or (kind in PLAIN and not colon)
    if not known:
        raise ParameterError(f"unknown field '{name}'; use gisif:G, sfe:J, hks:T, wks:E, labels:K, sfd, agd, mgd, x, y "
                             "or z")
    return name


def named_field(analysis, name: str, source: int | None = None, seed: int = 0) -> Field:
    """The field called ``name`` (see the module docstring).

    Examples
    --------
    >>> from gisif.synthetic import star
    >>> from gisif.analysis.pipeline import analyze
    >>> a = analyze(star(1).shape, k=20, m=4)
    >>> named_field(a, "gisif:1").label
    'GISIF 1 (λ = 3.49, double)'
    """
    kind, _, index = name.partition(":")
    try:
        i = int(index) if index else None
    except ValueError:
        raise ParameterError(f"field '{name}': the part after ':' must be an integer") from None
    spectrum = analysis.spectrum
    if kind == "gisif" and i is not None and 0 <= i < len(analysis.groups):
        return Field(analysis.gisifs[:, i], gisif_label(analysis, i), quantity="GISIF value")
    if kind == "sfe" and i is not None and 0 <= i < analysis.sfe.shape[1]:
        return Field(analysis.sfe[:, i], f"SFE component {i}: {gisif_label(analysis, analysis.sfe_columns[i])}",
                     quantity="SFE component")
    if kind == "hks" and i is not None and 0 <= i < SCALES:
        t = hks_times(spectrum.eigenvalues)[i]
        return Field(hks(spectrum, np.array([t]))[:, 0], f"HKS at time {t:.3g}", quantity="HKS")
    if kind == "wks" and i is not None and 0 <= i < SCALES:
        energies, sigma = wks_energies(spectrum.eigenvalues)
        return Field(wks(spectrum, energies[i:i + 1], sigma)[:, 0], f"WKS at log energy {energies[i]:.3g}",
                     quantity="WKS")
    if kind == "labels" and i is not None and i >= 1:
        from ..symmetry.applications.segmentation import segment_analysis

        labels = segment_analysis(analysis.symmetry_input(), i, seed)
        return Field(labels.astype(float), f"{i} segments", categorical=True,
                     quantity="segment")
    if kind == "sfd" and i is None:
        if source is None or not 0 <= source < analysis.shape.n_vertices:
            raise ParameterError("field 'sfd' needs --source with a vertex id of the shape")
        return Field(sfd(analysis.sfe, source), f"SFD from vertex {source}", quantity="SFD")
    if kind in ("agd", "mgd") and i is None:
        from ..experiments.baselines import agd, mgd
        from ..shapes.geodesics import GeodesicDistances
        from ..symmetry.minima import neighbourhood_graph

        geodesics = GeodesicDistances(analysis.shape)
        average = agd(geodesics, spectrum.mass, samples=200, seed=seed)
        if kind == "agd":
            return Field(average, "AGD", quantity="AGD")
        return Field(mgd(geodesics, average, neighbourhood_graph(analysis.shape)), "MGD",
                     quantity="MGD")
    if kind in ("x", "y", "z") and i is None:
        return Field(analysis.shape.V[:, "xyz".index(kind)].copy(), kind, quantity=f"{kind} coordinate")
    raise ParameterError(f"unknown field '{name}'; use gisif:G (0..{len(analysis.groups) - 1}), "
                         f"sfe:J (0..{analysis.sfe.shape[1] - 1}), hks:T, wks:E (0..{SCALES - 1}), labels:K, sfd, agd, "
                         "mgd, x, y or z")


def pulled_back(f: Field, T: np.ndarray, what: str) -> Field:
    """``f`` carried through the vertex map ``T``: ``f(T(x))`` at every ``x``, titled ``… through WHAT``. Beside ``f``
    it shows the map as a colour transfer: where the map is right, each point takes its partner's colour.

    Examples
    --------
    >>> pulled_back(Field(np.array([0.0, 1.0, 2.0]), "x"), np.array([2, 1, 0]), "the mirror map").values.tolist()
    [2.0, 1.0, 0.0]
    """
    return Field(f.values[T], f"{f.label} through {what}", f.categorical, f.quantity)


def read_maps(path, n: int) -> list[tuple[np.ndarray, str]]:
    """The vertex maps of a ``gisif mirror`` npz (its refined map) or a ``gisif symmetries`` npz (every element), each
    with its name for a title; checked to be maps of ``n`` vertices (``ShapeFileError`` otherwise).

    Examples
    --------
    >>> import tempfile, pathlib
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "m.npz"
    >>> np.savez(path, raw=np.array([1, 0]), refined=np.array([1, 0]))
    >>> [(T.tolist(), name) for T, name in read_maps(path, 2)]
    [([1, 0], 'the mirror map')]
    """
    from ..errors import ShapeFileError
    from ..npz import npz_headers, read_npz

    headers = npz_headers(path)
    if "refined" in headers:
        maps, names = read_npz(path, {"refined": (n,)})["refined"][None], ["the mirror map"]
    elif "maps" in headers:
        maps = read_npz(path, {"maps": (None, n)})["maps"]
        names = [f"symmetry {e}" for e in range(len(maps))]
    else:
        raise ShapeFileError(f"{path}: neither a 'gisif mirror' npz (refined) nor a 'gisif symmetries' npz (maps)")
    if not np.issubdtype(maps.dtype, np.integer) or maps.size and (maps.min() < 0 or maps.max() >= n):
        raise ShapeFileError(f"{path}: its maps are not vertex ids of a {n}-vertex shape")
    return list(zip(maps.astype(np.int64), names))


def colors(f: Field, cmap: str = "viridis") -> np.ndarray:
    """(n, 3) RGB colours of a field through a matplotlib colour map (categorical fields: tab20)."""
    import matplotlib

    if f.categorical:
        return matplotlib.colormaps["tab20"](f.values.astype(int) % 20)[:, :3]
    lo, hi = float(f.values.min()), float(f.values.max())
    scaled = (f.values - lo) / (hi - lo) if hi > lo else np.zeros_like(f.values)
    try:
        return matplotlib.colormaps[cmap](scaled)[:, :3]
    except KeyError:
        raise ParameterError(f"unknown colour map '{cmap}'; use a matplotlib name such as viridis or magma") from None
