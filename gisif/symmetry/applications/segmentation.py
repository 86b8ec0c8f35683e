"""Symmetry-aware segmentation: k-means (numpy/scipy) on the symmetry-factored embedding, diffused a little first."""

from __future__ import annotations

import numpy as np

from ...array_checks import real_array
from ...checks import integer, number
from ...errors import ParameterError, named
from ...threads import blas_threads
from ...spectral.operators import laplace_beltrami
from ..inputs import SymmetryInput, checked_input
from ..params import MAX_SMOOTHING, SMOOTHING



def segment(embedding: np.ndarray, clusters: int, seed: int = 0, restarts: int = 10) -> np.ndarray:
    """Cluster labels (n,) from k-means on the SFE (seeded, several restarts; ``kmeans``).

    Symmetric points have equal SFE coordinates, so they get equal labels: the
    segments are unions of symmetric parts.

    Examples
    --------
    >>> E = np.array([[0.0], [0.1], [5.0], [5.1]])
    >>> labels = segment(E, 2)
    >>> bool(labels[0] == labels[1] != labels[2] == labels[3])
    True
    """
    embedding = real_array(embedding, "embedding", (1, 2))
    clusters = integer(clusters, "clusters")
    if not 1 <= clusters <= len(embedding):
        raise ParameterError(f"{named('clusters')} = {clusters} must be between 1 and the number of vertices "
                             f"({len(embedding)})")
    seed, restarts = integer(seed, "seed", low=0), integer(restarts, "restarts", low=1)
    return kmeans(embedding.reshape(len(embedding), -1), clusters, seed, restarts)[0]


def kmeans(X: np.ndarray, clusters: int, seed: int = 0, restarts: int = 10,
           iterations: int = 300) -> tuple[np.ndarray, float]:
    """Labels (n,) and inertia of the best of ``restarts`` k-means runs (k-means++ seeding, Lloyd iterations).

    Each run starts from greedy k-means++ centres (as scikit-learn's ``KMeans``) and iterates until no
    label changes; the run with the least inertia (sum of squared distances to the centres) wins.

    Examples
    --------
    >>> X = np.array([[0.0, 0.0], [0.0, 1.0], [9.0, 0.0], [9.0, 1.0]])
    >>> labels, inertia = kmeans(X, 2)
    >>> bool(labels[0] == labels[1] != labels[2] == labels[3]), round(inertia, 6)
    (True, 1.0)
    """
    rng = np.random.default_rng(seed)
    with blas_threads(1):  # (n, m)·(m, K) products: a second thread only adds contention (gisif.threads)
        runs = [_lloyd(X, _plus_plus(X, clusters, rng), iterations) for _ in range(restarts)]
    return min(runs, key=lambda run: run[1])


def _plus_plus(X: np.ndarray, clusters: int, rng: np.random.Generator) -> np.ndarray:
    """Greedy k-means++ centres: each new centre is the best of 2 + log(k) candidates drawn by D²."""
    candidates = 2 + int(np.log(clusters))
    norms = np.einsum("ij,ij->i", X, X)
    centres = [rng.integers(len(X))]
    closest = np.maximum(norms - 2 * X @ X[centres[0]] + norms[centres[0]], 0)
    for _ in range(1, clusters):
        total = closest.sum()
        ids = rng.choice(len(X), candidates, p=closest / total) if total > 0 else rng.integers(len(X), size=1)
        trial = np.minimum(closest, np.maximum(norms - 2 * X[ids] @ X.T + norms[ids, None], 0))
        best = int(np.argmin(trial.sum(axis=1)))
        centres.append(ids[best])
        closest = trial[best]
    return X[centres].copy()


def _lloyd(X: np.ndarray, centres: np.ndarray, iterations: int) -> tuple[np.ndarray, float]:
    """Lloyd's iterations from ``centres`` until the labels stop changing; (labels, inertia)."""
    import scipy.sparse as sp
    from scipy.cluster.vq import vq

    labels, ones = None, np.ones(len(X))
    for _ in range(iterations):
        new, distance = vq(X, centres)
        if labels is not None and np.array_equal(new, labels):
            break
        labels = new
        counts = np.bincount(labels, minlength=len(centres))
        sums = sp.csr_matrix((ones, (labels, np.arange(len(X)))), shape=(len(centres), len(X))) @ X
        filled = counts > 0  # an emptied cluster keeps its centre
        centres[filled] = sums[filled] / counts[filled, None]
    return labels.astype(np.int64), float((distance ** 2).sum())


def smooth_embedding(embedding: np.ndarray, L, mass: np.ndarray, length: float) -> np.ndarray:
    """``(S + ℓ² L)⁻¹ S E``: one implicit heat-diffusion step of time ℓ² on every column of ``E``.

    Diffusion commutes with every intrinsic symmetry, so invariant fields stay
    invariant and constants stay constant, while the small-scale asymmetric noise that
    a tessellation or an only nearly symmetric shape adds to the GISIFs is damped.

    Examples
    --------
    >>> from gisif.synthetic import sphere
    >>> from gisif.spectral.operators import laplace_beltrami
    >>> L, s = laplace_beltrami(sphere(2).shape)
    >>> bool(np.allclose(smooth_embedding(np.ones((len(s), 2)), L, s, 0.3), 1.0))
    True
    """
    import scipy.sparse as sp
    from scipy.sparse.linalg import splu

    if length <= 0:
        return embedding
    system = (sp.diags(mass) + length**2 * L).tocsc()
    return splu(system).solve(mass[:, None] * embedding)


def segment_analysis(x: SymmetryInput, clusters: int, seed: int = 0, smoothing: float = SMOOTHING) -> np.ndarray:
    """Symmetry-aware segmentation of ``x`` (a ``SymmetryInput``, ``gisif.Analysis.symmetry_input()``): k-means
    (``segment``) on its SFE diffused over ``smoothing``·√area (``smooth_embedding``; 0 gives the paper's k-means on
    the plain SFE).

    The diffusion makes the labels more symmetric on the shared FAUST/TOSCA shapes
    (docs/experiments/implementation_choices.md).

    Examples
    --------
    >>> import gisif
    >>> from gisif.synthetic import star
    >>> s = star()
    >>> labels = segment_analysis(gisif.analyze(s.shape).symmetry_input(), 4)
    >>> bool(all(np.array_equal(labels, labels[p]) for p in s.perms))
    True
    """
    smoothing = number(smoothing, "smoothing")
    if not 0 <= smoothing <= MAX_SMOOTHING:
        raise ParameterError(f"{named('smoothing')} = {smoothing} must be in [0, {MAX_SMOOTHING:g}] (a fraction of the "
                             "square root of the area)")
    clusters, seed = integer(clusters, "clusters", low=1), integer(seed, "seed", low=0)
    x = checked_input(x)
    embedding = x.sfe
    if smoothing > 0:
        L, s = laplace_beltrami(x.shape, mass=x.mass, operator=x.operator)
        embedding = smooth_embedding(embedding, L, s, smoothing * x.scale)
    return segment(embedding, clusters, seed)
