"""The SFD minima of a source on the vertex graph, and where its orbit ends among them.

A symmetry orbit shows as local minima of SFD(source, ·) over the vertex graph (``neighbourhood_graph``,
``local_minima``) at SFD values well below the others; ``orbit_threshold`` finds the gap. The orbit search
(``gisif.symmetry.applications.orbits``) and the group search's anchors (``gisif.symmetry.group.anchors``)
both use it.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from ..checks import instance, integer
from ..shapes.shape import Shape
from ..shapes.topology import directed_edges


def neighbourhood_graph(shape: Shape, k: int = 8) -> sp.csr_matrix:
    """Vertex adjacency: mesh edges, or the symmetric ``k``-nearest-neighbour graph of a point cloud."""
    instance(shape, Shape, "shape", "a gisif Shape")
    k = integer(k, "k", low=1, high=max(1, shape.n_vertices - 1))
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


#: A ratio between consecutive SFD minima at least this large is an exact symmetry's gap (exact shapes: > 1e4).
EXACT_RATIO = 100.0

#: Without such a gap, the cut is the largest ratio among this many lowest minima (a near symmetry's orbit is small).
NEAR_CANDIDATES = 4

def floored_ratios(minima_values: np.ndarray, noise: float) -> tuple[np.ndarray, np.ndarray]:
    """The ascending SFDs of the minima floored at ``noise``, and the ratios between consecutive ones."""
    floored = np.maximum(np.sort(minima_values), noise)
    return floored, floored[1:] / floored[:-1]


def is_exact(minima_values: np.ndarray, noise: float) -> bool:
    """Whether the SFDs of the minima other than the source show an exact symmetry: a gap of ``EXACT_RATIO``
    or more, or minima at the noise level with none above them (every minimum an exact copy of the source).

    Examples
    --------
    >>> is_exact(np.array([1e-13, 2e-13, 0.3, 0.4]), 1e-9), is_exact(np.array([0.002, 0.008, 0.05]), 1e-9)
    (True, False)
    >>> is_exact(np.array([1e-13, 2e-13]), 1e-9)  # a coarse star's tip: its four copies are the only minima
    True
    """
    floored, ratios = floored_ratios(minima_values, noise)
    if len(floored) and floored[-1] <= noise:
        return True
    return bool(len(ratios)) and bool(ratios.max() >= EXACT_RATIO)


def orbit_threshold(minima_values: np.ndarray, noise: float) -> float:
    """The SFD threshold of an orbit from the SFDs of the local minima *other than the source*, ascending.

    Values are floored at ``noise`` (the SFE's own numerical noise). The threshold is
    the geometric mean of the two values around the largest ratio between consecutive
    values; it is looked for among all values when that ratio reaches ``EXACT_RATIO``
    (an exact symmetry: the orbit's minima sit at the noise level) and otherwise among
    the first ``NEAR_CANDIDATES``. The source's own zero is not among the values, so it
    never decides. With fewer than two values the threshold keeps them all.

    Examples
    --------
    >>> float(f"{orbit_threshold(np.array([1e-12, 2e-12, 0.3, 0.4]), 1e-9):.3g}")  # sqrt(1e-9 · 0.3)
    1.73e-05
    >>> float(f"{orbit_threshold(np.array([0.002, 0.008, 0.009, 0.010, 0.05]), 1e-9):.3g}")  # the mirror alone
    0.004
    """
    floored, ratios = floored_ratios(minima_values, noise)
    if len(floored) < 2:
        return float(floored[-1]) if len(floored) else float(noise)
    if ratios.max() < EXACT_RATIO:
        ratios = ratios[:NEAR_CANDIDATES - 1]
    cut = int(np.argmax(ratios))
    return float(np.sqrt(floored[cut] * floored[cut + 1]))
