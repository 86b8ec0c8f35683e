"""Check: would a block Krylov–Schur solver beat ARPACK for the smallest k = 100 eigenpairs (issue 22)?

ARPACK orthogonalizes each new Lanczos vector against its basis one vector at a time (BLAS-2,
memory-bound). The alternative measured here applies the shift-inverted operator
``S^½ (L − σS)⁻¹ S^½`` to a block of ``b`` vectors at once (one CHOLMOD solve with ``b`` right-hand
sides, through cholespy), orthogonalizes the block against the whole basis by block Gram–Schmidt
(BLAS-3; a second pass where a column lost more than 30% of its norm, ARPACK's DGKS test), and
restarts Krylov–Schur style, keeping the ``k + (m − k)/2`` best (rounded down to whole blocks) Ritz
vectors of an ``m``-vector basis, until every wanted Ritz pair has a residual below ``1e-12 · |θ|``
(ARPACK's ``tol``). Both run on one thread from the same factorization at the same
shift; seconds are split into solves, orthogonalization and restarts. Nothing here is used by the
library: the table decides whether it should be.

For FAUST 000 Loop-subdivided to 20k and 80k vertices (``bench_end_to_end.mesh_file``). Reported:
seconds, solves, the largest backward error and the largest eigenvalue difference to ARPACK relative
to λ_max. Results: ``benchmarks/block_lanczos.{csv,json}``; see docs/experiments/end_to_end.md.

Run: ``OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 python scripts/check_block_lanczos.py [--sizes 20k,80k]``.
"""

from __future__ import annotations

import time

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as sla
from bench_end_to_end import mesh_arguments, subdivided_operators
from common import ROOT, experiment_parser, write_rows

from gisif.spectral.spectrum import ARPACK_TOL, backward_errors, lanczos_shift

K = 100
#: (block size, basis size) pairs measured.
CONFIGURATIONS = [(8, 240), (16, 320), (32, 512)]


def block_orthonormalized(Q: np.ndarray, W: np.ndarray, rng) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``W`` orthogonalized against the columns of ``Q`` by block Gram–Schmidt, then QR.

    A second pass runs only where a column lost more than 30% of its norm in the first (the DGKS
    test ARPACK applies per vector). Returns the coefficients ``C`` (``Qᵀ W`` of the passes), the new
    orthonormal block and ``R``; a rank-deficient block raises (the random start makes it
    improbable, and the measurement would not be valid).
    """
    C = np.zeros((Q.shape[1], W.shape[1]))
    before = np.linalg.norm(W, axis=0)
    for _ in range(2):
        c = Q.T @ W
        W = W - Q @ c
        C += c
        after = np.linalg.norm(W, axis=0)
        if (after >= 0.7 * before).all():
            break
        before = after
    block, R = np.linalg.qr(W)
    scale = np.abs(np.diag(R))
    if (scale <= 1e-10 * max(scale.max(), 1e-300)).any():
        raise RuntimeError("rank-deficient block")
    return C, block, R


def block_krylov_schur(apply, n: int, k: int, block: int, basis: int, seed: int = 0, max_restarts: int = 50):
    """The ``k`` largest-magnitude eigenpairs of the symmetric operator ``apply`` and the time per part."""
    rng = np.random.default_rng(seed)
    m = -(-basis // block) * block
    Q = np.empty((n, m + block))
    H = np.zeros((m + block, m))
    Q[:, :block] = np.linalg.qr(rng.standard_normal((n, block)))[0]
    seconds = {"solve": 0.0, "orthogonalize": 0.0, "restart": 0.0}
    j, solves = 0, 0
    for _ in range(max_restarts):
        while j < m:
            start = time.perf_counter()
            W = apply(Q[:, j:j + block])
            middle = time.perf_counter()
            C, Q[:, j + block:j + 2 * block], H[j + block:j + 2 * block, j:j + block] = \
                block_orthonormalized(Q[:, :j + block], W, rng)
            H[:j + block, j:j + block] = C
            seconds["solve"] += middle - start
            seconds["orthogonalize"] += time.perf_counter() - middle
            j, solves = j + block, solves + block
        theta, S = np.linalg.eigh((H[:m] + H[:m].T) / 2)
        order = np.argsort(-np.abs(theta))
        theta, S = theta[order], S[:, order]
        residuals = np.linalg.norm(H[m:] @ S[:, :k], axis=0)
        if (residuals <= ARPACK_TOL * np.abs(theta[:k])).all():
            return theta[:k], Q[:, :m] @ S[:, :k], solves, seconds
        start = time.perf_counter()
        p = min(m - block, k + (m - k) // 2) // block * block
        coupling = H[m:] @ S[:, :p]
        Q[:, :p], Q[:, p:p + block] = Q[:, :m] @ S[:, :p], Q[:, m:].copy()
        H[:] = 0.0
        H[:p, :p], H[p:p + block, :p] = np.diag(theta[:p]), coupling
        j = p
        seconds["restart"] += time.perf_counter() - start
    raise RuntimeError(f"no convergence in {max_restarts} restarts")


def main() -> None:
    from cholespy import CholeskySolverD, MatrixType

    parser = experiment_parser(__doc__, ROOT / "benchmarks")
    mesh_arguments(parser, "20k,80k")
    args = parser.parse_args()
    rows = []
    for _, L, mass in subdivided_operators(args):
        n, sigma, root = L.shape[0], lanczos_shift(mass), np.sqrt(mass)
        A = sp.csc_matrix(L - sigma * sp.diags(mass))
        factor = CholeskySolverD(n, A.indptr.astype(np.int32), A.indices.astype(np.int32), A.data, MatrixType.CSC)

        def solve(b: np.ndarray) -> np.ndarray:
            x = np.zeros_like(b)
            factor.solve(np.ascontiguousarray(b), x)
            return x

        start = time.perf_counter()
        OPinv = sla.LinearOperator((n, n), matvec=solve, dtype=np.float64)
        reference, _ = sla.eigsh(L, k=K, M=sp.diags(mass), sigma=sigma, which="LM", tol=ARPACK_TOL, OPinv=OPinv,
                                 v0=np.random.default_rng(0).standard_normal(n))
        reference = np.sort(reference)
        rows.append({"vertices": n, "solver": "arpack", "seconds": round(time.perf_counter() - start, 2)})
        print(rows[-1], flush=True)
        for block, basis in CONFIGURATIONS:
            start = time.perf_counter()
            theta, Y, solves, parts = block_krylov_schur(lambda Z: root[:, None] * solve(root[:, None] * Z),
                                                         n, K, block, basis)
            seconds = time.perf_counter() - start
            values, vectors = sigma + 1 / theta, Y / root[:, None]
            order = np.argsort(values)
            values, vectors = values[order], vectors[:, order]
            rows.append({"vertices": n, "solver": f"block {block}, basis {basis}", "seconds": round(seconds, 2),
                         "solves": solves, **{f"{part}_s": round(s, 2) for part, s in parts.items()},
                         "max_backward_error": float(backward_errors(L, mass, values, vectors).max()),
                         "max_eigenvalue_difference": float(np.abs(values - reference).max() / reference.max())})
            print(rows[-1], flush=True)
            write_rows(rows, args.out, "block_lanczos")
    write_rows(rows, args.out, "block_lanczos")


if __name__ == "__main__":
    main()
