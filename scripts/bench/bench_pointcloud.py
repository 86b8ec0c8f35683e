"""Benchmark: assembly of the point-cloud operators (pbmh and tufted) for 10k–100k points.

Points are sampled uniformly by area from the synthetic creature. Writes
``benchmarks/pointcloud.csv`` and ``.json``; timings are reported, never asserted.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # scripts/: common.py

from common import ROOT, write_rows
from gisif.spectral.operators import point_cloud_laplacian, tufted_laplacian
from gisif.synthetic import creature, sampled_point_cloud


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", default="10000,30000,100000")
    parser.add_argument("--out", type=Path, default=ROOT / "benchmarks")
    args = parser.parse_args()
    surface = creature(4)
    rows = []
    for n in map(int, args.sizes.split(",")):
        P = sampled_point_cloud(surface, n, seed=0).shape.V
        for name, build in (("pbmh", point_cloud_laplacian), ("tufted", tufted_laplacian)):
            start = time.perf_counter()
            K, _ = build(P)
            rows.append({"points": n, "operator": name, "seconds": round(time.perf_counter() - start, 3),
                         "nonzeros_per_row": round(K.nnz / n, 1)})
            print(rows[-1], flush=True)
    write_rows(rows, args.out, "pointcloud")


if __name__ == "__main__":
    main()
