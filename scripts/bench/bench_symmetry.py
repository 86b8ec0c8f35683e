"""Benchmark: mirror maps and orbits on every shared FAUST/TOSCA shape with ground truth, beside a peer (issue 28).

Per shape (``--eps auto --select auto``, the defaults of ``gisif evaluate``, one solve of ``--refine-k``
eigenpairs): ``gisif.evaluate.evaluate`` with the ground-truth pairs (every ``--pair-step``-th pair), 50 seeded
orbit sources. Reported: orbit precision/recall; raw and refined mirror hit rate @0.05·√area (geodesic) over the
counted pairs (partners farther apart than 0.2·√area, ``mirror_hit_rate``) and over all pairs with the mean
geodesic error / √area (``mirror_all_pairs``); the refined map's report (fixed fraction, orientation,
distortion, confidence, accepted: an accepted map with hit rate < 0.90 is a *false accept*); which start the
map came from; the seconds of the mirror maps (spectra cached); and the half of the shapes each belongs to (by
FAUST subject and TOSCA class, ``common.shape_half``: no body in both): every constant of the mirror search was
chosen on one half and checked on the other (docs/experiments/symmetry_generalization.md,
docs/experiments/mirror_acceptance.md), so the summary prints each half and each FAUST pose. Where
``check_mirror_candidates.py`` and ``check_mirror_acceptance.py`` have run, it adds their oracle rate (a candidate
whose refined map is right exists), chosen rate and the acceptance's ROC area per half.

The peer (``--peer``, pyfmaps = pyFM, ``pip install -e '.[bench]'``): Ren et al. 2018's orientation-reversing
functional map of the shape onto itself (WKS descriptors, 35 eigenfunctions, pyFM's defaults of its README with
``w_orient=1``) refined by ZoomOut to 100 eigenfunctions (Melzi et al. 2019), scored by the same pairs and metric.

``--processes``: also the wall time of whole ``gisif mirror`` and ``gisif evaluate --pairs`` processes per shape
with an empty spectrum cache (``--no-cache``), as a user runs them.

Writes ``benchmarks/symmetry.{csv,json}`` and ``benchmarks/symmetry_curves.json`` after every shape (``--resume``
keeps them and skips the shapes there; ``--first``/``--count`` split the sweep) and, with every shape done, the plot
of the mean curves; nothing is asserted.
``python scripts/bench/bench_symmetry.py [--pair-step 5] [--peer] [--processes] [--shapes NAME ...] [--resume]``.
"""

from __future__ import annotations

import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # scripts/: common.py

import numpy as np

from common import GOOD_HIT_RATE, ROOT, SHARED, shape_half, shared_shapes, write_rows
from gisif.analysis.pipeline import analyze, prepare
from gisif.experiments.evaluate import CURVE_RADII, evaluate, mirror_scores, pair_maps
from gisif.shapes.io import read_shape, read_vts
from gisif.spectral.cache import SpectrumCache, default_cache_dir
from gisif.symmetry.params import SymmetryParams


def peer_map(V: np.ndarray, F: np.ndarray, k_fit: int = 35, k_final: int = 100) -> np.ndarray:
    """Ren et al. 2018's orientation-reversing self-map with pyFM, refined by ZoomOut to ``k_final``."""
    from pyFM.functional import FunctionalMapping
    from pyFM.mesh import TriMesh

    mesh = TriMesh(V, F)
    model = FunctionalMapping(mesh, mesh)
    model.preprocess(n_descr=100, descr_type="WKS", k_process=k_final, subsample_step=5)
    model.fit(K=(k_fit, k_fit), w_descr=1e0, w_lap=1e-2, w_dcomm=1e-1, w_orient=1.0, orient_reversing=True)
    return model.get_p2p(FM=model.zoomout_refine(nit=k_final - k_fit, step=1))


def process_seconds(argv: list[str]) -> float:
    """Wall time of one ``gisif`` process (its output discarded)."""
    start = time.perf_counter()
    subprocess.run([sys.executable, "-m", "gisif", *argv], check=True, capture_output=True)
    return time.perf_counter() - start


def cli_times(path: Path, truth: Path) -> dict:
    with tempfile.TemporaryDirectory() as folder:
        mirror = process_seconds(["mirror", str(path), "--no-cache", "--quiet", "--out", f"{folder}/m.npz"])
        pairs = process_seconds(["evaluate", str(path), "--pairs", f"{truth}.vts", f"{truth}.sym.vts", "--no-cache",
                                 "--quiet", "--out", f"{folder}/e.json"])
    return {"mirror_process_s": round(mirror, 2), "evaluate_process_s": round(pairs, 2)}


def shape_row(path: Path, half: int, args, cache) -> dict:
    truth = SHARED / "symmetry" / path.stem
    a, b = (read_vts(f"{truth}{suffix}") for suffix in (".vts", ".sym.vts"))
    pairs = (a[::args.pair_step], b[::args.pair_step])
    shape = prepare(read_shape(path), 100)[0][0]
    params = SymmetryParams()
    analysis = analyze(shape, eps="auto", select="auto", cache=cache, solve_k=params.refine_k)
    start = time.perf_counter()
    found = analysis.mirror_maps(params, cache)
    mirror_seconds = time.perf_counter() - start
    scores = evaluate(analysis, pair_maps(a, b, shape.n_vertices), pairs, params=params, cache=cache)
    report = scores["mirror_maps"]["refined"]
    every = scores["mirror_all_pairs"]
    row = {"shape": path.stem, "dataset": path.stem.split("_")[0], "half": half, "vertices": shape.n_vertices,
           "orbit_precision": round(scores["orbit_precision"], 3), "orbit_recall": round(scores["orbit_recall"], 3),
           "raw_hit_rate": round(scores["mirror_hit_rate"]["raw"], 4),
           "refined_hit_rate": round(scores["mirror_hit_rate"]["refined"], 4),
           "all_pairs_hit_rate": round(every["refined"]["hit_rate"], 4),
           "all_pairs_mean_error": round(every["refined"]["mean_error"], 4),
           "refined_fixed_fraction": round(report["fixed_fraction"], 3),
           "refined_orientation": round(report["orientation"], 3), "refined_distortion": round(report["distortion"], 4),
           "refined_confidence": round(report["confidence"], 3), "refined_involution": round(report["involution"], 3),
           "refined_tear": report["tear"], "refined_probability": report["probability"],
           "refined_accepted": report["accepted"],
           "false_accept": report["accepted"] and scores["mirror_hit_rate"]["refined"] < GOOD_HIT_RATE,
           "reason": report["reason"], "chosen": found.chosen, "mirror_s": round(mirror_seconds, 2),
           "curve_raw": [round(v, 4) for v in scores["mirror_error_curve"]["raw"]],
           "curve_refined": [round(v, 4) for v in scores["mirror_error_curve"]["refined"]]}
    if args.peer:
        clock = time.perf_counter()
        peer = peer_map(shape.V, shape.F)
        seconds = time.perf_counter() - clock
        x = analysis.symmetry_input(params.refine_k)
        peer_scores = mirror_scores({"peer": peer}, *pairs, x.geodesics, x.area)
        row.update({"peer_hit_rate": round(peer_scores["mirror_hit_rate"]["peer"], 4),
                    "peer_all_pairs_hit_rate": round(peer_scores["mirror_all_pairs"]["peer"]["hit_rate"], 4),
                    "peer_all_pairs_mean_error": round(peer_scores["mirror_all_pairs"]["peer"]["mean_error"], 4),
                    "peer_s": round(seconds, 1)})
    if args.processes:
        row.update(cli_times(path, truth))
    print({k: v for k, v in row.items() if not k.startswith("curve")}, flush=True)
    return row


def candidate_rates(out: Path) -> list[str]:
    """Per half: the oracle and chosen rates of ``benchmarks/mirror_candidates.json`` and the acceptance's ROC area
    and false accepts on the held-out half (``benchmarks/mirror_acceptance.json``), where those checks have run."""
    lines = []
    candidates, acceptance = out / "mirror_candidates.json", out / "mirror_acceptance.json"
    if candidates.is_file():
        table = json.loads(candidates.read_text())
        for half in (0, 1):
            chosen = [r for r in table if r["half"] == half]
            oracle = sum(max(c["refined"]["hit"] for h in r["hypotheses"] for c in h["candidates"]) >= GOOD_HIT_RATE
                         for r in chosen)
            right = sum(r["final"]["hit"] >= GOOD_HIT_RATE for r in chosen)
            lines.append(f"half {half}: oracle rate {oracle}/{len(chosen)} (a candidate's refined map is right), "
                         f"chosen rate {right}/{len(chosen)}")
    if acceptance.is_file():
        for name, fitted in json.loads(acceptance.read_text()).items():
            held = next(v for k, v in fitted.items() if k.startswith("half") and "training" not in k)
            lines.append(f"acceptance {name}, on the other half: ROC area {held['roc_area']}, false accepts "
                         f"{held['false_accepts']} of {held['wrong']} wrong maps, right maps rejected "
                         f"{held['rejected_right']} of {held['right']}")
    return lines


def summary(rows: list[dict]) -> list[str]:
    """The targets' rows: per dataset, half and FAUST pose: means, minima, shapes below 0.90, false accepts, times."""
    lines = []
    groups = [("all", rows)] + [(d.upper(), [r for r in rows if r["dataset"] == d]) for d in ("faust", "tosca")]
    groups += [(f"half {h}", [r for r in rows if r["half"] == h]) for h in (0, 1)]
    groups += [(f"pose {p}", [r for r in rows if r["dataset"] == "faust" and int(r["shape"][-1]) == p])
               for p in range(10)]
    for name, chosen in groups:
        if not chosen:
            continue
        hit = np.array([r["refined_hit_rate"] for r in chosen])
        line = (f"{name:7s} {len(chosen):2d} shapes: refined hit rate mean {hit.mean():.3f} min {hit.min():.3f}, "
                f"{int((hit < GOOD_HIT_RATE).sum())} below {GOOD_HIT_RATE}; all pairs: hit rate mean "
                f"{np.mean([r['all_pairs_hit_rate'] for r in chosen]):.3f}, mean error "
                f"{np.mean([r['all_pairs_mean_error'] for r in chosen]):.4f} (max "
                f"{max(r['all_pairs_mean_error'] for r in chosen):.4f}); false accepts "
                f"{sum(r['false_accept'] for r in chosen)}, rejected {sum(not r['refined_accepted'] for r in chosen)}; "
                f"mirror s median {np.median([r['mirror_s'] for r in chosen]):.2f} "
                f"max {max(r['mirror_s'] for r in chosen):.2f}")
        if "peer_hit_rate" in chosen[0]:
            peer = np.array([r["peer_hit_rate"] for r in chosen])
            line += (f"; peer (Ren 2018 + ZoomOut) mean {peer.mean():.3f} min {peer.min():.3f}, all pairs "
                     f"{np.mean([r['peer_all_pairs_hit_rate'] for r in chosen]):.3f}; gisif ahead on "
                     f"{int((hit >= peer).sum())}/{len(chosen)}")
        if "mirror_process_s" in chosen[0]:
            line += "".join(f"; {key} median {np.median([r[key] for r in chosen]):.2f} max "
                            f"{max(r[key] for r in chosen):.2f}" for key in ("mirror_process_s", "evaluate_process_s"))
        lines.append(line)
    return lines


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
    import argparse

    from threadpoolctl import threadpool_limits

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--pair-step", type=int, default=5, help="score every N-th ground-truth pair (default 5)")
    parser.add_argument("--peer", action="store_true", help="the Ren et al. 2018 + ZoomOut column (pyfmaps)")
    parser.add_argument("--processes", action="store_true", help="time whole gisif mirror/evaluate processes")
    parser.add_argument("--shapes", nargs="*", default=None, help="file stems (default: every one with ground truth)")
    parser.add_argument("--first", type=int, default=0, help="start at this shape (sorted), to split the sweep")
    parser.add_argument("--count", type=int, default=None, help="at most this many shapes")
    parser.add_argument("--resume", action="store_true", help="keep the rows of OUT/symmetry_curves.json, skip those")
    parser.add_argument("--cache", type=Path, default=None, help="spectrum cache folder (default the CLI's)")
    parser.add_argument("--out", type=Path, default=ROOT / "benchmarks")
    parser.add_argument("--plot", type=Path, default=ROOT / "docs" / "experiments" / "symmetry_curves.png")
    args = parser.parse_args()
    threadpool_limits(1)
    cache = SpectrumCache(args.cache or default_cache_dir())
    paths = [p for p in shared_shapes() if (SHARED / "symmetry" / f"{p.stem}.vts").is_file()]
    saved = args.out / "symmetry_curves.json"
    rows = json.loads(saved.read_text())["rows"] if args.resume and saved.is_file() else []
    done = {r["shape"] for r in rows}
    for path in paths[args.first:None if args.count is None else args.first + args.count]:
        if path.stem in done or (args.shapes is not None and path.stem not in args.shapes):
            continue
        rows.append(shape_row(path, shape_half(path.stem), args, cache))
        rows.sort(key=lambda r: r["shape"])
        write_rows([{k: v for k, v in r.items() if not k.startswith("curve")} for r in rows], args.out, "symmetry")
        saved.write_text(json.dumps({"radii": CURVE_RADII.round(4).tolist(), "rows": rows}, indent=1))
    print("\n".join(summary(rows) + candidate_rates(args.out)))
    if len(rows) == len(paths):
        plot_curves(rows, CURVE_RADII.tolist(), args.plot)
        print(f"wrote {args.plot}")


if __name__ == "__main__":
    main()
