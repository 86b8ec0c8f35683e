"""What the experiment and benchmark scripts share: where the repository and the shared shapes are."""

from __future__ import annotations

import csv
import json
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SHARED = ROOT.parent / "shared" / "data"


def shared_shapes() -> list[Path]:
    """The shared FAUST and TOSCA meshes (../shared/data/meshes); exit with a message when absent."""
    paths = sorted(p for p in (SHARED / "meshes").glob("*.off") if p.stem.startswith(("faust", "tosca")))
    if not paths:
        raise SystemExit(f"no shared FAUST/TOSCA shapes under {SHARED / 'meshes'}")
    return paths


def write_rows(rows: list[dict], out: Path, stem: str) -> None:
    """Write a table as ``OUT/STEM.csv`` and ``OUT/STEM.json`` (columns: every key, in order of appearance)."""
    out.mkdir(parents=True, exist_ok=True)
    with open(out / f"{stem}.csv", "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(dict.fromkeys(key for row in rows for key in row)))
        writer.writeheader()
        writer.writerows(rows)
    (out / f"{stem}.json").write_text(json.dumps(rows, indent=1))
    print(f"wrote {out / stem}.csv and .json")
