"""Block Lanczos with partial reorthogonalization: the extreme eigenpairs of a symmetric operator.

The operator is applied to ``BLOCK_SIZE`` vectors at once (one multi-right-hand-side solve in
shift-invert use). Each new block is orthogonalized against the two blocks before it only; its
loss of orthogonality against the older ones is not computed but *estimated*, by the block form
of Simon's ω-recurrence (Simon 1984; Grimes, Lewis & Simon 1994), and the block is
orthogonalized against the whole basis only when the estimate crosses ``√ε`` (then the next block
too, as Simon's PRO does). The basis stays semi-orthogonal, which keeps the Ritz values accurate to
working precision; the Ritz vectors are orthonormalized afterwards by the caller's Rayleigh–Ritz
step. Blocks are orthonormalized by CholQR2 (Householder QR where the block is ill-conditioned).
There is no restart: the basis grows until the wanted Ritz pairs converge or it reaches the cap the
caller gives (measured in docs/experiments/end_to_end.md).
"""

from __future__ import annotations

import time

import numpy as np
import scipy.linalg

EPS = float(np.finfo(float).eps)

#: Vectors per block (measured: 4 against 2, 6 and 8; docs/experiments/end_to_end.md).
BLOCK_SIZE = 4

#: Relative residual ``‖OP y − θ y‖ / |θ|`` at which a Ritz pair has converged (ARPACK's ``tol`` in gisif).
TOLERANCE = 1e-12


#: The block Lanczos basis may grow to ``BASIS_PER_PAIR · k + BASIS_EXTRA`` vectors (beyond it
#: ``gisif.spectral.solvers`` falls back to ARPACK, which restarts). Measured need without restart, k = 5…300:
#: 2.3k + 60 (FAUST 000 subdivided, the star) to 2.6k + 100 (the
#: exact sphere(4)); the cap is about 1.5× that (docs/experiments/end_to_end.md).
BASIS_PER_PAIR = 4
BASIS_EXTRA = 200


def lanczos_basis_cap(n: int, k: int) -> int:
    """The most basis vectors a block Lanczos run for ``k`` pairs may hold: ``BASIS_PER_PAIR · k + BASIS_EXTRA``,
    at most ``n``.

    Examples
    --------
    >>> lanczos_basis_cap(80_000, 101), lanczos_basis_cap(700, 120)
    (604, 680)
    """
    return int(min(n, BASIS_PER_PAIR * k + BASIS_EXTRA))


class NoConvergence(RuntimeError):
    """The wanted Ritz pairs did not converge within the basis cap (the caller falls back to a restarted solver)."""


def orthonormal_block(W: np.ndarray, rng: np.random.Generator,
                      basis: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """``Q, R`` with ``W = Q R``, ``Qᵀ Q = I`` and ``R`` upper triangular: CholQR2, or Householder QR where
    the Gram matrix is too ill-conditioned for Cholesky.

    A column that is numerically in the span of the others (an invariant subspace was found)
    gives a zero row of ``R``; its column of ``Q`` is replaced by a random direction orthogonal
    to ``basis`` and to the rest of the block, so that the recurrence goes on.

    Examples
    --------
    >>> rng = np.random.default_rng(0)
    >>> W = rng.standard_normal((50, 4))
    >>> Q, R = orthonormal_block(W, rng)
    >>> bool(np.allclose(Q @ R, W) and np.allclose(Q.T @ Q, np.eye(4)))
    True
    >>> Q, R = orthonormal_block(np.column_stack([W[:, :3], W[:, 0]]), rng)  # rank 3
    >>> bool(np.allclose(Q.T @ Q, np.eye(4))), bool(abs(R[3, 3]) < 1e-12)
    (True, True)
    """
    R = np.eye(W.shape[1])
    for _ in range(2):
        gram = W.T @ W
        scale = np.sqrt(np.diag(gram)).max(initial=0.0)
        try:
            C = np.linalg.cholesky(gram).T
        except np.linalg.LinAlgError:
            C = None
        if C is None or np.abs(np.diag(C)).min() <= np.sqrt(EPS) * scale:
            return _householder_block(W, R, rng, basis)
        W = W @ scipy.linalg.solve_triangular(C, np.eye(len(C)))  # W C⁻¹ by the b × b inverse: 2.5× faster than a solve
        R = C @ R
    return W, R


def _householder_block(W, R, rng, basis):
    Q, C = np.linalg.qr(W)
    scale = np.abs(np.diag(C)).max(initial=0.0)
    deficient = np.flatnonzero(np.abs(np.diag(C)) <= 1e3 * EPS * max(scale, np.finfo(float).tiny))
    for column in deficient:
        C[column, column:] = 0.0
        fresh = rng.standard_normal(W.shape[0])
        for _ in range(2):
            for other in (basis, np.delete(Q, column, axis=1)):
                if other is not None and other.shape[1]:
                    fresh -= other @ (other.T @ fresh)
        norm = np.linalg.norm(fresh)
        if norm <= np.sqrt(EPS) * np.sqrt(len(fresh)):
            raise NoConvergence("the basis spans the whole space; no new direction is left")
        Q[:, column] = fresh / norm
    return Q, C @ R


def block_lanczos(apply, n: int, k: int, negatives: int = 0, block: int = BLOCK_SIZE, max_basis: int | None = None,
                  seed: int = 0, tol: float = TOLERANCE) -> tuple[np.ndarray, np.ndarray, dict]:
    """``k`` extreme eigenpairs of the symmetric ``apply``: its ``negatives`` smallest and ``k − negatives`` largest.

    Parameters
    ----------
    apply : callable, ``(n, b)`` array ↦ operator times it
    n : int, the dimension
    k : int, pairs wanted
    negatives : int
        How many of them are the most negative ones (0: the ``k`` largest; a shift-inverted
        operator at an interior shift has the eigenvalues below the shift there).
    block : int, vectors per block
    max_basis : int, optional
        At most this many basis vectors (default ``lanczos_basis_cap(n, k)``); beyond, ``NoConvergence``.
    seed : int, of the random starting block
    tol : float, relative residual of a converged Ritz pair

    Returns
    -------
    theta : (k,) Ritz values, ``Y`` : (n, k) Ritz vectors (orthonormal to about ``√ε``), info : dict
        ``steps``, ``basis``, ``reorthogonalizations``, ``checks`` and seconds per part.

    Examples
    --------
    >>> A = np.diag(1 / np.arange(1.0, 301.0))  # as shift-inverted eigenvalues 1, 2, 3, … look
    >>> theta, Y, info = block_lanczos(lambda Z: A @ Z, 300, 5)
    >>> (1 / np.sort(theta)[::-1]).round(8).tolist()
    [1.0, 2.0, 3.0, 4.0, 5.0]
    """
    rng = np.random.default_rng(seed)
    max_basis = max(min(n, max_basis or lanczos_basis_cap(n, k)), k + block)
    state = _State(n, k, block, max_basis // block, rng)
    state.Q[:, :block], _ = orthonormal_block(rng.standard_normal((n, block)), rng)
    next_check = -(-(k + block) // block) - 1
    for j in range(state.steps_cap):
        state.step(apply, j)
        if j >= next_check:
            result = _converged(state, j, negatives, tol)
            if isinstance(result, tuple):
                return result
            next_check = min(result, state.steps_cap - 1)
    raise NoConvergence(f"{k} Ritz pairs did not converge in a basis of {state.steps_cap * block} vectors")


class _State:
    """The basis, the block tridiagonal matrix and the ω estimates of one run."""

    def __init__(self, n, k, block, steps_cap, rng):
        self.n, self.k, self.block, self.steps_cap, self.rng = n, k, block, steps_cap, rng
        self.Q = np.empty((n, (steps_cap + 1) * block), order="F")
        self.A, self.B, self.norms = [], [], []
        self.noise = EPS * np.sqrt(n) / 2  # rounding per step, relative to the local norm of T (Simon; Larsen)
        self.omega = np.zeros((0, block, block))  # W_{i,j} ≈ Q_iᵀ Q_j, i < j, for the current j
        self.omega_before = np.zeros((0, block, block))
        self.forced = False
        self.last_check = None
        self.info = {"steps": 0, "reorthogonalizations": 0, "second_passes": 0, "checks": 0,
                     "solve_seconds": 0.0, "orthogonalize_seconds": 0.0, "check_seconds": 0.0}

    def blocks(self, start, stop):
        return self.Q[:, start * self.block:stop * self.block]

    def step(self, apply, j):
        """The block ``j + 1`` from block ``j``: apply, local orthogonalization, ω, reorthogonalization if due."""
        start = time.perf_counter()
        U = apply(np.ascontiguousarray(self.blocks(j, j + 1)))
        middle = time.perf_counter()
        if j > 0:
            U -= self.blocks(j - 1, j) @ self.B[j - 1].T
        Aj = self.blocks(j, j + 1).T @ U
        Aj = (Aj + Aj.T) / 2
        U -= self.blocks(j, j + 1) @ Aj
        local = self.blocks(max(j - 1, 0), j + 1)
        U -= local @ (local.T @ U)  # a second local pass: the recurrence needs these at ε
        self.A.append(Aj)
        U, Bj = orthonormal_block(U, self.rng, self.blocks(0, j + 1))
        self.norms.append(np.linalg.norm(Aj, 2) + np.linalg.norm(Bj, 2) + (np.linalg.norm(self.B[-1], 2) if j else 0))
        estimate = self._omega_next(j, Bj)
        if self.forced or not np.abs(estimate[:-2]).max(initial=0.0) <= np.sqrt(EPS):  # NaN too
            U, Bj = self._reorthogonalized(U @ Bj, j)
            estimate = np.full_like(estimate, self.noise)
            self.forced = not self.forced  # Simon: the next block too, then the estimates start again at ε
        self.B.append(Bj)
        self.Q[:, (j + 1) * self.block:(j + 2) * self.block] = U
        self.omega_before, self.omega = self.omega, estimate
        self.info["steps"] = j + 1
        self.info["solve_seconds"] += middle - start
        self.info["orthogonalize_seconds"] += time.perf_counter() - middle

    def _omega_next(self, j, Bj):
        """The estimates ``W_{i,j+1}`` for ``i ≤ j`` (the block ω-recurrence; the last two are at ε by the local
        orthogonalization)."""
        estimate = np.full((j + 1, self.block, self.block), self.noise)
        if j < 2:
            return estimate
        A, B, W, W_before = np.array(self.A), np.array(self.B), self.omega, self.omega_before
        i = np.arange(j - 1)
        X = A[i] @ W[i] - W[i] @ A[j] + np.swapaxes(B[i], 1, 2) @ W[i + 1] - W_before[i] @ B[j - 1].T
        X[1:] += B[i[1:] - 1] @ W[i[1:] - 1]
        norms = np.array(self.norms)
        X += np.where(X >= 0, 1.0, -1.0) * (self.noise * (norms[i] + norms[j]))[:, None, None]
        try:
            estimate[:j - 1] = X @ scipy.linalg.solve_triangular(Bj, np.eye(self.block))
        except np.linalg.LinAlgError:  # a deflated block (zero row of B_j): orthogonality is not known
            estimate[:j - 1] = np.inf
        return estimate

    def _reorthogonalized(self, R, j):
        """``R`` orthogonalized against blocks ``0 … j`` (classical Gram–Schmidt; a second pass where a column lost
        more than 30% of its norm, the DGKS test), then orthonormalized."""
        basis = self.blocks(0, j + 1)
        before = np.linalg.norm(R, axis=0)
        for _ in range(2):
            R = R - basis @ (basis.T @ R)
            after = np.linalg.norm(R, axis=0)
            if (after >= 0.7 * before).all():
                break
            self.info["second_passes"] += 1
            before = after
        self.info["reorthogonalizations"] += 1
        return orthonormal_block(R, self.rng, basis)


def _converged(state: _State, j: int, negatives: int, tol: float):
    """The Ritz pairs if the wanted ones converged after step ``j``, else the step of the next check.

    The next check is placed halfway to where the worst wanted residual, decreasing at the rate
    seen since the last check, would reach ``tol``, and at most ``j / 8`` steps on (a check costs an
    eigendecomposition of the projected matrix; the residuals stay flat for most of a run, then
    fall by 0.3–0.5 decades a step, so the rate alone would overshoot).
    """
    start = time.perf_counter()
    b, m = state.block, (j + 1) * state.block
    T = np.zeros((m, m))
    for i in range(j + 1):
        T[i * b:(i + 1) * b, i * b:(i + 1) * b] = state.A[i]
        if i < j:
            T[(i + 1) * b:(i + 2) * b, i * b:(i + 1) * b] = state.B[i]
            T[i * b:(i + 1) * b, (i + 1) * b:(i + 2) * b] = state.B[i].T
    theta, S = np.linalg.eigh(T)
    wanted = np.concatenate([np.arange(negatives), np.arange(m - 1, m - 1 - (state.k - negatives), -1)])
    residuals = np.linalg.norm(state.B[j] @ S[-b:, wanted], axis=0) / np.abs(theta[wanted])
    worst = float(residuals.max() / tol)
    state.info["checks"] += 1
    state.info["check_seconds"] += time.perf_counter() - start
    if worst <= 1:
        state.info["basis"] = m
        return theta[wanted], state.Q[:, :m] @ S[:, wanted], state.info
    skip = j
    if state.last_check is not None and state.last_check[1] > worst:
        rate = np.log(state.last_check[1] / worst) / (j - state.last_check[0])
        skip = int(np.log(worst) / rate / 2)
    skip = min(skip, j // 8) if state.last_check is not None else 0
    state.last_check = (j, worst)
    return j + 1 + skip
