"""Benchmark: the symmetry groups ``gisif.symmetries`` recovers, against the true ones.

Synthetic shapes (the bundled resolutions, exact and ``--remeshed``): elements found and
true, true elements recovered (``gisif.evaluate.symmetry_scores``: a distinct match within
0.01·√area), the smallest vertex-exact fraction, the largest mean error / √area, whether
the group table and name are right, and the seconds of ``analyze`` and ``symmetries``.
Shared shapes (``--shared NAME ...`` under ../shared/data/meshes): elements found, the
name, and with ground-truth pairs the hit rate of the non-identity elements and of
``gisif mirror``'s refined map (``gisif.evaluate.mirror_hit_rates``).

Analyses use ``k = 100``; synthetic shapes the library's defaults (ε = 0.1, the first 15
GISIFs), shared shapes ``--eps auto --select auto`` (the CLI's default). Writes
``benchmarks/symmetries*.csv`` and ``.json``:
``python scripts/bench_symmetries.py [--remeshed] [--shared faust_000 tosca_cat0 ...]``.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from common import ROOT, SHARED, write_rows
from gisif.experiments.evaluate import mirror_hit_rates, symmetry_scores
from gisif.shapes.geodesics import GeodesicDistances
from gisif.shapes.io import read_shape, read_vts
from gisif.symmetry.mirror import mirror_maps
from gisif.analysis.pipeline import analyze, prepare
from gisif.symmetry.group import symmetries
from gisif.synthetic import BUNDLED, remeshed

SYNTHETIC = ("star", "wheel", "octopus", "cup", "bird", "creature", "torus", "rounded_box", "cone")


def synthetic_row(name: str, remesh: bool) -> dict:
    s = BUNDLED[f"{name}.off"]()
    s = remeshed(s) if remesh else s
    start = time.perf_counter()
    a = analyze(s.shape, k=100)
    middle = time.perf_counter()
    found = symmetries(a)
    end = time.perf_counter()
    scores = symmetry_scores(found, s.perms, s.shape.V, a.spectrum.area)
    truth_name = {"star": "D5h", "wheel": "D6h", "octopus": "C8v", "torus": "D16h", "rounded_box": "D2h",
                  "cone": "C16v"}.get(name, "Cs")
    return {"shape": name + (" remeshed" if remesh else ""), "vertices": s.shape.n_vertices, "found": found.order,
            "true": s.order, "recovered": scores["recovered"], "min_exact": min(scores["exact_fraction"]),
            "max_error": max(scores["mean_error"]), "table_correct": scores["table_correct"], "name": found.name,
            "name_correct": found.name == truth_name, "analyze_s": middle - start, "symmetries_s": end - middle}


def shared_row(name: str) -> dict:
    path = next((SHARED / "meshes").glob(f"{name}.*"))
    shape = prepare(read_shape(path), 100)[0][0]
    start = time.perf_counter()
    a = analyze(shape, k=100, eps="auto", select="auto")
    middle = time.perf_counter()
    found = symmetries(a)
    end = time.perf_counter()
    row = {"shape": name, "vertices": shape.n_vertices, "found": found.order, "name": found.name,
           "reverses": found.reverses.tolist(), "confidence": np.round(found.confidence, 3).tolist(),
           "analyze_s": middle - start, "symmetries_s": end - middle}
    pairs = SHARED / "symmetry" / f"{name}.vts"
    if pairs.exists():
        a_ids, b_ids = read_vts(pairs), read_vts(SHARED / "symmetry" / f"{name}.sym.vts")
        maps = {f"element_{e}": found.maps[e] for e in range(1, found.order)}
        maps["gisif_mirror"] = mirror_maps(a)[1]
        row.update(mirror_hit_rates(maps, a_ids, b_ids, GeodesicDistances(shape), a.spectrum.area))
    return row


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--remeshed", action="store_true", help="the remeshed synthetic shapes too")
    parser.add_argument("--shared", nargs="*", default=[], help="shared shapes by file stem")
    args = parser.parse_args()
    rows = [synthetic_row(name, False) for name in SYNTHETIC]
    if args.remeshed:
        rows += [synthetic_row(name, True) for name in SYNTHETIC]
    for row in rows:
        print(row, flush=True)
    write_rows(rows, ROOT / "benchmarks", "symmetries")
    if args.shared:
        shared = []
        for name in args.shared:
            shared.append(shared_row(name))
            print(shared[-1], flush=True)
        write_rows(shared, ROOT / "benchmarks", "symmetries_shared")


if __name__ == "__main__":
    main()
