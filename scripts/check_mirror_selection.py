"""Check: which refined mirror map to keep, judged without ground truth, on all 45 shared FAUST/TOSCA shapes.

Per shape: the plain refinement and the refinement with the orientation terms (``gisif.symmetry.mirror``),
their hit rates against the ground-truth pairs (every 5th pair, 0.05·√area geodesic), and the ground-truth-free
quantities a rule may use: orientation, fixed fraction and the eigenspace residual
(``gisif.symmetry.group.eigenspace_residual``: how far the map is from mapping each eigenspace onto itself).
Rules compared: ``current`` (the plain map unless rejected or orientation > ORIENTED, then the more reversing),
``residual`` (the accepted map of lower eigenspace residual). Results: ``benchmarks/mirror_selection.{csv,json}``.

Run: ``python scripts/check_mirror_selection.py [--pair-step 5] [--cache DIR]``.
"""

from __future__ import annotations

import time

import numpy as np
from common import ROOT, SHARED, experiment_parser, shared_shapes, write_rows

from gisif.analysis.pipeline import analyze
from gisif.experiments.evaluate import HIT_RADIUS, mirror_errors
from gisif.invariants.selfmap import EXCLUDE, sfd_self_map
from gisif.shapes.geodesics import GeodesicDistances
from gisif.shapes.io import read_shape, read_vts
from gisif.spectral.cache import SpectrumCache, default_cache_dir
from gisif.symmetry.group import eigenspace_residual
from gisif.symmetry.mirror import (ORIENTATION_WEIGHT, map_report, orientation_terms, refine_mirror_map,
                                   refinement_spectrum)


def shape_row(path, pair_step: int, cache) -> dict:
    truth = SHARED / "symmetry" / path.stem
    a, b = (read_vts(f"{truth}{suffix}")[::pair_step] for suffix in (".vts", ".sym.vts"))
    start = time.perf_counter()
    shape = read_shape(path)
    analysis = analyze(shape, eps="auto", select="auto", cache=cache)
    raw = sfd_self_map(analysis.sfe, shape.V, EXCLUDE * np.sqrt(analysis.spectrum.area))
    spectrum = refinement_spectrum(analysis, cache=cache)
    symmetric, antisymmetric = orientation_terms(analysis)
    maps = {"plain": refine_mirror_map(spectrum, analysis.groups, raw),
            "oriented": refine_mirror_map(spectrum, analysis.groups, raw, symmetric=symmetric,
                                          antisymmetric=antisymmetric, weight=ORIENTATION_WEIGHT)}
    _, errors = mirror_errors(maps, a, b, GeodesicDistances(shape), spectrum.area)
    row = {"shape": path.stem, "dataset": path.stem.split("_")[0]}
    for name, T in maps.items():
        report = map_report(T, shape, spectrum.mass)
        row.update({f"{name}_hit_rate": float(np.mean(errors[name] <= HIT_RADIUS)),
                    f"{name}_orientation": report["orientation"], f"{name}_fixed": report["fixed_fraction"],
                    f"{name}_accepted": report["accepted"],
                    f"{name}_residual": eigenspace_residual(spectrum, analysis.groups, T)})
    row["seconds"] = time.perf_counter() - start
    print({k: (round(v, 3) if isinstance(v, float) else v) for k, v in row.items()}, flush=True)
    return row


def main() -> None:
    parser = experiment_parser(__doc__, ROOT / "benchmarks")
    parser.add_argument("--pair-step", type=int, default=5)
    parser.add_argument("--cache", default=None, help="spectrum cache folder (default: gisif's)")
    args = parser.parse_args()
    cache = SpectrumCache(args.cache or default_cache_dir())
    rows = []
    for path in shared_shapes():
        rows.append(shape_row(path, args.pair_step, cache))
        write_rows(rows, args.out, "mirror_selection")


if __name__ == "__main__":
    main()
