"""Experiment (paper Figure 8): under topological noise AGD breaks, GISIFs do not.

Each shared FAUST/TOSCA shape is joined where two geodesically distant parts come
close, by one of two perturbations (``--method``): ``glue`` (``gisif.experiments.perturb.glue``:
the surface around one of them is moved into contact with the other and the shape
is alpha-wrapped with a small offset, so they fuse as a hand touching a thigh) or
``bridge`` (``gisif.experiments.perturb.bridge``: a thin tube between the two, every other vertex
unmoved, so only the topology changes). For AGD (Kim et al. 2010) and for each
of the first 10 non-constant GISIFs: change = 1 − correlation between the
original and the glued shape (values carried to the original vertices by the
nearest glued vertex). Shapes whose wrap did not change the topology (Euler
characteristic unchanged) are reported but left out of the comparison.

Writes ``OUT/robustness_topology.csv``, ``.json`` and ``.md`` (one row per shape and method).
``python scripts/experiments/robustness_topology.py [--method glue,bridge] [--out DIR]``.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # scripts/: common.py

import numpy as np
from common import ROOT, shared_shapes, write_rows
from scipy.spatial import cKDTree

from gisif import Params, analyze
from gisif.experiments.baselines import agd
from gisif.experiments.field_statistics import matched_gisif_correlations
from gisif.experiments.perturb import bridge, glue
from gisif.shapes.geodesics import GeodesicDistances
from gisif.shapes.io import read_shape
from gisif.shapes.topology import euler_characteristic

#: The paper's parameters (fixed ε = 0.1, first m GISIFs): this experiment reproduces the paper's.
PAPER = Params.paper()


METHODS = {"glue": glue, "bridge": bridge}


def changes(shape, method: str) -> dict:
    glued, _ = METHODS[method](shape)
    nearest = cKDTree(glued.V).query(shape.V)[1]  # original vertex -> glued vertex
    a, b = analyze(shape, params=PAPER), analyze(glued, params=PAPER)
    agd_a = agd(GeodesicDistances(shape), a.spectrum.mass, samples=200)
    agd_b = agd(GeodesicDistances(glued), b.spectrum.mass, samples=200)
    gisif_change = 1 - matched_gisif_correlations(a, b, nearest, count=10)
    return {"shape": shape.name, "method": method, "euler_before": euler_characteristic(shape),
            "euler_after": euler_characteristic(glued),
            "agd_change": float(1 - np.corrcoef(agd_a, agd_b[nearest])[0, 1]),
            "gisif_change": float(gisif_change.mean())}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=ROOT / "experiments" / "robustness_topology")
    parser.add_argument("--method", default="glue,bridge", help="comma-separated: glue, bridge (default both)")
    args = parser.parse_args()
    methods = args.method.split(",")
    unknown = sorted(set(methods) - set(METHODS))
    if unknown:
        parser.error(f"unknown --method {', '.join(unknown)}; use glue, bridge or both")
    rows = []
    for path in shared_shapes():
        for method in methods:
            rows.append(changes(read_shape(path), method))
            r = rows[-1]
            print(f"{r['shape']:16s} {method:6s} Euler {r['euler_before']} -> {r['euler_after']}: "
                  f"AGD change {r['agd_change']:.4f}, GISIF change {r['gisif_change']:.4f}", flush=True)
    write_rows(rows, args.out, "robustness_topology")
    lines = ["| shape | method | Euler | AGD change | GISIF change (first 10) | ratio |", "|---|---|---|---|---|---|"]
    lines += [f"| {r['shape']} | {r['method']} | {r['euler_before']} → {r['euler_after']} | {r['agd_change']:.4f} | "
              f"{r['gisif_change']:.4f} | {r['agd_change'] / max(r['gisif_change'], 1e-12):.1f} |" for r in rows]
    for method in methods:
        ran = [r for r in rows if r["method"] == method]
        changed = [r for r in ran if r["euler_after"] != r["euler_before"]]
        wins = sum(r["agd_change"] >= 3 * r["gisif_change"] for r in changed)
        lines.append(f"\n{method}: topology changed on {len(changed)} of {len(ran)} shapes; "
                     f"AGD changed at least 3× more than the GISIFs on {wins} of them.")
    (args.out / "robustness_topology.md").write_text("\n".join(lines) + "\n")
    print("\n".join(line.strip() for line in lines if not line.startswith("|")))


if __name__ == "__main__":
    main()
