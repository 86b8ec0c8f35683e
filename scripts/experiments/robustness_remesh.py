"""Experiment: GISIFs survive remeshing and decimation (transferred by the nearest vertex).

For every shared FAUST/TOSCA shape: isotropic remeshing at the mean edge length and
quadric decimation to 50% and 25% of the faces (``gisif.experiments.perturb``, pymeshlab). Each
of the first 20 non-constant GISIFs of the original is correlated with its
counterpart on the new tessellation (summed groups, swap-aware matching, values
taken at the new vertex nearest to each original vertex).

Writes ``OUT/robustness_remesh.csv`` and ``.md``. ``python scripts/experiments/robustness_remesh.py [--out DIR]``.
"""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # scripts/: common.py

from scipy.spatial import cKDTree

from common import ROOT, experiment_parser, per_gisif, shared_shapes, write_rows
from gisif import Params, analyze
from gisif.experiments.field_statistics import matched_gisif_correlations
from gisif.experiments.perturb import decimate, remesh
from gisif.shapes.io import read_shape

#: The paper's parameters (fixed ε = 0.1, first m GISIFs): this experiment reproduces the paper's.
PAPER = Params.paper()

VARIANTS = {"remesh": remesh, "decimate 50%": lambda s: decimate(s, 0.5), "decimate 25%": lambda s: decimate(s, 0.25)}


def main() -> None:
    args = experiment_parser(__doc__, ROOT / "experiments" / "robustness_remesh").parse_args()
    rows = []
    for path in shared_shapes():
        shape = read_shape(path)
        original = analyze(shape, params=PAPER)
        for variant, make in VARIANTS.items():
            new, _ = make(shape)
            nearest = cKDTree(new.V).query(shape.V)[1]
            corr = matched_gisif_correlations(original, analyze(new, params=PAPER), nearest, count=20)
            rows.append((path.stem, variant, new.n_vertices, corr))
            print(f"{path.stem:16s} {variant:13s} {new.n_vertices:5d} vertices: first 10 min {corr[:10].min():.3f}, "
                  f"20 mean {corr.mean():.3f}", flush=True)
    write_rows([{"shape": name, "variant": variant, "vertices": n, **per_gisif(corr)}
                for name, variant, n, corr in rows],
               args.out, "robustness_remesh")
    lines = ["| shape | " + " | ".join(VARIANTS) + " |", "|---|" + "---|" * len(VARIANTS)]
    for name in dict.fromkeys(r[0] for r in rows):
        lines.append(f"| {name} | " + " | ".join(f"{min(c[:10]):.3f}" for n, _, _, c in rows if n == name) + " |")
    (args.out / "robustness_remesh.md").write_text(
        "Minimum correlation of the first 10 GISIFs with the original's\n\n" + "\n".join(lines) + "\n")
    print(f"wrote {args.out}/robustness_remesh.md")


if __name__ == "__main__":
    main()
