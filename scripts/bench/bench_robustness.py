"""Benchmark: symmetry detection under perturbations, GISIF mirror map against an AGD baseline (issue 19).

Per shared FAUST/TOSCA shape with ground truth and per condition (``CONDITIONS``: clean; Gaussian
noise along the normals of 5/10/20% of the mean edge length, seed ``--seed``; isotropic remeshing to
the mean edge length; quadric decimation to 50% of the faces; a bridge, i.e. a thin tube between two
spatially close, geodesically distant parts, genus + 1; all from ``gisif.experiments.perturb``):
the default analysis (``gisif.analysis.pipeline.analyze``, ``eps="auto"``, ``select="auto"``) and
``gisif.experiments.evaluate.evaluate`` with every ``--pair-step``-th ground-truth pair and
``--sources`` seeded orbit sources. Reported: refined and raw mirror hit rate @0.05·√area, orbit
precision/recall, the refined map's report and whether it is a *false accept* (accepted as a mirror with a hit
rate below 0.9: the acceptance test as a classifier under each perturbation), and the hit rate of an AGD
detector (Kim et al. 2010 style,
``gisif.experiments.baselines.agd_images``: the closest-AGD local minimum of |AGD − AGD(p)| outside p's
``SOURCE_BASIN``·√area basin) over the same counted sources and radius
(``gisif.experiments.evaluate.mirror_errors``), and of the same detector on (AGD, MGD), each divided by
its standard deviation (``agd_mgd_hit_rate``).

Ground truth on a perturbed mesh: noise keeps the vertices and their ids; otherwise each listed vertex
becomes the perturbed mesh's vertex nearest its original position (``transfer_pairs``; the bridge
keeps every vertex outside its two holes in place), and ``transfer_error`` says how far that moved it.

Shapes run with FAUST and TOSCA interleaved (``balanced``). Writes ``OUT/robustness.csv`` and ``.json``
after every row (a killed run keeps its rows; ``--resume`` skips the shape × condition pairs already there),
a plot (``--plot``) and prints the table of
``docs/experiments/robustness_symmetry.md``; nothing is asserted.
``python scripts/bench/bench_robustness.py [--pair-step 20] [--sources 20] [--shapes faust_000 ...]
[--cache DIR] [--resume] [--plot-only]``.
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # scripts/: common.py

import numpy as np
from common import (CONDITIONS, GOOD_HIT_RATE, ROOT, SHARED, experiment_parser, perturbed, shared_shapes,
                    transfer_pairs, write_rows)

from gisif.analysis.pipeline import analyze
from gisif.experiments.baselines import agd, agd_images, mgd
from gisif.experiments.evaluate import HIT_RADIUS, evaluate, mirror_errors, pair_maps
from gisif.shapes.geodesics import GeodesicDistances
from gisif.shapes.io import read_shape, read_vts
from gisif.shapes.topology import euler_characteristic
from gisif.spectral.cache import SpectrumCache, default_cache_dir
from gisif.symmetry.params import SymmetryParams
from gisif.symmetry.applications.orbits import SOURCE_BASIN
from gisif.symmetry.minima import neighbourhood_graph

#: Area-weighted AGD samples (``gisif.experiments.baselines.agd``), as in ``gisif picture``'s agd field.
AGD_SAMPLES = 200


def condition_row(path: Path, shape, condition: str, args, cache) -> dict:
    truth = SHARED / "symmetry" / path.stem
    a, b = (read_vts(f"{truth}{suffix}") for suffix in (".vts", ".sym.vts"))
    a, b = a[::args.pair_step], b[::args.pair_step]
    start = time.perf_counter()
    new, _, applied = perturbed(shape, condition, args.seed)
    pa, pb, moved = transfer_pairs(shape, new, a, b)
    analysis = analyze(new, cache=cache, solve_k=SymmetryParams.refine_k)  # one solve, as the CLI
    new = analysis.shape
    scores = evaluate(analysis, pair_maps(pa, pb, new.n_vertices), (pa, pb), sources=args.sources,
                      seed=args.seed, cache=cache)
    seconds_gisif = time.perf_counter() - start
    start = time.perf_counter()
    area = analysis.spectrum.area
    geodesics = GeodesicDistances(new)
    average = agd(geodesics, analysis.spectrum.mass, samples=AGD_SAMPLES, seed=args.seed)
    graph = neighbourhood_graph(new)
    minimal = mgd(geodesics, average, graph)
    both = np.column_stack([average / average.std(), minimal / minimal.std()])  # each in units of its spread
    sources, basin = np.unique(pa), SOURCE_BASIN * np.sqrt(area)
    maps = {name: np.arange(new.n_vertices) for name in ("agd", "agd_mgd")}
    maps["agd"][sources] = agd_images(average, graph, sources, new.V, basin)
    maps["agd_mgd"][sources] = agd_images(both, graph, sources, new.V, basin)
    counted, errors = mirror_errors(maps, pa, pb, geodesics, area)
    refined = scores["mirror_maps"]["refined"]
    row = {"shape": path.stem, "dataset": path.stem.split("_")[0], "condition": condition,
           "perturbation": applied, "vertices": new.n_vertices, "euler": euler_characteristic(new),
           "pairs": len(pa), "counted_pairs": int(counted.sum()),
           "transfer_error": round(float(np.mean(moved) / np.sqrt(area)), 5),
           "refined_hit_rate": round(scores["mirror_hit_rate"]["refined"], 4),
           "raw_hit_rate": round(scores["mirror_hit_rate"]["raw"], 4),
           **{f"{name}_hit_rate": round(float(np.mean(e <= HIT_RADIUS)) if counted.any() else float("nan"), 4)
              for name, e in errors.items()},
           "orbit_precision": round(scores["orbit_precision"], 3), "orbit_recall": round(scores["orbit_recall"], 3),
           "refined_accepted": refined["accepted"], "refined_orientation": round(refined["orientation"], 3),
           "refined_confidence": round(refined["confidence"], 3), "refined_fixed": round(refined["fixed_fraction"], 3),
           "false_accept": refined["accepted"] and scores["mirror_hit_rate"]["refined"] < GOOD_HIT_RATE,
           "seconds_gisif": round(seconds_gisif, 1), "seconds_agd": round(time.perf_counter() - start, 1)}
    print({k: row[k] for k in ("shape", "condition", "vertices", "euler", "refined_hit_rate", "agd_hit_rate",
                               "agd_mgd_hit_rate", "orbit_recall", "seconds_gisif", "seconds_agd")}, flush=True)
    return row


def summary(rows: list[dict]) -> list[str]:
    """Markdown table: per condition and dataset, mean / min of the refined and AGD hit rates and orbit recall."""
    lines = ["| condition | set | shapes | GISIF refined hit rate mean / min | AGD hit rate mean / min | "
             "AGD+MGD hit rate mean / min | "
             "raw hit rate mean | orbit recall mean / min | orbit precision mean | refined < 0.9 | false accepts | "
             "rejected |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for condition in CONDITIONS:
        for dataset in ("faust", "tosca", "all"):
            chosen = [r for r in rows if r["condition"] == condition and dataset in (r["dataset"], "all")]
            if not chosen:
                continue

            def stat(key):
                v = np.array([r[key] for r in chosen], dtype=float)
                return f"{np.nanmean(v):.3f} / {np.nanmin(v):.3f}"

            below = sum(r["refined_hit_rate"] < GOOD_HIT_RATE for r in chosen)
            lines.append(f"| {condition} | {dataset.upper() if dataset != 'all' else 'all'} | {len(chosen)} | "
                         f"{stat('refined_hit_rate')} | {stat('agd_hit_rate')} | {stat('agd_mgd_hit_rate')} | "
                         f"{np.mean([r['raw_hit_rate'] for r in chosen]):.3f} | {stat('orbit_recall')} | "
                         f"{np.mean([r['orbit_precision'] for r in chosen]):.3f} | {below} | "
                         f"{sum(bool(r.get('false_accept')) for r in chosen)} | "
                         f"{sum(not r['refined_accepted'] for r in chosen)} |")
    return lines


def plot(rows: list[dict], out: Path) -> None:
    """Hit rate per condition, GISIF refined vs AGD, one panel per dataset: the mean, bars down to the minimum."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(11, 4), sharey=True)
    x = np.arange(len(CONDITIONS))
    for ax, dataset in zip(axes, ("faust", "tosca")):
        for offset, key, label, colour in ((-0.27, "refined_hit_rate", "GISIF refined mirror map", "tab:blue"),
                                           (0.0, "agd_hit_rate", "AGD detector", "tab:orange"),
                                           (0.27, "agd_mgd_hit_rate", "AGD+MGD detector", "tab:green")):
            means, mins, counts = [], [], []
            for condition in CONDITIONS:
                v = np.array([r[key] for r in rows if r["dataset"] == dataset and r["condition"] == condition], float)
                means.append(np.nanmean(v) if len(v) else np.nan)
                mins.append(np.nanmin(v) if len(v) else np.nan)
                counts.append(len(v))
            means, mins = np.array(means), np.array(mins)
            ax.bar(x + offset, means, 0.26, color=colour, label=label,
                   yerr=[means - mins, np.zeros_like(means)], capsize=3, error_kw={"elinewidth": 1})
        ax.axhline(GOOD_HIT_RATE, color="grey", lw=0.8, ls="--")
        ax.set_xticks(x, CONDITIONS, rotation=30, ha="right")
        ax.set_title(f"{dataset.upper()} ({max(counts)} shapes)")
        ax.set_ylim(0, 1.14)
        ax.grid(axis="y", alpha=0.3)
    axes[0].set_ylabel("mirror hit rate @ 0.05·√area (mean; bar to min)")
    axes[0].legend(loc="upper center", ncol=3, fontsize=8)
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=120)


def balanced(paths: list[Path]) -> list[Path]:
    """The shapes with the datasets interleaved in proportion (FAUST, TOSCA, TOSCA, …), so that a run stopped
    early has covered both alike."""
    datasets = [[p for p in paths if p.stem.split("_")[0] == d] for d in sorted({p.stem.split("_")[0] for p in paths})]
    return sorted(paths, key=lambda p: next((chosen.index(p) + 0.5) / len(chosen)
                                            for chosen in datasets if p in chosen))


def main() -> None:
    parser = experiment_parser(__doc__, ROOT / "benchmarks")
    parser.add_argument("--pair-step", type=int, default=20, help="score every N-th ground-truth pair (default 20)")
    parser.add_argument("--sources", type=int, default=20, help="seeded orbit sources per shape (default 20)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the noise, orbit sources and AGD samples")
    parser.add_argument("--shapes", nargs="*", default=None, help="run only these shapes (file stems)")
    parser.add_argument("--conditions", nargs="*", default=list(CONDITIONS), choices=CONDITIONS, metavar="C",
                        help=f"run only these conditions (default all: {', '.join(CONDITIONS)})".replace("%", "%%"))
    parser.add_argument("--cache", type=Path, default=None, help="spectrum cache folder (default the CLI's)")
    parser.add_argument("--resume", action="store_true",
                        help="keep the rows of OUT/robustness.json and skip the shape x condition pairs there")
    parser.add_argument("--plot", type=Path, default=ROOT / "docs" / "experiments" / "robustness_symmetry.png")
    parser.add_argument("--plot-only", action="store_true", help="redraw the plot and table from OUT/robustness.json")
    args = parser.parse_args()
    saved = args.out / "robustness.json"
    rows = json.loads(saved.read_text()) if (args.resume or args.plot_only) and saved.is_file() else []
    if not args.plot_only:
        cache = SpectrumCache(args.cache or default_cache_dir())
        done = {(r["shape"], r["condition"]) for r in rows}
        paths = balanced([p for p in shared_shapes() if (SHARED / "symmetry" / f"{p.stem}.vts").is_file()
                          and (args.shapes is None or p.stem in args.shapes)])
        start = time.perf_counter()
        for path in paths:
            shape = read_shape(path)
            for condition in (c for c in CONDITIONS if c in args.conditions):
                if (path.stem, condition) not in done:
                    rows.append(condition_row(path, shape, condition, args, cache))
                    write_rows(rows, args.out, "robustness")  # partial results as they come
        print(f"{len(paths)} shapes in {time.perf_counter() - start:.0f} s")
    rows.sort(key=lambda r: (r["shape"], CONDITIONS.index(r["condition"])))
    write_rows(rows, args.out, "robustness")
    plot(rows, args.plot)
    print(f"wrote {args.plot}")
    print("\n".join(summary(rows)))
    failing = [f"{r['shape']} {r['refined_hit_rate']:.3f}" for r in rows
               if r["condition"] == "noise 10%" and r["refined_hit_rate"] < GOOD_HIT_RATE]
    print(f"below {GOOD_HIT_RATE} under 10% noise: {', '.join(failing) or 'none'}")


if __name__ == "__main__":
    main()
