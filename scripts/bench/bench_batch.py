"""Benchmark: batch throughput (shapes per minute) on this machine, local process pool vs sequential.

Uses the shared 5k-vertex FAUST and TOSCA meshes (../shared/data/meshes); writes
``benchmarks/batch.csv`` and ``.json``. Timings are reported, never asserted.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # scripts/: common.py

from common import ROOT, shared_shapes, write_rows
from gisif.app.batch import BatchParams, run


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=ROOT / "benchmarks")
    args = parser.parse_args()
    shapes = [str(p) for p in shared_shapes()]
    rows = []
    for label, jobs in (("sequential", 1), ("local pool", os.cpu_count())):
        with tempfile.TemporaryDirectory() as out:
            start = time.perf_counter()
            result = run(shapes, out, BatchParams(), jobs=jobs, force=True)
            seconds = time.perf_counter() - start
        assert all(r["status"] == "done" for r in result)
        rows.append({"mode": label, "jobs": jobs, "shapes": len(shapes), "seconds": round(seconds, 2),
                     "shapes_per_minute": round(60 * len(shapes) / seconds, 1)})
        print(rows[-1], flush=True)
    rows[-1]["speedup"] = round(rows[0]["seconds"] / rows[-1]["seconds"], 2)
    write_rows(rows, args.out, "batch")
    print(f"speedup {rows[-1]['speedup']}x")


if __name__ == "__main__":
    main()
