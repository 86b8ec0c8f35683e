"""The SFD self-map: each vertex sent to its best symmetry-factored match outside its own neighbourhood.

It is the shape's likely symmetric partner map. Automatic multiplicities
(``gisif.invariants.multiplicity``) and automatic GISIF selection
(``gisif.invariants.selection.stable_columns``) test invariance against it, and
the raw mirror map (``gisif.symmetry.mirror``) is this map on the SFE.
"""

from __future__ import annotations

import numpy as np


#: Vertices a self-map statistic is evaluated on (all of them for smaller shapes).
SAMPLE = 6000

#: Neighbourhood the self-map excludes around each vertex, as a fraction of √area (``gisif mirror``, ``--select auto``).
EXCLUDE = 0.1

#: Vertices probed to decide between a k-d tree search and a blocked exhaustive one (``sfd_self_map``).
PROBE = 64

#: Rows per block of the exhaustive search: 64 × 6,000 distances (3 MB) stay in cache between the block's passes
#: (the coarse self-map of FAUST 000 ×4 at 6,000 samples, with the pass saved below: 0.23 s in blocks of 256 rows
#: before, 0.16 s; blocks of 16–128 rows within 10% of each other).
BLOCK_ROWS = 64


def sample_vertices(mass: np.ndarray, count: int = SAMPLE, seed: int = 0) -> np.ndarray:
    """All vertex ids, or ``count`` of them drawn without replacement with probability ∝ area (seeded), sorted.

    Invariance statistics are integrals over the surface; an area-weighted sample
    estimates them at a cost independent of the mesh size.

    Examples
    --------
    >>> sample_vertices(np.ones(5)).tolist()
    [0, 1, 2, 3, 4]
    >>> len(sample_vertices(np.ones(10000), count=100))
    100
    """
    n = len(mass)
    if n <= count:
        return np.arange(n)
    rng = np.random.default_rng(seed)
    return np.sort(rng.choice(n, size=count, replace=False, p=mass / mass.sum()))


def sfd_self_map(embedding: np.ndarray, V: np.ndarray, exclude_radius: float, candidates: int = 32) -> np.ndarray:
    """For every vertex, its best SFD match farther than ``exclude_radius`` (Euclidean) from itself.

    SFD is zero at the vertex and small around it; the best match outside that
    neighbourhood is the symmetric partner (or a nearby point, for vertices on
    the symmetry plane). The ``candidates`` nearest SFE neighbours come from a k-d
    tree; a vertex all of whose candidates are near it is searched exhaustively, and
    where most of ``PROBE`` vertices' are (a dense sample, whose exclusion disc holds more than ``candidates``
    vertices: 2 of 3 FAUST vertices at 6,000 samples) every vertex is, without a tree.

    Examples
    --------
    >>> V = np.array([[-1.0, 0, 0], [-0.9, 0, 0], [0.9, 0, 0], [1.0, 0, 0]])
    >>> E = np.abs(V[:, :1])  # a reflection-invariant embedding
    >>> sfd_self_map(E, V, 0.5).tolist()
    [3, 2, 1, 0]
    """
    n = len(V)
    candidates = min(candidates, n)
    sfe_distances = _SquaredDistances(embedding)
    probe = np.unique(np.linspace(0, n - 1, min(n, PROBE)).round().astype(int))
    if _all_candidates_near(sfe_distances, V, probe, candidates, exclude_radius).mean() > 0.5:
        missing, result = np.arange(n), np.zeros(n, dtype=np.int64)  # dense sample: the k-d tree would not help
    else:
        from scipy.spatial import cKDTree  # here only: `gisif analyze` of a dense sample imports no scipy.spatial

        _, nearest = cKDTree(embedding).query(embedding, candidates)
        far = np.linalg.norm(V[nearest] - V[:, None, :], axis=2) > exclude_radius
        result = nearest[np.arange(n), far.argmax(axis=1)]
        missing = np.flatnonzero(~far.any(axis=1))  # all candidates nearby: search every vertex, in blocks
    if not len(missing):
        return result
    position_distances = _SquaredDistances(V)
    for block in np.array_split(missing, max(1, len(missing) // BLOCK_ROWS)):
        distance = sfe_distances.rows(block)
        np.copyto(distance, np.inf, where=position_distances.rows(block, clamp=False) <= exclude_radius**2)
        result[block] = np.argmin(distance, axis=1)
    return result


class _SquaredDistances:
    """``‖X[rows] − X[j]‖²`` for every ``j`` by one product per block of rows (as ``sfd_between`` without the root)."""

    def __init__(self, X: np.ndarray):
        self.X, self.norms = X, (X**2).sum(axis=1)
        self.scaled = -2.0 * X  # exact: X[rows] @ scaled.T is −2·(X[rows] @ X.T) to the bit, one pass fewer

    def rows(self, rows: np.ndarray, clamp: bool = True) -> np.ndarray:
        """(len(rows), n); ``clamp=False`` leaves rounding's small negatives (to compare with a positive bound)."""
        D = self.X[rows] @ self.scaled.T
        D += self.norms[rows, None]
        D += self.norms[None, :]
        return np.maximum(D, 0.0, out=D) if clamp else D


def _all_candidates_near(sfe_distances: _SquaredDistances, V, probe, candidates, exclude_radius) -> np.ndarray:
    """For each probe vertex, whether all its ``candidates`` nearest SFE neighbours (by an exhaustive search of the
    probe's rows) lie within ``exclude_radius``."""
    nearest = np.argpartition(sfe_distances.rows(probe), candidates - 1, axis=1)[:, :candidates]
    return ~(np.linalg.norm(V[nearest] - V[probe, None, :], axis=2) > exclude_radius).any(axis=1)
