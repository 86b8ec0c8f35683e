"""Sparse symmetric positive definite solves: one factorization, many right-hand sides.

Used by the spectrum's shift-invert (``L − σS`` with ``σ < 0``) and by the heat-method geodesics (heat step and
Poisson step); both factor once and solve for blocks of columns.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as sla


def positive_definite_solver(A: sp.spmatrix):
    """``B ↦ A⁻¹ B`` for a sparse symmetric positive definite ``A`` and ``B`` of one or many columns: a sparse
    Cholesky factor (CHOLMOD via cholespy, the faster: docs/experiments/implementation_choices.md), else SuperLU
    when the factor cannot be computed.

    Examples
    --------
    >>> solve = positive_definite_solver(sp.diags([2.0, 4.0]))
    >>> solve(np.array([[2.0, 1.0], [4.0, 2.0]])).round(12).tolist()
    [[1.0, 0.5], [1.0, 0.5]]
    """
    A = sp.csc_matrix(A)
    try:
        from cholespy import CholeskySolverD, MatrixType

        factor = CholeskySolverD(A.shape[0], A.indptr.astype(np.int32), A.indices.astype(np.int32),
                                 A.data.astype(np.float64), MatrixType.CSC)
    except (ImportError, ValueError, RuntimeError):
        return sla.splu(A).solve

    def solve(b: np.ndarray) -> np.ndarray:
        b = np.ascontiguousarray(b, dtype=np.float64)
        x = np.zeros_like(b)
        factor.solve(b, x)
        return x

    return solve
