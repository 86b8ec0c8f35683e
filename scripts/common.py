"""What the experiment and benchmark scripts share: where the repository and the shared shapes are."""

from __future__ import annotations

import argparse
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


def experiment_parser(doc: str, out: Path) -> argparse.ArgumentParser:
    """The parser of an experiment script: its docstring's first line and ``--out`` (default ``out``)."""
    parser = argparse.ArgumentParser(description=doc.splitlines()[0])
    parser.add_argument("--out", type=Path, default=out, help=f"output folder (default {out})")
    return parser


def per_gisif(values) -> dict:
    """``{"gisif_1": v₁, …}``: one column per GISIF, numbered from the first non-constant one."""
    return {f"gisif_{g + 1}": float(v) for g, v in enumerate(values)}


def write_rows(rows: list[dict], out: Path, stem: str) -> None:
    """Write a table as ``OUT/STEM.csv`` and ``OUT/STEM.json`` (columns: every key, in order of appearance)."""
    out.mkdir(parents=True, exist_ok=True)
    with open(out / f"{stem}.csv", "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(dict.fromkeys(key for row in rows for key in row)))
        writer.writeheader()
        writer.writerows(rows)
    (out / f"{stem}.json").write_text(json.dumps(rows, indent=1))
    print(f"wrote {out / stem}.csv and .json")
