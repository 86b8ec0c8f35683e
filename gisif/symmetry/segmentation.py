"""Symmetry-aware segmentation: k-means on the symmetry-factored embedding, diffused a little first."""

from __future__ import annotations

import numpy as np

from ..errors import ParameterError
from ..spectral.operators import laplace_beltrami

#: Diffusion length of the SFE before k-means, as a fraction of √area (``segment_analysis``).
SMOOTHING = 0.05


def segment(embedding: np.ndarray, clusters: int, seed: int = 0, restarts: int = 10) -> np.ndarray:
    """Cluster labels (n,) from k-means on the SFE (scikit-learn, seeded, several restarts).

    Symmetric points have equal SFE coordinates, so they get equal labels: the
    segments are unions of symmetric parts.

    Examples
    --------
    >>> E = np.array([[0.0], [0.1], [5.0], [5.1]])
    >>> labels = segment(E, 2)
    >>> bool(labels[0] == labels[1] != labels[2] == labels[3])
    True
    """
    from sklearn.cluster import KMeans

    if not 1 <= clusters <= len(embedding):
        raise ParameterError(f"clusters = {clusters} must be between 1 and the number of vertices ({len(embedding)})",
                             arguments=("clusters",))
    model = KMeans(n_clusters=clusters, n_init=restarts, random_state=seed)
    return model.fit_predict(embedding).astype(np.int64)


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


def segment_analysis(analysis, clusters: int, seed: int = 0, smoothing: float = SMOOTHING) -> np.ndarray:
    """Symmetry-aware segmentation of an analysis: k-means (``segment``) on its SFE diffused over
    ``smoothing``·√area (``smooth_embedding``; 0 gives the paper's k-means on the plain SFE).

    On the shared FAUST/TOSCA shapes with ``--eps auto --select auto`` and K = 6 the diffusion raises
    the fraction of vertices labelled like their ground-truth mirror from 0.944–0.996 to 0.955–0.996.

    Examples
    --------
    >>> from gisif.synthetic import star
    >>> from gisif.analysis.pipeline import analyze
    >>> s = star()
    >>> labels = segment_analysis(analyze(s.shape), 4)
    >>> bool(all(np.array_equal(labels, labels[p]) for p in s.perms))
    True
    """
    if smoothing < 0:
        raise ParameterError(f"smoothing = {smoothing} must be at least 0 (a fraction of the square root of the area)",
                             arguments=("smoothing",))
    embedding = analysis.sfe
    if smoothing > 0:
        L, s = laplace_beltrami(analysis.shape, mass=analysis.params.mass, operator=analysis.params.operator)
        embedding = smooth_embedding(embedding, L, s, smoothing * np.sqrt(analysis.spectrum.area))
    return segment(embedding, clusters, seed)
