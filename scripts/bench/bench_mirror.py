"""Benchmark: mirror maps of large meshes (``gisif.symmetry.mirror.mirror_maps``), time and hit rate.

FAUST shape 000 (5k vertices) and its Loop subdivisions to ~20k and ~80k vertices
(Loop keeps the original vertices first, so the shared ground-truth pairs still
apply). Per size: the analysis (``--eps auto --select auto``), the mirror maps
(raw, and refined to 200 eigenpairs: on a 6000-vertex sample beyond that size),
and the refined hit rate over every 5th ground-truth pair, with geodesics on the
subdivided mesh. Writes ``benchmarks/mirror_large.csv`` and ``.json``; nothing
is asserted. ``python scripts/bench/bench_mirror.py [--sizes 5k,20k,80k]``.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # scripts/: common.py

from common import FAUST_000, ROOT, SHARED, SIZES, subdivided, write_rows
from gisif import analyze
from gisif.experiments.evaluate import mirror_hit_rates
from gisif.shapes.geodesics import GeodesicDistances
from gisif.shapes.io import read_shape, read_vts
from gisif.shapes.shape import Shape
from gisif.symmetry.params import SymmetryParams
from gisif.symmetry.mirror import mirror_maps


def size_row(name: str, pair_step: int) -> dict:
    if name == "5k":
        shape = read_shape(FAUST_000)
    else:
        shape = Shape(*subdivided(name), name=f"faust_000_{name}")
    start = time.perf_counter()
    analysis = analyze(shape, eps="auto", select="auto", solve_k=SymmetryParams.refine_k)
    analyzed = time.perf_counter()
    found = mirror_maps(analysis.symmetry_input(SymmetryParams.refine_k))
    raw, refined = found.raw, found.refined
    mapped = time.perf_counter()
    truth = SHARED / "symmetry" / "faust_000"
    a, b = (read_vts(f"{truth}{suffix}")[::pair_step] for suffix in (".vts", ".sym.vts"))
    rates = mirror_hit_rates({"raw": raw, "refined": refined}, a, b, GeodesicDistances(shape), analysis.spectrum.area)
    row = {"mesh": name, "vertices": shape.n_vertices, "analyze_seconds": round(analyzed - start, 1),
           "mirror_seconds": round(mapped - analyzed, 1), "raw_hit_rate": round(rates["raw"], 3),
           "refined_hit_rate": round(rates["refined"], 3)}
    print(row, flush=True)
    return row


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", default="5k,20k,80k", help=f"comma-separated, from 5k,{','.join(SIZES)}")
    parser.add_argument("--pair-step", type=int, default=5, help="score every N-th ground-truth pair (default 5)")
    parser.add_argument("--out", type=Path, default=ROOT / "benchmarks")
    args = parser.parse_args()
    write_rows([size_row(name, args.pair_step) for name in args.sizes.split(",")], args.out, "mirror_large")


if __name__ == "__main__":
    main()
