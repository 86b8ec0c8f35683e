"""Candidate reflections from the signs of the low eigenfunctions (Ovsjanikov et al. 2008).

A reflection ``T`` maps every simple eigenfunction to ``±`` itself, so on the first ``m``
eigenfunctions its functional map is a diagonal matrix of signs ``s``, and the spectral
coordinates satisfy ``Φ_m(T x) = Φ_m(x) s``. Of the ``2^m − 1`` sign patterns other than the
identity's, those whose flipped coordinates land on the shape's own (the mean distance from
``Φ_m(x) s`` to its nearest ``Φ_m(y)`` is small) are the plausible ones; each gives a start
map by nearest neighbours. A wrong start of the SFD map (a sign it gets wrong where an
eigenfunction is nearly symmetric and nearly antisymmetric at once) is then not the only start.
"""

from __future__ import annotations

import itertools

import numpy as np
from scipy.spatial import cKDTree

from ...spectral.spectrum import Spectrum
from .pointmaps import spectral_weights


#: Sign patterns per k-d tree query of ``plausible_patterns`` (all 63 of 6 signs in one; more signs in parts, so
#: that the flipped copies stay within a few tens of MB).
PATTERNS_PER_QUERY = 64


def sign_patterns(m: int) -> np.ndarray:
    """(2^m − 1, m) every pattern of ``m`` signs except all +1 (the identity's).

    Examples
    --------
    >>> sign_patterns(2).tolist()
    [[1.0, -1.0], [-1.0, 1.0], [-1.0, -1.0]]
    """
    return np.array(list(itertools.product([1.0, -1.0], repeat=m)))[1:]


def sign_coordinates(spectrum: Spectrum, m: int) -> np.ndarray:
    """(n, m) the Global Point Signature of eigenfunctions 1 … m (the constant left out)."""
    return spectrum.eigenvectors[:, 1:m + 1] * spectral_weights(spectrum.eigenvalues[:m + 1])[1:]


def plausible_patterns(spectrum: Spectrum, m: int, ids: np.ndarray, count: int,
                       workers: int = 1) -> tuple[np.ndarray, np.ndarray]:
    """The ``count`` sign patterns of eigenfunctions 1 … m under which the vertex sample ``ids`` maps best
    onto itself: by the mean distance, in ``sign_coordinates``, from each sample point's flipped coordinates
    to the nearest sample point (0 for an exact symmetry), relative to how far the flip moves the points (a
    pattern that flips only faint eigenfunctions moves them little, and is no better a symmetry for landing
    near where it started). Returns the patterns and their relative distances, best first. The k-d tree answers
    up to ``PATTERNS_PER_QUERY`` patterns' queries in one call, on ``workers`` threads (the same distances on any
    number).

    On the 45 shared FAUST/TOSCA shapes the true pattern of the first 6 eigenfunctions ranks first on 37,
    second on 7 and third on 1 (by the absolute distance: up to seventh).

    Examples
    --------
    >>> import gisif.synthetic
    >>> c = gisif.synthetic.creature(1)
    >>> a = gisif.analyze(c.shape, k=20)
    >>> patterns, distances = plausible_patterns(a.spectrum, 4, np.arange(c.shape.n_vertices), 3)
    >>> truth = np.sign(np.sum(a.spectrum.mass[:, None] * a.spectrum.eigenvectors[:, 1:5]
    ...                        * a.spectrum.eigenvectors[c.perms[1], 1:5], axis=0))
    >>> bool(np.array_equal(patterns[0], truth) and distances[0] < 1e-9)
    True
    """
    X = sign_coordinates(spectrum, m)[ids]
    tree, patterns = cKDTree(X), sign_patterns(m)
    distances = np.concatenate([_relative_distances(tree, X, chunk, workers)
                                for chunk in np.array_split(patterns, -(-len(patterns) // PATTERNS_PER_QUERY))])
    order = np.argsort(distances, kind="stable")[:count]
    return patterns[order], distances[order]


def _relative_distances(tree, X: np.ndarray, patterns: np.ndarray, workers: int) -> np.ndarray:
    """Per pattern, the mean distance from the flipped points to the nearest point over the mean distance they moved."""
    flipped = X[None, :, :] * patterns[:, None, :]  # (patterns, points, m)
    nearest = tree.query(flipped.reshape(-1, X.shape[1]), workers=workers)[0].reshape(len(patterns), len(X))
    return nearest.mean(axis=1) / np.linalg.norm(flipped - X, axis=2).mean(axis=1)


def pattern_map(spectrum: Spectrum, pattern: np.ndarray, ids: np.ndarray) -> np.ndarray:
    """The start map of a sign ``pattern``: each vertex of ``ids`` sent to the vertex of ``ids`` nearest to its
    flipped ``sign_coordinates`` (the other vertices stay in place).

    Examples
    --------
    >>> from gisif.spectral.spectrum import Spectrum
    >>> x = np.linspace(-1, 1, 5)  # five points on a line, mirrored by x → −x: the first eigenfunction is odd
    >>> line = Spectrum(np.array([0.0, 1.0]), np.column_stack([np.ones(5), x]) / np.sqrt(5), np.ones(5))
    >>> pattern_map(line, np.array([-1.0]), np.arange(5)).tolist()
    [4, 3, 2, 1, 0]
    """
    X = sign_coordinates(spectrum, len(pattern))
    T = np.arange(len(spectrum.mass))
    T[ids] = ids[cKDTree(X[ids]).query(X[ids] * pattern)[1]]
    return T
