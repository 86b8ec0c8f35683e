"""Point maps from functional maps: nearest neighbours in spectral coordinates.

A functional map ``C`` (``Φ_K[T] ≈ Φ_K C``) gives a vertex map by sending each
vertex ``i`` to the vertex whose spectral coordinates are nearest to ``Φ_K(i) C``.
Exhaustive blocked matrix products (``nearest_rows``) find them; a k-d tree only for many points in few
dimensions, where the products' quadratic cost would dominate. Both are exact, so the choice changes
the time, not the map. The blocks of queries are fixed by the sizes alone and may be shared among threads: the
same products in any order, so the same map on any number of threads.
"""

from __future__ import annotations

import threading
from concurrent.futures import ThreadPoolExecutor

import numpy as np
from scipy.spatial import cKDTree

from ...spectral.spectrum import Spectrum
from ...threads import blas_threads

#: A k-d tree answers only for more target points than ``EXHAUSTIVE_POINTS``, in at most ``KD_TREE_DIMENSIONS``
#: dimensions; below, blocked products, which measured faster at every size and dimension up to 40000 points
#: (docs/experiments/implementation_choices.md); beyond, the tree's n log n is kept where its dimension is low.
EXHAUSTIVE_POINTS = 40_000
KD_TREE_DIMENSIONS = 16

#: Bytes of ``nearest_rows``'s score buffer (a block of queries against every point). 4 MiB measured faster than
#: 16 MiB on one thread (FAUST 000's 2500-vertex sample, 150 weighted dimensions: 54 against 69 ms) and gives the
#: 2500-point maps of the mirror refinement twelve blocks to share between threads (docs/experiments/threads.md).
BLOCK_BYTES = 1 << 22

#: At least this many queries per block whatever ``BLOCK_BYTES`` gives (many points: 4 MiB would hold 6 rows at 80k
#: points, a product too thin to run at the processor's speed; 64 rows as the self-map's blocks, ``BLOCK_ROWS``).
MIN_BLOCK_ROWS = 64

#: ``nearest_rows`` shares its blocks among threads only from this many blocks (fewer: a thread pool costs more
#: than it saves, measured on 1000-point maps of two blocks).
POOLED_BLOCKS = 4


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


def nearest_rows(queries: np.ndarray, points: np.ndarray, block: int | None = None, workers: int = 1) -> np.ndarray:
    """Index of the nearest row of ``points`` to each row of ``queries`` (Euclidean), by blocked BLAS products.

    Exhaustive: ``‖p‖² − 2 q·p`` for ``block`` queries at a time (by default as many as fill ``BLOCK_BYTES``, at
    least ``MIN_BLOCK_ROWS``), computed into a reused buffer. From ``POOLED_BLOCKS`` blocks on, ``workers`` threads
    share them, each with its own buffer and one BLAS thread (numpy releases the GIL in the products); the blocks
    do not depend on ``workers``, so with a BLAS whose products do not depend on its own thread count either
    (OpenBLAS's, numpy's) neither does the result, to the bit. An interrupt stops the threads after their current
    block.

    Examples
    --------
    >>> P = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 2.0]])
    >>> nearest_rows(np.array([[0.9, 0.1], [0.1, 1.5]]), P).tolist()
    [1, 2]
    """
    squared = np.einsum("ij,ij->i", points, points)
    minus_twice = np.ascontiguousarray(-2.0 * points.T)
    result = np.empty(len(queries), dtype=np.int64)
    block = block or max(MIN_BLOCK_ROWS, BLOCK_BYTES // (8 * max(len(points), 1)))
    offsets = list(range(0, len(queries), block))
    stop = threading.Event()

    def search(mine: list[int]) -> None:
        buffer = np.empty((min(block, len(queries)), len(points)))
        for lo in mine:
            if stop.is_set():
                return
            q = queries[lo:lo + block]
            scores = buffer[:len(q)]
            np.matmul(q, minus_twice, out=scores)
            scores += squared
            result[lo:lo + block] = scores.argmin(axis=1)

    threads = min(workers, len(offsets)) if len(offsets) >= POOLED_BLOCKS else 1
    if threads <= 1:
        search(offsets)
        return result
    with blas_threads(1), ThreadPoolExecutor(threads) as pool:  # the threads are the pool's, not the BLAS's
        try:
            list(pool.map(search, [offsets[t::threads] for t in range(threads)]))
        finally:
            stop.set()  # after an interrupt, the pool's shutdown waits for one block per thread, not for all
    return result


def nearest(queries: np.ndarray, points: np.ndarray, workers: int = 1) -> np.ndarray:
    """Index of the nearest row of ``points`` to each row of ``queries``: ``nearest_rows``, or for more than
    ``EXHAUSTIVE_POINTS`` points in at most ``KD_TREE_DIMENSIONS`` dimensions a k-d tree (either on ``workers``
    threads, with the same result on any number).

    Examples
    --------
    >>> P = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 2.0]])
    >>> nearest(np.array([[0.9, 0.1]]), P).tolist()
    [1]
    """
    if len(points) > EXHAUSTIVE_POINTS and points.shape[1] <= KD_TREE_DIMENSIONS:
        return cKDTree(points).query(queries, workers=workers)[1]
    return nearest_rows(queries, points, workers=workers)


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
    same = targets is ids  # a map within one sample (ZoomOut's), or over every vertex: its rows taken once
    ids = np.arange(n) if ids is None else ids
    targets = ids if same else np.arange(n) if targets is None else targets
    Phi = spectrum.eigenvectors[:, :K]
    w = spectral_weights(spectrum.eigenvalues[:K])
    rows = Phi[ids]
    return targets[nearest((rows @ C) * w, (rows if same else Phi[targets]) * w, workers)]
