"""Experiment (paper Figures 4 and 5): most GISIFs are sparse, measured.

For every shared FAUST/TOSCA shape and each of the first 30 non-constant GISIFs:
the fraction of vertices where the GISIF is below 5% of its maximum, and the
histogram of its values (normalized by the maximum). Writes ``OUT/sparsity.csv``,
``OUT/sparsity.md`` and ``OUT/sparsity.png`` (histograms of four GISIFs of the first
shape and the sparsity per index over all shapes). ``python scripts/experiments/sparsity.py [--out DIR]``.
"""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # scripts/: common.py

import numpy as np

from common import ROOT, experiment_parser, per_gisif, shared_shapes, write_rows
from gisif import Params, analyze
from gisif.experiments.field_statistics import sparsity
from gisif.shapes.io import read_shape

#: The paper's parameters (fixed ε = 0.1, first m GISIFs): this experiment reproduces the paper's.
PAPER = Params.paper()

COUNT = 30


def main() -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    args = experiment_parser(__doc__, ROOT / "experiments" / "sparsity").parse_args()
    paths = shared_shapes()
    table, first = {}, None
    for path in paths:
        a = analyze(read_shape(path), params=PAPER)
        fields = a.gisifs[:, 1:COUNT + 1]
        table[path.stem] = sparsity(fields)
        first = first if first is not None else (path.stem, fields)
        print(f"{path.stem}: median sparsity {np.median(table[path.stem]):.2f}", flush=True)
    write_rows([{"shape": name, **per_gisif(values)} for name, values in table.items()], args.out, "sparsity")
    all_values = np.concatenate(list(table.values()))
    (args.out / "sparsity.md").write_text(
        f"Fraction of vertices below 5% of the maximum, first {COUNT} non-constant GISIFs of "
        f"{len(table)} shapes: median {np.median(all_values):.2f}, "
        f"{np.mean(all_values > 0.5):.0%} of the GISIFs are below 5% on more than half of the surface.\n")
    fig, axes = plt.subplots(1, 5, figsize=(15, 3))
    name, fields = first
    for ax, g in zip(axes[:4], (0, 4, 9, 19)):
        ax.hist(fields[:, g] / fields[:, g].max(), bins=40)
        ax.set_title(f"{name}: GISIF {g + 1}", fontsize=9)
    axes[4].boxplot(np.array(list(table.values())))
    axes[4].set_title("fraction below 5% of max, per GISIF", fontsize=9)
    axes[4].set_xticks(range(1, COUNT + 1, 5), [str(i) for i in range(1, COUNT + 1, 5)])
    fig.tight_layout()
    fig.savefig(args.out / "sparsity.png", dpi=90)
    print(f"wrote {args.out}/sparsity.md and .png")


if __name__ == "__main__":
    main()
