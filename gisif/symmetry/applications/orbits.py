"""Symmetry orbits: near-zero local minima of the symmetry-factored distance, with an automatic threshold, or on a
near symmetry the images under verified symmetry maps."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from ...array_checks import index_array, real_array
from ...checks import integer, number
from ...errors import ArgumentTypeError, ParameterError, named
from ...invariants.embedding import sfd
from ..inputs import SymmetryInput
from ..minima import is_exact, local_minima, orbit_threshold


@dataclass(frozen=True)
class Orbit:
    """The detected symmetry orbit of one source vertex.

    Attributes
    ----------
    source : int
    ids : (s,) int array, the orbit's vertices (the source first), by increasing SFD
    sfd : (s,) float array, their symmetry-factored distances to the source
    threshold : float, the SFD below which a local minimum counts as symmetric (``by == "maps"``: the orbit's largest)
    confidence : (s,) float array in [0, 1]: 1 − sfd / (SFD of the nearest minimum left out)
    by : str, ``"sfd"`` (minima below the threshold) or ``"maps"`` (images under verified symmetry maps)
    """

    source: int
    ids: np.ndarray
    sfd: np.ndarray
    threshold: float
    confidence: np.ndarray
    by: str = "sfd"

    def as_dict(self) -> dict:
        return {"source": self.source, "ids": self.ids.tolist(), "sfd": self.sfd.tolist(),
                "threshold": self.threshold, "confidence": self.confidence.tolist(), "by": self.by}


#: Minima closer to the source than this fraction of √area (Euclidean) belong to its own basin (as the raw mirror
#: map's radius); a mirror closer than this to its source is lost. Where it was chosen:
#: docs/experiments/implementation_choices.md.
SOURCE_BASIN = 0.1


def _checked_graph(graph, n: int) -> sp.csr_matrix:
    """``graph`` if it is an (n, n) sparse adjacency (``neighbourhood_graph``)."""
    if not sp.issparse(graph) or graph.shape != (n, n):
        raise ArgumentTypeError(f"{named('graph')} must be an ({n}, {n}) scipy.sparse adjacency, not "
                                f"{type(graph).__name__}"
                                f"{' of shape ' + str(graph.shape) if hasattr(graph, 'shape') else ''}; pass "
                                "gisif.neighbourhood_graph(shape)")
    return graph


def candidate_minima(distance: np.ndarray, graph: sp.csr_matrix, source: int, noise: float,
                     V: np.ndarray | None = None, basin: float = 0.0) -> np.ndarray:
    """The local minima of ``distance`` other than ``source`` and outside its basin, by increasing distance.

    With ``V`` and ``basin`` > 0, minima within ``basin`` (Euclidean) of the source are left
    out unless their distance is at the ``noise`` level (an exact copy is never the basin).
    """
    minima = local_minima(distance, graph)
    minima = minima[minima != source]
    if V is not None and basin > 0:
        far = np.linalg.norm(V[minima] - V[source], axis=1) > basin
        minima = minima[far | (distance[minima] <= noise)]
    return minima[np.argsort(distance[minima], kind="stable")]


def away_from(minima: np.ndarray, ids: np.ndarray, V: np.ndarray | None, basin: float) -> np.ndarray:
    """The ``minima`` farther than ``basin`` (Euclidean) from every vertex of ``ids`` (without ``V``: not in
    ``ids``)."""
    if V is None or basin <= 0:
        return minima[~np.isin(minima, ids)]
    gaps = np.linalg.norm(V[minima][:, None, :] - V[ids][None, :, :], axis=2)
    return minima[(gaps > basin).all(axis=1)]


def symmetry_orbit(embedding: np.ndarray, graph: sp.csr_matrix, source: int, noise: float | None = None,
                   candidates: int = 64, V: np.ndarray | None = None, basin: float = 0.0,
                   maps: np.ndarray | None = None) -> Orbit:
    """The symmetry orbit of ``source``: local minima of SFD(source, ·) below an automatic threshold, or, on a
    near symmetry, the source's images under verified symmetry maps.

    An exact symmetry shows in the SFD minima (``is_exact``); then the orbit is the minima
    below the threshold (``orbit_threshold``). Otherwise the SFE alone rarely singles out the
    mirror (the lowest minimum outside the basin is the mirror for about two thirds of the
    sources on the 45 shared FAUST/TOSCA shapes), so with ``maps`` it is ``mapped_orbit``.

    Parameters
    ----------
    embedding : (n, m) SFE
    graph : (n, n) adjacency (see ``neighbourhood_graph``)
    source : vertex id
    noise : float, optional
        Numerical noise level of SFD; by default ``1e-7`` times the SFE's scale.
    candidates : int
        Lowest local minima the threshold is chosen among.
    V : (n, 3) array, optional
        Vertex positions; with ``basin`` > 0 the minima within ``basin`` (Euclidean) of the source
        are left out unless their SFD is at the noise level (it is small all around the source).
    basin : float
        See ``V`` (``SOURCE_BASIN``·√area in ``gisif orbits`` and ``gisif evaluate``).
    maps : (s, n) int array, optional
        Vertex maps of symmetries verified otherwise (``gisif.symmetry.mirror.accepted_mirror``).

    Returns
    -------
    Orbit
        ``by``: ``"sfd"`` or ``"maps"``; each point's confidence is ``1 − sfd / s``, ``s`` the SFD of the
        lowest minimum left out (outside the basin of every orbit point).

    Examples
    --------
    >>> import gisif
    >>> from gisif.synthetic import star
    >>> s = star(2)
    >>> a = gisif.analyze(s.shape, k=60)
    >>> tip = int(np.argmax(s.shape.V[:, 0]))
    >>> len(symmetry_orbit(a.sfe, gisif.neighbourhood_graph(s.shape), tip).ids)  # the five arm tips
    5
    """
    embedding = real_array(embedding, "embedding", 2)
    graph = _checked_graph(graph, len(embedding))
    distance = sfd(embedding, source)
    noise = 1e-7 * float(np.sqrt((embedding**2).sum(axis=1)).mean()) if noise is None else number(
        noise, "noise", low=0, strict=True)
    candidates = integer(candidates, "candidates", low=1)
    basin = number(basin, "basin", low=0)
    if basin > 0:
        V = real_array(V, "V", 2, rows=len(embedding), columns=3)
    if maps is not None:
        maps = index_array(maps, "maps", 2, len(embedding))
        if maps.shape[1] != len(embedding):
            raise ParameterError(f"{named('maps')} has shape {maps.shape}; pass (s, {len(embedding)}) vertex "
                                 f"{named('maps')}")
    minima = candidate_minima(distance, graph, source, noise, V, basin)[:candidates]
    if maps is None or is_exact(distance[minima], noise):
        threshold = orbit_threshold(distance[minima], noise)
        ids = np.concatenate([[source], minima[distance[minima] <= threshold]]).astype(np.int64)
        left_out = minima[distance[minima] > threshold]
        by = "sfd"
    else:
        ids = mapped_orbit(source, maps, distance)
        threshold = float(distance[ids].max())
        left_out = away_from(minima, ids, V, basin)
        by = "maps"
    nearest_out = distance[left_out].min() if len(left_out) else np.inf
    confidence = np.clip(1.0 - distance[ids] / nearest_out, 0.0, 1.0)
    return Orbit(int(source), ids, distance[ids], threshold, confidence, by)


def mapped_orbit(source: int, maps: np.ndarray, distance: np.ndarray) -> np.ndarray:
    """``source`` and its other images under the vertex ``maps``, the images by increasing ``distance``.

    Examples
    --------
    >>> mapped_orbit(0, np.array([[2, 1, 0], [0, 1, 2]]), np.array([0.0, 1.0, 0.5])).tolist()
    [0, 2]
    """
    images = np.unique(np.asarray(maps)[:, source])
    images = images[images != source]
    return np.concatenate([[source], images[np.argsort(distance[images], kind="stable")]]).astype(np.int64)


def orbit_of(x: SymmetryInput, source: int, maps: np.ndarray | None = None) -> Orbit:
    """The orbit of ``source`` in ``x`` (a ``gisif.symmetry.inputs.SymmetryInput``) as ``gisif orbits``,
    ``gisif evaluate`` and ``gisif.Analysis.orbit`` find it: ``symmetry_orbit`` with the minima within
    ``SOURCE_BASIN``·√area of the source as its own basin, and ``maps`` the verified symmetry maps (such as
    an accepted mirror map, ``gisif.symmetry.mirror.accepted_mirror``).

    Examples
    --------
    >>> import gisif
    >>> from gisif.synthetic import star
    >>> s = star(2)
    >>> x = gisif.analyze(s.shape, k=60).symmetry_input(60)
    >>> len(orbit_of(x, int(np.argmax(s.shape.V[:, 0]))).ids)  # the five arm tips
    5
    """
    return symmetry_orbit(x.sfe, x.graph, source, V=x.shape.V, basin=SOURCE_BASIN * x.scale, maps=maps)
