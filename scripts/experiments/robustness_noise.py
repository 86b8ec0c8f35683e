"""Experiment (paper Figure 6): GISIFs survive Gaussian vertex noise.

For every shared FAUST/TOSCA shape and every noise level (Gaussian displacement
along the normals with a standard deviation of 5–30% of the mean edge length), the
correlation between each of the first 20 non-constant GISIFs of the original and
of the noisy shape. Noise can split or merge near-repeated eigenvalues, so the
noisy GISIF of a group is the sum of squares over the same index range as the
original's group ("summed group"); it can also swap two close eigenvalues, so each
original GISIF is compared with its match among the noisy ones at nearby indices
(an optimal assignment within ±3 groups).

Writes ``OUT/robustness_noise.csv``, ``OUT/robustness_noise.md`` and
``OUT/robustness_noise.png``. ``python scripts/experiments/robustness_noise.py [--out DIR]``.
"""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # scripts/: common.py

import numpy as np

from common import ROOT, experiment_parser, per_gisif, shared_shapes, write_rows
from gisif import Params, analyze
from gisif.experiments.field_statistics import matched_gisif_correlations
from gisif.experiments.perturb import gaussian_noise
from gisif.shapes.io import read_shape

#: The paper's parameters (fixed ε = 0.1, first m GISIFs): this experiment reproduces the paper's.
PAPER = Params.paper()

LEVELS = (0.05, 0.1, 0.2, 0.3)


def noise_correlations(shape, level: float, count: int = 20, seed: int = 0) -> np.ndarray:
    """Correlation of the first ``count`` non-constant GISIFs of ``shape`` with those of a noisy copy."""
    noisy_shape, _ = gaussian_noise(shape, level, seed)  # same vertices, same ids
    return matched_gisif_correlations(analyze(shape, params=PAPER), analyze(noisy_shape, params=PAPER),
                                      np.arange(shape.n_vertices), count)


def main() -> None:
    args = experiment_parser(__doc__, ROOT / "experiments" / "robustness_noise").parse_args()
    paths = shared_shapes()
    rows = []
    for path in paths:
        shape = read_shape(path)
        for level in LEVELS:
            corr = noise_correlations(shape, level)
            rows.append((path.stem, level, corr))
            print(f"{path.stem:16s} noise {level:4.0%}: first 10 min {corr[:10].min():.3f}, "
                  f"all 20 mean {corr.mean():.3f}", flush=True)
    write_outputs(rows, args.out)


def write_outputs(rows, out: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    write_rows([{"shape": name, "noise": level, **per_gisif(corr)} for name, level, corr in rows], out,
               "robustness_noise")
    lines = ["| shape | " + " | ".join(f"{lv:.0%}" for lv in LEVELS) + " |",
             "|---|" + "---|" * len(LEVELS)]
    for name in dict.fromkeys(r[0] for r in rows):
        cells = [f"{min(c[:10]):.3f}" for n, _, c in rows if n == name]
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    (out / "robustness_noise.md").write_text(
        "Minimum correlation of the first 10 GISIFs, original vs noisy (noise = std / mean edge length)\n\n"
        + "\n".join(lines) + "\n")
    fig, ax = plt.subplots(figsize=(7, 4))
    for level in LEVELS:
        mean = np.mean([c for _, lv, c in rows if lv == level], axis=0)
        ax.plot(np.arange(1, len(mean) + 1), mean, marker="o", label=f"noise {level:.0%}")
    ax.set_xlabel("GISIF index (non-constant)")
    ax.set_ylabel("mean correlation over shapes")
    ax.set_ylim(0, 1.02)
    ax.legend()
    fig.tight_layout()
    fig.savefig(out / "robustness_noise.png", dpi=100)
    print(f"wrote {out}/robustness_noise.md and .png")


if __name__ == "__main__":
    main()
