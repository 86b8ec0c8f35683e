"""Check: block size and shift of the block Lanczos solver with partial reorthogonalization, against ARPACK (issue 31).

For FAUST 000 Loop-subdivided (``scripts/common.py``'s ``mesh_file``) and k = 101 (what ``analyze`` asks for), on
one thread, from one factorization per shift:

- ``arpack``: ``gisif.spectral.solvers.arpack_eigenpairs`` at the bottom shift (CHOLMOD);
- ``lanczos b=B``: ``gisif.spectral.lanczos.block_lanczos`` with block size B at the bottom shift, then the
  Rayleigh–Ritz step (``gisif.spectral.solvers.lanczos_eigenpairs``);
- ``interior b=4``: the same at an interior shift μ = Weyl's λ_{k/2}, with SuperLU for the indefinite
  ``L − μS`` (multi-right-hand-side solves) and QDLDL's inertia for the number of eigenvalues below μ.

Reported: seconds (factorization included), solves, basis size, reorthogonalizations (of the steps),
the largest backward error and the largest eigenvalue difference to ARPACK relative to λ_max, and
/proc/loadavg. Results: ``benchmarks/block_lanczos.{csv,json}``; see docs/experiments/end_to_end.md.

Run: ``OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 python scripts/checks/check_block_lanczos.py [--sizes 20k,80k]``.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # scripts/: common.py
sys.path.insert(0, str(Path(__file__).resolve().parent))  # scripts/checks/: slicing.py

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as sla
from common import ROOT, experiment_parser, mesh_arguments, subdivided_operators, write_rows
from slicing import weyl_eigenvalue

from gisif.spectral.lanczos import block_lanczos, lanczos_basis_cap
from gisif.spectral.solvers import arpack_eigenpairs, lanczos_shift, ldl_solver, rayleigh_ritz, shifted_solver
from gisif.spectral.spectrum import backward_errors
from gisif.threads import blas_threads

K = 101
BLOCKS = (2, 4, 6, 8)


def lanczos_row(L, mass, solve, sigma, below, block):
    """One block Lanczos run from the factor ``solve`` at ``sigma``: its pairs and its record."""
    root = np.sqrt(mass)[:, None]
    _, Y, info = block_lanczos(lambda Z: root * solve(root * Z), L.shape[0], K, negatives=below, block=block,
                               max_basis=lanczos_basis_cap(L.shape[0], K))
    values, vectors = rayleigh_ritz(L, mass, Y)
    return values, vectors, {"solves": info["steps"] * block, "basis": info["basis"],
                             "reorthogonalized_steps": f"{info['reorthogonalizations']}/{info['steps']}",
                             "solve_s": info["solve_seconds"], "orthogonalize_s": info["orthogonalize_seconds"]}


def interior_factor(L, mass, mu):
    """SuperLU of the indefinite ``L − μS`` (several right-hand sides at once) and QDLDL's count below μ."""
    lu = sla.splu(sp.csc_matrix(L - mu * sp.diags(mass)))
    return lu.solve, ldl_solver(L, mass, mu)[1]


def rows_for(size: str, L, mass) -> list[dict]:
    n, sigma = L.shape[0], lanczos_shift(mass)
    rows, load = [], lambda: Path("/proc/loadavg").read_text().strip()
    start = time.perf_counter()
    solve = shifted_solver(L, mass, sigma)
    factor_seconds = time.perf_counter() - start
    reference, _ = arpack_eigenpairs(solve, L, mass, K, sigma)
    reference = np.sort(reference)
    rows.append({"size": size, "vertices": n, "solver": "arpack", "seconds": time.perf_counter() - start,
                 "loadavg": load()})
    runs = [(f"lanczos b={b}", b, None) for b in BLOCKS] + [("interior b=4", 4, weyl_eigenvalue(K / 2, mass.sum()))]
    for name, block, mu in runs:
        start = time.perf_counter()
        factor, below, shift = (solve, 0, sigma) if mu is None else (*interior_factor(L, mass, mu), mu)
        values, vectors, record = lanczos_row(L, mass, factor, shift, below, block)
        seconds = time.perf_counter() - start + (factor_seconds if mu is None else 0.0)
        rows.append({"size": size, "vertices": n, "solver": name, "seconds": seconds, **record,
                     "max_backward_error": float(backward_errors(L, mass, values, vectors).max()),
                     "max_eigenvalue_difference": float(np.abs(values - reference).max() / reference.max()),
                     "loadavg": load()})
    return rows


def main() -> None:
    parser = experiment_parser(__doc__, ROOT / "benchmarks")
    mesh_arguments(parser, "20k,80k")
    args = parser.parse_args()
    rows = []
    with blas_threads(1):
        for size, L, mass in subdivided_operators(args):
            for row in rows_for(size, L, mass):
                rows.append(row)
                print({key: round(value, 3) if isinstance(value, float) and key.endswith("s") else value
                       for key, value in row.items()}, flush=True)
            write_rows(rows, args.out, "block_lanczos")


if __name__ == "__main__":
    main()
