"""Experiment (paper Figure 7): GISIFs carry more independent information than HKS across its time scales.

For every shared FAUST/TOSCA shape: the HKS at Sun et al.'s 100 log-spaced times,
the non-constant GISIFs of the first 100 eigenpairs, and the differences of
consecutive GISIFs (g_i = f_i − f_{i+1}, Figure 7's bottom rows). For each family:
the mean |correlation| between its functions and its effective rank (how many
independent functions it carries). Writes ``OUT/compare_hks.csv`` and ``.md``.
``python scripts/experiments/compare_hks.py [--out DIR]``.
"""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # scripts/: common.py

import numpy as np

from common import ROOT, experiment_parser, shared_shapes, write_rows
from gisif import Params, analyze
from gisif.experiments.field_statistics import effective_rank, mean_abs_correlation
from gisif.invariants.descriptors import hks
from gisif.shapes.io import read_shape

#: The paper's parameters (fixed ε = 0.1, first m GISIFs): this experiment reproduces the paper's.
PAPER = Params.paper()



def families(analysis) -> dict[str, np.ndarray]:
    """The three function families of one analysis."""
    f = analysis.gisifs[:, 1:]
    return {"hks": hks(analysis.spectrum), "gisif": f, "gisif_differences": f[:, :-1] - f[:, 1:]}


def main() -> None:
    args = experiment_parser(__doc__, ROOT / "experiments" / "compare_hks").parse_args()
    paths = shared_shapes()
    rows = []
    for path in paths:
        a = analyze(read_shape(path), params=PAPER)
        for name, F in families(a).items():
            rows.append({"shape": path.stem, "family": name, "functions": F.shape[1],
                         "mean_abs_correlation": mean_abs_correlation(F, a.spectrum.mass),
                         "effective_rank": effective_rank(F, a.spectrum.mass)})
            print(rows[-1], flush=True)
    write_rows(rows, args.out, "compare_hks")
    lines = ["| shape | HKS corr | HKS rank | GISIF corr | GISIF rank | difference rank |", "|---|---|---|---|---|---|"]
    for shape in dict.fromkeys(r["shape"] for r in rows):
        by = {r["family"]: r for r in rows if r["shape"] == shape}
        lines.append(f"| {shape} | {by['hks']['mean_abs_correlation']:.3f} | {by['hks']['effective_rank']:.1f} | "
                     f"{by['gisif']['mean_abs_correlation']:.3f} | {by['gisif']['effective_rank']:.1f} | "
                     f"{by['gisif_differences']['effective_rank']:.1f} |")
    (args.out / "compare_hks.md").write_text("\n".join(lines) + "\n")
    print(f"wrote {args.out}/compare_hks.md")


if __name__ == "__main__":
    main()
