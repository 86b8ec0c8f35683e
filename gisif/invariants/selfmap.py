"""The SFD self-map: each vertex sent to its best symmetry-factored match outside its own neighbourhood.

It is the shape's likely symmetric partner map. Automatic multiplicities
(``gisif.invariants.multiplicity``) and automatic GISIF selection
(``gisif.invariants.embedding.stable_columns``) test invariance against it, and
the raw mirror map (``gisif.symmetry.mirror``) is this map on the SFE.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from .embedding import sfd_between

#: Vertices a self-map statistic is evaluated on (all of them for smaller shapes).
SAMPLE = 6000

#: Neighbourhood the self-map excludes around each vertex, as a fraction of √area (``gisif mirror``, ``--select auto``).
EXCLUDE = 0.1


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
    the symmetry plane).

    Examples
    --------
    >>> V = np.array([[-1.0, 0, 0], [-0.9, 0, 0], [0.9, 0, 0], [1.0, 0, 0]])
    >>> E = np.abs(V[:, :1])  # a reflection-invariant embedding
    >>> sfd_self_map(E, V, 0.5).tolist()
    [3, 2, 1, 0]
    """
    n = len(V)
    candidates = min(candidates, n)
    _, nearest = cKDTree(embedding).query(embedding, candidates)
    far = np.linalg.norm(V[nearest] - V[:, None, :], axis=2) > exclude_radius
    has = far.any(axis=1)
    result = nearest[np.arange(n), far.argmax(axis=1)]
    missing = np.flatnonzero(~has)  # all candidates nearby (dense meshes): search every vertex, in blocks
    everything = np.arange(n)
    for block in np.array_split(missing, max(1, len(missing) // 256)):
        distance = sfd_between(embedding, block, everything)
        distance[sfd_between(V, block, everything) <= exclude_radius] = np.inf
        result[block] = np.argmin(distance, axis=1)
    return result
