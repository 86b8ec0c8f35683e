"""Experiment: does ``eigenpairs`` return every member of every repeated eigenvalue, at every k?

For each exact-symmetry shape (three unit spheres, the bundled star, wheel, octopus, cup, torus and
rounded box) and every k in 2…120, the certified spectrum is compared with dense LAPACK, and the
number of pairs that the certificate had to fetch (pairs ARPACK alone missed) is recorded. Run it
under other CPU kernels too:
``env $(python scripts/checks/other_dispatch.py) python scripts/checks/check_completeness.py``.
Results: ``benchmarks/completeness.{csv,json}`` (``--stem``); see docs/experiments/certified_spectra.md.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # scripts/: common.py

import numpy as np
import scipy.linalg

from common import ROOT, write_rows
from gisif.spectral.operators import laplace_beltrami
from gisif.spectral.spectrum import eigenpairs
from gisif.synthetic import BUNDLED, sphere

#: The solver swept (``--method``): these shapes are small, where ``"auto"`` would be ARPACK.
METHOD = "lanczos"

SHAPES = {"sphere2": lambda: sphere(2), "sphere3": lambda: sphere(3), "sphere4": lambda: sphere(4),
          **{name: BUNDLED[f"{name}.off"] for name in ("star", "wheel", "octopus", "cup", "torus", "rounded_box")}}


def sweep(name: str, ks: range) -> dict:
    """One row: how often the count found pairs missing, how many, and the worst deviation from LAPACK."""
    L, s = laplace_beltrami(SHAPES[name]().shape)
    dense = scipy.linalg.eigh(L.toarray(), np.diag(s), eigvals_only=True, subset_by_index=[0, ks.stop])
    filled, deviation, certify, solve = [], 0.0, 0.0, 0.0
    for k in ks:
        spec = eigenpairs(L, s, k, method=METHOD)
        filled.append(spec.info["filled"])
        deviation = max(deviation, float(np.abs(spec.eigenvalues - dense[:k]).max() / dense[k - 1]))
        certify, solve = certify + spec.info["certify_seconds"], solve + spec.info["seconds"]
    filled = np.array(filled)
    return {"shape": name, "vertices": len(s), "k_from": ks.start, "k_to": ks.stop - 1,
            "ks_with_missing_pairs": int(np.count_nonzero(filled)), "most_missing_at_one_k": int(filled.max()),
            "pairs_fetched": int(filled.sum()), "max_relative_deviation_from_lapack": deviation,
            "certify_seconds": certify, "solve_seconds": solve}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--k-max", type=int, default=120, help="largest k of the sweep (default 120)")
    parser.add_argument("--stem", default="completeness", help="output names benchmarks/STEM.csv, .json")
    args = parser.parse_args()
    rows = []
    for name in SHAPES:
        start = time.perf_counter()
        rows.append(sweep(name, range(2, args.k_max + 1)))
        print(rows[-1], f"({time.perf_counter() - start:.0f} s)", flush=True)
    write_rows(rows, ROOT / "benchmarks", args.stem)


if __name__ == "__main__":
    main()
