"""Regenerate the small synthetic shapes in data_synthetic/ (meshes and symmetry sidecars).

Run ``make synthetic`` (or ``python scripts/make_synthetic.py [--out DIR]``). A test checks
that the committed files equal what this script makes: faces and symmetry permutations exactly,
vertices to 1e-12 of the diameter (numpy's float64 sin/cos kernels differ in the last bit
between CPUs, so the files are not byte-identical everywhere).
"""

from __future__ import annotations

import argparse
from pathlib import Path

from common import ROOT
from gisif.synthetic import BUNDLED, write_symmetric_shape



def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=ROOT / "data_synthetic", help="output folder")
    args = parser.parse_args()
    for filename, make in BUNDLED.items():
        path = args.out / filename
        write_symmetric_shape(path, make())
        print(f"wrote {path} and {path}.symmetry.npz")


if __name__ == "__main__":
    main()
