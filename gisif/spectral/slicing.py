"""Spectrum slicing: the smallest eigenpairs as several shift-invert Lanczos runs on slices of the spectrum,
run side by side in processes of their own.

A Lanczos run for ``k`` pairs orthogonalizes every new vector against a basis of about
``2k``, one vector at a time: its cost grows like ``k²·n`` and that part cannot use a
second core (BLAS-2, memory bound). Two runs for ``k/2`` pairs each, one at the bottom
(Cholesky factor at a shift below 0) and one around an interior shift (an LDLᵀ factor of
the indefinite ``L − μS``, QDLDL), cost about half as much together and run on two cores
at once. The union is cut between the slices at a gap inside their overlap, and the
result is certified exactly as a single run (``gisif.spectral.spectrum.certify_complete``:
the inertia count below the largest eigenvalue), so a slice that fell short costs time,
never completeness.
"""

from __future__ import annotations

import multiprocessing
import os
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as sla

from ..errors import SolverError
from ..system import die_with_parent, stop_pool
from ..threads import blas_threads

#: Eigenpairs per slice: k = 100 runs as two slices where two cores are idle (measured, docs/experiments/end_to_end.md).
SLICE_PAIRS = 50

#: Pairs each slice computes beyond its share, so that neighbouring slices overlap and can be cut at a gap.
SLICE_MARGIN = 6

#: Below this many vertices a single run: a second factorization and process do not pay (measured).
SLICE_MIN_VERTICES = 15000


@dataclass(frozen=True)
class Slice:
    """The eigenvalue indices ``[lo, hi)`` a run is responsible for, around ``center`` (``None``: the bottom)."""

    lo: int
    hi: int
    center: float | None


def weyl_eigenvalue(j: float, area: float) -> float:
    """Weyl's estimate of the ``j``-th eigenvalue of a closed surface of ``area``: ``4πj / area``.

    Examples
    --------
    >>> round(weyl_eigenvalue(100, 4 * np.pi), 6)  # the unit sphere: λ_100 = 90 (l = 9), Weyl 100
    100.0
    """
    return 4 * np.pi * j / area


def slice_count(n: int, k: int, workers: int) -> int:
    """How many slices: one per ``SLICE_PAIRS`` pairs, at most ``workers``, 1 below ``SLICE_MIN_VERTICES``.

    Examples
    --------
    >>> slice_count(80000, 100, 2), slice_count(80000, 100, 1), slice_count(5000, 100, 2)
    (2, 1, 1)
    """
    if n < SLICE_MIN_VERTICES:
        return 1
    return max(1, min(workers, int(np.ceil(k / SLICE_PAIRS))))


def slice_plan(k: int, area: float, slices: int) -> list[Slice]:
    """Equal shares of the ``k`` indices; every slice but the bottom one centred at Weyl's estimate of its middle.

    Examples
    --------
    >>> [(s.lo, s.hi, s.center is None) for s in slice_plan(100, 4 * np.pi, 2)]
    [(0, 50, True), (50, 100, False)]
    """
    bounds = np.linspace(0, k, slices + 1).round().astype(int)
    return [Slice(int(lo), int(hi), None if i == 0 else weyl_eigenvalue((lo + hi) / 2, area))
            for i, (lo, hi) in enumerate(zip(bounds[:-1], bounds[1:]))]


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
        return factor.solve(np.ascontiguousarray(np.ravel(b), dtype=np.float64))

    return solve, int(np.count_nonzero(pivots < 0))


def interior_request(piece: Slice, below: int, n: int) -> int:
    """Pairs nearest ``μ`` to ask for so that ``[lo, hi)`` is covered, given ``below`` eigenvalues under ``μ``.

    Eigenvalues are about evenly spaced locally, so the nearest ``2·max(hi − below, below − lo)``
    reach both ends; ``SLICE_MARGIN`` more make the overlap with the neighbours.

    Examples
    --------
    >>> interior_request(Slice(50, 100, 1.0), 75, 10**6), interior_request(Slice(50, 100, 1.0), 60, 10**6)
    (56, 86)
    """
    return int(min(n - 2, 2 * max(piece.hi - below, below - piece.lo, 1) + SLICE_MARGIN))


def solve_slice(L: sp.spmatrix, mass: np.ndarray, piece: Slice) -> tuple[np.ndarray, np.ndarray, dict]:
    """The eigenpairs of one slice (one BLAS thread): the bottom ``hi + SLICE_MARGIN``, or those nearest ``center``."""
    from .spectrum import _arpack, lanczos_shift, shifted_solver

    start = time.perf_counter()
    n = L.shape[0]
    with blas_threads(1):
        if piece.center is None:
            sigma, below = lanczos_shift(mass), 0
            solve, count = shifted_solver(L, mass, sigma), min(n - 2, piece.hi + SLICE_MARGIN)
        else:
            sigma = piece.center
            solve, below = ldl_solver(L, mass, sigma)
            count = interior_request(piece, below, n)
        OPinv = sla.LinearOperator((n, n), matvec=solve, dtype=np.float64)
        v0 = np.random.default_rng(piece.lo).standard_normal(n)
        values, vectors = _arpack(L, mass, count, sigma, OPinv, v0)
    order = np.argsort(values)
    info = {"lo": piece.lo, "hi": piece.hi, "shift": float(sigma), "below_shift": below, "pairs": count,
            "seconds": time.perf_counter() - start}
    return values[order], vectors[:, order], info


def overlap_cut(lower: np.ndarray, upper: np.ndarray, scale: float) -> float:
    """Where to cut two sorted slices: the middle of the widest gap between distinct eigenvalues of their union
    inside ``[upper.min(), lower.max()]``.

    Both slices are complete inside their own range except possibly for the cluster at
    its ends, so the lower one is kept below the cut and the upper one above it. Values
    closer than ``1e-8·scale`` are one eigenvalue. Where the slices meet in one cluster
    only, the cut lies just below it (the upper slice keeps it); where they do not
    overlap, between them (both kept whole; the count then finds what lies between).

    Examples
    --------
    >>> overlap_cut(np.array([0.0, 1.0, 2.0, 2.0, 3.1]), np.array([2.0, 2.0, 3.1, 4.0]), 1.0)
    2.55
    >>> overlap_cut(np.array([0.0, 1.0]), np.array([1.5, 2.0]), 1.0)
    1.25
    >>> float(overlap_cut(np.array([0.0, 2.0, 2.0]), np.array([2.0 + 1e-13, 3.0]), 1.0)) < 2.0
    True
    """
    tolerance = 1e-8 * scale
    top, bottom = float(lower.max()), float(upper.min())
    if bottom > top + tolerance:
        return (top + bottom) / 2
    inside = np.sort(np.concatenate([lower[lower >= bottom - tolerance], upper[upper <= top + tolerance]]))
    distinct = inside[np.append(True, np.diff(inside) > tolerance)]
    if len(distinct) < 2:
        return min(top, bottom) - tolerance
    gaps = np.diff(distinct)
    i = int(np.argmax(gaps))
    return float((distinct[i] + distinct[i + 1]) / 2)


def merged_slices(results: list[tuple[np.ndarray, np.ndarray, dict]], scale: float) -> tuple[np.ndarray, np.ndarray]:
    """The union of the slices' pairs, each eigenvalue taken from one slice only (``overlap_cut``), ascending."""
    values, vectors = results[0][0], results[0][1]
    for upper_values, upper_vectors, _ in results[1:]:
        cut = overlap_cut(values, upper_values, scale)
        keep, take = values < cut, upper_values >= cut
        values = np.concatenate([values[keep], upper_values[take]])
        vectors = np.hstack([vectors[:, keep], upper_vectors[:, take]])
    order = np.argsort(values, kind="stable")
    return values[order], vectors[:, order]


_problem: tuple | None = None  # (L, mass) for forked workers: inherited, never pickled


def _solve_inherited(piece: Slice):
    return solve_slice(*_problem, piece)


def run_slices(L: sp.spmatrix, mass: np.ndarray, plan: list[Slice], workers: int) -> list[tuple]:
    """Every slice's pairs, in up to ``workers`` forked processes (in this process where forking is unavailable or
    this process is itself a daemon worker)."""
    global _problem
    parallel = (workers > 1 and len(plan) > 1 and "fork" in multiprocessing.get_all_start_methods()
                and not multiprocessing.current_process().daemon)
    if not parallel:
        return [solve_slice(L, mass, piece) for piece in plan]
    _problem = (L, mass)
    try:
        pool = ProcessPoolExecutor(max_workers=min(workers, len(plan)), mp_context=multiprocessing.get_context("fork"),
                                   initializer=die_with_parent, initargs=(os.getpid(),))
        try:
            results = list(pool.map(_solve_inherited, plan))
        except BaseException:  # a signal or a failed slice: the other slices are not waited for
            stop_pool(pool)
            raise
        pool.shutdown()
        return results
    finally:
        _problem = None


def sliced_eigenpairs(L: sp.spmatrix, mass: np.ndarray, k: int, slices: int,
                      workers: int) -> tuple[np.ndarray, np.ndarray, list[dict]]:
    """About the ``k`` smallest eigenpairs from ``slices`` slices run on ``workers`` processes, ascending, and each
    slice's record. Not certified: ``gisif.spectral.spectrum.eigenpairs`` counts and fills after it."""
    area = float(mass.sum())
    results = run_slices(L, mass, slice_plan(k, area, slices), workers)
    values, vectors = merged_slices(results, max(weyl_eigenvalue(k, area), 4 * np.pi / area))
    return values, vectors, [info for _, _, info in results]
