"""Analyze a folder of shapes on local worker processes, then again: finished shapes are skipped.

    python examples/batch.py [--k 40] [--out gisif-out/examples/batch]

Writes four synthetic shapes into OUT/shapes, analyzes them into OUT/results (one worker per core,
as ``gisif batch``) with OUT/results/summary.csv and summary.json, and runs the batch a second time,
which reuses every result (the manifest records the input, the parameters and the outputs' checksums).
"""

import argparse
from pathlib import Path

import gisif
from gisif.app.batch import BatchParams, run
from gisif.synthetic import SHAPES, write_symmetric_shape


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--k", type=int, default=40, help="eigenpairs")
    parser.add_argument("--out", type=Path, default=Path("gisif-out/examples/batch"))
    args = parser.parse_args()

    shapes = args.out / "shapes"
    shapes.mkdir(parents=True, exist_ok=True)
    for name in ("star", "cup", "bird", "rounded_box"):
        if not (shapes / f"{name}.off").exists():
            write_symmetric_shape(shapes / f"{name}.off", SHAPES[name](resolution=1))

    params = BatchParams(gisif.Params(k=args.k))
    for attempt in ("first run", "second run"):
        rows = run([str(shapes)], args.out / "results", params, jobs=2)
        print(f"{attempt}: " + ", ".join(f"{Path(r['shape']).stem} {r['status']}" for r in rows))
    print(f"summary in {args.out / 'results' / 'summary.csv'}")


if __name__ == "__main__":
    main()
