"""Analyze a shape, save the results, and draw its first GISIFs as a figure for a paper.

    python examples/analyze_and_render.py [SHAPE] [--k 60] [--out gisif-out/examples]

Without SHAPE it uses the synthetic five-point star. Writes OUT/NAME.npz, .ply and .json (the files of
``gisif analyze``) and OUT/NAME_gisifs.png (needs ``gisif[viewer]`` and EGL, as ``gisif render`` does).
"""

import argparse
from pathlib import Path

import gisif
from gisif.app.fields import named_field
from gisif.app.viewer import render
from gisif.synthetic import star


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("shape", nargs="?", type=Path, help="mesh or point cloud file (default: the synthetic star)")
    parser.add_argument("--k", type=int, default=60, help="eigenpairs")
    parser.add_argument("--out", type=Path, default=Path("gisif-out/examples"))
    args = parser.parse_args()

    shape = gisif.read_shape(args.shape) if args.shape else star(2).shape
    a = gisif.analyze(shape, k=args.k)
    print(a)
    for name, path in gisif.write_analysis(a, args.out, force=True).items():
        print(f"wrote {path}")

    fields = [named_field(a, f"gisif:{g}") for g in (1, 2, 3)]  # the first non-constant GISIFs
    png = render(a.shape, fields, args.out / f"{a.shape.name}_gisifs.png", size=(400, 400))
    print(f"wrote {png}")


if __name__ == "__main__":
    main()
