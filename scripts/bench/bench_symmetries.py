"""Benchmark: the symmetry groups ``gisif.symmetries`` recovers, against the true ones.

Synthetic shapes (the bundled resolutions, exact and ``--remeshed``): elements found and
true, true elements recovered (``gisif.evaluate.symmetry_scores``: a distinct match within
0.01·√area), the smallest vertex-exact fraction, the largest mean error / √area, whether
the group table and name are right, how many accepted maps were dropped because no group table holds
them (``dropped``), the table's closure error, and the seconds of ``analyze`` and ``symmetries``.
Shared shapes (``--shared [NAME ...]``, by default the 45 FAUST/TOSCA meshes with
ground-truth pairs under ../shared/data/symmetry, then nut and fertility): elements found,
the name, which reverse the orientation, their residuals, which were polished by the mirror
refinement (``origins``: how each element was found), the residuals of dropped maps, and with ground-truth
pairs the hit rate (``gisif.evaluate.mirror_hit_rates``)
of the group's orientation-reversing element (``mirror_hit``; the best non-identity element's
in ``best_element_hit``) beside ``gisif mirror``'s refined map (``gisif_mirror_hit``, and its eigenspace
residual ``gisif_mirror_residual``).

Analyses use ``k = 100`` and the defaults (``eps="auto"``, ``select="auto"``), solved once with the
refinement's eigenpairs (``solve_k = refine_k``, as the CLI does); shared shapes' spectra through the default
spectrum cache, so ``analyze_s`` includes the solve only when it was not cached. Threads are limited to one.
Writes ``benchmarks/symmetries.csv`` / ``symmetries_shared.csv`` (and ``.json``) after every
row: ``python scripts/bench/bench_symmetries.py [--no-synthetic] [--remeshed] [--shared [NAME ...]]``.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # scripts/: common.py

import numpy as np
from threadpoolctl import threadpool_limits

from common import ROOT, SHARED, write_rows
from gisif.analysis.pipeline import analyze, prepare
from gisif.experiments.evaluate import mirror_hit_rates, symmetry_scores
from gisif.shapes.geodesics import GeodesicDistances
from gisif.shapes.io import read_shape, read_vts
from gisif.spectral.cache import SpectrumCache, default_cache_dir
from gisif.symmetry.params import SymmetryParams
from gisif.symmetry.maps.measures import eigenspace_residual
from gisif.synthetic import BUNDLED, SHAPES, remeshed

SYNTHETIC = ("star", "wheel", "octopus", "cup", "bird", "creature", "torus", "rounded_box", "cone", "ribbed_cone")
TRUE_NAME = {"star": "D5h", "wheel": "D6h", "octopus": "C8v", "torus": "D16h", "rounded_box": "D2h", "cone": "C16v",
             "ribbed_cone": "C3v"}
EXTRA = ("nut", "fertility")


def synthetic_row(name: str, remesh: bool) -> dict:
    s = BUNDLED[f"{name}.off"]() if f"{name}.off" in BUNDLED else SHAPES[name]()
    s = remeshed(s) if remesh else s
    start = time.perf_counter()
    a = analyze(s.shape, k=100, solve_k=SymmetryParams.refine_k)
    middle = time.perf_counter()
    found = a.symmetries()
    end = time.perf_counter()
    scores = symmetry_scores(found, s.perms, s.shape.V, a.spectrum.area)
    truth_name = TRUE_NAME.get(name, "Cs")
    return {"shape": name + (" remeshed" if remesh else ""), "vertices": s.shape.n_vertices, "found": found.order,
            "true": s.order, "recovered": scores["recovered"], "min_exact": min(scores["exact_fraction"]),
            "mean_exact": float(np.mean(scores["exact_fraction"])), "max_error": max(scores["mean_error"]),
            "table_correct": scores["table_correct"], "name": found.name, "name_correct": found.name == truth_name,
            "dropped": len(found.params["dropped_residuals"]), "closure_error": round(found.closure_error, 4),
            "analyze_s": round(middle - start, 2), "symmetries_s": round(end - middle, 2)}


def shared_row(name: str, cache: SpectrumCache) -> dict:
    path = next((SHARED / "meshes").glob(f"{name}.*"))
    shape = prepare(read_shape(path), 100)[0][0]
    start = time.perf_counter()
    a = analyze(shape, k=100, eps="auto", select="auto", cache=cache, solve_k=SymmetryParams.refine_k)
    middle = time.perf_counter()
    found = a.symmetries()
    end = time.perf_counter()
    row = {"shape": name, "vertices": shape.n_vertices, "found": found.order, "name": found.name,
           "reverses": found.reverses.astype(int).tolist(), "orders": found.orders.tolist(),
           "residual": np.round(found.residual, 4).tolist(), "origins": found.params["origins"],
           "dropped_residuals": np.round(found.params["dropped_residuals"], 4).tolist(),
           "closure_error": round(found.closure_error, 4),
           "confidence": np.round(found.confidence, 3).tolist(),
           "analyze_s": round(middle - start, 2), "symmetries_s": round(end - middle, 2)}
    pairs = SHARED / "symmetry" / f"{name}.vts"
    if pairs.exists():
        a_ids, b_ids = read_vts(pairs), read_vts(SHARED / "symmetry" / f"{name}.sym.vts")
        start = time.perf_counter()
        maps = {"gisif_mirror": a.mirror()[1]}  # computed once: the search's mirror candidate where it asked for it
        row["mirror_s"] = round(time.perf_counter() - start, 2)
        maps.update({f"element_{e}": found.maps[e] for e in range(1, found.order)})
        row["gisif_mirror_residual"] = round(eigenspace_residual(a.spectrum, a.groups, maps["gisif_mirror"],
                                                                 SymmetryParams().verify_k), 4)
        rates = mirror_hit_rates(maps, a_ids, b_ids, GeodesicDistances(shape), a.spectrum.area)
        reversing = [e for e in range(1, found.order) if found.reverses[e]]
        row["mirror_hit"] = round(rates[f"element_{reversing[0]}"], 4) if reversing else None
        row["best_element_hit"] = round(max(rates[f"element_{e}"] for e in range(1, found.order)), 4) \
            if found.order > 1 else None
        row["gisif_mirror_hit"] = round(rates["gisif_mirror"], 4)
    return row


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--no-synthetic", action="store_true", help="skip the exact synthetic shapes")
    parser.add_argument("--remeshed", action="store_true", help="the remeshed synthetic shapes too")
    parser.add_argument("--shared", nargs="*", default=None,
                        help="shared shapes by file stem (no names: every one with ground truth, then nut, fertility)")
    args = parser.parse_args()
    threadpool_limits(1)
    rows = []
    names = ([] if args.no_synthetic else [(n, False) for n in SYNTHETIC]) + \
        ([(n, True) for n in SYNTHETIC] if args.remeshed else [])
    for name, remesh in names:
        rows.append(synthetic_row(name, remesh))
        print(rows[-1], flush=True)
        write_rows(rows, ROOT / "benchmarks", "symmetries")
    if args.shared is not None:
        truth = sorted((SHARED / "symmetry").glob("*.sym.vts"))
        shared_names = args.shared or [p.name[:-len(".sym.vts")] for p in truth] + list(EXTRA)
        cache, shared = SpectrumCache(default_cache_dir()), []
        for name in shared_names:
            shared.append(shared_row(name, cache))
            print(shared[-1], flush=True)
            write_rows(shared, ROOT / "benchmarks", "symmetries_shared")


if __name__ == "__main__":
    main()
