"""Benchmark: symmetry detection on every shared FAUST/TOSCA shape with ground truth (issue 19).

Per shape (``--eps auto --select auto``, the defaults of ``gisif evaluate``): ``gisif.evaluate.evaluate``
with the ground-truth pairs (every ``--pair-step``-th pair), 50 seeded orbit sources and the mirror
refinement to 200 eigenpairs. Reported: orbit precision/recall, raw and refined mirror hit rate
@0.05·√area, the refined map's fixed-point fraction, orientation and acceptance
(``gisif.mirror.map_report``), the error curves (fraction of counted pairs whose mirror is within
geodesic error r, r in [0, 0.25]·√area, Kim et al. 2011) and the seconds per shape. Writes
``benchmarks/symmetry.csv`` and ``.json`` and a PNG of the mean curves per dataset (FAUST, TOSCA),
raw vs refined; nothing is asserted.
``python scripts/bench_symmetry.py [--pair-step 5] [--cache DIR] [--plot docs/experiments/symmetry_curves.png]``.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from common import ROOT, SHARED, shared_shapes, write_rows
from gisif.spectral.cache import SpectrumCache, default_cache_dir
from gisif.experiments.evaluate import evaluate, pair_maps
from gisif.shapes.io import read_shape, read_vts
from gisif.analysis.pipeline import analyze


def shape_row(path: Path, pair_step: int, cache) -> dict:
    truth = SHARED / "symmetry" / path.stem
    a, b = (read_vts(f"{truth}{suffix}") for suffix in (".vts", ".sym.vts"))
    start = time.perf_counter()
    shape = read_shape(path)
    analysis = analyze(shape, eps="auto", select="auto", cache=cache)
    scores = evaluate(analysis, pair_maps(a, b, shape.n_vertices), (a[::pair_step], b[::pair_step]), cache=cache)
    refined = scores["mirror_maps"]["refined"]
    row = {"shape": path.stem, "dataset": path.stem.split("_")[0], "vertices": shape.n_vertices,
           "orbit_precision": round(scores["orbit_precision"], 3), "orbit_recall": round(scores["orbit_recall"], 3),
           "raw_hit_rate": round(scores["mirror_hit_rate"]["raw"], 4),
           "refined_hit_rate": round(scores["mirror_hit_rate"]["refined"], 4),
           "refined_fixed_fraction": round(refined["fixed_fraction"], 3),
           "refined_orientation": round(refined["orientation"], 3), "refined_accepted": refined["accepted"],
           "seconds": round(time.perf_counter() - start, 1),
           "curve_raw": [round(v, 4) for v in scores["mirror_error_curve"]["raw"]],
           "curve_refined": [round(v, 4) for v in scores["mirror_error_curve"]["refined"]]}
    print({k: v for k, v in row.items() if not k.startswith("curve")}, flush=True)
    return row


def plot_curves(rows: list[dict], radii: list[float], out: Path) -> None:
    """Mean error curve per dataset, raw (dashed) and refined (solid)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4.2))
    for dataset, colour in (("faust", "tab:blue"), ("tosca", "tab:red")):
        chosen = [r for r in rows if r["dataset"] == dataset]
        for kind, style in (("raw", "--"), ("refined", "-")):
            mean = np.mean([r[f"curve_{kind}"] for r in chosen], axis=0)
            ax.plot(radii, mean, style, color=colour, label=f"{dataset.upper()} {kind} ({len(chosen)} shapes)")
    ax.set_xlabel("geodesic error r / sqrt(area)")
    ax.set_ylabel("fraction of mirrors within r")
    ax.set_xlim(0, 0.25)
    ax.set_ylim(0, 1.01)
    ax.grid(alpha=0.3)
    ax.legend(loc="lower right")
    fig.tight_layout()
    fig.savefig(out, dpi=120)


def main() -> None:
    from gisif.experiments.evaluate import CURVE_RADII

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--pair-step", type=int, default=5, help="score every N-th ground-truth pair (default 5)")
    parser.add_argument("--cache", type=Path, default=None, help="spectrum cache folder (default the CLI's)")
    parser.add_argument("--out", type=Path, default=ROOT / "benchmarks")
    parser.add_argument("--plot", type=Path, default=ROOT / "docs" / "experiments" / "symmetry_curves.png")
    args = parser.parse_args()
    cache = SpectrumCache(args.cache or default_cache_dir())
    rows = [shape_row(path, args.pair_step, cache) for path in shared_shapes()
            if (SHARED / "symmetry" / f"{path.stem}.vts").is_file()]
    write_rows([{k: v for k, v in r.items() if not k.startswith("curve")} for r in rows], args.out, "symmetry")
    (args.out / "symmetry_curves.json").write_text(json.dumps({"radii": CURVE_RADII.round(4).tolist(),
                                                               "rows": rows}, indent=1))
    plot_curves(rows, CURVE_RADII.tolist(), args.plot)
    print(f"wrote {args.plot}")


if __name__ == "__main__":
    main()
