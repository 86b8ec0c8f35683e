"""Geodesic baselines of Kim et al. 2010: the average geodesic distance (AGD) and the distance to its maxima (MGD)."""

from __future__ import annotations

import numpy as np

from ..symmetry.orbits import local_minima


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
    for s, w in zip(sources, weights):
        total += w * geodesics.from_vertex(s)
    return total / weights.sum()


def mgd(geodesics, agd_values: np.ndarray, graph) -> np.ndarray:
    """Minimal geodesic distance to the AGD's local maxima (Kim et al.'s symmetry-invariant points), (n,)."""
    return geodesics.from_set(local_minima(-agd_values, graph))
