"""Spectrum slicing: the smallest eigenpairs as several shift-invert runs on slices of the spectrum,
run side by side in processes of their own.

One slice at the bottom (Cholesky factor at a shift below 0) and the others around interior
shifts (an LDLᵀ factor of the indefinite ``L − μS``, QDLDL, whose inertia also says how many
eigenvalues lie below μ). The union is cut between the slices at a gap inside their overlap,
and the result is certified exactly as a single run (``gisif.spectral.spectrum.certify_complete``:
the inertia count below the largest eigenvalue), so a slice that fell short costs time, never
completeness.

Kept here, beside the measurements it serves (``check_slicing.py``), and not in gisif: with ARPACK, two slices on
two cores were 1.5–1.65× faster than one run, but the block Lanczos solver (``gisif.spectral.lanczos``) made the
single run faster than both slices together — the interior slice's factor solves one right-hand side at a time,
four times slower a column than CHOLMOD's block solves (80k vertices, k = 100: one run 5.6 s, the two slices one
after the other 13.0 s, side by side 12.1 s; docs/experiments/end_to_end.md). ``sliced_spectrum`` certifies the
slices' union as ``gisif.spectral.spectrum.eigenpairs`` certifies one run (``certified_spectrum``)."""

from __future__ import annotations

import multiprocessing
import os
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from gisif.spectral.solvers import ldl_solver, lanczos_shift, shift_invert_eigenpairs, shifted_solver
from gisif.spectral.spectrum import Spectrum, _checked_method, _checked_problem, certified_spectrum
from gisif.system import die_with_parent, stop_pool
from gisif.threads import blas_threads

#: Pairs each slice computes beyond its share, so that neighbouring slices overlap and can be cut at a gap.
SLICE_MARGIN = 6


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


def solve_slice(L: sp.spmatrix, mass: np.ndarray, piece: Slice, method: str) -> tuple[np.ndarray, np.ndarray, dict]:
    """The eigenpairs of one slice (one BLAS thread): the bottom ``hi + SLICE_MARGIN``, or those nearest ``center``,
    by ``method`` (``gisif.spectral.solvers.shift_invert_eigenpairs``)."""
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
        values, vectors, used = shift_invert_eigenpairs(solve, L, mass, count, sigma, method,
                                                        below=min(below, count), seed=piece.lo)
    order = np.argsort(values)
    info = {"lo": piece.lo, "hi": piece.hi, "shift": float(sigma), "below_shift": below, "pairs": count,
            "method": used, "seconds": time.perf_counter() - start}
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


_problem: tuple | None = None  # (L, mass, method) for forked workers: inherited, never pickled


def _solve_inherited(piece: Slice):
    L, mass, method = _problem
    return solve_slice(L, mass, piece, method)


def run_slices(L: sp.spmatrix, mass: np.ndarray, plan: list[Slice], workers: int, method: str) -> list[tuple]:
    """Every slice's pairs, in up to ``workers`` forked processes (in this process where forking is unavailable or
    this process is itself a daemon worker)."""
    global _problem
    parallel = (workers > 1 and len(plan) > 1 and "fork" in multiprocessing.get_all_start_methods()
                and not multiprocessing.current_process().daemon)
    if not parallel:
        return [solve_slice(L, mass, piece, method) for piece in plan]
    _problem = (L, mass, method)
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


def sliced_eigenpairs(L: sp.spmatrix, mass: np.ndarray, k: int, slices: int, workers: int,
                      method: str = "lanczos") -> tuple[np.ndarray, np.ndarray, list[dict]]:
    """About the ``k`` smallest eigenpairs from ``slices`` slices run on ``workers`` processes by ``method``,
    ascending, and each slice's record. Not certified: ``sliced_spectrum`` counts and fills after it."""
    area = float(mass.sum())
    results = run_slices(L, mass, slice_plan(k, area, slices), workers, method)
    values, vectors = merged_slices(results, max(weyl_eigenvalue(k, area), 4 * np.pi / area))
    return values, vectors, [info for _, _, info in results]


def sliced_spectrum(L: sp.spmatrix, mass: np.ndarray, k: int, slices: int, workers: int,
                    method: str = "lanczos") -> Spectrum:
    """The ``k`` smallest eigenpairs from ``slices`` slices on ``workers`` processes, certified complete as
    ``gisif.spectral.spectrum.eigenpairs`` certifies one run; ``info["slices"]`` holds each slice's record."""
    L, mass, k = _checked_problem(L, mass, k)
    method = _checked_method(method, L.shape[0])
    start = time.perf_counter()
    values, vectors, pieces = sliced_eigenpairs(L, mass, k, slices, workers, method)
    solver = f"{'-'.join(sorted(set(piece['method'] for piece in pieces)))}-shift-invert-sliced"
    return certified_spectrum(L, mass, k, values, vectors,
                              {"solver": solver, "k": k, "sigma": lanczos_shift(mass),
                               "seconds": time.perf_counter() - start, "slices": pieces})
