"""Benchmark: automatic multiplicities (--eps auto) and GISIF selection (--select auto) against fixed choices.

Part 1, synthetic shapes with known multiplicities: the sphere (1, 3, 5, 7, …),
the exact star and wheel (1 and 2), the rounded box (all 1), each exact,
remeshed (pymeshlab, 0.8 × the mean edge length) and with 5% edge-length normal
noise (three seeds). Truth: analytic for the sphere, all simple for the box
(D2h has only one-dimensional representations), the exact mesh's numerically
equal groups for the star and wheel, carried to the perturbed meshes by
eigenvector overlap (``gisif.experiments.evaluate.transferred_groups``). A case is right
when the groups of its first 50 eigenvalues are exactly the true ones; the
per-eigenvalue rate is reported too, for ``auto`` and for every fixed ε, and
for ``auto_exact_maps``: the same decisions tested against the shape's true
symmetries instead of its SFD self-map (each vertex sent by a random true
symmetry, ``mixed_symmetry_map``), which bounds what a better self-map could give.

Part 2, the shared FAUST/TOSCA shapes: mirror hit rate (over every
``--pair-step``-th ground-truth pair) of the raw SFD map and of the refined map
(``gisif.symmetry.mirror.mirror_maps``: ZoomOut restricted to involutions, grown to
200 eigenpairs), with the paper's defaults (k = 100,
ε = 0.1, first m = 15) and with ``--eps auto --select auto``, and the
segmentation symmetry of K = 6 segments (``gisif.symmetry.applications.segmentation.segment_analysis``,
with and without the SFE diffusion) over the vertices the pairs list.

Writes ``benchmarks/multiplicity.csv``, ``benchmarks/mirror_auto.csv`` and both
as JSON, and prints the tables. Nothing is asserted.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # scripts/: common.py

import numpy as np

from common import ROOT, SHARED, shared_shapes, write_rows
from gisif import Params
from gisif.experiments.evaluate import exact_groups, grouping_scores, mirror_hit_rates, transferred_groups
from gisif.experiments.perturb import gaussian_noise, mean_edge_length
from gisif.invariants.groups import group_eigenvalues
from gisif.invariants.multiplicity import auto_groups, coarse_self_map
from gisif.spectral.cache import SpectrumCache
from gisif.spectral.operators import laplace_beltrami
from gisif.spectral.spectrum import eigenpairs
from gisif.synthetic import rounded_box, sphere, star, wheel
from gisif.synthetic.variants import remeshed

#: The paper's parameters (fixed ε = 0.1, first m GISIFs), compared with the defaults.
PAPER = Params.paper()

FIXED = (0.01, 0.02, 0.05, 0.1, 0.2, 0.3, 0.5, 1.0)
COUNT = 50
K = 70


def spectrum_of(shape):
    return eigenpairs(*laplace_beltrami(shape), K)


def sphere_truth(k: int) -> np.ndarray:
    sizes = np.arange(1, 2 * int(np.sqrt(k)) + 4, 2)
    edges = np.concatenate([[0], np.cumsum(sizes)])
    return np.column_stack([edges[:-1], edges[1:]])


def variants(symmetric, seeds: range):
    """(name, shape, symmetry maps): the noise keeps vertex ids, the remeshed shape maps to nearest vertices."""
    shape = symmetric.shape
    yield "exact", shape, symmetric.perms
    again = remeshed(symmetric, 0.8 * mean_edge_length(shape))
    yield "remeshed", again.shape, again.perms
    for seed in seeds:
        yield f"noise5%-{seed}", gaussian_noise(shape, 0.05, seed=seed)[0], symmetric.perms


def mixed_symmetry_map(perms: np.ndarray, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """A self-map sending each vertex by a randomly chosen (seeded) true non-identity symmetry, in the
    ``(ids, M)`` form of ``auto_groups``: the invariance test with the best possible map."""
    n = perms.shape[1]
    moving = np.flatnonzero((perms != np.arange(n)).any(axis=1))
    choice = np.random.default_rng(seed).choice(moving, size=n)
    return np.arange(n), perms[choice, np.arange(n)]


def synthetic_rows(seeds: range) -> list[dict]:
    rows = []
    for name, symmetric in (("sphere", sphere(3)), ("star", star()), ("wheel", wheel()),
                            ("rounded_box", rounded_box(6))):
        reference = spectrum_of(symmetric.shape)
        for variant, shape, perms in variants(symmetric, seeds):
            spec = spectrum_of(shape)
            if name == "sphere":
                truth = sphere_truth(K)
            elif name == "rounded_box":
                truth = np.column_stack([np.arange(K), np.arange(1, K + 1)])
            elif variant == "exact":
                truth = exact_groups(spec.eigenvalues)
            else:
                truth = transferred_groups(reference, symmetric.shape.V, spec, shape.V)
            row = {"shape": name, "variant": variant, "vertices": shape.n_vertices}
            found, _ = auto_groups(spec, shape.V)
            row["auto_case"], row["auto_eigenvalues"] = grouping_scores(found, truth, COUNT)
            with_truth_maps = found if coarse_self_map(spec, shape.V) is None else \
                auto_groups(spec, shape.V, mixed_symmetry_map(perms))[0]  # the sphere: gaps alone decide
            row["auto_exact_maps_case"], row["auto_exact_maps_eigenvalues"] = grouping_scores(with_truth_maps, truth,
                                                                                              COUNT)
            for eps in FIXED:
                fixed = group_eigenvalues(spec.eigenvalues, eps, spec.area)
                row[f"eps{eps:g}_case"], row[f"eps{eps:g}_eigenvalues"] = grouping_scores(fixed, truth, COUNT)
            rows.append(row)
            print(f"{name:12s} {variant:12s} auto {row['auto_case']!s:5s} {row['auto_eigenvalues']:.2f}", flush=True)
    return rows


def mirror_rows(pair_step: int) -> list[dict]:
    import tempfile

    with tempfile.TemporaryDirectory() as folder:  # one refinement solve per shape serves both starts
        return [mirror_row(path, pair_step, SpectrumCache(folder)) for path in shared_shapes()]


def mirror_row(path: Path, pair_step: int, cache) -> dict:
    from gisif import analyze, regroup
    from gisif.shapes.geodesics import GeodesicDistances
    from gisif.shapes.io import read_shape, read_vts

    truth = SHARED / "symmetry" / path.stem
    a, b = (read_vts(f"{truth}{suffix}")[::pair_step] for suffix in (".vts", ".sym.vts"))
    shape = read_shape(path)
    paper = analyze(shape, params=PAPER)
    auto = regroup(paper, eps="auto", select="auto")
    maps = {}
    for label, result in (("paper", paper), ("auto", auto)):
        maps[f"{label}_raw"], maps[f"{label}_refined"] = result.mirror(cache=cache)
    rates = mirror_hit_rates(maps, a, b, GeodesicDistances(shape), paper.spectrum.area)
    segmentation = segmentation_rows(paper, auto, read_vts(f"{truth}.vts"), read_vts(f"{truth}.sym.vts"))
    print(f"{path.stem:16s} raw: paper {rates['paper_raw']:.3f}, auto {rates['auto_raw']:.3f}; refined: paper "
          f"{rates['paper_refined']:.3f}, auto {rates['auto_refined']:.3f} (SFE of {len(auto.sfe_columns)} GISIFs); "
          f"segmentation symmetry {segmentation}", flush=True)
    return {"shape": path.stem, **{f"{key}_hit_rate": value for key, value in rates.items()},
            "paper_groups": len(paper.groups), "auto_groups": len(auto.groups),
            "auto_sfe_gisifs": len(auto.sfe_columns), **segmentation}


def segmentation_rows(paper, auto, a, b) -> dict:
    """Segmentation symmetry (K = 6, over the vertices the pairs list) of both analyses, with the default
    SFE diffusion and without it (the paper's plain k-means)."""
    from gisif.experiments.evaluate import listed_vertices, pair_maps, segmentation_symmetry
    from gisif.symmetry.applications.segmentation import segment_analysis
    from gisif.symmetry.params import SMOOTHING

    n = paper.shape.n_vertices
    known, maps = listed_vertices(a, b, n), pair_maps(a, b, n)
    return {f"{label}_segmentation_{kind}":
            round(segmentation_symmetry(segment_analysis(result.symmetry_input(), 6, 0, smoothing), maps, known), 3)
            for label, result in (("paper", paper), ("auto", auto))
            for kind, smoothing in (("plain", 0.0), ("smoothed", SMOOTHING))}


def summarize(rows: list[dict]) -> None:
    print(f"\n{'method':>16} {'cases right':>12} {'eigenvalues right':>18}")
    for method in ["auto", "auto_exact_maps"] + [f"eps{eps:g}" for eps in FIXED]:
        cases = np.mean([r[f"{method}_case"] for r in rows])
        values = np.mean([r[f"{method}_eigenvalues"] for r in rows])
        print(f"{method:>16} {cases:>12.2f} {values:>18.3f}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=ROOT / "benchmarks")
    parser.add_argument("--seeds", type=int, default=3, help="noise seeds per shape (default 3)")
    parser.add_argument("--first-seed", type=int, default=0,
                        help="first noise seed (default 0; the thresholds were chosen on seeds 0-2, so "
                             "--first-seed 3 is a held-out check)")
    parser.add_argument("--synthetic-only", action="store_true", help="skip the FAUST/TOSCA mirror part")
    parser.add_argument("--pair-step", type=int, default=5, help="use every N-th ground-truth pair (default 5)")
    args = parser.parse_args()
    rows = synthetic_rows(range(args.first_seed, args.first_seed + args.seeds))
    stem = "multiplicity" if args.first_seed == 0 else f"multiplicity_seeds{args.first_seed}"
    write_rows(rows, args.out, stem)
    summarize(rows)
    if (SHARED / "meshes").is_dir() and not args.synthetic_only:
        write_rows(mirror_rows(args.pair_step), args.out, "mirror_auto")


if __name__ == "__main__":
    main()
