"""Experiment: how far the shared left-right ground truth is from an isometry, and where the mirror maps miss it.

For every shared FAUST/TOSCA shape with ground-truth pairs (../shared/data/symmetry),
the mirror maps of ``--eps auto --select auto`` (``gisif.symmetry.mirror.mirror_maps``) are scored
as ``gisif evaluate`` scores them (``mirror_hit_rate``, over every ``--pair-step``-th
pair), and the ground truth itself is measured with the same tools:

* ``distortion_*``: ``gisif.experiments.evaluate.mirror_distortions``, the mean
  ``|d(x, y) − d(T x, T y)| / √area`` from 200 seeded sources to every listed vertex,
  for the raw map, the refined map and the pairs' own map;
* ``*_at_gt_jumps``: the fraction of the refined map's misses (and of its hits) at
  sources where the ground truth jumps, i.e. sends the mesh neighbours of the source
  more than ``--jump`` times their distance apart (``gisif.experiments.evaluate.local_stretch``);
* ``hit_rate_away_from_gt_jumps``: the refined hit rate over the other sources.

Writes ``benchmarks/ground_truth.csv`` and ``.json`` and prints them; nothing is
asserted. ``python scripts/checks/check_ground_truth.py [--pair-step 2] [--jump 2]``.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # scripts/: common.py

import numpy as np

from common import ROOT, SHARED, shared_shapes, write_rows
from gisif import analyze
from gisif.experiments.evaluate import directed_pair_map, local_stretch, mirror_distortions, mirror_hits
from gisif.shapes.geodesics import GeodesicDistances
from gisif.shapes.io import read_shape, read_vts
from gisif.spectral.cache import SpectrumCache


def shape_row(path: Path, pair_step: int, jump: float, cache) -> dict:
    truth_stem = SHARED / "symmetry" / path.stem
    a, b = (read_vts(f"{truth_stem}{suffix}") for suffix in (".vts", ".sym.vts"))
    shape = read_shape(path)
    analysis = analyze(shape, eps="auto", select="auto", cache=cache)
    area = analysis.spectrum.area
    raw, refined = analysis.mirror(cache=cache)
    geodesics = GeodesicDistances(shape)
    truth = directed_pair_map(a, b, shape.n_vertices)
    sources_listed = np.isin(np.arange(shape.n_vertices), a)  # where the pairs' own map is defined
    counted, hits = mirror_hits({"refined": refined}, a[::pair_step], b[::pair_step], geodesics, area)
    hit = hits["refined"]
    jumps = local_stretch(truth, a[::pair_step][counted], shape, geodesics, sources_listed) > jump
    distortion = mirror_distortions({"raw": raw, "refined": refined}, a, b, geodesics, area,
                                    np.random.default_rng(0))
    row = {"shape": path.stem, "pairs_scored": int(counted.sum()), "refined_hit_rate": round(float(hit.mean()), 4),
           **{f"distortion_{name}": round(value, 4) for name, value in distortion.items()},
           "misses_at_gt_jumps": round(float(jumps[~hit].mean()), 3) if (~hit).any() else None,
           "hits_at_gt_jumps": round(float(jumps[hit].mean()), 3),
           "hit_rate_away_from_gt_jumps": round(float(hit[~jumps].mean()), 4)}
    print(row, flush=True)
    return row


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--pair-step", type=int, default=2, help="score every N-th ground-truth pair (default 2)")
    parser.add_argument("--jump", type=float, default=2.0,
                        help="local stretch above which the ground truth counts as jumping (default 2)")
    parser.add_argument("--out", type=Path, default=ROOT / "benchmarks")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as folder:
        cache = SpectrumCache(Path(folder))
        rows = [shape_row(path, args.pair_step, args.jump, cache) for path in shared_shapes()
                if (SHARED / "symmetry" / f"{path.stem}.vts").is_file()]
    write_rows(rows, args.out, "ground_truth")


if __name__ == "__main__":
    main()
