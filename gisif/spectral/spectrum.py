"""The generalized eigenproblem ``L φ = λ S φ`` and the ``Spectrum`` value."""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as sla

from ..array_checks import real_array
from ..checks import choice, integer
from ..errors import ArgumentTypeError, ParameterError, ResourceError, SolverError, named
from ..system import available_memory_bytes
from ..shapes.shape import compact_repr
from ..threads import blas_threads
from .solvers import (ARPACK_TOL, METHODS, arpack, lanczos_shift, ldl_solver,
                      shift_invert_eigenpairs, shifted_solver)

__all__ = ["ARPACK_TOL", "METHODS", "Spectrum", "available_memory_bytes", "backward_errors", "certified_spectrum",
           "certify_complete", "eigenpairs", "eigenvalue_count", "lanczos_shift", "shifted_solver"]

#: Largest backward error accepted from the solver before it is reported as a failure.
MAX_BACKWARD_ERROR = 1e-8

#: Below this many vertices the problem is solved densely (LAPACK), which is exact and faster.
DENSE_LIMIT = 600

#: From this many vertices ``method="auto"`` is the block Lanczos solver (one thread), below it ARPACK (two where
#: idle): ARPACK faster at 9k, a tie at 12k, the block solver faster from 16k; chosen on FAUST 000 at 9k–20k vertices,
#: checked on TOSCA horse 0 at 9k–20k (docs/experiments/implementation_choices.md).
LANCZOS_MIN_VERTICES = 12_000


@dataclass(frozen=True, eq=False)
class Spectrum:
    """The smallest eigenpairs of ``L φ = λ S φ``.

    Attributes
    ----------
    eigenvalues : (k,) float array, ascending, the first ≈ 0
    eigenvectors : (n, k) float array with ``Φᵀ S Φ = I``
    mass : (n,) float array, the diagonal of ``S``
    info : dict
        What produced it: solver, k, shift, seconds, max backward error.

    Examples
    --------
    >>> Spectrum(np.zeros(2), np.ones((5, 2)), np.full(5, 0.2), {"solver": "dense"})
    <gisif.Spectrum(k=2, eigenvectors.shape=(5, 2), area=1, solver='dense')>
    """

    eigenvalues: np.ndarray
    eigenvectors: np.ndarray
    mass: np.ndarray
    info: dict = field(default_factory=dict)

    def __repr__(self) -> str:
        return compact_repr("Spectrum", k=self.k, eigenvectors=self.eigenvectors, area=self.area,
                            solver=self.info.get("solver"))

    @property
    def k(self) -> int:
        """Number of eigenpairs."""
        return len(self.eigenvalues)

    @property
    def area(self) -> float:
        """Total area, the sum of the mass."""
        return float(self.mass.sum())

    def head(self, k: int) -> "Spectrum":
        """The first ``k`` eigenpairs; a certified spectrum's head is certified, its count retaken below its top."""
        info = {**self.info, "k": k}
        if "count" in info and k < self.k:
            info["count_shift"] = count_shift(self.eigenvalues[:k], self.area)
            info["count"] = int(np.count_nonzero(self.eigenvalues[:k] < info["count_shift"]))
        return Spectrum(self.eigenvalues[:k], self.eigenvectors[:, :k], self.mass, info)


def backward_errors(L: sp.spmatrix, mass: np.ndarray, eigenvalues: np.ndarray, eigenvectors: np.ndarray) -> np.ndarray:
    """Normwise backward error of each eigenpair.

    ``‖Lφ − λSφ‖ / ((‖L‖₁ + |λ| ‖S‖₁) ‖φ‖)``: a value near machine precision
    means the pair is exact for a matrix pair within rounding of ``(L, S)``.
    Unlike ``‖Lφ − λSφ‖/‖Lφ‖`` it stays meaningful for ``λ₀ ≈ 0``.
    """
    R = L @ eigenvectors - (mass[:, None] * eigenvectors) * eigenvalues
    norm_L = float(abs(L).sum(axis=0).max())
    scale = (norm_L + np.abs(eigenvalues) * mass.max()) * np.linalg.norm(eigenvectors, axis=0)
    return np.linalg.norm(R, axis=0) / scale


def estimate_solver_bytes(n: int, k: int) -> int:
    """Rough peak memory of the eigensolve: the Lanczos basis (about 2.5k vectors), the result and its
    Rayleigh–Ritz copy, and the factor (the sizes measured: docs/experiments/implementation_choices.md).

    Examples
    --------
    >>> estimate_solver_bytes(10_000, 100) / 2**20 < 100
    True
    """
    factor = 8 * 40 * n * max(np.log2(max(n, 2)), 1.0)  # fill-in of a sparse factor of a surface mesh
    return int(8 * n * (5 * k + 100) + factor)


def estimate_solver_seconds(n: int, k: int) -> float:
    """Rough time of the eigensolve on one core: 0.8 s at 10k vertices and k = 100, growing as n^1.2 and k^1.5 (a
    model of the timings in docs/experiments/implementation_choices.md).

    Examples
    --------
    >>> 0.5 < estimate_solver_seconds(10_000, 100) < 1
    True
    """
    return 0.8 * (n / 1e4) ** 1.2 * (k / 100) ** 1.5


def check_memory(n: int, k: int) -> None:
    """Raise ``ResourceError`` before any large allocation if the solve would not fit in memory.

    The memory available honours the process's limits (``available_memory_bytes``).
    """
    need = estimate_solver_bytes(n, k)
    have = available_memory_bytes()
    if have is not None and need > 0.9 * have:
        raise ResourceError(
            f"computing {named('k')} = {k} eigenpairs of {n} vertices needs about {need / 2**30:.1f} GiB, "
            f"{have / 2**30:.1f} GiB are available; pass a smaller {named('k')} or decimate the mesh"
        )


#: The eigenvalue count is taken this far below the largest computed eigenvalue, relative to
#: ``max(λ, 4π/area)``: exactly repeated eigenvalues agree to ~1e-12, far inside it (so a
#: repeated eigenvalue that k cuts is not counted), and the count's own rounding (~1e-11
#: relative at 1.3M vertices) stays far outside it.
COUNT_MARGIN = 1e-6

#: Rounds of deflated re-solves that may fetch pairs the count says are missing.
MAX_FILL_ROUNDS = 20

#: Largest deviation of ``Φᵀ S Φ`` from the identity accepted from the solver.
MAX_GRAM_ERROR = 1e-8


def eigenvalue_count(L: sp.spmatrix, mass: np.ndarray, sigma: float) -> int:
    """Number of eigenvalues of ``L φ = λ S φ`` below ``sigma``, by Sylvester's law of inertia.

    ``L − σS`` is factored as ``P (I + N) D (I + N)ᵀ Pᵀ`` (QDLDL, a sparse LDLᵀ with
    an AMD ordering); by Sylvester's law its number of negative eigenvalues, which is
    the number of eigenvalues of the pencil below ``σ``, equals the number of
    negative entries of ``D``. The count does not depend on any eigenvector, so it
    reveals a pair that an eigensolver missed; residuals cannot.

    Parameters
    ----------
    L : (n, n) sparse, symmetric
    mass : (n,) positive lumped mass
    sigma : float, not an eigenvalue

    Returns
    -------
    int

    Raises
    ------
    SolverError
        If the factorization breaks down (``sigma`` is an eigenvalue to rounding).

    Examples
    --------
    >>> from gisif.synthetic import sphere
    >>> from gisif.spectral.operators import laplace_beltrami
    >>> L, s = laplace_beltrami(sphere(3).shape)
    >>> eigenvalue_count(L, s, 3.0), eigenvalue_count(L, s, 10.0)  # λ = 0, 2 (×3), 6 (×5)
    (4, 9)
    """
    return ldl_solver(L, mass, sigma)[1]


def eigenpairs(L: sp.spmatrix, mass: np.ndarray, k: int = 100, workers: int = 1,
               method: str = "auto") -> Spectrum:
    """The ``k`` smallest eigenpairs, certified complete by an eigenvalue count.

    Shift-invert Krylov iterations at a shift below 0 compute the pairs: on large meshes
    a block Lanczos method with partial reorthogonalization (``gisif.spectral.lanczos``:
    four solves at a time, the basis orthogonalized against itself only where an estimate
    says it has lost semi-orthogonality, then a Rayleigh–Ritz step on ``(L, S)``), else
    ARPACK. The shifted system is factored once, by sparse Cholesky (CHOLMOD through
    cholespy, cheaper a solve than SuperLU); meshes of at most ``DENSE_LIMIT``
    vertices are solved densely with LAPACK. Then ``eigenvalue_count`` at ``σ`` just below
    the largest computed eigenvalue must equal the number computed below ``σ``; where it is
    larger (a Krylov method with fewer start vectors than a multiplicity finds the other
    copies of an exactly repeated eigenvalue only through rounding, so it can miss one),
    the missing pairs are fetched by Lanczos on the operator with the found eigenvectors
    projected out, and the count is taken again.

    Parameters
    ----------
    L : (n, n) sparse, symmetric positive semidefinite stiffness
    mass : (n,) positive lumped mass
    k : number of eigenpairs, ``1 <= k < n``
    workers : int, optional
        BLAS threads the solve may use (1 by default: the same bits on an idle and a busy machine).
    method : {"auto", "lanczos", "arpack"}
        The Krylov solver; ``"auto"`` is ``"lanczos"`` from ``LANCZOS_MIN_VERTICES`` vertices,
        where it measured faster, ``"arpack"`` below (docs/experiments/end_to_end.md).
        ``"lanczos"`` falls back to ARPACK, from the same factorization, where its basis would
        outgrow ``gisif.spectral.lanczos.lanczos_basis_cap``.

    Returns
    -------
    Spectrum
        ``info`` says how completeness was certified: ``complete`` (True),
        ``certificate`` (``"inertia"``), ``count`` (eigenvalues below ``count_shift``,
        all of them computed), ``filled`` (pairs fetched after the count) and
        ``certify_seconds``; ``solver`` names the method that ran.

    Raises
    ------
    ParameterError
        If ``k`` is out of range, the mass is not positive or ``method`` is unknown.
    SolverError
        If the solver fails, an eigenpair is non-finite or inaccurate, or the count
        cannot be matched (the spectrum is never returned uncertified).

    Notes
    -----
    Both solvers stop at a relative residual of ``1e-12`` on the shift-inverted Ritz values
    (``ARPACK_TOL``): loose tolerances (1e-6 and above) can drop members of a cluster of
    repeated eigenvalues, which breaks that cluster's GISIF. The count costs one sparse
    LDLᵀ factorization (see ``docs/experiments/certified_spectra.md``).

    Examples
    --------
    >>> from gisif.synthetic import sphere
    >>> from gisif.spectral.operators import laplace_beltrami
    >>> spec = eigenpairs(*laplace_beltrami(sphere(3).shape), k=25)
    >>> np.round(spec.eigenvalues[16:], 1).tolist()  # l = 4: 19.5, nine times
    [19.5, 19.5, 19.5, 19.5, 19.5, 19.5, 19.5, 19.5, 19.5]
    >>> spec.info["complete"], spec.info["count"]  # all 21 below the top eigenvalue (19.51, ×4)
    (True, 21)
    """
    L, mass, k = _checked_problem(L, mass, k)
    n = L.shape[0]
    method = _checked_method(method, n)
    check_memory(n, k)
    workers = integer(workers, "workers", low=1)
    start = time.perf_counter()
    if n <= DENSE_LIMIT:
        solver, sigma = "lapack-dense", None
        values, vectors = _dense_eigenpairs(L, mass, k)
    else:
        sigma = lanczos_shift(mass)
        with blas_threads(workers):
            values, vectors, used = shift_invert_eigenpairs(shifted_solver(L, mass, sigma), L, mass, k, sigma, method)
        solver = f"{used}-shift-invert"
    return certified_spectrum(L, mass, k, values, vectors,
                              {"solver": solver, "k": k, "sigma": sigma, "seconds": time.perf_counter() - start})


def certified_spectrum(L: sp.spmatrix, mass: np.ndarray, k: int, values: np.ndarray, vectors: np.ndarray,
                       info: dict) -> Spectrum:
    """The ``k`` smallest eigenpairs from computed pairs ``values``/``vectors`` (any order, possibly fewer than
    ``k``): each checked, the next ones fetched where they fall short (``extended_pairs``), the whole certified
    complete by the count (``certify_complete``); ``info`` (how they were computed) completed with the
    certificate and the largest backward error. ``eigenpairs`` ends with it; so can any other way of computing
    pairs (``scripts/checks/slicing.py``).

    Raises
    ------
    SolverError
        If a pair is non-finite or inaccurate, or the count cannot be matched.
    """
    values, vectors, errors = _checked_pairs(L, mass, values, vectors)
    if len(values) < k:
        values, vectors, errors = extended_pairs(L, mass, values, vectors, k)
    checked = len(values)
    values, vectors, certificate = certify_complete(L, mass, values, vectors)
    fetched = len(values) > checked  # pairs were sorted in among the checked ones: the errors' order changed
    values, vectors = values[:k], vectors[:, :k]
    errors = backward_errors(L, mass, values, vectors) if fetched else errors[:k]
    info = {**info, "max_backward_error": float(errors.max()), **certificate}
    return Spectrum(values, vectors, mass, info)


def solver_of(n: int) -> str:
    """The solver ``eigenpairs`` runs by default on ``n`` vertices: ``"lapack-dense"``, ``"arpack"`` or
    ``"lanczos"`` (a key of ``gisif.threads.STAGE_THREADS``).

    Examples
    --------
    >>> solver_of(500), solver_of(5000), solver_of(80_000)
    ('lapack-dense', 'arpack', 'lanczos')
    """
    return "lapack-dense" if n <= DENSE_LIMIT else _checked_method("auto", n)


def _checked_method(method: str, n: int) -> str:
    """``method`` with ``"auto"`` resolved for ``n`` vertices (``LANCZOS_MIN_VERTICES``); an unknown one is a
    ``ParameterError``."""
    if choice(method, ("auto", *METHODS), "method") == "auto":
        return "lanczos" if n >= LANCZOS_MIN_VERTICES else "arpack"
    return method


def extended_pairs(L: sp.spmatrix, mass: np.ndarray, values: np.ndarray, vectors: np.ndarray,
                   k: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``values``/``vectors`` and the next ``k − len(values)`` smallest pairs not among them
    (``deflated_eigenpairs``), checked (``_checked_pairs``: with their backward errors)."""
    with blas_threads(1):
        solve = shifted_solver(L, mass, lanczos_shift(mass))
        new_values, new_vectors = deflated_eigenpairs(solve, L, mass, vectors, k - len(values))
    return _checked_pairs(L, mass, np.append(values, new_values), np.hstack([vectors, new_vectors]))


def count_shift(values: np.ndarray, area: float) -> float:
    """Where the count is taken: ``COUNT_MARGIN`` below the largest eigenvalue, relative to ``max(λ, 4π/area)``.

    Below it lies every computed eigenvalue except the largest and its exact repeats.

    Examples
    --------
    >>> 1.9 < count_shift(np.array([0.0, 2.0, 2.0]), 4 * np.pi) < 2.0
    True
    """
    top = float(values.max())
    return top - COUNT_MARGIN * max(abs(top), 4 * np.pi / area)


def certify_complete(L: sp.spmatrix, mass: np.ndarray, values: np.ndarray,
                     vectors: np.ndarray) -> tuple[np.ndarray, np.ndarray, dict]:
    """Pairs sorted, with every eigenvalue below the largest one, and how that was proved.

    Counts the eigenvalues below ``count_shift`` (``eigenvalue_count``); while the
    count exceeds the pairs found below it, fetches the missing ones with
    ``deflated_eigenpairs``. Returns as many pairs as given, or more when some were
    fetched (the caller keeps the smallest).

    Raises
    ------
    SolverError
        If the count is below the pairs found, or cannot be matched in ``MAX_FILL_ROUNDS``.
    """
    start = time.perf_counter()
    sigma = count_shift(values, float(mass.sum()))
    count = eigenvalue_count(L, mass, sigma)
    solve, filled = None, 0
    for _ in range(MAX_FILL_ROUNDS):
        found = int(np.count_nonzero(values < sigma))
        if count < found:
            raise SolverError(f"the eigenvalue count below {sigma:.6g} is {count}, fewer than the {found} "
                              "eigenpairs found there; the operator is not a symmetric positive semidefinite pair")
        if count == found:
            certificate = {"complete": True, "certificate": "inertia", "count": count, "count_shift": sigma,
                           "filled": filled, "certify_seconds": time.perf_counter() - start}
            return values, vectors, certificate
        solve = solve or shifted_solver(L, mass, lanczos_shift(mass))
        new_values, new_vectors = deflated_eigenpairs(solve, L, mass, vectors, count - found)
        below = new_values < sigma
        if not below.any():
            break
        values, vectors, _ = _checked_pairs(L, mass, np.append(values, new_values[below]),
                                            np.hstack([vectors, new_vectors[:, below]]))
        filled += int(below.sum())
    raise SolverError(f"{count} eigenvalues lie below {sigma:.6g} but only {found} eigenpairs were found there "
                      f"after {filled} more were fetched; the spectrum cannot be certified complete")


def deflated_eigenpairs(solve, L: sp.spmatrix, mass: np.ndarray, found: np.ndarray,
                        count: int) -> tuple[np.ndarray, np.ndarray]:
    """About ``count`` more of the smallest eigenpairs, S-orthogonal to the columns of ``found``.

    Lanczos on ``P (L − σS)⁻¹ S`` with ``P`` the S-orthogonal projector onto the
    complement of ``found``, from a fresh seeded random start: the found pairs have
    Ritz value 0 there, so the largest are the smallest eigenvalues not yet found.

    Parameters
    ----------
    solve : callable, ``b ↦ (L − σS)⁻¹ b`` at the Lanczos shift (``shifted_solver``)
    L, mass : the problem
    found : (n, j) S-orthonormal eigenvectors already computed
    count : int, how many to look for (at least 1)

    Returns
    -------
    values : (c,) float array, vectors : (n, c) S-orthonormal and S-orthogonal to ``found``
    """
    n = L.shape[0]
    sigma = lanczos_shift(mass)
    count = min(max(count, 1), n - found.shape[1] - 2)

    def project(x: np.ndarray) -> np.ndarray:
        return x - found @ (found.T @ (mass * x))

    def apply(b: np.ndarray) -> np.ndarray:
        return project(solve(np.ravel(b)))

    OPinv = sla.LinearOperator((n, n), matvec=apply, dtype=np.float64)
    v0 = project(np.random.default_rng(found.shape[1]).standard_normal(n))
    values, vectors = arpack(L, mass, count, sigma, OPinv, v0)
    vectors = np.column_stack([project(v) for v in vectors.T])  # rounding outside the complement
    gram = vectors.T @ (mass[:, None] * vectors)
    vectors = vectors @ np.linalg.inv(np.linalg.cholesky(gram)).T
    return values, vectors


def _checked_problem(L, mass, k) -> tuple[sp.spmatrix, np.ndarray, int]:
    """The problem ``(L, mass, k)`` as the solvers take it; bad types, sizes and values are refused."""
    if not sp.issparse(L) or L.ndim != 2 or L.shape[0] != L.shape[1]:
        raise ArgumentTypeError(f"{named('L')} must be a square scipy.sparse matrix, not {type(L).__name__}"
                                f"{' of shape ' + str(np.shape(L)) if hasattr(L, 'shape') else ''}; pass the "
                                "stiffness of gisif.laplace_beltrami (or scipy.sparse.csc_matrix(L))")
    n = L.shape[0]
    if L.dtype.kind not in "biuf":
        raise ArgumentTypeError(f"{named('L')} must hold real numbers, not {L.dtype}")
    mass = real_array(mass, "mass", 1, rows=n)
    k = integer(k, "k")
    _check_problem(L, mass, k)
    return L, mass, k


def _check_problem(L: sp.spmatrix, mass: np.ndarray, k: int) -> None:
    n = L.shape[0]
    if not 1 <= k < n:
        raise ParameterError(f"{named('k')} = {k} eigenpairs need 1 <= {named('k')} < number of vertices ({n}); "
                             f"pass {named('k')} <= {n - 1}")
    if not np.all(mass > 0):
        bad = np.flatnonzero(~(mass > 0))
        raise ParameterError(
            f"{len(bad)} vertices have zero or negative mass (first ids: {bad[:5].tolist()}); "
            "remove unreferenced vertices and degenerate faces"
        )
    if not (np.isfinite(mass).all() and np.isfinite(L.data).all()):
        raise SolverError("the operator has NaN or infinite entries; the mesh has degenerate faces")


def _checked_pairs(L, mass, values, vectors):
    """Finite, accurate, S-orthonormal pairs, sorted ascending, and their backward errors; else ``SolverError``."""
    if not (np.isfinite(values).all() and np.isfinite(vectors).all()):
        raise SolverError("the eigensolver returned NaN or infinite eigenpairs; the operator is likely degenerate")
    order = np.argsort(values)
    values, vectors = values[order], vectors[:, order]
    errors = backward_errors(L, mass, values, vectors)
    if errors.max() > MAX_BACKWARD_ERROR:
        j = int(errors.argmax())
        raise SolverError(
            f"eigenpair {j} did not converge (backward error {errors[j]:.1e} > {MAX_BACKWARD_ERROR:.0e}); "
            "check the mesh for degenerate faces"
        )
    gram_error = np.abs(vectors.T @ (mass[:, None] * vectors) - np.eye(len(values))).max()
    if gram_error > MAX_GRAM_ERROR:
        raise SolverError(f"the eigenvectors are not S-orthonormal (ΦᵀSΦ − I up to {gram_error:.1e})")
    return values, vectors, errors


def _dense_eigenpairs(L, mass, k):
    import scipy.linalg

    try:
        return scipy.linalg.eigh(L.toarray(), np.diag(mass), subset_by_index=[0, k - 1])
    except (np.linalg.LinAlgError, ValueError) as exc:
        raise SolverError(f"the dense eigensolver failed ({exc}); check the mesh for degenerate faces") from exc
