"""Point maps from functional maps: nearest neighbours in spectral coordinates.

A functional map ``C`` (``Φ_K[T] ≈ Φ_K C``) gives a vertex map by sending each
vertex ``i`` to the vertex whose spectral coordinates are nearest to ``Φ_K(i) C``.
Exhaustive blocked matrix products (``nearest_rows``) find them; a k-d tree only for many points in few
dimensions, where the products' quadratic cost would dominate. Both are exact, so the choice changes
the time, not the map.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from ...spectral.spectrum import Spectrum

#: A k-d tree answers only for more target points than ``EXHAUSTIVE_POINTS``, in at most ``KD_TREE_DIMENSIONS``
#: dimensions; below, blocked products, which measured faster at every size and dimension up to 40000 points
#: (docs/experiments/implementation_choices.md); beyond, the tree's n log n is kept where its dimension is low.
EXHAUSTIVE_POINTS = 40_000
KD_TREE_DIMENSIONS = 16

#: Bytes of ``nearest_rows``'s score buffer (a block of queries against every point).
BLOCK_BYTES = 1 << 24


def spectral_weights(eigenvalues: np.ndarray) -> np.ndarray:
    """Column weights ``√(λ₁/λ)`` of the Global Point Signature (Rustamov 2007), 1 for λ ≤ λ₁.

    They make the distance between spectral coordinates a diffusion-like distance,
    dominated by the low, most nearly symmetric eigenfunctions.

    Examples
    --------
    >>> spectral_weights(np.array([0.0, 2.0, 8.0])).tolist()
    [1.0, 1.0, 0.5]
    """
    positive = eigenvalues[eigenvalues > 1e-9 * max(float(eigenvalues.max()), 1e-300)]
    first = positive[0] if len(positive) else 1.0
    return np.sqrt(first / np.maximum(eigenvalues, first))


def nearest_rows(queries: np.ndarray, points: np.ndarray, block: int | None = None) -> np.ndarray:
    """Index of the nearest row of ``points`` to each row of ``queries`` (Euclidean), by blocked BLAS products.

    Exhaustive: ``‖p‖² − 2 q·p`` for ``block`` queries at a time (by default as many as fill ``BLOCK_BYTES``),
    computed into one reused buffer.

    Examples
    --------
    >>> P = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 2.0]])
    >>> nearest_rows(np.array([[0.9, 0.1], [0.1, 1.5]]), P).tolist()
    [1, 2]
    """
    squared = np.einsum("ij,ij->i", points, points)
    minus_twice = np.ascontiguousarray(-2.0 * points.T)
    result = np.empty(len(queries), dtype=np.int64)
    block = block or max(1, BLOCK_BYTES // (8 * max(len(points), 1)))
    buffer = np.empty((min(block, len(queries)), len(points)))
    for lo in range(0, len(queries), block):
        q = queries[lo:lo + block]
        scores = buffer[:len(q)]
        np.matmul(q, minus_twice, out=scores)
        scores += squared
        result[lo:lo + block] = scores.argmin(axis=1)
    return result


def nearest(queries: np.ndarray, points: np.ndarray, workers: int = 1) -> np.ndarray:
    """Index of the nearest row of ``points`` to each row of ``queries``: ``nearest_rows``, or for more than
    ``EXHAUSTIVE_POINTS`` points in at most ``KD_TREE_DIMENSIONS`` dimensions a k-d tree (its queries on
    ``workers`` threads, each alone: the same result on any number).

    Examples
    --------
    >>> P = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 2.0]])
    >>> nearest(np.array([[0.9, 0.1]]), P).tolist()
    [1]
    """
    if len(points) > EXHAUSTIVE_POINTS and points.shape[1] <= KD_TREE_DIMENSIONS:
        return cKDTree(points).query(queries, workers=workers)[1]
    return nearest_rows(queries, points)


def point_map(spectrum: Spectrum, C: np.ndarray, ids: np.ndarray | None = None, targets: np.ndarray | None = None,
              workers: int = 1) -> np.ndarray:
    """The vertex map whose spectral rows best match ``Φ_K C``: ``T(i) = argmin_j ‖(Φ_K(j) − Φ_K(i) C) W‖``
    with the Global Point Signature weights ``W`` (``spectral_weights``), ``i`` over ``ids`` and ``j``
    over ``targets`` (each all vertices by default). Returns vertex ids, one per ``i``.

    Examples
    --------
    >>> import gisif.synthetic
    >>> c = gisif.synthetic.creature(1)
    >>> spectrum = gisif.analyze(c.shape, k=20).spectrum
    >>> C = spectrum.eigenvectors.T @ (spectrum.mass[:, None] * spectrum.eigenvectors[c.perms[1]])  # the mirror's
    >>> bool(np.mean(point_map(spectrum, C) == c.perms[1]) > 0.99)
    True
    """
    K = C.shape[0]
    n = len(spectrum.mass)
    ids = np.arange(n) if ids is None else ids
    targets = np.arange(n) if targets is None else targets
    Phi = spectrum.eigenvectors[:, :K]
    w = spectral_weights(spectrum.eigenvalues[:K])
    return targets[nearest((Phi[ids] @ C) * w, Phi[targets] * w, workers)]
