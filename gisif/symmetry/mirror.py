"""Mirror maps for shapes with a dominant reflection: raw SFD matches, refined by functional maps."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from scipy.spatial import cKDTree

from ..errors import ParameterError
from ..invariants.selfmap import EXCLUDE, SAMPLE, sample_vertices, sfd_self_map
from ..spectral.cache import cached_eigenpairs
from ..spectral.operators import laplace_beltrami
from ..spectral.spectrum import Spectrum

#: Eigenpairs the refinement of a mirror map grows its basis to (``gisif mirror --refine-k``).
REFINE_K = 200

#: Eigenfunctions the refinement starts from.
REFINE_START = 6

#: Largest vertex set whose spectral nearest neighbours a k-d tree finds (beyond it, blocked matrix products).
KD_TREE_LIMIT = 6000


def functional_map(spectrum: Spectrum, T: np.ndarray, K: int, ids: np.ndarray | None = None) -> np.ndarray:
    """(K, K) matrix ``C`` of the self-map ``T`` in the first K eigenfunctions, ``Φ_K[T] ≈ Φ_K C``.

    Over all vertices it is ``Φ_Kᵀ S Φ_K[T]``; over a vertex sample ``ids`` it is the
    mass-weighted least-squares fit of ``Φ_K[T(i)] ≈ Φ_K(i) C`` on the sample
    (the same matrix when the sample is every vertex).
    """
    Phi = spectrum.eigenvectors[:, :K]
    if ids is None or len(ids) == len(Phi):
        return Phi.T @ (spectrum.mass[:, None] * Phi[T])
    root = np.sqrt(spectrum.mass[ids])[:, None]
    return np.linalg.lstsq(root * Phi[ids], root * Phi[T[ids]], rcond=None)[0]


def nearest_rows(queries: np.ndarray, points: np.ndarray, block: int = 2048) -> np.ndarray:
    """Index of the nearest row of ``points`` to each row of ``queries`` (Euclidean), by blocked BLAS products.

    In the hundreds of dimensions of a spectral embedding a k-d tree of many
    points degenerates to a slow exhaustive search; this one is exhaustive too,
    but in matrix products (20k points in 200 dimensions: seconds instead of a minute).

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


def point_map(spectrum: Spectrum, C: np.ndarray, ids: np.ndarray | None = None) -> np.ndarray:
    """The vertex map whose spectral rows best match ``Φ_K C``: ``T(i) = argmin_j ‖(Φ_K(j) − Φ_K(i) C) W‖``,
    with the Global Point Signature weights ``W`` (``spectral_weights``); ``i`` and ``j`` range over
    ``ids`` (all vertices by default). Returns vertex ids, one per ``i``."""
    K = C.shape[0]
    ids = np.arange(len(spectrum.mass)) if ids is None else ids
    Phi = spectrum.eigenvectors[ids, :K]
    w = spectral_weights(spectrum.eigenvalues[:K])
    if len(ids) <= KD_TREE_LIMIT:  # a k-d tree prunes well at this size (GPS weights shrink the high dimensions)
        return ids[cKDTree(Phi * w).query((Phi @ C) * w)[1]]
    return ids[nearest_rows((Phi @ C) * w, Phi * w)]


def symmetry_functional_map(spectrum: Spectrum, groups: np.ndarray, T: np.ndarray, K: int,
                            ids: np.ndarray | None = None) -> np.ndarray:
    """The isometry-constrained functional map of ``T`` on the first ``K`` eigenfunctions.

    An intrinsic symmetry maps every eigenspace onto itself by an orthogonal
    transformation, so its functional map is block diagonal along the groups,
    with orthogonal blocks (±1 for simple eigenvalues). Each block is the
    orthogonal matrix nearest (Procrustes) to the block of ``T``'s functional map
    (over the vertex sample ``ids``, see ``functional_map``).
    """
    raw = functional_map(spectrum, T, K, ids)
    C = np.zeros((K, K))
    for a, b in groups:
        if a >= K:
            break
        b = min(b, K)
        U, _, Wt = np.linalg.svd(raw[a:b, a:b])
        C[a:b, a:b] = U @ Wt
    return C


def nearest_involution(C: np.ndarray) -> np.ndarray:
    """The orthogonal involution nearest to ``C`` (Frobenius): ``sign`` of its symmetric part.

    A reflection's functional map is orthogonal (it preserves the L²(S) inner
    product) and its own inverse, so it is symmetric with eigenvalues ±1. The
    nearest such matrix to ``C`` is ``U sign(Λ) Uᵀ`` for ``(C + Cᵀ)/2 = U Λ Uᵀ``;
    it keeps any block-diagonal structure of ``C``.

    Examples
    --------
    >>> C = nearest_involution(np.array([[0.9, 0.2], [0.0, -1.1]]))
    >>> bool(np.allclose(C @ C, np.eye(2)) and np.allclose(C, C.T))
    True
    >>> (np.round(nearest_involution(np.diag([0.8, -0.3])), 6) + 0.0).tolist()  # + 0.0: no "-0.0"
    [[1.0, 0.0], [0.0, -1.0]]
    """
    w, U = np.linalg.eigh((C + C.T) / 2)
    return (U * np.where(w < 0, -1.0, 1.0)) @ U.T


def refine_mirror_map(spectrum: Spectrum, groups: np.ndarray, T: np.ndarray, start: int = REFINE_START,
                      stop: int | None = None, step: int = 2, constrained: int = 30, sample: int = SAMPLE
                      ) -> np.ndarray:
    """Refine a mirror map by a ZoomOut-style iteration (Melzi et al. 2019) restricted to involutions.

    Alternates between a functional map of the current point map and the point
    map of that functional map, growing the basis from ``start`` to ``stop``
    eigenfunctions by ``step``. Every functional map is replaced by the nearest
    orthogonal involution (``nearest_involution``): a mirror is its own inverse and
    preserves areas, so its functional map is symmetric with eigenvalues ±1. Up
    to ``constrained`` eigenfunctions it is also block diagonal along the groups
    (``symmetry_functional_map``), which keeps the map a symmetry of each
    eigenspace; beyond that the higher eigenfunctions of a shape that is only
    nearly symmetric may mix across groups. Point maps are nearest neighbours in the
    Global Point Signature (``point_map``). On meshes of more than ``sample`` vertices
    the iteration runs on an area-weighted vertex sample, and only the last
    functional map is turned into a map of every vertex. On the ten shared FAUST/TOSCA shapes
    (raw maps from ``--eps auto --select auto``, basis grown to 200) this raised the hit
    rate from 0.736–0.933 to 0.944–0.964 on FAUST and from 0.962–1.0 to 0.998–1.0 on
    TOSCA (``mirror_maps``).

    Examples
    --------
    >>> import gisif
    >>> from gisif.synthetic import creature
    >>> c = creature(2)
    >>> a = gisif.analyze(c.shape, k=40)
    >>> exact = refine_mirror_map(a.spectrum, a.groups, c.perms[1])  # the true mirror stays where it is
    >>> bool(np.mean(exact == c.perms[1]) > 0.95)
    True
    """
    stop = spectrum.k if stop is None else min(stop, spectrum.k)
    ids = sample_vertices(spectrum.mass, sample)
    T = T.copy()
    for K in range(start, stop + 1, step):
        if K <= constrained:
            C = symmetry_functional_map(spectrum, groups, T, K, ids)
        else:
            C = functional_map(spectrum, T, K, ids)
        C = nearest_involution(C)
        T[ids] = point_map(spectrum, C, ids)
    if len(ids) == len(T) or stop < start:
        return T
    return point_map(spectrum, C)  # every vertex, from the last functional map


def check_refine_k(refine_k: int) -> None:
    """Raise ``ParameterError`` unless ``refine_k`` reaches ``REFINE_START``, where the refinement starts.

    Examples
    --------
    >>> check_refine_k(200)
    >>> check_refine_k(4)
    Traceback (most recent call last):
    ...
    gisif.errors.ParameterError: refine_k = 4 must be at least 6 (the refinement starts from 6 eigenfunctions); pass a larger refine_k
    """
    if refine_k < REFINE_START:
        raise ParameterError(f"refine_k = {refine_k} must be at least {REFINE_START} (the refinement starts from "
                             f"{REFINE_START} eigenfunctions); pass a larger refine_k", arguments=("refine_k",))


def refinement_spectrum(analysis, k: int = REFINE_K, cache=None) -> Spectrum:
    """The first ``k`` eigenpairs of the analysis's operator: its own spectrum when it has them, else a new solve.

    ``k`` is capped at the number of vertices − 1.

    Examples
    --------
    >>> from gisif.synthetic import sphere
    >>> from gisif.analysis.pipeline import analyze
    >>> a = analyze(sphere(2).shape, k=10)
    >>> refinement_spectrum(a, 5).k, refinement_spectrum(a, 30).k
    (5, 30)
    """
    shape, params = analysis.shape, analysis.params
    k = min(k, shape.n_vertices - 1)
    if analysis.spectrum.k >= k:
        return analysis.spectrum.head(k)
    L, s = laplace_beltrami(shape, mass=params.mass, operator=params.operator)
    return cached_eigenpairs(shape, L, s, k, params.operator, params.mass, cache)


def mirror_maps(analysis, refine_k: int = REFINE_K, cache=None,
                progress: Callable[[str], None] | None = None, sample: int = SAMPLE) -> tuple[np.ndarray, np.ndarray]:
    """The raw mirror map of an analysis (SFD matches beyond ``EXCLUDE``·√area) and its refinement to ``refine_k``
    eigenpairs.

    Parameters
    ----------
    analysis : gisif.analysis.pipeline.Analysis
    refine_k : int
        Eigenpairs the refinement grows its basis to (``REFINE_K``; more than the
        analysis has costs one more solve, through ``cache`` when given).
    cache : gisif.spectral.cache.SpectrumCache, optional
    progress : callable, optional
        Called with the name of each stage as it starts.
    sample : int
        Meshes of more vertices refine on an area-weighted sample of this many (``refine_mirror_map``).

    Returns
    -------
    raw, refined : (n,) int arrays of vertex ids

    Examples
    --------
    >>> from gisif.synthetic import creature
    >>> from gisif.analysis.pipeline import analyze
    >>> c = creature(2)
    >>> raw, refined = mirror_maps(analyze(c.shape, k=40), refine_k=60)
    >>> bool(np.mean(refined == c.perms[1]) > 0.95)
    True
    """
    check_refine_k(refine_k)
    report = progress or (lambda stage: None)
    report("raw mirror map")
    raw = sfd_self_map(analysis.sfe, analysis.shape.V, EXCLUDE * np.sqrt(analysis.spectrum.area))
    report(f"spectrum for the refinement (k = {refine_k})")
    spectrum = refinement_spectrum(analysis, refine_k, cache)
    report("refinement")
    return raw, refine_mirror_map(spectrum, analysis.groups, raw, sample=sample)
