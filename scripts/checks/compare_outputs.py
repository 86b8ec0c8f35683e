"""Outputs of analyze, mirror, symmetries and batch on the bundled shapes, written once and compared with another run.

A refactoring that must not change results (issue 36) is checked by running this on the code before and after:

    python scripts/checks/compare_outputs.py write /tmp/before      # on the old commit
    python scripts/checks/compare_outputs.py write /tmp/after       # on the new one
    python scripts/checks/compare_outputs.py compare /tmp/before /tmp/after

``compare`` reads every npz and JSON the two runs wrote: integer and text arrays must be equal, float arrays equal
within ``--rtol`` of their largest magnitude; eigenvectors are compared as the projectors of each eigenvalue group
(a basis of a repeated eigenvalue is not unique). JSON numbers likewise; keys that say where or when (paths,
times, versions, checksums of files that hold times, the output token) are left out. It prints one line per file
and exits 1 on a difference.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
SHAPES = ("creature", "star", "cone", "rounded_box")
VOLATILE = {"seconds", "time", "times", "elapsed", "version", "gisif_version", "files", "path", "shape_path",
            "created", "host", "python", "sha256", "checksum", "checksums", "input_sha256", "manifest", "stages",
            "cache", "cached", "threads", "output_token", "timings", "outputs", "redone", "status"}


def volatile(key: str) -> bool:
    """Whether ``key`` says where, when or how fast (not what was computed)."""
    return key in VOLATILE or key.endswith("_seconds")


def gisif(*args: str) -> None:
    subprocess.run([sys.executable, "-m", "gisif", "--debug", *args], check=True, stdout=subprocess.DEVNULL)


def write(out: Path) -> None:
    """Every command's outputs on the bundled shapes under ``out``."""
    out.mkdir(parents=True, exist_ok=False)
    for name in SHAPES:
        shape = str(ROOT / "data_synthetic" / f"{name}.off")
        gisif("analyze", shape, "--no-cache", "--out", str(out / "analyze"), "--quiet")
        gisif("mirror", shape, "--no-cache", "--out", str(out / f"{name}.mirror.npz"),
              "--json-out", str(out / f"{name}.mirror.json"), "--quiet")
        gisif("symmetries", shape, "--no-cache", "--out", str(out / f"{name}.symmetries.npz"),
              "--json-out", str(out / f"{name}.symmetries.json"), "--quiet")
    shapes = [str(ROOT / "data_synthetic" / f"{name}.off") for name in SHAPES]
    gisif("batch", *shapes, "--no-cache", "--out", str(out / "batch"), "--quiet")


def scale(a: np.ndarray) -> float:
    return float(np.max(np.abs(a))) if a.size else 0.0


def projectors_equal(a: dict, b: dict, rtol: float) -> bool:
    """The eigenvectors of each group span the same space (compared as S-orthogonal projectors on the group)."""
    groups = a["groups"]
    for start, stop in groups:
        A, B = a["eigenvectors"][:, start:stop], b["eigenvectors"][:, start:stop]
        if np.abs(A @ (A.T @ (a["mass"][:, None] * B)) - B).max() > rtol * 100 * max(scale(B), 1.0):
            return False
    return True


def arrays_differ(a: dict, b: dict, rtol: float) -> list[str]:
    differ = [f"keys {sorted(set(a) ^ set(b))}"] if set(a) != set(b) else []
    for key in sorted(set(a) & set(b)):
        x, y = a[key], b[key]
        if volatile(key):
            continue
        if key == "params" and x.dtype.kind in "US":
            differ += [f"params: {d}" for d in json_differ(json.loads(str(x)), json.loads(str(y)), rtol, "params")]
            continue
        if x.shape != y.shape or x.dtype.kind != y.dtype.kind:
            differ.append(f"{key}: {x.dtype}{x.shape} against {y.dtype}{y.shape}")
        elif key == "eigenvectors" and {"groups", "mass"} <= set(a):
            if not projectors_equal(a, b, rtol):
                differ.append(f"{key}: the groups' eigenspaces differ")
        elif x.dtype.kind == "f":
            if not np.allclose(x, y, rtol=0, atol=rtol * max(scale(x), 1e-300), equal_nan=True):
                differ.append(f"{key}: largest difference {np.nanmax(np.abs(x - y)):.3g} of scale {scale(x):.3g}")
        elif not np.array_equal(x, y):
            differ.append(f"{key}: {int(np.sum(x != y)) if x.shape else 1} entries differ")
    return differ


def json_differ(x, y, rtol: float, where: str) -> list[str]:
    if isinstance(x, dict) and isinstance(y, dict):
        found = [f"{where}: keys {sorted(set(x) ^ set(y))}"] if set(x) != set(y) else []
        for key in sorted(set(x) & set(y)):
            if not volatile(key):
                found += json_differ(x[key], y[key], rtol, f"{where}.{key}")
        return found
    if isinstance(x, list) and isinstance(y, list):
        if len(x) != len(y):
            return [f"{where}: {len(x)} against {len(y)} items"]
        return [d for i, (u, v) in enumerate(zip(x, y)) for d in json_differ(u, v, rtol, f"{where}[{i}]")]
    if isinstance(x, float) or isinstance(y, float):
        if isinstance(x, (int, float)) and isinstance(y, (int, float)) and \
                (x == y or abs(x - y) <= rtol * max(abs(x), abs(y), 1e-12)):
            return []
        return [f"{where}: {x!r} against {y!r}"]
    return [] if x == y else [f"{where}: {x!r} against {y!r}"]


def compare(before: Path, after: Path, rtol: float) -> int:
    names = sorted({p.relative_to(before) for p in before.rglob("*") if p.suffix in (".npz", ".json")})
    failed = 0
    for name in names:
        other = after / name
        if not other.exists():
            print(f"{name}: missing in {after}")
            failed += 1
            continue
        if name.suffix == ".npz":
            with np.load(before / name) as a, np.load(other) as b:
                differ = arrays_differ(dict(a), dict(b), rtol)
        else:
            differ = json_differ(json.loads((before / name).read_text()), json.loads(other.read_text()), rtol, "")
        print(f"{name}: {'same' if not differ else '; '.join(differ[:4])}")
        failed += bool(differ)
    print(f"{len(names) - failed} of {len(names)} files the same (rtol {rtol:g})")
    return 1 if failed else 0


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="action", required=True)
    sub.add_parser("write").add_argument("out", type=Path)
    both = sub.add_parser("compare")
    both.add_argument("before", type=Path)
    both.add_argument("after", type=Path)
    both.add_argument("--rtol", type=float, default=1e-8, help="tolerance relative to each array's largest value")
    args = parser.parse_args()
    if args.action == "write":
        write(args.out)
        return 0
    return compare(args.before, args.after, args.rtol)


if __name__ == "__main__":
    sys.exit(main())
