"""Check: settings of the mirror search on the shared FAUST/TOSCA shapes, chosen on one half, checked on the other.

Per shape (``--eps auto --select auto``, one solve of 200 eigenpairs) and per setting of ``SETTINGS``
(``SymmetryParams`` fields over the defaults): ``gisif.mirror_maps``, its seconds (spectra solved), the refined
map's report (fixed area, orientation, distortion, confidence, accepted; ``mirror_energy``) and its hit rates
against the ground-truth pairs (every ``--pair-step``-th; counted pairs as ``mirror_hit_rate``, all pairs with the
mean error as ``mirror_all_pairs``). ``half``: ``scripts/common.py``'s ``shape_half``, by body (no FAUST subject or
TOSCA animal in both); ``--report`` takes it from there for every row (rows written before 2026-12-25 stored the
older split by position in the sorted names, which the docs' table of that time used).

``--report`` (no computing) prints, for each setting, the mean and minimum hit rate and the shapes below 0.90 per
half, then the setting chosen on each half (highest mean hit rate there, of equal ones the faster) with its
numbers on the other half, and the acceptance test as a classifier over every map of every setting (a map with
hit rate < 0.90 is a bad one: false accepts, false rejects). Results: ``benchmarks/mirror_settings.json``
(each shape added when done; of a shape already there only the settings it lacks are run, all of them again when
it is named with ``--shapes``; ``--results`` names another file), ``--settings`` runs some of ``SETTINGS`` only.

Run: ``python scripts/checks/check_mirror_settings.py [--pair-step 5] [--first I --count N] [--shapes NAME ...]
[--settings NAME ...] [--results FILE]``, then the same with ``--report``.
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # scripts/: common.py

import numpy as np
from common import GOOD_HIT_RATE, ROOT, SHARED, experiment_parser, shape_half, shared_shapes
from threadpoolctl import threadpool_limits

from gisif.analysis.pipeline import analyze, prepare
from gisif.experiments.evaluate import mirror_scores
from gisif.shapes.io import read_shape, read_vts
from gisif.spectral.cache import SpectrumCache, default_cache_dir
from gisif.symmetry.params import SymmetryParams
from gisif.symmetry.maps.measures import coverage
from gisif.symmetry.mirror import mirror_maps
from gisif.symmetry.mirror.candidates import mirror_energy

#: The settings compared (``SymmetryParams`` fields over the defaults).
SETTINGS = {"kept 7": {"kept": (7,)}, "kept 7, 15": {"kept": (7, 15)},
            "kept 7, 15, fine 1500": {"kept": (7, 15), "fine_sample": 1500, "fine_step": 12},
            "kept 7, refine_k 100": {"kept": (7,), "refine_k": 100},
            "kept 7, 15, refine_k 100": {"kept": (7, 15), "refine_k": 100},
            "kept 7, 11, 15": {"kept": (7, 11, 15)}, "kept 7, 15, 25": {"kept": (7, 15, 25)}}


def shape_rows(path, half: int, pair_step: int, cache, settings: dict) -> dict:
    truth = SHARED / "symmetry" / path.stem
    pairs = [read_vts(f"{truth}{suffix}")[::pair_step] for suffix in (".vts", ".sym.vts")]
    shape = prepare(read_shape(path), 100)[0][0]
    x = analyze(shape, eps="auto", select="auto", cache=cache, solve_k=200).symmetry_input(200)
    rows, maps = {}, {}
    for name, changes in settings.items():
        start = time.perf_counter()
        found = mirror_maps(x, SymmetryParams(**changes))
        report = found.reports["refined"]
        maps[name] = found.refined
        rows[name] = {"seconds": time.perf_counter() - start, "chosen": found.chosen, "kept": found.kept,
                      "energy": mirror_energy(report.distortion, report.orientation, coverage(found.refined,
                                                                                              x.spectrum.mass)),
                      **report.as_dict()}
    scores = mirror_scores(maps, *pairs, x.geodesics, x.area)
    for name in settings:
        rows[name].update({"hit": scores["mirror_hit_rate"][name],
                           "hit_all": scores["mirror_all_pairs"][name]["hit_rate"],
                           "error": scores["mirror_all_pairs"][name]["mean_error"]})
    return {"shape": path.stem, "half": half, "settings": rows}


def summary(done: dict) -> list[str]:
    """Per setting and half: mean/min hit rate, shapes below GOOD_HIT_RATE, median seconds; the choice on each half
    checked on the other; the acceptance test as a classifier."""
    lines = []
    halves = {h: [r for r in done.values() if shape_half(r["shape"]) == h] for h in (0, 1)}
    means = {}
    for name in SETTINGS:
        for h, rows in halves.items():
            hit = np.array([r["settings"][name]["hit"] for r in rows if name in r["settings"]])
            if not len(hit):
                continue
            seconds = np.median([r["settings"][name]["seconds"] for r in rows if name in r["settings"]])
            means[name, h] = (hit.mean(), -seconds)
            bad = [r["shape"] for r in rows if r["settings"].get(name, {}).get("hit", 1) < GOOD_HIT_RATE]
            lines.append(f"{name:24s} half {h} ({len(hit)}): mean {hit.mean():.3f} min {hit.min():.3f}, "
                         f"{len(bad)} below {GOOD_HIT_RATE} {bad}; median {seconds:.1f} s")
    for h in (0, 1):
        chosen = max((n for n in SETTINGS if (n, h) in means), key=lambda n: means[n, h], default=None)
        if chosen is not None and (chosen, 1 - h) in means:
            lines.append(f"chosen on half {h}: {chosen}; on half {1 - h} it gives mean {means[chosen, 1 - h][0]:.3f}")
    maps = [m for r in done.values() for m in r["settings"].values()]
    false_accepts = sum(m["accepted"] and m["hit"] < GOOD_HIT_RATE for m in maps)
    false_rejects = sum(not m["accepted"] and m["hit"] >= GOOD_HIT_RATE for m in maps)
    lines.append(f"acceptance over {len(maps)} maps: {sum(m['hit'] < GOOD_HIT_RATE for m in maps)} bad, "
                 f"{false_accepts} accepted although bad, {false_rejects} rejected although good")
    return lines


def main() -> None:
    parser = experiment_parser(__doc__, ROOT / "benchmarks")
    parser.add_argument("--pair-step", type=int, default=5)
    parser.add_argument("--shapes", nargs="*", default=None, help="file stems (default: every one with ground truth)")
    parser.add_argument("--first", type=int, default=0, help="start at this shape (sorted), to split the sweep")
    parser.add_argument("--count", type=int, default=None, help="at most this many shapes")
    parser.add_argument("--report", action="store_true", help="print the summary of what is there")
    parser.add_argument("--cache", default=None, help="spectrum cache folder (default: gisif's)")
    parser.add_argument("--settings", nargs="*", choices=list(SETTINGS), default=list(SETTINGS),
                        help="the settings to run (default: all of SETTINGS)")
    parser.add_argument("--results", default="mirror_settings.json", help="file name under --out")
    args = parser.parse_args()
    out = args.out / args.results
    out.parent.mkdir(parents=True, exist_ok=True)
    done = json.loads(out.read_text()) if out.exists() else {}
    if args.report:
        print("\n".join(summary(done)))
        return
    threadpool_limits(1)
    cache = SpectrumCache(args.cache or default_cache_dir())
    paths = [p for p in shared_shapes() if (SHARED / "symmetry" / f"{p.stem}.vts").is_file()]
    for path in paths[args.first:None if args.count is None else args.first + args.count]:
        if args.shapes and path.stem not in args.shapes:
            continue
        stored = done.get(path.stem, {"settings": {}})["settings"]
        wanted = [name for name in args.settings if args.shapes or name not in stored]
        if not wanted:
            continue
        row = shape_rows(path, shape_half(path.stem), args.pair_step, cache, {name: SETTINGS[name] for name in wanted})
        done[path.stem] = {**row, "settings": {**stored, **row["settings"]}}
        print(path.stem, {n: round(r["hit"], 3) for n, r in done[path.stem]["settings"].items()}, flush=True)
        out.write_text(json.dumps(done, indent=1))


if __name__ == "__main__":
    main()
