"""Point maps from functional maps: nearest neighbours in spectral coordinates.

A functional map ``C`` (``Φ_K[T] ≈ Φ_K C``) gives a vertex map by sending each
vertex ``i`` to the vertex whose spectral coordinates are nearest to ``Φ_K(i) C``.
Up to ``KD_TREE_DIMENSIONS`` a k-d tree finds them (the weights make the coordinates' effective
dimension low); beyond, its search becomes nearly exhaustive, which blocked matrix products do faster.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from ..spectral.spectrum import Spectrum

#: Largest dimension in which the nearest neighbours are looked up with a k-d tree (above: ``nearest_rows``). Measured
#: on FAUST 000's weighted spectral coordinates (1000 and 2500 points, one thread): the tree is 1.4–4× faster up
#: to 48 dimensions, level at 64, 10–20% slower at 100 (docs/experiments/symmetry_generalization.md, "Speed").
KD_TREE_DIMENSIONS = 64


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


def nearest_rows(queries: np.ndarray, points: np.ndarray, block: int = 2048) -> np.ndarray:
    """Index of the nearest row of ``points`` to each row of ``queries`` (Euclidean), by blocked BLAS products.

    Exhaustive, like a k-d tree in the hundreds of dimensions of a spectral embedding,
    but in matrix products.

    Examples
    --------
    >>> P = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 2.0]])
    >>> nearest_rows(np.array([[0.9, 0.1], [0.1, 1.5]]), P).tolist()
    [1, 2]
    """
    squared = (points * points).sum(axis=1)
    result = np.empty(len(queries), dtype=np.int64)
    for lo in range(0, len(queries), block):
        q = queries[lo:lo + block]
        result[lo:lo + block] = np.argmin(squared[None, :] - 2.0 * (q @ points.T), axis=1)
    return result


def nearest(queries: np.ndarray, points: np.ndarray, workers: int = 1) -> np.ndarray:
    """Index of the nearest row of ``points`` to each row of ``queries``: a k-d tree (its queries on
    ``workers`` threads, each alone: the same result on any number) up to ``KD_TREE_DIMENSIONS``
    dimensions, ``nearest_rows`` above.

    Examples
    --------
    >>> P = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 2.0]])
    >>> nearest(np.array([[0.9, 0.1]]), P).tolist()
    [1]
    """
    if points.shape[1] <= KD_TREE_DIMENSIONS:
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
