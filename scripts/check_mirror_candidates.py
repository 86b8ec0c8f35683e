"""Check: the mirror search's candidates on the 45 shared FAUST/TOSCA shapes, with ground truth beside them.

Per shape (``--eps auto --select auto``, one solve of ``max(--refine-k)`` eigenpairs) and per setting of the
search (``SETTINGS``: the defaults, and a cheaper coarse stage): every start of
``gisif.symmetry.mirror.coarse_candidates`` (the SFD map and the most plausible sign patterns), and for each
distinct candidate its ground-truth-free quantities after the coarse stage (orientation, distortion, coverage:
what ``mirror_energy`` ranks by) and after ``refine_mirror`` to each ``--refine-k`` (the same, the fixed area,
the eigenspace residual, confidence), with its hit rates against the ground-truth pairs (every ``--pair-step``-th;
counted pairs as ``mirror_hit_rate``, all pairs as ``mirror_all_pairs``) and the seconds of each stage. The rows
let a rule that chooses among candidates, or accepts a map, be chosen on one half of the shapes (sorted names,
``half`` 0: even positions) and checked on the other. Results: ``benchmarks/mirror_candidates.json`` (each shape
is added when done; shapes already there are skipped unless named with ``--shapes``).

Run: ``python scripts/check_mirror_candidates.py [--pair-step 5] [--refine-k 100 200] [--shapes NAME ...]``.
"""

from __future__ import annotations

import json
import time

import numpy as np
from common import ROOT, SHARED, experiment_parser, shared_shapes
from threadpoolctl import threadpool_limits

from gisif.analysis.pipeline import analyze, prepare
from gisif.experiments.evaluate import HIT_RADIUS, pair_errors
from gisif.shapes.io import read_shape, read_vts
from gisif.spectral.cache import SpectrumCache, default_cache_dir
from gisif.symmetry.inputs import SymmetryContext, SymmetryParams
from gisif.symmetry.metrics import eigenspace_residual, mirror_report
from gisif.symmetry.mirror import coarse_candidates, raw_mirror, refine_mirror

OUT = ROOT / "benchmarks" / "mirror_candidates.json"

#: Settings of the search compared (``SymmetryParams`` fields): the defaults, and a cheaper schedule.
SETTINGS = {"default": {}, "coarse": {"coarse_step": 4, "sample": 500}}


def features(x, T, params, counted, errors) -> dict:
    report = mirror_report(x, T, params)
    return {"orientation": report.orientation, "distortion": report.distortion, "confidence": report.confidence,
            "fixed": report.fixed_fraction, "accepted": report.accepted,
            "residual": eigenspace_residual(x.spectrum, x.groups, T, params.verify_k),
            "hit": float(np.mean(errors[counted] <= HIT_RADIUS)), "hit_all": float(np.mean(errors <= HIT_RADIUS)),
            "error": float(errors.mean())}


def setting_rows(x, params: SymmetryParams, refine: list[int], a, b) -> dict:
    """The candidates of one setting, each after the coarse stage and refined to each of ``refine``."""
    start = time.perf_counter()
    candidates = coarse_candidates(x, raw_mirror(x), params, SymmetryContext())
    coarse_seconds = time.perf_counter() - start
    maps = {c.start: c.map for c in candidates if c.same_as is None}
    fine, seconds = {}, {}
    for k in refine:
        for name in list(maps):
            clock = time.perf_counter()
            fine[f"{name}@{k}"] = refine_mirror(x, maps[name], params.replace(refine_k=k))
            seconds[f"{name}@{k}"] = time.perf_counter() - clock
    counted, errors = pair_errors({**maps, **fine}, a, b, x.geodesics, x.area)
    rows = []
    for c in candidates:
        row = {"start": c.start, "same_as": c.same_as}
        if c.same_as is None:
            row["coarse"] = {"coverage": c.coverage, "energy": c.energy(params.max_fixed),
                             **features(x, c.map, params, counted, errors[c.start])}
            for k in refine:
                key = f"{c.start}@{k}"
                row[f"fine{k}"] = {"seconds": seconds[key], **features(x, fine[key], params, counted, errors[key])}
        rows.append(row)
    return {"coarse_seconds": coarse_seconds, "candidates": rows}


def shape_rows(path, names, pair_step: int, refine: list[int], settings: list[str], cache) -> dict:
    truth = SHARED / "symmetry" / path.stem
    a, b = (read_vts(f"{truth}{suffix}")[::pair_step] for suffix in (".vts", ".sym.vts"))
    shape = prepare(read_shape(path), 100)[0][0]
    analysis = analyze(shape, eps="auto", select="auto", cache=cache, solve_k=max(refine))
    x = analysis.symmetry_input(max(refine))
    found = {name: setting_rows(x, SymmetryParams(refine_k=max(refine), **SETTINGS[name]), refine, a, b)
             for name in settings}
    return {"shape": path.stem, "half": names.index(path.stem) % 2, "vertices": shape.n_vertices, **found}


def main() -> None:
    parser = experiment_parser(__doc__, OUT.parent)
    parser.add_argument("--pair-step", type=int, default=5)
    parser.add_argument("--refine-k", type=int, nargs="+", default=[100, 200])
    parser.add_argument("--settings", nargs="+", default=list(SETTINGS), choices=list(SETTINGS))
    parser.add_argument("--shapes", nargs="*", default=None, help="file stems (default: every one with ground truth)")
    parser.add_argument("--first", type=int, default=0, help="start at this shape (sorted), to split the sweep")
    parser.add_argument("--count", type=int, default=None, help="at most this many shapes")
    parser.add_argument("--cache", default=None, help="spectrum cache folder (default: gisif's)")
    args = parser.parse_args()
    threadpool_limits(1)
    cache = SpectrumCache(args.cache or default_cache_dir())
    paths = [p for p in shared_shapes() if (SHARED / "symmetry" / f"{p.stem}.vts").is_file()]
    names = sorted(p.stem for p in paths)
    out = args.out / OUT.name
    done = json.loads(out.read_text()) if out.exists() else {}
    for path in paths[args.first:None if args.count is None else args.first + args.count]:
        if (args.shapes and path.stem not in args.shapes) or (not args.shapes and path.stem in done):
            continue
        done[path.stem] = shape_rows(path, names, args.pair_step, args.refine_k, args.settings, cache)
        top = f"fine{max(args.refine_k)}"
        print(path.stem, *(f"{name}: {max(r.get(top, {}).get('hit', -1) for r in done[path.stem][name]['candidates']):.3f}"
                           for name in args.settings), flush=True)
        out.write_text(json.dumps(done, indent=1))


if __name__ == "__main__":
    main()
