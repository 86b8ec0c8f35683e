"""Functional maps of self-maps and their projections onto the maps a symmetry can have.

An intrinsic symmetry ``T`` maps every eigenspace of the Laplace–Beltrami operator onto
itself by an orthogonal transformation: its functional map ``C`` (``Φ[T] = Φ C``) is block
diagonal along the eigenvalue groups, with orthogonal blocks (±1 for a simple eigenvalue;
Ovsjanikov et al. 2008). A reflection is moreover its own inverse, so ``C`` is a symmetric
orthogonal matrix, an *involution*. The projections here give the nearest such matrices.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg

from ...spectral.spectrum import Spectrum


def functional_map(spectrum: Spectrum, T: np.ndarray, K: int, ids: np.ndarray | None = None,
                   gram: np.ndarray | None = None) -> np.ndarray:
    """(K, K) matrix ``C`` of the self-map ``T`` in the first K eigenfunctions, ``Φ_K[T] ≈ Φ_K C``.

    Over all vertices it is ``Φ_Kᵀ S Φ_K[T]``; over a vertex sample ``ids`` it is the
    mass-weighted least-squares fit of ``Φ_K[T(i)] ≈ Φ_K(i) C`` on the sample
    (the same matrix when the sample is every vertex), by the normal equations with the sample's
    ``gram`` matrix (``sample_gram``, computed here when not given).

    Examples
    --------
    >>> from gisif.synthetic import creature
    >>> from gisif.spectral.operators import laplace_beltrami
    >>> from gisif.spectral.spectrum import eigenpairs
    >>> c = creature(1)
    >>> spectrum = eigenpairs(*laplace_beltrami(c.shape), 10)
    >>> C = functional_map(spectrum, c.perms[1], 10)
    >>> bool(np.allclose(C @ C.T, np.eye(10), atol=1e-8))
    True
    """
    Phi = spectrum.eigenvectors[:, :K]
    if ids is None or len(ids) == len(Phi):
        return Phi.T @ (spectrum.mass[:, None] * Phi[T])
    gram = sample_gram(spectrum, ids, K) if gram is None else gram[:K, :K]
    rhs = Phi[ids].T @ (spectrum.mass[ids, None] * Phi[T[ids]])
    return scipy.linalg.solve(gram, rhs, assume_a="pos")


def sample_gram(spectrum: Spectrum, ids: np.ndarray, K: int) -> np.ndarray:
    """``Φ_K(ids)ᵀ S(ids) Φ_K(ids)``: the first K eigenfunctions' mass-weighted inner products on a vertex sample
    (the identity on every vertex); its leading blocks serve every smaller K.

    Examples
    --------
    >>> import gisif.synthetic
    >>> spectrum = gisif.analyze(gisif.synthetic.creature(1).shape, k=10).spectrum
    >>> bool(np.allclose(sample_gram(spectrum, np.arange(338), 10), np.eye(10)))
    True
    """
    Phi = spectrum.eigenvectors[ids, :K]
    return Phi.T @ (spectrum.mass[ids, None] * Phi)


def nearest_orthogonal(C: np.ndarray) -> np.ndarray:
    """The orthogonal matrix nearest to ``C`` (Procrustes: ``U Vᵀ`` of its SVD).

    LAPACK's divide-and-conquer SVD (``gesdd``), else the QR-iteration one (``gesvd``) where the first does not
    converge: a nearly singular fit (condition 1e17, a 70 × 70 block on the 338-vertex cone) made ``gesdd``
    fail under OpenBLAS's Sandybridge kernels.

    Examples
    --------
    >>> Q = nearest_orthogonal(np.array([[2.0, 0.1], [0.0, 0.5]]))
    >>> bool(np.allclose(Q @ Q.T, np.eye(2)))
    True
    """
    try:
        U, _, Wt = scipy.linalg.svd(C, lapack_driver="gesdd")
    except np.linalg.LinAlgError:
        U, _, Wt = scipy.linalg.svd(C, lapack_driver="gesvd")
    return U @ Wt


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


def group_blocks(groups: np.ndarray, K: int, constrained: int) -> list[tuple[int, int]]:
    """Diagonal blocks of a ``K``-dimensional functional map: one per eigenvalue group that ends within
    ``min(K, constrained)`` eigenfunctions, then one block for the rest.

    Examples
    --------
    >>> group_blocks(np.array([[0, 1], [1, 3], [3, 4], [4, 7]]), 7, 4)
    [(0, 1), (1, 3), (3, 4), (4, 7)]
    >>> group_blocks(np.array([[0, 1], [1, 3], [3, 4], [4, 7]]), 7, 2)
    [(0, 1), (1, 7)]
    """
    top = min(K, constrained)
    blocks = [(int(a), int(b)) for a, b in groups if b <= top]
    head = blocks[-1][1] if blocks else 0
    return blocks + ([(head, K)] if head < K else [])


def blockwise(C: np.ndarray, blocks: list[tuple[int, int]], project) -> np.ndarray:
    """``project`` applied to each diagonal block of ``C``; zero off the blocks.

    Examples
    --------
    >>> blockwise(np.ones((3, 3)), [(0, 1), (1, 3)], lambda B: 2 * B).tolist()
    [[2.0, 0.0, 0.0], [0.0, 2.0, 2.0], [0.0, 2.0, 2.0]]
    """
    X = np.zeros_like(C)
    for a, b in blocks:
        X[a:b, a:b] = project(C[a:b, a:b])
    return X


def block_orthogonal(C: np.ndarray, groups: np.ndarray, constrained: int) -> np.ndarray:
    """The nearest block-orthogonal matrix: orthogonal blocks along the groups up to ``constrained``
    eigenfunctions, one orthogonal block beyond (the higher eigenvalues of a shape that is only nearly
    symmetric split and mix).

    Examples
    --------
    >>> C = np.array([[0.9, 0.3, 0.0], [0.2, 1.1, 0.1], [0.0, 0.1, -0.8]])
    >>> X = block_orthogonal(C, np.array([[0, 1], [1, 3]]), 3)
    >>> (np.round(X, 6) + 0.0)[0].tolist()
    [1.0, 0.0, 0.0]
    """
    return blockwise(C, group_blocks(groups, len(C), constrained), nearest_orthogonal)


def symmetry_functional_map(spectrum: Spectrum, groups: np.ndarray, T: np.ndarray, K: int, constrained: int,
                            ids: np.ndarray | None = None) -> np.ndarray:
    """The functional map of ``T`` on ``K`` eigenfunctions projected by ``block_orthogonal``.

    Examples
    --------
    >>> import gisif.synthetic
    >>> s = gisif.synthetic.star(2)
    >>> a = gisif.analyze(s.shape, k=40)
    >>> C = symmetry_functional_map(a.spectrum, a.groups, s.perms[2], 40, 30)
    >>> bool(np.allclose(C @ C.T, np.eye(40)) and np.allclose(a.spectrum.eigenvectors[s.perms[2]],
    ...                                                       a.spectrum.eigenvectors @ C))
    True
    """
    return block_orthogonal(functional_map(spectrum, T, K, ids), groups, constrained)
