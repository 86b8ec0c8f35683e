"""The shift-invert eigensolvers behind ``gisif.spectral.spectrum.eigenpairs``, and their factorizations.

Two Krylov solvers share one factorization of ``L − σS``: the block Lanczos method with partial
reorthogonalization (``gisif.spectral.lanczos``, followed by a Rayleigh–Ritz step on ``(L, S)``) and
ARPACK's implicitly restarted Lanczos (``scipy.sparse.linalg.eigsh``). Neither certifies
completeness: ``eigenpairs`` counts and fills after them. ``scripts/checks/slicing.py`` uses the same
functions for its slices.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as sla

from ..errors import SolverError, named
from ..linalg import positive_definite_solver
from .lanczos import BLOCK_SIZE, NoConvergence, block_lanczos, lanczos_basis_cap, orthonormal_block

#: ARPACK's convergence tolerance (relative, on the shift-inverted Ritz values).
ARPACK_TOL = 1e-12

#: The methods of ``eigenpairs``: ``lanczos`` (block, partial reorthogonalization) and ``arpack``.
METHODS = ("lanczos", "arpack")

def lanczos_shift(mass: np.ndarray) -> float:
    """The shift below the spectrum: one Weyl spacing ``4π/area`` below λ₀ = 0, so ``L − σS`` is positive definite.

    A shift closer to 0 makes λ₀'s shift-inverted value dominate the others (100× at 1% of a
    spacing), and the loss of orthogonality of a Lanczos basis grows with that ratio: at one
    spacing the block solver reorthogonalized at 42 of 81 steps instead of 52 (80k vertices,
    k = 101), with the same basis size and the same pairs (docs/experiments/end_to_end.md).

    Examples
    --------
    >>> round(lanczos_shift(np.full(4, np.pi)), 6)  # area 4π: the unit sphere, λ₁ = 2
    -1.0
    """
    return -4 * np.pi / float(mass.sum())


def shifted_solver(L: sp.spmatrix, mass: np.ndarray, sigma: float):
    """A solver for ``(L − σS) X = B`` as a function of B (one or several columns): sparse Cholesky (CHOLMOD via
    cholespy), else SuperLU.

    ``σ < 0`` makes ``L − σS`` positive definite, so the Cholesky factor exists;
    SuperLU is the fallback when it cannot be computed.

    Examples
    --------
    >>> from gisif.synthetic import sphere
    >>> from gisif.spectral.operators import laplace_beltrami
    >>> L, s = laplace_beltrami(sphere(2).shape)
    >>> solve = shifted_solver(L, s, -0.1)
    >>> B = np.ones((len(s), 2))
    >>> bool(np.allclose((L + 0.1 * sp.diags(s)) @ solve(B), B))
    True
    """
    return positive_definite_solver(L - sigma * sp.diags(mass))


def ldl_solver(L: sp.spmatrix, mass: np.ndarray, sigma: float):
    """``b ↦ (L − σS)⁻¹ b`` by a sparse LDLᵀ factor (QDLDL, AMD ordering) and the number of negative pivots,
    which by Sylvester's law is the number of eigenvalues below ``σ`` (``gisif.spectral.spectrum.eigenvalue_count``).

    Raises
    ------
    SolverError
        If the factorization breaks down (``sigma`` is an eigenvalue to rounding).
    """
    import qdldl

    A = sp.csc_matrix(L - sigma * sp.diags(mass))
    try:
        factor = qdldl.Solver(A)
        _, pivots, _ = factor.factors()
    except (ValueError, RuntimeError) as exc:
        raise SolverError(f"the LDLᵀ factorization of L − σS at σ = {sigma:.6g} failed ({exc})") from exc
    if not np.isfinite(pivots).all() or np.any(pivots == 0):
        raise SolverError(f"the LDLᵀ factorization of L − σS at σ = {sigma:.6g} has a zero or non-finite pivot")

    def solve(b: np.ndarray) -> np.ndarray:
        if np.ndim(b) == 2:  # QDLDL solves one right-hand side at a time
            return np.column_stack([factor.solve(np.ascontiguousarray(column, dtype=np.float64)) for column in b.T])
        return factor.solve(np.ascontiguousarray(np.ravel(b), dtype=np.float64))

    return solve, int(np.count_nonzero(pivots < 0))


def lanczos_eigenpairs(solve, L: sp.spmatrix, mass: np.ndarray, k: int, below: int = 0,
                       seed: int = 0) -> tuple[np.ndarray, np.ndarray, dict] | None:
    """The ``k`` eigenpairs of ``L φ = λ S φ`` nearest ``σ`` by block Lanczos on ``S^½ (L − σS)⁻¹ S^½``, or None
    where it does not converge within ``lanczos_basis_cap``.

    ``solve`` applies ``(L − σS)⁻¹`` at the shift σ it was factored for (``shifted_solver``).
    ``below`` eigenvalues lie under ``σ`` (0 for a shift below the spectrum; the inertia of an
    interior shift's LDLᵀ otherwise): those and the ``k − below`` nearest above are wanted.
    The Ritz vectors are made S-orthonormal to working precision by a Rayleigh–Ritz step on
    ``(L, S)`` (``rayleigh_ritz``); the Lanczos basis itself is only semi-orthogonal.

    Returns
    -------
    values : (k,) ascending, vectors : (n, k), info : the run's record (``gisif.spectral.lanczos.block_lanczos``)
    """
    n = L.shape[0]
    root = np.sqrt(mass)[:, None]
    if lanczos_basis_cap(n, k) < k + 2 * BLOCK_SIZE:  # no room for a Krylov space beyond the wanted pairs
        return None

    def apply(Z: np.ndarray) -> np.ndarray:
        return root * solve(root * Z)

    try:
        _, Y, info = block_lanczos(apply, n, k, negatives=below, max_basis=lanczos_basis_cap(n, k), seed=seed)
    except NoConvergence:
        return None
    values, vectors = rayleigh_ritz(L, mass, Y)
    return values, vectors, info


def rayleigh_ritz(L: sp.spmatrix, mass: np.ndarray, Y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Eigenpairs of ``(L, S)`` in the span of ``S^{-½} Y``: ascending values and S-orthonormal vectors.

    Examples
    --------
    >>> from gisif.synthetic import sphere
    >>> from gisif.spectral.operators import laplace_beltrami
    >>> L, s = laplace_beltrami(sphere(2).shape)
    >>> values, vectors = rayleigh_ritz(L, s, np.sqrt(s)[:, None] * np.ones((len(s), 1)))
    >>> bool(abs(values[0]) < 1e-12), bool(np.isclose(vectors[:, 0] @ (s * vectors[:, 0]), 1.0))
    (True, True)
    """
    root = np.sqrt(mass)[:, None]
    Z, _ = orthonormal_block(Y, np.random.default_rng(0))
    X = Z / root
    del Z
    H = X.T @ (L @ X)
    values, rotation = np.linalg.eigh((H + H.T) / 2)
    return values, X @ rotation


def arpack_eigenpairs(solve, L: sp.spmatrix, mass: np.ndarray, k: int, sigma: float,
                      seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """The ``k`` eigenpairs nearest ``σ`` by ARPACK's shift-invert mode with the given ``(L − σS)⁻¹``."""
    n = L.shape[0]
    OPinv = sla.LinearOperator((n, n), matvec=solve, matmat=solve, dtype=np.float64)
    return arpack(L, mass, k, sigma, OPinv, np.random.default_rng(seed).standard_normal(n))


def arpack(L: sp.spmatrix, mass: np.ndarray, k: int, sigma: float, OPinv, v0: np.ndarray):
    """``scipy.sparse.linalg.eigsh`` in shift-invert mode at ``σ`` with ``OPinv`` and start ``v0``, ``ARPACK_TOL``;
    a failure is a ``SolverError``."""
    n = L.shape[0]
    try:
        return sla.eigsh(sp.csc_matrix(L), k=k, M=sp.diags(mass, format="csc"), sigma=sigma, which="LM",
                         tol=ARPACK_TOL, v0=v0, OPinv=OPinv)
    except (sla.ArpackNoConvergence, sla.ArpackError, RuntimeError, ValueError) as exc:
        raise SolverError(f"the eigensolver failed for {named('k')} = {k} on {n} vertices ({exc}); "
                          f"pass a smaller {named('k')}") from exc


def shift_invert_eigenpairs(solve, L: sp.spmatrix, mass: np.ndarray, k: int, sigma: float, method: str,
                            below: int = 0, seed: int = 0) -> tuple[np.ndarray, np.ndarray, str]:
    """The ``k`` eigenpairs nearest ``σ`` by ``method`` from one factorization ``solve``, and the method that gave
    them (``lanczos`` falls back to ``arpack`` where its basis would pass its cap)."""
    if method == "lanczos":
        found = lanczos_eigenpairs(solve, L, mass, k, below, seed)
        if found is not None:
            return found[0], found[1], "lanczos"
    values, vectors = arpack_eigenpairs(solve, L, mass, k, sigma, seed)
    return values, vectors, "arpack"
