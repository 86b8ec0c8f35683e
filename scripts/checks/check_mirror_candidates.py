"""Check: every candidate of the mirror search on every shared FAUST/TOSCA shape, against ground truth (issue 39).

Per shape (``--eps auto --select auto``, ``refine_k`` eigenpairs, as ``gisif mirror``) and per projection
(``MirrorParams.kept``): each distinct coarse candidate (``gisif.symmetry.mirror.candidates``) refined as the chosen
one is (to the groups' basis), and for both the coarse and the refined map its hit rate over the ground-truth pairs
(``gisif.experiments.evaluate.mirror_hit_rates``) beside every ground-truth-free signal of
``gisif.symmetry.maps.measures.map_signals``; then what ``gisif mirror`` itself returns. This is the table the
selection and the acceptance of issue 39 are chosen on: the *oracle rate* (a candidate whose refined map is right
exists) and the *chosen rate* (the search picks one), per half (by FAUST subject and TOSCA class, ``shape_half``).

``--condition`` perturbs each shape first as the robustness benchmark does (``common.perturbed``: e.g. ``"noise 10%"``,
``remesh``; the ground-truth pairs moved to the nearest vertex, ``common.transfer_pairs``): the candidates under
noise and remeshing that ``check_mirror_acceptance.py --train`` may fit the acceptance on.

Writes ``benchmarks/mirror_candidates.json`` (``mirror_candidates_CONDITION.json`` under a condition) after every
shape (``--resume`` skips those there).
``python scripts/checks/check_mirror_candidates.py [--shapes NAME ...] [--half 0] [--condition C] [--resume]
[--pair-step 5]``.
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # scripts/: common.py

import numpy as np
from common import CONDITIONS, ROOT, SHARED, candidates_file, perturbed, shape_half, shared_shapes, transfer_pairs

from gisif.analysis.pipeline import analyze, prepare
from gisif.experiments.evaluate import mirror_hit_rates
from gisif.shapes.io import read_shape, read_vts
from gisif.spectral.cache import SpectrumCache, default_cache_dir
from gisif.symmetry.inputs import SymmetryContext
from gisif.shapes.topology import directed_edges
from gisif.symmetry.maps.measures import map_signals, torn_edges
from gisif.symmetry.mirror.candidates import Search, coarse_candidates, mirror_distortion, raw_mirror, starts
from gisif.symmetry.mirror.pipeline import decision_size, mirror_maps
from gisif.symmetry.mirror.refinement import coarse_size, refine_mirror
from gisif.symmetry.params import SymmetryParams


def rounded(values: dict) -> dict:
    return {k: (round(v, 4) if isinstance(v, float) else v) for k, v in values.items()}


def shape_rows(path: Path, pair_step: int, cache, condition: str = "clean", seed: int = 0) -> dict:
    truth = SHARED / "symmetry" / path.stem
    a, b = (read_vts(f"{truth}{suffix}")[::pair_step] for suffix in (".vts", ".sym.vts"))
    original = prepare(read_shape(path), 100)[0][0]
    shape = perturbed(original, condition, seed)[0]
    a, b = transfer_pairs(original, shape, a, b)[:2]
    params = SymmetryParams().mirror
    x = analyze(shape, eps="auto", select="auto", cache=cache, solve_k=params.refine_k).symmetry_input(params.refine_k)
    context = SymmetryContext()
    start = time.perf_counter()
    search = Search(x, params, context, starts(x, raw_mirror(x), params), mirror_distortion(x, params),
                    decision_size(x, params))
    edges = directed_edges(shape.F)
    edges = edges[edges[:, 0] < edges[:, 1]]

    def scored(T):
        hit = mirror_hit_rates({"T": T}, a, b, x.geodesics, x.area)["T"]
        variants = {f"tear_{r}": len(torn_edges(T, shape.V, edges, r * x.scale)) / len(edges) for r in (0.05, 0.2, 0.3)}
        exact = float(np.mean(T[T] == np.arange(len(T))))  # map_signals' involution (the first table's was banded)
        return rounded({"hit": hit, **map_signals(x, T, params, search.distortion), **variants,
                        "involution_exact": exact})

    hypotheses = []
    for kept in params.kept:
        rows = []
        for candidate in coarse_candidates(search, kept):
            if candidate.same_as is not None:
                continue
            refined = refine_mirror(x, candidate.map, params, context, kept, (coarse_size(x, params), search.stop))
            rows.append({"start": candidate.start, "energy": round(candidate.energy(params.max_fixed), 5),
                         "coarse": scored(candidate.map), "refined": scored(refined)})
        hypotheses.append({"kept": kept, "candidates": rows})
    found = mirror_maps(x, params)
    return {"shape": path.stem, "half": shape_half(path.stem), "condition": condition, "vertices": x.n,
            "hypotheses": hypotheses,
            "chosen": found.chosen, "kept": found.kept, "final": scored(found.refined),
            "accepted": found.reports["refined"].accepted, "seconds": round(time.perf_counter() - start, 1)}


def main() -> None:
    import argparse

    from threadpoolctl import threadpool_limits

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--shapes", nargs="*", default=None, help="file stems (default: every one with ground truth)")
    parser.add_argument("--pair-step", type=int, default=5, help="score every N-th ground-truth pair (default 5)")
    parser.add_argument("--half", type=int, choices=(0, 1), default=None, help="only this half (default both)")
    parser.add_argument("--condition", default="clean", choices=CONDITIONS, metavar="C",
                        help=f"perturb each shape first (default clean; one of {', '.join(CONDITIONS)})"
                        .replace("%", "%%"))
    parser.add_argument("--seed", type=int, default=0, help="seed of the perturbation (default 0)")
    parser.add_argument("--resume", action="store_true", help="keep the shapes already in the output, skip them")
    parser.add_argument("--out", type=Path, default=None,
                        help="output (default benchmarks/mirror_candidates.json, mirror_candidates_CONDITION.json)")
    args = parser.parse_args()
    args.out = args.out or ROOT / "benchmarks" / candidates_file(args.condition)
    threadpool_limits(1)
    cache = SpectrumCache(default_cache_dir())
    rows = json.loads(args.out.read_text()) if args.resume and args.out.is_file() else []
    done = {r["shape"] for r in rows}
    for path in shared_shapes():
        if path.stem in done or (args.shapes is not None and path.stem not in args.shapes) or (
                args.half is not None and shape_half(path.stem) != args.half):
            continue
        if not (SHARED / "symmetry" / f"{path.stem}.vts").is_file():
            continue
        rows.append(shape_rows(path, args.pair_step, cache, args.condition, args.seed))
        best = max(c["refined"]["hit"] for h in rows[-1]["hypotheses"] for c in h["candidates"])
        print(f"{path.stem}: final {rows[-1]['final']['hit']:.3f} (accepted {rows[-1]['accepted']}), best candidate "
              f"{best:.3f}, {rows[-1]['seconds']} s", flush=True)
        rows.sort(key=lambda r: r["shape"])
        args.out.write_text(json.dumps(rows, indent=1))


if __name__ == "__main__":
    main()
