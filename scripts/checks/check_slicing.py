"""Check: how many spectrum slices, on how many processes, for the smallest k = 100 eigenpairs (issue 22).

For FAUST 000 Loop-subdivided to 20k, 80k and 320k vertices (``scripts/common.py``'s ``mesh_file``), the certified
spectrum (``gisif.spectral.spectrum.eigenpairs(..., workers=)``, the default block Lanczos solver) as one run on one
and on two BLAS threads, and as 2 and 3 slices on 2 processes and 2 slices in one process (``slicing.py`` beside
this script, certified the same way), each from a fresh factorization. Reported: seconds, pairs filled by the
certificate, the largest eigenvalue difference to the single run relative to λ_max. Results:
``benchmarks/slicing.{csv,json}``. With the block Lanczos solver one run was faster than the slices, so gisif runs
one (docs/experiments/end_to_end.md).

Run: ``python scripts/checks/check_slicing.py [--sizes 20k,80k,320k] [--work DIR]``.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # scripts/: common.py
sys.path.insert(0, str(Path(__file__).resolve().parent))  # scripts/checks/: slicing.py

import numpy as np
from common import ROOT, experiment_parser, mesh_arguments, subdivided_operators, write_rows

from slicing import sliced_spectrum

from gisif.spectral.spectrum import eigenpairs

K = 100
CONFIGURATIONS = [("single", 1, 1), ("single, 2 BLAS threads", 1, 2), ("2 slices, 2 processes", 2, 2),
                  ("3 slices, 2 processes", 3, 2), ("2 slices, 1 process", 2, 1)]


def main() -> None:
    parser = experiment_parser(__doc__, ROOT / "benchmarks")
    mesh_arguments(parser, "20k,80k,320k")
    args = parser.parse_args()
    rows = []
    for size, L, mass in subdivided_operators(args):
        reference = None
        for name, slices, workers in CONFIGURATIONS:
            start = time.perf_counter()
            spec = (eigenpairs(L, mass, K, workers=workers) if slices == 1
                    else sliced_spectrum(L, mass, K, slices, workers, "lanczos"))
            seconds = time.perf_counter() - start
            reference = spec.eigenvalues if reference is None else reference
            rows.append({"size": size, "vertices": L.shape[0], "configuration": name, "slices": slices,
                         "processes": workers, "seconds": seconds, "solver": spec.info["solver"],
                         "filled": spec.info["filled"], "complete": spec.info["complete"],
                         "loadavg": Path("/proc/loadavg").read_text().strip(),
                         "max_eigenvalue_difference": float(np.abs(spec.eigenvalues - reference).max()
                                                            / reference.max())})
            print(rows[-1], flush=True)
            write_rows(rows, args.out, "slicing")


if __name__ == "__main__":
    main()
