"""Geodesic baselines of Kim et al. 2010: the average geodesic distance (AGD) and the distance to its maxima (MGD)."""

from __future__ import annotations

import numpy as np

from ..symmetry.minima import local_minima


def agd(geodesics, mass: np.ndarray, samples: int | None = 500, seed: int = 0) -> np.ndarray:
    """Average geodesic distance ``AGD(x) = ∫ g(x, y) dA(y) / A``, (n,).

    The integral runs over all vertices, or over ``samples`` vertices drawn
    (seeded) with probability proportional to their area, which is unbiased and
    keeps the cost at ``samples`` heat-method solves.

    Parameters
    ----------
    geodesics : gisif.shapes.geodesics.GeodesicDistances
    mass : (n,) lumped mass
    samples : int or None
        None (or at least n) uses every vertex.

    Examples
    --------
    >>> from gisif.synthetic import sphere
    >>> from gisif.shapes.geodesics import GeodesicDistances
    >>> from gisif.spectral.operators import lumped_mass
    >>> s = sphere(2).shape
    >>> d = agd(GeodesicDistances(s), lumped_mass(s.V, s.F), samples=None)
    >>> bool(abs(d.mean() - np.pi / 2) < 0.05)  # π/2 on the unit sphere, up to the heat method's error
    True
    """
    n = len(mass)
    if samples is None or samples >= n:
        sources, weights = np.arange(n), mass
    else:
        rng = np.random.default_rng(seed)
        sources = rng.choice(n, size=samples, replace=True, p=mass / mass.sum())
        weights = np.ones(samples)
    total = np.zeros(n)
    for w, d in zip(weights, geodesics.from_vertices(sources)):
        total += w * d
    return total / weights.sum()


def mgd(geodesics, agd_values: np.ndarray, graph) -> np.ndarray:
    """Minimal geodesic distance to the AGD's local maxima (Kim et al.'s symmetry-invariant points), (n,)."""
    return geodesics.from_set(local_minima(-agd_values, graph))


def agd_images(values: np.ndarray, graph, sources, V: np.ndarray, basin: float) -> np.ndarray:
    """The AGD baseline's symmetric image of each source (Kim et al. 2010 style), (len(sources),) int.

    For a source ``p``, the candidates are the local minima (over ``graph``) of
    ``‖values(·) − values(p)‖`` farther than ``basin`` (Euclidean) from ``p``; the
    image is the candidate whose value is closest to ``p``'s. Without any such
    minimum it is the closest-valued vertex beyond ``basin``, and the source itself
    when nothing lies beyond it.

    Parameters
    ----------
    values : (n,) or (n, c) float
        A symmetry-invariant pointwise descriptor: the AGD (``agd``), or AGD and MGD as columns.
    graph : (n, n) sparse adjacency (``gisif.symmetry.minima.neighbourhood_graph``)
    sources : (s,) int array_like
    V : (n, 3) vertex positions
    basin : float
        Radius of the source's own basin (``SOURCE_BASIN``·√area in ``gisif evaluate``'s orbits).

    Returns
    -------
    (s,) int array of vertex ids

    Examples
    --------
    >>> import scipy.sparse as sp
    >>> V = np.column_stack([np.arange(-2.0, 3.0), np.zeros(5), np.zeros(5)])  # a path x = -2 … 2
    >>> path = sp.diags([np.ones(4), np.ones(4)], [-1, 1], format="csr")
    >>> agd_images(np.abs(V[:, 0]), path, [0, 1, 4], V, basin=0.5).tolist()  # the mirror x → -x
    [4, 3, 0]
    """
    from ..symmetry.minima import local_minima

    values = np.asarray(values, dtype=float).reshape(len(V), -1)
    images = []
    for p in np.asarray(sources, dtype=np.int64):
        difference = np.linalg.norm(values - values[p], axis=1)
        far = np.linalg.norm(V - V[p], axis=1) > basin
        if not far.any():
            images.append(int(p))
            continue
        minima = local_minima(difference, graph)
        minima = minima[far[minima]]
        pool = minima if len(minima) else np.flatnonzero(far)
        images.append(int(pool[np.argmin(difference[pool])]))
    return np.array(images, dtype=np.int64)
