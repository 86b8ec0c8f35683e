"""Symmetry orbits: near-zero local minima of the symmetry-factored distance, with an automatic threshold."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from ..invariants.embedding import sfd
from ..shapes.shape import Shape, directed_edges


@dataclass(frozen=True)
class Orbit:
    """The detected symmetry orbit of one source vertex.

    Attributes
    ----------
    source : int
    ids : (s,) int array, the orbit's vertices (the source first), by increasing SFD
    sfd : (s,) float array, their symmetry-factored distances to the source
    threshold : float, the SFD below which a local minimum counts as symmetric
    confidence : (s,) float array in [0, 1]: 1 − sfd / (SFD of the nearest minimum left out)
    """

    source: int
    ids: np.ndarray
    sfd: np.ndarray
    threshold: float
    confidence: np.ndarray

    def as_dict(self) -> dict:
        return {"source": self.source, "ids": self.ids.tolist(), "sfd": self.sfd.tolist(),
                "threshold": self.threshold, "confidence": self.confidence.tolist()}


def neighbourhood_graph(shape: Shape, k: int = 8) -> sp.csr_matrix:
    """Vertex adjacency: mesh edges, or the symmetric k-nearest-neighbour graph of a point cloud."""
    n = shape.n_vertices
    if shape.F is not None:
        rows, cols = directed_edges(shape.F).T
    else:
        from scipy.spatial import cKDTree

        _, nn = cKDTree(shape.V).query(shape.V, k + 1)
        rows, cols = np.repeat(np.arange(n), k), nn[:, 1:].ravel()
    A = sp.csr_matrix((np.ones(len(rows)), (rows, cols)), shape=(n, n))
    return ((A + A.T) > 0).astype(np.int8).tocsr()


def local_minima(values: np.ndarray, graph: sp.csr_matrix) -> np.ndarray:
    """Vertices whose value is at most every neighbour's (ties count as minima)."""
    G = graph.tocoo()
    worse = np.zeros(len(values), dtype=bool)
    np.logical_or.at(worse, G.row, values[G.row] > values[G.col])
    return np.flatnonzero(~worse)


def orbit_threshold(minima_values: np.ndarray, noise: float) -> float:
    """Split sorted minima values at their largest ratio gap above the noise floor.

    ``minima_values`` are the SFDs of the local minima, ascending, the source (0)
    first. Values are floored at ``noise`` (the SFE's own numerical noise) so
    that exact zeros do not produce an infinite ratio; the threshold is the
    geometric mean of the two values around the largest jump. With a single
    candidate the threshold is the noise floor.

    Examples
    --------
    >>> float(f"{orbit_threshold(np.array([0.0, 1e-12, 2e-12, 0.3, 0.4]), 1e-9):.3g}")  # sqrt(1e-9 · 0.3)
    1.73e-05
    """
    floored = np.maximum(np.sort(minima_values), noise)
    if len(floored) < 2:
        return float(noise)
    ratios = floored[1:] / floored[:-1]
    cut = int(np.argmax(ratios))
    if ratios[cut] <= 1.0:
        return float(floored[-1])
    return float(np.sqrt(floored[cut] * floored[cut + 1]))


def symmetry_orbit(embedding: np.ndarray, graph: sp.csr_matrix, source: int, noise: float | None = None,
                   candidates: int = 64) -> Orbit:
    """The symmetry orbit of ``source``: local minima of SFD(source, ·) below an automatic threshold.

    Parameters
    ----------
    embedding : (n, m) SFE
    graph : (n, n) adjacency (see ``neighbourhood_graph``)
    source : vertex id
    noise : float, optional
        Numerical noise level of SFD; by default ``1e-7`` times the SFE's scale.
    candidates : int
        How many of the lowest local minima the threshold is chosen among.

    Returns
    -------
    Orbit

    Examples
    --------
    >>> from gisif.synthetic import star
    >>> from gisif.analysis.pipeline import analyze
    >>> s = star(2)
    >>> a = analyze(s.shape, k=60)
    >>> tip = int(np.argmax(s.shape.V[:, 0]))
    >>> len(symmetry_orbit(a.sfe, neighbourhood_graph(s.shape), tip).ids)  # the five arm tips
    5
    """
    distance = sfd(embedding, source)
    scale = float(np.sqrt((embedding**2).sum(axis=1)).mean())
    noise = 1e-7 * scale if noise is None else noise
    minima = local_minima(distance, graph)
    minima = minima[np.argsort(distance[minima])][:candidates]
    if source not in minima:
        minima = np.concatenate([[source], minima[:-1]])
    threshold = orbit_threshold(distance[minima], noise)
    inside = distance[minima] <= threshold
    ids = minima[inside]
    ids = np.concatenate([[source], ids[ids != source]])
    outside = distance[minima][~inside]
    nearest_out = outside.min() if len(outside) else np.inf
    confidence = np.clip(1.0 - distance[ids] / nearest_out, 0.0, 1.0)
    return Orbit(int(source), ids, distance[ids], threshold, confidence)
