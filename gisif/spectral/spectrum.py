"""The generalized eigenproblem ``L φ = λ S φ`` and the ``Spectrum`` value."""

from __future__ import annotations

import os
import time
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as sla

from ..errors import ParameterError, ResourceError, SolverError
from ..shapes.shape import compact_repr
from ..threads import blas_threads, budget
from .slicing import SLICE_MARGIN, ldl_solver, slice_count, sliced_eigenpairs

#: Largest backward error accepted from the solver before it is reported as a failure.
MAX_BACKWARD_ERROR = 1e-8

#: Below this many vertices the problem is solved densely (LAPACK), which is exact and faster.
DENSE_LIMIT = 600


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
    """Rough peak memory of the eigensolve: the Lanczos basis (2k + 1 vectors), the result, and the factor.

    Examples
    --------
    >>> estimate_solver_bytes(10_000, 100) / 2**20 < 100
    True
    """
    factor = 8 * 40 * n * max(np.log2(max(n, 2)), 1.0)  # fill-in of a sparse factor of a surface mesh
    return int(8 * n * (3 * k + 10) + factor)


def estimate_solver_seconds(n: int, k: int) -> float:
    """Rough time of the eigensolve on one core: 0.8 s at 10k vertices and k = 100, growing as n^1.2 and k^1.5.

    Examples
    --------
    >>> 0.5 < estimate_solver_seconds(10_000, 100) < 1
    True
    """
    return 0.8 * (n / 1e4) ** 1.2 * (k / 100) ** 1.5


def available_memory_bytes() -> int | None:
    """Memory this process may still allocate, or None when unknown.

    The least of the machine's ``MemAvailable``, the room left under the process's
    ``RLIMIT_AS`` and ``RLIMIT_DATA`` (``ulimit -v``, ``ulimit -d``) and under its cgroup's
    memory limit (v2 ``memory.max``, v1 ``memory.limit_in_bytes``).

    Examples
    --------
    >>> available_memory_bytes() is None or available_memory_bytes() > 0
    True
    """
    known = [room for room in (_machine_available(), _rlimit_room(), _cgroup_room()) if room is not None]
    return max(min(known), 0) if known else None


def _machine_available() -> int | None:
    try:
        return _proc_field("/proc/meminfo", "MemAvailable:")
    except OSError:
        pass
    try:
        return os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):
        return None


def _proc_field(path: str, name: str) -> int | None:
    """A ``NAME: VALUE kB`` field of a /proc file, in bytes."""
    with open(path) as fh:
        for line in fh:
            if line.startswith(name):
                return int(line.split()[1]) * 1024
    return None


def _rlimit_room() -> int | None:
    """Room left under RLIMIT_AS (against the address space used) and RLIMIT_DATA (against the data segment)."""
    try:
        import resource
    except ImportError:
        return None
    rooms = []
    for limit, used in ((resource.RLIMIT_AS, "VmSize:"), (resource.RLIMIT_DATA, "VmData:")):
        soft = resource.getrlimit(limit)[0]
        if soft == resource.RLIM_INFINITY:
            continue
        try:
            rooms.append(soft - (_proc_field("/proc/self/status", used) or 0))
        except OSError:
            rooms.append(soft)
    return min(rooms) if rooms else None


def _cgroup_room() -> int | None:
    """Room left under this process's cgroup memory limit (v2, else v1), or None without one."""
    try:
        with open("/proc/self/cgroup") as fh:
            lines = fh.read().splitlines()
    except OSError:
        return None
    for line in lines:
        _, controllers, path = line.split(":", 2)
        if controllers == "":
            room = _limit_room(f"/sys/fs/cgroup{path}", "memory.max", "memory.current")
        elif "memory" in controllers.split(","):
            room = _limit_room(f"/sys/fs/cgroup/memory{path}", "memory.limit_in_bytes", "memory.usage_in_bytes")
        else:
            continue
        if room is not None:
            return room
    return None


def _limit_room(folder: str, limit_file: str, usage_file: str) -> int | None:
    try:
        with open(os.path.join(folder, limit_file)) as fh:
            limit = fh.read().strip()
        with open(os.path.join(folder, usage_file)) as fh:
            usage = int(fh.read().strip())
    except (OSError, ValueError):
        return None
    if limit == "max" or not limit.isdigit() or int(limit) >= 2**60:  # v1 writes "no limit" as a huge number
        return None
    return int(limit) - usage


def check_memory(n: int, k: int) -> None:
    """Raise ``ResourceError`` before any large allocation if the solve would not fit in memory.

    The memory available honours the process's limits (``available_memory_bytes``).
    """
    need = estimate_solver_bytes(n, k)
    have = available_memory_bytes()
    if have is not None and need > 0.9 * have:
        raise ResourceError(
            f"computing k = {k} eigenpairs of {n} vertices needs about {need / 2**30:.1f} GiB, "
            f"{have / 2**30:.1f} GiB are available; pass a smaller k or decimate the mesh", arguments=("k",)
        )


def affordable_slices(n: int, k: int, slices: int) -> int:
    """At most ``slices`` slices, as many as fit side by side in the memory available (each holds a factor and a
    Lanczos basis of its own; ``estimate_solver_bytes``).

    Examples
    --------
    >>> affordable_slices(80_000, 100, 2) in (1, 2)
    True
    """
    have = available_memory_bytes()
    while slices > 1 and have is not None and \
            slices * estimate_solver_bytes(n, k // slices + SLICE_MARGIN) + 8 * n * k > 0.8 * have:
        slices -= 1
    return slices


#: ARPACK's convergence tolerance (relative, on the shift-inverted Ritz values).
ARPACK_TOL = 1e-12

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


def eigenpairs(L: sp.spmatrix, mass: np.ndarray, k: int = 100, workers: int | None = None,
               slices: int | None = None) -> Spectrum:
    """The ``k`` smallest eigenpairs, certified complete by an eigenvalue count.

    Shift-invert Lanczos (ARPACK) at a shift just below 0 computes the pairs; the
    shifted system is solved with a sparse Cholesky factor (CHOLMOD through
    cholespy), which makes each Lanczos step about 3× cheaper than SuperLU; meshes
    of at most ``DENSE_LIMIT`` vertices are solved densely with LAPACK. Then
    ``eigenvalue_count`` at ``σ`` just below the largest computed eigenvalue must
    equal the number computed below ``σ``; where it is larger (single-vector Lanczos finds a
    second copy of an exactly repeated eigenvalue only through rounding, so it can
    miss one), the missing pairs are fetched by Lanczos on the operator with the
    found eigenvectors projected out, and the count is taken again.

    Parameters
    ----------
    L : (n, n) sparse, symmetric positive semidefinite stiffness
    mass : (n,) positive lumped mass
    k : number of eigenpairs, ``1 <= k < n``
    workers : int, optional
        Processes the solve may use (``gisif.threads.budget()`` by default: the idle
        cores). With two or more, meshes of ``SLICE_MIN_VERTICES`` or more are solved as
        ``k / SLICE_PAIRS`` slices side by side (``gisif.spectral.slicing``); the result
        is certified the same way.
    slices : int, optional
        Run exactly this many slices (on up to ``workers`` processes, in this one when
        ``workers`` is 1) instead of the choice above; for measurements.

    Returns
    -------
    Spectrum
        ``info`` says how completeness was certified: ``complete`` (True),
        ``certificate`` (``"inertia"``), ``count`` (eigenvalues below ``count_shift``,
        all of them computed), ``filled`` (pairs fetched after the count) and
        ``certify_seconds``.

    Raises
    ------
    ParameterError
        If ``k`` is out of range or the mass is not positive.
    SolverError
        If ARPACK fails, an eigenpair is non-finite or inaccurate, or the count
        cannot be matched (the spectrum is never returned uncertified).

    Notes
    -----
    ARPACK runs with ``tol=1e-12`` (``ARPACK_TOL``): loose tolerances (1e-6 and above)
    can drop members of a cluster of repeated eigenvalues, which breaks that cluster's
    GISIF; machine precision (``tol=0``) costs one more restart cycle for the same
    result (80k vertices, k = 100: 8.6 s against 6.9 s, residuals 3.1e-11 both, GISIFs
    equal to 3e-13). The count costs one sparse LDLᵀ factorization (80k vertices:
    0.23 s, about 4% of the solve; see ``docs/experiments/certified_spectra.md``).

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
    n = L.shape[0]
    _check_problem(L, mass, k)
    check_memory(n, k)
    workers = budget() if workers is None else max(1, int(workers))
    start = time.perf_counter()
    slices = affordable_slices(n, k, slice_count(n, k, workers)) if slices is None else max(1, int(slices))
    pieces = None
    if n <= DENSE_LIMIT:
        solver, sigma = "lapack-dense", None
        values, vectors = _dense_eigenpairs(L, mass, k)
    elif slices > 1:
        solver, sigma = "arpack-shift-invert-sliced", lanczos_shift(mass)
        values, vectors, pieces = sliced_eigenpairs(L, mass, k, slices, workers)
    else:
        solver = "arpack-shift-invert"
        sigma = lanczos_shift(mass)
        with blas_threads(workers):
            values, vectors = _shift_invert_eigenpairs(shifted_solver(L, mass, sigma), L, mass, k, sigma)
    seconds = time.perf_counter() - start
    values, vectors = _checked_pairs(L, mass, values, vectors)
    if len(values) < k:  # the slices fell short of k: the next pairs, as the count's fill fetches them
        values, vectors = extended_pairs(L, mass, values, vectors, k)
    values, vectors, certificate = certify_complete(L, mass, values, vectors)
    values, vectors = values[:k], vectors[:, :k]
    info = {
        "solver": solver,
        "k": k,
        "sigma": sigma,
        "seconds": seconds,
        "max_backward_error": float(backward_errors(L, mass, values, vectors).max()),
        **certificate,
        **({"slices": pieces} if pieces else {}),
    }
    return Spectrum(values, vectors, mass, info)


def extended_pairs(L: sp.spmatrix, mass: np.ndarray, values: np.ndarray, vectors: np.ndarray,
                   k: int) -> tuple[np.ndarray, np.ndarray]:
    """``values``/``vectors`` and the next ``k − len(values)`` smallest pairs not among them (``deflated_eigenpairs``)."""
    with blas_threads(1):
        solve = shifted_solver(L, mass, lanczos_shift(mass))
        new_values, new_vectors = deflated_eigenpairs(solve, L, mass, vectors, k - len(values))
    return _checked_pairs(L, mass, np.append(values, new_values), np.hstack([vectors, new_vectors]))


def lanczos_shift(mass: np.ndarray) -> float:
    """The Lanczos shift: just below λ₀ = 0 (1% of the Weyl spacing), so ``L − σS`` is positive definite."""
    return -1e-2 * 4 * np.pi / float(mass.sum())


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
        values, vectors = _checked_pairs(L, mass, np.append(values, new_values[below]),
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
    values, vectors = _arpack(L, mass, count, sigma, OPinv, v0)
    vectors = np.column_stack([project(v) for v in vectors.T])  # rounding outside the complement
    gram = vectors.T @ (mass[:, None] * vectors)
    vectors = vectors @ np.linalg.inv(np.linalg.cholesky(gram)).T
    return values, vectors


def _check_problem(L: sp.spmatrix, mass: np.ndarray, k: int) -> None:
    n = L.shape[0]
    if not 1 <= k < n:
        raise ParameterError(f"k = {k} eigenpairs need 1 <= k < number of vertices ({n}); pass k <= {n - 1}",
                             arguments=("k",))
    if not np.all(mass > 0):
        bad = np.flatnonzero(~(mass > 0))
        raise ParameterError(
            f"{len(bad)} vertices have zero or negative mass (first ids: {bad[:5].tolist()}); "
            "remove unreferenced vertices and degenerate faces"
        )
    if not (np.isfinite(mass).all() and np.isfinite(L.data).all()):
        raise SolverError("the operator has NaN or infinite entries; the mesh has degenerate faces")


def _checked_pairs(L, mass, values, vectors):
    """Finite, accurate, S-orthonormal pairs, sorted ascending; else ``SolverError``."""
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
    return values, vectors


def _dense_eigenpairs(L, mass, k):
    import scipy.linalg

    try:
        return scipy.linalg.eigh(L.toarray(), np.diag(mass), subset_by_index=[0, k - 1])
    except (np.linalg.LinAlgError, ValueError) as exc:
        raise SolverError(f"the dense eigensolver failed ({exc}); check the mesh for degenerate faces") from exc


def shifted_solver(L: sp.spmatrix, mass: np.ndarray, sigma: float):
    """A solver for ``(L − σS) x = b`` as a function of b: sparse Cholesky (CHOLMOD via cholespy), else SuperLU.

    ``σ < 0`` makes ``L − σS`` positive definite, so the Cholesky factor exists;
    SuperLU is the fallback when it cannot be computed.

    Examples
    --------
    >>> from gisif.synthetic import sphere
    >>> from gisif.spectral.operators import laplace_beltrami
    >>> L, s = laplace_beltrami(sphere(2).shape)
    >>> solve = shifted_solver(L, s, -0.1)
    >>> b = np.ones(len(s))
    >>> bool(np.allclose((L + 0.1 * sp.diags(s)) @ solve(b), b))
    True
    """
    from ..shapes.geodesics import positive_definite_solver

    return positive_definite_solver(L - sigma * sp.diags(mass))


def _shift_invert_eigenpairs(solve, L, mass, k, sigma):
    n = L.shape[0]
    OPinv = sla.LinearOperator((n, n), matvec=solve, matmat=solve, dtype=np.float64)
    v0 = np.random.default_rng(0).standard_normal(n)
    return _arpack(L, mass, k, sigma, OPinv, v0)


def _arpack(L, mass, k, sigma, OPinv, v0):
    n = L.shape[0]
    try:
        return sla.eigsh(sp.csc_matrix(L), k=k, M=sp.diags(mass, format="csc"), sigma=sigma, which="LM",
                         tol=ARPACK_TOL, v0=v0, OPinv=OPinv)
    except (sla.ArpackNoConvergence, sla.ArpackError, RuntimeError, ValueError) as exc:
        raise SolverError(f"the eigensolver failed for k = {k} on {n} vertices ({exc}); "
                          "pass a smaller k", arguments=("k",)) from exc
